//! The registry of component types by name, through which RON instantiates components.

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::build::Component;

/// Component types by name.
#[derive(Clone, Default)]
pub struct Registry {
    types: BTreeMap<String, Arc<dyn Component>>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.types.keys()).finish()
    }
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a component type under its declared name, replacing one of the same name.
    pub fn register(&mut self, c: Arc<dyn Component>) {
        self.types.insert(c.decl().name.clone(), c);
    }

    /// The type named `name`.
    pub fn get(&self, name: &str) -> Option<&Arc<dyn Component>> {
        self.types.get(name)
    }

    /// All type names, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.types.keys().map(String::as_str)
    }

    /// All types, sorted by name.
    pub fn iter(&self) -> impl Iterator<Item = &Arc<dyn Component>> {
        self.types.values()
    }

    /// The closest type name to `name`, for "did you mean" hints.
    pub fn suggest(&self, name: &str) -> Option<&str> {
        t2t_expr::did_you_mean(name, self.names())
    }
}

//! Components written as text: the user-defined types of RON netlists.

use std::sync::Arc;

use t2t_expr::ExternalFunction;

use crate::build::{BuildError, Builder, Component, VarAttrs};
use crate::decl::ComponentDecl;

/// A component type whose variables and equations are given as data (a RON `types:` entry).
#[derive(Clone, Debug)]
pub struct TextComponent {
    /// Declaration (ports, parameters, documentation).
    pub decl: ComponentDecl,
    /// Variables with their attributes, in declaration order.
    pub variables: Vec<(String, VarAttrs)>,
    /// Equations as text; the index is the tag reported in diagnostics.
    pub equations: Vec<String>,
    /// Initial equations as text; tags continue after the equations.
    pub initial_equations: Vec<String>,
    /// Functions the equations may call, by name (the RON file's `functions:`).
    pub functions: Vec<(String, Arc<dyn ExternalFunction>)>,
}

impl Component for TextComponent {
    fn decl(&self) -> &ComponentDecl {
        &self.decl
    }

    fn build(&self, b: &mut Builder<'_>) -> Result<(), BuildError> {
        for (name, f) in &self.functions {
            b.function(name, f.clone());
        }
        for (name, attrs) in &self.variables {
            b.var(name, attrs.clone());
        }
        for (i, e) in self.equations.iter().enumerate() {
            b.eq_text_tagged(e, Some(i as u32), false)?;
        }
        let n = self.equations.len();
        for (i, e) in self.initial_equations.iter().enumerate() {
            b.eq_text_tagged(e, Some((n + i) as u32), true)?;
        }
        Ok(())
    }
}

//! Helpers shared by the components: parameter validation and the declaration macro.

use t2t_domain::{BuildError, Builder, ComponentDecl, ParamKind, ParamValue};

/// Checks every real and integer parameter of `decl` against its declared range (and that it
/// is finite), so that no component builds with values it cannot represent.
pub(crate) fn check_params(decl: &ComponentDecl, b: &Builder<'_>) -> Result<(), BuildError> {
    for (i, p) in decl.params.iter().enumerate() {
        if !matches!(p.kind, ParamKind::Real | ParamKind::Integer) {
            continue;
        }
        // Values come in declaration order: index instead of looking each name up again.
        let v = match b.param_values().get(i) {
            Some(ParamValue::Real { value, .. }) => *value,
            Some(ParamValue::Integer(n)) => *n as f64,
            _ => b.value(&p.name)?,
        };
        let bad = |message: String| {
            Err(BuildError::InvalidParam {
                name: p.name.clone(),
                message,
            })
        };
        if !v.is_finite() {
            return bad(format!("{v} is not a finite number"));
        }
        match p.min {
            Some(m) if m == f64::MIN_POSITIVE && v <= 0.0 => {
                return bad(format!("{v} must be > 0"));
            }
            Some(m) if v < m => return bad(format!("{v} must be >= {m}")),
            _ => {}
        }
        if let Some(m) = p.max {
            if v > m {
                return bad(format!("{v} must be <= {m}"));
            }
        }
    }
    Ok(())
}

/// An [`BuildError::InvalidParam`].
pub(crate) fn invalid(name: &str, message: impl Into<String>) -> BuildError {
    BuildError::InvalidParam {
        name: name.into(),
        message: message.into(),
    }
}

/// Declares a component type: a struct holding its [`ComponentDecl`], `new`/`Default`, and the
/// [`t2t_domain::Component`] impl whose `build` first validates parameter ranges then runs the
/// body.
macro_rules! component {
    ($(#[$m:meta])* $name:ident, decl: $decl:expr, build: |$this:ident, $b:ident| $body:block) => {
        $(#[$m])*
        #[derive(Debug, Clone)]
        pub struct $name {
            decl: t2t_domain::ComponentDecl,
        }
        impl $name {
            /// The component type with its declaration.
            pub fn new() -> Self {
                Self { decl: $decl }
            }
        }
        impl Default for $name {
            fn default() -> Self {
                Self::new()
            }
        }
        impl t2t_domain::Component for $name {
            fn decl(&self) -> &t2t_domain::ComponentDecl {
                &self.decl
            }
            #[allow(unused_variables)]
            fn build(
                &self,
                $b: &mut t2t_domain::Builder<'_>,
            ) -> Result<(), t2t_domain::BuildError> {
                crate::util::check_params(&self.decl, $b)?;
                let $this = self;
                $body
            }
        }
    };
}
pub(crate) use component;

//! Typed `u32` identifiers for equations and variables.

use std::fmt;

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident, $prefix:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
        pub struct $name(pub u32);

        impl $name {
            /// The id as a `usize` index.
            #[inline]
            pub fn idx(self) -> usize {
                self.0 as usize
            }

            /// Build an id from a `usize` index. Callers must ensure `i <= u32::MAX`; this crate
            /// only calls it on indices it has already bounded by an `n_eqs`/`n_vars` that fits.
            #[inline]
            pub fn from_idx(i: usize) -> Self {
                debug_assert!(i <= u32::MAX as usize);
                Self(i as u32)
            }
        }

        impl fmt::Debug for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, concat!($prefix, "{}"), self.0)
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, concat!($prefix, "{}"), self.0)
            }
        }

        impl From<u32> for $name {
            fn from(v: u32) -> Self {
                Self(v)
            }
        }
    };
}

id_type!(
    /// Identifier of an equation (a row of an [`crate::Incidence`]).
    EqId,
    "e"
);
id_type!(
    /// Identifier of a variable (a column of an [`crate::Incidence`]).
    VarId,
    "v"
);

/// Largest number of equations, variables or incidence entries this crate accepts.
pub const MAX_IDS: usize = u32::MAX as usize - 1;

//! Typed errors of the media crate.

use thiserror::Error;

/// Errors from media look-ups, range checks and table loading.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MediaError {
    /// An input lies outside the range where the property or correlation is defined or validated.
    #[error("{quantity} = {value} is outside the valid range [{min}, {max}] for {what}")]
    OutOfRange {
        /// What was evaluated (medium or correlation).
        what: String,
        /// The offending input's name, e.g. `"T"`.
        quantity: &'static str,
        /// The offending value.
        value: f64,
        /// Lower bound of the valid range.
        min: f64,
        /// Upper bound of the valid range.
        max: f64,
    },
    /// A required input is missing or not finite.
    #[error("invalid input for {what}: {message}")]
    InvalidInput {
        /// What was evaluated.
        what: String,
        /// Explanation.
        message: String,
    },
    /// No medium with this name is registered.
    #[error("unknown medium `{name}`; known media: {known}")]
    UnknownMedium {
        /// The requested name.
        name: String,
        /// Comma-separated list of the registered names.
        known: String,
    },
    /// A medium table file could not be read or is malformed.
    #[error("{path}: {message}")]
    Table {
        /// The file.
        path: String,
        /// What is wrong, naming the row and cell where applicable.
        message: String,
    },
}

/// Checks `lo <= value <= hi` (and finiteness), naming the quantity in the error.
pub fn check_range(
    what: &str,
    quantity: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
) -> Result<(), MediaError> {
    // Accept values a rounding error outside the bounds (e.g. −40 + 273.15 = 233.1499…).
    let tol = 1e-12 * lo.abs().max(hi.abs()).max(1.0);
    if value.is_finite() && value >= lo - tol && value <= hi + tol {
        Ok(())
    } else {
        Err(MediaError::OutOfRange {
            what: what.to_string(),
            quantity,
            value,
            min: lo,
            max: hi,
        })
    }
}

/// [`check_range`] with the error rendered as a string (the form [`t2t_expr::ExternalFunction::check`]
/// wants).
pub fn range_str(
    what: &str,
    quantity: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
) -> Result<(), String> {
    check_range(what, quantity, value, lo, hi).map_err(|e| e.to_string())
}

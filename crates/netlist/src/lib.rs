//! # t2t-netlist: the RON netlist format
//!
//! **Owns:** the schema of RON model files, loading them (with subsystem files), and diagnostics
//! that point at file:line:col.
//!
//! **Never:** instantiates components or builds equations; it returns a checked syntax tree.
//!
//! ## Design
//!
//! Files are parsed by a compact RON-subset parser ([`syntax`](crate) module, private) into a value
//! tree where every node carries a [`Span`]; the tree is then converted into the typed schema
//! ([`ModelFile`]) with error recovery, so *all* problems of a file are reported at once. The `ron`
//! crate is used as a second opinion on syntax: whenever either parser rejects a file, ron's message
//! and position are reported (they are the reference for what RON is). Large files (1 MiB and more)
//! that our parser accepts and finds *plain* (only constructs on which both parsers agree, as in
//! generated models) skip the ron pass, which cost as much as our parse. Serde deserialization
//! alone would give positions only for syntax errors, not spans of values, which semantic errors
//! need. The value tree borrows the file text, so parsing does not allocate per token, and the
//! entries of the root struct's `components` map and `connections` list are converted while they
//! are parsed (one entry at a time) instead of first forming one big tree.
//!
//! ```no_run
//! let (netlist, diags) = t2t_netlist::load("models/examples/rc_circuit.ron");
//! if let Some(n) = &netlist {
//!     eprint!("{}", t2t_netlist::render_all(&diags, &n.sources));
//! }
//! ```

mod convert;
mod diag;
mod fast;
mod load;
mod schema;
mod span;
mod syntax;

pub use convert::{
    is_identifier, parse_path, top_level_equals, COMPONENT_FIELDS, EXPERIMENT_FIELDS,
    FUNCTION_FIELDS, MODEL_FIELDS, PARAM_FIELDS, PORT_FIELDS, TYPE_FIELDS, VAR_FIELDS,
};
pub use diag::{
    codes, did_you_mean, did_you_mean_hint, edit_distance, has_errors, render_all, Code,
    Diagnostic, Severity,
};
pub use load::{load, load_str, load_string, load_virtual, load_with, LoadOptions, Netlist};
pub use schema::*;
pub use span::{FileId, SourceFile, SourceMap, Span, Spanned};

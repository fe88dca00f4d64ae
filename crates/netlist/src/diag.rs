//! Diagnostics: errors and warnings with spans, rendered in rustc style.

use crate::span::{FileId, SourceMap, Span};
use std::fmt::Write as _;

/// How serious a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// The model cannot be used.
    Error,
    /// Suspicious but usable.
    Warning,
    /// Additional information.
    Note,
}

impl Severity {
    /// `"error"`, `"warning"` or `"note"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Note => "note",
        }
    }
}

/// A stable diagnostic code: short id (`"E0101"`) plus a readable name (`"unknown-field"`).
///
/// Other crates define their own codes as constants, e.g.
/// `const UNKNOWN_TYPE: Code = Code::new("E0501", "unknown-component-type");`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Code {
    /// Short stable id, e.g. `"E0101"`.
    pub id: &'static str,
    /// Kebab-case name, e.g. `"unknown-field"`.
    pub name: &'static str,
}

impl Code {
    /// Creates a code.
    pub const fn new(id: &'static str, name: &'static str) -> Self {
        Code { id, name }
    }
}

impl std::fmt::Display for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.id, self.name)
    }
}

/// The diagnostic codes emitted by the netlist loader (see docs/netlist.md).
pub mod codes {
    use super::Code;
    /// The file is not valid RON.
    pub const SYNTAX: Code = Code::new("E0001", "syntax-error");
    /// A file could not be read.
    pub const IO: Code = Code::new("E0002", "io-error");
    /// A struct has a field that is not part of the schema.
    pub const UNKNOWN_FIELD: Code = Code::new("E0101", "unknown-field");
    /// A required field is missing.
    pub const MISSING_FIELD: Code = Code::new("E0102", "missing-field");
    /// A map key or struct field is given twice.
    pub const DUPLICATE_KEY: Code = Code::new("E0103", "duplicate-key");
    /// A value has the wrong type (e.g. a list where a number is expected).
    pub const WRONG_TYPE: Code = Code::new("E0104", "wrong-type");
    /// A component has both `type` and `file`.
    pub const TYPE_AND_FILE: Code = Code::new("E0105", "type-and-file");
    /// A component has neither `type` nor `file`.
    pub const NO_TYPE_OR_FILE: Code = Code::new("E0106", "missing-type-or-file");
    /// A name is not an identifier `[A-Za-z_][A-Za-z0-9_]*`.
    pub const BAD_IDENTIFIER: Code = Code::new("E0107", "bad-identifier");
    /// A port path is malformed.
    pub const BAD_PATH: Code = Code::new("E0108", "bad-path");
    /// A string is not one of the allowed keywords (e.g. `state_select`).
    pub const BAD_KEYWORD: Code = Code::new("E0109", "bad-keyword");
    /// A referenced subsystem file does not exist or cannot be read.
    pub const MISSING_FILE: Code = Code::new("E0201", "missing-subsystem-file");
    /// Subsystem files include each other.
    pub const INCLUDE_CYCLE: Code = Code::new("E0202", "include-cycle");
    /// A path names a component that is not declared in this file.
    pub const UNKNOWN_COMPONENT: Code = Code::new("E0301", "unknown-component");
    /// A connection set has fewer than two distinct paths.
    pub const SHORT_CONNECTION: Code = Code::new("E0302", "connection-too-short");
    /// The same path appears twice in one connection set.
    pub const DUPLICATE_PATH: Code = Code::new("E0303", "duplicate-path");
    /// A path into a subsystem names a port the subsystem does not expose.
    pub const UNKNOWN_SUBSYSTEM_PORT: Code = Code::new("E0304", "unknown-subsystem-port");
    /// `params` of a subsystem instance names a parameter the subsystem file does not declare.
    pub const UNKNOWN_SUBSYSTEM_PARAM: Code = Code::new("E0307", "unknown-subsystem-parameter");
    /// A `fixed` variable has no `start` value.
    pub const FIXED_WITHOUT_START: Code = Code::new("E0305", "fixed-without-start");
    /// An experiment setting is out of range.
    pub const BAD_EXPERIMENT: Code = Code::new("E0306", "bad-experiment-value");
    /// An equation string does not contain exactly one top-level `=`.
    pub const BAD_EQUATION: Code = Code::new("E0401", "malformed-equation");
    /// A port domain name is unknown.
    pub const BAD_DOMAIN: Code = Code::new("E0402", "bad-domain");
    /// A name is declared twice within a user-defined type (ports, parameters, variables).
    pub const DUPLICATE_DECL: Code = Code::new("E0403", "duplicate-declaration");
    /// A `medium` is given on a non-fluid port.
    pub const MEDIUM_ON_NON_FLUID: Code = Code::new("E0404", "medium-on-non-fluid-port");

    /// All codes above, in order.
    pub const ALL: &[Code] = &[
        SYNTAX,
        IO,
        UNKNOWN_FIELD,
        MISSING_FIELD,
        DUPLICATE_KEY,
        WRONG_TYPE,
        TYPE_AND_FILE,
        NO_TYPE_OR_FILE,
        BAD_IDENTIFIER,
        BAD_PATH,
        BAD_KEYWORD,
        MISSING_FILE,
        INCLUDE_CYCLE,
        UNKNOWN_COMPONENT,
        SHORT_CONNECTION,
        DUPLICATE_PATH,
        UNKNOWN_SUBSYSTEM_PORT,
        UNKNOWN_SUBSYSTEM_PARAM,
        FIXED_WITHOUT_START,
        BAD_EXPERIMENT,
        BAD_EQUATION,
        BAD_DOMAIN,
        DUPLICATE_DECL,
        MEDIUM_ON_NON_FLUID,
    ];
}

/// One problem found in a model, pointing at source text.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// Error, warning or note.
    pub severity: Severity,
    /// Stable code.
    pub code: Code,
    /// One-line message, e.g. ``unknown field `paramz` in component `R1` ``.
    pub message: String,
    /// The main location.
    pub primary: Span,
    /// Short text shown under the primary span (e.g. `"unknown field"`); may be empty.
    pub primary_label: String,
    /// Secondary locations with their text (e.g. `"first defined here"`).
    pub labels: Vec<(Span, String)>,
    /// Netlist path of the element, e.g. `eng1.hpc.outlet` or `R1.params.R`.
    pub netlist_path: Option<String>,
    /// Suggestion, e.g. ``did you mean `params`?``.
    pub hint: Option<String>,
    /// Extra notes rendered as `= note: ...`.
    pub notes: Vec<String>,
}

impl Diagnostic {
    /// A new diagnostic with the given severity.
    pub fn new(severity: Severity, code: Code, message: impl Into<String>, primary: Span) -> Self {
        Diagnostic {
            severity,
            code,
            message: message.into(),
            primary,
            primary_label: String::new(),
            labels: Vec::new(),
            netlist_path: None,
            hint: None,
            notes: Vec::new(),
        }
    }

    /// A new error.
    pub fn error(code: Code, message: impl Into<String>, primary: Span) -> Self {
        Self::new(Severity::Error, code, message, primary)
    }

    /// A new warning.
    pub fn warning(code: Code, message: impl Into<String>, primary: Span) -> Self {
        Self::new(Severity::Warning, code, message, primary)
    }

    /// Sets the text under the primary span.
    pub fn with_primary_label(mut self, label: impl Into<String>) -> Self {
        self.primary_label = label.into();
        self
    }

    /// Adds a secondary label.
    pub fn with_label(mut self, span: Span, label: impl Into<String>) -> Self {
        self.labels.push((span, label.into()));
        self
    }

    /// Sets the netlist path.
    pub fn with_path(mut self, path: impl Into<String>) -> Self {
        let p = path.into();
        self.netlist_path = if p.is_empty() { None } else { Some(p) };
        self
    }

    /// Sets the hint.
    pub fn with_hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }

    /// Sets the hint if `hint` is `Some`.
    pub fn with_hint_opt(mut self, hint: Option<String>) -> Self {
        if hint.is_some() {
            self.hint = hint;
        }
        self
    }

    /// Adds a note.
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }

    /// True if this is an error.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// Renders in rustc style:
    ///
    /// ```text
    /// error[E0101]: unknown field `paramz` in component `R1`
    ///   --> models/examples/rc.ron:12:30
    ///    |
    /// 12 |         "R1": (type: "Resistor", paramz: { "R": "R" }),
    ///    |                                  ^^^^^^ unknown field
    ///    = path: R1
    ///    = hint: did you mean `params`? expected one of: type, file, ...
    /// ```
    pub fn render(&self, sources: &SourceMap) -> String {
        let mut lines: Vec<usize> = vec![sources.line_col(self.primary).0];
        for (s, _) in &self.labels {
            lines.push(sources.line_col(*s).0);
        }
        let width = lines.iter().map(|l| l.to_string().len()).max().unwrap_or(1);
        let pad = " ".repeat(width);
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{}[{}]: {}",
            self.severity.as_str(),
            self.code.id,
            self.message
        );
        if sources.get(self.primary.file).is_none() {
            // No source text (e.g. the root file could not be read): message and hints only.
            for n in &self.notes {
                let _ = writeln!(out, "{pad} = note: {n}");
            }
            if let Some(h) = &self.hint {
                let _ = writeln!(out, "{pad} = hint: {h}");
            }
            return out;
        }
        let _ = writeln!(out, "{pad}--> {}", sources.location(self.primary));
        let _ = writeln!(out, "{pad} |");
        // Group markers by (file, line); the primary's file comes first, in line order, with `...`
        // between non-adjacent lines; labels in other files follow under a `:::` header.
        let mut groups: Vec<(FileId, usize, Span, Vec<Marker>)> = Vec::new();
        let all = std::iter::once((self.primary, '^', self.primary_label.as_str()))
            .chain(self.labels.iter().map(|(s, l)| (*s, '-', l.as_str())));
        for (span, mark, label) in all {
            let line = sources.line_col(span).0;
            let m = Marker::new(sources, span, mark, label);
            match groups.iter_mut().find(|g| g.0 == span.file && g.1 == line) {
                Some(g) => g.3.push(m),
                None => groups.push((span.file, line, span, vec![m])),
            }
        }
        let pfile = self.primary.file;
        groups.sort_by_key(|g| {
            (
                g.0 != pfile,
                if g.0 == pfile { FileId(0) } else { g.0 },
                g.1,
            )
        });
        let mut prev: Option<(FileId, usize)> = None;
        for (file, line, span, markers) in groups {
            match prev {
                Some((pf, _)) if pf != file => {
                    let _ = writeln!(out, "{pad}::: {}", sources.location(span));
                    let _ = writeln!(out, "{pad} |");
                }
                Some((_, pl)) if line > pl + 1 => {
                    let _ = writeln!(out, "...");
                }
                _ => {}
            }
            snippet(&mut out, sources, span, markers, width);
            prev = Some((file, line));
        }
        if let Some(p) = &self.netlist_path {
            let _ = writeln!(out, "{pad} = path: {p}");
        }
        for n in &self.notes {
            let _ = writeln!(out, "{pad} = note: {n}");
        }
        if let Some(h) = &self.hint {
            let _ = writeln!(out, "{pad} = hint: {h}");
        }
        out
    }
}

/// One underline under a source line: 0-based start column (chars), width, mark, label.
struct Marker {
    col: usize,
    len: usize,
    mark: char,
    label: String,
}

impl Marker {
    fn new(sources: &SourceMap, span: Span, mark: char, label: &str) -> Self {
        let Some(f) = sources.get(span.file) else {
            return Marker {
                col: 0,
                len: 1,
                mark,
                label: label.to_string(),
            };
        };
        let (line, col) = f.line_col(span.start);
        let line_chars = f.line_text(line).chars().count();
        let (end_line, end_col) = f.line_col(span.end);
        let len = if end_line == line {
            end_col.saturating_sub(col)
        } else {
            (line_chars + 1).saturating_sub(col)
        }
        .max(1);
        Marker {
            col: col - 1,
            len,
            mark,
            label: label.to_string(),
        }
    }
}

/// Writes the source line of `span` and the markers under it (rustc style: the rightmost label
/// inline, the others hanging below on `|` stems).
fn snippet(
    out: &mut String,
    sources: &SourceMap,
    span: Span,
    mut markers: Vec<Marker>,
    width: usize,
) {
    let Some(f) = sources.get(span.file) else {
        return;
    };
    let (line, _) = f.line_col(span.start);
    let text = f.line_text(line);
    let shown: String = text
        .chars()
        .map(|c| if c == '\t' { ' ' } else { c })
        .collect();
    let _ = writeln!(out, "{line:>width$} | {shown}");
    let pad = " ".repeat(width);
    markers.sort_by_key(|m| (m.col, std::cmp::Reverse(m.len)));
    let mut row: Vec<char> = Vec::new();
    let put = |row: &mut Vec<char>, at: usize, c: char| {
        if row.len() <= at {
            row.resize(at + 1, ' ');
        }
        row[at] = c;
    };
    for m in &markers {
        for k in m.col..m.col + m.len {
            put(&mut row, k, m.mark);
        }
    }
    // the rightmost marker's label goes inline
    let mut hanging: Vec<&Marker> = Vec::new();
    let last = markers.len().saturating_sub(1);
    for (i, m) in markers.iter().enumerate() {
        if m.label.is_empty() {
            continue;
        }
        if i == last {
            let s: String = row.iter().collect();
            row = format!("{} {}", s.trim_end(), m.label).chars().collect();
        } else {
            hanging.push(m);
        }
    }
    let _ = writeln!(out, "{pad} | {}", row.iter().collect::<String>().trim_end());
    if hanging.is_empty() {
        return;
    }
    let stems = |upto: usize| {
        let mut r: Vec<char> = Vec::new();
        for m in hanging.iter().take(upto) {
            put(&mut r, m.col, '|');
        }
        r
    };
    let _ = writeln!(
        out,
        "{pad} | {}",
        stems(hanging.len()).iter().collect::<String>().trim_end()
    );
    for i in (0..hanging.len()).rev() {
        let mut r = stems(i);
        let m = hanging[i];
        if r.len() < m.col {
            r.resize(m.col, ' ');
        }
        r.truncate(m.col);
        r.extend(m.label.chars());
        let _ = writeln!(out, "{pad} | {}", r.iter().collect::<String>().trim_end());
    }
}

impl std::fmt::Display for Severity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One-line form without source text: ``error[E0101]: unknown field `x` in component `R1` (at R1)``.
/// Use [`Diagnostic::render`] for the full form.
impl std::fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}[{}]: {}", self.severity, self.code.id, self.message)?;
        if let Some(p) = &self.netlist_path {
            write!(f, " (at {p})")?;
        }
        Ok(())
    }
}

/// True if any diagnostic is an error.
pub fn has_errors(diags: &[Diagnostic]) -> bool {
    diags.iter().any(Diagnostic::is_error)
}

/// Renders many diagnostics, separated by blank lines.
pub fn render_all(diags: &[Diagnostic], sources: &SourceMap) -> String {
    diags
        .iter()
        .map(|d| d.render(sources))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Levenshtein edit distance between two strings (by characters).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            cur[j] = (prev[j] + 1).min(cur[j - 1] + 1).min(prev[j - 1] + cost);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The candidate closest to `name` by edit distance (case-insensitive matches win), if it is close
/// enough to be a plausible typo (distance <= max(1, len/3)).
pub fn did_you_mean<I, S>(name: &str, candidates: I) -> Option<String>
where
    I: IntoIterator<Item = S>,
    S: AsRef<str>,
{
    let lower = name.to_lowercase();
    let mut best: Option<(usize, String)> = None;
    for c in candidates {
        let c = c.as_ref();
        if c == name {
            continue;
        }
        let d = if c.to_lowercase() == lower {
            0
        } else {
            edit_distance(name, c)
        };
        if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
            best = Some((d, c.to_string()));
        }
    }
    let limit = (name.chars().count() / 3).max(1);
    best.filter(|(d, _)| *d <= limit).map(|(_, c)| c)
}

/// Formats ``did you mean `x`?`` for [`did_you_mean`]'s result, if any.
pub fn did_you_mean_hint<I, S>(name: &str, candidates: I) -> Option<String>
where
    I: IntoIterator<Item = S>,
    S: AsRef<str>,
{
    did_you_mean(name, candidates).map(|c| format!("did you mean `{c}`?"))
}

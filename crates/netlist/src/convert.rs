//! Conversion of the spanned value tree into the typed schema, with local checks.

use crate::diag::{codes, did_you_mean, Code, Diagnostic};
use crate::fast::{self, Scratch};
use crate::schema::*;
use crate::span::{FileId, Span, Spanned};
use crate::syntax::{Opening, SField, SKind, SVal, Sink};
use rustc_hash::{FxHashMap, FxHashSet};
use std::borrow::Cow;
use std::fmt;

/// A lazily formatted description or netlist path (see [`Join`]).
trait Txt: fmt::Display + Copy {}
impl<T: fmt::Display + Copy> Txt for T {}

/// Fields of `Model(...)`.
pub const MODEL_FIELDS: &[&str] = &[
    "doc",
    "parameters",
    "components",
    "connections",
    "ports",
    "types",
    "functions",
    "initial_equations",
    "steady_state",
    "experiment",
];
/// Fields of a component.
pub const COMPONENT_FIELDS: &[&str] = &[
    "type",
    "file",
    "params",
    "start",
    "fixed",
    "state_select",
    "doc",
];
/// Fields of a user-defined type.
pub const TYPE_FIELDS: &[&str] = &[
    "doc",
    "ports",
    "parameters",
    "variables",
    "equations",
    "initial_equations",
];
/// Fields of a function (`functions:` entry).
pub const FUNCTION_FIELDS: &[&str] = &["doc", "inputs", "intermediates", "output"];
/// Fields of a user-type port.
pub const PORT_FIELDS: &[&str] = &["domain", "medium", "doc"];
/// Fields of a user-type parameter.
pub const PARAM_FIELDS: &[&str] = &["default", "unit", "min", "max", "doc"];
/// Fields of a user-type variable.
pub const VAR_FIELDS: &[&str] = &[
    "start",
    "unit",
    "fixed",
    "state_select",
    "nominal",
    "min",
    "max",
    "doc",
];
/// Fields of `experiment`.
pub const EXPERIMENT_FIELDS: &[&str] = &[
    "start_time",
    "stop_time",
    "rtol",
    "atol",
    "output_interval",
    "max_step",
    "solver",
];

/// True if `s` is an identifier `[A-Za-z_][A-Za-z0-9_]*`.
pub fn is_identifier(s: &str) -> bool {
    // Bytes, not characters: every byte of an identifier is ASCII.
    let b = s.as_bytes();
    matches!(b.first(), Some(f) if f.is_ascii_alphabetic() || *f == b'_')
        && b[1..]
            .iter()
            .all(|c| c.is_ascii_alphanumeric() || *c == b'_')
}

/// Parses a port path `a.b[2].c` into segments, or returns (byte offset, message) of the problem.
pub fn parse_path(s: &str) -> Result<Vec<PathSegment>, (usize, String)> {
    let mut segs = Vec::new();
    path_segments(s, |seg| segs.push(seg))?;
    Ok(segs)
}

/// [`parse_path`] into the segments a [`PortPath`] keeps.
pub(crate) fn parse_segments(s: &str) -> Result<Segments, (usize, String)> {
    let mut segs = Segments::default();
    path_segments(s, |seg| segs.push(seg))?;
    // The netlist keeps them: no spare room (more than two are rare).
    segs.shrink_to_fit();
    Ok(segs)
}

/// The segments of the port path `s`, in order, to `push`; or (byte offset, message) of the
/// first problem.
fn path_segments(s: &str, mut push: impl FnMut(PathSegment)) -> Result<(), (usize, String)> {
    let b = s.as_bytes();
    let mut i = 0;
    if s.is_empty() {
        return Err((0, "empty path".into()));
    }
    // Segment ranges are kept as `u32`.
    if u32::try_from(s.len()).is_err() {
        return Err((0, "path too long".into()));
    }
    loop {
        let start = i;
        if i >= b.len() || !(b[i].is_ascii_alphabetic() || b[i] == b'_') {
            let msg = if i >= b.len() {
                "expected an identifier after `.`".to_string()
            } else {
                format!(
                    "expected an identifier, found `{}`",
                    s[i..].chars().next().unwrap_or(' ')
                )
            };
            return Err((i, msg));
        }
        while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
            i += 1;
        }
        let name_len = i - start;
        let mut indices = Vec::new();
        while i < b.len() && b[i] == b'[' {
            let ds = i + 1;
            let mut j = ds;
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
            if j == ds || j >= b.len() || b[j] != b']' {
                return Err((i, "expected `[<integer>]`".into()));
            }
            indices.push(
                s[ds..j]
                    .parse()
                    .map_err(|_| (ds, "index too large".to_string()))?,
            );
            i = j + 1;
        }
        // In range: the whole text's length fits (checked above).
        push(PathSegment {
            indices: Indices::from(indices),
            range: start as u32..i as u32,
            name_len: name_len as u32,
        });
        if i == b.len() {
            return Ok(());
        }
        if b[i] != b'.' {
            return Err((
                i,
                format!(
                    "expected `.` or end of path, found `{}`",
                    s[i..].chars().next().unwrap_or(' ')
                ),
            ));
        }
        i += 1;
    }
}

/// Counts top-level `=` signs in an equation (ignoring `==`, `<=`, `>=`, `!=` and anything inside
/// parentheses/brackets) and returns their byte offsets.
pub fn top_level_equals(s: &str) -> Vec<usize> {
    let b = s.as_bytes();
    let mut depth = 0i32;
    let mut out = Vec::new();
    for i in 0..b.len() {
        match b[i] {
            b'(' | b'[' | b'{' => depth += 1,
            b')' | b']' | b'}' => depth -= 1,
            b'=' if depth == 0 => {
                let prev = if i > 0 { b[i - 1] } else { b' ' };
                let next = b.get(i + 1).copied().unwrap_or(b' ');
                if next != b'=' && !matches!(prev, b'=' | b'<' | b'>' | b'!' | b':') {
                    out.push(i);
                }
            }
            _ => {}
        }
    }
    out
}

pub(crate) struct Ctx<'a> {
    pub src: &'a str,
    pub file: FileId,
    pub prefix: String,
    pub diags: Vec<Diagnostic>,
    /// Connection sets with malformed entries (no further "too short" error for them).
    pub bad_conns: Vec<usize>,
}

fn join(a: &str, b: &str) -> String {
    match (a.is_empty(), b.is_empty()) {
        (true, _) => b.to_string(),
        (_, true) => a.to_string(),
        _ => format!("{a}.{b}"),
    }
}

// Descriptions and netlist paths of the things being converted are passed as `impl Display`
// and formatted only when a diagnostic is emitted: building them eagerly (several `format!`s
// per component and connection) was a large part of loading a big model.

/// Displays like [`join`]`(a, b)`.
#[derive(Clone, Copy)]
struct Join<'s>(&'s str, &'s str);

impl fmt::Display for Join<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.0.is_empty(), self.1.is_empty()) {
            (true, _) => f.write_str(self.1),
            (_, true) => f.write_str(self.0),
            _ => write!(f, "{}.{}", self.0, self.1),
        }
    }
}

/// Displays as ``{0} `{1}` ``, e.g. ``component `R1` ``.
#[derive(Clone, Copy)]
struct Named<'s>(&'static str, &'s str);

impl fmt::Display for Named<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} `{}`", self.0, self.1)
    }
}

/// Displays as `{0}[{1}]`, e.g. `connections[3]`.
#[derive(Clone, Copy)]
struct Indexed<'s>(&'s str, usize);

impl fmt::Display for Indexed<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}[{}]", self.0, self.1)
    }
}

/// Maps with at most this many entries are checked for duplicate keys by a linear scan (no
/// hash map to allocate for the many one-entry `params` maps).
const LINEAR_MAP: usize = 8;

/// The number of entries of `v` if it is a map (accepted or not), else 0.
fn map_len(v: &SVal) -> usize {
    match &v.kind {
        SKind::Map(items) => items.len(),
        _ => 0,
    }
}

/// The most fields any struct of the schema allows (see [`Known`]).
const MAX_FIELDS: usize = 10;

const _: () = {
    let lists = [
        MODEL_FIELDS,
        COMPONENT_FIELDS,
        TYPE_FIELDS,
        FUNCTION_FIELDS,
        PORT_FIELDS,
        PARAM_FIELDS,
        VAR_FIELDS,
        EXPERIMENT_FIELDS,
    ];
    let mut i = 0;
    while i < lists.len() {
        assert!(lists[i].len() <= MAX_FIELDS);
        i += 1;
    }
};

/// The known fields of a struct in file order, as [`Ctx::fields`] returns them: at most one per
/// allowed name, so they fit in an array (no vector to allocate per component).
#[derive(Clone, Copy)]
struct Known<'v, 't> {
    fields: [Option<&'v SField<'t>>; MAX_FIELDS],
    len: usize,
}

impl<'v, 't> IntoIterator for Known<'v, 't> {
    type Item = &'v SField<'t>;
    type IntoIter = std::iter::Flatten<std::array::IntoIter<Option<&'v SField<'t>>, MAX_FIELDS>>;

    fn into_iter(self) -> Self::IntoIter {
        self.fields.into_iter().flatten()
    }
}

impl<'v, 't> IntoIterator for &Known<'v, 't> {
    type Item = &'v SField<'t>;
    type IntoIter = std::iter::Flatten<std::array::IntoIter<Option<&'v SField<'t>>, MAX_FIELDS>>;

    fn into_iter(self) -> Self::IntoIter {
        (*self).into_iter()
    }
}

/// Unwraps `Some(x)`; `None` becomes absent.
fn unwrap_option<'v, 'a>(v: &'v SVal<'a>) -> Option<&'v SVal<'a>> {
    match &v.kind {
        SKind::Ident("None") => None,
        SKind::Tuple(Some(("Some", _)), items) if items.len() == 1 => Some(&items[0]),
        _ => Some(v),
    }
}

impl<'a> Ctx<'a> {
    fn path(&self, local: impl fmt::Display) -> String {
        join(&self.prefix, &local.to_string())
    }

    fn emit(
        &mut self,
        code: Code,
        msg: impl Into<String>,
        span: Span,
        label: &str,
        local_path: impl fmt::Display,
    ) -> &mut Diagnostic {
        let d = Diagnostic::error(code, msg, span)
            .with_primary_label(label)
            .with_path(self.path(local_path));
        self.diags.push(d);
        self.diags.last_mut().expect("just pushed")
    }

    fn wrong_type(&mut self, v: &SVal, expected: &str, what: impl Txt, path: impl Txt) {
        let d = self.emit(
            codes::WRONG_TYPE,
            format!(
                "expected {expected} for {what}, found {}",
                v.kind.describe()
            ),
            v.span,
            &format!("expected {expected}"),
            path,
        );
        let _ = d;
    }

    /// Checks a struct's fields: unknown and duplicate fields are reported; returns the known ones.
    fn fields<'v, 't>(
        &mut self,
        v: &'v SVal<'t>,
        what: impl Txt,
        path: impl Txt,
        allowed: &[&str],
        struct_name: Option<&str>,
    ) -> Option<Known<'v, 't>> {
        let SKind::Struct(name, fields) = &v.kind else {
            let exp = match struct_name {
                Some(n) => format!("a struct `{n}(...)`"),
                None => "a struct `(...)`".to_string(),
            };
            self.wrong_type(v, &exp, what, path);
            return None;
        };
        if let (Some((n, nspan)), Some(exp)) = (name, struct_name) {
            if *n != exp {
                self.emit(
                    codes::WRONG_TYPE,
                    format!("expected `{exp}(...)`, found `{n}(...)`"),
                    *nspan,
                    &format!("expected `{exp}`"),
                    path,
                );
            }
        }
        let mut out = Known {
            fields: [None; MAX_FIELDS],
            len: 0,
        };
        for f in fields {
            if !allowed.contains(&f.name) {
                let mut hint = String::new();
                if let Some(c) = did_you_mean(f.name, allowed) {
                    hint = format!("did you mean `{c}`? ");
                }
                hint.push_str(&format!("expected one of: {}", allowed.join(", ")));
                self.emit(
                    codes::UNKNOWN_FIELD,
                    format!("unknown field `{}` in {what}", f.name),
                    f.name_span,
                    "unknown field",
                    path,
                )
                .hint = Some(hint);
                continue;
            }
            if let Some(prev) = out.into_iter().find(|p| p.name == f.name) {
                let ps = prev.name_span;
                self.emit(
                    codes::DUPLICATE_KEY,
                    format!("field `{}` given twice in {what}", f.name),
                    f.name_span,
                    "duplicate field",
                    path,
                )
                .labels
                .push((ps, "first given here".into()));
                continue;
            }
            // Known fields are distinct and allowed: there are at most `allowed.len()`.
            out.fields[out.len] = Some(f);
            out.len += 1;
        }
        Some(out)
    }

    fn string(&mut self, v: &SVal, what: impl Txt, path: impl Txt) -> Option<Spanned<String>> {
        match &v.kind {
            SKind::Str(s) => Some(Spanned::new(s.to_string(), v.span)),
            _ => {
                self.wrong_type(v, "a string", what, path);
                None
            }
        }
    }

    fn number(&mut self, v: &SVal, what: impl Txt, path: impl Txt) -> Option<Spanned<f64>> {
        match &v.kind {
            SKind::Num(n) => Some(Spanned::new(*n, v.span)),
            _ => {
                self.wrong_type(v, "a number", what, path);
                None
            }
        }
    }

    fn boolean(&mut self, v: &SVal, what: impl Txt, path: impl Txt) -> Option<Spanned<bool>> {
        match &v.kind {
            SKind::Bool(b) => Some(Spanned::new(*b, v.span)),
            _ => {
                self.wrong_type(v, "`true` or `false`", what, path);
                None
            }
        }
    }

    fn value(&mut self, v: &SVal, what: impl Txt, path: impl Txt) -> Option<Value> {
        let kind = match &v.kind {
            SKind::Num(n) => ValueKind::Number(*n),
            SKind::Bool(b) => ValueKind::Bool(*b),
            SKind::Str(s) => ValueKind::Str(s.to_string()),
            SKind::List(items) => {
                let mut out = Vec::with_capacity(items.len());
                for it in items {
                    out.push(self.value(it, what, path)?);
                }
                ValueKind::List(out)
            }
            _ => {
                self.wrong_type(v, "a number, expression string, bool or list", what, path);
                return None;
            }
        };
        Some(Value { kind, span: v.span })
    }

    fn list<'v, 't>(&mut self, v: &'v SVal<'t>, what: impl Txt, path: impl Txt) -> &'v [SVal<'t>] {
        match &v.kind {
            SKind::List(items) => items,
            _ => {
                self.wrong_type(v, "a list `[...]`", what, path);
                &[]
            }
        }
    }

    /// A map with string keys; reports non-string and duplicate keys.
    fn map<'v, 't>(
        &mut self,
        v: &'v SVal<'t>,
        what: impl Txt,
        path: impl Txt,
    ) -> Vec<(Name, &'v SVal<'t>)> {
        let mut out = Vec::with_capacity(map_len(v));
        self.map_each(v, what, path, |_, k, val| out.push((k, val)));
        out
    }

    /// [`Ctx::map`] handing each accepted entry to `f` (in order) instead of collecting them:
    /// the many small maps of components then need no vector of their own.
    fn map_each<'v, 't>(
        &mut self,
        v: &'v SVal<'t>,
        what: impl Txt,
        path: impl Txt,
        mut f: impl FnMut(&mut Self, Name, &'v SVal<'t>),
    ) {
        let SKind::Map(items) = &v.kind else {
            self.wrong_type(v, "a map `{...}`", what, path);
            return;
        };
        // The first span of each key accepted so far: in a small array for small maps (no
        // hash map to allocate for the many one-entry `params` maps), else hashed (a linear
        // search per key made large maps quadratic).
        let mut few: [(&str, Span); LINEAR_MAP] = [("", Span::default()); LINEAR_MAP];
        let mut n_few = 0;
        let mut first: FxHashMap<&str, Span> = FxHashMap::default();
        if items.len() > LINEAR_MAP {
            first.reserve(items.len());
        }
        for (k, val) in items {
            let key: &str = match &k.kind {
                SKind::Str(s) => s,
                SKind::Ident(s) => {
                    self.emit(
                        codes::WRONG_TYPE,
                        format!("map keys in {what} must be quoted strings"),
                        k.span,
                        "expected a string",
                        path,
                    )
                    .hint = Some(format!("write \"{s}\""));
                    continue;
                }
                _ => {
                    self.wrong_type(k, "a string key", what, path);
                    continue;
                }
            };
            let prev = if items.len() > LINEAR_MAP {
                first.get(key).copied()
            } else {
                few[..n_few]
                    .iter()
                    .find(|(n, _)| *n == key)
                    .map(|&(_, s)| s)
            };
            if let Some(ps) = prev {
                self.emit(
                    codes::DUPLICATE_KEY,
                    format!("duplicate key `{key}` in {what}"),
                    k.span,
                    "duplicate key",
                    join(&path.to_string(), key),
                )
                .labels
                .push((ps, "first defined here".into()));
                continue;
            }
            if items.len() > LINEAR_MAP {
                first.insert(key, k.span);
            } else {
                few[n_few] = (key, k.span);
                n_few += 1;
            }
            f(self, Spanned::new(key.to_string(), k.span), val);
        }
    }

    fn check_ident(&mut self, name: &Name, what: &str, path: impl Txt) {
        if !is_identifier(&name.value) {
            let fixed: String = name
                .value
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .collect();
            let fixed = if fixed.starts_with(|c: char| c.is_ascii_digit()) || fixed.is_empty() {
                format!("_{fixed}")
            } else {
                fixed
            };
            self.emit(
                codes::BAD_IDENTIFIER,
                format!("{what} name `{}` is not an identifier", name.value),
                name.span,
                "not an identifier",
                path,
            )
            .hint = Some(format!(
                "names must match [A-Za-z_][A-Za-z0-9_]*, e.g. `{fixed}`"
            ));
        }
    }

    fn port_path(&mut self, s: Spanned<String>, path: impl Txt) -> PortPath {
        let segments = match parse_segments(&s.value) {
            Ok(segs) => segs,
            Err((_off, msg)) => {
                self.emit(codes::BAD_PATH, format!("malformed path `{}`: {msg}", s.value), s.span, "malformed path", path)
                    .hint = Some("paths are dot-separated identifiers with optional indices, e.g. `R1.p` or `hx.node[2].T`".into());
                Segments::default()
            }
        };
        PortPath {
            text: PathText::from(s.value),
            span: s.span,
            segments,
            component: None,
        }
    }

    fn doc(&mut self, v: &SVal, path: impl Txt) -> Option<Spanned<String>> {
        self.string(v, "`doc`", path)
    }

    fn equations(&mut self, v: &SVal, what: impl Txt, path: impl Txt) -> Vec<Equation> {
        let mut out = Vec::new();
        for (i, e) in self.list(v, what, path).iter().enumerate() {
            let p = format!("{path}[{i}]");
            let Some(s) = self.string(e, "an equation", &p) else {
                continue;
            };
            let eqs = top_level_equals(&s.value);
            if eqs.len() != 1 {
                let msg = if eqs.is_empty() {
                    format!("equation `{}` has no top-level `=`", s.value)
                } else {
                    format!(
                        "equation `{}` has {} top-level `=` signs",
                        s.value,
                        eqs.len()
                    )
                };
                self.emit(
                    codes::BAD_EQUATION,
                    msg,
                    s.span,
                    "expected exactly one `=`",
                    &p,
                )
                .hint = Some("write equations as `lhs = rhs`, e.g. \"der(x) = v\"".into());
            }
            out.push(Equation {
                text: s.value,
                span: s.span,
            });
        }
        out
    }

    fn state_select(&mut self, v: &SVal, path: impl Txt) -> Option<Spanned<StateSelect>> {
        let s = self.string(v, "`state_select`", path)?;
        match StateSelect::parse(&s.value) {
            Some(ss) => Some(Spanned::new(ss, s.span)),
            None => {
                let mut hint = did_you_mean(&s.value, StateSelect::NAMES)
                    .map(|c| format!("did you mean `{c}`? "))
                    .unwrap_or_default();
                hint.push_str(&format!(
                    "expected one of: {}",
                    StateSelect::NAMES.join(", ")
                ));
                self.emit(
                    codes::BAD_KEYWORD,
                    format!("invalid state_select `{}`", s.value),
                    s.span,
                    "unknown keyword",
                    path,
                )
                .hint = Some(hint);
                None
            }
        }
    }

    // ---------------------------------------------------------------------------------------

    /// Converts the root value `v` into a model file; `m` holds what a [`ModelSink`] already
    /// converted while `v` was parsed (the corresponding fields of `v` are empty).
    pub fn model(&mut self, v: &SVal, mut m: ModelFile) -> ModelFile {
        m.span = v.span;
        m.instance_path = self.prefix.clone();
        let Some(fields) = self.fields(v, "the model", "", MODEL_FIELDS, Some("Model")) else {
            return m;
        };
        let mut exposed_raw: Vec<(Name, Spanned<String>)> = Vec::new();
        for f in &fields {
            let Some(val) = unwrap_option(&f.value) else {
                continue;
            };
            match f.name {
                "doc" => m.doc = self.doc(val, ""),
                "parameters" => {
                    for (k, pv) in self.map(val, "`parameters`", "") {
                        self.check_ident(&k, "parameter", k.value.as_str());
                        let p = k.value.as_str();
                        if let Some(value) = self.value(pv, Named("parameter", p), p) {
                            m.parameters.push(Parameter { name: k, value });
                        }
                    }
                }
                "components" => {
                    let entries = self.map(val, "`components`", "");
                    m.components.reserve(entries.len());
                    for (k, cv) in entries {
                        self.component_entry(&mut m, k, cv);
                    }
                }
                "connections" => {
                    let sets = self.list(val, "`connections`", "connections");
                    m.connections.reserve(sets.len());
                    for cv in sets {
                        self.connection_set(&mut m, cv);
                    }
                }
                "ports" => {
                    for (k, pv) in self.map(val, "`ports`", "ports") {
                        self.check_ident(&k, "port", k.value.as_str());
                        if let Some(s) = self.string(pv, "a port target path", k.value.as_str()) {
                            exposed_raw.push((k, s));
                        }
                    }
                }
                "types" => {
                    for (k, tv) in self.map(val, "`types`", "types") {
                        self.check_ident(&k, "type", &format!("types.{}", k.value));
                        if let Some(t) = self.user_type(k, tv) {
                            m.types.push(t);
                        }
                    }
                }
                "functions" => {
                    for (k, fv) in self.map(val, "`functions`", "functions") {
                        self.check_ident(&k, "function", &format!("functions.{}", k.value));
                        if let Some(f) = self.function(k, fv) {
                            m.functions.push(f);
                        }
                    }
                }
                "initial_equations" => {
                    m.initial_equations =
                        self.equations(val, "`initial_equations`", "initial_equations")
                }
                "steady_state" => {
                    for sv in self.list(val, "`steady_state`", "steady_state") {
                        if let Some(s) = self.string(sv, "a steady-state path", "steady_state") {
                            m.steady_state.push(s);
                        }
                    }
                }
                "experiment" => m.experiment = self.experiment(val),
                _ => {}
            }
        }
        for (name, target) in exposed_raw {
            let target = self.port_path(target, name.value.as_str());
            m.ports.push(PortAlias { name, target });
        }
        self.check_model(&mut m);
        m
    }

    /// One entry of `components` (its key already checked).
    fn component_entry(&mut self, m: &mut ModelFile, k: Name, cv: &SVal) {
        self.check_ident(&k, "component", k.value.as_str());
        if let Some(c) = self.component(k, cv) {
            m.components.push(c);
        }
    }

    /// One item of `connections`: a connection set.
    fn connection_set(&mut self, m: &mut ModelFile, cv: &SVal) {
        let i = m.connections.len();
        let p = Indexed("connections", i);
        let before = self.diags.len();
        let items = self.list(cv, "a connection set", p);
        let mut paths = Vec::with_capacity(items.len());
        for pv in items {
            if let Some(s) = self.string(pv, "a port path", p) {
                paths.push(self.port_path(s, p));
            }
        }
        if self.diags.len() > before {
            // already reported; don't also complain that the set is too short
            self.bad_conns.push(i);
        }
        m.connections.push(Connection {
            span: cv.span,
            paths,
        });
    }

    /// The key check of [`Ctx::map`] for one entry of a streamed map; `first` holds the span of
    /// the first occurrence of every key accepted so far.
    fn streamed_key<'t>(
        &mut self,
        first: &mut FxHashMap<Cow<'t, str>, Span>,
        k: SVal<'t>,
        what: impl Txt,
        path: impl Txt,
    ) -> Option<Name> {
        let span = k.span;
        let key = match k.kind {
            SKind::Str(s) => s,
            SKind::Ident(s) => {
                self.emit(
                    codes::WRONG_TYPE,
                    format!("map keys in {what} must be quoted strings"),
                    span,
                    "expected a string",
                    path,
                )
                .hint = Some(format!("write \"{s}\""));
                return None;
            }
            kind => {
                self.wrong_type(&SVal { kind, span }, "a string key", what, path);
                return None;
            }
        };
        // One probe per key (a lookup and then an insert probed the map twice; with 2e5
        // components each probe misses the cache).
        match first.entry(key) {
            std::collections::hash_map::Entry::Occupied(e) => {
                let ps = *e.get();
                let key = e.key();
                self.emit(
                    codes::DUPLICATE_KEY,
                    format!("duplicate key `{key}` in {what}"),
                    span,
                    "duplicate key",
                    join(&path.to_string(), key),
                )
                .labels
                .push((ps, "first defined here".into()));
                None
            }
            std::collections::hash_map::Entry::Vacant(e) => {
                let name = Spanned::new(e.key().to_string(), span);
                e.insert(span);
                Some(name)
            }
        }
    }

    fn component(&mut self, name: Name, v: &SVal) -> Option<Component> {
        // `name` moves into the component at the end; until then its text is borrowed for the
        // lazily built descriptions and paths.
        let cname = name.value.as_str();
        let what = Named("component", cname);
        let fields = self.fields(v, what, cname, COMPONENT_FIELDS, None)?;
        // Collected in vectors, kept as boxed slices (see `Component`).
        let (mut params, mut start, mut fixed, mut state_select) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut kind, mut doc) = (None, None);
        let mut ty: Option<(Span, Spanned<String>)> = None;
        let mut file: Option<(Span, Spanned<String>)> = None;
        for f in &fields {
            let Some(val) = unwrap_option(&f.value) else {
                continue;
            };
            match f.name {
                "type" => ty = self.string(val, "`type`", cname).map(|s| (f.name_span, s)),
                "file" => file = self.string(val, "`file`", cname).map(|s| (f.name_span, s)),
                "params" => {
                    // Exact capacity (for a well-formed map): the netlist keeps these vectors.
                    params = Vec::with_capacity(map_len(val));
                    self.map_each(
                        val,
                        format_args!("`params` of {what}"),
                        cname,
                        |ctx, k, pv| {
                            let p = Join(cname, &k.value);
                            ctx.check_ident(&k, "parameter", p);
                            if let Some(value) = ctx.value(pv, Named("parameter", &k.value), p) {
                                params.push(Binding { name: k, value });
                            }
                        },
                    );
                }
                "start" => {
                    start = Vec::with_capacity(map_len(val));
                    self.map_each(
                        val,
                        format_args!("`start` of {what}"),
                        cname,
                        |ctx, k, pv| {
                            let p = Join(cname, &k.value);
                            // An identifier is always a valid path: skip building its segments.
                            if !is_identifier(&k.value) && parse_path(&k.value).is_err() {
                                ctx.check_ident(&k, "variable", p);
                            }
                            if let Some(value) = ctx.value(pv, Named("start value of", &k.value), p)
                            {
                                start.push(Binding { name: k, value });
                            }
                        },
                    );
                }
                "fixed" => {
                    let items = self.list(val, format_args!("`fixed` of {what}"), cname);
                    fixed = Vec::with_capacity(items.len());
                    for fv in items {
                        if let Some(s) = self.string(fv, "a variable name", cname) {
                            fixed.push(s);
                        }
                    }
                }
                "state_select" => {
                    self.map_each(
                        val,
                        format_args!("`state_select` of {what}"),
                        cname,
                        |ctx, k, sv| {
                            let p = Join(cname, &k.value);
                            if let Some(ss) = ctx.state_select(sv, p) {
                                state_select.push((k, ss));
                            }
                        },
                    );
                }
                "doc" => doc = self.doc(val, cname),
                _ => {}
            }
        }
        match (ty, file) {
            (Some((_, t)), None) => kind = Some(ComponentKind::Type(t)),
            (None, Some((_, p))) => {
                kind = Some(ComponentKind::File {
                    path: p,
                    file: None,
                })
            }
            (Some((ts, _)), Some((fs, _))) => {
                self.emit(
                    codes::TYPE_AND_FILE,
                    format!("{what} has both `type` and `file`"),
                    fs,
                    "`file` given here",
                    cname,
                )
                .labels
                .push((ts, "`type` given here".into()));
                if let Some(d) = self.diags.last_mut() {
                    d.hint = Some("a component is either a library/user type (`type`) or a subsystem file (`file`); remove one".into());
                }
            }
            (None, None) => {
                self.emit(codes::NO_TYPE_OR_FILE, format!("{what} has neither `type` nor `file`"), name.span, "", cname)
                    .hint = Some("add `type: \"Resistor\"` (a library or user type) or `file: \"sub.ron\"` (a subsystem)".into());
            }
        }
        // fixed names must have a start value
        for fx in &fixed {
            if !start.iter().any(|b| b.name.value == fx.value) {
                let cands: Vec<&str> = start.iter().map(|b| b.name.value.as_str()).collect();
                let hint = match did_you_mean(&fx.value, &cands) {
                    Some(s) => format!(
                        "did you mean `{s}`? or add `start: {{ \"{}\": ... }}`",
                        fx.value
                    ),
                    None => format!("add a start value: `start: {{ \"{}\": 0.0 }}`", fx.value),
                };
                self.emit(
                    codes::FIXED_WITHOUT_START,
                    format!("`{}` is fixed but has no start value in {what}", fx.value),
                    fx.span,
                    "no start value",
                    Join(cname, &fx.value),
                )
                .hint = Some(hint);
            }
        }
        Some(Component {
            name,
            span: v.span,
            kind,
            params: params.into_boxed_slice(),
            start: start.into_boxed_slice(),
            fixed: fixed.into_boxed_slice(),
            state_select: state_select.into_boxed_slice(),
            doc: doc.map(Box::new),
        })
    }

    fn function(&mut self, name: Name, v: &SVal) -> Option<FunctionDef> {
        let fp = format!("functions.{}", name.value);
        let what = format!("function `{}`", name.value);
        let fields = self.fields(v, &what, &fp, FUNCTION_FIELDS, None)?;
        let mut f = FunctionDef {
            name,
            span: v.span,
            doc: None,
            inputs: Vec::new(),
            intermediates: Vec::new(),
            output: None,
        };
        for fld in &fields {
            let Some(val) = unwrap_option(&fld.value) else {
                continue;
            };
            match fld.name {
                "doc" => f.doc = self.doc(val, &fp),
                "inputs" => {
                    for iv in self.list(val, &format!("`inputs` of {what}"), &fp) {
                        if let Some(s) = self.string(iv, "an input name", &fp) {
                            self.check_ident(&s, "input", &fp);
                            f.inputs.push(s);
                        }
                    }
                }
                "intermediates" => {
                    for (k, ev) in self.map(val, &format!("`intermediates` of {what}"), &fp) {
                        let p = join(&fp, &k.value);
                        self.check_ident(&k, "intermediate", &p);
                        if let Some(s) = self.string(ev, "an expression", &p) {
                            f.intermediates.push((k, s));
                        }
                    }
                }
                "output" => f.output = self.string(val, "an expression", &fp),
                _ => {}
            }
        }
        if f.output.is_none() {
            self.emit(
                codes::MISSING_FIELD,
                format!("{what} has no `output`"),
                f.name.span,
                "missing `output`",
                &fp,
            )
            .hint = Some("add `output: \"<expression of the inputs>\"`".into());
        }
        // One namespace for inputs and intermediates: a repeated name would shadow silently.
        let mut seen: Vec<(&str, Span)> = Vec::new();
        let mut dups = Vec::new();
        let names = f
            .inputs
            .iter()
            .chain(f.intermediates.iter().map(|(n, _)| n));
        for n in names {
            match seen.iter().find(|(x, _)| *x == n.value) {
                Some(&(_, first)) => dups.push((n.clone(), first)),
                None => seen.push((&n.value, n.span)),
            }
        }
        for (n, first) in dups {
            self.emit(
                codes::DUPLICATE_DECL,
                format!("`{}` is declared twice in {what}", n.value),
                n.span,
                "declared again here",
                &fp,
            )
            .labels
            .push((first, "first declared here".to_string()));
        }
        Some(f)
    }

    fn user_type(&mut self, name: Name, v: &SVal) -> Option<UserType> {
        let tname = name.value.clone();
        let tp = format!("types.{tname}");
        let what = format!("user type `{tname}`");
        let fields = self.fields(v, &what, &tp, TYPE_FIELDS, None)?;
        let mut t = UserType {
            name,
            span: v.span,
            doc: None,
            ports: Vec::new(),
            parameters: Vec::new(),
            variables: Vec::new(),
            equations: Vec::new(),
            initial_equations: Vec::new(),
        };
        for f in &fields {
            let Some(val) = unwrap_option(&f.value) else {
                continue;
            };
            match f.name {
                "doc" => t.doc = self.doc(val, &tp),
                "ports" => {
                    for (k, pv) in self.map(val, &format!("`ports` of {what}"), &tp) {
                        let p = join(&tp, &k.value);
                        self.check_ident(&k, "port", &p);
                        if let Some(pd) = self.port_decl(k, pv, &p) {
                            t.ports.push(pd);
                        }
                    }
                }
                "parameters" => {
                    for (k, pv) in self.map(val, &format!("`parameters` of {what}"), &tp) {
                        let p = join(&tp, &k.value);
                        self.check_ident(&k, "parameter", &p);
                        let pwhat = format!("parameter `{}`", k.value);
                        let Some(fs) = self.fields(pv, &pwhat, &p, PARAM_FIELDS, None) else {
                            continue;
                        };
                        let mut d = ParamDecl {
                            name: k,
                            span: pv.span,
                            default: None,
                            unit: None,
                            min: None,
                            max: None,
                            doc: None,
                        };
                        for f in fs {
                            let Some(val) = unwrap_option(&f.value) else {
                                continue;
                            };
                            match f.name {
                                "default" => d.default = self.value(val, "`default`", &p),
                                "unit" => d.unit = self.string(val, "`unit`", &p),
                                "min" => d.min = self.value(val, "`min`", &p),
                                "max" => d.max = self.value(val, "`max`", &p),
                                "doc" => d.doc = self.doc(val, &p),
                                _ => {}
                            }
                        }
                        t.parameters.push(d);
                    }
                }
                "variables" => {
                    for (k, vv) in self.map(val, &format!("`variables` of {what}"), &tp) {
                        let p = join(&tp, &k.value);
                        self.check_ident(&k, "variable", &p);
                        let vwhat = format!("variable `{}`", k.value);
                        let Some(fs) = self.fields(vv, &vwhat, &p, VAR_FIELDS, None) else {
                            continue;
                        };
                        let mut d = VarDecl {
                            name: k,
                            span: vv.span,
                            start: None,
                            unit: None,
                            fixed: None,
                            state_select: None,
                            nominal: None,
                            min: None,
                            max: None,
                            doc: None,
                        };
                        for f in fs {
                            let Some(val) = unwrap_option(&f.value) else {
                                continue;
                            };
                            match f.name {
                                "start" => d.start = self.value(val, "`start`", &p),
                                "unit" => d.unit = self.string(val, "`unit`", &p),
                                "fixed" => d.fixed = self.boolean(val, "`fixed`", &p),
                                "state_select" => d.state_select = self.state_select(val, &p),
                                "nominal" => d.nominal = self.value(val, "`nominal`", &p),
                                "min" => d.min = self.value(val, "`min`", &p),
                                "max" => d.max = self.value(val, "`max`", &p),
                                "doc" => d.doc = self.doc(val, &p),
                                _ => {}
                            }
                        }
                        if let (Some(fx), None) = (&d.fixed, &d.start) {
                            if fx.value {
                                let n = d.name.value.clone();
                                self.emit(
                                    codes::FIXED_WITHOUT_START,
                                    format!("variable `{n}` is fixed but has no start value"),
                                    fx.span,
                                    "no start value",
                                    &p,
                                )
                                .hint = Some("add `start: <value>` or remove `fixed: true`".into());
                            }
                        }
                        t.variables.push(d);
                    }
                }
                "equations" => {
                    t.equations = self.equations(val, "`equations`", &format!("{tp}.equations"))
                }
                "initial_equations" => {
                    t.initial_equations = self.equations(
                        val,
                        "`initial_equations`",
                        &format!("{tp}.initial_equations"),
                    )
                }
                _ => {}
            }
        }
        // names must be unique across ports, parameters and variables
        let mut seen: Vec<(&str, Span, &str)> = Vec::new();
        let mut dups = Vec::new();
        let all = t
            .ports
            .iter()
            .map(|p| (&p.name, "port"))
            .chain(t.parameters.iter().map(|p| (&p.name, "parameter")))
            .chain(t.variables.iter().map(|v| (&v.name, "variable")));
        for (n, kind) in all {
            if let Some((_, s, k)) = seen.iter().find(|(x, _, _)| *x == n.value) {
                dups.push((n.clone(), kind, *s, *k));
            } else {
                seen.push((&n.value, n.span, kind));
            }
        }
        for (n, kind, first, fkind) in dups {
            self.emit(
                codes::DUPLICATE_DECL,
                format!(
                    "`{}` is declared as both a {fkind} and a {kind} in {what}",
                    n.value
                ),
                n.span,
                "declared again here",
                join(&tp, &n.value),
            )
            .labels
            .push((first, format!("first declared as a {fkind} here")));
        }
        Some(t)
    }

    fn port_decl(&mut self, name: Name, v: &SVal, p: &str) -> Option<PortDecl> {
        let what = format!("port `{}`", name.value);
        let fs = self.fields(v, &what, p, PORT_FIELDS, None)?;
        let mut d = PortDecl {
            name,
            span: v.span,
            domain: None,
            medium: None,
            doc: None,
        };
        let mut have_domain = false;
        for f in fs {
            let Some(val) = unwrap_option(&f.value) else {
                continue;
            };
            match f.name {
                "domain" => {
                    have_domain = true;
                    if let Some(s) = self.string(val, "`domain`", p) {
                        match Domain::parse(&s.value) {
                            Some(dm) => d.domain = Some(Spanned::new(dm, s.span)),
                            None => {
                                let mut hint = did_you_mean(&s.value, Domain::NAMES)
                                    .map(|c| format!("did you mean `{c}`? "))
                                    .unwrap_or_default();
                                hint.push_str(&format!(
                                    "expected one of: {}",
                                    Domain::NAMES.join(", ")
                                ));
                                self.emit(
                                    codes::BAD_DOMAIN,
                                    format!("unknown domain `{}` for {what}", s.value),
                                    s.span,
                                    "unknown domain",
                                    p,
                                )
                                .hint = Some(hint);
                            }
                        }
                    }
                }
                "medium" => d.medium = self.string(val, "`medium`", p),
                "doc" => d.doc = self.doc(val, p),
                _ => {}
            }
        }
        if !have_domain {
            self.emit(
                codes::MISSING_FIELD,
                format!("{what} has no `domain`"),
                d.name.span,
                "missing `domain`",
                p,
            )
            .hint = Some(format!(
                "add `domain: \"...\"`, one of: {}",
                Domain::NAMES.join(", ")
            ));
        }
        if let (Some(dm), Some(md)) = (&d.domain, &d.medium) {
            if !dm.value.is_fluid() {
                self.emit(
                    codes::MEDIUM_ON_NON_FLUID,
                    format!(
                        "`medium` given for {what} of non-fluid domain `{}`",
                        dm.value.as_str()
                    ),
                    md.span,
                    "only gas and liquid ports have a medium",
                    p,
                )
                .labels
                .push((dm.span, "domain given here".into()));
            }
        }
        Some(d)
    }

    fn experiment(&mut self, v: &SVal) -> Option<Experiment> {
        let fs = self.fields(v, "`experiment`", "experiment", EXPERIMENT_FIELDS, None)?;
        let mut e = Experiment {
            span: v.span,
            ..Default::default()
        };
        for f in fs {
            let Some(val) = unwrap_option(&f.value) else {
                continue;
            };
            let p = format!("experiment.{}", f.name);
            let what = format!("`{}`", f.name);
            if f.name == "solver" {
                e.solver = self.string(val, &what, &p);
                continue;
            }
            let Some(n) = self.number(val, &what, &p) else {
                continue;
            };
            let positive_required = f.name != "start_time";
            if !n.value.is_finite() || (positive_required && n.value <= 0.0) {
                let req = if positive_required {
                    "a finite number > 0"
                } else {
                    "a finite number"
                };
                self.emit(
                    codes::BAD_EXPERIMENT,
                    format!(
                        "`{}` must be {req}, found {}",
                        f.name,
                        self.src.get(n.span.start..n.span.end).unwrap_or("?")
                    ),
                    n.span,
                    &format!(
                        "must be {}",
                        if positive_required { "> 0" } else { "finite" }
                    ),
                    &p,
                );
                continue;
            }
            let slot = match f.name {
                "start_time" => &mut e.start_time,
                "stop_time" => &mut e.stop_time,
                "rtol" => &mut e.rtol,
                "atol" => &mut e.atol,
                "output_interval" => &mut e.output_interval,
                "max_step" => &mut e.max_step,
                _ => continue,
            };
            *slot = Some(n);
        }
        if let (Some(a), Some(b)) = (&e.start_time, &e.stop_time) {
            if b.value <= a.value {
                let (bs, as_) = (b.span, a.span);
                self.emit(
                    codes::BAD_EXPERIMENT,
                    "`stop_time` must be greater than `start_time`",
                    bs,
                    "not after start_time",
                    "experiment.stop_time",
                )
                .labels
                .push((as_, "start_time given here".into()));
            }
        }
        Some(e)
    }

    /// Checks within one file: connection paths, exposed ports, steady_state targets.
    /// Reports unknown components and malformed connection sets, and records in each
    /// connection path which component it names ([`PortPath::component`]).
    fn check_model(&mut self, m: &mut ModelFile) {
        let comp_names: Vec<&str> = m.components.iter().map(|c| c.name.value.as_str()).collect();
        let port_names: Vec<&str> = m.ports.iter().map(|p| p.name.value.as_str()).collect();
        // Map views for the membership tests (one per connection path; `Vec::contains` made
        // this check quadratic), the vectors keep declaration order for hints. The components'
        // map gives their index: with 2e5 components its probes miss the cache, and the
        // compiler would otherwise probe a map of the same names again for every path.
        // By bytes: a path's head is looked up without checking its text as UTF-8 (see
        // `PortPath::head_bytes`).
        let mut comp_index: FxHashMap<&[u8], u32> = FxHashMap::default();
        comp_index.reserve(comp_names.len());
        for (i, n) in comp_names.iter().enumerate() {
            // The first of equal names, as a set would keep it (names are unique unless
            // reported as duplicates, which are not converted).
            comp_index.entry(n.as_bytes()).or_insert(i as u32);
        }
        let port_set: FxHashSet<&[u8]> = port_names.iter().map(|p| p.as_bytes()).collect();
        // The component a path names (`None` if unknown, reported here), and whether it is one.
        let unknown_head =
            |ctx: &mut Self, pp: &PortPath, path: &dyn fmt::Display, allow_ports| -> Option<u32> {
                let head = pp.head_bytes()?;
                let comp = comp_index.get(head).copied();
                let known = comp.is_some() || (allow_ports && port_set.contains(head));
                if known {
                    return comp;
                }
                let head = pp.head()?;
                let mut cands: Vec<&str> = comp_names.clone();
                if allow_ports {
                    cands.extend(port_names.iter().copied());
                }
                let seg = &pp.segments[0];
                let span = pp.span.range_within_string_text(
                    ctx.src,
                    seg.range.start as usize,
                    seg.range.end as usize,
                );
                let hint = match did_you_mean(head, &cands) {
                    Some(c) => format!("did you mean `{c}`?"),
                    None if cands.is_empty() => {
                        "no components are declared in this file".to_string()
                    }
                    None => format!("declared components: {}", comp_names.join(", ")),
                };
                ctx.emit(
                    codes::UNKNOWN_COMPONENT,
                    format!("unknown component `{head}` in path `{}`", pp.text),
                    span,
                    "not declared in this file",
                    path,
                )
                .hint = Some(hint);
                None
            };
        for (i, c) in m.connections.iter_mut().enumerate() {
            let p = Indexed("connections", i);
            let mut distinct = 0usize;
            for j in 0..c.paths.len() {
                let pp = &c.paths[j];
                // The first earlier path of the same text is the one kept as distinct.
                if let Some(prev) = c.paths[..j].iter().find(|d| d.text == pp.text) {
                    let ps = prev.span;
                    self.emit(
                        codes::DUPLICATE_PATH,
                        format!("path `{}` appears twice in one connection set", pp.text),
                        pp.span,
                        "duplicate",
                        p,
                    )
                    .labels
                    .push((ps, "first listed here".into()));
                    continue;
                }
                distinct += 1;
                let comp = unknown_head(self, pp, &p, true);
                if pp.segments.len() == 1 && comp.is_some() {
                    self.emit(
                        codes::BAD_PATH,
                        format!("path `{}` names a component, not a port", pp.text),
                        pp.span,
                        "missing port name",
                        p,
                    )
                    .hint = Some(format!("write `{}.<port>`", pp.text));
                }
                if pp.segments.first().is_some_and(|s| s.indices.is_empty()) {
                    c.paths[j].component = comp;
                }
            }
            // `bad_conns` is filled in connection order, hence sorted.
            if distinct < 2 && self.bad_conns.binary_search(&i).is_err() {
                self.emit(
                    codes::SHORT_CONNECTION,
                    format!(
                        "connection set has {} distinct path{}; at least 2 are needed",
                        distinct,
                        if distinct == 1 { "" } else { "s" }
                    ),
                    c.span,
                    "too few paths",
                    p,
                )
                .hint = Some("list two or more ports to join, e.g. [\"R1.n\", \"C1.p\"]".into());
            }
        }
        for port in &m.ports {
            let p = port.name.value.clone();
            let before = self.diags.len();
            unknown_head(self, &port.target, &p, false);
            for d in &mut self.diags[before..] {
                d.message = format!(
                    "exposed port `{p}` refers to unknown component `{}`",
                    port.target.head().unwrap_or("")
                );
            }
        }
        for s in &m.steady_state {
            if s.value.is_empty() || s.value == "*" {
                continue;
            }
            let pp = self.port_path(s.clone(), "steady_state");
            unknown_head(self, &pp, &"steady_state", false);
        }
    }
}

/// Which root field a [`ModelSink`] is receiving.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Streamed {
    Components,
    Connections,
}

/// Converts the `components` entries and `connections` sets of the root struct while they are
/// parsed (see [`Sink`]), exactly as [`Ctx::model`] would convert them from the tree: only the
/// first occurrence of each field is streamed, as only that one is converted.
pub(crate) struct ModelSink<'c, 'a, 't> {
    ctx: &'c mut Ctx<'a>,
    model: ModelFile,
    streaming: Option<Streamed>,
    seen_components: bool,
    seen_connections: bool,
    /// Span of the first occurrence of each component name.
    keys: FxHashMap<Cow<'t, str>, Span>,
    /// Whether entries of the common shape are converted straight from the text (see
    /// [`crate::fast`]); tests turn it off to compare.
    fast: bool,
    scratch: Scratch,
    /// Entries and items converted straight from the text.
    #[cfg(test)]
    pub fast_hits: usize,
}

impl<'c, 'a, 't> ModelSink<'c, 'a, 't> {
    /// A sink converting into `ctx`'s diagnostics.
    pub fn new(ctx: &'c mut Ctx<'a>) -> Self {
        let model = ModelFile::empty(ctx.file, Span::default());
        ModelSink {
            ctx,
            model,
            streaming: None,
            seen_components: false,
            seen_connections: false,
            keys: FxHashMap::default(),
            fast: true,
            scratch: Scratch::default(),
            #[cfg(test)]
            fast_hits: 0,
        }
    }

    /// Turns the conversion straight from the text off (for tests comparing it).
    #[cfg(test)]
    pub fn without_fast_path(mut self) -> Self {
        self.fast = false;
        self
    }

    /// The streamed part of the model, for [`Ctx::model`].
    pub fn into_model(self) -> ModelFile {
        self.model
    }
}

impl<'a: 't, 't> Sink<'t> for ModelSink<'_, 'a, 't> {
    fn stream(&mut self, field: &str, opening: Opening) -> bool {
        self.streaming = match field {
            "components" => {
                let first = !std::mem::replace(&mut self.seen_components, true);
                (first && opening == Opening::Map).then_some(Streamed::Components)
            }
            "connections" => {
                let first = !std::mem::replace(&mut self.seen_connections, true);
                (first && opening == Opening::List).then_some(Streamed::Connections)
            }
            _ => None,
        };
        self.streaming.is_some()
    }

    fn entry(&mut self, key: SVal<'t>, value: &SVal<'t>) {
        if self.streaming == Some(Streamed::Components) {
            if let Some(k) = self
                .ctx
                .streamed_key(&mut self.keys, key, "`components`", "")
            {
                self.ctx.component_entry(&mut self.model, k, value);
            }
        }
    }

    fn item(&mut self, item: &SVal<'t>) {
        if self.streaming == Some(Streamed::Connections) {
            self.ctx.connection_set(&mut self.model, item);
        }
    }

    fn fast_entries(&mut self, pos: usize) -> Option<usize> {
        if !self.fast || self.streaming != Some(Streamed::Components) {
            return None;
        }
        let (ctx, keys, model) = (&mut *self.ctx, &mut self.keys, &mut self.model);
        let src: &'t str = ctx.src;
        #[cfg(test)]
        let hits = &mut self.fast_hits;
        fast::entries(src, ctx.file, pos, &mut self.scratch, |key, span, mut c| {
            // `entry` would check the key (duplicates) and its identifier (it is one), then
            // convert the value: that it was converted first changes nothing, as that emitted
            // nothing.
            let key = SVal {
                kind: SKind::Str(Cow::Borrowed(key)),
                span,
            };
            if let Some(k) = ctx.streamed_key(keys, key, "`components`", "") {
                c.name = k;
                model.components.push(c);
            }
            #[cfg(test)]
            {
                *hits += 1;
            }
        })
    }

    fn fast_items(&mut self, pos: usize) -> Option<usize> {
        if !self.fast || self.streaming != Some(Streamed::Connections) {
            return None;
        }
        let model = &mut self.model;
        #[cfg(test)]
        let hits = &mut self.fast_hits;
        fast::connections(self.ctx.src, self.ctx.file, pos, |c| {
            model.connections.push(c);
            #[cfg(test)]
            {
                *hits += 1;
            }
        })
    }
}

impl Span {
    /// Internal: like [`Span::range_within_string`] but on the raw file text.
    pub(crate) fn range_within_string_text(&self, src: &str, start: usize, end: usize) -> Span {
        let lit = src.get(self.start..self.end).unwrap_or("");
        let (a, ae) = crate::span::lit_offset(lit, start);
        let (_, be) = crate::span::lit_offset(lit, end.saturating_sub(1).max(start));
        Span::new(self.file, self.start + a, self.start + be.max(ae))
    }
}

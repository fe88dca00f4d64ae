//! The typed, span-carrying syntax tree of one model file.
//!
//! Maps in the file (`parameters`, `components`, ...) become `Vec`s in file order.

use crate::span::{FileId, Span, Spanned};

/// Index of a [`ModelFile`] in [`crate::Netlist::files`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct FileIdx(pub usize);

/// A name (map key or identifier) with its span (the span of the quoted key, quotes included).
pub type Name = Spanned<String>;

/// What kind of literal a [`Value`] is.
#[derive(Clone, Debug, PartialEq)]
pub enum ValueKind {
    /// A number literal (`1000.0`, `1e-6`, `10`).
    Number(f64),
    /// A bool literal.
    Bool(bool),
    /// A string literal (decoded content). Whether it is an expression (`"R*C"`) or a name (a medium
    /// like `"PAO"`) is decided by the compiler from the declared parameter type.
    Str(String),
    /// A list of values (tables, e.g. `[[0.0, 1.0], [1.0, 2.0]]`).
    List(Vec<Value>),
}

/// A parameter / start value with its span (its raw source text is [`Value::raw`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Value {
    /// The literal.
    pub kind: ValueKind,
    /// Span of the literal in the file (quotes included for strings).
    pub span: Span,
}

impl Value {
    /// Raw source text of the literal (e.g. `"\"R*C\""` or `1e-6`), read from the source (not
    /// kept per value: tables have thousands).
    pub fn raw<'a>(&self, sources: &'a crate::SourceMap) -> &'a str {
        sources.snippet(self.span)
    }

    /// The number, if this is a number literal.
    pub fn as_number(&self) -> Option<f64> {
        match self.kind {
            ValueKind::Number(v) => Some(v),
            _ => None,
        }
    }

    /// The string content, if this is a string literal.
    pub fn as_str(&self) -> Option<&str> {
        match &self.kind {
            ValueKind::Str(s) => Some(s),
            _ => None,
        }
    }
}

/// `name: value` binding, e.g. a component parameter or a start value.
#[derive(Clone, Debug, PartialEq)]
pub struct Binding {
    /// The key (parameter or variable name; for `start` it may be a dotted path).
    pub name: Name,
    /// The value.
    pub value: Value,
}

/// One segment of a [`PortPath`]: an identifier with optional indices (`node[2]`). The
/// identifier is not copied out of the path text (a large netlist has millions of segments):
/// [`PathSegment::name`] reads it from there.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PathSegment {
    /// Indices `[i]` following it (reserved syntax; usually empty).
    pub indices: Indices,
    /// Byte range of this segment (identifier and indices) within the path text.
    pub range: std::ops::Range<u32>,
    /// Length in bytes of the identifier that starts the segment.
    pub name_len: u32,
}

impl PathSegment {
    /// The identifier, given the text of the path this segment was parsed from.
    pub fn name<'a>(&self, path: &'a str) -> &'a str {
        let start = self.range.start as usize;
        path.get(start..start + self.name_len as usize)
            .unwrap_or("")
    }
}

/// The indices of a [`PathSegment`], read like a `[usize]`. One pointer, null when there are
/// none (as for nearly every segment): a `Vec` per segment was most of a connection's memory.
// A boxed `Vec` is a thin pointer (a boxed slice would be two words).
#[allow(clippy::box_collection)]
#[derive(Clone, Default, PartialEq, Eq, Hash)]
pub struct Indices(Option<Box<Vec<usize>>>);

impl From<Vec<usize>> for Indices {
    fn from(v: Vec<usize>) -> Self {
        Indices((!v.is_empty()).then(|| Box::new(v)))
    }
}

impl std::ops::Deref for Indices {
    type Target = [usize];
    fn deref(&self) -> &[usize] {
        self.0.as_deref().map_or(&[], Vec::as_slice)
    }
}

impl std::fmt::Debug for Indices {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl PartialEq<[usize]> for Indices {
    fn eq(&self, other: &[usize]) -> bool {
        **self == *other
    }
}

impl<const N: usize> PartialEq<[usize; N]> for Indices {
    fn eq(&self, other: &[usize; N]) -> bool {
        **self == other[..]
    }
}

impl PartialEq<Vec<usize>> for Indices {
    fn eq(&self, other: &Vec<usize>) -> bool {
        **self == other[..]
    }
}

impl<'a> IntoIterator for &'a Indices {
    type Item = &'a usize;
    type IntoIter = std::slice::Iter<'a, usize>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// The segments of a [`PortPath`], read like a `[PathSegment]`. Up to two (`R1.p`, the usual
/// connection path) are kept inline: no allocation per path.
#[derive(Clone)]
pub struct Segments(SegmentsRepr);

#[derive(Clone)]
enum SegmentsRepr {
    Inline(u8, [PathSegment; 2]),
    Heap(Vec<PathSegment>),
}

impl Segments {
    /// No segments, with room for `n` (kept inline up to two).
    pub(crate) fn with_capacity(n: usize) -> Self {
        Segments(if n <= 2 {
            SegmentsRepr::Inline(0, Default::default())
        } else {
            SegmentsRepr::Heap(Vec::with_capacity(n))
        })
    }

    /// Frees spare room.
    pub(crate) fn shrink_to_fit(&mut self) {
        if let SegmentsRepr::Heap(v) = &mut self.0 {
            v.shrink_to_fit();
        }
    }

    /// Appends a segment.
    pub(crate) fn push(&mut self, seg: PathSegment) {
        match &mut self.0 {
            SegmentsRepr::Inline(n, a) if (*n as usize) < a.len() => {
                a[*n as usize] = seg;
                *n += 1;
            }
            SegmentsRepr::Inline(_, a) => {
                let mut v = Vec::with_capacity(a.len() + 1);
                v.extend(a.iter_mut().map(std::mem::take));
                v.push(seg);
                self.0 = SegmentsRepr::Heap(v);
            }
            SegmentsRepr::Heap(v) => v.push(seg),
        }
    }
}

impl Default for Segments {
    fn default() -> Self {
        Segments::with_capacity(0)
    }
}

impl From<Vec<PathSegment>> for Segments {
    fn from(v: Vec<PathSegment>) -> Self {
        let mut s = Segments::with_capacity(v.len());
        match &mut s.0 {
            SegmentsRepr::Heap(h) => *h = v,
            SegmentsRepr::Inline(..) => v.into_iter().for_each(|seg| s.push(seg)),
        }
        s
    }
}

impl std::ops::Deref for Segments {
    type Target = [PathSegment];
    fn deref(&self) -> &[PathSegment] {
        match &self.0 {
            SegmentsRepr::Inline(n, a) => &a[..*n as usize],
            SegmentsRepr::Heap(v) => v,
        }
    }
}

impl std::fmt::Debug for Segments {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl PartialEq for Segments {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

impl Eq for Segments {}

impl PartialEq<Vec<PathSegment>> for Segments {
    fn eq(&self, other: &Vec<PathSegment>) -> bool {
        **self == other[..]
    }
}

impl<'a> IntoIterator for &'a Segments {
    type Item = &'a PathSegment;
    type IntoIter = std::slice::Iter<'a, PathSegment>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// Paths up to this many bytes are kept inline in a [`PathText`].
const INLINE_TEXT: usize = 22;

/// The text of a [`PortPath`], read like a `str`. Kept inline up to 22 bytes (connection paths
/// like `P12.outlet`): most paths need no allocation of their own.
#[derive(Clone)]
pub struct PathText(TextRepr);

#[derive(Clone)]
enum TextRepr {
    Inline(u8, [u8; INLINE_TEXT]),
    Heap(Box<str>),
}

impl PathText {
    /// The text.
    pub fn as_str(&self) -> &str {
        match &self.0 {
            // Always a whole `str` copied in (see `From<&str>`): valid UTF-8.
            TextRepr::Inline(n, b) => std::str::from_utf8(&b[..*n as usize]).unwrap_or_default(),
            TextRepr::Heap(s) => s,
        }
    }

    /// The bytes of the text (without the check of [`PathText::as_str`]).
    fn bytes(&self) -> &[u8] {
        match &self.0 {
            TextRepr::Inline(n, b) => &b[..*n as usize],
            TextRepr::Heap(s) => s.as_bytes(),
        }
    }
}

impl From<&str> for PathText {
    fn from(s: &str) -> Self {
        if s.len() <= INLINE_TEXT {
            let mut b = [0; INLINE_TEXT];
            b[..s.len()].copy_from_slice(s.as_bytes());
            PathText(TextRepr::Inline(s.len() as u8, b))
        } else {
            PathText(TextRepr::Heap(s.into()))
        }
    }
}

impl From<String> for PathText {
    fn from(s: String) -> Self {
        if s.len() <= INLINE_TEXT {
            PathText::from(s.as_str())
        } else {
            PathText(TextRepr::Heap(s.into_boxed_str()))
        }
    }
}

impl Default for PathText {
    fn default() -> Self {
        PathText::from("")
    }
}

impl std::ops::Deref for PathText {
    type Target = str;
    fn deref(&self) -> &str {
        self.as_str()
    }
}

impl AsRef<str> for PathText {
    fn as_ref(&self) -> &str {
        self.as_str()
    }
}

impl std::borrow::Borrow<str> for PathText {
    fn borrow(&self) -> &str {
        self.as_str()
    }
}

impl std::fmt::Display for PathText {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::fmt::Debug for PathText {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(self.as_str(), f)
    }
}

impl PartialEq for PathText {
    fn eq(&self, other: &Self) -> bool {
        self.bytes() == other.bytes()
    }
}

impl Eq for PathText {}

impl std::hash::Hash for PathText {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.as_str().hash(state)
    }
}

impl PartialEq<str> for PathText {
    fn eq(&self, other: &str) -> bool {
        self.bytes() == other.as_bytes()
    }
}

impl PartialEq<&str> for PathText {
    fn eq(&self, other: &&str) -> bool {
        self.bytes() == other.as_bytes()
    }
}

impl PartialEq<String> for PathText {
    fn eq(&self, other: &String) -> bool {
        self.bytes() == other.as_bytes()
    }
}

/// A dot-separated path like `R1.p` or `hx.node[2].T`.
#[derive(Clone, Debug, PartialEq)]
pub struct PortPath {
    /// The path as written.
    pub text: PathText,
    /// Span of the string literal holding it.
    pub span: Span,
    /// Parsed segments (empty if the path was malformed, which is also reported).
    pub segments: Segments,
    /// Index in the file's [`ModelFile::components`] of the component the first segment names,
    /// when that segment has no indices (so the text up to the first `.` is the component's
    /// name), as found by the loader's check of connection paths; `None` otherwise or when not
    /// looked up. The compiler then finds the component without looking its name up again.
    pub component: Option<u32>,
}

impl PortPath {
    /// The first segment's identifier (the component or exposed port name).
    pub fn head(&self) -> Option<&str> {
        self.segment_name(0)
    }

    /// [`PortPath::head`] as bytes, read without the check of [`PathText::as_str`].
    pub(crate) fn head_bytes(&self) -> Option<&[u8]> {
        let s = self.segments.first()?;
        let start = s.range.start as usize;
        self.text.bytes().get(start..start + s.name_len as usize)
    }

    /// The identifier of segment `i`.
    pub fn segment_name(&self, i: usize) -> Option<&str> {
        self.segments.get(i).map(|s| s.name(&self.text))
    }
}

/// A connection set: two or more port paths joined together.
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    /// Span of the `[...]` list.
    pub span: Span,
    /// The joined paths.
    pub paths: Vec<PortPath>,
}

/// An equation written as a string, e.g. `"der(x) = vx"`.
#[derive(Clone, Debug, PartialEq)]
pub struct Equation {
    /// The equation text (decoded string content).
    pub text: String,
    /// Span of the string literal (use [`Span::offset_within_string`] to map offsets in `text`).
    pub span: Span,
}

/// A model parameter (`parameters:` entry).
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Parameter name.
    pub name: Name,
    /// Number or expression string (may reference earlier parameters).
    pub value: Value,
}

/// `state_select` choice, as in Modelica.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StateSelect {
    /// `"always"`.
    Always,
    /// `"prefer"`.
    Prefer,
    /// `"default"`.
    Default,
    /// `"avoid"`.
    Avoid,
    /// `"never"`.
    Never,
}

impl StateSelect {
    /// The keywords accepted in files.
    pub const NAMES: &'static [&'static str] = &["always", "prefer", "default", "avoid", "never"];

    /// Parses a keyword.
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "always" => StateSelect::Always,
            "prefer" => StateSelect::Prefer,
            "default" => StateSelect::Default,
            "avoid" => StateSelect::Avoid,
            "never" => StateSelect::Never,
            _ => return None,
        })
    }
}

/// What a component instantiates.
#[derive(Clone, Debug, PartialEq)]
pub enum ComponentKind {
    /// A library or user-defined type: `type: "Resistor"`.
    Type(Spanned<String>),
    /// A subsystem file: `file: "subsystems/engine.ron"` (relative to the including file).
    File {
        /// The path as written.
        path: Spanned<String>,
        /// The loaded file, if it could be loaded.
        file: Option<FileIdx>,
    },
}

/// A component instance (`components:` entry).
#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    /// Instance name.
    pub name: Name,
    /// Span of the `(...)` struct.
    pub span: Span,
    /// `type` or `file`; `None` only if the file had an error here (both or neither given).
    pub kind: Option<ComponentKind>,
    /// `params: { name: value }`.
    pub params: Box<[Binding]>,
    /// `start: { var: value }`.
    pub start: Box<[Binding]>,
    /// `fixed: [var, ...]`: start values that are fixed (initial equations).
    pub fixed: Box<[Name]>,
    /// `state_select: { var: "prefer" }`.
    pub state_select: Box<[(Name, Spanned<StateSelect>)]>,
    /// Optional documentation (boxed: rarely given, and a large netlist has many components).
    pub doc: Option<Box<Spanned<String>>>,
}

/// An exposed port (`ports:` entry of a model): `"inlet": "R1.p"`.
#[derive(Clone, Debug, PartialEq)]
pub struct PortAlias {
    /// The exposed name.
    pub name: Name,
    /// The inner port it refers to.
    pub target: PortPath,
}

/// Physical domain of a user-type port.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Domain {
    /// `"heat"`.
    Heat,
    /// `"gas"` (fluid).
    Gas,
    /// `"liquid"` (fluid).
    Liquid,
    /// `"shaft"`.
    Shaft,
    /// `"electrical"`.
    Electrical,
    /// `"signal_in"`.
    SignalIn,
    /// `"signal_out"`.
    SignalOut,
}

impl Domain {
    /// The names accepted in files.
    pub const NAMES: &'static [&'static str] = &[
        "heat",
        "gas",
        "liquid",
        "shaft",
        "electrical",
        "signal_in",
        "signal_out",
    ];

    /// Parses a domain name.
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "heat" => Domain::Heat,
            "gas" => Domain::Gas,
            "liquid" => Domain::Liquid,
            "shaft" => Domain::Shaft,
            "electrical" => Domain::Electrical,
            "signal_in" => Domain::SignalIn,
            "signal_out" => Domain::SignalOut,
            _ => return None,
        })
    }

    /// The file name of this domain.
    pub fn as_str(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// True for `gas` and `liquid` (which take a `medium`).
    pub fn is_fluid(self) -> bool {
        matches!(self, Domain::Gas | Domain::Liquid)
    }
}

/// A port of a user-defined type.
#[derive(Clone, Debug, PartialEq)]
pub struct PortDecl {
    /// Port name.
    pub name: Name,
    /// Span of the `(...)` struct.
    pub span: Span,
    /// Domain (`None` if it was missing or invalid, which is reported).
    pub domain: Option<Spanned<Domain>>,
    /// Medium name for fluid ports, e.g. `"Air"`.
    pub medium: Option<Spanned<String>>,
    /// Optional documentation.
    pub doc: Option<Spanned<String>>,
}

/// A parameter declaration of a user-defined type.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamDecl {
    /// Parameter name.
    pub name: Name,
    /// Span of the `(...)` struct.
    pub span: Span,
    /// Default value.
    pub default: Option<Value>,
    /// Unit string, e.g. `"m"`.
    pub unit: Option<Spanned<String>>,
    /// Lower bound.
    pub min: Option<Value>,
    /// Upper bound.
    pub max: Option<Value>,
    /// Optional documentation.
    pub doc: Option<Spanned<String>>,
}

/// A variable declaration of a user-defined type.
#[derive(Clone, Debug, PartialEq)]
pub struct VarDecl {
    /// Variable name.
    pub name: Name,
    /// Span of the `(...)` struct.
    pub span: Span,
    /// Start (initial guess / initial value).
    pub start: Option<Value>,
    /// Unit string.
    pub unit: Option<Spanned<String>>,
    /// Whether the start value is fixed.
    pub fixed: Option<Spanned<bool>>,
    /// State selection preference.
    pub state_select: Option<Spanned<StateSelect>>,
    /// Nominal magnitude (scaling).
    pub nominal: Option<Value>,
    /// Lower bound.
    pub min: Option<Value>,
    /// Upper bound.
    pub max: Option<Value>,
    /// Optional documentation.
    pub doc: Option<Spanned<String>>,
}

/// A user-defined component type written as equations (`types:` entry).
#[derive(Clone, Debug, PartialEq)]
pub struct UserType {
    /// Type name (used as `type: "Name"` by components).
    pub name: Name,
    /// Span of the `(...)` struct.
    pub span: Span,
    /// Optional documentation.
    pub doc: Option<Spanned<String>>,
    /// Ports.
    pub ports: Vec<PortDecl>,
    /// Parameters.
    pub parameters: Vec<ParamDecl>,
    /// Variables.
    pub variables: Vec<VarDecl>,
    /// Equations (not parsed here).
    pub equations: Vec<Equation>,
    /// Initial equations (not parsed here).
    pub initial_equations: Vec<Equation>,
}

/// A function written as expressions (`functions:` entry): a pure function of its inputs that
/// user-defined types of the same file call by name. Defined once, however many instances call it
/// (see `t2t_expr::ExprFunction`).
#[derive(Clone, Debug, PartialEq)]
pub struct FunctionDef {
    /// Function name (called as `name(...)` in equations).
    pub name: Name,
    /// Span of the `(...)` struct.
    pub span: Span,
    /// Optional documentation.
    pub doc: Option<Spanned<String>>,
    /// Input (argument) names, in call order.
    pub inputs: Vec<Name>,
    /// Named intermediate expressions, in order; each may use the inputs and earlier ones.
    pub intermediates: Vec<(Name, Spanned<String>)>,
    /// The value (an expression text); `None` if missing (reported).
    pub output: Option<Spanned<String>>,
}

/// Simulation settings (`experiment:`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Experiment {
    /// Span of the `(...)` struct.
    pub span: Span,
    /// Start time (default 0).
    pub start_time: Option<Spanned<f64>>,
    /// Stop time (> start time).
    pub stop_time: Option<Spanned<f64>>,
    /// Relative tolerance (> 0).
    pub rtol: Option<Spanned<f64>>,
    /// Absolute tolerance (> 0).
    pub atol: Option<Spanned<f64>>,
    /// Output sample interval (> 0).
    pub output_interval: Option<Spanned<f64>>,
    /// Maximum step size (> 0).
    pub max_step: Option<Spanned<f64>>,
    /// Solver name (interpreted by the simulator).
    pub solver: Option<Spanned<String>>,
}

/// One parsed model file.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelFile {
    /// Its source file.
    pub file: FileId,
    /// Span of the whole `Model(...)` value.
    pub span: Span,
    /// Netlist path prefix of the first instance that included this file (`""` for the root).
    pub instance_path: String,
    /// Optional documentation.
    pub doc: Option<Spanned<String>>,
    /// Model parameters, in file order.
    pub parameters: Vec<Parameter>,
    /// Components, in file order.
    pub components: Vec<Component>,
    /// Connection sets.
    pub connections: Vec<Connection>,
    /// Ports exposed when used as a subsystem.
    pub ports: Vec<PortAlias>,
    /// User-defined types.
    pub types: Vec<UserType>,
    /// Functions written as expressions.
    pub functions: Vec<FunctionDef>,
    /// Extra initial equations on netlist paths.
    pub initial_equations: Vec<Equation>,
    /// Paths initialized in steady state (`""` or `"*"` = whole model).
    pub steady_state: Vec<Spanned<String>>,
    /// Simulation settings.
    pub experiment: Option<Experiment>,
}

impl ModelFile {
    /// An empty model for `file`.
    pub fn empty(file: FileId, span: Span) -> Self {
        ModelFile {
            file,
            span,
            instance_path: String::new(),
            doc: None,
            parameters: Vec::new(),
            components: Vec::new(),
            connections: Vec::new(),
            ports: Vec::new(),
            types: Vec::new(),
            functions: Vec::new(),
            initial_equations: Vec::new(),
            steady_state: Vec::new(),
            experiment: None,
        }
    }

    /// The component named `name`.
    pub fn component(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name.value == name)
    }

    /// The user type named `name`.
    pub fn user_type(&self, name: &str) -> Option<&UserType> {
        self.types.iter().find(|t| t.name.value == name)
    }

    /// The exposed port named `name`.
    pub fn port(&self, name: &str) -> Option<&PortAlias> {
        self.ports.iter().find(|p| p.name.value == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_read_like_a_slice_inline_or_not() {
        let seg = |i: u32| PathSegment {
            indices: Indices::from(vec![i as usize; i as usize % 2]),
            range: i..i + 1,
            name_len: 1,
        };
        for n in 0..5 {
            let want: Vec<PathSegment> = (0..n).map(seg).collect();
            // Pushed beyond the room asked for, or within it.
            for room in [0, n as usize] {
                let mut s = Segments::with_capacity(room);
                (0..n).for_each(|i| s.push(seg(i)));
                assert_eq!(s, want);
                assert_eq!(format!("{s:?}"), format!("{want:?}"));
            }
            assert_eq!(Segments::from(want.clone()), want);
        }
        assert_eq!(Indices::default(), Indices::from(Vec::new()));
        assert_eq!(std::mem::size_of::<PathText>(), 24);
        for t in [
            "",
            "R1.p",
            "a.b.c.d.e.f.g.h.i.j.k",
            "a.b.c.d.e.f.g.h.i.j.k.l",
            "\u{e9}.x",
        ] {
            let p = PathText::from(t);
            assert_eq!((p.as_str(), format!("{p:?}")), (t, format!("{t:?}")));
            assert_eq!(p, PathText::from(t.to_string()));
            let owned = t.to_string();
            assert!(p == t && p == *t && p == owned);
        }
        assert_eq!(format!("{:?}", Indices::from(vec![2, 3])), "[2, 3]");
    }
}

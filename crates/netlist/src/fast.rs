//! Conversion of the common shapes of streamed entries straight from the text.
//!
//! A generated model is almost all `components` entries like
//! `"P1": (type: "GasPlenum", params: { "V": 0.01 }, start: { "p": 1e5 }, fixed: ["p"])` and
//! connection sets like `["P1.outlet", "O2.a"]`. Going through tokens, a value tree and the
//! general conversion ([`crate::convert::Ctx::component`]) cost about 100 instructions per byte;
//! here such an entry is read in one pass over its bytes into the schema types.
//!
//! These readers accept only a strict subset: text that the parser accepts while keeping the file
//! plain (see `syntax::Parsed::plain`) and that the general conversion turns into the same value
//! without any diagnostic. On anything else (comments, escapes, unknown or repeated fields, keys
//! that are not identifiers, values other than numbers, strings and bools, a `fixed` name without
//! a start value, ...) they return `None` having changed nothing, and the caller takes the general
//! path, which then reports whatever there is to report. So the fast path can only make loading
//! faster, never change its result.

use crate::convert::{is_identifier, parse_segments};
use crate::schema::{
    Binding, Component, ComponentKind, Connection, Name, PathText, PortPath, Value, ValueKind,
};
use crate::span::{FileId, Span, Spanned};
use crate::syntax::plain_decimal;

/// Vectors reused between entries, so that the slices kept in the netlist are allocated once, with
/// their length.
#[derive(Default)]
pub(crate) struct Scratch {
    bindings: Vec<Binding>,
    names: Vec<Name>,
}

/// Moves the items of `scratch` into a boxed slice.
fn exact<T>(scratch: &mut Vec<T>) -> Box<[T]> {
    let mut v = Vec::with_capacity(scratch.len());
    v.append(scratch);
    v.into_boxed_slice()
}

/// A position in the text, reading the tokens of the plain subset.
struct Cur<'a> {
    src: &'a str,
    b: &'a [u8],
    pos: usize,
    file: FileId,
}

impl<'a> Cur<'a> {
    /// A cursor at byte `pos` of `src` (file `file`).
    fn new(src: &'a str, file: FileId, pos: usize) -> Self {
        Self {
            src,
            b: src.as_bytes(),
            pos,
            file,
        }
    }

    /// The next byte after the whitespace the lexer skips without leaving the plain subset.
    #[inline]
    fn peek(&mut self) -> Option<u8> {
        while let Some(&c) = self.b.get(self.pos) {
            if !matches!(c, b' ' | b'\t' | b'\n' | b'\r') {
                return Some(c);
            }
            self.pos += 1;
        }
        None
    }

    /// Consumes `c` (after whitespace).
    #[inline]
    fn eat(&mut self, c: u8) -> Option<()> {
        (self.peek()? == c).then(|| self.pos += 1)
    }

    /// After an item of a collection closed by `close`: consumes a `,`, or sees `close`.
    #[inline]
    fn separator(&mut self, close: u8) -> Option<()> {
        match self.peek()? {
            b',' => {
                self.pos += 1;
                Some(())
            }
            c if c == close => Some(()),
            _ => None,
        }
    }

    /// Consumes `close` if it is next (the end of a collection).
    #[inline]
    fn closes(&mut self, close: u8) -> Option<bool> {
        let end = self.peek()? == close;
        if end {
            self.pos += 1;
        }
        Some(end)
    }

    /// A string literal without escapes or control characters: its content and span.
    #[inline]
    fn string(&mut self) -> Option<(&'a str, Span)> {
        if self.peek()? != b'"' {
            return None;
        }
        let start = self.pos;
        let content = start + 1;
        let n = self.b[content..]
            .iter()
            .position(|&c| c == b'"' || c == b'\\' || c < 0x20)?;
        if self.b[content + n] != b'"' {
            return None;
        }
        self.pos = content + n + 1;
        Some((
            self.src.get(content..content + n)?,
            Span::new(self.file, start, self.pos),
        ))
    }

    /// [`Cur::string`] as an owned spanned string.
    fn owned(&mut self) -> Option<Spanned<String>> {
        let (s, span) = self.string()?;
        Some(Spanned::new(s.to_string(), span))
    }

    /// An identifier (a struct field name); the lexer reads the same run of bytes.
    fn ident(&mut self) -> Option<&'a str> {
        let c = self.peek()?;
        if !(c.is_ascii_alphabetic() || c == b'_') {
            return None;
        }
        let start = self.pos;
        let mut i = start + 1;
        while self
            .b
            .get(i)
            .is_some_and(|c| c.is_ascii_alphanumeric() || *c == b'_')
        {
            i += 1;
        }
        self.pos = i;
        self.src.get(start..i)
    }

    /// A parameter or start value: a number, a string or a bool.
    fn value(&mut self) -> Option<Value> {
        let first = self.peek()?;
        let start = self.pos;
        let kind = match first {
            b'"' => ValueKind::Str(self.string()?.0.to_string()),
            b'0'..=b'9' | b'-' => {
                let (v, end) = plain_decimal(self.src, start)?;
                self.pos = end;
                ValueKind::Number(v)
            }
            b't' | b'f' => match self.ident()? {
                "true" => ValueKind::Bool(true),
                "false" => ValueKind::Bool(false),
                _ => return None,
            },
            _ => return None,
        };
        Some(Value {
            kind,
            span: Span::new(self.file, start, self.pos),
        })
    }

    /// A map `{ "name": value, ... }` of parameter or start values with identifier keys, none
    /// repeated, into `scratch` (emptied first).
    fn bindings(&mut self, scratch: &mut Vec<Binding>) -> Option<Box<[Binding]>> {
        scratch.clear();
        self.eat(b'{')?;
        while !self.closes(b'}')? {
            let (key, span) = self.string()?;
            if !is_identifier(key) || scratch.iter().any(|b| b.name.value == key) {
                return None;
            }
            self.eat(b':')?;
            let value = self.value()?;
            scratch.push(Binding {
                name: Spanned::new(key.to_string(), span),
                value,
            });
            self.separator(b'}')?;
        }
        Some(exact(scratch))
    }

    /// A list `["name", ...]` of strings, into `scratch` (emptied first).
    fn names(&mut self, scratch: &mut Vec<Name>) -> Option<Box<[Name]>> {
        scratch.clear();
        self.eat(b'[')?;
        while !self.closes(b']')? {
            scratch.push(self.owned()?);
            self.separator(b']')?;
        }
        Some(exact(scratch))
    }
}

/// Takes the entries `"name": (...)` of a `components` map from byte `pos` on, as long as they
/// have the common shape (see [`component`]): each to `take` with its name, its span and the
/// component (name still empty). Returns the offset after the last value taken (the `,` after
/// it is left to the parser), `None` if none was taken.
pub(crate) fn entries<'t>(
    src: &'t str,
    file: FileId,
    pos: usize,
    scratch: &mut Scratch,
    mut take: impl FnMut(&'t str, Span, Component),
) -> Option<usize> {
    let mut cur = Cur::new(src, file, pos);
    let mut taken = None;
    while let Some((key, span)) = cur.string().filter(|(k, _)| is_identifier(k)) {
        if cur.eat(b':').is_none() {
            break;
        }
        let Some(c) = component(&mut cur, scratch) else {
            break;
        };
        take(key, span, c);
        taken = Some(cur.pos);
        if cur.eat(b',').is_none() {
            break;
        }
    }
    taken
}

/// Takes the connection sets `[...]` of a `connections` list from byte `pos` on, as long as
/// [`connection`] can, each to `take`. Returns the offset after the last set taken (the `,`
/// after it is left to the parser), `None` if none was taken.
pub(crate) fn connections(
    src: &str,
    file: FileId,
    pos: usize,
    mut take: impl FnMut(Connection),
) -> Option<usize> {
    let mut cur = Cur::new(src, file, pos);
    let mut taken = None;
    while let Some(c) = connection(&mut cur) {
        take(c);
        taken = Some(cur.pos);
        if cur.eat(b',').is_none() {
            break;
        }
    }
    taken
}

/// The component whose `(...)` value is next, if it has the common shape (see the module
/// documentation): a `type`, optional `params`, `start`, `fixed` (each name with a start value)
/// and `doc`. Its name is left empty, for the caller to set.
fn component(cur: &mut Cur, scratch: &mut Scratch) -> Option<Component> {
    cur.peek()?;
    let pos = cur.pos;
    cur.eat(b'(')?;
    let mut c = Component {
        name: Spanned::new(String::new(), Span::default()),
        span: Span::default(),
        kind: None,
        params: Box::default(),
        start: Box::default(),
        fixed: Box::default(),
        state_select: Box::default(),
        doc: None,
    };
    let mut ty = None;
    let mut seen = 0u8;
    // `()` has no fields: it is not plain (and has no type).
    loop {
        let field = cur.ident()?;
        cur.eat(b':')?;
        let bit = match field {
            "type" => 1,
            "params" => 2,
            "start" => 4,
            "fixed" => 8,
            "doc" => 16,
            _ => return None,
        };
        if seen & bit != 0 {
            return None;
        }
        seen |= bit;
        match bit {
            1 => ty = Some(cur.owned()?),
            2 => c.params = cur.bindings(&mut scratch.bindings)?,
            4 => c.start = cur.bindings(&mut scratch.bindings)?,
            8 => c.fixed = cur.names(&mut scratch.names)?,
            _ => c.doc = Some(Box::new(cur.owned()?)),
        }
        cur.separator(b')')?;
        if cur.closes(b')')? {
            break;
        }
    }
    c.kind = Some(ComponentKind::Type(ty?));
    if !c
        .fixed
        .iter()
        .all(|f| c.start.iter().any(|b| b.name.value == f.value))
    {
        return None;
    }
    c.span = Span::new(cur.file, pos, cur.pos);
    Some(c)
}

/// The connection set `[...]` that is next, if all its paths are plain strings that are
/// well-formed paths.
fn connection(cur: &mut Cur) -> Option<Connection> {
    cur.peek()?;
    let pos = cur.pos;
    cur.eat(b'[')?;
    // Room for the usual two paths, made exact below if there are more or fewer.
    let mut paths = Vec::with_capacity(2);
    while !cur.closes(b']')? {
        let (text, span) = cur.string()?;
        let segments = parse_segments(text).ok()?;
        paths.push(PortPath {
            text: PathText::from(text),
            span,
            segments,
            component: None,
        });
        cur.separator(b']')?;
    }
    paths.shrink_to_fit();
    Some(Connection {
        span: Span::new(cur.file, pos, cur.pos),
        paths,
    })
}

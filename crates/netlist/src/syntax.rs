//! A compact RON-subset lexer and parser producing a spanned value tree.
//!
//! Supported: named structs `Name(a: 1)`, unnamed structs `(a: 1)`, tuples `(1, 2)` / `Name(1)`,
//! maps `{k: v}`, lists `[..]`, strings with escapes and raw strings, numbers, bools, identifiers,
//! `Some(..)` / `None`, line and block comments (nested), trailing commas.
//!
//! The tree borrows the source text: identifiers, field names and strings without escapes are
//! slices of it, so a large generated file is parsed without one allocation per token (that
//! allocation volume, and freeing it again, dominated loading).
//!
//! The parser also tells whether the file is *plain* ([`Parsed::plain`]): written only with
//! constructs on which it and the `ron` crate provably agree. The loader skips the `ron`
//! cross-check for large plain files (see `load.rs`).

use crate::span::{FileId, Span};
use std::borrow::Cow;

/// Maximum nesting depth accepted (deeper input is a syntax error, never a stack overflow).
const MAX_DEPTH: usize = 100;

/// Deeper nesting makes a file not plain: `ron`'s own recursion limit (128 levels, counted
/// differently) is then out of reach by a wide margin.
const PLAIN_DEPTH: usize = 32;

/// A syntax error: message and span.
#[derive(Clone, Debug)]
pub(crate) struct SyntaxError {
    pub msg: String,
    pub span: Span,
    /// Optional secondary location with a suggestion (e.g. where a `,` is probably missing).
    pub help: Option<(Span, String)>,
}

/// Results inside the lexer and parser: the error is boxed so that the `Ok` values (tokens and
/// values, passed along for every token) are not moved around in a result as large as an error.
type PResult<T> = Result<T, Box<SyntaxError>>;

/// A parsed value with its span.
#[derive(Clone, Debug)]
pub(crate) struct SVal<'a> {
    pub kind: SKind<'a>,
    pub span: Span,
}

/// A struct field `name: value`.
#[derive(Clone, Debug)]
pub(crate) struct SField<'a> {
    pub name: &'a str,
    pub name_span: Span,
    pub value: SVal<'a>,
}

#[derive(Clone, Debug)]
pub(crate) enum SKind<'a> {
    Num(f64),
    Bool(bool),
    /// Decoded string content (borrowed from the source unless it had escapes).
    Str(Cow<'a, str>),
    /// Bare identifier (unit struct / enum variant / `None`).
    Ident(&'a str),
    List(Vec<SVal<'a>>),
    /// `(a, b)` or `Name(a, b)`.
    Tuple(Option<(&'a str, Span)>, Vec<SVal<'a>>),
    /// `(a: 1)` or `Name(a: 1)`; `()` is an unnamed struct with no fields.
    Struct(Option<(&'a str, Span)>, Vec<SField<'a>>),
    Map(Vec<(SVal<'a>, SVal<'a>)>),
}

impl SKind<'_> {
    /// Human description used in "expected X, found Y" messages.
    pub fn describe(&self) -> &'static str {
        match self {
            SKind::Num(_) => "a number",
            SKind::Bool(_) => "a bool",
            SKind::Str(_) => "a string",
            SKind::Ident(_) => "an identifier",
            SKind::List(_) => "a list",
            SKind::Tuple(..) => "a tuple",
            SKind::Struct(..) => "a struct",
            SKind::Map(_) => "a map",
        }
    }
}

/// The result of [`parse`].
pub(crate) struct Parsed<'a> {
    /// The root value.
    pub value: SVal<'a>,
    /// True if the file uses only the plain subset of the syntax, which `ron` accepts whenever
    /// this parser does: whitespace ` `, `\t`, `\n`, `\r` and no comments; strings with only the
    /// escapes `\\ \" \n \t \r` and no control characters; numbers `-?D(.D)?([eE][+-]?D)?` (at
    /// most 18 integer digits when there is no fraction or exponent); maps with string keys;
    /// lists; structs with at least one field, named or not; `Some(x)`; `None`; `true`/`false`;
    /// no raw strings or raw identifiers, no other tuples or bare identifiers, no field or struct
    /// named like a `ron` keyword, no space between a struct name and its `(`, nesting at most
    /// [`PLAIN_DEPTH`] levels.
    pub plain: bool,
}

/// How the value of a field of the root struct begins (see [`Sink::stream`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Opening {
    /// `{`: a map.
    Map,
    /// `[`: a list.
    List,
    /// Anything else.
    Other,
}

/// Takes the entries of large collections of the root struct while they are parsed, so that
/// they are converted one by one and never form one big tree (whose memory, allocation and
/// freeing dominated loading generated models).
///
/// A streamed field appears in the returned tree as an empty map or list with the span of the
/// whole collection. On a syntax error the tree is not returned; the sink must then be discarded.
pub(crate) trait Sink<'a> {
    /// Called for every field of the root struct, in order, after its `:`; returns whether to
    /// stream its value (only a map or a list can be streamed).
    fn stream(&mut self, field: &str, opening: Opening) -> bool;
    /// One `key: value` entry of the streamed map (the parser reuses the value's vectors
    /// afterwards).
    fn entry(&mut self, key: SVal<'a>, value: &SVal<'a>);
    /// One item of the streamed list (the parser reuses its vectors afterwards).
    fn item(&mut self, item: &SVal<'a>);
    /// Offers the text from byte `pos` on, where an entry of the streamed map starts, to be
    /// taken straight from the text: the sink takes as many entries as it can (with the `,`
    /// between them, not the one after the last) and returns the offset after the last value it
    /// took; the parser goes on from there as if it had parsed those entries and given them to
    /// [`Sink::entry`]. Each entry taken is text this parser accepts without making the file not
    /// plain, and the sink does with it what [`Sink::entry`] would. `None` if it took nothing.
    fn fast_entries(&mut self, pos: usize) -> Option<usize> {
        let _ = pos;
        None
    }
    /// [`Sink::fast_entries`] for the items of the streamed list.
    fn fast_items(&mut self, pos: usize) -> Option<usize> {
        let _ = pos;
        None
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Tok<'a> {
    LParen,
    RParen,
    LBracket,
    RBracket,
    LBrace,
    RBrace,
    Colon,
    Comma,
    Ident(&'a str),
    Str(Cow<'a, str>),
    Num(f64),
    Eof,
}

fn tok_desc(t: &Tok) -> String {
    match t {
        Tok::LParen => "`(`".into(),
        Tok::RParen => "`)`".into(),
        Tok::LBracket => "`[`".into(),
        Tok::RBracket => "`]`".into(),
        Tok::LBrace => "`{`".into(),
        Tok::RBrace => "`}`".into(),
        Tok::Colon => "`:`".into(),
        Tok::Comma => "`,`".into(),
        Tok::Ident(s) => format!("identifier `{s}`"),
        Tok::Str(_) => "a string".into(),
        Tok::Num(_) => "a number".into(),
        Tok::Eof => "end of file".into(),
    }
}

struct Lexer<'a> {
    src: &'a str,
    pos: usize,
    file: FileId,
    /// Cleared by the first token outside the plain subset (see [`Parsed::plain`]).
    plain: bool,
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Identifiers `ron` gives a meaning of its own (values, or the `f32`/`f64` forms of them).
fn is_ron_keyword(s: &str) -> bool {
    matches!(
        s,
        "true"
            | "false"
            | "Some"
            | "None"
            | "inf"
            | "inff32"
            | "inff64"
            | "NaN"
            | "NaNf32"
            | "NaNf64"
    )
}

/// True for a number literal both parsers read the same way: `-?D(.D)?([eE][+-]?D)?` with `D` a
/// run of decimal digits; an integer (no fraction, no exponent) has at most 18 digits so that
/// `ron` reads it as an in-range integer.
fn is_plain_number(s: &str) -> bool {
    let b = s.as_bytes();
    let mut i = usize::from(b.first() == Some(&b'-'));
    let digits = |i: &mut usize| {
        let s = *i;
        while *i < b.len() && b[*i].is_ascii_digit() {
            *i += 1;
        }
        *i - s
    };
    let int = digits(&mut i);
    if int == 0 {
        return false;
    }
    let mut integer = true;
    if i < b.len() && b[i] == b'.' {
        i += 1;
        if digits(&mut i) == 0 {
            return false;
        }
        integer = false;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        i += 1;
        if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
            i += 1;
        }
        if digits(&mut i) == 0 {
            return false;
        }
        integer = false;
    }
    i == b.len() && (!integer || int <= 18)
}

/// The number literal at byte `pos` of `src` and the offset after it, if the lexer reads it on
/// its fast path ([`Lexer::decimal`]) and it keeps the file plain; `None` otherwise.
pub(crate) fn plain_decimal(src: &str, pos: usize) -> Option<(f64, usize)> {
    let mut lex = Lexer {
        src,
        pos,
        file: FileId(0),
        plain: true,
    };
    match lex.decimal(pos)? {
        (Tok::Num(v), _) if lex.plain => Some((v, lex.pos)),
        _ => None,
    }
}

/// Exact powers of ten as doubles (`10^22` is the largest).
static POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `m * 10^scale` when one correctly rounded operation computes it: `m <= 2^53` and `10^|scale|`
/// with `|scale| <= 22` are exact doubles, so the product or quotient is the correctly rounded
/// value of the decimal, as `str::parse` gives it (this is its own fast path, without its
/// general setup). `None` otherwise.
fn exact_decimal(m: u64, scale: i64) -> Option<f64> {
    if m > 1 << 53 || scale.unsigned_abs() > 22 {
        return None;
    }
    let p = POW10[scale.unsigned_abs() as usize];
    Some(if scale < 0 {
        m as f64 / p
    } else {
        m as f64 * p
    })
}

impl<'a> Lexer<'a> {
    fn err(&self, msg: impl Into<String>, start: usize, end: usize) -> Box<SyntaxError> {
        Box::new(SyntaxError {
            msg: msg.into(),
            span: Span::new(self.file, start, end),
            help: None,
        })
    }

    fn peek_char(&self) -> Option<char> {
        match self.src.as_bytes().get(self.pos) {
            Some(&b) if b.is_ascii() => Some(b as char),
            Some(_) => self.src[self.pos..].chars().next(),
            None => None,
        }
    }

    fn skip_ws(&mut self) -> PResult<()> {
        let b = self.src.as_bytes();
        loop {
            // The common whitespace bytes first, without decoding characters.
            while self.pos < b.len() && matches!(b[self.pos], b' ' | b'\t' | b'\n' | b'\r') {
                self.pos += 1;
            }
            // Almost every token starts with an ASCII byte that is neither whitespace (U+000B
            // and U+000C are whitespace too) nor the `/` of a comment: no decoding needed.
            match b.get(self.pos) {
                None => return Ok(()),
                Some(&c) if c.is_ascii() && !matches!(c, b'/' | 0x0b | 0x0c) => return Ok(()),
                _ => {}
            }
            let rest = &self.src[self.pos..];
            if let Some(c) = rest.chars().next() {
                if c.is_whitespace() {
                    self.plain = false;
                    self.pos += c.len_utf8();
                    continue;
                }
            }
            if rest.starts_with("//") {
                self.plain = false;
                self.pos += rest.find('\n').unwrap_or(rest.len());
                continue;
            }
            if rest.starts_with("/*") {
                self.plain = false;
                let start = self.pos;
                let mut depth = 0usize;
                loop {
                    if self.pos + 1 >= b.len() {
                        return Err(self.err("unterminated block comment", start, start + 2));
                    }
                    if b[self.pos] == b'/' && b[self.pos + 1] == b'*' {
                        depth += 1;
                        self.pos += 2;
                    } else if b[self.pos] == b'*' && b[self.pos + 1] == b'/' {
                        depth -= 1;
                        self.pos += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        self.pos += 1;
                    }
                }
                // pos may be mid-char only if the comment is malformed; re-align.
                while !self.src.is_char_boundary(self.pos) {
                    self.pos += 1;
                }
                continue;
            }
            return Ok(());
        }
    }

    /// The next token. Punctuation after ASCII whitespace, most of the tokens of a file, is
    /// lexed here, without the setup of [`Lexer::token`], which lexes everything else.
    fn next(&mut self) -> PResult<(Tok<'a>, Span)> {
        let b = self.src.as_bytes();
        let mut i = self.pos;
        while i < b.len() && matches!(b[i], b' ' | b'\t' | b'\n' | b'\r') {
            i += 1;
        }
        self.pos = i;
        let t = match b.get(i) {
            Some(b'(') => Tok::LParen,
            Some(b')') => Tok::RParen,
            Some(b'[') => Tok::LBracket,
            Some(b']') => Tok::RBracket,
            Some(b'{') => Tok::LBrace,
            Some(b'}') => Tok::RBrace,
            Some(b':') => Tok::Colon,
            Some(b',') => Tok::Comma,
            _ => return self.token(),
        };
        self.pos = i + 1;
        Ok((t, Span::new(self.file, i, i + 1)))
    }

    /// Any token, after any whitespace and comments.
    fn token(&mut self) -> PResult<(Tok<'a>, Span)> {
        self.skip_ws()?;
        let start = self.pos;
        let b = self.src.as_bytes();
        // Dispatch on the byte: every token starts with an ASCII byte, so a character is only
        // decoded for the error message about a non-ASCII one.
        let Some(&c) = b.get(start) else {
            return Ok((Tok::Eof, Span::new(self.file, start, start)));
        };
        let single = match c {
            b'(' => Tok::LParen,
            b')' => Tok::RParen,
            b'[' => Tok::LBracket,
            b']' => Tok::RBracket,
            b'{' => Tok::LBrace,
            b'}' => Tok::RBrace,
            b':' => Tok::Colon,
            b',' => Tok::Comma,
            b'"' => return self.string(start),
            b'r' if matches!(b.get(start + 1), Some(b'"'))
                || b[start + 1..].starts_with(b"#\"")
                || b[start + 1..].starts_with(b"##") =>
            {
                return self.raw_string(start)
            }
            b'0'..=b'9' | b'-' | b'+' | b'.' => return self.number(start),
            c if c.is_ascii_alphabetic() || c == b'_' => {
                if b[start..].starts_with(b"r#") {
                    self.plain = false;
                    self.pos += 2;
                }
                let id_start = self.pos;
                while self.pos < b.len()
                    && (b[self.pos].is_ascii_alphanumeric() || b[self.pos] == b'_')
                {
                    self.pos += 1;
                }
                if self.pos == id_start {
                    return Err(self.err("expected an identifier after `r#`", start, self.pos));
                }
                let s = &self.src[id_start..self.pos];
                return Ok((Tok::Ident(s), Span::new(self.file, start, self.pos)));
            }
            b'\'' => {
                return Err(self.err(
                    "character literals are not supported; use a double-quoted string",
                    start,
                    start + 1,
                ))
            }
            _ => {
                let c = self.src[start..].chars().next().unwrap_or('\0');
                return Err(self.err(
                    format!("unexpected character `{c}`"),
                    start,
                    start + c.len_utf8(),
                ));
            }
        };
        self.pos = start + 1;
        Ok((single, Span::new(self.file, start, start + 1)))
    }

    fn string(&mut self, start: usize) -> PResult<(Tok<'a>, Span)> {
        self.pos += 1;
        // Fast path: up to the closing quote without escapes, the content is a slice.
        let b = self.src.as_bytes();
        let content = self.pos;
        loop {
            let rest = &b[self.pos..];
            match rest
                .iter()
                .position(|&c| c == b'"' || c == b'\\' || c < 0x20)
            {
                Some(n) if rest[n] < 0x20 => {
                    self.plain = false;
                    self.pos += n + 1;
                }
                Some(n) => {
                    self.pos += n;
                    break;
                }
                None => {
                    self.pos = b.len();
                    break;
                }
            }
        }
        if self.pos >= b.len() {
            return Err(self.err("unterminated string", start, start + 1));
        }
        if b[self.pos] == b'"' {
            let s = &self.src[content..self.pos];
            self.pos += 1;
            return Ok((
                Tok::Str(Cow::Borrowed(s)),
                Span::new(self.file, start, self.pos),
            ));
        }
        let mut out = String::from(&self.src[content..self.pos]);
        loop {
            let Some(c) = self.peek_char() else {
                return Err(self.err("unterminated string", start, start + 1));
            };
            match c {
                '"' => {
                    self.pos += 1;
                    return Ok((
                        Tok::Str(Cow::Owned(out)),
                        Span::new(self.file, start, self.pos),
                    ));
                }
                '\\' => {
                    let esc = self.pos;
                    self.pos += 1;
                    let Some(e) = self.peek_char() else {
                        return Err(self.err("unterminated string", start, start + 1));
                    };
                    self.pos += e.len_utf8();
                    if !matches!(e, 'n' | 't' | 'r' | '\\' | '"') {
                        self.plain = false;
                    }
                    match e {
                        'n' => out.push('\n'),
                        't' => out.push('\t'),
                        'r' => out.push('\r'),
                        '0' => out.push('\0'),
                        '\\' => out.push('\\'),
                        '"' => out.push('"'),
                        '\'' => out.push('\''),
                        'x' => {
                            let h = self.src.get(self.pos..self.pos + 2).unwrap_or("");
                            match u8::from_str_radix(h, 16) {
                                Ok(b) if b < 0x80 => {
                                    out.push(b as char);
                                    self.pos += 2;
                                }
                                _ => {
                                    return Err(self.err(
                                        "invalid `\\x` escape (expected two hex digits < 80)",
                                        esc,
                                        self.pos,
                                    ))
                                }
                            }
                        }
                        'u' => {
                            let rest = &self.src[self.pos..];
                            let ok = rest.starts_with('{');
                            let close = rest.find('}');
                            match (ok, close) {
                                (true, Some(e)) => {
                                    let hex = &rest[1..e];
                                    match u32::from_str_radix(hex, 16).ok().and_then(char::from_u32)
                                    {
                                        Some(ch) => {
                                            out.push(ch);
                                            self.pos += e + 1;
                                        }
                                        None => {
                                            return Err(self.err(
                                                "invalid unicode escape",
                                                esc,
                                                self.pos,
                                            ))
                                        }
                                    }
                                }
                                _ => {
                                    return Err(self.err(
                                        "invalid unicode escape (expected `\\u{XXXX}`)",
                                        esc,
                                        self.pos,
                                    ))
                                }
                            }
                        }
                        other => {
                            return Err(self.err(
                                format!("unknown escape sequence `\\{other}`"),
                                esc,
                                self.pos,
                            ))
                        }
                    }
                }
                c => {
                    if (c as u32) < 0x20 {
                        self.plain = false;
                    }
                    out.push(c);
                    self.pos += c.len_utf8();
                }
            }
        }
    }

    fn raw_string(&mut self, start: usize) -> PResult<(Tok<'a>, Span)> {
        self.plain = false;
        self.pos += 1;
        let hashes = self.src[self.pos..]
            .bytes()
            .take_while(|&b| b == b'#')
            .count();
        self.pos += hashes;
        if !self.src[self.pos..].starts_with('"') {
            return Err(self.err("expected `\"` to start a raw string", start, self.pos));
        }
        self.pos += 1;
        let close = format!("\"{}", "#".repeat(hashes));
        match self.src[self.pos..].find(&close) {
            Some(e) => {
                let s = &self.src[self.pos..self.pos + e];
                self.pos += e + close.len();
                Ok((
                    Tok::Str(Cow::Borrowed(s)),
                    Span::new(self.file, start, self.pos),
                ))
            }
            None => Err(self.err("unterminated raw string", start, start + 1)),
        }
    }

    /// The common literal `-?D(.D)?([eE][+-]?D)?` in one pass over the bytes, with the value,
    /// span and plainness [`Lexer::number`] gives it (it would scan the same bytes, find no `_`,
    /// sign or radix prefix to strip and parse the same digits); `None` for anything else.
    fn decimal(&mut self, start: usize) -> Option<(Tok<'a>, Span)> {
        let b = self.src.as_bytes();
        // The end of the digits from `i`, and `m` followed by them (wrapping: only used when
        // there are few enough digits).
        let digits = |mut i: usize, mut m: u64| {
            while i < b.len() && b[i].is_ascii_digit() {
                m = m.wrapping_mul(10).wrapping_add(u64::from(b[i] - b'0'));
                i += 1;
            }
            (i, m)
        };
        let neg = b.get(start) == Some(&b'-');
        let body = start + usize::from(neg);
        let (mut i, mut m) = digits(body, 0);
        let int = i - body;
        if int == 0 {
            return None;
        }
        let mut integer = true;
        let mut frac = 0;
        if b.get(i) == Some(&b'.') {
            let (j, mf) = digits(i + 1, m);
            if j == i + 1 {
                return None;
            }
            frac = j - (i + 1);
            (i, m) = (j, mf);
            integer = false;
        }
        let mut exp: Option<i64> = Some(0);
        if matches!(b.get(i), Some(b'e' | b'E')) {
            let mut j = i + 1;
            let exp_neg = b.get(j) == Some(&b'-');
            if matches!(b.get(j), Some(b'+' | b'-')) {
                j += 1;
            }
            let (k, e) = digits(j, 0);
            if k == j {
                return None;
            }
            exp = (k - j <= 4).then_some(if exp_neg { -(e as i64) } else { e as i64 });
            i = k;
            integer = false;
        }
        // Where `number`'s scan would go on, the literal is something else.
        if b.get(i)
            .is_some_and(|&c| c.is_ascii_alphanumeric() || c == b'_' || c == b'.')
        {
            return None;
        }
        let exact = match exp {
            Some(e) if int + frac <= 19 => exact_decimal(m, e - frac as i64),
            _ => None,
        };
        let v = match exact {
            Some(v) => v,
            None => self.src[body..i].parse::<f64>().ok()?,
        };
        if integer && int > 18 {
            self.plain = false;
        }
        self.pos = i;
        Some((
            Tok::Num(if neg { -v } else { v }),
            Span::new(self.file, start, i),
        ))
    }

    fn number(&mut self, start: usize) -> PResult<(Tok<'a>, Span)> {
        if let Some(t) = self.decimal(start) {
            return Ok(t);
        }
        self.any_number(start)
    }

    /// Every number literal [`Lexer::number`] accepts, and the errors.
    fn any_number(&mut self, start: usize) -> PResult<(Tok<'a>, Span)> {
        let b = self.src.as_bytes();
        let mut i = start;
        if i < b.len() && (b[i] == b'-' || b[i] == b'+') {
            i += 1;
        }
        // inf / NaN after a sign
        for word in ["inf", "NaN"] {
            if self.src[i..].starts_with(word) {
                let end = i + word.len();
                if !self.src[end..].chars().next().is_some_and(is_ident_char) {
                    self.plain = false;
                    self.pos = end;
                    let neg = b[start] == b'-';
                    let v = if word == "inf" {
                        f64::INFINITY
                    } else {
                        f64::NAN
                    };
                    return Ok((
                        Tok::Num(if neg { -v } else { v }),
                        Span::new(self.file, start, end),
                    ));
                }
            }
        }
        let body = i;
        while i < b.len()
            && (b[i].is_ascii_alphanumeric()
                || b[i] == b'_'
                || b[i] == b'.'
                || ((b[i] == b'+' || b[i] == b'-')
                    && i > body
                    && (b[i - 1] == b'e' || b[i - 1] == b'E')))
        {
            i += 1;
        }
        self.pos = i;
        let lit = &self.src[start..i];
        if !is_plain_number(lit) {
            self.plain = false;
        }
        let text: Cow<str> = if lit.contains('_') {
            Cow::Owned(lit.chars().filter(|&c| c != '_').collect())
        } else {
            Cow::Borrowed(lit)
        };
        let span = Span::new(self.file, start, i);
        if i == body {
            return Err(self.err("expected a number", start, (start + 1).min(b.len())));
        }
        let unsigned = text.trim_start_matches(['+', '-']);
        let neg = text.starts_with('-');
        let hex = unsigned
            .strip_prefix("0x")
            .map(|h| (h, 16))
            .or_else(|| unsigned.strip_prefix("0b").map(|h| (h, 2)))
            .or_else(|| unsigned.strip_prefix("0o").map(|h| (h, 8)));
        let v = if let Some((digits, radix)) = hex {
            i64::from_str_radix(digits, radix).ok().map(|v| v as f64)
        } else if unsigned.starts_with(|c: char| c.is_ascii_digit()) || unsigned.starts_with('.') {
            unsigned.parse::<f64>().ok()
        } else {
            None
        };
        match v {
            Some(v) => Ok((Tok::Num(if neg { -v } else { v }), span)),
            None => Err(Box::new(SyntaxError {
                msg: format!("invalid number `{}`", &self.src[start..i]),
                span,
                help: None,
            })),
        }
    }
}

/// Parser over the token stream with one token of lookahead (plus a second for struct detection).
struct Parser<'a, 's> {
    lex: Lexer<'a>,
    tok: Tok<'a>,
    span: Span,
    /// End offset of the previously consumed token.
    prev_end: usize,
    /// Receiver of the root struct's streamed collections.
    sink: Option<&'s mut dyn Sink<'a>>,
    /// Emptied vectors of streamed entries, reused for the next entries: a generated model's
    /// entries all have the same shape, so after the first one the parser stops allocating.
    pool: Pool<'a>,
}

/// Empty vectors (with capacity) for [`Parser`] to fill instead of allocating.
#[derive(Default)]
struct Pool<'a> {
    items: Vec<Vec<SVal<'a>>>,
    fields: Vec<Vec<SField<'a>>>,
    entries: Vec<Vec<(SVal<'a>, SVal<'a>)>>,
}

impl<'a> Pool<'a> {
    /// Takes the vectors out of `kind` (and its children), emptied, for reuse.
    fn recycle(&mut self, kind: &mut SKind<'a>) {
        // The children are emptied in place (not moved out): an `SVal` is large.
        match kind {
            SKind::List(items) | SKind::Tuple(_, items) => {
                for it in items.iter_mut() {
                    self.recycle_child(&mut it.kind);
                }
                items.clear();
                self.items.push(std::mem::take(items));
            }
            SKind::Struct(_, fields) => {
                for f in fields.iter_mut() {
                    self.recycle_child(&mut f.value.kind);
                }
                fields.clear();
                self.fields.push(std::mem::take(fields));
            }
            SKind::Map(entries) => {
                for (k, v) in entries.iter_mut() {
                    self.recycle_child(&mut k.kind);
                    self.recycle_child(&mut v.kind);
                }
                entries.clear();
                self.entries.push(std::mem::take(entries));
            }
            SKind::Num(_) | SKind::Bool(_) | SKind::Str(_) | SKind::Ident(_) => {}
        }
    }

    /// [`Pool::recycle`] for a child, whose kind is mostly an atom (checked without a call).
    #[inline]
    fn recycle_child(&mut self, kind: &mut SKind<'a>) {
        if !matches!(
            kind,
            SKind::Num(_) | SKind::Bool(_) | SKind::Str(_) | SKind::Ident(_)
        ) {
            self.recycle(kind);
        }
    }
}

impl<'a> Parser<'a, '_> {
    fn bump(&mut self) -> PResult<(Tok<'a>, Span)> {
        let next = self.lex.next()?;
        self.prev_end = self.span.end;
        Ok((
            std::mem::replace(&mut self.tok, next.0),
            std::mem::replace(&mut self.span, next.1),
        ))
    }

    /// Continues after the text the sink took (see [`Sink::fast_entries`]), which ends at `end`:
    /// as if its tokens had been consumed one by one.
    fn resume(&mut self, end: usize) -> PResult<()> {
        self.lex.pos = end;
        let (tok, span) = self.lex.next()?;
        self.tok = tok;
        self.span = span;
        self.prev_end = end;
        Ok(())
    }

    fn unexpected(&self, expected: &str) -> Box<SyntaxError> {
        let mut help = None;
        if expected.starts_with("`,`")
            && self
                .lex
                .src
                .get(self.prev_end..self.span.start)
                .is_some_and(|gap| gap.contains('\n'))
        {
            help = Some((
                Span::new(self.lex.file, self.prev_end, self.prev_end),
                "a `,` is probably missing here".to_string(),
            ));
        }
        Box::new(SyntaxError {
            msg: format!("expected {expected}, found {}", tok_desc(&self.tok)),
            span: self.span,
            help,
        })
    }

    fn expect(&mut self, t: Tok, expected: &str) -> PResult<Span> {
        // Only punctuation is expected: comparing the variants is enough (and cheaper than the
        // derived comparison, which also looks at the payloads).
        if std::mem::discriminant(&self.tok) == std::mem::discriminant(&t) {
            Ok(self.bump()?.1)
        } else {
            Err(self.unexpected(expected))
        }
    }

    /// Peeks whether the token after the current one is `:` (without consuming).
    fn second_is_colon(&self) -> bool {
        // Every struct field name asks this: look at the next byte after ASCII whitespace
        // instead of lexing the next token. Only a comment (`/`), U+000B, U+000C (whitespace
        // too) or a non-ASCII byte (Unicode whitespace, or an error) needs the lexer; any other
        // ASCII byte starts the token.
        let b = self.lex.src.as_bytes();
        let mut i = self.lex.pos;
        while i < b.len() && matches!(b[i], b' ' | b'\t' | b'\n' | b'\r') {
            i += 1;
        }
        match b.get(i) {
            Some(b':') => return true,
            Some(&c) if c.is_ascii() && !matches!(c, b'/' | 0x0b | 0x0c) => return false,
            None => return false,
            _ => {}
        }
        let mut l = Lexer {
            src: self.lex.src,
            pos: self.lex.pos,
            file: self.lex.file,
            plain: true,
        };
        matches!(l.next(), Ok((Tok::Colon, _)))
    }

    /// [`Parser::value`] for an element of a collection, most often a string or a number:
    /// those are taken here, without the call (and its large frame) for a whole value.
    #[inline]
    fn element(&mut self, depth: usize) -> PResult<SVal<'a>> {
        // Up to `PLAIN_DEPTH`, `value` has no depth check to make for an atom.
        if depth <= PLAIN_DEPTH && matches!(self.tok, Tok::Num(_) | Tok::Str(_)) {
            let span = self.span;
            let kind = match self.bump()?.0 {
                Tok::Num(v) => SKind::Num(v),
                Tok::Str(s) => SKind::Str(s),
                _ => unreachable!("checked above"),
            };
            return Ok(SVal { kind, span });
        }
        self.value(depth)
    }

    fn value(&mut self, depth: usize) -> PResult<SVal<'a>> {
        if depth > MAX_DEPTH {
            return Err(Box::new(SyntaxError {
                msg: format!("nesting deeper than {MAX_DEPTH} levels"),
                span: self.span,
                help: None,
            }));
        }
        if depth > PLAIN_DEPTH {
            self.lex.plain = false;
        }
        let start = self.span;
        let atom = |kind| Ok(SVal { kind, span: start });
        match self.tok {
            Tok::Num(_) | Tok::Str(_) | Tok::Ident(_) => {}
            Tok::LParen => return self.paren(None, start, depth),
            Tok::LBracket => {
                self.bump()?;
                let mut items = self.pool.items.pop().unwrap_or_default();
                while !matches!(self.tok, Tok::RBracket) {
                    items.push(self.element(depth + 1)?);
                    if matches!(self.tok, Tok::Comma) {
                        self.bump()?;
                    } else if !matches!(self.tok, Tok::RBracket) {
                        return Err(self.unexpected("`,` or `]`"));
                    }
                }
                let end = self.bump()?.1;
                return Ok(SVal {
                    kind: SKind::List(items),
                    span: Span::new(start.file, start.start, end.end),
                });
            }
            Tok::LBrace => {
                self.bump()?;
                let mut items = self.pool.entries.pop().unwrap_or_default();
                while !matches!(self.tok, Tok::RBrace) {
                    let k = self.element(depth + 1)?;
                    if !matches!(k.kind, SKind::Str(_)) {
                        self.lex.plain = false;
                    }
                    self.expect(Tok::Colon, "`:` after map key")?;
                    let v = self.element(depth + 1)?;
                    items.push((k, v));
                    if matches!(self.tok, Tok::Comma) {
                        self.bump()?;
                    } else if !matches!(self.tok, Tok::RBrace) {
                        return Err(self.unexpected("`,` or `}`"));
                    }
                }
                let end = self.bump()?.1;
                return Ok(SVal {
                    kind: SKind::Map(items),
                    span: Span::new(start.file, start.start, end.end),
                });
            }
            _ => return Err(self.unexpected("a value")),
        }
        match self.bump()?.0 {
            Tok::Num(v) => atom(SKind::Num(v)),
            Tok::Str(s) => atom(SKind::Str(s)),
            Tok::Ident(id) => {
                match id {
                    "true" => return atom(SKind::Bool(true)),
                    "false" => return atom(SKind::Bool(false)),
                    "inf" => {
                        self.lex.plain = false;
                        return atom(SKind::Num(f64::INFINITY));
                    }
                    "NaN" => {
                        self.lex.plain = false;
                        return atom(SKind::Num(f64::NAN));
                    }
                    _ => {}
                }
                if matches!(self.tok, Tok::LParen) {
                    if self.span.start != start.end || (is_ron_keyword(id) && id != "Some") {
                        self.lex.plain = false;
                    }
                    self.paren(Some((id, start)), start, depth)
                } else {
                    if id != "None" {
                        self.lex.plain = false;
                    }
                    atom(SKind::Ident(id))
                }
            }
            _ => unreachable!("checked above"),
        }
    }

    /// The value of field `fname` of the root struct: streamed to the sink if it wants it.
    fn root_field(&mut self, fname: &str, depth: usize) -> PResult<SVal<'a>> {
        let opening = match self.tok {
            Tok::LBrace => Opening::Map,
            Tok::LBracket => Opening::List,
            _ => Opening::Other,
        };
        let Some(sink) = self.sink.as_mut() else {
            return self.value(depth);
        };
        // The sink sees every field (it streams only first occurrences), then decides.
        if !sink.stream(fname, opening) || opening == Opening::Other {
            return self.value(depth);
        }
        // As in `value`, but each entry goes to the sink instead of into the tree.
        let start = self.span;
        self.bump()?;
        let kind = if opening == Opening::Map {
            while !matches!(self.tok, Tok::RBrace) {
                let at = self.span.start;
                if let Some(end) = self.sink.as_mut().and_then(|sink| sink.fast_entries(at)) {
                    self.resume(end)?;
                } else {
                    let k = self.element(depth + 1)?;
                    if !matches!(k.kind, SKind::Str(_)) {
                        self.lex.plain = false;
                    }
                    self.expect(Tok::Colon, "`:` after map key")?;
                    let mut v = self.value(depth + 1)?;
                    if let Some(sink) = self.sink.as_mut() {
                        sink.entry(k, &v);
                    }
                    self.pool.recycle(&mut v.kind);
                }
                if matches!(self.tok, Tok::Comma) {
                    self.bump()?;
                } else if !matches!(self.tok, Tok::RBrace) {
                    return Err(self.unexpected("`,` or `}`"));
                }
            }
            SKind::Map(Vec::new())
        } else {
            while !matches!(self.tok, Tok::RBracket) {
                let at = self.span.start;
                if let Some(end) = self.sink.as_mut().and_then(|sink| sink.fast_items(at)) {
                    self.resume(end)?;
                } else {
                    let mut item = self.value(depth + 1)?;
                    if let Some(sink) = self.sink.as_mut() {
                        sink.item(&item);
                    }
                    self.pool.recycle(&mut item.kind);
                }
                if matches!(self.tok, Tok::Comma) {
                    self.bump()?;
                } else if !matches!(self.tok, Tok::RBracket) {
                    return Err(self.unexpected("`,` or `]`"));
                }
            }
            SKind::List(Vec::new())
        };
        let end = self.bump()?.1;
        Ok(SVal {
            kind,
            span: Span::new(start.file, start.start, end.end),
        })
    }

    fn paren(
        &mut self,
        name: Option<(&'a str, Span)>,
        start: Span,
        depth: usize,
    ) -> PResult<SVal<'a>> {
        self.expect(Tok::LParen, "`(`")?;
        let is_struct = matches!(self.tok, Tok::RParen)
            || (matches!(self.tok, Tok::Ident(_)) && self.second_is_colon());
        let is_some = matches!(name, Some(("Some", _)));
        if is_struct {
            if matches!(self.tok, Tok::RParen) || is_some {
                self.lex.plain = false;
            }
            let mut fields = self.pool.fields.pop().unwrap_or_default();
            while !matches!(self.tok, Tok::RParen) {
                let Tok::Ident(fname) = self.tok else {
                    return Err(self.unexpected("a field name"));
                };
                if is_ron_keyword(fname) {
                    self.lex.plain = false;
                }
                let (_, name_span) = self.bump()?;
                self.expect(Tok::Colon, "`:` after field name")?;
                let value = if depth == 0 && self.sink.is_some() {
                    self.root_field(fname, depth + 1)?
                } else {
                    self.element(depth + 1)?
                };
                fields.push(SField {
                    name: fname,
                    name_span,
                    value,
                });
                if matches!(self.tok, Tok::Comma) {
                    self.bump()?;
                } else if !matches!(self.tok, Tok::RParen) {
                    return Err(self.unexpected("`,` or `)`"));
                }
            }
            let end = self.bump()?.1;
            Ok(SVal {
                kind: SKind::Struct(name, fields),
                span: Span::new(start.file, start.start, end.end),
            })
        } else {
            let mut items = self.pool.items.pop().unwrap_or_default();
            let mut trailing_comma = false;
            while !matches!(self.tok, Tok::RParen) {
                items.push(self.element(depth + 1)?);
                trailing_comma = matches!(self.tok, Tok::Comma);
                if matches!(self.tok, Tok::Comma) {
                    self.bump()?;
                } else if !matches!(self.tok, Tok::RParen) {
                    return Err(self.unexpected("`,` or `)`"));
                }
            }
            // Only `Some(x)` is a tuple `ron` reads like this parser (as an option).
            if !is_some || items.len() != 1 || trailing_comma {
                self.lex.plain = false;
            }
            let end = self.bump()?.1;
            Ok(SVal {
                kind: SKind::Tuple(name, items),
                span: Span::new(start.file, start.start, end.end),
            })
        }
    }
}

/// Parses a whole file into one value.
#[cfg(test)]
pub(crate) fn parse(src: &str, file: FileId) -> Result<Parsed<'_>, SyntaxError> {
    parse_with(src, file, None)
}

/// Parses a whole file into one value, streaming collections of the root struct to `sink`.
pub(crate) fn parse_with<'a>(
    src: &'a str,
    file: FileId,
    sink: Option<&mut dyn Sink<'a>>,
) -> Result<Parsed<'a>, SyntaxError> {
    parse_boxed(src, file, sink).map_err(|e| *e)
}

fn parse_boxed<'a>(
    src: &'a str,
    file: FileId,
    sink: Option<&mut dyn Sink<'a>>,
) -> PResult<Parsed<'a>> {
    let mut lex = Lexer {
        src,
        pos: 0,
        file,
        plain: true,
    };
    // Skip a leading `#![enable(...)]` extension attribute line is not supported: report it.
    let (tok, span) = lex.next()?;
    let mut p = Parser {
        lex,
        tok,
        span,
        prev_end: 0,
        sink,
        pool: Pool::default(),
    };
    let v = p.value(0)?;
    if !matches!(p.tok, Tok::Eof) {
        return Err(p.unexpected("end of file"));
    }
    Ok(Parsed {
        value: v,
        plain: p.lex.plain,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn plain(src: &str) -> bool {
        parse(src, FileId(0)).expect("parses").plain
    }

    #[test]
    fn plain_numbers() {
        for ok in [
            "0",
            "-1",
            "10.5",
            "1e5",
            "1E-3",
            "-0.0",
            "2.5e+10",
            "123456789012345678",
        ] {
            assert!(is_plain_number(ok), "{ok}");
        }
        for not in [
            "",
            "-",
            "+1",
            ".5",
            "1.",
            "1e",
            "1_0",
            "0x1F",
            "1.0f32",
            "1234567890123456789",
            "1e+",
            "--1",
        ] {
            assert!(!is_plain_number(not), "{not}");
        }
    }

    /// The exact fast path of [`Lexer::decimal`] gives the bits `str::parse` gives.
    #[test]
    fn decimals_parse_as_str_parse() {
        let mut r = Rng(0x9E37_79B9_7F4A_7C15);
        let mut lits: Vec<String> = [
            "0",
            "0.0",
            "1",
            "0.1",
            "0.01",
            "0.8",
            "1e-4",
            "2e5",
            "300.0",
            "199990.0",
            "1e22",
            "1e23",
            "1e-22",
            "1e-23",
            "9007199254740992",
            "9007199254740993",
            "4.9e-324",
            "1.7976931348623157e308",
            "123456789012345678",
            "1234567890123456789",
            "12345678901234567890",
            "0.30000000000000004",
            "00000000000000000001",
            "1e0004",
            "1e00004",
            "5e-1",
            "2.5E+10",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for _ in 0..20_000 {
            let int = r.next() % 10u64.pow(1 + r.below(12) as u32);
            let mut l = int.to_string();
            if r.below(2) == 0 {
                let f = r.next() % 10u64.pow(1 + r.below(9) as u32);
                l.push_str(&format!(".{:0w$}", f, w = 1 + r.below(8)));
            }
            if r.below(2) == 0 {
                l.push_str(&format!("e{}{}", ["", "+", "-"][r.below(3)], r.below(40)));
            }
            lits.push(l);
        }
        for l in &lits {
            for lit in [l.clone(), format!("-{l}")] {
                let mut lex = Lexer {
                    src: &lit,
                    pos: 0,
                    file: FileId(0),
                    plain: true,
                };
                let Some((Tok::Num(v), _)) = lex.decimal(0) else {
                    panic!("{lit} is a decimal");
                };
                let want: f64 = lit.parse().unwrap();
                assert_eq!(v.to_bits(), want.to_bits(), "{lit}");
            }
        }
    }

    #[test]
    fn decimals_lex_as_any_number_lexes_them() {
        let lex = |src: &str, fast: bool| {
            let mut l = Lexer {
                src,
                pos: 0,
                file: FileId(0),
                plain: true,
            };
            let t = if fast {
                l.decimal(0).ok_or(())
            } else {
                l.any_number(0).map_err(|_| ())
            };
            t.map(|(t, span)| (format!("{t:?}"), span, l.pos, l.plain))
        };
        let mut lits: Vec<String> = [
            "0",
            "-0",
            "-1",
            "10.5",
            "1e5",
            "1E-3",
            "-0.0",
            "2.5e+10",
            "00012",
            "1e400",
            "123456789012345678",
            "1234567890123456789",
            "-1234567890123456789.5",
            "0.1",
            "2e5",
            "1e-4",
            "3.0e-308",
            "4.9e-324",
            "9007199254740993",
            "1.7976931348623157e308",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        // Literals followed by what ends them (or by what makes them another literal).
        for tail in [
            "", ",", " ", ")", "}", "]", ":", "x", "_1", ".5", "e", "f64",
        ] {
            for l in ["7", "-7.25", "6e3", "1.5E-2"] {
                lits.push(format!("{l}{tail}"));
            }
        }
        for l in &lits {
            let fast = lex(l, true);
            if let Ok(t) = &fast {
                assert_eq!(Ok(t.clone()), lex(l, false), "{l}");
            }
        }
        // The common forms do take the fast path.
        for l in ["0", "-1", "10.5", "1e5", "2.5e+10,", "-7.25)"] {
            assert!(lex(l, true).is_ok(), "{l}");
        }
    }

    #[test]
    fn plain_subset() {
        assert!(plain(
            "Model(doc: \"a \\\"b\\\" \\n\", components: { \"x\": (type: \"T\", v: Some(1.5), w: None, b: true) }, l: [[1, 2], []],)"
        ));
        for not in [
            "Model(a: 1) // c",
            "/* c */ Model(a: 1)",
            "Model(a:\u{a0}1)",
            "Model(a:\u{b}1)",
            "Model(a:\u{c} 1)",
            "Model(a \u{c}: 1)",
            "Model(a /* c */: 1)",
            "Model(a: \"\\x41\")",
            "Model(a: \"tab\there\")",
            "Model(a: r\"raw\")",
            "Model(r#a: 1)",
            "Model(a: +1)",
            "Model(a: inf)",
            "Model(a: Foo)",
            "Model(a: (1, 2))",
            "Model(a: Foo(1))",
            "Model(a: Some(1, 2))",
            "Model(a: Some(1,))",
            "Model(a: Some(x: 1))",
            "Model(a: ())",
            "Model()",
            "Model (a: 1)",
            "Model(None: 1)",
            "Model(a: { b: 1 })",
        ] {
            assert!(!plain(not), "{not}");
        }
        let deep = format!("{}1{}", "[".repeat(40), "]".repeat(40));
        assert!(!plain(&deep));
        let shallow = format!("{}1{}", "[".repeat(20), "]".repeat(20));
        assert!(plain(&shallow));
    }

    #[test]
    fn strings_borrow_unless_escaped() {
        let p = parse("[\"abc\", \"a\\nb\"]", FileId(0)).unwrap();
        let SKind::List(items) = p.value.kind else {
            panic!()
        };
        assert!(matches!(&items[0].kind, SKind::Str(Cow::Borrowed("abc"))));
        assert!(matches!(&items[1].kind, SKind::Str(Cow::Owned(s)) if s == "a\nb"));
    }

    /// xorshift64*: a deterministic generator for the randomized tests (the loader's too).
    pub(crate) struct Rng(pub(crate) u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
        }
        pub(crate) fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }
        pub(crate) fn pick<'s>(&mut self, xs: &[&'s str]) -> &'s str {
            xs[self.below(xs.len())]
        }
    }

    const WS: &[&str] = &["", "", " ", "\n", "\t", "\r\n", "  "];
    const ATOMS: &[&str] = &[
        "0",
        "-1",
        "10.5",
        "1e5",
        "2.5E-3",
        "123456789012345678",
        "\"\"",
        "\"abc\"",
        "\"a \\\"q\\\" \\\\ \\n\\t\\r\"",
        "\"\u{e9}\u{1F600}\"",
        "true",
        "false",
        "None",
    ];
    const NAMES: &[&str] = &["a", "type", "Model", "_x", "b2", "params"];

    /// A random document in (mostly) the plain subset.
    fn doc(r: &mut Rng, depth: usize, out: &mut String) {
        out.push_str(r.pick(WS));
        let kind = if depth > 4 { 0 } else { r.below(6) };
        match kind {
            0 => out.push_str(r.pick(ATOMS)),
            1 | 2 => {
                if kind == 2 {
                    out.push_str(r.pick(NAMES));
                }
                out.push('(');
                for i in 0..1 + r.below(3) {
                    if i > 0 {
                        out.push(',');
                    }
                    out.push_str(r.pick(WS));
                    out.push_str(r.pick(NAMES));
                    out.push_str(r.pick(WS));
                    out.push(':');
                    doc(r, depth + 1, out);
                }
                if r.below(2) == 0 {
                    out.push(',');
                }
                out.push_str(r.pick(WS));
                out.push(')');
            }
            3 => {
                out.push('[');
                let n = r.below(4);
                for i in 0..n {
                    if i > 0 {
                        out.push(',');
                    }
                    doc(r, depth + 1, out);
                }
                if n > 0 && r.below(2) == 0 {
                    out.push(',');
                }
                out.push(']');
            }
            4 => {
                out.push('{');
                let n = r.below(3);
                for i in 0..n {
                    if i > 0 {
                        out.push(',');
                    }
                    out.push_str(r.pick(WS));
                    out.push_str(&format!("\"k{}\"", r.below(3)));
                    out.push(':');
                    doc(r, depth + 1, out);
                }
                if n > 0 && r.below(2) == 0 {
                    out.push(',');
                }
                out.push('}');
            }
            _ => {
                out.push_str("Some(");
                doc(r, depth + 1, out);
                out.push(')');
            }
        }
        out.push_str(r.pick(WS));
    }

    /// Small random edits: deletions, duplications and insertions of syntax pieces.
    fn mutate(r: &mut Rng, s: &str) -> String {
        const PIECES: &[&str] = &[
            "(", ")", "[", "]", "{", "}", ":", ",", "\"", "\\", "-", ".", "e", "_", "1", "a",
            "Some(", "None", "inf", "()", " ", "\n", "'", "#", "r", "b", "+", "..",
        ];
        mutate_with(r, s, PIECES)
    }

    /// One to three random edits of `s`: a deletion, a duplication or an insertion of one of
    /// `pieces`.
    pub(crate) fn mutate_with(r: &mut Rng, s: &str, pieces: &[&str]) -> String {
        let mut c: Vec<char> = s.chars().collect();
        for _ in 0..1 + r.below(3) {
            let at = r.below(c.len() + 1);
            match r.below(3) {
                0 if at < c.len() => {
                    c.remove(at);
                }
                1 if at < c.len() => {
                    let ch = c[at];
                    c.insert(at, ch);
                }
                _ => {
                    for (k, ch) in r.pick(pieces).chars().enumerate() {
                        c.insert(at + k, ch);
                    }
                }
            }
        }
        c.into_iter().collect()
    }

    /// The property that lets the loader skip `ron` for large plain files: whenever this parser
    /// accepts a text and finds it plain, `ron` accepts it as well.
    #[test]
    fn plain_files_are_accepted_by_ron() {
        let mut r = Rng(0x2545_F491_4F6C_DD1D);
        let (mut plain_docs, mut plain_mutants) = (0, 0);
        for _ in 0..20_000 {
            let mut d = String::new();
            doc(&mut r, 0, &mut d);
            for text in [d.clone(), mutate(&mut r, &d)] {
                let Ok(p) = parse(&text, FileId(0)) else {
                    continue;
                };
                if !p.plain {
                    continue;
                }
                if text == d {
                    plain_docs += 1;
                } else {
                    plain_mutants += 1;
                }
                if let Err(e) = ron::from_str::<serde::de::IgnoredAny>(&text) {
                    panic!("plain text rejected by ron: {e}\n{text}");
                }
            }
        }
        // The generator must actually exercise the property.
        assert!(
            plain_docs > 15_000 && plain_mutants > 1_000,
            "{plain_docs} {plain_mutants}"
        );
    }
}

//! A compact RON-subset lexer and parser producing a spanned value tree.
//!
//! Supported: named structs `Name(a: 1)`, unnamed structs `(a: 1)`, tuples `(1, 2)` / `Name(1)`,
//! maps `{k: v}`, lists `[..]`, strings with escapes and raw strings, numbers, bools, identifiers,
//! `Some(..)` / `None`, line and block comments (nested), trailing commas.

use crate::span::{FileId, Span};

/// Maximum nesting depth accepted (deeper input is a syntax error, never a stack overflow).
const MAX_DEPTH: usize = 100;

/// A syntax error: message and span.
#[derive(Clone, Debug)]
pub(crate) struct SyntaxError {
    pub msg: String,
    pub span: Span,
    /// Optional secondary location with a suggestion (e.g. where a `,` is probably missing).
    pub help: Option<(Span, String)>,
}

/// A parsed value with its span.
#[derive(Clone, Debug)]
pub(crate) struct SVal {
    pub kind: SKind,
    pub span: Span,
}

/// A struct field `name: value`.
#[derive(Clone, Debug)]
pub(crate) struct SField {
    pub name: String,
    pub name_span: Span,
    pub value: SVal,
}

#[derive(Clone, Debug)]
pub(crate) enum SKind {
    Num(f64),
    Bool(bool),
    /// Decoded string content.
    Str(String),
    /// Bare identifier (unit struct / enum variant / `None`).
    Ident(String),
    List(Vec<SVal>),
    /// `(a, b)` or `Name(a, b)`.
    Tuple(Option<(String, Span)>, Vec<SVal>),
    /// `(a: 1)` or `Name(a: 1)`; `()` is an unnamed struct with no fields.
    Struct(Option<(String, Span)>, Vec<SField>),
    Map(Vec<(SVal, SVal)>),
}

impl SKind {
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

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    LParen,
    RParen,
    LBracket,
    RBracket,
    LBrace,
    RBrace,
    Colon,
    Comma,
    Ident(String),
    Str(String),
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
}

fn is_ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}
fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

impl<'a> Lexer<'a> {
    fn err(&self, msg: impl Into<String>, start: usize, end: usize) -> SyntaxError {
        SyntaxError {
            msg: msg.into(),
            span: Span::new(self.file, start, end),
            help: None,
        }
    }

    fn peek_char(&self) -> Option<char> {
        self.src[self.pos..].chars().next()
    }

    fn skip_ws(&mut self) -> Result<(), SyntaxError> {
        loop {
            let rest = &self.src[self.pos..];
            if let Some(c) = rest.chars().next() {
                if c.is_whitespace() {
                    self.pos += c.len_utf8();
                    continue;
                }
            }
            if rest.starts_with("//") {
                self.pos += rest.find('\n').unwrap_or(rest.len());
                continue;
            }
            if rest.starts_with("/*") {
                let start = self.pos;
                let mut depth = 0usize;
                let b = self.src.as_bytes();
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

    fn next(&mut self) -> Result<(Tok, Span), SyntaxError> {
        self.skip_ws()?;
        let start = self.pos;
        let Some(c) = self.peek_char() else {
            return Ok((Tok::Eof, Span::new(self.file, start, start)));
        };
        let single = |t: Tok, l: &mut Self| {
            l.pos += 1;
            Ok((t, Span::new(l.file, start, start + 1)))
        };
        match c {
            '(' => single(Tok::LParen, self),
            ')' => single(Tok::RParen, self),
            '[' => single(Tok::LBracket, self),
            ']' => single(Tok::RBracket, self),
            '{' => single(Tok::LBrace, self),
            '}' => single(Tok::RBrace, self),
            ':' => single(Tok::Colon, self),
            ',' => single(Tok::Comma, self),
            '"' => self.string(start),
            'r' if self.src[start + 1..].starts_with('"')
                || self.src[start + 1..].starts_with("#\"")
                || self.src[start + 1..].starts_with("##") =>
            {
                self.raw_string(start)
            }
            c if c.is_ascii_digit() || c == '-' || c == '+' || c == '.' => self.number(start),
            c if is_ident_start(c) => {
                if self.src[start..].starts_with("r#") {
                    self.pos += 2;
                }
                let id_start = self.pos;
                while let Some(c) = self.peek_char() {
                    if is_ident_char(c) {
                        self.pos += 1;
                    } else {
                        break;
                    }
                }
                let s = self.src[id_start..self.pos].to_string();
                if s.is_empty() {
                    return Err(self.err("expected an identifier after `r#`", start, self.pos));
                }
                Ok((Tok::Ident(s), Span::new(self.file, start, self.pos)))
            }
            '\'' => Err(self.err(
                "character literals are not supported; use a double-quoted string",
                start,
                start + 1,
            )),
            c => Err(self.err(
                format!("unexpected character `{c}`"),
                start,
                start + c.len_utf8(),
            )),
        }
    }

    fn string(&mut self, start: usize) -> Result<(Tok, Span), SyntaxError> {
        self.pos += 1;
        let mut out = String::new();
        loop {
            let Some(c) = self.peek_char() else {
                return Err(self.err("unterminated string", start, start + 1));
            };
            match c {
                '"' => {
                    self.pos += 1;
                    return Ok((Tok::Str(out), Span::new(self.file, start, self.pos)));
                }
                '\\' => {
                    let esc = self.pos;
                    self.pos += 1;
                    let Some(e) = self.peek_char() else {
                        return Err(self.err("unterminated string", start, start + 1));
                    };
                    self.pos += e.len_utf8();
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
                    out.push(c);
                    self.pos += c.len_utf8();
                }
            }
        }
    }

    fn raw_string(&mut self, start: usize) -> Result<(Tok, Span), SyntaxError> {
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
                let s = self.src[self.pos..self.pos + e].to_string();
                self.pos += e + close.len();
                Ok((Tok::Str(s), Span::new(self.file, start, self.pos)))
            }
            None => Err(self.err("unterminated raw string", start, start + 1)),
        }
    }

    fn number(&mut self, start: usize) -> Result<(Tok, Span), SyntaxError> {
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
        let text: String = self.src[start..i].chars().filter(|&c| c != '_').collect();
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
            None => Err(SyntaxError {
                msg: format!("invalid number `{}`", &self.src[start..i]),
                span,
                help: None,
            }),
        }
    }
}

/// Parser over the token stream with one token of lookahead (plus a second for struct detection).
struct Parser<'a> {
    lex: Lexer<'a>,
    tok: Tok,
    span: Span,
    /// End offset of the previously consumed token.
    prev_end: usize,
}

impl<'a> Parser<'a> {
    fn bump(&mut self) -> Result<(Tok, Span), SyntaxError> {
        let next = self.lex.next()?;
        self.prev_end = self.span.end;
        Ok((
            std::mem::replace(&mut self.tok, next.0),
            std::mem::replace(&mut self.span, next.1),
        ))
    }

    fn unexpected(&self, expected: &str) -> SyntaxError {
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
        SyntaxError {
            msg: format!("expected {expected}, found {}", tok_desc(&self.tok)),
            span: self.span,
            help,
        }
    }

    fn expect(&mut self, t: Tok, expected: &str) -> Result<Span, SyntaxError> {
        if self.tok == t {
            Ok(self.bump()?.1)
        } else {
            Err(self.unexpected(expected))
        }
    }

    /// Peeks whether the token after the current one is `:` (without consuming).
    fn second_is_colon(&self) -> bool {
        let mut l = Lexer {
            src: self.lex.src,
            pos: self.lex.pos,
            file: self.lex.file,
        };
        matches!(l.next(), Ok((Tok::Colon, _)))
    }

    fn value(&mut self, depth: usize) -> Result<SVal, SyntaxError> {
        if depth > MAX_DEPTH {
            return Err(SyntaxError {
                msg: format!("nesting deeper than {MAX_DEPTH} levels"),
                span: self.span,
                help: None,
            });
        }
        let start = self.span;
        match self.tok.clone() {
            Tok::Num(v) => {
                self.bump()?;
                Ok(SVal {
                    kind: SKind::Num(v),
                    span: start,
                })
            }
            Tok::Str(s) => {
                self.bump()?;
                Ok(SVal {
                    kind: SKind::Str(s),
                    span: start,
                })
            }
            Tok::Ident(id) => {
                self.bump()?;
                match id.as_str() {
                    "true" => {
                        return Ok(SVal {
                            kind: SKind::Bool(true),
                            span: start,
                        })
                    }
                    "false" => {
                        return Ok(SVal {
                            kind: SKind::Bool(false),
                            span: start,
                        })
                    }
                    "inf" => {
                        return Ok(SVal {
                            kind: SKind::Num(f64::INFINITY),
                            span: start,
                        })
                    }
                    "NaN" => {
                        return Ok(SVal {
                            kind: SKind::Num(f64::NAN),
                            span: start,
                        })
                    }
                    _ => {}
                }
                if self.tok == Tok::LParen {
                    self.paren(Some((id, start)), start, depth)
                } else {
                    Ok(SVal {
                        kind: SKind::Ident(id),
                        span: start,
                    })
                }
            }
            Tok::LParen => self.paren(None, start, depth),
            Tok::LBracket => {
                self.bump()?;
                let mut items = Vec::new();
                while self.tok != Tok::RBracket {
                    items.push(self.value(depth + 1)?);
                    if self.tok == Tok::Comma {
                        self.bump()?;
                    } else if self.tok != Tok::RBracket {
                        return Err(self.unexpected("`,` or `]`"));
                    }
                }
                let end = self.bump()?.1;
                Ok(SVal {
                    kind: SKind::List(items),
                    span: Span::new(start.file, start.start, end.end),
                })
            }
            Tok::LBrace => {
                self.bump()?;
                let mut items = Vec::new();
                while self.tok != Tok::RBrace {
                    let k = self.value(depth + 1)?;
                    self.expect(Tok::Colon, "`:` after map key")?;
                    let v = self.value(depth + 1)?;
                    items.push((k, v));
                    if self.tok == Tok::Comma {
                        self.bump()?;
                    } else if self.tok != Tok::RBrace {
                        return Err(self.unexpected("`,` or `}`"));
                    }
                }
                let end = self.bump()?.1;
                Ok(SVal {
                    kind: SKind::Map(items),
                    span: Span::new(start.file, start.start, end.end),
                })
            }
            _ => Err(self.unexpected("a value")),
        }
    }

    fn paren(
        &mut self,
        name: Option<(String, Span)>,
        start: Span,
        depth: usize,
    ) -> Result<SVal, SyntaxError> {
        self.expect(Tok::LParen, "`(`")?;
        let is_struct = self.tok == Tok::RParen
            || (matches!(self.tok, Tok::Ident(_)) && self.second_is_colon());
        if is_struct {
            let mut fields = Vec::new();
            while self.tok != Tok::RParen {
                let Tok::Ident(fname) = self.tok.clone() else {
                    return Err(self.unexpected("a field name"));
                };
                let (_, name_span) = self.bump()?;
                self.expect(Tok::Colon, "`:` after field name")?;
                let value = self.value(depth + 1)?;
                fields.push(SField {
                    name: fname,
                    name_span,
                    value,
                });
                if self.tok == Tok::Comma {
                    self.bump()?;
                } else if self.tok != Tok::RParen {
                    return Err(self.unexpected("`,` or `)`"));
                }
            }
            let end = self.bump()?.1;
            Ok(SVal {
                kind: SKind::Struct(name, fields),
                span: Span::new(start.file, start.start, end.end),
            })
        } else {
            let mut items = Vec::new();
            while self.tok != Tok::RParen {
                items.push(self.value(depth + 1)?);
                if self.tok == Tok::Comma {
                    self.bump()?;
                } else if self.tok != Tok::RParen {
                    return Err(self.unexpected("`,` or `)`"));
                }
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
pub(crate) fn parse(src: &str, file: FileId) -> Result<SVal, SyntaxError> {
    let mut lex = Lexer { src, pos: 0, file };
    // Skip a leading `#![enable(...)]` extension attribute line is not supported: report it.
    let (tok, span) = lex.next()?;
    let mut p = Parser {
        lex,
        tok,
        span,
        prev_end: 0,
    };
    let v = p.value(0)?;
    if p.tok != Tok::Eof {
        return Err(p.unexpected("end of file"));
    }
    Ok(v)
}

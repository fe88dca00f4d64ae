//! The text syntax of equations and parameter expressions.
//!
//! ```text
//! equation   := expr '=' expr
//! expr       := 'if' expr 'then' expr ('elseif' expr 'then' expr)* 'else' expr | or
//! or         := and ('or' and)*
//! and        := not ('and' not)*
//! not        := 'not' not | comparison
//! comparison := sum (('<' | '<=' | '>' | '>=') sum)?
//! sum        := product (('+' | '-') product)*
//! product    := unary (('*' | '/') unary)*
//! unary      := ('-' | '+') unary | power
//! power      := primary (('^' | '**') unary)?          (right associative; -x^2 = -(x^2))
//! primary    := number | path | path '(' args ')' | '(' expr ')'
//! path       := ident ('.' ident | '[' integer ']')*
//! ```
//!
//! Names are resolved by the caller through [`Resolver`]; `time`, `pi` and `e` are predefined,
//! as are the functions `der exp log ln sqrt sin cos tan atan tanh abs sign min max atan2 pow
//! hypot noEvent regRoot regSquare`. Every syntax node carries its byte [`Span`] in the source text, so
//! errors point at line:col.

use std::sync::Arc;

use crate::arena::{Arena, Binary, ExprId, RelOp, SymId, Unary};
use crate::external::ExternalFunction;

/// A byte range in the parsed text.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

/// A syntax or name-resolution error, with the span it refers to.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ParseError {
    /// What went wrong.
    pub message: String,
    /// Where.
    pub span: Span,
}

fn err<T>(message: impl Into<String>, span: Span) -> Result<T, ParseError> {
    Err(ParseError {
        message: message.into(),
        span,
    })
}

/// The syntax tree of an expression.
#[derive(Debug, Clone, PartialEq)]
pub struct Ast {
    /// What kind of node.
    pub kind: AstKind,
    /// Where it is.
    pub span: Span,
}

/// Kinds of syntax nodes.
#[derive(Debug, Clone, PartialEq)]
pub enum AstKind {
    /// A number literal.
    Number(f64),
    /// A dotted name such as `port.T` or `node[2].T`.
    Path(String),
    /// A function call.
    Call(String, Vec<Ast>),
    /// Unary minus.
    Neg(Box<Ast>),
    /// Logical not.
    Not(Box<Ast>),
    /// A binary arithmetic or logical operation.
    Binary(Binary, Box<Ast>, Box<Ast>),
    /// A relation.
    Rel(RelOp, Box<Ast>, Box<Ast>),
    /// `if c then a else b`.
    If(Box<Ast>, Box<Ast>, Box<Ast>),
}

/// An equation `lhs = rhs`.
#[derive(Debug, Clone, PartialEq)]
pub struct EquationAst {
    /// Left-hand side.
    pub lhs: Ast,
    /// Right-hand side.
    pub rhs: Ast,
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Sym(&'static str),
    End,
}

struct Lexer {
    toks: Vec<(Tok, Span)>,
}

impl Lexer {
    fn run(src: &str) -> Result<Vec<(Tok, Span)>, ParseError> {
        let mut lx = Lexer { toks: Vec::new() };
        let bytes = src.as_bytes();
        let mut i = 0;
        while i < bytes.len() {
            let c = bytes[i];
            if c.is_ascii_whitespace() {
                i += 1;
                continue;
            }
            let start = i;
            if c.is_ascii_digit() || (c == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit))
            {
                while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
                    i += 1;
                }
                if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
                    let mut j = i + 1;
                    if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
                        j += 1;
                    }
                    if j < bytes.len() && bytes[j].is_ascii_digit() {
                        i = j;
                        while i < bytes.len() && bytes[i].is_ascii_digit() {
                            i += 1;
                        }
                    }
                }
                let text = &src[start..i];
                let span = Span { start, end: i };
                match text.parse::<f64>() {
                    Ok(v) => lx.toks.push((Tok::Num(v), span)),
                    Err(_) => return err(format!("malformed number `{text}`"), span),
                }
                continue;
            }
            if c.is_ascii_alphabetic() || c == b'_' {
                while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                    i += 1;
                }
                lx.toks.push((
                    Tok::Ident(src[start..i].to_string()),
                    Span { start, end: i },
                ));
                continue;
            }
            let two = src.get(i..i + 2).unwrap_or("");
            let sym: Option<&'static str> = match two {
                "<=" => Some("<="),
                ">=" => Some(">="),
                "**" => Some("^"),
                "==" => Some("=="),
                _ => None,
            };
            if let Some(s) = sym {
                lx.toks.push((Tok::Sym(s), Span { start, end: i + 2 }));
                i += 2;
                continue;
            }
            let one: &'static str = match c {
                b'+' => "+",
                b'-' => "-",
                b'*' => "*",
                b'/' => "/",
                b'^' => "^",
                b'(' => "(",
                b')' => ")",
                b'[' => "[",
                b']' => "]",
                b',' => ",",
                b'.' => ".",
                b'=' => "=",
                b'<' => "<",
                b'>' => ">",
                _ => {
                    let ch = src[i..].chars().next().unwrap_or('?');
                    return err(
                        format!("unexpected character `{ch}`"),
                        Span {
                            start,
                            end: start + ch.len_utf8(),
                        },
                    );
                }
            };
            lx.toks.push((Tok::Sym(one), Span { start, end: i + 1 }));
            i += 1;
        }
        lx.toks.push((
            Tok::End,
            Span {
                start: src.len(),
                end: src.len(),
            },
        ));
        Ok(lx.toks)
    }
}

struct Parser {
    toks: Vec<(Tok, Span)>,
    pos: usize,
}

impl Parser {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].0
    }
    fn span(&self) -> Span {
        self.toks[self.pos].1
    }
    fn bump(&mut self) -> (Tok, Span) {
        let t = self.toks[self.pos].clone();
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
        t
    }
    fn is_sym(&self, s: &str) -> bool {
        matches!(self.peek(), Tok::Sym(x) if *x == s)
    }
    fn is_kw(&self, s: &str) -> bool {
        matches!(self.peek(), Tok::Ident(x) if x == s)
    }
    fn expect_sym(&mut self, s: &str) -> Result<Span, ParseError> {
        if self.is_sym(s) {
            Ok(self.bump().1)
        } else {
            err(
                format!("expected `{s}`, found {}", describe(self.peek())),
                self.span(),
            )
        }
    }
    fn expect_kw(&mut self, s: &str) -> Result<Span, ParseError> {
        if self.is_kw(s) {
            Ok(self.bump().1)
        } else {
            err(
                format!("expected `{s}`, found {}", describe(self.peek())),
                self.span(),
            )
        }
    }

    fn expr(&mut self) -> Result<Ast, ParseError> {
        if self.is_kw("if") {
            let start = self.bump().1;
            return self.if_rest(start);
        }
        self.or()
    }

    fn if_rest(&mut self, start: Span) -> Result<Ast, ParseError> {
        let cond = self.expr()?;
        self.expect_kw("then")?;
        let then = self.expr()?;
        let other = if self.is_kw("elseif") {
            let s = self.bump().1;
            self.if_rest(s)?
        } else {
            self.expect_kw("else")?;
            self.expr()?
        };
        let span = Span {
            start: start.start,
            end: other.span.end,
        };
        Ok(Ast {
            kind: AstKind::If(Box::new(cond), Box::new(then), Box::new(other)),
            span,
        })
    }

    fn or(&mut self) -> Result<Ast, ParseError> {
        let mut lhs = self.and()?;
        while self.is_kw("or") {
            self.bump();
            let rhs = self.and()?;
            lhs = bin(Binary::Or, lhs, rhs);
        }
        Ok(lhs)
    }

    fn and(&mut self) -> Result<Ast, ParseError> {
        let mut lhs = self.not()?;
        while self.is_kw("and") {
            self.bump();
            let rhs = self.not()?;
            lhs = bin(Binary::And, lhs, rhs);
        }
        Ok(lhs)
    }

    fn not(&mut self) -> Result<Ast, ParseError> {
        if self.is_kw("not") {
            let s = self.bump().1;
            let inner = self.not()?;
            let span = Span {
                start: s.start,
                end: inner.span.end,
            };
            return Ok(Ast {
                kind: AstKind::Not(Box::new(inner)),
                span,
            });
        }
        self.comparison()
    }

    fn comparison(&mut self) -> Result<Ast, ParseError> {
        let lhs = self.sum()?;
        let op =
            match self.peek() {
                Tok::Sym("<") => RelOp::Lt,
                Tok::Sym("<=") => RelOp::Le,
                Tok::Sym(">") => RelOp::Gt,
                Tok::Sym(">=") => RelOp::Ge,
                Tok::Sym("==") => return err(
                    "`==` on real numbers is not allowed; compare with a tolerance or use <=, >=",
                    self.span(),
                ),
                _ => return Ok(lhs),
            };
        self.bump();
        let rhs = self.sum()?;
        let span = Span {
            start: lhs.span.start,
            end: rhs.span.end,
        };
        Ok(Ast {
            kind: AstKind::Rel(op, Box::new(lhs), Box::new(rhs)),
            span,
        })
    }

    fn sum(&mut self) -> Result<Ast, ParseError> {
        let mut lhs = self.product()?;
        loop {
            let op = if self.is_sym("+") {
                Binary::Add
            } else if self.is_sym("-") {
                Binary::Sub
            } else {
                return Ok(lhs);
            };
            self.bump();
            let rhs = self.product()?;
            lhs = bin(op, lhs, rhs);
        }
    }

    fn product(&mut self) -> Result<Ast, ParseError> {
        let mut lhs = self.unary()?;
        loop {
            let op = if self.is_sym("*") {
                Binary::Mul
            } else if self.is_sym("/") {
                Binary::Div
            } else {
                return Ok(lhs);
            };
            self.bump();
            let rhs = self.unary()?;
            lhs = bin(op, lhs, rhs);
        }
    }

    fn unary(&mut self) -> Result<Ast, ParseError> {
        if self.is_sym("-") {
            let s = self.bump().1;
            let inner = self.unary()?;
            let span = Span {
                start: s.start,
                end: inner.span.end,
            };
            return Ok(Ast {
                kind: AstKind::Neg(Box::new(inner)),
                span,
            });
        }
        if self.is_sym("+") {
            self.bump();
            return self.unary();
        }
        self.power()
    }

    fn power(&mut self) -> Result<Ast, ParseError> {
        let base = self.primary()?;
        if self.is_sym("^") {
            self.bump();
            let exp = self.unary()?;
            return Ok(bin(Binary::Pow, base, exp));
        }
        Ok(base)
    }

    fn primary(&mut self) -> Result<Ast, ParseError> {
        let (tok, span) = self.bump();
        match tok {
            Tok::Num(v) => Ok(Ast {
                kind: AstKind::Number(v),
                span,
            }),
            Tok::Sym("(") => {
                let inner = self.expr()?;
                let close = self.expect_sym(")")?;
                Ok(Ast {
                    kind: inner.kind,
                    span: Span {
                        start: span.start,
                        end: close.end,
                    },
                })
            }
            Tok::Ident(name) => {
                if matches!(name.as_str(), "then" | "else" | "elseif" | "and" | "or") {
                    return err(
                        format!("expected an expression, found keyword `{name}`"),
                        span,
                    );
                }
                if self.is_sym("(") {
                    self.bump();
                    let mut args = Vec::new();
                    if !self.is_sym(")") {
                        loop {
                            args.push(self.expr()?);
                            if self.is_sym(",") {
                                self.bump();
                                continue;
                            }
                            break;
                        }
                    }
                    let close = self.expect_sym(")")?;
                    return Ok(Ast {
                        kind: AstKind::Call(name, args),
                        span: Span {
                            start: span.start,
                            end: close.end,
                        },
                    });
                }
                let mut path = name;
                let mut end = span.end;
                loop {
                    if self.is_sym(".") {
                        self.bump();
                        match self.bump() {
                            (Tok::Ident(part), s) => {
                                path.push('.');
                                path.push_str(&part);
                                end = s.end;
                            }
                            (t, s) => {
                                return err(
                                    format!("expected a name after `.`, found {}", describe(&t)),
                                    s,
                                )
                            }
                        }
                    } else if self.is_sym("[") {
                        self.bump();
                        match self.bump() {
                            (Tok::Num(v), s) if v >= 0.0 && v.fract() == 0.0 => {
                                path.push_str(&format!("[{}]", v as u64));
                                let _ = s;
                            }
                            (t, s) => {
                                return err(format!("expected an index, found {}", describe(&t)), s)
                            }
                        }
                        end = self.expect_sym("]")?.end;
                    } else {
                        break;
                    }
                }
                Ok(Ast {
                    kind: AstKind::Path(path),
                    span: Span {
                        start: span.start,
                        end,
                    },
                })
            }
            t => err(
                format!("expected an expression, found {}", describe(&t)),
                span,
            ),
        }
    }
}

fn bin(op: Binary, a: Ast, b: Ast) -> Ast {
    let span = Span {
        start: a.span.start,
        end: b.span.end,
    };
    Ast {
        kind: AstKind::Binary(op, Box::new(a), Box::new(b)),
        span,
    }
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(v) => format!("number `{v}`"),
        Tok::Ident(s) => format!("`{s}`"),
        Tok::Sym(s) => format!("`{s}`"),
        Tok::End => "end of text".to_string(),
    }
}

/// Parses an expression.
///
/// # Errors
/// On a syntax error, with its span.
pub fn parse_expr(src: &str) -> Result<Ast, ParseError> {
    let mut p = Parser {
        toks: Lexer::run(src)?,
        pos: 0,
    };
    let e = p.expr()?;
    if !matches!(p.peek(), Tok::End) {
        return err(
            format!("unexpected {} after the expression", describe(p.peek())),
            p.span(),
        );
    }
    Ok(e)
}

/// Parses an equation `lhs = rhs`.
///
/// # Errors
/// On a syntax error, with its span.
pub fn parse_equation(src: &str) -> Result<EquationAst, ParseError> {
    let mut p = Parser {
        toks: Lexer::run(src)?,
        pos: 0,
    };
    let lhs = p.expr()?;
    if !p.is_sym("=") {
        return err(
            format!("expected `=` in equation, found {}", describe(p.peek())),
            p.span(),
        );
    }
    p.bump();
    let rhs = p.expr()?;
    if !matches!(p.peek(), Tok::End) {
        return err(
            format!("unexpected {} after the equation", describe(p.peek())),
            p.span(),
        );
    }
    Ok(EquationAst { lhs, rhs })
}

/// Name resolution for [`lower`].
pub trait Resolver {
    /// The expression for a name (a variable, parameter, port variable...). `Err(message)` if
    /// the name is unknown (include a "did you mean" in the message where possible).
    fn name(&mut self, arena: &mut Arena, path: &str) -> Result<ExprId, String>;

    /// The time derivative of symbol `s` (for `der(...)`): a derivative symbol for a state, zero
    /// for a parameter. `Err(message)` if `s` cannot be differentiated.
    fn der(&mut self, arena: &mut Arena, s: SymId) -> Result<ExprId, String>;

    /// A function the caller defines (such as `inStream(port.h)` or a medium property), or
    /// `None` if `name` is not one of its functions. Receives the syntax of the arguments so
    /// that it may treat them as names.
    fn call(
        &mut self,
        _arena: &mut Arena,
        _name: &str,
        _args: &[Ast],
    ) -> Option<Result<ExprId, String>> {
        None
    }
}

/// Builds the expression for `ast` in `arena`.
///
/// # Errors
/// Unknown names or functions and wrong argument counts, with the span of the offending node.
pub fn lower(arena: &mut Arena, ast: &Ast, res: &mut dyn Resolver) -> Result<ExprId, ParseError> {
    let sp = ast.span;
    Ok(match &ast.kind {
        AstKind::Number(v) => arena.constant(*v),
        AstKind::Path(p) => match p.as_str() {
            "time" => arena.time(),
            "pi" => arena.constant(std::f64::consts::PI),
            _ => res.name(arena, p).map_err(|m| ParseError {
                message: m,
                span: sp,
            })?,
        },
        AstKind::Neg(a) => {
            let x = lower(arena, a, res)?;
            arena.neg(x)
        }
        AstKind::Not(a) => {
            let x = lower(arena, a, res)?;
            arena.unary(Unary::Not, x)
        }
        AstKind::Binary(op, a, b) => {
            let x = lower(arena, a, res)?;
            let y = lower(arena, b, res)?;
            arena.binary(*op, x, y)
        }
        AstKind::Rel(op, a, b) => {
            let x = lower(arena, a, res)?;
            let y = lower(arena, b, res)?;
            arena.relation(*op, x, y, true)
        }
        AstKind::If(c, a, b) => {
            let c = lower(arena, c, res)?;
            let x = lower(arena, a, res)?;
            let y = lower(arena, b, res)?;
            arena.if_then_else(c, x, y)
        }
        AstKind::Call(name, args) => {
            if let Some(r) = res.call(arena, name, args) {
                return r.map_err(|m| ParseError {
                    message: m,
                    span: sp,
                });
            }
            lower_builtin(arena, name, args, sp, res)?
        }
    })
}

/// `name(args...)` as a call of `f`: the arguments lowered through `res`, the arity checked with a
/// message that names the function as the text calls it (`f`'s own name may be qualified, e.g.
/// by its file). For [`Resolver::call`] implementations that call registered functions.
///
/// # Errors
/// A wrong number of arguments, or an argument that does not lower.
pub fn lower_call(
    arena: &mut Arena,
    name: &str,
    f: Arc<dyn ExternalFunction>,
    args: &[Ast],
    res: &mut dyn Resolver,
) -> Result<ExprId, String> {
    if args.len() != f.arity() {
        return Err(format!(
            "function `{name}` takes {} argument(s), got {}",
            f.arity(),
            args.len()
        ));
    }
    let mut v = Vec::with_capacity(args.len());
    for a in args {
        v.push(lower(arena, a, res).map_err(|e| e.message)?);
    }
    arena.call(f, &v)
}

/// Whether `name` is a built-in function of the equation syntax (user functions may not take
/// these names).
pub fn is_builtin_function(name: &str) -> bool {
    BUILTINS.contains(&name) || name == "inStream"
}

const BUILTINS: &[&str] = &[
    "der",
    "exp",
    "log",
    "ln",
    "sqrt",
    "sin",
    "cos",
    "tan",
    "atan",
    "tanh",
    "abs",
    "sign",
    "min",
    "max",
    "atan2",
    "pow",
    "hypot",
    "noEvent",
    "regRoot",
    "regSquare",
];

fn lower_builtin(
    arena: &mut Arena,
    name: &str,
    args: &[Ast],
    sp: Span,
    res: &mut dyn Resolver,
) -> Result<ExprId, ParseError> {
    let want = match name {
        "der" | "exp" | "log" | "ln" | "sqrt" | "sin" | "cos" | "tan" | "atan" | "tanh" | "abs"
        | "sign" | "noEvent" => 1,
        "min" | "max" | "atan2" | "pow" | "hypot" | "regRoot" | "regSquare" => 2,
        _ => {
            let hint = crate::did_you_mean(name, BUILTINS.iter().copied())
                .map(|s| format!("; did you mean `{s}`?"))
                .unwrap_or_default();
            return err(format!("unknown function `{name}`{hint}"), sp);
        }
    };
    if args.len() != want {
        return err(
            format!("`{name}` takes {want} argument(s), got {}", args.len()),
            sp,
        );
    }
    if name == "noEvent" {
        let x = lower(arena, &args[0], res)?;
        return Ok(strip_events(arena, x));
    }
    let mut v = Vec::with_capacity(2);
    for a in args {
        v.push(lower(arena, a, res)?);
    }
    let e = match name {
        "der" => return der_of(arena, v[0], res, sp),
        "exp" => arena.unary(Unary::Exp, v[0]),
        "log" | "ln" => arena.unary(Unary::Log, v[0]),
        "sqrt" => arena.unary(Unary::Sqrt, v[0]),
        "sin" => arena.unary(Unary::Sin, v[0]),
        "cos" => arena.unary(Unary::Cos, v[0]),
        "tan" => arena.unary(Unary::Tan, v[0]),
        "atan" => arena.unary(Unary::Atan, v[0]),
        "tanh" => arena.unary(Unary::Tanh, v[0]),
        "abs" => arena.unary(Unary::Abs, v[0]),
        "sign" => arena.unary(Unary::Sign, v[0]),
        "min" => arena.binary(Binary::Min, v[0], v[1]),
        "max" => arena.binary(Binary::Max, v[0], v[1]),
        "atan2" => arena.binary(Binary::Atan2, v[0], v[1]),
        "pow" => arena.pow(v[0], v[1]),
        "hypot" => {
            let a2 = arena.mul(v[0], v[0]);
            let b2 = arena.mul(v[1], v[1]);
            let s = arena.add(a2, b2);
            arena.unary(Unary::Sqrt, s)
        }
        "regRoot" => arena.reg_root(v[0], v[1]),
        "regSquare" => arena.reg_square(v[0], v[1]),
        _ => unreachable!("checked above"),
    };
    Ok(e)
}

/// `der(x)`: the total time derivative of the expression, with symbol derivatives from the
/// resolver. The symbols are resolved first so the arena is only borrowed once at a time.
fn der_of(
    arena: &mut Arena,
    x: ExprId,
    res: &mut dyn Resolver,
    sp: Span,
) -> Result<ExprId, ParseError> {
    let mut syms = Vec::new();
    arena.symbols(x, &mut syms);
    let mut ders = Vec::with_capacity(syms.len());
    for &s in &syms {
        let d = res.der(arena, s).map_err(|m| ParseError {
            message: m,
            span: sp,
        })?;
        ders.push(d);
    }
    let zero = arena.zero();
    arena
        .time_derivative(x, &mut |s| match syms.binary_search(&s) {
            Ok(k) => ders[k],
            Err(_) => zero,
        })
        .map_err(|e| ParseError {
            message: e.to_string(),
            span: sp,
        })
}

/// Turns every event relation under `e` into a live (non-event) relation (what `noEvent(e)`
/// lowers to; public so that callers replaying a lowering build the same nodes).
pub fn strip_events(arena: &mut Arena, e: ExprId) -> ExprId {
    use crate::arena::Node;
    let order = arena.reachable(&[e]);
    let mut map = rustc_hash::FxHashMap::default();
    for n in order {
        let get =
            |m: &rustc_hash::FxHashMap<ExprId, ExprId>, x: ExprId| m.get(&x).copied().unwrap_or(x);
        let new = match arena.node(n) {
            Node::Rel { op, a, b, .. } => {
                let (a, b) = (get(&map, a), get(&map, b));
                arena.relation(op, a, b, false)
            }
            Node::Unary(op, a) => {
                let a = get(&map, a);
                arena.unary(op, a)
            }
            Node::Binary(op, a, b) => {
                let (a, b) = (get(&map, a), get(&map, b));
                arena.binary(op, a, b)
            }
            Node::If(c, a, b) => {
                let (c, a, b) = (get(&map, c), get(&map, a), get(&map, b));
                arena.if_then_else(c, a, b)
            }
            _ => n,
        };
        if new != n {
            map.insert(n, new);
        }
    }
    map.get(&e).copied().unwrap_or(e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arena::SymId;

    struct Names(Vec<&'static str>);
    impl Resolver for Names {
        fn name(&mut self, arena: &mut Arena, path: &str) -> Result<ExprId, String> {
            match self.0.iter().position(|n| *n == path) {
                Some(i) => Ok(arena.sym(SymId(i as u32))),
                None => Err(format!("unknown name `{path}`")),
            }
        }
        fn der(&mut self, arena: &mut Arena, s: SymId) -> Result<ExprId, String> {
            Ok(arena.sym(SymId(100 + s.0)))
        }
    }

    #[test]
    fn precedence_and_values() {
        let mut ar = Arena::new();
        let mut r = Names(vec!["x", "port.T"]);
        let ast = parse_expr("-x^2 + 3*port.T/2 - 1").unwrap();
        let e = lower(&mut ar, &ast, &mut r).unwrap();
        let v = ar.eval(e, &mut |s| if s == SymId(0) { 3.0 } else { 4.0 }, 0.0);
        assert_eq!(v, -9.0 + 6.0 - 1.0);
        let ast = parse_expr("if x > 1 then 2 elseif x > 0 then 1 else 0").unwrap();
        let e = lower(&mut ar, &ast, &mut r).unwrap();
        assert_eq!(ar.eval(e, &mut |_| 0.5, 0.0), 1.0);
        let ast = parse_expr("2^3^2").unwrap();
        let e = lower(&mut ar, &ast, &mut r).unwrap();
        assert_eq!(ar.as_const(e), Some(512.0));
    }

    #[test]
    fn der_of_expression_uses_chain_rule() {
        let mut ar = Arena::new();
        let mut r = Names(vec!["x"]);
        let eq = parse_equation("C*der(x^2) = 0").unwrap();
        let e = lower(&mut ar, &eq.lhs, &mut r).unwrap_err();
        assert!(e.message.contains("unknown name `C`"), "{e}");
        assert_eq!(e.span, Span { start: 0, end: 1 });
        let eq = parse_equation("der(x^2) = 0").unwrap();
        let e = lower(&mut ar, &eq.lhs, &mut r).unwrap();
        // d/dt x^2 = 2 x der(x)
        let v = ar.eval(e, &mut |s| if s == SymId(0) { 3.0 } else { 5.0 }, 0.0);
        assert_eq!(v, 30.0);
    }

    #[test]
    fn errors_carry_spans() {
        let e = parse_equation("x + = 2").unwrap_err();
        assert_eq!(e.span.start, 4);
        let e = parse_equation("x + 2").unwrap_err();
        assert!(e.message.contains("expected `=`"));
        let e = parse_expr("x $ 2").unwrap_err();
        assert_eq!(e.span, Span { start: 2, end: 3 });
        let mut ar = Arena::new();
        let ast = parse_expr("1 + sinn(x)").unwrap();
        let e = lower(&mut ar, &ast, &mut Names(vec!["x"])).unwrap_err();
        assert!(e.message.contains("did you mean `sin`"), "{e}");
        assert_eq!(e.span.start, 4);
    }
}

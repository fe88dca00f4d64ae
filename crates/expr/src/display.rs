//! Printing expressions as text in the syntax [`crate::parse`] reads, for diagnostics and reports.

use std::fmt::Write;

use crate::arena::{Arena, Binary, ExprId, Node, RelOp, SymId, Unary};

fn prec(arena: &Arena, e: ExprId) -> u8 {
    match arena.node(e) {
        Node::If(..) => 0,
        Node::Binary(Binary::Or, ..) => 1,
        Node::Binary(Binary::And, ..) => 2,
        Node::Unary(Unary::Not, _) => 3,
        Node::Rel { .. } => 4,
        Node::Binary(Binary::Add | Binary::Sub, ..) => 5,
        Node::Binary(Binary::Mul | Binary::Div, ..) => 6,
        Node::Unary(Unary::Neg, _) => 7,
        Node::Binary(Binary::Pow, ..) => 8,
        Node::Const(bits) if f64::from_bits(bits) < 0.0 => 7,
        _ => 9,
    }
}

impl Arena {
    /// Formats `e` with symbol names from `name`. Deeply nested expressions are printed fully;
    /// use [`Arena::display_limited`] in diagnostics.
    pub fn display(&self, e: ExprId, name: &dyn Fn(SymId) -> String) -> String {
        self.display_limited(e, name, usize::MAX)
    }

    /// Formats `e`, eliding subexpressions (as `...`) once `budget` characters are written.
    pub fn display_limited(
        &self,
        e: ExprId,
        name: &dyn Fn(SymId) -> String,
        budget: usize,
    ) -> String {
        let mut out = String::new();
        self.write(e, name, &mut out, budget, 0);
        out
    }

    fn write(
        &self,
        e: ExprId,
        name: &dyn Fn(SymId) -> String,
        out: &mut String,
        budget: usize,
        depth: usize,
    ) {
        if out.len() > budget || depth > 200 {
            out.push_str("...");
            return;
        }
        let p = prec(self, e);
        let sub = |x: ExprId, min: u8, out: &mut String| {
            let paren = prec(self, x) < min;
            if paren {
                out.push('(');
            }
            self.write(x, name, out, budget, depth + 1);
            if paren {
                out.push(')');
            }
        };
        match self.node(e) {
            Node::Const(bits) => {
                let _ = write!(out, "{}", f64::from_bits(bits));
            }
            Node::Sym(s) => out.push_str(&name(s)),
            Node::Time => out.push_str("time"),
            Node::Unary(Unary::Neg, a) => {
                out.push('-');
                sub(a, 7, out);
            }
            Node::Unary(Unary::Not, a) => {
                out.push_str("not ");
                sub(a, 3, out);
            }
            Node::Unary(op, a) => {
                let f = match op {
                    Unary::Exp => "exp",
                    Unary::Log => "log",
                    Unary::Sqrt => "sqrt",
                    Unary::Sin => "sin",
                    Unary::Cos => "cos",
                    Unary::Tan => "tan",
                    Unary::Atan => "atan",
                    Unary::Tanh => "tanh",
                    Unary::Abs => "abs",
                    Unary::Sign => "sign",
                    Unary::Neg | Unary::Not => unreachable!(),
                };
                out.push_str(f);
                out.push('(');
                self.write(a, name, out, budget, depth + 1);
                out.push(')');
            }
            Node::Binary(op, a, b) => {
                let infix = match op {
                    Binary::Add => Some((" + ", 5, 6)),
                    Binary::Sub => Some((" - ", 5, 6)),
                    Binary::Mul => Some(("*", 6, 7)),
                    Binary::Div => Some(("/", 6, 7)),
                    Binary::Pow => Some(("^", 9, 8)),
                    Binary::And => Some((" and ", 2, 3)),
                    Binary::Or => Some((" or ", 1, 2)),
                    _ => None,
                };
                if let Some((s, l, r)) = infix {
                    sub(a, l, out);
                    out.push_str(s);
                    sub(b, r, out);
                } else {
                    let f = match op {
                        Binary::Atan2 => "atan2",
                        Binary::Min => "min",
                        _ => "max",
                    };
                    out.push_str(f);
                    out.push('(');
                    self.write(a, name, out, budget, depth + 1);
                    out.push_str(", ");
                    self.write(b, name, out, budget, depth + 1);
                    out.push(')');
                }
            }
            Node::Rel { op, a, b, event } => {
                if !event {
                    out.push_str("noEvent(");
                }
                sub(a, 5, out);
                out.push_str(match op {
                    RelOp::Lt => " < ",
                    RelOp::Le => " <= ",
                    RelOp::Gt => " > ",
                    RelOp::Ge => " >= ",
                });
                sub(b, 5, out);
                if !event {
                    out.push(')');
                }
            }
            Node::If(c, a, b) => {
                out.push_str("if ");
                self.write(c, name, out, budget, depth + 1);
                out.push_str(" then ");
                self.write(a, name, out, budget, depth + 1);
                out.push_str(" else ");
                self.write(b, name, out, budget, depth + 1);
            }
            Node::Call { func, .. } => {
                out.push_str(self.func(func).name());
                out.push('(');
                for (i, &x) in self.call_args(e).iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    self.write(x, name, out, budget, depth + 1);
                }
                out.push(')');
            }
        }
        let _ = p;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse::{lower, parse_expr, Resolver};

    struct R;
    impl Resolver for R {
        fn name(&mut self, arena: &mut Arena, path: &str) -> Result<ExprId, String> {
            Ok(arena.sym(SymId(path.as_bytes()[0] as u32)))
        }
        fn der(&mut self, arena: &mut Arena, s: SymId) -> Result<ExprId, String> {
            Ok(arena.sym(s))
        }
    }

    #[test]
    fn round_trips_through_the_parser() {
        let mut ar = Arena::new();
        for src in [
            "a - (b - c)",
            "-(a + b)*c",
            "a^(b^c)",
            "(a^b)^c",
            "a/(b*c)",
            "if a > b then a else -b",
        ] {
            let e = lower(&mut ar, &parse_expr(src).unwrap(), &mut R).unwrap();
            let text = ar.display(e, &|s| ((s.0 as u8) as char).to_string());
            let e2 = lower(&mut ar, &parse_expr(&text).unwrap(), &mut R).unwrap();
            assert_eq!(e, e2, "{src} printed as {text}");
        }
    }
}

//! Compilation of expressions to a flat instruction program.
//!
//! A [`Program`] is a straight-line list of instructions over a register file: instruction `i`
//! writes register `i`, and operands name earlier registers. Evaluating it is one pass over a
//! slice with no tree walking, no hashing and no allocation (the registers live in a
//! [`Workspace`] made once). Shared subexpressions of all outputs are computed once, because the
//! arena already shares them.
//!
//! Inputs are read from *banks* of values (for example: states, derivatives, algebraic unknowns,
//! parameters), so that a caller never copies its vectors into the program.

use std::sync::Arc;

use rustc_hash::FxHashMap;

use crate::arena::{eval_binary, eval_unary, Arena, Binary, ExprId, Node, RelOp, SymId, Unary};
use crate::external::ExternalFunction;

/// Where a symbol's value is read from: `banks[bank][index]`.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Hash)]
pub struct Slot {
    /// Which input bank.
    pub bank: u8,
    /// Index within the bank.
    pub index: u32,
}

/// Error while compiling a program.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProgramError {
    /// A symbol has no slot.
    #[error("symbol {0:?} has no input slot")]
    UnboundSymbol(SymId),
}

/// The event relations of a model: every [`Node::Rel`] with `event: true` reachable from a set of
/// roots gets a stable index. Programs compiled with the same table read frozen relation values
/// from the same positions, and the indicator of relation `k` is `a_k - b_k`.
#[derive(Debug, Clone, Default)]
pub struct RelationTable {
    index: FxHashMap<ExprId, u32>,
    relations: Vec<(ExprId, RelOp, ExprId, ExprId)>,
}

impl RelationTable {
    /// Collects the event relations reachable from `roots`, in ascending node order.
    pub fn collect(arena: &Arena, roots: &[ExprId]) -> Self {
        let mut t = Self::default();
        let mut marks = Marks::reachable(arena, roots);
        let _ = marks.for_each(|_, n| {
            if let Node::Rel {
                op,
                a,
                b,
                event: true,
            } = arena.node(n)
            {
                t.index.insert(n, t.relations.len() as u32);
                t.relations.push((n, op, a, b));
            }
            Ok::<(), ()>(())
        });
        t
    }

    /// Number of relations.
    pub fn len(&self) -> usize {
        self.relations.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.relations.is_empty()
    }

    /// The index of relation node `e`, if it is one.
    pub fn index_of(&self, e: ExprId) -> Option<u32> {
        self.index.get(&e).copied()
    }

    /// Relation `k` as `(node, op, a, b)`.
    pub fn get(&self, k: usize) -> (ExprId, RelOp, ExprId, ExprId) {
        self.relations[k]
    }

    /// The event indicators `a_k - b_k`, one per relation, as expressions (compile them into a
    /// program to evaluate them).
    pub fn indicators(&self, arena: &mut Arena) -> Vec<ExprId> {
        self.relations
            .iter()
            .map(|&(_, _, a, b)| arena.sub(a, b))
            .collect()
    }
}

#[derive(Clone, Copy, Debug)]
enum Instr {
    Const(f64),
    Load {
        bank: u8,
        index: u32,
    },
    Time,
    Unary(Unary, u32),
    Binary(Binary, u32, u32),
    Rel {
        op: RelOp,
        a: u32,
        b: u32,
        frozen: u32,
    },
    Select(u32, u32, u32),
    Call {
        func: u32,
        args: u32,
        n: u32,
    },
}

/// A compiled, allocation-free evaluator of several expressions at once.
#[derive(Clone)]
pub struct Program {
    instrs: Vec<Instr>,
    outputs: Vec<u32>,
    call_args: Vec<u32>,
    funcs: Vec<Arc<dyn ExternalFunction>>,
    max_args: usize,
}

impl std::fmt::Debug for Program {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Program")
            .field("instructions", &self.instrs.len())
            .field("outputs", &self.outputs.len())
            .finish()
    }
}

/// Registers and scratch space for one evaluating thread of a [`Program`].
#[derive(Debug, Clone)]
pub struct Workspace {
    regs: Vec<f64>,
    args: Vec<f64>,
}

/// What a program reads while it runs.
#[derive(Debug, Clone, Copy)]
pub struct EvalContext<'a> {
    /// Input banks, indexed by [`Slot::bank`].
    pub banks: &'a [&'a [f64]],
    /// Simulation time.
    pub time: f64,
    /// Frozen values of event relations (indexed as in the [`RelationTable`]), or `None` to
    /// evaluate every relation live (during event iteration and initialization).
    pub relations: Option<&'a [bool]>,
}

/// A set of arena nodes as a bitset over their ids plus, per 64-id word, the number of members in
/// earlier words, so the rank of a member (its position in the ascending order of the set) is one
/// read and one popcount: about 0.2 bytes per arena node, where a scratch's per-node stamps and
/// positions are 8 (and a query on a second thread needs a second scratch, which then stays in
/// the arena's pool).
pub(crate) struct Marks {
    /// Bit `i % 64` of word `i / 64`: node `i` is a member.
    bits: Vec<u64>,
    /// Members in the words before each word of `lo..end` (filled by [`Marks::for_each`]).
    rank: Vec<u32>,
    /// The words holding members are within `lo..end`.
    lo: usize,
    end: usize,
}

impl Marks {
    /// An empty set over an arena of `n` nodes.
    pub(crate) fn new(n: usize) -> Self {
        // `vec![0; n]` maps fresh zeroed pages; only the words that get a mark are touched.
        Self {
            bits: vec![0u64; n.div_ceil(64)],
            rank: Vec::new(),
            lo: 0,
            end: 0,
        }
    }

    /// Adds `e`. During [`Marks::close_down`], only nodes below the one being visited.
    #[inline]
    pub(crate) fn mark(&mut self, e: ExprId) {
        let w = e.index() / 64;
        self.bits[w] |= 1 << (e.index() % 64);
        self.end = self.end.max(w + 1);
    }

    /// Every node reachable from `roots`.
    pub(crate) fn reachable(arena: &Arena, roots: &[ExprId]) -> Self {
        let mut m = Self::new(arena.len());
        for &r in roots {
            m.mark(r);
        }
        m.close_down(|m, e| match arena.node(e) {
            Node::Const(_) | Node::Sym(_) | Node::Time => {}
            Node::Unary(_, a) => m.mark(a),
            Node::Binary(_, a, b) | Node::Rel { a, b, .. } => {
                m.mark(a);
                m.mark(b);
            }
            Node::If(c, a, b) => {
                m.mark(c);
                m.mark(a);
                m.mark(b);
            }
            Node::Call { start, len, .. } => {
                for &c in &arena.args[start as usize..(start + len) as usize] {
                    m.mark(c);
                }
            }
        });
        m
    }

    /// Calls `visit(self, e)` for every member `e` in descending id order, including the members
    /// `visit` adds below `e` on the way. Children have smaller ids than their parents, so marking
    /// children in `visit` closes the set downwards (a traversal without a stack).
    pub(crate) fn close_down(&mut self, mut visit: impl FnMut(&mut Self, ExprId)) {
        let mut lo = self.end;
        for w in (0..self.end).rev() {
            let mut below = u64::MAX;
            loop {
                let m = self.bits[w] & below;
                if m == 0 {
                    break;
                }
                let b = 63 - m.leading_zeros();
                below = (1u64 << b) - 1;
                visit(self, ExprId((w * 64) as u32 + b));
            }
            if self.bits[w] != 0 {
                lo = w;
            }
        }
        self.lo = lo;
    }

    /// Calls `visit(self, e)` for every member `e` in ascending id order (children before
    /// parents), filling the ranks on the way: inside `visit`, [`Marks::pos_of`] answers for `e`
    /// and every member below it. Call after the last [`Marks::close_down`].
    pub(crate) fn for_each<E>(
        &mut self,
        mut visit: impl FnMut(&Self, ExprId) -> Result<(), E>,
    ) -> Result<(), E> {
        self.rank = Vec::with_capacity(self.end.saturating_sub(self.lo));
        let mut count = 0u32;
        for w in self.lo..self.end {
            self.rank.push(count);
            let mut m = self.bits[w];
            count += m.count_ones();
            while m != 0 {
                visit(self, ExprId((w * 64) as u32 + m.trailing_zeros()))?;
                m &= m - 1;
            }
        }
        Ok(())
    }

    /// Number of members.
    pub(crate) fn count(&self) -> usize {
        self.bits[self.lo.min(self.end)..self.end]
            .iter()
            .map(|w| w.count_ones() as usize)
            .sum()
    }

    /// The position of member `e` in the ascending order of the members (inside or after
    /// [`Marks::for_each`]).
    #[inline]
    pub(crate) fn pos_of(&self, e: ExprId) -> usize {
        let (w, b) = (e.index() / 64, e.index() % 64);
        let below = self.bits[w] & ((1u64 << b) - 1);
        (self.rank[w - self.lo] + below.count_ones()) as usize
    }
}

impl Program {
    /// Compiles `outputs` (evaluated in this order into the output slice). `slot(s)` says where
    /// symbol `s` is read from. Event relations found in `relations` read their frozen value when
    /// the context supplies one.
    ///
    /// # Errors
    /// When a symbol has no slot.
    pub fn compile(
        arena: &Arena,
        outputs: &[ExprId],
        slot: &mut dyn FnMut(SymId) -> Option<Slot>,
        relations: &RelationTable,
    ) -> Result<Program, ProgramError> {
        // Instruction i computes the i-th reachable node in id order, so a node's register is its
        // rank in the reachable set.
        let mut marks = Marks::reachable(arena, outputs);
        let mut instrs = Vec::with_capacity(marks.count());
        let mut call_args = Vec::new();
        let mut funcs: Vec<Arc<dyn ExternalFunction>> = Vec::new();
        let mut func_index: Vec<u32> = Vec::new();
        let mut max_args = 0;
        marks.for_each(|marks, e| {
            let r = |x: ExprId| marks.pos_of(x) as u32;
            let ins = match arena.node(e) {
                Node::Const(bits) => Instr::Const(f64::from_bits(bits)),
                Node::Sym(s) => {
                    let sl = slot(s).ok_or(ProgramError::UnboundSymbol(s))?;
                    Instr::Load {
                        bank: sl.bank,
                        index: sl.index,
                    }
                }
                Node::Time => Instr::Time,
                Node::Unary(op, a) => Instr::Unary(op, r(a)),
                Node::Binary(op, a, b) => Instr::Binary(op, r(a), r(b)),
                Node::Rel { op, a, b, event } => Instr::Rel {
                    op,
                    a: r(a),
                    b: r(b),
                    // Only event relations are in the table.
                    frozen: if event {
                        relations.index_of(e).unwrap_or(u32::MAX)
                    } else {
                        u32::MAX
                    },
                },
                Node::If(c, a, b) => Instr::Select(r(c), r(a), r(b)),
                Node::Call { func, .. } => {
                    let k = func.0 as usize;
                    if func_index.len() <= k {
                        func_index.resize(k + 1, u32::MAX);
                    }
                    if func_index[k] == u32::MAX {
                        func_index[k] = funcs.len() as u32;
                        funcs.push(arena.func(func).clone());
                    }
                    let args = arena.call_args(e);
                    let start = call_args.len() as u32;
                    call_args.extend(args.iter().map(|&a| r(a)));
                    max_args = max_args.max(args.len());
                    Instr::Call {
                        func: func_index[k],
                        args: start,
                        n: args.len() as u32,
                    }
                }
            };
            instrs.push(ins);
            Ok(())
        })?;
        let outputs = outputs.iter().map(|&o| marks.pos_of(o) as u32).collect();
        Ok(Program {
            instrs,
            outputs,
            call_args,
            funcs,
            max_args,
        })
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Number of instructions (a measure of evaluation cost).
    pub fn n_instructions(&self) -> usize {
        self.instrs.len()
    }

    /// A workspace sized for this program.
    pub fn workspace(&self) -> Workspace {
        Workspace {
            regs: vec![0.0; self.instrs.len()],
            args: vec![0.0; self.max_args],
        }
    }

    /// Grows `ws` to fit this program (a workspace made for a smaller program, or an empty
    /// one); allocates only when it is too small.
    pub fn fit(&self, ws: &mut Workspace) {
        if ws.regs.len() < self.instrs.len() {
            ws.regs.resize(self.instrs.len(), 0.0);
        }
        if ws.args.len() < self.max_args {
            ws.args.resize(self.max_args, 0.0);
        }
    }

    /// Evaluates every output into `out` (`out.len() == self.n_outputs()`).
    ///
    /// # Panics
    /// If the workspace was made for another program or `out` or a bank is too short: these are
    /// programming errors of the caller, not input errors.
    pub fn eval(&self, ws: &mut Workspace, ctx: &EvalContext<'_>, out: &mut [f64]) {
        let regs = &mut ws.regs[..self.instrs.len()];
        for i in 0..self.instrs.len() {
            let v = match self.instrs[i] {
                Instr::Const(c) => c,
                Instr::Load { bank, index } => ctx.banks[bank as usize][index as usize],
                Instr::Time => ctx.time,
                Instr::Unary(op, a) => eval_unary(op, regs[a as usize]),
                Instr::Binary(op, a, b) => eval_binary(op, regs[a as usize], regs[b as usize]),
                Instr::Rel { op, a, b, frozen } => {
                    let holds = match (ctx.relations, frozen) {
                        (Some(state), k) if k != u32::MAX => state[k as usize],
                        _ => op.holds(regs[a as usize], regs[b as usize]),
                    };
                    f64::from(u8::from(holds))
                }
                Instr::Select(c, a, b) => {
                    if regs[c as usize] != 0.0 {
                        regs[a as usize]
                    } else {
                        regs[b as usize]
                    }
                }
                Instr::Call { func, args, n } => {
                    let argv = &mut ws.args[..n as usize];
                    for (k, slot) in argv.iter_mut().enumerate() {
                        *slot = regs[self.call_args[args as usize + k] as usize];
                    }
                    self.funcs[func as usize].eval(argv)
                }
            };
            regs[i] = v;
        }
        for (o, &r) in out.iter_mut().zip(&self.outputs) {
            *o = regs[r as usize];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Marks::reachable` is `Arena::reachable`, ranks are positions, across word boundaries and
    /// with shared and repeated roots.
    #[test]
    fn marks_are_the_reachable_set_in_order() {
        let mut ar = Arena::new();
        let mut ids: Vec<ExprId> = (0..5).map(|k| ar.sym(SymId(k))).collect();
        for k in 0..400usize {
            let a = ids[k % ids.len()];
            let b = ids[(k * 7 + 3) % ids.len()];
            let e = match k % 3 {
                0 => ar.add(a, b),
                1 => ar.mul(a, b),
                _ => ar.unary(Unary::Sin, a),
            };
            ids.push(e);
        }
        for roots in [
            vec![],
            vec![ids[2]],
            vec![ids[300], ids[150], ids[300], ids[399]],
        ] {
            let want = ar.reachable(&roots);
            let mut m = Marks::reachable(&ar, &roots);
            assert_eq!(m.count(), want.len());
            let mut got = Vec::new();
            let _ = m.for_each(|m, e| {
                assert_eq!(m.pos_of(e), got.len());
                got.push(e);
                Ok::<(), ()>(())
            });
            assert_eq!(got, want);
        }
    }

    #[test]
    fn program_matches_interpreter() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let p = ar.sym(SymId(1));
        let t = ar.time();
        let xp = ar.mul(x, p);
        let s = ar.unary(Unary::Sin, xp);
        let e1 = ar.add(s, t);
        let c = ar.relation(RelOp::Gt, x, p, true);
        let e2 = ar.if_then_else(c, x, p);
        let rel = RelationTable::collect(&ar, &[e1, e2]);
        assert_eq!(rel.len(), 1);
        let prog = Program::compile(
            &ar,
            &[e1, e2],
            &mut |s| {
                Some(Slot {
                    bank: s.0 as u8,
                    index: 0,
                })
            },
            &rel,
        )
        .unwrap();
        let mut ws = prog.workspace();
        let mut out = [0.0; 2];
        let xb = [2.0];
        let pb = [3.0];
        let banks: [&[f64]; 2] = [&xb, &pb];
        prog.eval(
            &mut ws,
            &EvalContext {
                banks: &banks,
                time: 0.5,
                relations: None,
            },
            &mut out,
        );
        assert_eq!(out[0], (6.0f64).sin() + 0.5);
        assert_eq!(out[1], 3.0);
        // Frozen relation says x > p holds: selects x although it does not hold live.
        prog.eval(
            &mut ws,
            &EvalContext {
                banks: &banks,
                time: 0.5,
                relations: Some(&[true]),
            },
            &mut out,
        );
        assert_eq!(out[1], 2.0);
    }
}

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

mod tape;
pub use tape::ProgramJacobian;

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
        if !arena.has_event_relations() {
            // None exists at all: the traversal of every root (a whole model) would find none.
            return t;
        }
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

/// What an instruction computes, from its operands [`Instr::a`] and [`Instr::b`] and, for the
/// three-operand kinds, the next word of [`Program::extra`].
#[derive(Clone, Copy, Debug)]
enum Op {
    /// A constant: the bits of the `f64` are `a | b << 32`.
    Const,
    /// `banks[bank][a]`.
    Load(u8),
    /// The simulation time.
    Time,
    /// `op(reg a)`.
    Unary(Unary),
    /// `op(reg a, reg b)`.
    Binary(Binary),
    /// `op(reg a, reg b)` as 0 or 1; the next extra word is the relation's index in the frozen
    /// relations, or `u32::MAX` when it is always evaluated live.
    Rel(RelOp),
    /// `reg a != 0 ? reg b : reg e` with `e` the next extra word.
    Select,
    /// The function at the next extra word applied to the registers `call_args[a..a + b]`.
    Call,
}

/// One instruction in 12 bytes: a Jacobian program of a large model has tens of millions,
/// alive at the compile's peak memory, and an enum with an `f64` or three operands inline would
/// take 16. The rare third operand goes to [`Program::extra`], read in instruction order.
#[derive(Clone, Copy, Debug)]
struct Instr {
    op: Op,
    a: u32,
    b: u32,
}

const _: () = assert!(std::mem::size_of::<Instr>() == 12);

impl Instr {
    fn new(op: Op, a: u32, b: u32) -> Self {
        Self { op, a, b }
    }
}

/// In [`Program::outputs`]: the output is the negation of the register in the other bits. A
/// Jacobian entry that is `-(partial)` (a row `-x` or `c - x`, with nothing else reading the
/// row) then takes no `Neg` instruction: writing `-r` gives the same bits.
const NEG_OUT: u32 = 1 << 31;

/// The register an output reads (without its [`NEG_OUT`] flag).
#[inline]
fn out_reg(o: u32) -> u32 {
    o & !NEG_OUT
}

/// A compiled, allocation-free evaluator of several expressions at once.
#[derive(Clone)]
pub struct Program {
    instrs: Vec<Instr>,
    /// The third operands of [`Op::Rel`], [`Op::Select`] and [`Op::Call`] instructions, one per
    /// such instruction, in program order.
    extra: Vec<u32>,
    /// The register of each output, with [`NEG_OUT`] set when it is written negated (only in
    /// Jacobian programs).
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
        let mut extra = Vec::new();
        let mut call_args = Vec::new();
        let mut funcs: Vec<Arc<dyn ExternalFunction>> = Vec::new();
        let mut func_index: Vec<u32> = Vec::new();
        let mut max_args = 0;
        marks.for_each(|marks, e| {
            let r = |x: ExprId| marks.pos_of(x) as u32;
            let ins = match arena.node(e) {
                Node::Const(bits) => Instr::new(Op::Const, bits as u32, (bits >> 32) as u32),
                Node::Sym(s) => {
                    let sl = slot(s).ok_or(ProgramError::UnboundSymbol(s))?;
                    Instr::new(Op::Load(sl.bank), sl.index, 0)
                }
                Node::Time => Instr::new(Op::Time, 0, 0),
                Node::Unary(op, a) => Instr::new(Op::Unary(op), r(a), 0),
                Node::Binary(op, a, b) => Instr::new(Op::Binary(op), r(a), r(b)),
                Node::Rel { op, a, b, event } => {
                    // Only event relations are in the table.
                    extra.push(if event {
                        relations.index_of(e).unwrap_or(u32::MAX)
                    } else {
                        u32::MAX
                    });
                    Instr::new(Op::Rel(op), r(a), r(b))
                }
                Node::If(c, a, b) => {
                    extra.push(r(b));
                    Instr::new(Op::Select, r(c), r(a))
                }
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
                    extra.push(func_index[k]);
                    Instr::new(Op::Call, start, args.len() as u32)
                }
            };
            instrs.push(ins);
            Ok(())
        })?;
        let outputs = outputs.iter().map(|&o| marks.pos_of(o) as u32).collect();
        Ok(Program {
            instrs,
            extra,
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
        // The next word of `extra`.
        let mut x = 0;
        for i in 0..self.instrs.len() {
            let Instr { op, a, b } = self.instrs[i];
            let v = match op {
                Op::Const => f64::from_bits(u64::from(a) | (u64::from(b) << 32)),
                Op::Load(bank) => ctx.banks[bank as usize][a as usize],
                Op::Time => ctx.time,
                Op::Unary(op) => eval_unary(op, regs[a as usize]),
                Op::Binary(op) => eval_binary(op, regs[a as usize], regs[b as usize]),
                Op::Rel(op) => {
                    let frozen = self.extra[x];
                    x += 1;
                    let holds = match (ctx.relations, frozen) {
                        (Some(state), k) if k != u32::MAX => state[k as usize],
                        _ => op.holds(regs[a as usize], regs[b as usize]),
                    };
                    f64::from(u8::from(holds))
                }
                Op::Select => {
                    let e = self.extra[x];
                    x += 1;
                    if regs[a as usize] != 0.0 {
                        regs[b as usize]
                    } else {
                        regs[e as usize]
                    }
                }
                Op::Call => {
                    let func = self.extra[x];
                    x += 1;
                    let argv = &mut ws.args[..b as usize];
                    for (k, slot) in argv.iter_mut().enumerate() {
                        *slot = regs[self.call_args[a as usize + k] as usize];
                    }
                    self.funcs[func as usize].eval(argv)
                }
            };
            regs[i] = v;
        }
        for (o, &r) in out.iter_mut().zip(&self.outputs) {
            let v = regs[out_reg(r) as usize];
            *o = if r & NEG_OUT != 0 { -v } else { v };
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

    /// Every instruction kind (the three-operand ones read their third operand in order) gives
    /// the interpreter's value, bit for bit.
    #[test]
    fn every_instruction_kind_matches_interpreter() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let y = ar.sym(SymId(1));
        let t = ar.time();
        let c = ar.constant(-1.25e-3);
        let f = Arc::new(crate::FnExternal::new(
            "f",
            3,
            |a| a[0] * a[1] - a[2],
            vec![None, None, None],
        ));
        let call = ar.call(f, &[x, y, t]).unwrap();
        let live = ar.relation(RelOp::Lt, x, y, false);
        let event = ar.relation(RelOp::Gt, y, c, true);
        let s1 = ar.if_then_else(live, call, c);
        let s2 = ar.if_then_else(event, x, s1);
        let e = ar.unary(Unary::Exp, y);
        let p = ar.pow(x, e);
        let m = ar.binary(Binary::Max, p, s2);
        let roots = [m, s1, s2, live, event, c, t, call];
        let rel = RelationTable::collect(&ar, &roots);
        let prog = Program::compile(
            &ar,
            &roots,
            &mut |s| {
                Some(Slot {
                    bank: 0,
                    index: s.0,
                })
            },
            &rel,
        )
        .unwrap();
        let mut ws = prog.workspace();
        let mut out = [0.0; 8];
        for (xv, yv, tv) in [(0.5, 1.5, 0.25), (2.0, -0.5, 3.0), (1.0, 1.0, 0.0)] {
            let bank = [xv, yv];
            let banks: [&[f64]; 1] = [&bank];
            prog.eval(
                &mut ws,
                &EvalContext {
                    banks: &banks,
                    time: tv,
                    relations: None,
                },
                &mut out,
            );
            for (k, &r) in roots.iter().enumerate() {
                let want = ar.eval(r, &mut |s| bank[s.0 as usize], tv);
                assert_eq!(
                    out[k].to_bits(),
                    want.to_bits(),
                    "root {k} at {xv}, {yv}, {tv}"
                );
            }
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

    /// Relations without events (inside derivatives, `noEvent`) are no indicators; an arena
    /// without any event relation answers without traversing the roots, one with them finds
    /// exactly the reachable ones.
    #[test]
    fn relation_table_sees_only_reachable_event_relations() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let p = ar.sym(SymId(1));
        let live = ar.relation(RelOp::Gt, x, p, false);
        let e = ar.if_then_else(live, x, p);
        assert!(!ar.has_event_relations());
        assert!(RelationTable::collect(&ar, &[e]).is_empty());
        let unreached = ar.relation(RelOp::Lt, x, p, true);
        assert!(ar.has_event_relations());
        assert!(RelationTable::collect(&ar, &[e]).is_empty());
        let reached = ar.relation(RelOp::Ge, x, p, true);
        let f = ar.if_then_else(reached, p, x);
        let rel = RelationTable::collect(&ar, &[e, f]);
        assert_eq!(rel.len(), 1);
        assert_eq!(rel.index_of(reached), Some(0));
        assert_eq!(rel.index_of(unreached), None);
    }
}

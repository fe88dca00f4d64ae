//! The exact sparse Jacobian of a [`Program`], derived from its instructions.
//!
//! [`Program::jacobian`] runs forward-mode differentiation over the instruction tape: each
//! register gets a sparse gradient (its partials with respect to the inputs the caller
//! differentiates by, sorted by their dense keys), built from its operands' gradients by the
//! same rules as the symbolic derivative ([`crate::Arena::diff`]), and every partial that is
//! not structurally zero becomes instructions of a new program appended after a copy of the
//! original's. A dead-code pass then keeps only what the partials read.
//!
//! Why not differentiate the expression DAG: for a large model the symbolic Jacobian is the
//! bulk of compile work and memory (every partial an interned node, then compiled to the same
//! instructions). Working on the tape creates no nodes, hashes nothing and needs only the
//! program's own memory; the partials are the same expressions (the same operations on the
//! same values, so equal up to the association of sums of several terms), and subexpressions
//! shared by many rows are differentiated once, as in the symbolic sweep.

use std::sync::Arc;

use super::{out_reg, Instr, Op, Program, Slot, NEG_OUT};
use crate::arena::{Binary, RelOp, Unary};
use crate::external::ExternalFunction;

/// A partial: the constant 1 (a symbol's derivative by itself, not materialized unless needed)
/// or a register.
const ONE: u32 = u32::MAX;

/// The Jacobian of a program's outputs.
#[derive(Debug, Clone)]
pub struct ProgramJacobian {
    /// One output per entry of [`ProgramJacobian::entries`], in that order.
    pub program: Program,
    /// `(output of the original program, key of the input)` of each partial, ordered by output
    /// and, within an output, by ascending key; partials that are zero by structure are absent.
    pub entries: Vec<(u32, u32)>,
}

/// The instruction list being extended.
struct Emitter {
    instrs: Vec<Instr>,
    extra: Vec<u32>,
    call_args: Vec<u32>,
    funcs: Vec<Arc<dyn ExternalFunction>>,
    max_args: usize,
    /// Registers of constants made so far, by bit pattern (few distinct values: 1, -1, 2, ...).
    consts: Vec<(u64, u32)>,
    /// The instructions below this are the original program's (the values), the others
    /// compute partials.
    n_orig: u32,
    /// Whether a partial instruction may have been made that nothing reads (a difference of
    /// equal partials, a `min`/`max` branch test both branches of which have the same partial):
    /// then a full dead-code pass runs at the end.
    maybe_dead: bool,
}

impl Emitter {
    /// The program computing `outputs`, when every partial instruction is read: without the
    /// value instructions (those below `n_orig`) that no partial or output reads, directly or
    /// through other values; the partials move down after the kept values. `n_orig_extra`
    /// extra words belong to the values; `new_of` is an empty buffer to reuse.
    fn finish(
        mut self,
        mut outputs: Vec<u32>,
        n_orig_extra: usize,
        mut new_of: Vec<u32>,
    ) -> Program {
        let n_orig = self.n_orig as usize;
        // `new_of[i] == 0`: value `i` is not read (yet); later its new register.
        new_of.resize(n_orig, 0);
        {
            let mut mark = |r: u32| {
                if let Some(m) = new_of.get_mut(r as usize) {
                    *m = 1;
                }
            };
            let mut x = n_orig_extra;
            for ins in &self.instrs[n_orig..] {
                match ins.op {
                    Op::Const | Op::Load(_) | Op::Time => {}
                    Op::Unary(_) => mark(ins.a),
                    Op::Binary(_) => {
                        mark(ins.a);
                        mark(ins.b);
                    }
                    Op::Rel(_) => {
                        mark(ins.a);
                        mark(ins.b);
                        x += 1;
                    }
                    Op::Select => {
                        mark(ins.a);
                        mark(ins.b);
                        mark(self.extra[x]);
                        x += 1;
                    }
                    Op::Call => {
                        for &r in &self.call_args[ins.a as usize..(ins.a + ins.b) as usize] {
                            mark(r);
                        }
                        x += 1;
                    }
                }
            }
            for &o in &outputs {
                mark(out_reg(o));
            }
        }
        // Values read by read values are read (operands have smaller indices).
        let mut x = n_orig_extra;
        for i in (0..n_orig).rev() {
            let Instr { op, a, b } = self.instrs[i];
            let extra = if has_extra(op) {
                x -= 1;
                self.extra[x]
            } else {
                0
            };
            if new_of[i] == 0 {
                continue;
            }
            match op {
                Op::Const | Op::Load(_) | Op::Time => {}
                Op::Unary(_) => new_of[a as usize] = 1,
                Op::Binary(_) | Op::Rel(_) => {
                    new_of[a as usize] = 1;
                    new_of[b as usize] = 1;
                }
                Op::Select => {
                    new_of[a as usize] = 1;
                    new_of[b as usize] = 1;
                    new_of[extra as usize] = 1;
                }
                Op::Call => {
                    for &r in &self.call_args[a as usize..(a + b) as usize] {
                        new_of[r as usize] = 1;
                    }
                }
            }
        }
        // The read values, compacted in place (a kept one only moves down).
        let mut call_args = Vec::new();
        let mut max_args = 0;
        let (mut k, mut xk, mut x) = (0usize, 0usize, 0usize);
        for i in 0..n_orig {
            let Instr { op, a, b } = self.instrs[i];
            let extra = if has_extra(op) {
                x += 1;
                self.extra[x - 1]
            } else {
                0
            };
            if new_of[i] == 0 {
                continue;
            }
            let ins = renumbered(
                Instr { op, a, b },
                extra,
                |v: u32| new_of[v as usize],
                Compacted {
                    extra: &mut self.extra,
                    xk: &mut xk,
                    old_args: &self.call_args,
                    call_args: &mut call_args,
                    max_args: &mut max_args,
                },
            );
            new_of[i] = k as u32;
            self.instrs[k] = ins;
            k += 1;
        }
        // Every partial is kept: a register at or above `n_orig` moves down by `shift`. They are
        // renumbered where they are, then moved down in one copy.
        let shift = (n_orig - k) as u32;
        let r = |v: u32| match new_of.get(v as usize) {
            Some(&n) => n,
            None => v - shift,
        };
        let mut x = n_orig_extra;
        for ins in &mut self.instrs[n_orig..] {
            match ins.op {
                Op::Const | Op::Load(_) | Op::Time => {}
                Op::Unary(_) => ins.a = r(ins.a),
                Op::Binary(_) => {
                    ins.a = r(ins.a);
                    ins.b = r(ins.b);
                }
                Op::Rel(_) => {
                    ins.a = r(ins.a);
                    ins.b = r(ins.b);
                    x += 1;
                }
                Op::Select => {
                    ins.a = r(ins.a);
                    ins.b = r(ins.b);
                    self.extra[x] = r(self.extra[x]);
                    x += 1;
                }
                Op::Call => {
                    let start = call_args.len() as u32;
                    call_args.extend(
                        self.call_args[ins.a as usize..(ins.a + ins.b) as usize]
                            .iter()
                            .map(|&v| r(v)),
                    );
                    max_args = max_args.max(ins.b as usize);
                    ins.a = start;
                    x += 1;
                }
            }
        }
        for o in &mut outputs {
            *o = r(out_reg(*o)) | (*o & NEG_OUT);
        }
        self.instrs.drain(k..n_orig);
        self.instrs.shrink_to_fit();
        self.extra.drain(xk..n_orig_extra);
        self.extra.shrink_to_fit();
        // Functions stay as they are: indices in `extra` keep pointing at them.
        Program {
            instrs: self.instrs,
            extra: self.extra,
            outputs,
            call_args,
            funcs: self.funcs,
            max_args,
        }
    }
}

/// A set of instruction indices as a bitset.
struct Bits(Vec<u64>);

impl Bits {
    fn new(n: usize) -> Self {
        Bits(vec![0; n.div_ceil(64)])
    }

    #[inline]
    fn set(&mut self, i: u32) {
        self.0[i as usize / 64] |= 1 << (i % 64);
    }

    #[inline]
    fn get(&self, i: u32) -> bool {
        (self.0[i as usize / 64] >> (i % 64)) & 1 != 0
    }
}

/// A mark of [`Program::row_marks`]: an output reads the instruction.
const LIVE: u32 = 1;
/// A mark of [`Program::row_marks`]: an output reads the instruction's gradient.
const GRAD: u32 = 2;

/// A `last_use` of [`Program::jacobian_rows_compacting`]: the register is an output that no
/// instruction reads, so its partials are read by the outputs only and a negated one can be a
/// negated output ([`NEG_OUT`]) instead of a `Neg` instruction.
const OUT_ONLY: u32 = u32::MAX - 1;

/// A partial `-r` written as `r | NEG_OUT` (never [`ONE`]: registers stay below `2^31 - 1`),
/// made only for the gradients of [`OUT_ONLY`] registers.
#[inline]
fn negated(v: u32) -> u32 {
    debug_assert!(v & NEG_OUT == 0);
    v | NEG_OUT
}

/// Where [`renumbered`] writes what an instruction carries besides itself.
struct Compacted<'a> {
    /// Extra words, compacted in place: the next kept one goes to `extra[*xk]`.
    extra: &'a mut [u32],
    xk: &'a mut usize,
    /// The argument lists being read, and the new ones.
    old_args: &'a [u32],
    call_args: &'a mut Vec<u32>,
    max_args: &'a mut usize,
}

/// Instruction `ins` (its extra word `extra`, if it has one) with its registers renamed by `r`,
/// for a program compacted in place. Calls may share argument lists (the partials of a call
/// read its arguments), so a call's list is copied to the new lists, not compacted in place.
#[inline(always)]
fn renumbered(ins: Instr, extra: u32, r: impl Fn(u32) -> u32, out: Compacted<'_>) -> Instr {
    let Instr { op, a, b } = ins;
    let mut keep_extra = |v: u32| {
        out.extra[*out.xk] = v;
        *out.xk += 1;
    };
    match op {
        Op::Const | Op::Load(_) | Op::Time => Instr::new(op, a, b),
        Op::Unary(_) => Instr::new(op, r(a), 0),
        Op::Binary(_) => Instr::new(op, r(a), r(b)),
        Op::Rel(_) => {
            keep_extra(extra);
            Instr::new(op, r(a), r(b))
        }
        Op::Select => {
            keep_extra(r(extra));
            Instr::new(op, r(a), r(b))
        }
        Op::Call => {
            let start = out.call_args.len() as u32;
            out.call_args.extend(
                out.old_args[a as usize..(a + b) as usize]
                    .iter()
                    .map(|&v| r(v)),
            );
            *out.max_args = (*out.max_args).max(b as usize);
            keep_extra(extra);
            Instr::new(op, start, b)
        }
    }
}

/// Whether an instruction kind has a word in [`Program::extra`].
#[inline]
fn has_extra(op: Op) -> bool {
    matches!(op, Op::Rel(_) | Op::Select | Op::Call)
}

/// Sets `last[r]` to the last of `instrs` that reads register `r` (left alone for registers
/// none reads).
fn last_uses(instrs: &[Instr], extra: &[u32], call_args: &[u32], last: &mut [u32]) {
    let mut x = 0;
    for (i, ins) in instrs.iter().enumerate() {
        let i = i as u32;
        let Instr { op, a, b } = *ins;
        match op {
            Op::Const | Op::Load(_) | Op::Time => {}
            Op::Unary(_) => last[a as usize] = i,
            Op::Binary(_) => {
                last[a as usize] = i;
                last[b as usize] = i;
            }
            Op::Rel(_) => {
                last[a as usize] = i;
                last[b as usize] = i;
                x += 1;
            }
            Op::Select => {
                last[a as usize] = i;
                last[b as usize] = i;
                last[extra[x] as usize] = i;
                x += 1;
            }
            Op::Call => {
                for &r in &call_args[a as usize..(a + b) as usize] {
                    last[r as usize] = i;
                }
                x += 1;
            }
        }
    }
}

impl Emitter {
    #[inline]
    fn push(&mut self, op: Op, a: u32, b: u32) -> u32 {
        let r = self.instrs.len() as u32;
        self.instrs.push(Instr::new(op, a, b));
        r
    }

    #[inline]
    fn constant(&mut self, v: f64) -> u32 {
        let bits = v.to_bits();
        if let Some(&(_, r)) = self.consts.iter().find(|&&(b, _)| b == bits) {
            return r;
        }
        let r = self.push(Op::Const, bits as u32, (bits >> 32) as u32);
        self.consts.push((bits, r));
        r
    }

    /// The register of partial `v`.
    #[inline]
    fn reg(&mut self, v: u32) -> u32 {
        if v == ONE {
            self.constant(1.0)
        } else {
            v
        }
    }

    #[inline]
    fn unary(&mut self, op: Unary, a: u32) -> u32 {
        self.push(Op::Unary(op), a, 0)
    }

    #[inline]
    fn binary(&mut self, op: Binary, a: u32, b: u32) -> u32 {
        self.push(Op::Binary(op), a, b)
    }

    /// The branch test `a < b` (`min`) or `a > b` (`max`), evaluated live.
    #[inline]
    fn relation(&mut self, op: RelOp, a: u32, b: u32) -> u32 {
        self.extra.push(u32::MAX);
        self.push(Op::Rel(op), a, b)
    }

    /// `f * v` for a register `f` and a partial `v`.
    #[inline(always)]
    fn scale(&mut self, f: u32, v: u32) -> u32 {
        if v == ONE {
            f
        } else {
            self.binary(Binary::Mul, v, f)
        }
    }

    /// `v / f` for a partial `v` and a register `f`.
    #[inline(always)]
    fn divide(&mut self, v: u32, f: u32) -> u32 {
        let v = self.reg(v);
        self.binary(Binary::Div, v, f)
    }

    #[inline(always)]
    fn neg(&mut self, v: u32) -> u32 {
        if v == ONE {
            self.constant(-1.0)
        } else {
            self.unary(Unary::Neg, v)
        }
    }

    /// `x + y` of two optional partials (`None` is zero).
    #[inline(always)]
    fn add(&mut self, x: Option<u32>, y: Option<u32>) -> Option<u32> {
        match (x, y) {
            (None, v) | (v, None) => v,
            (Some(ONE), Some(ONE)) => Some(self.constant(2.0)),
            (Some(a), Some(b)) => {
                let (a, b) = (self.reg(a), self.reg(b));
                Some(self.binary(Binary::Add, a, b))
            }
        }
    }

    /// `x - y` of two optional partials; the same partial twice is zero.
    #[inline(always)]
    fn sub(&mut self, x: Option<u32>, y: Option<u32>) -> Option<u32> {
        match (x, y) {
            (v, None) => v,
            (None, Some(b)) => Some(self.neg(b)),
            (Some(a), Some(b)) if a == b => {
                // The partial `a` may have been made for this difference only.
                self.maybe_dead |= a != ONE;
                None
            }
            (Some(a), Some(b)) => {
                let (a, b) = (self.reg(a), self.reg(b));
                Some(self.binary(Binary::Sub, a, b))
            }
        }
    }

    #[inline(always)]
    fn select(&mut self, c: u32, x: Option<u32>, y: Option<u32>) -> Option<u32> {
        if x == y {
            return x;
        }
        let a = match x {
            Some(v) => self.reg(v),
            None => self.constant(0.0),
        };
        let b = match y {
            Some(v) => self.reg(v),
            None => self.constant(0.0),
        };
        self.extra.push(b);
        Some(self.push(Op::Select, c, a))
    }

    /// A call of `f` on the argument registers `call_args[start..start + len]` of this program.
    #[inline]
    fn call(&mut self, f: u32, start: u32, len: u32) -> u32 {
        self.extra.push(f);
        self.push(Op::Call, start, len)
    }
}

/// The index of `f` in `funcs`, added if it is not there.
fn func_index(funcs: &mut Vec<Arc<dyn ExternalFunction>>, f: &Arc<dyn ExternalFunction>) -> u32 {
    if let Some(k) = funcs.iter().position(|g| Arc::ptr_eq(g, f)) {
        return k as u32;
    }
    funcs.push(f.clone());
    (funcs.len() - 1) as u32
}

/// The next key of two sorted gradients `ent[*ia..ea]` and `ent[*ib..eb]` (not both empty), with
/// each one's partial for it, advancing past it.
#[inline]
fn merge_step(
    ent: &[(u32, u32)],
    ia: &mut usize,
    ea: usize,
    ib: &mut usize,
    eb: usize,
) -> (u32, Option<u32>, Option<u32>) {
    if *ia < ea && (*ib >= eb || ent[*ia].0 <= ent[*ib].0) {
        let (k, da) = ent[*ia];
        *ia += 1;
        if *ib < eb && ent[*ib].0 == k {
            let db = ent[*ib].1;
            *ib += 1;
            (k, Some(da), Some(db))
        } else {
            (k, Some(da), None)
        }
    } else {
        // `b` has the smaller key, or `a` none left.
        let (k, db) = ent[*ib];
        *ib += 1;
        (k, None, Some(db))
    }
}

impl Program {
    /// The exact Jacobian of this program's outputs with respect to the inputs for which
    /// `key(slot)` gives a key (see the module documentation): a program computing every partial
    /// that is not zero by structure, and which output and key each one is.
    ///
    /// Keys order the partials of an output and must be distinct per slot; event relations keep
    /// their frozen values (a derivative is taken between events), and `min`/`max` select the
    /// branch by a live comparison, as the symbolic derivative does.
    pub fn jacobian(&self, key: &mut dyn FnMut(Slot) -> Option<u32>) -> ProgramJacobian {
        self.jacobian_rows(0..self.outputs.len(), key)
    }

    /// [`Program::jacobian`] of a program that is not needed afterwards.
    pub fn into_jacobian(self, key: &mut dyn FnMut(Slot) -> Option<u32>) -> ProgramJacobian {
        self.jacobian(key)
    }

    /// The Jacobian of the outputs `rows` only: the same as that of [`Program::restricted`] to
    /// them (the rows of its entries count from `rows.start`), without making the restricted
    /// program. A range beyond the outputs is cut to them.
    pub fn jacobian_rows(
        &self,
        rows: std::ops::Range<usize>,
        key: &mut dyn FnMut(Slot) -> Option<u32>,
    ) -> ProgramJacobian {
        self.jacobian_rows_compacting(rows, key, 1 << 16)
    }

    /// Which instructions the outputs `rows` read (`live`), and which of those need their
    /// gradient (`grad`: an output's, or an operand's of an instruction that needs its own and
    /// whose partial reads the operand's). The partial functions of the calls that need them
    /// are registered in `funcs` on the way (`partial_funcs[f][j]`, as in the sweep).
    fn row_marks(
        &self,
        rows: &[u32],
        funcs: &mut Vec<Arc<dyn ExternalFunction>>,
        partial_funcs: &mut [Vec<Option<Option<u32>>>],
    ) -> Vec<u32> {
        let n = self.instrs.len();
        let mut marks = vec![0u32; n];
        for &o in rows {
            marks[out_reg(o) as usize] = LIVE | GRAD;
        }
        let mut x = self.extra.len();
        for i in (0..n).rev() {
            let Instr { op, a, b } = self.instrs[i];
            let extra = if has_extra(op) {
                x -= 1;
                self.extra[x]
            } else {
                0
            };
            let m = marks[i];
            if m == 0 {
                continue;
            }
            // The operands' gradients are needed when this one's is and its partial reads them.
            let g = m & GRAD;
            let g_on = g != 0;
            match op {
                Op::Const | Op::Load(_) | Op::Time => {}
                Op::Unary(u) => {
                    let g = if matches!(u, Unary::Sign | Unary::Not) {
                        0
                    } else {
                        g
                    };
                    marks[a as usize] |= LIVE | g;
                }
                Op::Binary(bop) => {
                    let g = if matches!(bop, Binary::And | Binary::Or) {
                        0
                    } else {
                        g
                    };
                    marks[a as usize] |= LIVE | g;
                    marks[b as usize] |= LIVE | g;
                }
                Op::Rel(_) => {
                    marks[a as usize] |= LIVE;
                    marks[b as usize] |= LIVE;
                }
                Op::Select => {
                    marks[a as usize] |= LIVE;
                    marks[b as usize] |= LIVE | g;
                    marks[extra as usize] |= LIVE | g;
                }
                Op::Call => {
                    let f = extra as usize;
                    if g_on && partial_funcs[f].is_empty() {
                        partial_funcs[f] = vec![None; b as usize];
                    }
                    for (j, &r) in self.call_args[a as usize..(a + b) as usize]
                        .iter()
                        .enumerate()
                    {
                        marks[r as usize] |= LIVE;
                        if !g_on {
                            continue;
                        }
                        let pf = match partial_funcs[f][j] {
                            Some(p) => p,
                            None => {
                                let p = funcs[f].partial(j).map(|g| func_index(funcs, &g));
                                partial_funcs[f][j] = Some(p);
                                p
                            }
                        };
                        // A function constant in the argument does not read its gradient.
                        if pf.is_some() {
                            marks[r as usize] |= GRAD;
                        }
                    }
                }
            }
        }
        marks
    }

    /// [`Program::jacobian_rows`], compacting the gradients whenever they reach `min_compact`
    /// entries or twice what the last compaction kept.
    ///
    /// The instructions the rows read are copied (renumbered) to the front of the new program,
    /// then the partials are appended, skipping the gradients no output needs; at the end the
    /// original instructions no partial reads are removed. Every partial made is then read (by
    /// a later partial or an output), except after the rare cancellations that
    /// [`Emitter::maybe_dead`] records: then a full dead-code pass runs instead.
    fn jacobian_rows_compacting(
        &self,
        rows: std::ops::Range<usize>,
        key: &mut dyn FnMut(Slot) -> Option<u32>,
        min_compact: usize,
    ) -> ProgramJacobian {
        let end = rows.end.min(self.outputs.len());
        let rows = &self.outputs[rows.start.min(end)..end];
        let mut funcs = self.funcs.clone();
        // The partial function of each (function, argument) pair, registered on first use
        // (`Some(None)`: the function is constant in the argument).
        let mut partial_funcs: Vec<Vec<Option<Option<u32>>>> = vec![Vec::new(); funcs.len()];
        // The marks, then (below) the register of each live instruction in the new program.
        let mut map = self.row_marks(rows, &mut funcs, &mut partial_funcs);
        let n = map.iter().filter(|&&m| m != 0).count();
        // The live instructions, renumbered, and whether each needs its gradient.
        // Partials are a few times as many as the values: the capacity is a guess (pages
        // beyond what is used are never touched).
        let mut instrs: Vec<Instr> = Vec::with_capacity(4 * n + 16);
        let mut extra: Vec<u32> = Vec::new();
        let mut call_args: Vec<u32> = Vec::new();
        let mut max_args = 0;
        let mut grad = Bits::new(n);
        let mut x = 0;
        for i in 0..self.instrs.len() {
            let Instr { op, a, b } = self.instrs[i];
            let ex = if has_extra(op) {
                x += 1;
                self.extra[x - 1]
            } else {
                0
            };
            let m = map[i];
            if m == 0 {
                continue;
            }
            let me = instrs.len() as u32;
            if m & GRAD != 0 {
                grad.set(me);
            }
            // Operands come first: their entries of `map` are already their new registers.
            let pos = |r: u32| map[r as usize];
            let ins = match op {
                Op::Const | Op::Load(_) | Op::Time => Instr::new(op, a, b),
                Op::Unary(_) => {
                    let a = pos(a);
                    Instr::new(op, a, 0)
                }
                Op::Binary(_) | Op::Rel(_) => {
                    let (a, b) = (pos(a), pos(b));
                    if matches!(op, Op::Rel(_)) {
                        extra.push(ex);
                    }
                    Instr::new(op, a, b)
                }
                Op::Select => {
                    let (a, b, e) = (pos(a), pos(b), pos(ex));
                    extra.push(e);
                    Instr::new(op, a, b)
                }
                Op::Call => {
                    let start = call_args.len() as u32;
                    for &r in &self.call_args[a as usize..(a + b) as usize] {
                        let r = pos(r);
                        call_args.push(r);
                    }
                    max_args = max_args.max(b as usize);
                    extra.push(ex);
                    Instr::new(op, start, b)
                }
            };
            instrs.push(ins);
            map[i] = me;
        }
        // The rows' registers in the new program (with the flag of a negated output).
        let rows: Vec<u32> = rows
            .iter()
            .map(|&o| map[out_reg(o) as usize] | (o & NEG_OUT))
            .collect();
        // For each instruction the last one reading it (`u32::MAX` for outputs others read,
        // `OUT_ONLY` for outputs nothing reads, 0 for other registers nothing reads), in the
        // buffer of the marks (a word per instruction of the whole program, so no fresh memory).
        let mut last_use = map;
        last_use.clear();
        last_use.resize(n, 0);
        last_uses(&instrs, &extra, &call_args, &mut last_use);
        for &o in &rows {
            let r = out_reg(o) as usize;
            // (Instruction 0 reads nothing: 0 is "unread".)
            last_use[r] = if last_use[r] == 0 || last_use[r] == OUT_ONLY {
                OUT_ONLY
            } else {
                u32::MAX
            };
        }

        let n_orig_extra = extra.len();
        let mut em = Emitter {
            instrs,
            extra,
            call_args,
            funcs,
            max_args,
            consts: Vec::new(),
            n_orig: n as u32,
            maybe_dead: false,
        };
        // Gradients in one list: register `r`'s entries are `ent[span[r].0..span[r].1]`. A
        // gradient is dead after the last instruction reading its register (outputs' live to the
        // end); when the list has doubled since the last compaction, the live ones move to its
        // front, so it holds about the live gradients instead of all of them.
        let mut ent: Vec<(u32, u32)> = Vec::new();
        let mut span: Vec<(u32, u32)> = Vec::with_capacity(n);
        let mut alive: Vec<u32> = Vec::new();
        let mut compact_at = min_compact;
        let range = |span: &[(u32, u32)], r: u32| {
            let (lo, hi) = span[r as usize];
            (lo as usize, hi as usize)
        };
        let mut argv: Vec<u32> = Vec::new();
        let mut arg_partial: Vec<Option<Option<u32>>> = Vec::new();
        let mut union: Vec<u32> = Vec::new();
        let mut terms: Vec<u32> = Vec::new();
        let mut x = 0;
        for i in 0..n {
            let instr = em.instrs[i];
            let extra = if has_extra(instr.op) {
                x += 1;
                em.extra[x - 1]
            } else {
                0
            };
            if !grad.get(i as u32) {
                // No output reads this gradient.
                span.push((0, 0));
                continue;
            }
            let me = i as u32;
            // Its negated partials need no instruction (`ONE`'s is the constant -1 as elsewhere).
            let out_only = last_use[i] == OUT_ONLY;
            let start_of_this = ent.len() as u32;
            let Instr { op, a, b } = instr;
            match op {
                Op::Const | Op::Time | Op::Rel(_) => {}
                Op::Load(bank) => {
                    if let Some(k) = key(Slot { bank, index: a }) {
                        ent.push((k, ONE));
                    }
                }
                Op::Unary(u) => {
                    let (lo, hi) = range(&span, a);
                    // The symbol-independent factor, made once for all entries.
                    let mut factor: Option<u32> = None;
                    for k in lo..hi {
                        let (key, da) = ent[k];
                        let dn = match u {
                            Unary::Neg if out_only && da != ONE => Some(negated(da)),
                            Unary::Neg => Some(em.neg(da)),
                            Unary::Exp => Some(em.scale(me, da)),
                            Unary::Log => Some(em.divide(da, a)),
                            Unary::Sqrt => {
                                let f = *factor.get_or_insert_with(|| {
                                    let two = em.constant(2.0);
                                    em.binary(Binary::Mul, two, me)
                                });
                                Some(em.divide(da, f))
                            }
                            Unary::Sin => {
                                let f = *factor.get_or_insert_with(|| em.unary(Unary::Cos, a));
                                Some(em.scale(f, da))
                            }
                            Unary::Cos => {
                                let f = *factor.get_or_insert_with(|| {
                                    let s = em.unary(Unary::Sin, a);
                                    em.unary(Unary::Neg, s)
                                });
                                Some(em.scale(f, da))
                            }
                            Unary::Tan => {
                                let f = *factor.get_or_insert_with(|| {
                                    let t2 = em.binary(Binary::Mul, me, me);
                                    let one = em.constant(1.0);
                                    em.binary(Binary::Add, one, t2)
                                });
                                Some(em.scale(f, da))
                            }
                            Unary::Atan => {
                                let f = *factor.get_or_insert_with(|| {
                                    let a2 = em.binary(Binary::Mul, a, a);
                                    let one = em.constant(1.0);
                                    em.binary(Binary::Add, one, a2)
                                });
                                Some(em.divide(da, f))
                            }
                            Unary::Tanh => {
                                let f = *factor.get_or_insert_with(|| {
                                    let t2 = em.binary(Binary::Mul, me, me);
                                    let one = em.constant(1.0);
                                    em.binary(Binary::Sub, one, t2)
                                });
                                Some(em.scale(f, da))
                            }
                            Unary::Abs => {
                                let f = *factor.get_or_insert_with(|| em.unary(Unary::Sign, a));
                                Some(em.scale(f, da))
                            }
                            Unary::Sign | Unary::Not => None,
                        };
                        if let Some(dn) = dn {
                            ent.push((key, dn));
                        }
                    }
                }
                Op::Binary(bop) => {
                    if matches!(bop, Binary::And | Binary::Or) {
                        span.push((0, 0));
                        continue;
                    }
                    let (mut ia, ea) = range(&span, a);
                    let (mut ib, eb) = range(&span, b);
                    // One operand without a gradient (a parameter, a constant): the other's
                    // entries one by one, with the partials the merge below would make.
                    let one_sided = ia == ea || ib == eb;
                    match bop {
                        Binary::Add if one_sided => {
                            let (lo, hi) = if ia == ea { (ib, eb) } else { (ia, ea) };
                            ent.extend_from_within(lo..hi);
                            ia = ea;
                            ib = eb;
                        }
                        Binary::Sub if ib == eb => {
                            ent.extend_from_within(ia..ea);
                            ia = ea;
                        }
                        // (A `Sub` here has only `b`'s entries.)
                        Binary::Sub | Binary::Mul | Binary::Div if one_sided => {
                            for j in ia..ea {
                                let (k, da) = ent[j];
                                let dn = match bop {
                                    Binary::Mul => em.scale(b, da),
                                    _ => em.divide(da, b),
                                };
                                ent.push((k, dn));
                            }
                            ia = ea;
                            for j in ib..eb {
                                let (k, db) = ent[j];
                                let dn = match bop {
                                    Binary::Sub if out_only && db != ONE => negated(db),
                                    Binary::Sub => em.neg(db),
                                    Binary::Mul => em.scale(a, db),
                                    _ => {
                                        let t = em.scale(me, db);
                                        let num = em.neg(t);
                                        em.divide(num, b)
                                    }
                                };
                                ent.push((k, dn));
                            }
                            ib = eb;
                        }
                        _ => {}
                    }
                    let mut first: Option<u32> = None;
                    let mut second: Option<u32> = None;
                    while ia < ea || ib < eb {
                        let (k, da, db) = merge_step(&ent, &mut ia, ea, &mut ib, eb);
                        let dn = match bop {
                            Binary::Add => em.add(da, db),
                            Binary::Sub => match (da, db) {
                                (None, Some(v)) if out_only && v != ONE => Some(negated(v)),
                                _ => em.sub(da, db),
                            },
                            Binary::Mul => {
                                let t1 = da.map(|v| em.scale(b, v));
                                let t2 = db.map(|v| em.scale(a, v));
                                em.add(t1, t2)
                            }
                            Binary::Div => {
                                // (da - n * db) / b
                                let t = db.map(|v| em.scale(me, v));
                                em.sub(da, t).map(|num| em.divide(num, b))
                            }
                            Binary::Pow => {
                                let t1 = da.map(|v| {
                                    let f = *first.get_or_insert_with(|| {
                                        // b * a^(b - 1)
                                        let one = em.constant(1.0);
                                        let bm1 = em.binary(Binary::Sub, b, one);
                                        let p = em.binary(Binary::Pow, a, bm1);
                                        em.binary(Binary::Mul, b, p)
                                    });
                                    em.scale(f, v)
                                });
                                let t2 = db.map(|v| {
                                    let f = *second.get_or_insert_with(|| {
                                        // a^b * log(a)
                                        let l = em.unary(Unary::Log, a);
                                        em.binary(Binary::Mul, me, l)
                                    });
                                    em.scale(f, v)
                                });
                                em.add(t1, t2)
                            }
                            Binary::Atan2 => {
                                // (b * da - a * db) / (a^2 + b^2)
                                let t1 = da.map(|v| em.scale(b, v));
                                let t2 = db.map(|v| em.scale(a, v));
                                em.sub(t1, t2).map(|num| {
                                    let den = *first.get_or_insert_with(|| {
                                        let a2 = em.binary(Binary::Mul, a, a);
                                        let b2 = em.binary(Binary::Mul, b, b);
                                        em.binary(Binary::Add, a2, b2)
                                    });
                                    em.divide(num, den)
                                })
                            }
                            Binary::Min | Binary::Max => {
                                let c = *first.get_or_insert_with(|| {
                                    let rel = if bop == Binary::Min {
                                        RelOp::Lt
                                    } else {
                                        RelOp::Gt
                                    };
                                    em.relation(rel, a, b)
                                });
                                // Both branches with the same partial: the test may be unread.
                                em.maybe_dead |= da == db;
                                em.select(c, da, db)
                            }
                            Binary::And | Binary::Or => None,
                        };
                        if let Some(dn) = dn {
                            ent.push((k, dn));
                        }
                    }
                }
                Op::Select => {
                    let (c, ra, rb) = (a, b, extra);
                    let (mut ia, ea) = range(&span, ra);
                    let (mut ib, eb) = range(&span, rb);
                    while ia < ea || ib < eb {
                        let (k, da, db) = merge_step(&ent, &mut ia, ea, &mut ib, eb);
                        if let Some(dn) = em.select(c, da, db) {
                            ent.push((k, dn));
                        }
                    }
                }
                Op::Call => {
                    let (start, len, f) = (a, b, extra);
                    argv.clear();
                    argv.extend_from_slice(&em.call_args[start as usize..(start + len) as usize]);
                    union.clear();
                    for &r in &argv {
                        let (lo, hi) = range(&span, r);
                        union.extend(ent[lo..hi].iter().map(|&(k, _)| k));
                    }
                    union.sort_unstable();
                    union.dedup();
                    if partial_funcs[f as usize].is_empty() {
                        partial_funcs[f as usize] = vec![None; len as usize];
                    }
                    // The call of each argument's partial, made once for all keys.
                    arg_partial.clear();
                    arg_partial.resize(len as usize, None);
                    for &k in &union {
                        terms.clear();
                        for (j, &r) in argv.iter().enumerate() {
                            let (lo, hi) = range(&span, r);
                            let Ok(pos) = ent[lo..hi].binary_search_by_key(&k, |&(k, _)| k) else {
                                continue;
                            };
                            let darg = ent[lo + pos].1;
                            let pe = match arg_partial[j] {
                                Some(pe) => pe,
                                None => {
                                    let pf = match partial_funcs[f as usize][j] {
                                        Some(p) => p,
                                        None => {
                                            let g = em.funcs[f as usize].partial(j);
                                            let p = g.map(|g| func_index(&mut em.funcs, &g));
                                            partial_funcs[f as usize][j] = Some(p);
                                            p
                                        }
                                    };
                                    // A function constant in the argument contributes nothing.
                                    let pe = pf.map(|pf| em.call(pf, start, len));
                                    arg_partial[j] = Some(pe);
                                    pe
                                }
                            };
                            if let Some(pe) = pe {
                                terms.push(em.scale(pe, darg));
                            }
                        }
                        let mut acc: Option<u32> = None;
                        for &t in &terms {
                            acc = em.add(acc, Some(t));
                        }
                        if let Some(dn) = acc {
                            ent.push((k, dn));
                        }
                    }
                }
            }
            let hi = u32::try_from(ent.len()).expect("fewer than 2^32 gradient entries");
            // An empty gradient points nowhere (its offsets would dangle after a compaction).
            if hi > start_of_this {
                span.push((start_of_this, hi));
                alive.push(me);
            } else {
                span.push((0, 0));
            }
            if ent.len() >= compact_at {
                // `alive` is ascending, so is the copy: entries only move down.
                let mut k = 0;
                alive.retain(|&r| {
                    let r = r as usize;
                    let (lo, hi) = span[r];
                    if last_use[r] <= me {
                        span[r] = (0, 0);
                        return false;
                    }
                    ent.copy_within(lo as usize..hi as usize, k);
                    span[r] = (k as u32, (k + (hi - lo) as usize) as u32);
                    k += (hi - lo) as usize;
                    true
                });
                ent.truncate(k);
                compact_at = (2 * k).max(min_compact);
            }
        }
        // The partials of every output, in output order (the outputs in the buffer of `alive`).
        let total: usize = rows
            .iter()
            .map(|&r| {
                let (lo, hi) = range(&span, out_reg(r));
                hi - lo
            })
            .sum();
        let mut entries = Vec::with_capacity(total);
        let mut outputs = std::mem::take(&mut alive);
        outputs.clear();
        outputs.reserve(total);
        for (row, &r) in rows.iter().enumerate() {
            let (lo, hi) = range(&span, out_reg(r));
            for &(k, v) in &ent[lo..hi] {
                entries.push((row as u32, k));
                // A flagged partial already carries the flag of its output; the row of a
                // program that negates it (not one `Program::compile` made) flips it.
                let v = match (r & NEG_OUT != 0, v == ONE) {
                    (false, _) => em.reg(v),
                    (true, true) => em.constant(-1.0),
                    (true, false) => v ^ NEG_OUT,
                };
                outputs.push(v);
            }
        }
        assert!(
            em.instrs.len() < (NEG_OUT - 1) as usize,
            "a Jacobian program has fewer than 2^31 - 1 instructions"
        );
        drop(ent);
        drop(span);
        drop(alive);
        let program = if em.maybe_dead {
            drop(last_use);
            Program {
                instrs: em.instrs,
                extra: em.extra,
                outputs,
                call_args: em.call_args,
                funcs: em.funcs,
                max_args: em.max_args,
            }
            .without_dead_code()
        } else {
            // One word per value instruction, no longer read.
            let mut new_of = last_use;
            new_of.clear();
            em.finish(outputs, n_orig_extra, new_of)
        };
        ProgramJacobian { program, entries }
    }

    /// The same program without the instructions no output reads (renumbered, in order).
    ///
    /// Instructions and their extra words are compacted in place (a kept one only moves down),
    /// with one 32-bit word per instruction of scratch: the programs of a large model have tens
    /// of millions of instructions.
    pub(crate) fn without_dead_code(mut self) -> Program {
        let n = self.instrs.len();
        let has_extra = |op: Op| matches!(op, Op::Rel(_) | Op::Select | Op::Call);
        // `new_of[i] != u32::MAX`: instruction `i` is live; then its new index.
        let mut new_of = self.live_marks(&self.outputs);
        let (mut k, mut xk, mut x) = (0usize, 0usize, 0usize);
        let mut call_args = Vec::new();
        let mut max_args = 0;
        for i in 0..n {
            let Instr { op, a, b } = self.instrs[i];
            let extra = if has_extra(op) {
                x += 1;
                self.extra[x - 1]
            } else {
                0
            };
            if new_of[i] == u32::MAX {
                continue;
            }
            let ins = renumbered(
                Instr { op, a, b },
                extra,
                |v: u32| new_of[v as usize],
                Compacted {
                    extra: &mut self.extra,
                    xk: &mut xk,
                    old_args: &self.call_args,
                    call_args: &mut call_args,
                    max_args: &mut max_args,
                },
            );
            new_of[i] = k as u32;
            self.instrs[k] = ins;
            k += 1;
        }
        self.instrs.truncate(k);
        self.instrs.shrink_to_fit();
        self.extra.truncate(xk);
        self.extra.shrink_to_fit();
        self.call_args = call_args;
        for o in &mut self.outputs {
            *o = new_of[out_reg(*o) as usize] | (*o & NEG_OUT);
        }
        // Functions stay as they are: indices in `extra` keep pointing at them.
        self.max_args = max_args;
        self
    }

    /// `u32::MAX` for each instruction that none of `outputs` reads (directly or through
    /// others), 0 for the others.
    fn live_marks(&self, outputs: &[u32]) -> Vec<u32> {
        let mut live = vec![u32::MAX; self.instrs.len()];
        for &o in outputs {
            live[out_reg(o) as usize] = 0;
        }
        // Backwards, with the extra words read from the end.
        let mut x = self.extra.len();
        for i in (0..self.instrs.len()).rev() {
            let Instr { op, a, b } = self.instrs[i];
            let extra = if matches!(op, Op::Rel(_) | Op::Select | Op::Call) {
                x -= 1;
                self.extra[x]
            } else {
                0
            };
            if live[i] == u32::MAX {
                continue;
            }
            match op {
                Op::Const | Op::Load(_) | Op::Time => {}
                Op::Unary(_) => live[a as usize] = 0,
                Op::Binary(_) | Op::Rel(_) => {
                    live[a as usize] = 0;
                    live[b as usize] = 0;
                }
                Op::Select => {
                    live[a as usize] = 0;
                    live[b as usize] = 0;
                    live[extra as usize] = 0;
                }
                Op::Call => {
                    for &r in &self.call_args[a as usize..(a + b) as usize] {
                        live[r as usize] = 0;
                    }
                }
            }
        }
        live
    }

    /// A program computing only the outputs `range` of this one, with just the instructions
    /// they read (renumbered, in order). A range beyond the outputs is cut to them.
    pub fn restricted(&self, range: std::ops::Range<usize>) -> Program {
        let end = range.end.min(self.outputs.len());
        let outputs = &self.outputs[range.start.min(end)..end];
        Program {
            instrs: self.instrs.clone(),
            extra: self.extra.clone(),
            outputs: outputs.to_vec(),
            call_args: self.call_args.clone(),
            funcs: self.funcs.clone(),
            max_args: self.max_args,
        }
        .without_dead_code()
    }

    /// The program with outputs `order[0], order[1], ...` of this one (indices beyond its
    /// outputs are left out).
    pub fn reorder_outputs(mut self, order: &[usize]) -> Program {
        self.outputs = order
            .iter()
            .filter_map(|&k| self.outputs.get(k).copied())
            .collect();
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::{EvalContext, RelationTable};
    use crate::{Arena, ExprId, FnExternal, SymId};

    /// Expressions using every instruction kind, over symbols 0..4 (symbol 3 is a parameter the
    /// Jacobian does not differentiate by).
    fn model(ar: &mut Arena) -> Vec<ExprId> {
        let x: Vec<ExprId> = (0..4).map(|k| ar.sym(SymId(k))).collect();
        let t = ar.time();
        let df: Arc<dyn ExternalFunction> =
            Arc::new(FnExternal::new("g_0", 2, |a| 2.0 * a[0], vec![None, None]));
        let f: Arc<dyn ExternalFunction> = Arc::new(FnExternal::new(
            "f",
            2,
            |a| a[0] * a[0] + a[1].sin(),
            vec![
                Some(Arc::new(FnExternal::new(
                    "f_0",
                    2,
                    |a| 2.0 * a[0],
                    vec![None, None],
                ))),
                Some(Arc::new(FnExternal::new(
                    "f_1",
                    2,
                    |a| a[1].cos(),
                    vec![None, None],
                ))),
            ],
        ));
        let g: Arc<dyn ExternalFunction> = Arc::new(FnExternal::new(
            "g",
            2,
            |a| 3.0 * a[0] + a[1],
            vec![Some(df), None],
        ));
        let mut out = Vec::new();
        let un = |ar: &mut Arena, op, a| ar.unary(op, a);
        for op in [
            Unary::Neg,
            Unary::Exp,
            Unary::Log,
            Unary::Sqrt,
            Unary::Sin,
            Unary::Cos,
            Unary::Tan,
            Unary::Atan,
            Unary::Tanh,
            Unary::Abs,
            Unary::Sign,
        ] {
            let m = ar.mul(x[0], x[1]);
            let u = un(ar, op, m);
            out.push(ar.add(u, x[2]));
        }
        for op in [
            Binary::Add,
            Binary::Sub,
            Binary::Mul,
            Binary::Div,
            Binary::Pow,
            Binary::Atan2,
            Binary::Min,
            Binary::Max,
        ] {
            let a = ar.add(x[0], x[3]);
            let b = ar.mul(x[1], x[2]);
            out.push(ar.binary(op, a, b));
            // With a parameter or constant operand (one gradient empty).
            let c = ar.constant(2.5);
            out.push(ar.binary(op, a, c));
            out.push(ar.binary(op, x[3], b));
        }
        let three = ar.constant(3.0);
        out.push(ar.pow(x[0], three));
        let two = ar.constant(2.0);
        out.push(ar.pow(x[1], two));
        let rel = ar.relation(RelOp::Gt, x[0], x[1], true);
        let s = ar.unary(Unary::Sin, x[2]);
        out.push(ar.if_then_else(rel, s, x[1]));
        out.push(ar.if_then_else(rel, x[3], x[0]));
        let call = ar.call(f, &[x[0], x[1]]).unwrap();
        let tx = ar.mul(t, x[2]);
        out.push(ar.add(call, tx));
        let call_g = ar.call(g, &[x[1], x[2]]).unwrap();
        out.push(ar.mul(call_g, x[0]));
        // Shared subexpressions, cancelling and repeated partials.
        let xx = ar.mul(x[0], x[0]);
        out.push(ar.sub(xx, x[1]));
        let e = ar.unary(Unary::Exp, xx);
        out.push(ar.div(e, xx));
        let and = ar.binary(Binary::And, rel, rel);
        out.push(ar.add(and, x[1]));
        out.push(x[2]);
        out.push(x[3]);
        out
    }

    #[test]
    fn tape_jacobian_equals_the_symbolic_jacobian() {
        let mut ar = Arena::new();
        let roots = model(&mut ar);
        let rel = RelationTable::collect(&ar, &roots);
        let slot = |s: SymId| {
            Some(Slot {
                bank: 0,
                index: s.0,
            })
        };
        let prog = Program::compile(&ar, &roots, &mut { slot }, &rel).unwrap();
        let tape = prog.jacobian(&mut |s| (s.bank == 0 && s.index < 3).then_some(s.index));
        // Compacting the gradients after every few entries changes nothing.
        let compacted = prog.clone().jacobian_rows_compacting(
            0..roots.len(),
            &mut |s| (s.bank == 0 && s.index < 3).then_some(s.index),
            2,
        );
        assert_eq!(compacted.entries, tape.entries);
        assert_eq!(compacted.program.instrs.len(), tape.program.instrs.len());
        for (p, q) in compacted.program.instrs.iter().zip(&tape.program.instrs) {
            assert_eq!(format!("{p:?}"), format!("{q:?}"));
        }
        // The symbolic partials, one `diff` per root and symbol; a partial that is the
        // constant 0 is not an entry.
        let zero = ar.zero();
        let mut want_entries = Vec::new();
        let mut want_exprs = Vec::new();
        let mut syms = Vec::new();
        for (i, &r) in roots.iter().enumerate() {
            syms.clear();
            ar.symbols(r, &mut syms);
            for &s in syms.iter().filter(|s| s.0 < 3) {
                let d = ar.diff(r, s).unwrap();
                if d != zero {
                    want_entries.push((i as u32, s.0));
                    want_exprs.push(d);
                }
            }
        }
        assert_eq!(tape.entries, want_entries, "same structure");
        assert_no_dead_code(&tape.program);
        let want_prog = Program::compile(&ar, &want_exprs, &mut { slot }, &rel).unwrap();
        let mut ws = tape.program.workspace();
        let mut ws2 = want_prog.workspace();
        let mut got = vec![0.0; tape.entries.len()];
        let mut want = vec![0.0; tape.entries.len()];
        for (k, point) in [
            [0.7, 1.3, 0.4, 2.0],
            [1.9, 0.2, -0.8, -1.5],
            [0.3, 0.6, 2.2, 0.9],
        ]
        .iter()
        .enumerate()
        {
            for frozen in [None, Some(&[k % 2 == 0][..])] {
                let banks: [&[f64]; 1] = [point];
                let ctx = EvalContext {
                    banks: &banks,
                    time: 0.3,
                    relations: frozen,
                };
                tape.program.eval(&mut ws, &ctx, &mut got);
                want_prog.eval(&mut ws2, &ctx, &mut want);
                for (j, (&g, &w)) in got.iter().zip(&want).enumerate() {
                    let same = g.to_bits() == w.to_bits()
                        || (g - w).abs() <= 1e-14 * w.abs().max(1.0)
                        || (g.is_nan() && w.is_nan());
                    assert!(same, "entry {:?}: {g} vs {w}", tape.entries[j]);
                }
            }
        }
        // Hash-consing shares a few more derivative subexpressions with the original (here:
        // `sin`, `cos` and squares that the expressions also contain); the tape recomputes them.
        assert!(tape.program.n_instructions() * 10 <= want_prog.n_instructions() * 12);
    }

    /// A program's outputs with one bank of slot values, no relations.
    fn eval_on(p: &Program, bank: &[f64], time: f64) -> Vec<f64> {
        let banks: [&[f64]; 1] = [bank];
        let ctx = EvalContext {
            banks: &banks,
            time,
            relations: None,
        };
        let mut out = vec![0.0; p.n_outputs()];
        p.eval(&mut p.workspace(), &ctx, &mut out);
        out
    }

    /// The program a Jacobian is made of has no instruction that no output reads.
    fn assert_no_dead_code(p: &Program) {
        assert_eq!(
            p.clone().without_dead_code().n_instructions(),
            p.n_instructions()
        );
    }

    /// Partials that cancel (a difference of the same partial register, a `max` of two
    /// branches with the same partial), gradients no output needs (under `sign` or only in a
    /// relation) and a call with an argument it is constant in leave no dead code, and the
    /// partials are right.
    #[test]
    fn cancelled_and_unneeded_partials_leave_no_dead_code() {
        let mut ar = Arena::new();
        let x: Vec<ExprId> = (0..4).map(|k| ar.sym(SymId(k))).collect();
        let (p, q) = (x[2], x[3]);
        let s = ar.unary(Unary::Sin, x[0]);
        let u = ar.add(s, p);
        let v = ar.add(s, q);
        let xp = ar.add(x[0], p);
        let xq = ar.add(x[0], q);
        let xy = ar.mul(x[0], x[1]);
        let sg = ar.unary(Unary::Sign, xy);
        let ex = ar.unary(Unary::Exp, x[1]);
        let rel = ar.relation(RelOp::Gt, ex, p, false);
        let g: Arc<dyn ExternalFunction> = Arc::new(FnExternal::new(
            "g",
            2,
            |a| 3.0 * a[0] + a[1],
            vec![
                Some(Arc::new(FnExternal::new(
                    "g_0",
                    2,
                    |_| 3.0,
                    vec![None, None],
                ))),
                None,
            ],
        ));
        let tx = ar.unary(Unary::Tanh, x[1]);
        let call = ar.call(g, &[x[0], tx]).unwrap();
        let roots = [
            ar.sub(u, v),
            ar.binary(Binary::Max, xp, xq),
            ar.add(sg, x[1]),
            ar.if_then_else(rel, x[0], p),
            call,
        ];
        let rel_table = RelationTable::collect(&ar, &roots);
        let prog = Program::compile(
            &ar,
            &roots,
            &mut |s| {
                Some(Slot {
                    bank: 0,
                    index: s.0,
                })
            },
            &rel_table,
        )
        .unwrap();
        let mut key = |s: Slot| (s.index < 2).then_some(s.index);
        for (rows, want_entries) in [
            (0..5, vec![(1, 0), (2, 1), (3, 0), (4, 0)]),
            (0..1, vec![]),
            (1..2, vec![(0, 0)]),
            (2..5, vec![(0, 1), (1, 0), (2, 0)]),
        ] {
            let jac = prog.jacobian_rows(rows.clone(), &mut key);
            assert_eq!(jac.entries, want_entries, "rows {rows:?}");
            assert_no_dead_code(&jac.program);
            let out = eval_on(&jac.program, &[0.7, 1.3, 0.4, 2.0], 0.0);
            for (&(row, _), &got) in jac.entries.iter().zip(&out) {
                // d max/dx = 1, d(sign + y)/dy = 1, d select/dx = 1, d g/dx = 3.
                let want = [0.0, 1.0, 1.0, 1.0, 3.0][rows.start + row as usize];
                assert_eq!(got, want, "row {row} of {rows:?}");
            }
        }
    }

    /// The partials of a row `-u` or `c - u` that nothing else reads are negated outputs, not
    /// `Neg` instructions (the same bits); a row that another row reads keeps its `Neg`s, and
    /// the Jacobian of a program with negated outputs negates their partials.
    #[test]
    fn negated_rows_are_negated_outputs() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let y = ar.sym(SymId(1));
        let p = ar.sym(SymId(2));
        let xy = ar.mul(x, y);
        let n = ar.unary(Unary::Neg, xy);
        let e = ar.unary(Unary::Exp, x);
        let pe = ar.mul(p, e);
        let d = ar.sub(pe, xy);
        let nx = ar.mul(n, x);
        let slot = |s: SymId| {
            Some(Slot {
                bank: 0,
                index: s.0,
            })
        };
        let rel = RelationTable::collect(&ar, &[n, d, nx]);
        let mut key = |s: Slot| (s.index < 2).then_some(s.index);
        let count_negs = |p: &Program| {
            p.instrs
                .iter()
                .filter(|i| matches!(i.op, Op::Unary(Unary::Neg)))
                .count()
        };
        let bank = [0.7, -1.3, 2.5];
        let eval = |p: &Program| eval_on(p, &bank, 0.0);
        let (xv, yv, pv) = (bank[0], bank[1], bank[2]);
        // Rows nothing else reads: no `Neg` at all.
        let prog = Program::compile(&ar, &[n, d], &mut { slot }, &rel).unwrap();
        let jac = prog.jacobian(&mut key);
        assert_eq!(jac.entries, [(0, 0), (0, 1), (1, 0), (1, 1)]);
        assert_eq!(count_negs(&jac.program), 0);
        let want = [-yv, -xv, xv.exp() * pv - yv, -xv];
        let got = eval(&jac.program);
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(g.to_bits(), w.to_bits());
        }
        // The second derivatives through the negated outputs: d(-y)/dy, d(-x)/dx.
        let jac2 = jac.program.jacobian(&mut key);
        assert_eq!(jac2.entries, [(0, 1), (1, 0), (2, 0), (2, 1), (3, 0)]);
        assert_eq!(eval(&jac2.program), [-1.0, -1.0, xv.exp() * pv, -1.0, -1.0]);
        // `n` is read by the third row: its partials are instructions.
        let prog = Program::compile(&ar, &[n, d, nx], &mut { slot }, &rel).unwrap();
        let jac = prog.jacobian(&mut key);
        assert!(count_negs(&jac.program) >= 2);
        let got = eval(&jac.program);
        assert_eq!(got[..2], [-yv, -xv]);
        assert_no_dead_code(&jac.program);
    }

    #[test]
    fn halves_of_the_rows_give_the_same_jacobian() {
        let mut ar = Arena::new();
        let roots = model(&mut ar);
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
        let mut key = |s: Slot| (s.index < 3).then_some(s.index);
        let whole = prog.jacobian(&mut key);
        let h = roots.len() / 2;
        let first = prog.jacobian_rows(0..h, &mut key);
        let second = prog.jacobian_rows(h..roots.len(), &mut key);
        // The same as the Jacobians of the restricted programs.
        for (part, range) in [(&first, 0..h), (&second, h..roots.len())] {
            let r = prog.restricted(range).jacobian(&mut key);
            assert_eq!(r.entries, part.entries);
            assert_eq!(r.program.n_instructions(), part.program.n_instructions());
            assert_no_dead_code(&part.program);
        }
        assert!(first.program.n_instructions() < prog.n_instructions());
        let mut entries = first.entries.clone();
        entries.extend(second.entries.iter().map(|&(r, k)| (r + h as u32, k)));
        assert_eq!(entries, whole.entries);
        let bank = [0.7, 1.3, 0.4, 2.0];
        let eval = |p: &Program| eval_on(p, &bank, 0.3);
        let mut halves = eval(&first.program);
        halves.extend(eval(&second.program));
        let all = eval(&whole.program);
        assert_eq!(halves.len(), all.len());
        for (a, b) in halves.iter().zip(&all) {
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
        }
    }

    #[test]
    fn dead_code_is_removed_and_outputs_reorder() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let y = ar.sym(SymId(1));
        let s = ar.unary(Unary::Sin, x);
        let e = ar.mul(s, y);
        let rel = RelationTable::collect(&ar, &[e]);
        let prog = Program::compile(
            &ar,
            &[e],
            &mut |s| {
                Some(Slot {
                    bank: 0,
                    index: s.0,
                })
            },
            &rel,
        )
        .unwrap();
        // A range beyond the outputs is cut to them (here: nothing is left).
        let none = prog.restricted(1..4);
        assert_eq!((none.n_outputs(), none.n_instructions()), (0, 0));
        let jac = prog.jacobian(&mut |s| Some(s.index));
        // d/dx = cos(x) * y, d/dy = sin(x): the product `e` itself is not computed.
        assert_eq!(jac.entries, [(0, 0), (0, 1)]);
        assert_eq!(jac.program.n_instructions(), 5);
        let p = jac.program.reorder_outputs(&[1, 0]);
        let out = eval_on(&p, &[0.5, 3.0], 0.0);
        assert_eq!(out, [0.5f64.sin(), 0.5f64.cos() * 3.0]);
    }
}

//! The hash-consed expression DAG.
//!
//! Every node is interned: building the same operation on the same children twice returns the same
//! [`ExprId`], so common subexpressions are shared for free and equality of ids is structural
//! equality. Children are always created before their parents, so **a child's id is always smaller
//! than its parent's**; sorting a set of nodes by id is a topological order. Every traversal in
//! this crate relies on that and none recurses, so arbitrarily deep expressions cannot overflow the
//! stack.
//!
//! Constructors fold constants and apply identities that are exact in IEEE arithmetic for finite
//! values (`x + 0`, `x * 1`, `x * 0`, `x - x`, `--x`, ...), and order the operands of commutative
//! operations canonically.

use std::fmt;
use std::sync::Arc;

use rustc_hash::FxHashMap;

use crate::external::ExternalFunction;
use crate::scratch::{Scratch, ScratchPool};

/// Identifies a node of an [`Arena`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct ExprId(pub(crate) u32);

impl ExprId {
    /// The dense index of this node (ids are assigned 0, 1, 2, ... in creation order).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A symbol: a named input of expressions (an unknown, a derivative, a parameter...). What a
/// symbol means is up to the caller; the arena only stores the number.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug, Default)]
pub struct SymId(pub u32);

/// Identifies an external function registered in an [`Arena`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct FuncId(pub(crate) u32);

/// One-argument operations.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Unary {
    /// `-x`
    Neg,
    /// `exp(x)`
    Exp,
    /// natural logarithm `log(x)`
    Log,
    /// `sqrt(x)`
    Sqrt,
    /// `sin(x)`
    Sin,
    /// `cos(x)`
    Cos,
    /// `tan(x)`
    Tan,
    /// `atan(x)`
    Atan,
    /// `tanh(x)`
    Tanh,
    /// `abs(x)` (continuous, no event)
    Abs,
    /// `sign(x)`: -1, 0 or 1 (piecewise constant, derivative zero)
    Sign,
    /// logical negation of a condition (1 -> 0, 0 -> 1)
    Not,
}

/// Two-argument operations.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Binary {
    /// `a + b`
    Add,
    /// `a - b`
    Sub,
    /// `a * b`
    Mul,
    /// `a / b`
    Div,
    /// `a ^ b`
    Pow,
    /// `atan2(a, b)` (a = y, b = x)
    Atan2,
    /// `min(a, b)` (continuous, no event)
    Min,
    /// `max(a, b)` (continuous, no event)
    Max,
    /// logical and of two conditions
    And,
    /// logical or of two conditions
    Or,
}

/// Relational operators. A relation evaluates to 1.0 (true) or 0.0 (false).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum RelOp {
    /// `a < b`
    Lt,
    /// `a <= b`
    Le,
    /// `a > b`
    Gt,
    /// `a >= b`
    Ge,
}

impl RelOp {
    /// Evaluates the relation.
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            RelOp::Lt => a < b,
            RelOp::Le => a <= b,
            RelOp::Gt => a > b,
            RelOp::Ge => a >= b,
        }
    }
}

/// A node of the DAG.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A constant, stored as its bit pattern so nodes can be hashed.
    Const(u64),
    /// A symbol.
    Sym(SymId),
    /// Simulation time.
    Time,
    /// A one-argument operation.
    Unary(Unary, ExprId),
    /// A two-argument operation.
    Binary(Binary, ExprId, ExprId),
    /// A relation. With `event: true` its value is frozen between events and its zero crossing
    /// (`a - b`) is an event indicator; with `event: false` it is evaluated live (used inside the
    /// derivatives of `min`/`max`, and for `noEvent`).
    Rel {
        /// The operator.
        op: RelOp,
        /// Left operand.
        a: ExprId,
        /// Right operand.
        b: ExprId,
        /// Whether the relation generates events.
        event: bool,
    },
    /// `if cond then a else b` (both branches are evaluated; the condition selects).
    If(ExprId, ExprId, ExprId),
    /// A call of an external function; the arguments are `args[start..start + len]` of the arena's
    /// argument pool.
    Call {
        /// The function.
        func: FuncId,
        /// Start of the arguments in the argument pool.
        start: u32,
        /// Number of arguments.
        len: u32,
    },
}

impl Node {
    /// The children of this node, in order.
    pub fn children<'a>(&'a self, arena: &'a Arena) -> impl Iterator<Item = ExprId> + 'a {
        let (fixed, pool): ([Option<ExprId>; 3], &[ExprId]) = match *self {
            Node::Const(_) | Node::Sym(_) | Node::Time => ([None; 3], &[]),
            Node::Unary(_, a) => ([Some(a), None, None], &[]),
            Node::Binary(_, a, b) | Node::Rel { a, b, .. } => ([Some(a), Some(b), None], &[]),
            Node::If(c, a, b) => ([Some(c), Some(a), Some(b)], &[]),
            Node::Call { start, len, .. } => (
                [None; 3],
                &arena.args[start as usize..(start + len) as usize],
            ),
        };
        fixed.into_iter().flatten().chain(pool.iter().copied())
    }
}

/// Log2 of the number of ids per segment of the [`Interner`].
const SEGMENT_BITS: u32 = 14;

/// Log2 of the smallest table.
const MIN_TABLE_BITS: u32 = 10;

/// One segment's table: open addressing with linear probing over `cap` consecutive words of the
/// [`Interner`]'s slot array, from `start`.
///
/// A slot is `hash32 << 32 | (id + 1)`, or 0 when empty. Probing reads consecutive words, so a
/// lookup usually touches one cache line of the table (plus the node it finds); growing never
/// reads `nodes`, the stored hash gives each entry's new position.
#[derive(Clone, Copy)]
struct Table {
    start: usize,
    len: usize,
    /// `64 - log2(capacity)`: the position of a hash is the top bits of its Fibonacci spread.
    shift: u32,
}

impl Table {
    #[inline]
    fn cap(self) -> usize {
        1 << (64 - self.shift)
    }

    /// The position of hash `h` in the table, relative to its start.
    #[inline]
    fn home(self, h: u32) -> usize {
        (u64::from(h).wrapping_mul(0x9e37_79b9_7f4a_7c15) >> self.shift) as usize
    }

    /// Whether one more entry would load the table beyond 3/4.
    #[inline]
    fn is_full(self) -> bool {
        (self.len + 1) * 4 > self.cap() * 3
    }
}

/// Log2 of the capacity of a table that holds `entries` entries without growing.
fn table_bits_for(entries: usize) -> u32 {
    let mut bits = MIN_TABLE_BITS;
    while (entries + 1) * 4 > (3 << bits) {
        bits += 1;
    }
    bits
}

/// The hash-consing index: one hash table per segment of 2^14 consecutive node ids, a node being
/// kept in the table of the segment of its youngest (largest-id) child; leaves (constants, time,
/// calls without arguments) are in segment 0.
///
/// Why segments: a model's nodes are built, and later rebuilt by substitution and
/// differentiation, mostly from recent nodes, so lookups go to the few tables of recent segments,
/// which stay in cache, where one table for the whole arena (0.25 to 0.5 GB at 30 million nodes)
/// makes every lookup a cache and TLB miss. Each table grows on its own, copying only itself.
/// The segment of a node follows from the node, so a lookup probes exactly one table and
/// hash-consing stays exact.
///
/// All tables are ranges of one slot array, and a grown table's old range is reused by the next
/// table of that size: freed one by one, thousands of tables would stay in the heap as holes that
/// large allocations cannot use, while one array goes back to the system when released.
#[derive(Clone, Default)]
struct Interner {
    slots: Vec<u64>,
    tables: Vec<Table>,
    /// Starts of unused (zeroed) ranges, by log2 of their size.
    free: Vec<Vec<usize>>,
    /// Set by [`Arena::release_interning`]: the tables are rebuilt from the nodes before the next
    /// lookup.
    released: bool,
}

impl Interner {
    /// Every interned node of `nodes` (all but symbols, which are indexed separately), each
    /// segment's table sized for the load [`Table::is_full`] allows.
    fn rebuild(nodes: &[Node], args: &[ExprId]) -> Self {
        let mut counts = vec![0usize; (nodes.len() >> SEGMENT_BITS) + 1];
        for node in nodes {
            if !matches!(node, Node::Sym(_)) {
                counts[segment_of(node, args)] += 1;
            }
        }
        let total: usize = counts.iter().map(|&n| 1usize << table_bits_for(n)).sum();
        let mut t = Interner {
            slots: Vec::with_capacity(total),
            ..Interner::default()
        };
        for &n in &counts {
            t.add_table(table_bits_for(n));
        }
        for (id, node) in nodes.iter().enumerate() {
            let call_args = match *node {
                Node::Sym(_) => continue,
                Node::Call { start, len, .. } => &args[start as usize..(start + len) as usize],
                _ => &[],
            };
            let h = short_hash(node, call_args);
            let seg = segment_of(node, args);
            let slot = t.empty_slot(seg, h);
            t.insert_at(seg, slot, h, id as u32);
        }
        t
    }

    /// A zeroed range of `1 << bits` slots: a freed one, or new at the end.
    fn alloc(&mut self, bits: u32) -> usize {
        if let Some(start) = self.free.get_mut(bits as usize).and_then(Vec::pop) {
            return start;
        }
        let start = self.slots.len();
        self.slots.resize(start + (1 << bits), 0);
        start
    }

    /// Appends an empty table of `1 << bits` slots for the next segment.
    fn add_table(&mut self, bits: u32) {
        let start = self.alloc(bits);
        self.tables.push(Table {
            start,
            len: 0,
            shift: 64 - bits,
        });
    }

    /// Makes sure segment `seg` has a table with room for one more entry (keeping the load at
    /// most 3/4), so that a slot returned by [`Interner::find`] stays valid for
    /// [`Interner::insert_at`]. New segments get tables sized for as many entries as the last
    /// one holds: segments fill alike, and small tables would all have to grow.
    #[inline]
    fn reserve(&mut self, seg: usize) {
        if seg >= self.tables.len() {
            let bits = table_bits_for(self.tables.last().map_or(0, |t| t.len));
            while self.tables.len() <= seg {
                self.add_table(bits);
            }
        }
        if self.tables[seg].is_full() {
            self.grow(seg);
        }
    }

    /// Doubles the table of `seg`, leaving its old range (zeroed) for reuse.
    #[cold]
    fn grow(&mut self, seg: usize) {
        let old = self.tables[seg];
        let bits = 65 - old.shift;
        let start = self.alloc(bits);
        self.tables[seg] = Table {
            start,
            len: 0,
            shift: 64 - bits,
        };
        for k in old.start..old.start + old.cap() {
            let s = std::mem::take(&mut self.slots[k]);
            if s != 0 {
                let h = (s >> 32) as u32;
                let slot = self.empty_slot(seg, h);
                self.slots[slot] = s;
                self.tables[seg].len += 1;
            }
        }
        let old_bits = (64 - old.shift) as usize;
        if self.free.len() <= old_bits {
            self.free.resize_with(old_bits + 1, Vec::new);
        }
        self.free[old_bits].push(old.start);
    }

    /// The first empty slot (an index into `slots`) at or after the home of `h` in `seg`.
    fn empty_slot(&self, seg: usize, h: u32) -> usize {
        let t = self.tables[seg];
        let mask = t.cap() - 1;
        let mut i = t.home(h);
        while self.slots[t.start + i] != 0 {
            i = (i + 1) & mask;
        }
        t.start + i
    }

    /// The id of the entry of `seg` with hash `h` for which `eq(id)` holds, or the empty slot
    /// where it belongs. Call [`Interner::reserve`] first.
    #[inline(always)]
    fn find(&self, seg: usize, h: u32, mut eq: impl FnMut(u32) -> bool) -> Result<u32, usize> {
        let t = self.tables[seg];
        let slots = &self.slots[t.start..t.start + t.cap()];
        let mask = slots.len() - 1;
        let mut i = t.home(h);
        loop {
            let s = slots[i];
            if s == 0 {
                return Err(t.start + i);
            }
            if (s >> 32) as u32 == h {
                let id = (s as u32) - 1;
                if eq(id) {
                    return Ok(id);
                }
            }
            i = (i + 1) & mask;
        }
    }

    /// The empty slot for hash `h` in `seg` once the table has room for one more entry: `slot`
    /// (found by [`Interner::find`]) or, if the table had to grow, the slot in the grown table.
    #[inline(always)]
    fn room_at(&mut self, seg: usize, slot: usize, h: u32) -> usize {
        if self.tables[seg].is_full() {
            self.grow(seg);
            return self.empty_slot(seg, h);
        }
        slot
    }

    /// Stores `id` with hash `h` in the empty `slot` of `seg` found by [`Interner::find`].
    #[inline]
    fn insert_at(&mut self, seg: usize, slot: usize, h: u32, id: u32) {
        debug_assert_eq!(self.slots[slot], 0);
        self.slots[slot] = (u64::from(h) << 32) | u64::from(id + 1);
        self.tables[seg].len += 1;
    }
}

/// The segment of the [`Interner`] that holds `node`: that of its youngest child.
#[inline(always)]
fn segment_of(node: &Node, args: &[ExprId]) -> usize {
    let youngest = match *node {
        Node::Const(_) | Node::Sym(_) | Node::Time => 0,
        Node::Unary(_, a) => a.0,
        Node::Binary(_, a, b) | Node::Rel { a, b, .. } => a.0.max(b.0),
        Node::If(c, a, b) => c.0.max(a.0).max(b.0),
        Node::Call { start, len, .. } => args[start as usize..(start + len) as usize]
            .iter()
            .map(|x| x.0)
            .max()
            .unwrap_or(0),
    };
    (youngest >> SEGMENT_BITS) as usize
}

/// The expression store. See the module documentation.
///
/// Interning is one probe of one table of `interned` (see [`Interner`]): `(32-bit node hash, node
/// id)` words (the node itself is stored once, in `nodes`; the stored hash lets a table grow and
/// reject mismatches without reading `nodes`). Calls are interned by function and argument
/// *values* (their arguments live in the `args` pool), through the same tables.
#[derive(Default, Clone)]
pub struct Arena {
    nodes: Vec<Node>,
    interned: Interner,
    pub(crate) args: Vec<ExprId>,
    funcs: Vec<Arc<dyn ExternalFunction>>,
    func_by_name: FxHashMap<String, FuncId>,
    /// Traversal buffers reused by every query (see [`crate::scratch`]).
    pub(crate) scratch: ScratchPool,
    /// The ids of the constants 0 and 1 once they exist (derivatives ask for them constantly).
    zero_id: Option<ExprId>,
    one_id: Option<ExprId>,
    /// `id + 1` of the node of each symbol, by [`SymId`] (0: not created yet). Symbols are dense
    /// and every equation names several, so they bypass the hash table: a lookup is one array
    /// read instead of a probe that misses the cache in a table of millions of entries.
    sym_nodes: Vec<u32>,
    /// Two bits per node (32 nodes per word): bit 0 set for a constant, bit 1 for a negation,
    /// logical not or `abs` (the unary nodes constructors look through). The constructors test
    /// every operand for these, and in a large model the operands are scattered over hundreds
    /// of megabytes of nodes: the bits answer from a table 64 times smaller, so only the rare
    /// operand that is one of these nodes is read.
    kinds: Vec<u64>,
    /// Number of event relations (`Node::Rel` with `event: true`) among the nodes: most large
    /// models have none, and a query for them can then skip the traversal of every root.
    event_relations: usize,
}

/// Mixes two words into a hash (the folded multiply of foldhash/wyhash): every input bit reaches
/// the high 32 bits, which the intern table stores and spreads into a slot position.
#[inline(always)]
fn fold_mul(a: u64, b: u64) -> u64 {
    let full =
        u128::from(a ^ 0x243f_6a88_85a3_08d3).wrapping_mul(u128::from(b ^ 0x1319_8a2e_0370_7344));
    (full as u64) ^ ((full >> 64) as u64)
}

/// The hash of a node; a call hashes its function and argument values, not its pool position.
#[inline(always)]
fn node_hash(node: &Node, call_args: &[ExprId]) -> u64 {
    let (k0, k1) = match *node {
        Node::Const(bits) => (0, bits),
        Node::Sym(s) => (1 | (u64::from(s.0) << 8), 0),
        Node::Time => (2, 0),
        Node::Unary(op, a) => (3 | ((op as u64) << 8) | (u64::from(a.0) << 32), 0),
        Node::Binary(op, a, b) => (
            4 | ((op as u64) << 8),
            u64::from(a.0) | (u64::from(b.0) << 32),
        ),
        Node::Rel { op, a, b, event } => (
            5 | ((op as u64) << 8) | (u64::from(event) << 16),
            u64::from(a.0) | (u64::from(b.0) << 32),
        ),
        Node::If(c, a, b) => (
            6 | (u64::from(c.0) << 32),
            u64::from(a.0) | (u64::from(b.0) << 32),
        ),
        Node::Call { func, len, .. } => {
            let mut h = fold_mul(7 | (u64::from(func.0) << 8), u64::from(len));
            for &x in call_args {
                h = fold_mul(h, u64::from(x.0));
            }
            return h;
        }
    };
    fold_mul(k0, k1)
}

/// The 32-bit hash stored next to a node's id.
#[inline(always)]
fn short_hash(node: &Node, call_args: &[ExprId]) -> u32 {
    (node_hash(node, call_args) >> 32) as u32
}

impl fmt::Debug for Arena {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Arena")
            .field("nodes", &self.nodes.len())
            .field("funcs", &self.funcs.len())
            .finish()
    }
}

impl Arena {
    /// An empty arena.
    pub fn new() -> Self {
        Self::default()
    }

    /// Reserves room for `additional` more nodes. Only the node list is reserved: it is filled
    /// front to back, so untouched capacity costs address space, not memory, and growth never
    /// copies it. The hash-consing table grows on its own (reserving it would touch every page,
    /// since hashes spread entries over the whole table).
    pub fn reserve_nodes(&mut self, additional: usize) {
        self.nodes.reserve(additional);
    }

    /// Frees the hash-consing tables (8 to 16 bytes per node): for a phase that only reads the
    /// arena, such as compiling programs, or a finished model. Nothing else changes; the next
    /// node built rebuilds the tables from the nodes first (one pass over the arena), so the
    /// arena stays fully hash-consed.
    pub fn release_interning(&mut self) {
        self.interned = Interner {
            released: true,
            ..Interner::default()
        };
    }

    /// Room for one more entry in the hash-consing table of segment `seg` (rebuilding released
    /// tables first), so that a slot found by [`Interner::find`] stays valid for
    /// [`Interner::insert_at`].
    #[inline]
    fn reserve_intern(&mut self, seg: usize) {
        if self.interned.released {
            self.rebuild_interning();
        }
        self.interned.reserve(seg);
    }

    #[cold]
    fn rebuild_interning(&mut self) {
        self.interned = Interner::rebuild(&self.nodes, &self.args);
    }

    /// Frees the traversal buffers the arena keeps between queries (about 8 bytes per node once
    /// a query has visited the whole arena); the next query that needs them makes them again.
    /// Worth calling before a long phase that only reads the arena, such as compiling programs.
    pub fn release_scratch(&mut self) {
        self.scratch.clear_mut();
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena holds no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind an id.
    #[inline]
    pub fn node(&self, e: ExprId) -> Node {
        self.nodes[e.index()]
    }

    /// The arguments of a [`Node::Call`] node (empty for other nodes).
    pub fn call_args(&self, e: ExprId) -> &[ExprId] {
        match self.node(e) {
            Node::Call { start, len, .. } => &self.args[start as usize..(start + len) as usize],
            _ => &[],
        }
    }

    /// The external function behind an id.
    pub fn func(&self, f: FuncId) -> &Arc<dyn ExternalFunction> {
        &self.funcs[f.0 as usize]
    }

    /// The constant value of `e`, if it is a constant node.
    #[inline]
    pub fn as_const(&self, e: ExprId) -> Option<f64> {
        if self.kind(e) & 1 == 0 {
            return None;
        }
        match self.node(e) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    /// The symbol of `e`, if it is a symbol node.
    pub fn as_sym(&self, e: ExprId) -> Option<SymId> {
        match self.node(e) {
            Node::Sym(s) => Some(s),
            _ => None,
        }
    }

    /// The node of symbol `s` if the arena has one (unlike [`Arena::sym`], never creates it).
    pub fn find_sym(&self, s: SymId) -> Option<ExprId> {
        match self.sym_nodes.get(s.0 as usize) {
            Some(&k) if k != 0 => Some(ExprId(k - 1)),
            _ => None,
        }
    }

    /// Interns a node that is not a call (one table probe).
    #[inline(always)]
    fn intern(&mut self, node: Node) -> ExprId {
        debug_assert!(!matches!(node, Node::Call { .. } | Node::Sym(_)));
        let h = short_hash(&node, &[]);
        let seg = segment_of(&node, &[]);
        self.table_for(seg);
        let nodes = &self.nodes;
        match self.interned.find(seg, h, |id| nodes[id as usize] == node) {
            Ok(id) => ExprId(id),
            Err(slot) => {
                let id = self.next_id();
                let slot = self.interned.room_at(seg, slot, h);
                self.interned.insert_at(seg, slot, h, id);
                self.push_node(node);
                ExprId(id)
            }
        }
    }

    /// Makes sure segment `seg` has a table to probe. Released tables have no segments, so the
    /// one comparison also catches them; room for an insertion is only made on a miss (see
    /// [`Interner::room_at`]): most lookups of a rebuild find their node.
    #[inline(always)]
    fn table_for(&mut self, seg: usize) {
        if seg >= self.interned.tables.len() {
            self.new_tables(seg);
        }
    }

    #[cold]
    #[inline(never)]
    fn new_tables(&mut self, seg: usize) {
        self.reserve_intern(seg);
    }

    /// Appends `node` (its id is [`Arena::next_id`]) and records its kind bits.
    #[inline]
    fn push_node(&mut self, node: Node) {
        let i = self.nodes.len();
        if i % 32 == 0 {
            self.kinds.push(0);
        }
        let bits = match node {
            Node::Const(_) => 1u64,
            Node::Unary(Unary::Neg | Unary::Not | Unary::Abs, _) => 2,
            _ => 0,
        };
        if bits != 0 {
            self.kinds[i / 32] |= bits << (2 * (i % 32));
        }
        if let Node::Rel { event: true, .. } = node {
            self.event_relations += 1;
        }
        self.nodes.push(node);
    }

    /// Whether any node is an event relation (`Node::Rel` with `event: true`), reachable or not.
    pub fn has_event_relations(&self) -> bool {
        self.event_relations > 0
    }

    /// The kind bits of `e` (see `kinds`).
    #[inline(always)]
    fn kind(&self, e: ExprId) -> u64 {
        let i = e.index();
        (self.kinds[i / 32] >> (2 * (i % 32))) & 3
    }

    /// The id the next new node gets.
    fn next_id(&self) -> u32 {
        // `u32::MAX` is not an id: the table stores `id + 1`.
        match u32::try_from(self.nodes.len()) {
            Ok(id) if id < u32::MAX => id,
            _ => panic!("more than 2^32 - 1 expression nodes"),
        }
    }

    /// A constant. `-0.0` is normalized to `0.0` so that both intern to one node.
    pub fn constant(&mut self, value: f64) -> ExprId {
        let value = if value == 0.0 { 0.0 } else { value };
        self.intern(Node::Const(value.to_bits()))
    }

    /// The constant 0.
    #[inline]
    pub fn zero(&mut self) -> ExprId {
        if let Some(z) = self.zero_id {
            return z;
        }
        let z = self.constant(0.0);
        self.zero_id = Some(z);
        z
    }

    /// The constant 1.
    #[inline]
    pub fn one(&mut self) -> ExprId {
        if let Some(o) = self.one_id {
            return o;
        }
        let o = self.constant(1.0);
        self.one_id = Some(o);
        o
    }

    /// A symbol node.
    pub fn sym(&mut self, s: SymId) -> ExprId {
        if let Some(e) = self.find_sym(s) {
            return e;
        }
        let i = s.0 as usize;
        if i >= self.sym_nodes.len() {
            self.sym_nodes
                .resize((i + 1).max(2 * self.sym_nodes.len()), 0);
        }
        let id = self.next_id();
        self.push_node(Node::Sym(s));
        self.sym_nodes[i] = id + 1;
        ExprId(id)
    }

    /// Simulation time.
    pub fn time(&mut self) -> ExprId {
        self.intern(Node::Time)
    }

    /// Registers an external function (once per distinct name; a second registration under the
    /// same name returns the first id, since names identify functions).
    pub fn register(&mut self, func: Arc<dyn ExternalFunction>) -> FuncId {
        if let Some(&id) = self.func_by_name.get(func.name()) {
            return id;
        }
        let id = FuncId(self.funcs.len() as u32);
        self.func_by_name.insert(func.name().to_string(), id);
        self.funcs.push(func);
        id
    }

    /// A call of an external function. Calls with constant arguments are folded.
    ///
    /// # Errors
    /// When the number of arguments differs from the function's arity.
    pub fn call(
        &mut self,
        func: Arc<dyn ExternalFunction>,
        args: &[ExprId],
    ) -> Result<ExprId, String> {
        if args.len() != func.arity() {
            return Err(format!(
                "function `{}` takes {} argument(s), got {}",
                func.name(),
                func.arity(),
                args.len()
            ));
        }
        let fid = self.register(func);
        Ok(self.call_id(fid, args))
    }

    pub(crate) fn call_id(&mut self, fid: FuncId, args: &[ExprId]) -> ExprId {
        if args.iter().all(|&a| self.as_const(a).is_some()) {
            let values: Vec<f64> = args.iter().filter_map(|&a| self.as_const(a)).collect();
            let v = self.funcs[fid.0 as usize].eval(&values);
            return self.constant(v);
        }
        let len = u32::try_from(args.len()).expect("more than 2^32 call arguments");
        let probe = Node::Call {
            func: fid,
            start: 0,
            len,
        };
        let h = short_hash(&probe, args);
        let seg = (args.iter().map(|x| x.0).max().unwrap_or(0) >> SEGMENT_BITS) as usize;
        self.table_for(seg);
        let nodes = &self.nodes;
        let pool = &self.args;
        let same = |id: u32| match nodes[id as usize] {
            Node::Call {
                func,
                start,
                len: l,
            } => func == fid && l == len && pool[start as usize..(start + l) as usize] == *args,
            _ => false,
        };
        match self.interned.find(seg, h, same) {
            Ok(id) => ExprId(id),
            Err(slot) => {
                let id = self.next_id();
                let start = u32::try_from(self.args.len()).expect("more than 2^32 call arguments");
                let slot = self.interned.room_at(seg, slot, h);
                self.interned.insert_at(seg, slot, h, id);
                self.args.extend_from_slice(args);
                self.push_node(Node::Call {
                    func: fid,
                    start,
                    len,
                });
                ExprId(id)
            }
        }
    }

    /// A one-argument operation, folded where possible.
    pub fn unary(&mut self, op: Unary, a: ExprId) -> ExprId {
        if let Some(x) = self.as_const(a) {
            return self.constant(eval_unary(op, x));
        }
        if self.kind(a) & 2 == 0 {
            return self.intern(Node::Unary(op, a));
        }
        match (op, self.node(a)) {
            (Unary::Neg, Node::Unary(Unary::Neg, inner)) => return inner,
            (Unary::Not, Node::Unary(Unary::Not, inner)) => return inner,
            (Unary::Abs, Node::Unary(Unary::Abs, _)) => return a,
            _ => {}
        }
        self.intern(Node::Unary(op, a))
    }

    /// A two-argument operation, folded where possible.
    pub fn binary(&mut self, op: Binary, a: ExprId, b: ExprId) -> ExprId {
        if self.kind(a) | self.kind(b) == 0 {
            // Neither operand is a constant nor a node the folds look through (most operations
            // of a model): of the folds below only those of equal operands can apply.
            match op {
                Binary::Sub if a == b => return self.zero(),
                Binary::Min | Binary::Max if a == b => return a,
                _ => {}
            }
            let (a, b) = if is_commutative(op) && b < a {
                (b, a)
            } else {
                (a, b)
            };
            return self.intern(Node::Binary(op, a, b));
        }
        self.binary_folding(op, a, b)
    }

    /// [`Arena::binary`] with a constant or a negation-like operand.
    #[inline(never)]
    fn binary_folding(&mut self, op: Binary, a: ExprId, b: ExprId) -> ExprId {
        let ca = self.as_const(a);
        let cb = self.as_const(b);
        if let (Some(x), Some(y)) = (ca, cb) {
            return self.constant(eval_binary(op, x, y));
        }
        match op {
            Binary::Add => {
                if ca == Some(0.0) {
                    return b;
                }
                if cb == Some(0.0) {
                    return a;
                }
                if self.kind(b) & 2 != 0 {
                    if let Node::Unary(Unary::Neg, nb) = self.node(b) {
                        return self.binary(Binary::Sub, a, nb);
                    }
                }
            }
            Binary::Sub => {
                if cb == Some(0.0) {
                    return a;
                }
                if ca == Some(0.0) {
                    return self.unary(Unary::Neg, b);
                }
                if a == b {
                    return self.zero();
                }
                if self.kind(b) & 2 != 0 {
                    if let Node::Unary(Unary::Neg, nb) = self.node(b) {
                        return self.binary(Binary::Add, a, nb);
                    }
                }
            }
            Binary::Mul => {
                if ca == Some(0.0) || cb == Some(0.0) {
                    return self.zero();
                }
                if ca == Some(1.0) {
                    return b;
                }
                if cb == Some(1.0) {
                    return a;
                }
                if ca == Some(-1.0) {
                    return self.unary(Unary::Neg, b);
                }
                if cb == Some(-1.0) {
                    return self.unary(Unary::Neg, a);
                }
            }
            Binary::Div => {
                if cb == Some(1.0) {
                    return a;
                }
                if ca == Some(0.0) {
                    return self.zero();
                }
                if cb == Some(-1.0) {
                    return self.unary(Unary::Neg, a);
                }
            }
            Binary::Pow => {
                if cb == Some(1.0) {
                    return a;
                }
                if cb == Some(0.0) {
                    return self.one();
                }
            }
            Binary::Min | Binary::Max if a == b => return a,
            _ => {}
        }
        let (a, b) = if is_commutative(op) && b < a {
            (b, a)
        } else {
            (a, b)
        };
        self.intern(Node::Binary(op, a, b))
    }

    /// A relation; see [`Node::Rel`].
    pub fn relation(&mut self, op: RelOp, a: ExprId, b: ExprId, event: bool) -> ExprId {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.constant(f64::from(u8::from(op.holds(x, y))));
        }
        self.intern(Node::Rel { op, a, b, event })
    }

    /// `if cond then a else b`, folded when the condition is constant or both branches agree.
    pub fn if_then_else(&mut self, cond: ExprId, a: ExprId, b: ExprId) -> ExprId {
        if a == b {
            return a;
        }
        if let Some(c) = self.as_const(cond) {
            return if c != 0.0 { a } else { b };
        }
        self.intern(Node::If(cond, a, b))
    }

    /// `a + b`
    #[inline]
    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Add, a, b)
    }
    /// `a - b`
    #[inline]
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Sub, a, b)
    }
    /// `a * b`
    #[inline]
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Mul, a, b)
    }
    /// `a / b`
    #[inline]
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Div, a, b)
    }
    /// `a ^ b`
    #[inline]
    pub fn pow(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Pow, a, b)
    }
    /// `-a`
    #[inline]
    pub fn neg(&mut self, a: ExprId) -> ExprId {
        self.unary(Unary::Neg, a)
    }
    /// `c * a` for a constant `c`.
    pub fn scale(&mut self, c: f64, a: ExprId) -> ExprId {
        let c = self.constant(c);
        self.mul(c, a)
    }
    /// The sum of `terms` (0 for none).
    pub fn sum(&mut self, terms: impl IntoIterator<Item = ExprId>) -> ExprId {
        let mut acc: Option<ExprId> = None;
        for t in terms {
            acc = Some(match acc {
                None => t,
                Some(s) => self.add(s, t),
            });
        }
        acc.unwrap_or_else(|| self.zero())
    }

    /// Modelica's `regRoot(x, delta)`: `x / (x^2 + delta^2)^(1/4)`, a sign-preserving square root
    /// that is smooth (infinitely differentiable) at zero with finite slope `1/sqrt(delta)`. For
    /// `|x| >> delta` it tends to `sign(x) sqrt(|x|)`. Used for flow laws `m ~ sqrt(dp)`.
    pub fn reg_root(&mut self, x: ExprId, delta: ExprId) -> ExprId {
        let x2 = self.mul(x, x);
        let d2 = self.mul(delta, delta);
        let s = self.add(x2, d2);
        let q = self.constant(0.25);
        let root4 = self.pow(s, q);
        self.div(x, root4)
    }

    /// Modelica's `regSquare`-style smooth signed square: `x * sqrt(x^2 + delta^2)`, which tends
    /// to `x |x|` for `|x| >> delta` and has slope `delta` at zero. Used for `dp ~ m |m|`.
    pub fn reg_square(&mut self, x: ExprId, delta: ExprId) -> ExprId {
        let x2 = self.mul(x, x);
        let d2 = self.mul(delta, delta);
        let s = self.add(x2, d2);
        let r = self.unary(Unary::Sqrt, s);
        self.mul(x, r)
    }

    /// A smooth positive part `(x + sqrt(x^2 + eps^2)) / 2`: always positive, equal to `eps/2` at
    /// zero, tends to `max(x, 0)`. Used as the mixing weight of stream connections.
    ///
    /// For `x < 0` it is evaluated as the algebraically equal `eps^2 / (2 (sqrt(x^2 + eps^2) - x))`,
    /// which avoids the cancellation of `x + sqrt(x^2 + eps^2)` (the branch switch is a live,
    /// non-event relation: both forms agree in value and slope).
    pub fn smooth_positive(&mut self, x: ExprId, eps: f64) -> ExprId {
        let e = self.constant(eps);
        let r = self.reg_square_root_sum(x, e);
        let s = self.add(x, r);
        let positive = self.scale(0.5, s);
        let e2 = self.constant(eps * eps);
        let d = self.sub(r, x);
        let d2 = self.scale(2.0, d);
        let negative = self.div(e2, d2);
        let zero = self.zero();
        let c = self.relation(RelOp::Ge, x, zero, false);
        self.if_then_else(c, positive, negative)
    }

    fn reg_square_root_sum(&mut self, x: ExprId, eps: ExprId) -> ExprId {
        let x2 = self.mul(x, x);
        let e2 = self.mul(eps, eps);
        let s = self.add(x2, e2);
        self.unary(Unary::Sqrt, s)
    }

    /// Marks the children of `e` in `sc` and pushes the new ones on its stack.
    #[inline]
    fn push_children(&self, e: ExprId, sc: &mut Scratch) {
        let mut push = |c: ExprId| {
            if sc.visit(c) {
                sc.stack.push(c);
            }
        };
        match self.nodes[e.index()] {
            Node::Const(_) | Node::Sym(_) | Node::Time => {}
            Node::Unary(_, a) => push(a),
            Node::Binary(_, a, b) | Node::Rel { a, b, .. } => {
                push(a);
                push(b);
            }
            Node::If(c, a, b) => {
                push(c);
                push(a);
                push(b);
            }
            Node::Call { start, len, .. } => {
                for &c in &self.args[start as usize..(start + len) as usize] {
                    push(c);
                }
            }
        }
    }

    /// Starts a traversal in `sc`: marks `roots` and pushes them on its stack.
    fn start_traversal(&self, roots: &[ExprId], sc: &mut Scratch) {
        sc.begin(self.nodes.len());
        for &r in roots {
            if sc.visit(r) {
                sc.stack.push(r);
            }
        }
    }

    /// Appends to `out` the nodes reachable from `roots`, ascending, leaving them marked in `sc`.
    ///
    /// Many roots over a range of ids not much wider than what they reach (a whole model's
    /// residuals) are marked by one descending sweep of the range instead of a depth-first
    /// search: children have smaller ids than their parents, so a node is final when the sweep
    /// reaches it; the stamps and nodes are read in order, and no stack or sort is needed.
    pub(crate) fn collect(&self, roots: &[ExprId], sc: &mut Scratch, out: &mut Vec<ExprId>) {
        self.start_traversal(roots, sc);
        let start = out.len();
        if roots.len() >= SWEEP_MIN_ROOTS {
            let (lo, hi) = roots
                .iter()
                .fold((u32::MAX, 0), |(lo, hi), r| (lo.min(r.0), hi.max(r.0)));
            if (hi - lo) as usize <= roots.len().saturating_mul(SWEEP_SPAN_PER_ROOT) {
                sc.stack.clear();
                self.sweep(sc, lo, hi, out);
                out[start..].reverse();
                return;
            }
        }
        let (mut lo, mut hi) = (u32::MAX, 0);
        // The marking loop written out over the scratch's fields (rather than through
        // `push_children`): it is the inner loop of every substitution, and with the stamps,
        // epoch and nodes in locals each operand costs a compare, a store and a push.
        let epoch = sc.epoch;
        let stamp = &mut sc.stamp[..];
        let stack = &mut sc.stack;
        let nodes = &self.nodes[..];
        let mut mark = |c: ExprId, stack: &mut Vec<ExprId>| {
            let s = &mut stamp[c.index()];
            if *s != epoch {
                *s = epoch;
                stack.push(c);
            }
        };
        while let Some(e) = stack.pop() {
            out.push(e);
            lo = lo.min(e.0);
            hi = hi.max(e.0);
            match nodes[e.index()] {
                Node::Const(_) | Node::Sym(_) | Node::Time => {}
                Node::Unary(_, a) => mark(a, stack),
                Node::Binary(_, a, b) | Node::Rel { a, b, .. } => {
                    mark(a, stack);
                    mark(b, stack);
                }
                Node::If(c, a, b) => {
                    mark(c, stack);
                    mark(a, stack);
                    mark(b, stack);
                }
                Node::Call { start, len, .. } => {
                    for &c in &self.args[start as usize..(start + len) as usize] {
                        mark(c, stack);
                    }
                }
            }
        }
        if out.len() > start {
            sc.sort_marked(&mut out[start..], lo, hi);
        }
    }

    /// The marking of [`Arena::collect`] as a sweep down from `hi` (the marked roots lie in
    /// `lo..=hi`), appending the marked nodes to `out` in descending order.
    fn sweep(&self, sc: &mut Scratch, lo: u32, hi: u32, out: &mut Vec<ExprId>) {
        let epoch = sc.epoch;
        // Only ids up to `hi` are read or written (children are below their parents).
        let stamp = &mut sc.stamp[..=hi as usize];
        let nodes = &self.nodes[..];
        // The lowest marked id so far, in a local (a closure capturing it would keep it in
        // memory across the loop).
        let mut lo = lo as usize;
        let mut i = hi as usize + 1;
        while i > lo {
            i -= 1;
            if stamp[i] != epoch {
                continue;
            }
            out.push(ExprId(i as u32));
            macro_rules! mark {
                ($c:expr) => {{
                    let c = $c.index();
                    stamp[c] = epoch;
                    lo = lo.min(c);
                }};
            }
            match nodes[i] {
                Node::Const(_) | Node::Sym(_) | Node::Time => {}
                Node::Unary(_, a) => mark!(a),
                Node::Binary(_, a, b) | Node::Rel { a, b, .. } => {
                    mark!(a);
                    mark!(b);
                }
                Node::If(c, a, b) => {
                    mark!(c);
                    mark!(a);
                    mark!(b);
                }
                Node::Call { start, len, .. } => {
                    for &c in &self.args[start as usize..(start + len) as usize] {
                        mark!(c);
                    }
                }
            }
        }
    }

    /// All nodes reachable from `roots`, in ascending id order (a topological order: children
    /// first). Iterative; the traversal marks live in reusable buffers, so the cost is the size
    /// of the result, never the size of the arena.
    pub fn reachable(&self, roots: &[ExprId]) -> Vec<ExprId> {
        let mut out = Vec::new();
        self.reachable_into(roots, &mut out);
        out
    }

    /// [`Arena::reachable`] appending to `out` (reuse one buffer across many queries).
    pub fn reachable_into(&self, roots: &[ExprId], out: &mut Vec<ExprId>) {
        let mut sc = self.scratch.take();
        self.collect(roots, &mut sc, out);
        self.scratch.give(sc);
    }

    /// Appends to `out` the distinct symbols `e` depends on (in ascending symbol order).
    pub fn symbols(&self, e: ExprId, out: &mut Vec<SymId>) {
        self.symbols_many(&[e], out);
    }

    /// Appends to `out` the distinct symbols any of `roots` depends on (ascending).
    pub fn symbols_many(&self, roots: &[ExprId], out: &mut Vec<SymId>) {
        let start = out.len();
        let mut sc = self.scratch.take();
        self.start_traversal(roots, &mut sc);
        while let Some(e) = sc.stack.pop() {
            if let Node::Sym(s) = self.nodes[e.index()] {
                out.push(s);
            }
            self.push_children(e, &mut sc);
        }
        self.scratch.give(sc);
        out[start..].sort_unstable();
    }

    /// Whether `e` depends on time (directly, not through symbols).
    pub fn depends_on_time(&self, e: ExprId) -> bool {
        let mut sc = self.scratch.take();
        self.start_traversal(&[e], &mut sc);
        let mut found = false;
        while let Some(n) = sc.stack.pop() {
            if matches!(self.nodes[n.index()], Node::Time) {
                found = true;
                break;
            }
            self.push_children(n, &mut sc);
        }
        self.scratch.give(sc);
        found
    }

    /// Replaces symbols: `map(s)` returns the replacement of `s`, or `None` to keep it.
    /// Everything above a replaced symbol is rebuilt (and refolded).
    pub fn substitute(
        &mut self,
        e: ExprId,
        mut map: impl FnMut(SymId) -> Option<ExprId>,
    ) -> ExprId {
        self.substitute_many(&[e], &mut map)[0]
    }

    /// [`Arena::substitute`] for several roots sharing one traversal.
    ///
    /// The nodes below the roots are rebuilt in ascending id order (children first), so the
    /// nodes it makes, and their ids, depend only on the set of nodes reachable from the roots.
    pub fn substitute_many(
        &mut self,
        roots: &[ExprId],
        map: &mut dyn FnMut(SymId) -> Option<ExprId>,
    ) -> Vec<ExprId> {
        let mut sc = self.scratch.take_mut();
        let mut order = std::mem::take(&mut sc.order);
        order.clear();
        self.collect(roots, &mut sc, &mut order);
        // The replacement of each visited node is written over its stamp (by node id, not by
        // position in `order`): one read per operand instead of a position lookup and a read of
        // a table parallel to `order`, and no second table by node to touch (the stamps of the
        // visited nodes are in memory already). Nodes are rebuilt children first, so an
        // operand's stamp holds its replacement when its parent reads it; nodes made below are
        // never operands of visited nodes. The stamps are cleared again afterwards.
        let mut argbuf: Vec<ExprId> = Vec::new();
        for &e in &order {
            let node = self.nodes[e.index()];
            let repl = &sc.stamp;
            let get = |x: ExprId| ExprId(repl[x.index()]);
            let replaced = match node {
                Node::Const(_) | Node::Time => e,
                Node::Sym(s) => map(s).unwrap_or(e),
                Node::Unary(op, a) => {
                    let a2 = get(a);
                    if a2 == a {
                        e
                    } else {
                        self.unary(op, a2)
                    }
                }
                Node::Binary(op, a, b) => {
                    let (a2, b2) = (get(a), get(b));
                    if a2 == a && b2 == b {
                        e
                    } else {
                        self.binary(op, a2, b2)
                    }
                }
                Node::Rel { op, a, b, event } => {
                    let (a2, b2) = (get(a), get(b));
                    if a2 == a && b2 == b {
                        e
                    } else {
                        self.relation(op, a2, b2, event)
                    }
                }
                Node::If(c, a, b) => {
                    let (c2, a2, b2) = (get(c), get(a), get(b));
                    if c2 == c && a2 == a && b2 == b {
                        e
                    } else {
                        self.if_then_else(c2, a2, b2)
                    }
                }
                Node::Call { func, start, len } => {
                    let args = &self.args[start as usize..(start + len) as usize];
                    argbuf.clear();
                    argbuf.extend(args.iter().map(|&x| get(x)));
                    if argbuf[..] == *args {
                        e
                    } else {
                        self.call_id(func, &argbuf)
                    }
                }
            };
            sc.stamp[e.index()] = replaced.0;
        }
        let out = roots.iter().map(|&r| ExprId(sc.stamp[r.index()])).collect();
        sc.unmark(&order);
        sc.order = order;
        self.scratch.give_mut(sc);
        out
    }

    /// Evaluates `e` by interpretation (for parameters and one-off values; compiled
    /// [`crate::Program`]s are the fast path). Relations are evaluated live.
    pub fn eval(&self, e: ExprId, sym: &mut dyn FnMut(SymId) -> f64, time: f64) -> f64 {
        let mut sc = self.scratch.take();
        let mut order = Vec::new();
        self.collect(&[e], &mut sc, &mut order);
        sc.number(&order);
        let mut val: Vec<f64> = Vec::with_capacity(order.len());
        let mut argbuf = Vec::new();
        for &n in &order {
            let v = |x: ExprId| val[sc.pos_of(x)];
            let x = match self.node(n) {
                Node::Const(bits) => f64::from_bits(bits),
                Node::Sym(s) => sym(s),
                Node::Time => time,
                Node::Unary(op, a) => eval_unary(op, v(a)),
                Node::Binary(op, a, b) => eval_binary(op, v(a), v(b)),
                Node::Rel { op, a, b, .. } => f64::from(u8::from(op.holds(v(a), v(b)))),
                Node::If(c, a, b) => {
                    if v(c) != 0.0 {
                        v(a)
                    } else {
                        v(b)
                    }
                }
                Node::Call { func, .. } => {
                    argbuf.clear();
                    argbuf.extend(self.call_args(n).iter().map(|&x| v(x)));
                    self.funcs[func.0 as usize].eval(&argbuf)
                }
            };
            val.push(x);
        }
        self.scratch.give(sc);
        val.last().copied().unwrap_or(f64::NAN)
    }
}

/// [`Arena::collect`] sweeps instead of searching from this many roots on, when the roots' ids
/// span at most [`SWEEP_SPAN_PER_ROOT`] ids per root: a sweep costs a few instructions per id of
/// the range, a search tens per node reached.
const SWEEP_MIN_ROOTS: usize = 256;

/// See [`SWEEP_MIN_ROOTS`].
const SWEEP_SPAN_PER_ROOT: usize = 64;

fn is_commutative(op: Binary) -> bool {
    matches!(
        op,
        Binary::Add | Binary::Mul | Binary::Min | Binary::Max | Binary::And | Binary::Or
    )
}

/// Evaluates a one-argument operation.
pub fn eval_unary(op: Unary, x: f64) -> f64 {
    match op {
        Unary::Neg => -x,
        Unary::Exp => x.exp(),
        Unary::Log => x.ln(),
        Unary::Sqrt => x.sqrt(),
        Unary::Sin => x.sin(),
        Unary::Cos => x.cos(),
        Unary::Tan => x.tan(),
        Unary::Atan => x.atan(),
        Unary::Tanh => x.tanh(),
        Unary::Abs => x.abs(),
        Unary::Sign => {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
        Unary::Not => f64::from(u8::from(x == 0.0)),
    }
}

/// Evaluates a two-argument operation.
pub fn eval_binary(op: Binary, a: f64, b: f64) -> f64 {
    match op {
        Binary::Add => a + b,
        Binary::Sub => a - b,
        Binary::Mul => a * b,
        Binary::Div => a / b,
        Binary::Pow => pow(a, b),
        Binary::Atan2 => a.atan2(b),
        Binary::Min => a.min(b),
        Binary::Max => a.max(b),
        Binary::And => f64::from(u8::from(a != 0.0 && b != 0.0)),
        Binary::Or => f64::from(u8::from(a != 0.0 || b != 0.0)),
    }
}

/// `a^b` with integer exponents done by repeated multiplication (exact for negative bases).
#[inline]
pub fn pow(a: f64, b: f64) -> f64 {
    if b == b.trunc() && b.abs() <= 64.0 {
        a.powi(b as i32)
    } else {
        a.powf(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_grow_and_keep_every_node_across_a_release() {
        // 1.7 million constants in segment 0 (a table grown by copying far past its first size),
        // and a chain whose nodes spread over about a hundred segments, each node in the segment
        // of its youngest child; every node is found again, also after a release.
        let mut ar = Arena::new();
        let consts: Vec<ExprId> = (0..1_700_000)
            .map(|k| ar.constant(k as f64 + 0.5))
            .collect();
        assert!(ar.interned.tables[0].cap() >= 1 << 21);
        let x = ar.sym(SymId(0));
        let mut chain = vec![x];
        for k in 0..100_000 {
            let prev = *chain.last().unwrap();
            let e = ar.mul(prev, consts[k % 1000]);
            chain.push(e);
        }
        assert!(ar.interned.tables.len() > 100);
        let check = |ar: &mut Arena| {
            let n = ar.len();
            for (k, &id) in consts.iter().enumerate().step_by(97) {
                assert_eq!(ar.constant(k as f64 + 0.5), id);
            }
            for k in 0..100_000 {
                assert_eq!(ar.mul(chain[k], consts[k % 1000]), chain[k + 1]);
            }
            assert_eq!(ar.len(), n, "nothing duplicated");
            for t in &ar.interned.tables {
                assert!(t.len * 4 <= t.cap() * 3);
            }
        };
        check(&mut ar);
        ar.release_interning();
        check(&mut ar);
        let total: usize = ar.interned.tables.iter().map(|t| t.len).sum();
        assert_eq!(total, ar.len() - 1, "every node but the symbol is interned");
    }

    #[test]
    fn a_released_table_is_rebuilt_and_keeps_hash_consing() {
        let mut ar = Arena::new();
        let (x, y) = (ar.sym(SymId(0)), ar.sym(SymId(1)));
        let f: Arc<dyn ExternalFunction> = Arc::new(crate::FnExternal::new(
            "t.f",
            2,
            |a| a[0] * a[1],
            vec![None, None],
        ));
        let build = |ar: &mut Arena| {
            let s = ar.add(x, y);
            let c = ar.call(f.clone(), &[s, x]).unwrap();
            let e = ar.unary(Unary::Sin, c);
            (s, c, ar.mul(e, y))
        };
        let first = build(&mut ar);
        let n = ar.len();
        ar.release_interning();
        assert_eq!(build(&mut ar), first, "same nodes after the release");
        assert_eq!(ar.len(), n, "nothing duplicated");
        let z = ar.sym(SymId(2));
        let new = ar.add(first.2, z);
        assert_eq!(ar.len(), n + 2);
        ar.release_interning();
        assert_eq!(ar.add(first.2, z), new);
        assert_eq!(ar.len(), n + 2);
    }

    #[test]
    fn hash_consing_shares_and_orders_commutative_operands() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let y = ar.sym(SymId(1));
        let a = ar.add(x, y);
        let b = ar.add(y, x);
        assert_eq!(a, b);
        let m1 = ar.mul(a, x);
        let m2 = ar.mul(x, a);
        assert_eq!(m1, m2);
    }

    #[test]
    fn folding_identities() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let zero = ar.zero();
        let one = ar.one();
        assert_eq!(ar.add(x, zero), x);
        assert_eq!(ar.mul(one, x), x);
        assert_eq!(ar.mul(x, zero), zero);
        assert_eq!(ar.sub(x, x), zero);
        let nx = ar.neg(x);
        assert_eq!(ar.neg(nx), x);
        let two = ar.constant(2.0);
        let three = ar.constant(3.0);
        let six = ar.mul(two, three);
        assert_eq!(ar.as_const(six), Some(6.0));
    }

    #[test]
    fn substitute_and_eval() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let y = ar.sym(SymId(1));
        let e = ar.mul(x, y);
        let three = ar.constant(3.0);
        let e2 = ar.substitute(e, |s| (s == SymId(0)).then_some(three));
        let v = ar.eval(e2, &mut |_| 2.0, 0.0);
        assert_eq!(v, 6.0);
    }

    #[test]
    fn traversals_after_a_substitution_see_no_stale_marks() {
        // Substitution keeps replacements in the traversal stamps: ids equal to the epochs that
        // follow must not read as marks in the next traversals.
        let mut ar = Arena::new();
        let syms: Vec<ExprId> = (0..8).map(|i| ar.sym(SymId(i))).collect();
        let mut e = syms[0];
        for &x in &syms[1..] {
            e = ar.add(e, x);
            e = ar.mul(e, x);
        }
        let one = ar.one();
        for round in 0..40u32 {
            let s = SymId(round % 8);
            let before = ar.reachable(&[e]);
            let r = ar.substitute(e, |x| (x == s).then_some(one));
            assert_eq!(ar.reachable(&[e]), before, "round {round}");
            let mut syms_r = Vec::new();
            ar.symbols(r, &mut syms_r);
            assert!(!syms_r.contains(&s));
            assert_eq!(syms_r.len(), 7);
        }
    }

    #[test]
    fn deep_chain_does_not_overflow() {
        let mut ar = Arena::new();
        let mut e = ar.sym(SymId(0));
        let one = ar.one();
        for _ in 0..200_000 {
            let s = ar.add(e, one);
            e = ar.unary(Unary::Sin, s);
        }
        let v = ar.eval(e, &mut |_| 0.5, 0.0);
        assert!(v.is_finite());
    }

    #[test]
    fn calls_intern_by_argument_values() {
        let mut ar = Arena::new();
        let f: Arc<dyn ExternalFunction> = Arc::new(crate::FnExternal::new(
            "f",
            2,
            |a| a[0] - a[1],
            vec![None, None],
        ));
        let x = ar.sym(SymId(0));
        let y = ar.sym(SymId(1));
        let a = ar.call(f.clone(), &[x, y]).unwrap();
        let b = ar.call(f.clone(), &[x, y]).unwrap();
        let c = ar.call(f.clone(), &[y, x]).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(ar.call_args(c), &[y, x]);
        // Constant arguments fold; a wrong arity is an error.
        let two = ar.constant(2.0);
        let k = ar.call(f.clone(), &[two, two]).unwrap();
        assert_eq!(ar.as_const(k), Some(0.0));
        assert!(ar.call(f, &[x]).is_err());
        // Substituting an argument finds the existing call.
        let c2 = ar.substitute(a, |s| match s.0 {
            0 => Some(y),
            1 => Some(x),
            _ => None,
        });
        assert_eq!(c2, c);
    }

    /// Many nodes (the table grows several times): every node is found again, and `reachable`,
    /// `symbols` and `depends_on_time` agree with a naive recursive definition.
    #[test]
    fn interning_and_traversals_at_scale() {
        let mut ar = Arena::new();
        let mut ids: Vec<ExprId> = (0..50).map(|k| ar.sym(SymId(k))).collect();
        ids.push(ar.time());
        let mut x: u64 = 99;
        let mut rnd = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for k in 0..20_000u64 {
            let n = ids.len() as u64;
            let a = ids[(n - 1 - rnd() % n.min(30)) as usize];
            let b = ids[(rnd() % n) as usize];
            let e = match k % 5 {
                0 => ar.add(a, b),
                1 => ar.mul(a, b),
                2 => ar.unary(Unary::Sin, a),
                3 => ar.relation(RelOp::Lt, a, b, k % 2 == 0),
                _ => {
                    let c = ar.constant((k % 7) as f64);
                    ar.if_then_else(a, b, c)
                }
            };
            ids.push(e);
        }
        let len = ar.len();
        for i in 0..len {
            let e = ExprId(i as u32);
            let again = match ar.node(e) {
                Node::Const(bits) => ar.constant(f64::from_bits(bits)),
                Node::Sym(s) => ar.sym(s),
                Node::Time => ar.time(),
                Node::Unary(_, _) | Node::Binary(..) | Node::Rel { .. } | Node::If(..) => {
                    let n = ar.node(e);
                    ar.intern(n)
                }
                Node::Call { .. } => e,
            };
            assert_eq!(again, e);
        }
        assert_eq!(ar.len(), len);
        for &root in ids.iter().rev().step_by(997) {
            // Naive closure by repeated scanning.
            let mut set = std::collections::BTreeSet::new();
            let mut todo = vec![root];
            while let Some(e) = todo.pop() {
                if set.insert(e) {
                    todo.extend(ar.node(e).children(&ar));
                }
            }
            let naive: Vec<ExprId> = set.iter().copied().collect();
            assert_eq!(ar.reachable(&[root]), naive);
            let mut syms: Vec<SymId> = naive.iter().filter_map(|&e| ar.as_sym(e)).collect();
            syms.sort_unstable();
            let mut got = Vec::new();
            ar.symbols(root, &mut got);
            assert_eq!(got, syms);
            let time = naive.iter().any(|&e| matches!(ar.node(e), Node::Time));
            assert_eq!(ar.depends_on_time(root), time);
        }
        // Large root sets (the scan path of the sort).
        let all = ar.reachable(&ids);
        assert!(all.windows(2).all(|w| w[0] < w[1]));
        let mut many = Vec::new();
        ar.reachable_into(&ids[..10], &mut many);
        assert!(many.windows(2).all(|w| w[0] < w[1]));
        // Many roots over a narrow range (the sweep) and over a wide one (the search) give the
        // union of what each root reaches.
        for roots in [
            &ids[ids.len() - 600..],
            &ids.iter().step_by(70).copied().collect::<Vec<_>>()[..],
        ] {
            let mut union = std::collections::BTreeSet::new();
            for &r in roots {
                union.extend(ar.reachable(&[r]));
            }
            assert!(roots.len() >= SWEEP_MIN_ROOTS);
            assert_eq!(ar.reachable(roots), union.into_iter().collect::<Vec<_>>());
        }
        // A clone has its own (empty) scratch buffers and the same contents.
        let cl = ar.clone();
        assert_eq!(cl.reachable(&ids), all);
    }

    #[test]
    fn intern_tables_grow_reuse_ranges_and_find_with_colliding_hashes() {
        let mut t = Interner::default();
        // Few distinct hashes: long probe runs, found by `eq`, across several growths of two
        // tables, the second reusing the ranges the first left.
        let key = |id: u32| id % 7;
        for seg in 0..2 {
            for id in 0..5000u32 {
                t.reserve(seg);
                match t.find(seg, key(id), |x| x == id) {
                    Err(slot) => t.insert_at(seg, slot, key(id), id),
                    Ok(_) => panic!("{id} found before insertion"),
                }
            }
        }
        for seg in 0..2 {
            for id in 0..5000u32 {
                assert_eq!(t.find(seg, key(id), |x| x == id), Ok(id));
            }
            assert!(t.find(seg, 3, |x| x == 6000).is_err());
            assert!(t.tables[seg].len * 4 <= t.tables[seg].cap() * 3);
        }
        // Table 1 started at the size table 0 had reached, so it grew less; the ranges table 0
        // left behind are either reused or still free, never lost.
        let used: usize = t.tables.iter().map(|x| x.cap()).sum();
        let free: usize = (0..t.free.len()).map(|b| t.free[b].len() << b).sum();
        assert_eq!(used + free, t.slots.len());
    }
}

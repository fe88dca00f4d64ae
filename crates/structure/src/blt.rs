//! Block lower triangular (BLT) ordering: strongly connected components of the matched
//! dependency graph, in evaluation order.

use crate::error::{Result, StructureError};
use crate::{EqId, Incidence, Matching, VarId};

/// One block of a [`Blt`]: equations and their matched variables, parallel slices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Block<'a> {
    /// Equations of the block.
    pub eqs: &'a [EqId],
    /// `vars[i]` is the variable matched to `eqs[i]`.
    pub vars: &'a [VarId],
}

impl Block<'_> {
    /// Number of equations (= variables) in the block.
    pub fn len(&self) -> usize {
        self.eqs.len()
    }

    /// Whether the block is empty (never true for blocks produced by [`blt`]).
    pub fn is_empty(&self) -> bool {
        self.eqs.is_empty()
    }
}

/// BLT ordering stored flat (CSR): block `i` is `eqs[starts[i]..starts[i+1]]`.
///
/// Blocks are in evaluation order: every equation of block `i` refers (through matched
/// variables) only to variables of blocks `<= i`, plus unmatched variables (treated as known).
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Blt {
    eqs: Vec<EqId>,
    vars: Vec<VarId>,
    starts: Vec<u32>,
}

impl Blt {
    /// Number of blocks.
    pub fn n_blocks(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    /// Block `i` (panics-free: out-of-range gives an empty block).
    pub fn block(&self, i: usize) -> Block<'_> {
        if i + 1 >= self.starts.len() {
            return Block {
                eqs: &[],
                vars: &[],
            };
        }
        let r = self.starts[i] as usize..self.starts[i + 1] as usize;
        Block {
            eqs: &self.eqs[r.clone()],
            vars: &self.vars[r],
        }
    }

    /// Iterator over blocks in evaluation order.
    pub fn blocks(&self) -> impl Iterator<Item = Block<'_>> + '_ {
        (0..self.n_blocks()).map(|i| self.block(i))
    }

    /// All equations, concatenated in block order.
    pub fn eq_order(&self) -> &[EqId] {
        &self.eqs
    }

    /// Block index of each equation (`u32::MAX` for equations not in the BLT). `O(n)`.
    pub fn block_of_eq(&self, n_eqs: usize) -> Vec<u32> {
        let mut b = vec![u32::MAX; n_eqs];
        for i in 0..self.n_blocks() {
            for e in self.block(i).eqs {
                if let Some(x) = b.get_mut(e.idx()) {
                    *x = i as u32;
                }
            }
        }
        b
    }

    /// Sizes of all blocks.
    pub fn block_sizes(&self) -> Vec<usize> {
        self.blocks().map(|b| b.len()).collect()
    }
}

/// BLT ordering of a matched system by iterative Tarjan SCC.
///
/// Every equation must be matched (`UnmatchedEquation` otherwise); unmatched variables are
/// treated as known inputs (e.g. states). The dependency graph has an edge `e -> f` when `e`
/// uses the variable matched to `f`; Tarjan emits components sinks-first, which is exactly
/// evaluation order. Complexity `O(E + n)` time and memory, no recursion.
pub fn blt(inc: &Incidence, m: &Matching) -> Result<Blt> {
    crate::verify::verify_matching(inc, m)?;
    let n = inc.n_eqs();
    if let Some(e) = (0..n).find(|&e| m.eq_to_var()[e].is_none()) {
        return Err(StructureError::UnmatchedEquation(EqId::from_idx(e)));
    }
    const UNVISITED: u32 = u32::MAX;
    let mut index = vec![UNVISITED; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut scc_stack: Vec<EqId> = Vec::new();
    // Call stack: (node, position in its row).
    let mut call: Vec<(EqId, u32)> = Vec::new();
    let mut next_index = 0u32;
    let mut out = Blt {
        eqs: Vec::with_capacity(n),
        vars: Vec::with_capacity(n),
        starts: vec![0],
    };
    for root in 0..n {
        if index[root] != UNVISITED {
            continue;
        }
        let root = EqId::from_idx(root);
        index[root.idx()] = next_index;
        low[root.idx()] = next_index;
        next_index += 1;
        scc_stack.push(root);
        on_stack[root.idx()] = true;
        call.push((root, 0));
        while let Some(&mut (e, ref mut pos)) = call.last_mut() {
            let row = inc.vars(e);
            let own = m.var_of(e);
            let mut pushed = None;
            while (*pos as usize) < row.len() {
                let v = row[*pos as usize];
                *pos += 1;
                if Some(v) == own {
                    continue;
                }
                let Some(w) = m.eq_of(v) else { continue };
                if index[w.idx()] == UNVISITED {
                    pushed = Some(w);
                    break;
                } else if on_stack[w.idx()] {
                    low[e.idx()] = low[e.idx()].min(index[w.idx()]);
                }
            }
            if let Some(w) = pushed {
                index[w.idx()] = next_index;
                low[w.idx()] = next_index;
                next_index += 1;
                scc_stack.push(w);
                on_stack[w.idx()] = true;
                call.push((w, 0));
                continue;
            }
            // e finished.
            call.pop();
            if let Some(&(parent, _)) = call.last() {
                low[parent.idx()] = low[parent.idx()].min(low[e.idx()]);
            }
            if low[e.idx()] == index[e.idx()] {
                while let Some(x) = scc_stack.pop() {
                    on_stack[x.idx()] = false;
                    out.eqs.push(x);
                    // Matched (checked above).
                    out.vars.push(m.var_of(x).unwrap_or_default());
                    if x == e {
                        break;
                    }
                }
                out.starts.push(out.eqs.len() as u32);
            }
        }
    }
    Ok(out)
}

/// The matched dependency graph as a petgraph `DiGraph` (node weight = equation, edge weight =
/// the variable that creates the dependency), for debugging, DOT export or external analyses.
/// Node index `i` is equation `i`. `O(E + n)`.
pub fn dependency_graph(
    inc: &Incidence,
    m: &Matching,
) -> Result<petgraph::graph::DiGraph<EqId, VarId>> {
    crate::verify::verify_matching(inc, m)?;
    let mut g = petgraph::graph::DiGraph::with_capacity(inc.n_eqs(), inc.n_entries());
    for e in inc.eqs() {
        g.add_node(e);
    }
    for e in inc.eqs() {
        let own = m.var_of(e);
        for &v in inc.vars(e) {
            if Some(v) == own {
                continue;
            }
            if let Some(w) = m.eq_of(v) {
                g.add_edge(
                    petgraph::graph::NodeIndex::new(e.idx()),
                    petgraph::graph::NodeIndex::new(w.idx()),
                    v,
                );
            }
        }
    }
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verify::verify_blt;
    use crate::{maximum_matching, MatchOptions};

    fn setup(n_vars: usize, rows: &[&[u32]]) -> (Incidence, Matching) {
        let i = Incidence::from_u32_lists(n_vars, rows).unwrap();
        let m = maximum_matching(&i, &MatchOptions::default()).unwrap();
        (i, m)
    }

    #[test]
    fn mtk_1358_blt() {
        // v1 = sin(2 pi t); v1 - v2 = i1; v2 = i2; i1 = i2.
        let (i, m) = setup(4, &[&[0], &[0, 1, 2], &[1, 3], &[2, 3]]);
        let b = blt(&i, &m).unwrap();
        verify_blt(&i, &m, &b).unwrap();
        // v1 first (alone), then a 3x3 algebraic loop {v2, i1, i2}.
        assert_eq!(b.block_sizes(), vec![1, 3]);
        assert_eq!(b.block(0).eqs, &[EqId(0)]);
        assert_eq!(b.block(0).vars, &[VarId(0)]);
    }

    #[test]
    fn triangular_chain_order() {
        // e0: v2 ; e1: v2, v1 ; e2: v1, v0  -> order e0, e1, e2, each size 1.
        let (i, m) = setup(3, &[&[2], &[2, 1], &[1, 0]]);
        let b = blt(&i, &m).unwrap();
        verify_blt(&i, &m, &b).unwrap();
        assert_eq!(b.eq_order(), &[EqId(0), EqId(1), EqId(2)]);
        assert_eq!(b.n_blocks(), 3);
    }

    #[test]
    fn unmatched_vars_are_inputs_unmatched_eqs_error() {
        let i = Incidence::from_u32_lists(2, &[&[0, 1]]).unwrap();
        let m = Matching::from_eq_to_var(vec![Some(VarId(0))], 2).unwrap();
        let b = blt(&i, &m).unwrap();
        assert_eq!(b.n_blocks(), 1);
        let i = Incidence::from_u32_lists(1, &[&[0], &[0]]).unwrap();
        let m = Matching::from_eq_to_var(vec![Some(VarId(0)), None], 1).unwrap();
        assert_eq!(blt(&i, &m), Err(StructureError::UnmatchedEquation(EqId(1))));
    }

    #[test]
    fn matches_petgraph_tarjan_on_random_graphs() {
        let mut s = 11u64;
        for _ in 0..200 {
            let n = (crate::matching::tests::lcg(&mut s) % 15) as usize + 1;
            // Square system with a perfect diagonal plus random extra entries.
            let rows: Vec<Vec<VarId>> = (0..n)
                .map(|e| {
                    let mut r = vec![VarId::from_idx(e)];
                    for _ in 0..crate::matching::tests::lcg(&mut s) % 3 {
                        r.push(VarId(crate::matching::tests::lcg(&mut s) % n as u32));
                    }
                    r
                })
                .collect();
            let i = Incidence::from_lists(n, &rows).unwrap();
            let m = maximum_matching(&i, &MatchOptions::default()).unwrap();
            assert!(m.is_perfect());
            let b = blt(&i, &m).unwrap();
            verify_blt(&i, &m, &b).unwrap();
            let g = dependency_graph(&i, &m).unwrap();
            let mut ours: Vec<Vec<u32>> = b
                .blocks()
                .map(|bl| {
                    let mut v: Vec<u32> = bl.eqs.iter().map(|e| e.0).collect();
                    v.sort();
                    v
                })
                .collect();
            let mut theirs: Vec<Vec<u32>> = petgraph::algo::tarjan_scc(&g)
                .into_iter()
                .map(|c| {
                    let mut v: Vec<u32> = c.iter().map(|x| x.index() as u32).collect();
                    v.sort();
                    v
                })
                .collect();
            ours.sort();
            theirs.sort();
            assert_eq!(ours, theirs);
        }
    }
}

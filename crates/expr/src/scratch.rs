//! Reusable traversal buffers of an [`crate::Arena`].
//!
//! Every query of the arena (`reachable`, `symbols`, `substitute_many`, derivatives, program
//! compilation) visits the nodes below some roots and needs a "seen" flag and often a small dense
//! map per visited node. Allocating and clearing `arena.len()` flags per call made per-equation
//! queries quadratic; a hash set per call was linear but a large constant factor (hashing, growing,
//! then sorting). A [`Scratch`] instead keeps one *epoch stamp* per arena node: a node is marked in
//! the current traversal when its stamp equals the current epoch, so starting a traversal is
//! `epoch += 1` and never touches the arrays. The buffers live in a small pool inside the arena, so
//! `&self` queries can borrow one without locking out other threads (a query that nests another,
//! e.g. a callback evaluating a second expression, simply takes a second scratch).

use std::sync::Mutex;

use crate::arena::ExprId;

/// Traversal buffers; see the module documentation.
#[derive(Default, Debug)]
pub(crate) struct Scratch {
    /// Current traversal number; `stamp[n] == epoch` means node `n` is marked.
    pub(crate) epoch: u32,
    /// Per node: the epoch of the last traversal that marked it.
    pub(crate) stamp: Vec<u32>,
    /// Per marked node: its position in the traversal's output order (valid after
    /// [`Scratch::number`]).
    pub(crate) pos: Vec<u32>,
    /// DFS stack.
    pub(crate) stack: Vec<ExprId>,
    /// A node list reused by traversals that need one in order (substitution).
    pub(crate) order: Vec<ExprId>,
}

impl Scratch {
    /// Starts a traversal over an arena of `n` nodes: nothing is marked afterwards.
    pub(crate) fn begin(&mut self, n: usize) {
        if self.stamp.len() < n {
            // Exactly `n` stamps: traversals only mark nodes below `n`, and every stamp written
            // here is a page touched (a few bytes per arena node in a large model). `resize`
            // grows the capacity geometrically, so a growing arena still costs amortized O(1),
            // and capacity not yet filled is address space, not memory.
            self.stamp.resize(n, 0);
        }
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamp.fill(0);
            self.epoch = 1;
        }
        self.stack.clear();
    }

    /// Marks `e`; true when it was not marked yet in this traversal.
    #[inline]
    pub(crate) fn visit(&mut self, e: ExprId) -> bool {
        let s = &mut self.stamp[e.index()];
        if *s == self.epoch {
            false
        } else {
            *s = self.epoch;
            true
        }
    }

    /// Whether `e` is marked in this traversal (false for nodes newer than the traversal).
    #[inline]
    pub(crate) fn is_marked(&self, e: ExprId) -> bool {
        self.stamp.get(e.index()) == Some(&self.epoch)
    }

    /// Sorts the marked nodes `out` (exactly the nodes marked in this traversal, in any order)
    /// ascending. `lo..=hi` bounds their ids: when they are dense in that range a scan of the stamps
    /// is cheaper than a comparison sort.
    pub(crate) fn sort_marked(&self, out: &mut [ExprId], lo: u32, hi: u32) {
        let span = (hi - lo) as usize + 1;
        if out.len() >= 64 && out.len().saturating_mul(16) >= span {
            let mut k = 0;
            for (i, &s) in self.stamp[lo as usize..=hi as usize].iter().enumerate() {
                if s == self.epoch {
                    out[k] = ExprId(lo + i as u32);
                    k += 1;
                }
            }
            debug_assert_eq!(k, out.len());
        } else {
            out.sort_unstable();
        }
    }

    /// Records the position of every node of `order` in `pos`, so that [`Scratch::pos_of`] maps a
    /// node to its index (dense per-traversal maps are then `Vec`s parallel to `order`).
    pub(crate) fn number(&mut self, order: &[ExprId]) {
        self.reserve_pos(self.stamp.len());
        for (i, &e) in order.iter().enumerate() {
            self.pos[e.index()] = i as u32;
        }
    }

    /// Makes `pos` hold at least `n` entries (its contents only mean something for the nodes
    /// of the current traversal).
    pub(crate) fn reserve_pos(&mut self, n: usize) {
        if self.pos.len() < n {
            // Fresh zeroed memory instead of the old table grown: positions mean nothing across
            // traversals, and the traversals that number their nodes (derivatives, evaluation)
            // are mostly small, so only the pages of the entries they write are ever touched.
            // Overshooting costs address space only.
            let want = n.max(self.pos.len() * 3 / 2);
            self.pos = Vec::new();
            self.pos = vec![0; want];
        }
    }

    /// Clears the stamps of `nodes` (marked in this traversal) after a traversal that stored
    /// other values in them, so that no stamp can equal a later epoch. 0 is never an epoch.
    pub(crate) fn unmark(&mut self, nodes: &[ExprId]) {
        for &e in nodes {
            self.stamp[e.index()] = 0;
        }
    }

    /// The position of `e` in the order passed to [`Scratch::number`] (`e` must be in it).
    #[inline]
    pub(crate) fn pos_of(&self, e: ExprId) -> usize {
        self.pos[e.index()] as usize
    }
}

/// A pool of [`Scratch`] buffers (usually one) shared by the queries of an arena.
#[derive(Default, Debug)]
pub(crate) struct ScratchPool(Mutex<Vec<Scratch>>);

impl ScratchPool {
    /// Takes a scratch out of the pool (a fresh one when all are in use).
    pub(crate) fn take(&self) -> Scratch {
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .pop()
            .unwrap_or_default()
    }

    /// [`ScratchPool::take`] without locking, for `&mut` arena methods.
    pub(crate) fn take_mut(&mut self) -> Scratch {
        self.0
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .pop()
            .unwrap_or_default()
    }

    /// Returns a scratch to the pool.
    pub(crate) fn give(&self, s: Scratch) {
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .push(s);
    }

    /// Drops every pooled scratch (without locking).
    pub(crate) fn clear_mut(&mut self) {
        self.0
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .clear();
    }

    /// [`ScratchPool::give`] without locking.
    pub(crate) fn give_mut(&mut self, s: Scratch) {
        self.0
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .push(s);
    }
}

impl Clone for ScratchPool {
    /// Buffers are per arena: a clone starts with none.
    fn clone(&self) -> Self {
        Self::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epochs_unmark_without_clearing() {
        let mut s = Scratch::default();
        s.begin(10);
        assert!(s.visit(ExprId(3)));
        assert!(!s.visit(ExprId(3)));
        assert!(s.is_marked(ExprId(3)));
        s.begin(20);
        assert!(!s.is_marked(ExprId(3)));
        assert!(!s.is_marked(ExprId(100)));
        assert!(s.visit(ExprId(3)));
        assert!(s.visit(ExprId(15)));
        // Epoch wrap-around clears the stamps.
        s.epoch = u32::MAX;
        s.begin(20);
        assert_eq!(s.epoch, 1);
        assert!(!s.is_marked(ExprId(3)));
    }

    #[test]
    fn sort_marked_by_scan_and_by_sort() {
        let mut s = Scratch::default();
        for (n, step) in [(1000usize, 1usize), (1000, 37)] {
            s.begin(n * step + 1);
            let mut out: Vec<ExprId> = (0..n).rev().map(|i| ExprId((i * step) as u32)).collect();
            for &e in &out {
                s.visit(e);
            }
            let hi = ((n - 1) * step) as u32;
            s.sort_marked(&mut out, 0, hi);
            assert!(out.windows(2).all(|w| w[0] < w[1]));
            assert_eq!(out.len(), n);
            s.number(&out);
            for (i, &e) in out.iter().enumerate() {
                assert_eq!(s.pos_of(e), i);
            }
        }
    }
}

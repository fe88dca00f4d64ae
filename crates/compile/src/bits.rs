//! A fixed-size bitset over symbol, equation or node indices: the compiler's stages mark
//! millions of indices, and a bit each keeps those marks out of the page-fault budget that a
//! dense table of `Option`s or `bool`s would take.

/// A set of indices below a bound, iterated in ascending order. [`Bits::new`] fixes the bound;
/// [`Bits::set_growing`] raises it.
#[derive(Default)]
pub(crate) struct Bits(Vec<u64>);

impl Bits {
    pub(crate) fn new(n: usize) -> Self {
        Bits(vec![0; n.div_ceil(64)])
    }

    pub(crate) fn set(&mut self, i: usize) {
        self.0[i / 64] |= 1 << (i % 64);
    }

    /// Adds `i`, raising the bound to it if needed (for a set whose bound grows as symbols are
    /// created).
    pub(crate) fn set_growing(&mut self, i: usize) {
        if self.0.len() <= i / 64 {
            self.0.resize(i / 64 + 1, 0);
        }
        self.set(i);
    }

    /// Removes `i` (nothing beyond the bound).
    pub(crate) fn unset(&mut self, i: usize) {
        if let Some(w) = self.0.get_mut(i / 64) {
            *w &= !(1 << (i % 64));
        }
    }

    /// Whether `i` is a member (false beyond the bound).
    pub(crate) fn contains(&self, i: usize) -> bool {
        self.0.get(i / 64).is_some_and(|w| w & (1 << (i % 64)) != 0)
    }

    /// The smallest member at or above `from`.
    pub(crate) fn next_from(&self, from: usize) -> Option<usize> {
        let mut w = from / 64;
        let mut word = *self.0.get(w)? & (!0u64 << (from % 64));
        loop {
            if word != 0 {
                return Some(w * 64 + word.trailing_zeros() as usize);
            }
            w += 1;
            word = *self.0.get(w)?;
        }
    }

    /// The members, ascending.
    pub(crate) fn ones(&self) -> impl Iterator<Item = usize> + '_ {
        let mut next = 0;
        std::iter::from_fn(move || {
            let i = self.next_from(next)?;
            next = i + 1;
            Some(i)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_iterate_ascending_and_see_members_added_ahead() {
        let mut b = Bits::new(200);
        for i in [199, 0, 64, 63, 130] {
            b.set(i);
        }
        assert_eq!(b.ones().collect::<Vec<_>>(), [0, 63, 64, 130, 199]);
        assert_eq!(b.next_from(65), Some(130));
        assert_eq!(b.next_from(200), None);
        // As the derivative sweep uses it: a member set above the cursor is still visited.
        let mut seen = Vec::new();
        let mut next = 0;
        while let Some(i) = b.next_from(next) {
            seen.push(i);
            if i == 63 {
                b.set(100);
            }
            next = i + 1;
        }
        assert_eq!(seen, [0, 63, 64, 100, 130, 199]);
        assert_eq!(Bits::new(0).next_from(0), None);
        assert!(b.contains(100) && b.contains(0) && !b.contains(1) && !b.contains(1000));
        b.unset(100);
        b.unset(5000);
        assert!(!b.contains(100) && b.contains(130));
    }

    #[test]
    fn a_growing_set_raises_its_bound() {
        let mut b = Bits::default();
        assert!(!b.contains(0) && b.next_from(0).is_none());
        b.set_growing(300);
        b.set_growing(2);
        assert_eq!(b.ones().collect::<Vec<_>>(), [2, 300]);
        b.unset(300);
        assert_eq!(b.ones().collect::<Vec<_>>(), [2]);
    }
}

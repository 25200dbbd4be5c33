//! Items grouped by a small integer key (a vertex, a face) in compressed rows: the stable
//! counting sort that half-edge pairing, vertex–face incidence and the registration's
//! per-vertex edge lists all build on.

/// `(key, item)` pairs grouped by key: key `k`'s items are [`Buckets::of`]`(k)`, in the order
/// the pairs came in (a stable counting sort, O(keys + items)).
#[derive(Debug, Clone)]
pub(crate) struct Buckets<T> {
    /// Row `k` is `items[start[k]..start[k + 1]]`.
    pub(crate) start: Vec<usize>,
    pub(crate) items: Vec<T>,
}

impl<T: Copy + Default> Buckets<T> {
    /// Group `pairs` (iterated twice: counted, then placed) into `n_keys` rows. Every key must
    /// be `< n_keys`: callers filter or reject the others first.
    pub(crate) fn new(n_keys: usize, pairs: impl Iterator<Item = (usize, T)> + Clone) -> Buckets<T> {
        let mut start = vec![0usize; n_keys + 1];
        for (k, _) in pairs.clone() {
            start[k + 1] += 1;
        }
        for k in 0..n_keys {
            start[k + 1] += start[k];
        }
        let mut next = start.clone();
        let mut items = vec![T::default(); start[n_keys]];
        for (k, x) in pairs {
            items[next[k]] = x;
            next[k] += 1;
        }
        Buckets { start, items }
    }

    /// The items of key `k`, in input order.
    pub(crate) fn of(&self, k: usize) -> &[T] {
        &self.items[self.start[k]..self.start[k + 1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows hold their items in input order, empty keys included; a stable sort by key gives
    /// the same sequence (planted: an unstable order, two equal keys swapped, is not it).
    #[test]
    fn rows_are_the_stable_sort_by_key() {
        let pairs: Vec<(usize, u32)> = vec![(2, 10), (0, 11), (2, 12), (4, 13), (0, 14), (2, 15)];
        let b = Buckets::new(5, pairs.iter().copied());
        assert_eq!(b.of(0), &[11, 14]);
        assert!(b.of(1).is_empty() && b.of(3).is_empty());
        assert_eq!(b.of(2), &[10, 12, 15]);
        assert_eq!(b.of(4), &[13]);
        let mut sorted = pairs.clone();
        sorted.sort_by_key(|p| p.0);
        assert_eq!(b.items, sorted.iter().map(|p| p.1).collect::<Vec<_>>());
        assert_ne!(b.items, vec![14, 11, 10, 12, 15, 13]);
    }
}

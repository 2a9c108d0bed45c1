//! Which grains each part of the pair loop owns: the pairs are in increasing order `(i, j)`,
//! `i < j`, and split in [`SCATTER_PARTS`] fixed ranges, so the grains below the first grain
//! of a later part's first pair receive loads from the earlier parts only. A grain's load is
//! final once every part that reaches it is done, so each part's thread kicks its own grains as
//! soon as its pairs are done, and only the grains an earlier part also reaches (the few across
//! the boundary between the parts' grains and across the cell's periodic faces, in space
//! order) wait for both parts. The passes over the grains split them at the same boundary, so
//! that each thread reads and writes its own grains in every pass.

use super::*;

/// The grains of each part of the pair loop, for the neighbour list of one build.
#[derive(Debug, Clone, Default)]
pub(super) struct Ownership {
    /// The neighbour build, pair count and grain count these are of (`None`: not computed).
    of: Option<(u64, usize, usize)>,
    /// The pairs before this index are the first part's.
    pub(super) split: usize,
    /// The grains below this index are the first part's: no pair of the second part reaches
    /// them (the first grain of the second part's first pair; the grain count when that part
    /// has no pairs).
    pub(super) boundary: usize,
    /// The second part's grains that the first part's pairs reach too (as the second grain of a
    /// pair, or as the first of a row the split cuts), increasing: their loads are final only
    /// when both parts are done.
    pub(super) shared: Vec<u32>,
}

impl Ownership {
    /// The ownership of `pairs` over `grains` grains at neighbour build `build`, computed again
    /// only when one of them changed.
    pub(super) fn update(&mut self, build: u64, pairs: &[(u32, u32)], grains: usize) {
        let of = Some((build, pairs.len(), grains));
        if self.of == of {
            return;
        }
        *self = Self::of(pairs, grains);
        self.of = of;
    }

    /// The ownership of `pairs` over `grains` grains.
    fn of(pairs: &[(u32, u32)], grains: usize) -> Self {
        let split = part_split(pairs.len());
        let boundary = pairs.get(split).map_or(grains, |&(i, _)| i as usize);
        let mut shared: Vec<u32> = pairs[..split]
            .iter()
            .flat_map(|&(i, j)| [i, j])
            .filter(|&g| g as usize >= boundary)
            .collect();
        shared.sort_unstable();
        shared.dedup();
        Self {
            of: None,
            split,
            boundary,
            shared,
        }
    }
}

/// Where the pair loop's first part ends: the pairs split in [`SCATTER_PARTS`] ranges of
/// `ceil(P / parts)` pairs (at least one).
pub(super) fn part_split(pairs: usize) -> usize {
    pairs.div_ceil(SCATTER_PARTS).max(1).min(pairs)
}

// The ownership is of two parts: the first's grains, then the second's.
const _: () = assert!(SCATTER_PARTS == 2);

#[cfg(test)]
mod tests {
    use super::*;

    /// Every grain's loads come from its owner's pairs only, but for the shared grains: the
    /// claim the sweep's kicks rest on, checked pair by pair on a list with a cut row.
    #[test]
    fn a_grain_outside_the_shared_list_is_reached_by_one_part() {
        let pairs = [
            (0, 3),
            (0, 5),
            (1, 2),
            (2, 6),
            (3, 4),
            (3, 7),
            (4, 5),
            (5, 6),
        ];
        let own = Ownership::of(&pairs, 8);
        assert_eq!((own.split, own.boundary), (4, 3));
        // The first part's pairs reach 3 (whose row begins the second part), 5 and 6.
        assert_eq!(own.shared, vec![3, 5, 6]);
        for g in 0..8u32 {
            let parts: Vec<usize> = pairs
                .iter()
                .enumerate()
                .filter(|(_, p)| p.0 == g || p.1 == g)
                .map(|(k, _)| usize::from(k >= own.split))
                .collect();
            let first = parts.contains(&0);
            let second = parts.contains(&1);
            if (g as usize) < own.boundary {
                assert!(!second, "grain {g}");
            } else if own.shared.contains(&g) {
                assert!(first, "grain {g}");
            } else {
                assert!(!first, "grain {g}");
            }
        }
    }

    /// A split that cuts a row makes the row's grain shared; no pairs leave every grain to the
    /// first part.
    #[test]
    fn a_cut_row_is_shared_and_no_pairs_leave_all_to_the_first_part() {
        let pairs = [(0, 1), (1, 2), (1, 3), (1, 4)];
        let own = Ownership::of(&pairs, 5);
        assert_eq!((own.split, own.boundary), (2, 1));
        assert_eq!(own.shared, vec![1, 2]);
        let none = Ownership::of(&[], 5);
        assert_eq!((none.split, none.boundary, none.shared.len()), (0, 5, 0));
        let one = Ownership::of(&[(2, 3)], 5);
        assert_eq!((one.split, one.boundary, one.shared.len()), (1, 5, 0));
    }
}

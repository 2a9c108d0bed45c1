//! Random loose packings: grains placed one by one at random without overlap (random sequential
//! addition), reproducible from a seed, to be compressed to the target pressure afterwards.

use crate::SimError;
use crate::state::cell::ShearCell;
use crate::state::grains::Grains;
use granular_core::Vector;

/// A small, fast, seeded generator (SplitMix64): the same seed gives the same packing on every
/// machine.
#[derive(Debug, Clone)]
pub struct Random(u64);

impl Random {
    /// Seeded.
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9e37_79b9_7f4a_7c15)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A permutation of `0..count` drawn uniformly (Fisher-Yates).
    pub fn permutation(&mut self, count: usize) -> Vec<usize> {
        let mut order: Vec<usize> = (0..count).collect();
        for i in (1..count).rev() {
            let k = ((self.uniform() * (i + 1) as f64) as usize).min(i);
            order.swap(i, k);
        }
        order
    }
}

/// Diameters of `count` grains: half `small`, half `large` by number (the large ones first).
pub fn bidisperse(count: usize, small: f64, large: f64) -> Vec<f64> {
    (0..count)
        .map(|i| if i < count / 2 { large } else { small })
        .collect()
}

/// Place grains of `diameters` and `density` at random, without overlap, in a cubic cell sized
/// for `solid_fraction`. Errors when the fraction is not in (0, 0.3] (random sequential addition
/// jams near 0.38) or a grain cannot be placed in 10 000 tries.
pub fn random_loose(
    diameters: &[f64],
    density: f64,
    solid_fraction: f64,
    seed: u64,
) -> Result<(ShearCell, Grains), SimError> {
    if !(solid_fraction > 0.0 && solid_fraction <= 0.3) {
        return Err(SimError::Invalid(format!(
            "initial solid fraction {solid_fraction} must lie in (0, 0.3]"
        )));
    }
    if let Some(d) = diameters.iter().find(|d| !(d.is_finite() && **d > 0.0)) {
        return Err(granular_core::ParameterError::NotPositive {
            name: "diameter",
            value: *d,
        }
        .into());
    }
    let solid: f64 = diameters
        .iter()
        .map(|d| core::f64::consts::PI * d * d * d / 6.0)
        .sum();
    let edge = (solid / solid_fraction).cbrt();
    let cell = ShearCell::new(Vector::new(edge, edge, edge));
    let largest = diameters.iter().copied().fold(0.0, f64::max);
    // A grid of bins at least one largest diameter wide: overlaps are checked in 27 bins.
    let bins = ((edge / largest).floor() as usize).max(1);
    let width = edge / bins as f64;
    let mut grid: Vec<Vec<usize>> = vec![Vec::new(); bins * bins * bins];
    let bin_of =
        |p: &Vector| -> [usize; 3] { [0, 1, 2].map(|a| ((p[a] / width) as usize).min(bins - 1)) };
    let index = |b: [usize; 3]| (b[0] * bins + b[1]) * bins + b[2];
    let mut grains = Grains::default();
    let mut random = Random::new(seed);
    for &d in diameters {
        let radius = 0.5 * d;
        let mut placed = false;
        for _ in 0..10_000 {
            let p = Vector::new(
                random.uniform() * edge,
                random.uniform() * edge,
                random.uniform() * edge,
            );
            let b = bin_of(&p);
            let mut free = true;
            'search: for dx in [bins - 1, 0, 1] {
                for dy in [bins - 1, 0, 1] {
                    for dz in [bins - 1, 0, 1] {
                        let nb = [(b[0] + dx) % bins, (b[1] + dy) % bins, (b[2] + dz) % bins];
                        for &other in &grid[index(nb)] {
                            let (separation, _, _) =
                                cell.minimum_image(&p, &grains.position[other]);
                            if separation.norm() < radius + grains.radius[other] {
                                free = false;
                                break 'search;
                            }
                        }
                    }
                }
            }
            if free {
                grid[index(b)].push(grains.len());
                grains.push(p, radius, density);
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(SimError::Invalid(format!(
                "could not place grain {} of diameter {d} without overlap at solid fraction {solid_fraction}",
                grains.len()
            )));
        }
    }
    Ok((cell, grains))
}

/// The periodic packing `grains` in `cell` repeated `copies[a]` times along each axis: a
/// periodic packing of `copies[0] copies[1] copies[2]` times as many grains with the same
/// contacts (each copy's grains are contiguous, in the original order). For benchmarks of
/// the cost in N: one prepared packing gives every size. The cell must be at rest with no
/// Lees-Edwards offset (the tiling in y would have to carry the offset, and velocities the
/// mean flow).
pub fn tile(
    cell: &ShearCell,
    grains: &Grains,
    copies: [usize; 3],
) -> Result<(ShearCell, Grains), SimError> {
    if cell.shear_offset != 0.0 || cell.shear_rate != 0.0 {
        return Err(SimError::Invalid(format!(
            "a sheared cell (offset {}, rate {}) cannot be tiled",
            cell.shear_offset, cell.shear_rate
        )));
    }
    if copies.contains(&0) {
        return Err(SimError::Invalid(format!(
            "tile counts {copies:?} must all be at least 1"
        )));
    }
    let count = copies.iter().product::<usize>() * grains.len();
    let mut tiled = Grains {
        position: Vec::with_capacity(count),
        velocity: Vec::with_capacity(count),
        angular_velocity: Vec::with_capacity(count),
        radius: Vec::with_capacity(count),
        mass: Vec::with_capacity(count),
        material: Vec::new(),
        id: Vec::new(),
    };
    let l = cell.length;
    for a in 0..copies[0] {
        for b in 0..copies[1] {
            for c in 0..copies[2] {
                let shift = Vector::new(a as f64 * l.x, b as f64 * l.y, c as f64 * l.z);
                tiled
                    .position
                    .extend(grains.position.iter().map(|p| p + shift));
                tiled.velocity.extend_from_slice(&grains.velocity);
                tiled
                    .angular_velocity
                    .extend_from_slice(&grains.angular_velocity);
                tiled.radius.extend_from_slice(&grains.radius);
                tiled.mass.extend_from_slice(&grains.mass);
                tiled.material.extend_from_slice(&grains.material);
            }
        }
    }
    let length = Vector::new(
        l.x * copies[0] as f64,
        l.y * copies[1] as f64,
        l.z * copies[2] as f64,
    );
    Ok((ShearCell { length, ..*cell }, tiled))
}

/// The grains renumbered in spatial order: by slabs of y, rows of z within a slab, then x along
/// a row, on bins about `width` wide. Neighbours then sit close in memory, and stay close under
/// shear along x (a row moves as one). The order of grains within a bin is kept.
pub fn spatial_order(cell: &ShearCell, grains: &Grains, width: f64) -> Grains {
    grains.permuted(&spatial_permutation(cell, &grains.position, width))
}

/// The order of [`spatial_order`]: the indices of `positions` sorted by bin (stable, so that
/// grains of one bin keep their order).
pub fn spatial_permutation(cell: &ShearCell, positions: &[Vector], width: f64) -> Vec<usize> {
    // A width that is not a positive number gives one bin (the order is kept).
    let width = if width.is_finite() && width > 0.0 {
        width
    } else {
        f64::INFINITY
    };
    let bins = |a: usize| ((cell.length[a] / width).floor() as usize).clamp(1, 1 << 20);
    let (bx, by, bz) = (bins(0), bins(1), bins(2));
    let bin = |x: f64, a: usize, count: usize| {
        let t = (x / cell.length[a]).rem_euclid(1.0);
        ((t * count as f64) as usize).min(count - 1)
    };
    let key = |p: &Vector| (bin(p.y, 1, by) * bz + bin(p.z, 2, bz)) * bx + bin(p.x, 0, bx);
    let mut order: Vec<usize> = (0..positions.len()).collect();
    order.sort_by_key(|&i| key(&positions[i]));
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packing_is_loose_reproducible_and_overlap_free() {
        let diameters = bidisperse(300, 1.0, 1.2);
        let (cell, grains) = random_loose(&diameters, 1.0, 0.25, 7).unwrap();
        assert!((grains.solid_volume() / cell.volume() - 0.25).abs() < 1e-12);
        for i in 0..grains.len() {
            for j in 0..i {
                let (d, _, _) = cell.minimum_image(&grains.position[i], &grains.position[j]);
                assert!(d.norm() >= grains.radius[i] + grains.radius[j]);
            }
        }
        let (_, again) = random_loose(&diameters, 1.0, 0.25, 7).unwrap();
        assert_eq!(grains, again);
        let (_, other) = random_loose(&diameters, 1.0, 0.25, 8).unwrap();
        assert_ne!(grains.position, other.position);
        assert!(
            random_loose(&diameters, 1.0, 0.74, 7)
                .unwrap_err()
                .to_string()
                .contains("0.74")
        );
    }

    /// A drawn permutation holds every index once, moves most of them, and is the same from the
    /// same seed.
    #[test]
    fn permutations_are_permutations_and_seeded() {
        let order = Random::new(4).permutation(1000);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert!(sorted.iter().enumerate().all(|(k, &i)| i == k));
        // A uniform permutation fixes one index on average: far fewer than 100.
        assert!(order.iter().enumerate().filter(|&(k, &i)| i == k).count() < 100);
        assert_eq!(order, Random::new(4).permutation(1000));
        assert!(Random::new(4).permutation(0).is_empty());
    }

    /// A tiled packing has the contacts of its tile, once per copy, and rejects a sheared cell.
    #[test]
    fn tiling_repeats_the_contacts() {
        use crate::neighbors::NeighborList;
        let diameters = bidisperse(400, 1.0, 1.2);
        let (cell, grains) = random_loose(&diameters, 1.0, 0.3, 5).unwrap();
        let skin = 0.1;
        let single = NeighborList::build(&cell, &grains, skin).pairs.len();
        let (big, tiled) = tile(&cell, &grains, [2, 1, 3]).unwrap();
        assert_eq!(tiled.len(), 6 * grains.len());
        assert!((big.volume() - 6.0 * cell.volume()).abs() < 1e-9 * big.volume());
        assert_eq!(
            NeighborList::build(&big, &tiled, skin).pairs.len(),
            6 * single
        );
        let sheared = ShearCell {
            shear_rate: 0.1,
            ..cell
        };
        assert!(tile(&sheared, &grains, [2, 1, 1]).is_err());
        assert!(tile(&cell, &grains, [0, 1, 1]).is_err());
    }

    /// Spatial order is a renumbering (the same grains) that brings neighbours close in
    /// memory: the mean index distance of neighbour pairs falls from 780 (about N/3, random)
    /// to 134 for 2000 grains (7 slabs of bins: neighbours across a slab sit about N/7 apart,
    /// within one much closer); asserted below a quarter. Seeded, so deterministic.
    #[test]
    fn spatial_order_renumbers_and_brings_neighbours_close() {
        use crate::neighbors::NeighborList;
        let diameters = bidisperse(2000, 1.0, 1.2);
        let (cell, grains) = random_loose(&diameters, 1.0, 0.3, 9).unwrap();
        let ordered = spatial_order(&cell, &grains, 2.4);
        let mut a: Vec<(u64, u64, u64)> = grains
            .position
            .iter()
            .map(|p| (p.x.to_bits(), p.y.to_bits(), p.z.to_bits()))
            .collect();
        let mut b: Vec<(u64, u64, u64)> = ordered
            .position
            .iter()
            .map(|p| (p.x.to_bits(), p.y.to_bits(), p.z.to_bits()))
            .collect();
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b);
        let spread = |g: &Grains| {
            let pairs = NeighborList::build(&cell, g, 0.2).pairs;
            pairs.iter().map(|&(i, j)| f64::from(j - i)).sum::<f64>() / pairs.len() as f64
        };
        let (before, after) = (spread(&grains), spread(&ordered));
        println!("mean index distance of neighbours: {before:.0} -> {after:.0}");
        assert!(after < 0.25 * before, "index distance {before} -> {after}");
        assert_eq!(spatial_order(&cell, &grains, -1.0), grains);
    }
}

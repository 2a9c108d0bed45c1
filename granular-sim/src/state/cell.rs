//! The periodic shear cell with Lees-Edwards images (Lees and Edwards 1972).
//!
//! Periodic in x, y, z; the images above and below (in y) slide in x by `shear_offset`, the
//! accumulated `gammadot Ly t`, and move at `+- gammadot Ly` in x. The flow is `v_x = gammadot
//! (y - Ly/2)`, so the top of the cell moves at `+gammadot Ly / 2`.

use granular_core::Vector;

/// A periodic box `[0, Lx) x [0, Ly) x [0, Lz)` whose y images slide in x.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShearCell {
    /// Edge lengths `(Lx, Ly, Lz)`.
    pub length: Vector,
    /// x displacement of the image above (y + Ly) relative to the cell, wrapped into `[0, Lx)`.
    pub shear_offset: f64,
    /// Shear rate `gammadot = d v_x / d y`.
    pub shear_rate: f64,
}

impl ShearCell {
    /// A cell at rest with no offset.
    pub fn new(length: Vector) -> Self {
        Self {
            length,
            shear_offset: 0.0,
            shear_rate: 0.0,
        }
    }

    /// Volume `Lx Ly Lz`.
    pub fn volume(&self) -> f64 {
        self.length.x * self.length.y * self.length.z
    }

    /// Velocity of the image above relative to the cell: `gammadot Ly` along x.
    #[inline]
    pub fn image_velocity(&self) -> f64 {
        self.shear_rate * self.length.y
    }

    /// Streaming velocity of the homogeneous shear at height `y`.
    pub fn streaming_velocity(&self, y: f64) -> Vector {
        Vector::new(self.shear_rate * (y - 0.5 * self.length.y), 0.0, 0.0)
    }

    /// Advance the image offset by `dt` of shear; returns whether it wrapped (left `[0, Lx)`
    /// and was taken back by a cell length).
    pub fn advance(&mut self, dt: f64) -> bool {
        let advanced = self.shear_offset + self.image_velocity() * dt;
        self.shear_offset = advanced.rem_euclid(self.length.x);
        self.shear_offset != advanced
    }

    /// The separation `x_i - x_j` of the nearest images, and the image shift applied to j
    /// (`x_j` image = `x_j + shift`, moving at `v_j + velocity_shift`). A loop over many pairs
    /// takes [`ShearCell::images`] once and asks it instead: the same bits, without the three
    /// divisions of the inverse lengths a call.
    #[inline]
    pub fn minimum_image(&self, x_i: &Vector, x_j: &Vector) -> (Vector, Vector, Vector) {
        self.images().minimum_image(x_i, x_j)
    }

    /// The cell's minimum image with its inverse lengths computed once, for a loop over pairs.
    #[inline]
    pub fn images(&self) -> MinimumImage {
        let l = self.length;
        MinimumImage {
            length: l,
            inverse_length: Vector::new(1.0 / l.x, 1.0 / l.y, 1.0 / l.z),
            shear_offset: self.shear_offset,
            image_velocity: self.image_velocity(),
        }
    }

    /// Put a grain back into the cell; crossing y shifts its x by the offset and its x velocity
    /// by `gammadot Ly`. Returns the cell lengths it was taken back by along x, y and z (zero
    /// for a grain inside): the position before is the position after moved by
    /// [`ShearCell::translation`] of them, to rounding.
    #[inline(always)]
    pub fn wrap(&self, position: &mut Vector, velocity: &mut Vector) -> Crossings {
        let l = self.length;
        // Most grains stay inside over a step: nothing to do, and no libm floor or fmod (the
        // test inlined into the passes over the grains, the rest a call).
        if (0.0..l.x).contains(&position.x)
            && (0.0..l.y).contains(&position.y)
            && (0.0..l.z).contains(&position.z)
        {
            return NO_CROSSING;
        }
        self.wrap_outside(position, velocity)
    }

    /// [`ShearCell::wrap`] of a grain outside the cell.
    #[inline(never)]
    fn wrap_outside(&self, position: &mut Vector, velocity: &mut Vector) -> Crossings {
        let l = self.length;
        let ny = (position.y / l.y).floor();
        if ny != 0.0 {
            position.y -= ny * l.y;
            position.x -= ny * self.shear_offset;
            velocity.x -= ny * self.image_velocity();
        }
        let (x, z) = (position.x, position.z);
        position.x = position.x.rem_euclid(l.x);
        position.z = position.z.rem_euclid(l.z);
        // rem_euclid can round up to exactly L for tiny negative inputs.
        for axis in 0..3 {
            if position[axis] >= l[axis] {
                position[axis] -= l[axis];
            }
        }
        // Whole lengths taken off x and z (the y count is `ny` itself).
        let lengths = |before: f64, after: f64, length: f64| ((before - after) / length).round();
        [
            lengths(x, position.x, l.x) as i32,
            ny as i32,
            lengths(z, position.z, l.z) as i32,
        ]
    }

    /// The translation of the image `n = (nx, ny, nz)` of a point, `(nx Lx + ny offset, ny Ly,
    /// nz Lz)`, and its velocity along x, `ny gammadot Ly`. A component that no count moves is
    /// `-0.0`, so that adding it to a coordinate gives the coordinate's bits (`x + (-0.0)` is
    /// `x` for every `x`, IEEE 754).
    #[inline]
    pub fn translation(&self, [nx, ny, nz]: Crossings) -> (Vector, f64) {
        let l = self.length;
        let along = |count: i32, length: f64| {
            if count == 0 {
                -0.0
            } else {
                f64::from(count) * length
            }
        };
        let x = match (nx, ny) {
            (0, 0) => -0.0,
            (0, _) => f64::from(ny) * self.shear_offset,
            (_, 0) => f64::from(nx) * l.x,
            _ => f64::from(nx) * l.x + f64::from(ny) * self.shear_offset,
        };
        (
            Vector::new(x, along(ny, l.y), along(nz, l.z)),
            along(ny, self.image_velocity()),
        )
    }

    /// The translations of the images a neighbour pair can take ([`image_code`]), for a pair
    /// loop that looks each pair's up by its code.
    pub fn image_table(&self) -> ImageTable {
        let mut table = ImageTable {
            shift: [Vector::repeat(-0.0); 64],
            velocity: [-0.0; 64],
        };
        for code in 0..IMAGE_CODES {
            let (shift, velocity) = self.translation(image_counts(code));
            table.shift[usize::from(code)] = shift;
            table.velocity[usize::from(code)] = velocity;
        }
        table
    }
}

/// Cell lengths along x, y and z: what a wrap took a grain back by ([`ShearCell::wrap`]), or
/// the image of a pair's second grain ([`MinimumImage::image_of`]).
pub type Crossings = [i32; 3];

/// No lengths at all.
pub const NO_CROSSING: Crossings = [0, 0, 0];

/// The images a neighbour pair of grains inside the cell can take: `nx` in -2..=2 (the
/// offset moves the images above and below by up to a cell length), `ny` and `nz` in -1..=1.
pub const IMAGE_CODES: u8 = 45;

/// The code of the image `(nx, ny, nz)`: each count within the ranges of [`IMAGE_CODES`], as
/// it is for grains in the cell (a count beyond them, of grains outside it, is taken to the
/// nearest in range).
#[inline]
pub fn image_code([nx, ny, nz]: Crossings) -> u8 {
    let (nx, ny, nz) = (nx.clamp(-2, 2), ny.clamp(-1, 1), nz.clamp(-1, 1));
    (((nx + 2) * 3 + (ny + 1)) * 3 + (nz + 1)) as u8
}

/// The image of a code ([`image_code`]).
#[inline]
pub fn image_counts(code: u8) -> Crossings {
    let code = i32::from(code);
    [code / 9 - 2, (code / 3) % 3 - 1, code % 3 - 1]
}

/// The code of the pair that takes no image.
pub const NO_IMAGE: u8 = 22;

/// The translation and velocity of each image code ([`ShearCell::image_table`]), in tables of
/// 64 so that a code masked to six bits indexes them without a bounds check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageTable {
    /// Translation of the image.
    pub shift: [Vector; 64],
    /// Its velocity along x.
    pub velocity: [f64; 64],
}

/// [`ShearCell::minimum_image`] with the cell's inverse lengths at hand (a value, so that a pair
/// loop keeps it in registers rather than reading the cell through a reference every pair).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimumImage {
    length: Vector,
    inverse_length: Vector,
    shear_offset: f64,
    image_velocity: f64,
}

impl MinimumImage {
    /// [`ShearCell::minimum_image`].
    #[inline(always)]
    pub fn minimum_image(&self, x_i: &Vector, x_j: &Vector) -> (Vector, Vector, Vector) {
        let d = x_i - x_j;
        // A neighbour pair not across a face of the cell is nearer than half a cell in every
        // direction (the cell is many grains wide): every image count below is zero, so the
        // separation is `d` itself and the shifts are zero, the same bits the general path gives
        // (`d - 0 * L` is `d`, signed zeros included). One branch instead of three, and none of
        // the shift arithmetic.
        let near = |d: f64, inverse: f64| (d * inverse).abs() < 0.5;
        let inverse = &self.inverse_length;
        if near(d.y, inverse.y) & near(d.x, inverse.x) & near(d.z, inverse.z) {
            return (d, Vector::zeros(), Vector::zeros());
        }
        self.nearest_image(d)
    }

    /// [`ShearCell::minimum_image`] of the separation `d = x_i - x_j`, whatever its size.
    fn nearest_image(&self, mut d: Vector) -> (Vector, Vector, Vector) {
        let (l, inverse) = (self.length, self.inverse_length);
        let mut shift = Vector::zeros();
        let mut velocity = Vector::zeros();
        // y first: crossing it moves the image in x.
        // Multiplications by the inverse lengths instead of divisions: they round differently
        // only where a separation is half a cell length, where either image is as near.
        let ny = nearest_integer(d.y * inverse.y);
        if ny != 0.0 {
            d.y -= ny * l.y;
            d.x -= ny * self.shear_offset;
            shift.y += ny * l.y;
            shift.x += ny * self.shear_offset;
            velocity.x += ny * self.image_velocity;
        }
        let nx = nearest_integer(d.x * inverse.x);
        d.x -= nx * l.x;
        shift.x += nx * l.x;
        let nz = nearest_integer(d.z * inverse.z);
        d.z -= nz * l.z;
        shift.z += nz * l.z;
        (d, shift, velocity)
    }

    /// The image of j nearest to i, as cell lengths: the one [`MinimumImage::minimum_image`]
    /// takes, `x_j + ShearCell::translation(n)`.
    pub fn image_of(&self, x_i: &Vector, x_j: &Vector) -> Crossings {
        let inverse = self.inverse_length;
        let mut d = x_i - x_j;
        let ny = nearest_integer(d.y * inverse.y);
        if ny != 0.0 {
            d.x -= ny * self.shear_offset;
        }
        let nx = nearest_integer(d.x * inverse.x);
        let nz = nearest_integer(d.z * inverse.z);
        [nx as i32, ny as i32, nz as i32]
    }
}

/// `t.round()` (halves away from zero), without the libm call that `round` is on x86-64
/// without SSE4.1: separations of grains in the cell are within one or two cell lengths.
#[inline]
fn nearest_integer(t: f64) -> f64 {
    if t.abs() < 0.5 {
        0.0
    } else if t.abs() < 1.5 {
        1.0_f64.copysign(t)
    } else {
        t.round()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell() -> ShearCell {
        ShearCell {
            length: Vector::new(5.0, 6.0, 7.0),
            shear_offset: 1.3,
            shear_rate: 0.5,
        }
    }

    /// The shortcut for pairs nearer than half a cell gives the general path's bits: separations
    /// on both sides of every half-cell threshold, signed zeros, and far images.
    #[test]
    fn minimum_image_shortcut_gives_the_general_bits() {
        let c = cell();
        let half = c.length * 0.5;
        let near = |h: f64| {
            [
                0.0,
                -0.0,
                1e-300,
                -0.2,
                h - 1e-12,
                h,
                h + 1e-12,
                -h,
                -h - 1e-12,
            ]
        };
        let bits = |v: &Vector| v.map(f64::to_bits);
        let mut checked = 0;
        for dx in near(half.x).into_iter().chain([4.9, -7.3, 12.0]) {
            for dy in near(half.y).into_iter().chain([5.99, -8.0]) {
                for dz in near(half.z).into_iter().chain([-6.9, 15.0]) {
                    let x_j = Vector::new(1.0, 2.0, 3.0);
                    let x_i = x_j + Vector::new(dx, dy, dz);
                    let (d, shift, velocity) = c.minimum_image(&x_i, &x_j);
                    let (d0, shift0, velocity0) = c.images().nearest_image(x_i - x_j);
                    assert_eq!(
                        (bits(&d), bits(&shift), bits(&velocity)),
                        (bits(&d0), bits(&shift0), bits(&velocity0)),
                        "separation {dx} {dy} {dz}"
                    );
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 12 * 11 * 11);
    }

    /// The minimum image of j seen from i is j's image shifted by what `wrap` undoes: wrapping
    /// the image position and velocity gives j back.
    #[test]
    fn minimum_image_and_wrap_agree() {
        let c = cell();
        let points = [
            Vector::new(0.1, 0.2, 0.3),
            Vector::new(4.9, 5.8, 6.9),
            Vector::new(2.5, 3.0, 0.1),
            Vector::new(0.2, 5.9, 3.5),
        ];
        for i in &points {
            for j in &points {
                let (d, shift, velocity) = c.minimum_image(i, j);
                assert!(
                    d.y.abs() <= 3.0 + 1e-12
                        && d.x.abs() <= 2.5 + 1e-12
                        && d.z.abs() <= 3.5 + 1e-12,
                    "{d}"
                );
                let mut image = j + shift;
                let mut v = Vector::new(0.1, 0.0, 0.0) + velocity;
                c.wrap(&mut image, &mut v);
                assert!((image - j).norm() < 1e-12, "{image} vs {j}");
                assert!((v.x - 0.1).abs() < 1e-12);
                assert!(((i - (j + shift)) - d).norm() < 1e-12);
            }
        }
    }

    /// A wrap's crossings undo it: the position after, moved by their translation, is the
    /// position before, to the rounding of the subtractions (a few ulps of the largest
    /// coordinate), and the velocity likewise; inside the cell nothing moves and nothing is
    /// counted.
    #[test]
    fn a_wrap_is_undone_by_the_translation_of_its_crossings() {
        let c = cell();
        let mut far = 0;
        for x in [-11.2, -0.3, 0.0, 2.0, 4.99, 5.0, 7.7, 14.9] {
            for y in [-13.0, -0.1, 3.0, 6.0, 6.4, 19.5] {
                for z in [-7.5, 1.0, 7.0, 22.0] {
                    let before = Vector::new(x, y, z);
                    let v_before = Vector::new(0.3, -0.2, 0.1);
                    let (mut p, mut v) = (before, v_before);
                    let crossings = c.wrap(&mut p, &mut v);
                    let inside = |a: f64, l: f64| (0.0..l).contains(&a);
                    assert!(
                        inside(p.x, 5.0) && inside(p.y, 6.0) && inside(p.z, 7.0),
                        "{p}"
                    );
                    let (shift, velocity) = c.translation(crossings);
                    let back = p + shift;
                    // Every coordinate here is below 30 in magnitude: 8 ulps of 30.
                    let bound = 8.0 * f64::EPSILON * 30.0;
                    assert!(
                        (back - before).amax() <= bound,
                        "{before} -> {p} {crossings:?}"
                    );
                    // The image velocity is 3 (gammadot Ly): 4 ulps of 3.
                    let bound = 4.0 * f64::EPSILON * 3.0;
                    assert!(
                        (v.x + velocity - v_before.x).abs() <= bound,
                        "{crossings:?}"
                    );
                    assert_eq!((v.y, v.z), (v_before.y, v_before.z));
                    if crossings == NO_CROSSING {
                        assert_eq!(p, before);
                    } else {
                        far += 1;
                    }
                }
            }
        }
        assert!(far > 100, "{far} wrapped");
    }

    /// The image a pair takes by its code is the minimum image's: every code round-trips, and
    /// the table's translation of the code of `image_of` is the minimum image's shift, to the
    /// rounding of its sum (the minimum image adds the offset and the length in turn).
    #[test]
    fn image_codes_name_the_minimum_image() {
        for code in 0..IMAGE_CODES {
            assert_eq!(image_code(image_counts(code)), code);
        }
        assert_eq!(image_counts(NO_IMAGE), NO_CROSSING);
        let c = cell();
        let table = c.image_table();
        let points = [0.0, 0.1, 1.4, 2.49, 2.51, 3.6, 4.99];
        let mut shifted = 0;
        for &a in &points {
            for &b in &points {
                let x_i = Vector::new(a, b * 1.2, a * 1.4);
                let x_j = Vector::new(b, (5.0 - a) * 1.2, b * 1.4);
                let (d, shift, velocity) = c.minimum_image(&x_i, &x_j);
                let code = image_code(c.images().image_of(&x_i, &x_j));
                assert!(code < IMAGE_CODES);
                let k = usize::from(code);
                // The translations are below 10 in magnitude (two cell lengths): 4 ulps of 10
                // for the sums in another order, 8 for a separation formed from them.
                let ulp = f64::EPSILON * 10.0;
                assert!((table.shift[k] - shift).amax() <= 4.0 * ulp, "{a} {b}");
                assert_eq!(table.velocity[k] + 0.0, velocity.x + 0.0);
                assert!(((x_i - (x_j + table.shift[k])) - d).amax() <= 8.0 * ulp);
                shifted += usize::from(code != NO_IMAGE);
            }
        }
        assert!(shifted > 10, "{shifted} pairs across a face");
        // The pair without an image leaves the coordinates' bits as they are.
        let x = Vector::new(-0.0, 0.0, 1.0);
        let same = x + table.shift[usize::from(NO_IMAGE)];
        assert_eq!(same.map(f64::to_bits), x.map(f64::to_bits));
    }

    /// The image velocity jump equals the difference of streaming velocities a cell height apart.
    #[test]
    fn image_velocity_matches_the_streaming_profile() {
        let c = cell();
        let jump = c.streaming_velocity(6.0).x - c.streaming_velocity(0.0).x;
        assert!((jump - c.image_velocity()).abs() < 1e-15);
    }
}

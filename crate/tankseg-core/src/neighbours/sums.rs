//! Distance: the sums a point's k nearest give its statistics — distances, centroid and
//! covariance — over candidate columns, masked by the k-th squared distance, four candidates at a
//! time (glam's `Vec4` is a SIMD register where the target has one).

use glam::{Vec3, Vec4};

/// A cell's candidates as columns: coordinates (relative to the cell's centre) and, for the
/// current point, each one's squared distance (the distances themselves are taken only in the
/// sums, where the square roots overlap the products).
#[derive(Clone, Copy)]
pub struct Columns<'a> {
    pub x: &'a [f32],
    pub y: &'a [f32],
    pub z: &'a [f32],
    pub d2: &'a [f32],
}

/// Sums over the taken neighbours: distances, coordinates and their products
/// [xx, xy, xz, yy, yz, zz].
#[derive(Default)]
pub struct Sums {
    d: Vec4,
    c: [Vec4; 3],
    sq: [Vec4; 6],
}

impl Sums {
    /// Sums over every candidate within squared distance `t` (inlined into the search, which is
    /// compiled for two instruction sets).
    #[inline(always)]
    pub fn within(cols: Columns, t: f32) -> Sums {
        let mut acc = Sums::default();
        let n = cols.x.len();
        let whole = n - n % 4;
        let t4 = Vec4::splat(t);
        fn fours(v: &[f32], whole: usize) -> impl Iterator<Item = Vec4> + '_ {
            v[..whole].chunks_exact(4).map(Vec4::from_slice)
        }
        let columns = fours(cols.d2, whole).zip(
            fours(cols.x, whole)
                .zip(fours(cols.y, whole))
                .zip(fours(cols.z, whole)),
        );
        for (d2, ((x, y), z)) in columns {
            let inside = d2.cmple(t4);
            let taken = |v: Vec4| Vec4::select(inside, v, Vec4::ZERO);
            let dist = Vec4::from_array(d2.to_array().map(f32::sqrt));
            acc.add(taken(dist), [taken(x), taken(y), taken(z)], [x, y, z]);
        }
        for j in whole..n {
            if cols.d2[j] <= t {
                acc.add_one(cols, j);
            }
        }
        acc
    }

    /// Adds four candidates: distances and coordinates `taken` (zero for those not taken), times
    /// the coordinates `q` for the products.
    #[inline]
    fn add(&mut self, dist: Vec4, taken: [Vec4; 3], q: [Vec4; 3]) {
        let [wx, wy, wz] = taken;
        let [x, y, z] = q;
        self.d += dist;
        self.c[0] += wx;
        self.c[1] += wy;
        self.c[2] += wz;
        self.sq[0] += wx * x;
        self.sq[1] += wx * y;
        self.sq[2] += wx * z;
        self.sq[3] += wy * y;
        self.sq[4] += wy * z;
        self.sq[5] += wz * z;
    }

    /// Adds candidate `j`.
    pub fn add_one(&mut self, cols: Columns, j: usize) {
        let one = |v: f32| Vec4::new(v, 0.0, 0.0, 0.0);
        let q = [one(cols.x[j]), one(cols.y[j]), one(cols.z[j])];
        self.add(one(cols.d2[j].sqrt()), q, q);
    }

    /// (sum of distances, sum of coordinates, sums of products).
    pub fn total(&self) -> (f32, Vec3, [f32; 6]) {
        (
            self.d.element_sum(),
            Vec3::new(
                self.c[0].element_sum(),
                self.c[1].element_sum(),
                self.c[2].element_sum(),
            ),
            self.sq.map(Vec4::element_sum),
        )
    }
}

//! What real flights, exporters and users do to a scan, applied after it is generated: the input
//! space the property tests and the pipeline's fuzz target draw from. A generated tank is one
//! point of that space; a scan rotated, levelled badly, exported in feet, cropped, thinned, with
//! strays kilometres away, NaN points or a stuck return is another, and the pipeline must answer
//! every one with a result or a clear error, never a panic, a hang or a wrong answer without a
//! doubt attached.
//!
//! Also [`random_layout`] (tanks of other sizes and spacings than the paper's) and
//! [`degenerate`] (clouds that are not tanks at all: lines, planes, blobs, rooms).

use crate::layout::{StringerWalls, TankLayout};
use crate::scan::{random_direction, uniform, ScanParams};
use glam::{DVec3, Mat3, Vec3};
use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg64Mcg;
use tankseg_core::tank::Side;

/// Changes to a scan, applied in the order of the fields.
#[derive(Clone, Debug, PartialEq)]
pub struct Perturbation {
    /// Rotation about the vertical, degrees (any value: the odometry's world frame).
    pub yaw_deg: f32,
    /// Rotation about the input's x and then y axis, degrees: a scan that was not levelled.
    pub tilt_deg: [f32; 2],
    /// Every coordinate multiplied by this (3.2808: the scan exported in feet; 1000: millimetres).
    pub scale: f32,
    /// Keep only the points whose position along the tank's length, as a share of the scan's
    /// extent, lies in this range (a flight that saw part of the tank).
    pub keep_along: [f32; 2],
    /// Keep every n-th point (a thinned export); 1 keeps all.
    pub thin: usize,
    /// Stray returns added far from the tank: (how many, distance from the tank's middle in m).
    pub strays: Vec<(usize, f32)>,
    /// Share of the points whose coordinates become NaN (an exporter's invalid returns).
    pub nan_share: f32,
    /// Copies of one point appended (a stuck return).
    pub copies: usize,
    /// The order of the points is shuffled (a merged or re-tiled export).
    pub shuffle: bool,
}

impl Default for Perturbation {
    fn default() -> Perturbation {
        Perturbation {
            yaw_deg: 0.0,
            tilt_deg: [0.0; 2],
            scale: 1.0,
            keep_along: [0.0, 1.0],
            thin: 1,
            strays: Vec::new(),
            nan_share: 0.0,
            copies: 0,
            shuffle: false,
        }
    }
}

impl Perturbation {
    /// Whether the tank's geometry survives it: the same members at the same spacings must be
    /// found (a yaw, strays, NaN points, copies, thinning or a new order change nothing a tank
    /// is made of). Tilts, other units and crops change what the method assumes.
    pub fn keeps_the_tank(&self) -> bool {
        self.tilt_deg == [0.0; 2]
            && self.scale == 1.0
            && self.keep_along == [0.0, 1.0]
            && self.thin <= 4
    }

    /// The perturbed scan of `points` (a generated scan's input coordinates); `seed` draws the
    /// strays, the NaN points and the order. Points stay f32 relative to the same origin.
    pub fn apply(&self, points: &[Vec3], seed: u64) -> Vec<Vec3> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0x7e57_ab1e);
        let centre =
            points.iter().fold(DVec3::ZERO, |s, p| s + p.as_dvec3()) / points.len().max(1) as f64;
        let centre = centre.as_vec3();
        let rotation = Mat3::from_rotation_y(self.tilt_deg[1].to_radians())
            * Mat3::from_rotation_x(self.tilt_deg[0].to_radians())
            * Mat3::from_rotation_z(self.yaw_deg.to_radians());
        let moved: Vec<Vec3> = points
            .iter()
            .map(|&p| (rotation * (p - centre) + centre) * self.scale)
            .collect();
        // The crop runs along the scan's longest horizontal extent.
        let (lo, hi) = moved.iter().fold(
            (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        let axis = if hi.x - lo.x >= hi.y - lo.y { 0 } else { 1 };
        let span = (hi[axis] - lo[axis]).max(f32::MIN_POSITIVE);
        let kept = |p: &Vec3| {
            let s = (p[axis] - lo[axis]) / span;
            s >= self.keep_along[0] && s <= self.keep_along[1]
        };
        let mut out: Vec<Vec3> = moved
            .into_iter()
            .filter(kept)
            .step_by(self.thin.max(1))
            .collect();
        let middle = centre * self.scale;
        for &(count, distance_m) in &self.strays {
            for _ in 0..count {
                out.push(middle + random_direction(&mut rng) * distance_m * self.scale);
            }
        }
        for p in out.iter_mut() {
            if uniform(&mut rng) < self.nan_share {
                *p = Vec3::new(f32::NAN, p.y, p.z);
            }
        }
        if let Some(&p) = out.iter().find(|p| p.is_finite()) {
            out.extend(std::iter::repeat_n(p, self.copies));
        }
        if self.shuffle {
            for i in (1..out.len()).rev() {
                let j = (rng.next_u64() % (i as u64 + 1)) as usize;
                out.swap(i, j);
            }
        }
        out
    }
}

/// A tank drawn at random within what mid-section cargo tanks are: 3–7 webframes 3.2–5.6 m
/// apart, 2–5 stringer decks, other widths, heights, hoppers, ring depths and stiffeners.
pub fn random_layout(seed: u64) -> TankLayout {
    let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0x1a70_u64);
    let mut between = |lo: f32, hi: f32| lo + (hi - lo) * uniform(&mut rng);
    let width_m = between(14.0, 24.0);
    let height_m = between(16.0, 26.0);
    let hopper_height_m = between(2.5, 4.5);
    let hopper_width_m = between(2.5, 4.5);
    let webframes = 3 + (between(0.0, 4.999) as usize);
    let webframe_spacing_m = between(3.2, 5.6);
    // Decks from the top down, 2.6–6 m apart (as drawings space them), above the hopper: at
    // least two, as the top is 6.8 m or more above the lowest allowed.
    let top = height_m - between(1.8, 3.5);
    let lowest = hopper_height_m + 1.2;
    let mut stringer_heights_m = vec![top];
    loop {
        let z = stringer_heights_m.last().expect("one deck") - between(2.6, 6.0);
        if z <= lowest || stringer_heights_m.len() == 5 {
            break;
        }
        stringer_heights_m.push(z);
    }
    TankLayout {
        width_m,
        height_m,
        hopper_height_m,
        hopper_width_m,
        webframes,
        webframe_spacing_m,
        end_bay_m: between(2.2, 3.6),
        ring_depth_m: between(1.2, 2.4),
        face_plate_width_m: between(0.15, 0.4),
        stringer_heights_m,
        stringer_width_m: between(1.5, 3.0),
        stringer_walls: StringerWalls::Sides,
        stiffener_spacing_m: between(0.6, 0.95),
        stiffener_depth_m: between(0.2, 0.45),
        ..Default::default()
    }
}

/// Clouds that are not tanks, of `n` points: what a user may drop on the tool by mistake, or
/// what a broken export leaves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Degenerate {
    /// All points at one spot.
    OnePoint,
    /// On a straight line.
    Line,
    /// On one plane.
    Plane,
    /// A solid blob.
    Blob,
    /// A box's six walls and nothing inside (a room, a container).
    Room,
    /// Two far-apart clusters.
    TwoClusters,
    /// Uniform in a flat slab 200 m wide (terrain).
    Terrain,
}

impl Degenerate {
    pub const ALL: [Degenerate; 7] = [
        Degenerate::OnePoint,
        Degenerate::Line,
        Degenerate::Plane,
        Degenerate::Blob,
        Degenerate::Room,
        Degenerate::TwoClusters,
        Degenerate::Terrain,
    ];
}

pub fn degenerate(shape: Degenerate, n: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0xde9e);
    let mut u = move || uniform(&mut rng);
    (0..n)
        .map(|i| match shape {
            Degenerate::OnePoint => Vec3::new(1.0, 2.0, 3.0),
            Degenerate::Line => Vec3::new(1.0, 0.5, 0.25) * (u() * 30.0),
            Degenerate::Plane => Vec3::new(u() * 30.0, u() * 20.0, 0.01 * u()),
            Degenerate::Blob => Vec3::new(u(), u(), u()) * 5.0,
            Degenerate::Room => {
                let size = Vec3::new(12.0, 8.0, 3.0);
                let mut p = Vec3::new(u(), u(), u()) * size;
                let wall = i % 6;
                let axis = wall / 2;
                p[axis] = if wall % 2 == 0 { 0.0 } else { size[axis] };
                p + Vec3::splat(0.01) * (u() - 0.5)
            }
            Degenerate::TwoClusters => {
                let far = if i % 2 == 0 { 0.0 } else { 400.0 };
                Vec3::new(u() + far, u(), u()) * 2.0
            }
            Degenerate::Terrain => Vec3::new(u() * 200.0, u() * 200.0, u() * 3.0),
        })
        .collect()
}

/// One case of the pipeline's fuzz target, decoded from arbitrary bytes: either a small
/// generated tank with a perturbation, or a cloud of raw coordinates (up to 20 000 points, each
/// twelve bytes as three little-endian f32).
pub enum FuzzCase {
    Tank(Box<TankCase>),
    Raw(Vec<Vec3>),
}

/// A generated tank and what is done to it.
pub struct TankCase {
    pub layout: TankLayout,
    pub params: ScanParams,
    pub side: Side,
    pub perturbation: Perturbation,
}

impl FuzzCase {
    pub fn from_bytes(data: &[u8]) -> FuzzCase {
        let (&mode, rest) = data.split_first().unwrap_or((&0, &[]));
        if mode & 1 == 1 {
            let points = rest
                .chunks_exact(12)
                .take(20_000)
                .map(|c| {
                    let f = |k: usize| f32::from_le_bytes(c[k..k + 4].try_into().expect("4 bytes"));
                    Vec3::new(f(0), f(4), f(8))
                })
                .collect();
            return FuzzCase::Raw(points);
        }
        let mut bytes = Bytes(rest);
        let side = if mode & 2 == 0 {
            Side::Port
        } else {
            Side::Starboard
        };
        let layout = random_layout(bytes.u64());
        let params = ScanParams {
            points: 20_000 + bytes.below(40_000),
            seed: bytes.u64(),
            range_noise_m: bytes.share() * 0.05,
            outlier_fraction: bytes.share() * 0.1,
            random_pose: true,
            ..Default::default()
        };
        let strays = (0..bytes.below(3))
            .map(|_| (1 + bytes.below(500), 10f32.powf(1.0 + 11.0 * bytes.share())))
            .collect();
        let pick = |b: &mut Bytes, values: &[f32]| values[b.below(values.len())];
        let perturbation = Perturbation {
            yaw_deg: bytes.share() * 360.0,
            tilt_deg: [
                pick(&mut bytes, &[0.0, 0.0, 1.0, 3.0, 12.0, 90.0]),
                pick(&mut bytes, &[0.0, 0.0, -2.0, 20.0]),
            ],
            scale: pick(&mut bytes, &[1.0, 1.0, 1.0, 3.2808, 39.37, 1000.0, 0.001]),
            keep_along: if bytes.below(4) == 0 {
                [bytes.share() * 0.5, 0.5 + bytes.share() * 0.5]
            } else {
                [0.0, 1.0]
            },
            thin: 1 + bytes.below(3),
            strays,
            nan_share: if bytes.below(4) == 0 {
                bytes.share() * 0.3
            } else {
                0.0
            },
            copies: if bytes.below(4) == 0 {
                bytes.below(20_000)
            } else {
                0
            },
            shuffle: bytes.below(2) == 0,
        };
        FuzzCase::Tank(Box::new(TankCase {
            layout,
            params,
            side,
            perturbation,
        }))
    }

    /// The cloud to segment (f32, relative to the origin) and the tank side to segment it for.
    pub fn cloud(&self) -> Result<(Vec<Vec3>, Side), String> {
        match self {
            FuzzCase::Raw(points) => Ok((points.clone(), Side::Port)),
            FuzzCase::Tank(t) => {
                let scan = crate::generate(&t.layout, &t.params, t.side)?;
                Ok((t.perturbation.apply(&scan.points, t.params.seed), t.side))
            }
        }
    }
}

/// Reads numbers off the fuzzer's bytes; zeros once they run out.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u64(&mut self) -> u64 {
        let mut b = [0u8; 8];
        let n = self.0.len().min(8);
        b[..n].copy_from_slice(&self.0[..n]);
        self.0 = &self.0[n..];
        u64::from_le_bytes(b)
    }
    fn byte(&mut self) -> u8 {
        let (&b, rest) = self.0.split_first().unwrap_or((&0, &[]));
        self.0 = rest;
        b
    }
    /// In [0, 1].
    fn share(&mut self) -> f32 {
        self.byte() as f32 / 255.0
    }
    /// In 0..n.
    fn below(&mut self, n: usize) -> usize {
        let v = u16::from_le_bytes([self.byte(), self.byte()]) as usize;
        v % n.max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_layouts_are_valid_tanks() {
        for seed in 0..200 {
            let l = random_layout(seed);
            l.validate().unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            assert!(l.stringer_levels().len() >= 2, "seed {seed}");
        }
    }

    #[test]
    fn a_perturbation_does_what_it_says() {
        let pts: Vec<Vec3> = (0..1000)
            .map(|i| Vec3::new(i as f32 * 0.01, 0.0, 1.0))
            .collect();
        let p = Perturbation {
            scale: 2.0,
            strays: vec![(5, 1000.0)],
            copies: 7,
            thin: 2,
            ..Default::default()
        };
        let out = p.apply(&pts, 1);
        assert_eq!(out.len(), 500 + 5 + 7);
        assert!((out[1].x - out[0].x - 0.04).abs() < 1e-5);
        let far = out
            .iter()
            .filter(|q| (q.length() - 2000.0).abs() < 30.0)
            .count();
        assert_eq!(far, 5);
        assert!(!p.keeps_the_tank());
    }
}

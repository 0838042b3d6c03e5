//! What a scan is made with: its points and seed, noise, drift, coverage, dents and unscanned
//! patches, the demo tank's, and their parsing from the command line.

use crate::layout::Plate;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use tankseg_core::tank::Side;
use tankseg_core::Class;

/// How close to a plate of its class a dent's or unscanned patch's centre must lie, m.
pub(super) const PLACED_WITHIN_M: f32 = 0.5;

/// Slow odometry drift: grows linearly over the flight to these values; and a jump half-way
/// through (a failed loop closure), which leaves every plate seen in both halves as two layers.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Drift {
    pub translation_m: f32,
    pub yaw_deg: f32,
    /// Along the same direction as the translation.
    pub step_m: f32,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default)]
pub struct ScanParams {
    pub points: usize,
    pub seed: u64,
    /// σ of the Gaussian range noise, m.
    pub range_noise_m: f32,
    /// Share of points that are outliers (mid-air returns, multipath).
    pub outlier_fraction: f32,
    /// Amplitude of the plates' waviness, m: each plate its own two ripples (wavelengths,
    /// directions and phases of its own), the same in every flight of the tank.
    pub waviness_m: f32,
    /// Plate thickness, m: each face seen is half of it off the plate's mid-plane, towards the
    /// drone. Interior members seen from both sides show two faces; the hull shows its inner face
    /// (the truth's hull planes are those faces).
    pub plate_thickness_m: f32,
    /// A systematic range error, m (a scanner's calibration or its reading of dark, wet steel):
    /// every return lies this much farther along its ray, whatever its angle to the plate.
    pub range_bias_m: f32,
    pub drift: Drift,
    /// Share of the top stringer deck's hits kept (1 = normal coverage).
    pub top_stringer_coverage: f32,
    /// Random yaw and horizontal offset applied to the whole scan (the odometry's world frame).
    pub random_pose: bool,
    /// Regions of plates the drone did not see.
    pub unscanned: Vec<Unscanned>,
    /// Local deformations of plates (dents, bulges).
    pub dents: Vec<Dent>,
}

/// A dent (or bulge) in one structure's plate: within `radius_m` of `centre_m` (tank frame, on the
/// plate) its points are moved along the plate's normal by up to `depth_m`, in the profile its
/// [`DentShape`] gives, on top of waviness and noise. `depth_m` is signed as report.json's
/// `depth_m`: + towards the tank's interior (for a webframe towards the bow, for a stringer deck
/// up).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Dent {
    /// The structure's class key, as in report.json (`bottom`, `inner_side`, `webframe`, …).
    pub class: String,
    pub centre_m: [f32; 3],
    pub radius_m: f32,
    pub depth_m: f32,
    #[serde(default)]
    pub shape: DentShape,
}

/// How a dent's depth falls from its deepest point to its rim. Real damage is seldom the smooth
/// bell a detector might assume: contact damage leaves flat floors, creases and lopsided dents.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DentShape {
    /// `depth_m · (1 + cos(π r / radius_m)) / 2`: deepest at the centre, 0 at the rim.
    #[default]
    Bell,
    /// Flat-bottomed: the full depth within half the radius, then a bell's fall to the rim.
    Flat,
    /// Lopsided: steep towards the plate's −u axis (half the radius), gentle towards +u (the whole
    /// radius), 0.7 of the radius wide along v; deepest at the centre.
    Skewed,
    /// A crease: a fold along the plate's v axis, 2 radii long, V-shaped across (a third of the
    /// radius to either side), deepest along its middle.
    Crease,
}

impl DentShape {
    pub const ALL: [DentShape; 4] = [
        DentShape::Bell,
        DentShape::Flat,
        DentShape::Skewed,
        DentShape::Crease,
    ];

    pub fn key(self) -> &'static str {
        match self {
            DentShape::Bell => "bell",
            DentShape::Flat => "flat",
            DentShape::Skewed => "skewed",
            DentShape::Crease => "crease",
        }
    }
}

/// `(1 + cos(π t)) / 2` for `t` in [0, 1], 0 beyond: 1 at 0, falling smoothly to 0 at 1.
fn bell(t: f32) -> f32 {
    if t >= 1.0 {
        0.0
    } else {
        0.5 * (1.0 + (std::f32::consts::PI * t).cos())
    }
}

impl Dent {
    /// How far the dent moves a point of `plate` at `hit` (tank frame) along the plate's normal.
    pub(super) fn displacement(&self, hit: Vec3, plate: &Plate) -> f32 {
        let q = hit - Vec3::from(self.centre_m);
        let (r, a, b) = (q.length(), q.dot(plate.u), q.dot(plate.v));
        // The in-plane profiles reach only the plates the dent was placed on, not every parallel
        // plate of its class (the other webframes).
        if q.dot(plate.normal).abs() >= PLACED_WITHIN_M {
            return 0.0;
        }
        let radius = self.radius_m;
        let profile = match self.shape {
            DentShape::Bell => bell(r / radius),
            DentShape::Flat => bell(((r - 0.5 * radius) / (0.5 * radius)).max(0.0)),
            DentShape::Skewed => {
                let along = if a >= 0.0 { radius } else { 0.5 * radius };
                bell(((a / along).powi(2) + (b / (0.7 * radius)).powi(2)).sqrt())
            }
            DentShape::Crease => {
                let across = radius / 3.0;
                (1.0 - a.abs() / across).max(0.0) * bell(b.abs() / radius)
            }
        };
        self.depth_m * profile
    }
}

impl Dent {
    /// The demo tank's damage (the default layout): a 60 mm dent in the inner side, a 50 mm bulge
    /// in the middle webframe and a 50 mm dent in the bottom, clear of the stringer decks and
    /// webframes, mirrored to the tank's `side` (the inner side is on the other side of a port
    /// tank). Broad enough to be found in the demo's sparse 1 M points.
    pub fn demo(side: Side) -> Vec<Dent> {
        let inward = -side.outer_sign();
        let dent = |class: &str, [x, y, z]: [f32; 3], radius_m, depth_m| Dent {
            class: class.into(),
            centre_m: [x, inward * y, z],
            radius_m,
            depth_m,
            shape: DentShape::Bell,
        };
        vec![
            dent("inner_side", [2.0, 9.0, 7.0], 0.8, -0.06),
            dent("webframe", [0.0, 8.0, 11.0], 0.6, 0.05),
            dent("bottom", [-3.0, 2.0, 0.0], 1.0, -0.05),
        ]
    }
}

/// The built-in demo tank, defined once for the page, `tankseg demo` and `tankseg generate
/// --demo-dents`: the default layout (the paper's tank) with [`Dent::demo`]'s three dents, scanned
/// with [`DEMO_POINTS`] points from seed [`DEMO_SEED`] unless asked otherwise.
pub fn demo_params(side: Side, points: usize, seed: u64) -> ScanParams {
    ScanParams {
        points,
        seed,
        dents: Dent::demo(side),
        ..Default::default()
    }
}

/// The page's demo tank's points: sparse, as a quick flight's, and quick to segment.
pub const DEMO_POINTS: usize = 1_000_000;
pub const DEMO_SEED: u64 = 1;

/// The label code of a class key (`bottom`, `webframe`, …), or what is wrong with it.
pub(super) fn class_code(key: &str, what: &str) -> Result<u8, String> {
    Class::from_key(key)
        .map(Class::code)
        .ok_or_else(|| format!("{what}: unknown class '{key}'"))
}

/// The numbers of `CLASS:a,b,…` after a known class key, or why not.
fn class_and_numbers(s: &str, what: &str, usage: &str) -> Result<(String, Vec<f32>), String> {
    let usage = || format!("{what} '{s}': use {usage} (tank frame, m)");
    let (class, nums) = s.split_once(':').ok_or_else(usage)?;
    class_code(class, what)?;
    let v = nums
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(usage)
        })
        .collect::<Result<_, _>>()?;
    Ok((class.to_string(), v))
}

impl std::str::FromStr for Dent {
    type Err = String;
    /// `CLASS:X,Y,Z,R,DEPTH[,SHAPE]`, e.g. `inner_side:2.0,-9.0,12.0,0.8,-0.06` or
    /// `deck:5,-3,22,1.2,0.08,crease` (shapes: bell, the default, flat, skewed, crease).
    fn from_str(s: &str) -> Result<Self, String> {
        const USAGE: &str = "CLASS:X,Y,Z,RADIUS,DEPTH[,bell|flat|skewed|crease]";
        let (numbers, shape) = match s.rsplit_once(',') {
            Some((head, last)) if last.trim().parse::<f32>().is_err() => {
                let shape = DentShape::ALL
                    .into_iter()
                    .find(|k| k.key() == last.trim())
                    .ok_or_else(|| {
                        format!("dent '{s}': unknown shape '{}'; use {USAGE}", last.trim())
                    })?;
                (head, shape)
            }
            _ => (s, DentShape::Bell),
        };
        let (class, v) = class_and_numbers(numbers, "dent", USAGE)?;
        match v[..] {
            [x, y, z, r, depth] if r > 0.0 && depth.abs() < r => Ok(Dent {
                class,
                centre_m: [x, y, z],
                radius_m: r,
                depth_m: depth,
                shape,
            }),
            _ => Err(format!(
                "dent '{s}': use {USAGE} (tank frame, m), radius positive and larger than the depth"
            )),
        }
    }
}

/// A patch of one structure left out of the scan: its points within `radius_m` of `centre_m` (tank
/// frame) are never returned, as behind an obstruction the drone did not fly around.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Unscanned {
    /// The structure's class key, as in report.json (`bottom`, `inner_side`, `webframe`, …).
    pub class: String,
    pub centre_m: [f32; 3],
    pub radius_m: f32,
}

impl std::str::FromStr for Unscanned {
    type Err = String;
    /// `CLASS:X,Y,Z,R`, e.g. `inner_side:2.0,-9.0,12.0,1.3`.
    fn from_str(s: &str) -> Result<Self, String> {
        const USAGE: &str = "CLASS:X,Y,Z,R";
        let (class, v) = class_and_numbers(s, "unscanned patch", USAGE)?;
        match v[..] {
            [x, y, z, r] if r > 0.0 => Ok(Unscanned {
                class,
                centre_m: [x, y, z],
                radius_m: r,
            }),
            _ => Err(format!(
                "unscanned patch '{s}': use {USAGE} (tank frame, m)"
            )),
        }
    }
}

impl Default for ScanParams {
    fn default() -> Self {
        ScanParams {
            points: 1_000_000,
            seed: 1,
            range_noise_m: 0.02,
            outlier_fraction: 0.02,
            waviness_m: 0.0,
            plate_thickness_m: 0.0,
            range_bias_m: 0.0,
            drift: Drift::default(),
            top_stringer_coverage: 1.0,
            random_pose: true,
            unscanned: Vec::new(),
            dents: Vec::new(),
        }
    }
}

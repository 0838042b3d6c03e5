//! Stage 2 — Tank coordinate frame (paper, Sec. II-B): the normals of a horizontal slice give the
//! horizontal axes (the paper's PCA, made robust to balanced walls: see [`wall_axis`]), the larger spatial extent is longitudinal, the hopper on its known
//! side settles the 180° ambiguity, and a RANSAC fit of the outer side shell refines the transverse axis.

use crate::config::Config;
use crate::error::{Result, TanksegError};
use crate::geometry::quantile;
use crate::ransac::{fit_plane, NormalConstraint, Scoring};
use crate::stages::hopper;
use crate::tank::{Side, TankCloud, TankFrame};
use glam::{DVec3, Vec3};
use rayon::prelude::*;

/// Plausible tank extents (m): smaller is a room or a box, larger is not a tank (or not in metres).
const TANK_EXTENT_M: std::ops::RangeInclusive<f32> = 3.0..=150.0;
/// On a horizontal slice through a tank, many normals are those of the vertical walls (measured on
/// synthetic tanks: 48–80 %, less where a stringer deck crosses the slice; a floor or a single
/// wall gives next to none).
const MIN_WALL_NORMAL_FRACTION: f32 = 0.25;

pub struct FrameResult {
    pub frame: TankFrame,
    pub warnings: Vec<String>,
}

/// The frame is estimated from at most this many points (an even subsample): the axes come from
/// statistics and plane fits that millions of points already fix far beyond the scan's accuracy.
const FRAME_POINTS: usize = 2_000_000;

pub fn run(points: &[Vec3], normals: &[Vec3], side: Side, cfg: &Config) -> Result<FrameResult> {
    let stride = points.len().div_ceil(FRAME_POINTS).max(1);
    if stride > 1 {
        let sub = |v: &[Vec3]| v.iter().step_by(stride).copied().collect::<Vec<_>>();
        return estimate(&sub(points), &sub(normals), side, cfg);
    }
    estimate(points, normals, side, cfg)
}

fn estimate(points: &[Vec3], normals: &[Vec3], side: Side, cfg: &Config) -> Result<FrameResult> {
    let mut warnings = Vec::new();
    let n = points.len();
    let centroid = (points.par_iter().map(|p| p.as_dvec3()).sum::<DVec3>() / n as f64).as_vec3();

    // 1) PCA of the normals on the slice around the centroid height.
    let h = cfg.frame.slice_half_height_m;
    let slice: Vec<usize> = (0..n)
        .filter(|&i| (points[i].z - centroid.z).abs() <= h)
        .collect();
    if slice.len() < 100 {
        return Err(TanksegError::NotATank {
            reason: format!(
                "only {} points lie within ±{h} m of the cloud's mid height",
                slice.len()
            ),
        });
    }
    let walls =
        slice.iter().filter(|&&i| normals[i].z.abs() < 0.5).count() as f32 / slice.len() as f32;
    if walls < MIN_WALL_NORMAL_FRACTION {
        return Err(TanksegError::NotATank {
            reason: format!(
                "no dominant vertical walls: only {:.0} % of the normals at mid height are horizontal \
                 (the cloud must be gravity-aligned, +z up, and scanned inside a tank)",
                walls * 100.0
            ),
        });
    }
    let a = wall_axis(slice.iter().map(|&i| normals[i]));
    let b = Vec3::Z.cross(a);

    // The longitudinal axis is the one along which the cloud extends further.
    let extent = |axis: Vec3| {
        let mut v: Vec<f32> = points
            .iter()
            .step_by((n / 200_000).max(1))
            .map(|p| p.dot(axis))
            .collect();
        quantile(&mut v.clone(), 0.995) - quantile(&mut v, 0.005)
    };
    let (ea, eb) = (extent(a), extent(b));
    let mut zs: Vec<f32> = points
        .iter()
        .step_by((n / 200_000).max(1))
        .map(|p| p.z)
        .collect();
    let ez = quantile(&mut zs.clone(), 0.995) - quantile(&mut zs, 0.005);
    for (name, e) in [
        ("length", ea.max(eb)),
        ("width", ea.min(eb)),
        ("height", ez),
    ] {
        if !TANK_EXTENT_M.contains(&e) {
            return Err(TanksegError::NotATank {
                reason: format!(
                    "its {name} is {e:.1} m; cargo tanks measure {}–{} m",
                    TANK_EXTENT_M.start(),
                    TANK_EXTENT_M.end()
                ),
            });
        }
    }
    // 2) Disambiguation by the hopper: fit it on both sides and turn the frame if it is on the wrong
    // one. The hopper also settles which axis is longitudinal when the extents mislead (a tank
    // about as wide as it is long): it runs along the tank, so its normal has no x component, and
    // with the axes swapped its candidates vanish.
    let hopper_in = |x_axis: Vec3| {
        let frame = TankFrame::from_x_axis(centroid, x_axis);
        let prelim = TankCloud::new(&frame, points, normals);
        // The side whose half holds the larger hopper fit is where the hopper is.
        let found = [Side::Port, Side::Starboard]
            .into_iter()
            .filter_map(|on| {
                hopper::fit(&prelim, on, cfg).map(|f| (f.inliers.len(), on.outer_sign()))
            })
            .max_by_key(|f| f.0);
        (frame, found)
    };
    let (long, short) = if ea >= eb { (a, b) } else { (b, a) };
    let (by_extent, hopper_long) = hopper_in(long);
    let (by_hopper, hopper_short) = hopper_in(short);
    let (mut frame, hopper) = match (hopper_long, hopper_short) {
        (l, Some(s)) if l.is_none_or(|l| s.0 > 2 * l.0) => {
            warnings.push(format!(
                "the tank is longer across ({:.1} m) than along ({:.1} m) by its extents; the hopper's \
                 direction was used to tell the longitudinal axis",
                ea.max(eb),
                ea.min(eb)
            ));
            (by_hopper, Some(s))
        }
        _ => (by_extent, hopper_long),
    };
    match hopper {
        Some((_, found_on)) => {
            if found_on != side.outer_sign() {
                frame = frame.turned();
            }
        }
        None => warnings.push(format!(
            "the hopper plate was not found while orienting the tank frame, so the {} tank's fore and aft \
             (and its two sides) may be swapped",
            side.name()
        )),
    }

    // 3) Refinement from the outer side shell.
    let tank = TankCloud::new(&frame, points, normals);
    let s = side.outer_sign();
    let mut ys: Vec<f32> = tank
        .points
        .iter()
        .step_by((n / 200_000).max(1))
        .map(|p| p.y * s)
        .collect();
    let extremity = quantile(&mut ys, cfg.hull.extremity_quantile);
    let cos = cfg.frame.shell_normal_angle_deg.to_radians().cos();
    let inward = Vec3::new(0.0, -s, 0.0);
    let shell = tank
        .select(|p, nrm| p.y * s >= extremity - cfg.frame.shell_band_m && nrm.dot(inward) > cos);
    let con = [NormalConstraint::within(
        Vec3::Y,
        cfg.frame.shell_normal_angle_deg,
    )];
    match fit_plane(
        &tank.points,
        &shell,
        &cfg.ransac,
        &con,
        Scoring::Inliers,
        cfg.seed ^ 0x5e11,
    ) {
        Some(fit) => {
            // The shell's inward normal in the tank frame; y (toward port) is −s times it.
            let ny = horizontal(fit.plane.oriented_towards(inward).normal.as_dvec3()) * -s;
            let y_axis = frame.x_axis * ny.x + frame.y_axis * ny.y;
            let x_axis = y_axis.cross(Vec3::Z).normalize();
            frame = TankFrame::from_x_axis(centroid, x_axis);
        }
        None => warnings
            .push("the outer side shell was not found: the tank frame is the PCA estimate".into()),
    }
    Ok(FrameResult { frame, warnings })
}

/// One horizontal axis of the walls, from the normals of a horizontal slice. The paper takes the
/// leading eigenvector of the normals' covariance; that is arbitrary when the two wall directions
/// hold about as many normals (a tank about as long as it is wide, or one seen mostly end-on), so
/// here the wall directions are averaged modulo 90°: each horizontal normal at angle θ votes
/// (cos 4θ, sin 4θ), weighted by its horizontal length squared. Both wall directions agree on that
/// vote, whatever their shares.
fn wall_axis(normals: impl Iterator<Item = Vec3>) -> Vec3 {
    let mut vote = glam::DVec2::ZERO;
    for n in normals {
        let h = glam::DVec2::new(n.x as f64, n.y as f64);
        let w = h.length_squared();
        if w > 1e-6 {
            let theta = h.y.atan2(h.x);
            vote += w * glam::DVec2::new((4.0 * theta).cos(), (4.0 * theta).sin());
        }
    }
    let phi = vote.y.atan2(vote.x) / 4.0;
    Vec3::new(phi.cos() as f32, phi.sin() as f32, 0.0)
}

fn horizontal(v: impl Into<DVec3>) -> Vec3 {
    let v: DVec3 = v.into();
    Vec3::new(v.x as f32, v.y as f32, 0.0).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::BoxTank;

    fn rotate(v: Vec3, yaw: f32) -> Vec3 {
        let (s, c) = yaw.sin_cos();
        Vec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
    }

    #[test]
    fn recovers_axes_and_orientation_on_both_sides() {
        for side in [Side::Starboard, Side::Port] {
            for yaw in [0.3f32, 2.0, 4.0] {
                let t = BoxTank {
                    side,
                    ..Default::default()
                }
                .cloud();
                let offset = Vec3::new(50.0, -20.0, 3.0);
                let pts: Vec<Vec3> = t.points.iter().map(|p| rotate(*p, yaw) + offset).collect();
                let nrm: Vec<Vec3> = t.normals.iter().map(|n| rotate(*n, yaw)).collect();
                let f = run(&pts, &nrm, side, &Config::default()).unwrap();
                let x_true = rotate(Vec3::X, yaw);
                assert!(
                    f.frame.x_axis.dot(x_true) > 0.99999,
                    "{side:?} yaw {yaw}: x {}",
                    f.frame.x_axis
                );
                assert!(f.frame.y_axis.dot(rotate(Vec3::Y, yaw)) > 0.99999);
                assert!(f.warnings.is_empty(), "{:?}", f.warnings);
            }
        }
    }

    #[test]
    fn a_single_floor_is_not_a_tank() {
        let pts: Vec<Vec3> = (0..40_000)
            .map(|i| Vec3::new((i % 200) as f32 * 0.1, (i / 200) as f32 * 0.1, 0.0))
            .collect();
        let nrm = vec![Vec3::Z; pts.len()];
        let err = run(&pts, &nrm, Side::Port, &Config::default())
            .err()
            .unwrap();
        assert!(
            err.to_string().contains("does not look like a cargo tank"),
            "{err}"
        );
    }
}

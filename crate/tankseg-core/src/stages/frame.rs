//! Stage 2 — Tank coordinate frame (paper, Sec. II-B): the normals of a horizontal slice give the
//! horizontal axes (the paper's PCA, made robust to balanced walls: see [`wall_axis`]), the larger
//! spatial extent is longitudinal, the hopper on its known side settles the 180° ambiguity, and a
//! RANSAC fit of the outer side shell refines the transverse axis.

use crate::config::{Config, FrameConfig};
use crate::error::{Result, TanksegError};
use crate::geometry::{robust_extent, sampled_quantiles, Tails, SAMPLE_POINTS};
use crate::ransac::{fit_plane, NormalConstraint, Scoring};
use crate::stages::{hopper, Context};
use crate::tank::{Side, TankCloud, TankFrame};
use glam::{DVec3, Vec3};
use rayon::prelude::*;

/// The tank frame of the preprocessed points and their inward normals, the cloud first turned by
/// `turn` (which stands its up axis up, [`super::up`]), and how far the scan was levelled beyond
/// that to find it (degrees; 0 for a level scan). The frame is in the points' own coordinates.
pub fn run(
    ctx: &mut Context,
    points: &[Vec3],
    normals: &[Vec3],
    turn: glam::Quat,
) -> Result<(TankFrame, f32)> {
    let (frame, levelled_deg) = levelled(ctx, points, normals, turn)?;
    Ok((frame.rotated(turn.inverse()), levelled_deg))
}

fn levelled(
    ctx: &mut Context,
    points: &[Vec3],
    normals: &[Vec3],
    turn: glam::Quat,
) -> Result<(TankFrame, f32)> {
    let fc = &ctx.cfg.frame;
    let stride = points.len().div_ceil(fc.max_points).max(1);
    let sub = |v: &[Vec3]| {
        v.iter()
            .step_by(stride)
            .map(|&p| turn * p)
            .collect::<Vec<_>>()
    };
    let (mut points, mut normals) = (sub(points), sub(normals));
    // Not in the paper, whose scans are levelled: a scan tilted by a few degrees would have its
    // walls' slice cut at a slant and its decks fail their fits' normal constraints. Without a
    // horizontal plate to level on (walls alone), the scan is taken as it is: the frame's own
    // checks then say what the cloud is.
    let Some(up) = up_axis(ctx.cfg, &points, &normals) else {
        return Ok((estimate(ctx, &points, &normals)?, 0.0));
    };
    // To the tenth the messages give it, so that what is said and what is done agree at the limit.
    let tilt_deg = (up.angle_between(Vec3::Z).to_degrees() * 10.0).round() / 10.0;
    if tilt_deg > fc.level_max_tilt_deg {
        // The flattest large plate may be a wall of a tank tilted far more: say what was seen.
        return Err(TanksegError::NotATank {
            reason: format!(
                "the scan is not level: the flattest of its large plates stands {tilt_deg:.1}° off \
                 the horizontal, more than the {}° tankseg levels; level it, +z up, and open it \
                 again (a scan on its side or upside down: say which axis is up, --up)",
                fc.level_max_tilt_deg
            ),
        });
    }
    if tilt_deg <= fc.level_min_tilt_deg {
        return Ok((estimate(ctx, &points, &normals)?, 0.0));
    }
    ctx.warn(format!(
        "the scan was not level: its decks and bottom stood {tilt_deg:.1}° off the horizontal, \
         and it was levelled on them (positions are along the levelled tank's axes)"
    ));
    let level = glam::Quat::from_rotation_arc(up, Vec3::Z);
    points.par_iter_mut().for_each(|p| *p = level * *p);
    normals.par_iter_mut().for_each(|n| *n = level * *n);
    Ok((
        estimate(ctx, &points, &normals)?.rotated(level.inverse()),
        tilt_deg,
    ))
}

/// The scan's up: the normal of its largest horizontal plate (the bottom or the deck), found
/// among the points whose normals lie near the mean direction of the horizontal plates' normals.
/// That mean, sign-aligned, is taken in a cone narrowing around it so that the hopper's and the
/// walls' normals fall out; it is a few tenths of a degree off (normals bend at plates' edges, and
/// the hopper is on one side), so the plane fit settles it. `None` where no plate lies within
/// `frame.level_search_cone_deg` of the input's vertical.
fn up_axis(cfg: &Config, points: &[Vec3], normals: &[Vec3]) -> Option<Vec3> {
    let f = &cfg.frame;
    let mut up = Vec3::Z;
    for cone in [f.level_search_cone_deg, f.level_narrow_cone_deg] {
        let cos = cone.to_radians().cos();
        let (sum, count) = normals
            .par_iter()
            .filter_map(|n| {
                let c = n.dot(up);
                (c.abs() >= cos).then_some((n.as_dvec3() * c.signum() as f64, 1usize))
            })
            .reduce(|| (DVec3::ZERO, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        if count < f.level_min_normals {
            return None;
        }
        up = sum.normalize().as_vec3();
    }
    let cos = f.level_plate_cone_deg.to_radians().cos();
    let candidates: Vec<u32> = (0..normals.len() as u32)
        .filter(|&i| normals[i as usize].dot(up).abs() >= cos)
        .collect();
    let plate = fit_plane(
        points,
        &candidates,
        &cfg.ransac,
        &[NormalConstraint::within(up, f.level_plate_cone_deg)],
        Scoring::Inliers,
        cfg.seed ^ cfg.streams.level,
    );
    Some(plate.map_or(up, |f| f.plane.oriented_towards(up).normal))
}

fn estimate(ctx: &mut Context, points: &[Vec3], normals: &[Vec3]) -> Result<TankFrame> {
    let n = points.len();
    let centroid = (points.par_iter().map(|p| p.as_dvec3()).sum::<DVec3>() / n as f64).as_vec3();
    let axes = horizontal_axes(&ctx.cfg.frame, points, normals, centroid)?;
    let frame = oriented_by_hopper(ctx, points, normals, centroid, axes);
    Ok(refined_by_shell(ctx, points, normals, centroid, frame))
}

/// The walls' two horizontal axes and the cloud's extents along them.
struct Axes {
    a: Vec3,
    b: Vec3,
    extent_a_m: f32,
    extent_b_m: f32,
}

/// Step 1: PCA of the normals on the slice around the centroid height; the cloud must extend like a
/// tank along them and up.
fn horizontal_axes(
    fc: &FrameConfig,
    points: &[Vec3],
    normals: &[Vec3],
    centroid: Vec3,
) -> Result<Axes> {
    let n = points.len();
    let h = fc.slice_half_height_m;
    let slice: Vec<usize> = (0..n)
        .filter(|&i| (points[i].z - centroid.z).abs() <= h)
        .collect();
    if slice.len() < fc.min_slice_points {
        return Err(TanksegError::NotATank {
            reason: format!(
                "only {} points lie within ±{h} m of the cloud's mid height",
                slice.len()
            ),
        });
    }
    let walls = slice
        .iter()
        .filter(|&&i| normals[i].z.abs() < fc.wall_max_abs_nz)
        .count() as f32
        / slice.len() as f32;
    if walls < fc.min_wall_normal_fraction {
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
    let extent = |value: &dyn Fn(Vec3) -> f32| {
        let [lo, hi] = robust_extent(points, value, Tails::Span);
        hi - lo
    };
    let (ea, eb, ez) = (
        extent(&|p| p.dot(a)),
        extent(&|p| p.dot(b)),
        extent(&|p| p.z),
    );
    for (name, e) in [
        ("length", ea.max(eb)),
        ("width", ea.min(eb)),
        ("height", ez),
    ] {
        if !(fc.min_extent_m..=fc.max_extent_m).contains(&e) {
            return Err(TanksegError::NotATank {
                reason: format!(
                    "its {name} is {e:.1} m; cargo tanks measure {}–{} m",
                    fc.min_extent_m, fc.max_extent_m
                ),
            });
        }
    }
    Ok(Axes {
        a,
        b,
        extent_a_m: ea,
        extent_b_m: eb,
    })
}

/// Step 2: disambiguation by the hopper: fit it on both sides and turn the frame if it is on the wrong
/// one. The hopper also settles which axis is longitudinal when the extents mislead (a tank about
/// as wide as it is long): it runs along the tank, so its normal has no x component, and with the
/// axes swapped its candidates vanish.
fn oriented_by_hopper(
    ctx: &mut Context,
    points: &[Vec3],
    normals: &[Vec3],
    centroid: Vec3,
    axes: Axes,
) -> TankFrame {
    let (cfg, side) = (ctx.cfg, ctx.side);
    let fc = &cfg.frame;
    let Axes {
        a,
        b,
        extent_a_m: ea,
        extent_b_m: eb,
    } = axes;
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
        (l, Some(s)) if l.is_none_or(|l| s.0 > fc.hopper_axis_ratio * l.0) => {
            ctx.warn(format!(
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
        None => ctx.warn(format!(
            "the hopper plate was not found while orienting the tank frame, so the {} tank's fore and aft \
             (and its two sides) may be swapped",
            side.name()
        )),
    }

    frame
}

/// Step 3: refinement from the outer side shell: its normal gives the tank's y axis.
fn refined_by_shell(
    ctx: &mut Context,
    points: &[Vec3],
    normals: &[Vec3],
    centroid: Vec3,
    mut frame: TankFrame,
) -> TankFrame {
    let (cfg, side) = (ctx.cfg, ctx.side);
    let fc = &cfg.frame;
    let tank = TankCloud::new(&frame, points, normals);
    let s = side.outer_sign();
    let [extremity] = sampled_quantiles(
        &tank.points,
        SAMPLE_POINTS,
        |p| p.y * s,
        [cfg.hull.extremity_quantile],
    );
    let cos = fc.shell_normal_angle_deg.to_radians().cos();
    let inward = Vec3::new(0.0, -s, 0.0);
    let shell =
        tank.select(|p, nrm| p.y * s >= extremity - fc.shell_band_m && nrm.dot(inward) > cos);
    let con = [NormalConstraint::within(Vec3::Y, fc.shell_normal_angle_deg)];
    match fit_plane(
        &tank.points,
        &shell,
        &cfg.ransac,
        &con,
        Scoring::Inliers,
        cfg.seed ^ cfg.streams.shell,
    ) {
        Some(fit) => {
            // The shell's inward normal in the tank frame; y (toward port) is −s times it.
            let ny = horizontal(fit.plane.oriented_towards(inward).normal.as_dvec3()) * -s;
            let y_axis = frame.x_axis * ny.x + frame.y_axis * ny.y;
            let x_axis = y_axis.cross(Vec3::Z).normalize();
            frame = TankFrame::from_x_axis(centroid, x_axis);
        }
        None => ctx.warn("the outer side shell was not found: the tank frame is the PCA estimate"),
    }
    frame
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
    use crate::config::Config;
    use crate::progress::Silent;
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
                let cfg = Config::default();
                let mut ctx = Context::new(&cfg, side, &Silent);
                let (frame, levelled) = run(&mut ctx, &pts, &nrm, glam::Quat::IDENTITY).unwrap();
                assert_eq!(levelled, 0.0);
                let x_true = rotate(Vec3::X, yaw);
                assert!(
                    frame.x_axis.dot(x_true) > 0.99999,
                    "{side:?} yaw {yaw}: x {}",
                    frame.x_axis
                );
                assert!(frame.y_axis.dot(rotate(Vec3::Y, yaw)) > 0.99999);
                assert!(ctx.warnings().is_empty(), "{:?}", ctx.warnings());
            }
        }
    }

    /// A scan not levelled, tilted up to 12° about any horizontal axis: levelled on its decks and
    /// bottom, saying how far, its frame the tank's own; tilted 20°, refused naming the angle.
    #[test]
    fn a_tilted_scan_is_levelled_or_refused() {
        let t = BoxTank::default().cloud();
        for (tilt_deg, about) in [
            (3.0f32, Vec3::X),
            (12.0, Vec3::Y),
            (8.0, Vec3::new(1.0, 1.0, 0.0)),
            (20.0, Vec3::X),
        ] {
            let r = glam::Quat::from_axis_angle(about.normalize(), tilt_deg.to_radians())
                * glam::Quat::from_rotation_z(0.7);
            let pts: Vec<Vec3> = t.points.iter().map(|p| r * *p).collect();
            let nrm: Vec<Vec3> = t.normals.iter().map(|n| r * *n).collect();
            let cfg = Config::default();
            let mut ctx = Context::new(&cfg, Side::Starboard, &Silent);
            match run(&mut ctx, &pts, &nrm, glam::Quat::IDENTITY) {
                Ok((frame, levelled)) => {
                    assert!(
                        (levelled - tilt_deg).abs() < 0.05,
                        "{tilt_deg}°: levelled {levelled}°"
                    );
                    for (axis, want) in [
                        (frame.x_axis, Vec3::X),
                        (frame.y_axis, Vec3::Y),
                        (frame.z_axis, Vec3::Z),
                    ] {
                        assert!(
                            axis.dot(r * want) > 0.99999,
                            "{tilt_deg}°: {axis} against {}",
                            r * want
                        );
                    }
                    assert!(
                        ctx.warnings().iter().any(
                            |w| w.contains(&format!("stood {tilt_deg:.1}° off the horizontal"))
                        ),
                        "{:?}",
                        ctx.warnings()
                    );
                }
                Err(e) => {
                    assert_eq!(tilt_deg, 20.0, "{e}");
                    assert!(
                        e.to_string().contains(
                            "the flattest of its large plates stands 20.0° off the horizontal"
                        ),
                        "{e}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_single_floor_is_not_a_tank() {
        let pts: Vec<Vec3> = (0..40_000)
            .map(|i| Vec3::new((i % 200) as f32 * 0.1, (i / 200) as f32 * 0.1, 0.0))
            .collect();
        let nrm = vec![Vec3::Z; pts.len()];
        let cfg = Config::default();
        let err = run(
            &mut Context::new(&cfg, Side::Port, &Silent),
            &pts,
            &nrm,
            glam::Quat::IDENTITY,
        )
        .err()
        .unwrap();
        assert!(
            err.to_string().contains("does not look like a cargo tank"),
            "{err}"
        );
    }
}

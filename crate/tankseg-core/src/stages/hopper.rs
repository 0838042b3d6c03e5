//! Stage 4 — Hopper plate (paper, Sec. II-D): the sloping plate joining the outer side shell to the
//! bottom along the whole tank. Candidates lie below the centroid with normals near the yz-plane that
//! are neither horizontal nor vertical (|nx| < 0.1 in the paper, 0.3 here — see the config —,
//! |ny| < 0.9, |nz| < 0.9, pointing up), on the tank's
//! known side; a RANSAC plane fit recovers the plate. The same fit, tried on both sides, orients the
//! tank frame (Sec. II-B2).

use crate::config::{Config, HopperConfig};
use crate::geometry::{robust_extent, Tails};
use crate::ransac::{fit_plane, NormalConstraint, PlaneFit, Scoring};
use crate::stages::{hull, Context};
use crate::tank::{Hull, Side, Surface, TankBox, TankCloud};
use glam::Vec3;

/// Hopper candidates in a (preliminary or final) tank frame, on `side`'s half.
pub fn candidates(tank: &TankCloud, cfg: &HopperConfig, side: Side) -> Vec<u32> {
    let s = side.outer_sign();
    tank.select(|p, n| {
        p.z < 0.0
            && n.x.abs() < cfg.max_abs_nx
            && n.y.abs() < cfg.max_abs_ny
            && n.z.abs() < cfg.max_abs_nz
            && n.z > 0.0
            && p.y * s > 0.0
    })
}

/// The plate itself obeys the candidates' rule: its normal is as far from vertical, and as close to
/// the yz-plane, as the candidates' normals may be. And it faces the tank: it slopes down toward
/// the centre line, so its normal leans inward — the webs of the hopper's longitudinals, square to
/// the plate and just as steep, lean outward. Noisy normals of the bottom, the side shell and those
/// webs pass the candidate rule by chance; this keeps RANSAC from fitting them.
pub fn constraints(cfg: &HopperConfig, side: Side) -> [NormalConstraint; 3] {
    let deg = |c: f32| c.clamp(-1.0, 1.0).acos().to_degrees();
    let inward = Vec3::new(0.0, -side.outer_sign(), 1.0).normalize();
    [
        NormalConstraint {
            axis: Vec3::Z,
            min_angle_deg: deg(cfg.max_abs_nz),
            max_angle_deg: 90.0 - deg(cfg.max_abs_ny),
        },
        NormalConstraint {
            axis: Vec3::X,
            min_angle_deg: deg(cfg.plate_max_abs_nx),
            max_angle_deg: 90.0,
        },
        NormalConstraint::within(inward, cfg.inward_max_angle_deg),
    ]
}

/// The RANSAC fit of the hopper on `side`'s half of a (preliminary or final) tank frame.
pub fn fit(tank: &TankCloud, side: Side, cfg: &Config) -> Option<PlaneFit> {
    fit_among(tank, &candidates(tank, &cfg.hopper, side), side, cfg)
}

fn fit_among(tank: &TankCloud, cand: &[u32], side: Side, cfg: &Config) -> Option<PlaneFit> {
    let cons = constraints(&cfg.hopper, side);
    fit_plane(
        &tank.points,
        cand,
        &cfg.ransac,
        &cons,
        Scoring::Inliers,
        cfg.seed ^ cfg.streams.hopper,
    )
}

/// The hopper plate in the final tank frame, or a warning saying it was not found.
pub fn run(ctx: &mut Context, tank: &TankCloud, hull: &Hull) -> Option<Surface> {
    let side = ctx.side;
    let cand = candidates(tank, &ctx.cfg.hopper, side);
    let Some(fit) = fit_among(tank, &cand, side, ctx.cfg) else {
        ctx.warn(hull::not_found(&format!(
            "hopper: no sloping plate below mid height on the {} side; is the tank side right?",
            side.name()
        )));
        return None;
    };
    if let Err(why) = hull::plate_test(tank, &cand, &fit.plane, ctx.cfg) {
        ctx.warn(hull::not_found(&format!("hopper: {why}")));
        return None;
    }
    let inliers: Vec<Vec3> = fit
        .inliers
        .iter()
        .map(|&i| tank.points[i as usize])
        .collect();
    let extent = |along: Vec3| {
        let [lo, hi] = robust_extent(&inliers, |p| p.dot(along), Tails::Bulk);
        hi - lo
    };
    let width_m = extent(fit.plane.normal.cross(Vec3::X).normalize_or_zero());
    let length_m = extent(Vec3::X);
    let tank_length_m = TankBox::new(tank, hull).size().x;
    let cfg = &ctx.cfg.hopper;
    let not_a_plate = if !(width_m >= cfg.min_width_m) {
        Some(format!("a strip {width_m:.1} m wide"))
    } else if !(length_m >= cfg.min_length_share * tank_length_m) {
        Some(format!(
            "{length_m:.1} m long in a {tank_length_m:.1} m tank (a hopper runs along it)"
        ))
    } else {
        None
    };
    if let Some(what) = not_a_plate {
        ctx.warn(hull::not_found(&format!(
            "hopper: the best sloping plane is {what} ({} points), not the hopper plate",
            fit.inliers.len()
        )));
        return None;
    }
    let plane = fit
        .plane
        .oriented_towards(Vec3::new(0.0, -side.outer_sign(), 1.0));
    Some(Surface {
        plane,
        inliers: fit.inliers,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;
    use crate::testing::BoxTank;
    use glam::Vec3;

    #[test]
    fn finds_the_45_degree_plate_on_the_known_side_only() {
        for side in [Side::Starboard, Side::Port] {
            let tank = BoxTank {
                side,
                ..Default::default()
            };
            let cfg = Config::default();
            let h = run(
                &mut Context::new(&cfg, side, &Silent),
                &tank.cloud(),
                &Hull::default(),
            )
            .unwrap();
            let s = side.outer_sign();
            let expect = Vec3::new(0.0, -s, 1.0).normalize();
            assert!(
                h.plane.normal.dot(expect) > 0.99999,
                "{side:?}: {:?}",
                h.plane
            );
            // The plate passes through the bottom's corner at y = ±(w/2 − 3).
            let corner = Vec3::new(0.0, s * (tank.width / 2.0 - 3.0), -tank.height / 2.0);
            assert!(h.plane.signed_distance(corner).abs() < 1e-3);
            // On the wrong side there is nothing to find.
            let wrong = if side == Side::Port {
                Side::Starboard
            } else {
                Side::Port
            };
            assert!(candidates(&tank.cloud(), &Config::default().hopper, wrong).is_empty());
        }
    }
}

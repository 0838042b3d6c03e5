//! Stage 3 — Hull surfaces (paper, Sec. II-C): for each of the six cardinal directions of the tank
//! frame, take the points in that half-space whose normals are within 45° of the expected hull normal
//! and that lie within a depth band of the extremity, and fit a plane by RANSAC. Guiding each fit by
//! its direction avoids the order sensitivity of iterative fit-and-remove.

use crate::config::Config;
use crate::error::{Result, TanksegError};
use crate::geometry::{quantile, robust_extent, Plane, Tails};
use crate::ransac::{fit_plane, Concentration, NormalConstraint, Scoring};
use crate::stages::Context;
use crate::tank::{Hull, HullSurface, Side, Surface, TankCloud};
use glam::Vec3;
use rayon::prelude::*;

/// The cloud's robust span along each tank axis, m.
pub type CloudExtent = [[f32; 2]; 3];

pub fn cloud_extent(tank: &TankCloud) -> CloudExtent {
    [0, 1, 2].map(|a| robust_extent(&tank.points, |p| p[a], Tails::Span))
}

/// Share of the cells of the cloud's extent across direction `out` holding an inlier.
fn coverage(
    tank: &TankCloud,
    extent: &CloudExtent,
    out: glam::Vec3,
    inliers: &[u32],
    cell_m: f32,
) -> f32 {
    let axes: Vec<usize> = (0..3).filter(|&a| out[a] == 0.0).collect();
    let (r0, r1) = (extent[axes[0]], extent[axes[1]]);
    // At most 16 M cells, whatever the cloud's extent: coarser cells beyond it.
    let area = (r0[1] - r0[0]).max(0.0) * (r1[1] - r1[0]).max(0.0);
    let cell_m = cell_m.max((area / 16.0e6).sqrt());
    let (n0, n1) = (
        (((r0[1] - r0[0]) / cell_m).ceil() as usize).max(1),
        (((r1[1] - r1[0]) / cell_m).ceil() as usize).max(1),
    );
    let mut cells = vec![false; n0 * n1];
    for &i in inliers {
        let p = tank.points[i as usize];
        let (c0, c1) = (
            ((p[axes[0]] - r0[0]) / cell_m).floor(),
            ((p[axes[1]] - r1[0]) / cell_m).floor(),
        );
        if c0 >= 0.0 && c1 >= 0.0 && (c0 as usize) < n0 && (c1 as usize) < n1 {
            cells[c1 as usize * n0 + c0 as usize] = true;
        }
    }
    cells.iter().filter(|c| **c).count() as f32 / cells.len() as f32
}

/// One cardinal surface, or why it was not found.
/// Why a hull surface was not found.
#[derive(Clone, Debug)]
pub struct NotFound {
    pub surface: HullSurface,
    pub why: String,
}

impl std::fmt::Display for NotFound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.surface.key(), self.why)
    }
}

/// The points facing each cardinal surface (in [`HullSurface::CARDINAL`]'s order) from inside
/// the tank: in its half, normals toward it. One pass over the cloud for all six.
fn facing(tank: &TankCloud, side: Side, cfg: &Config) -> [Vec<u32>; 6] {
    let outs = HullSurface::CARDINAL.map(|s| s.outward(side));
    let cos = cfg.hull.normal_angle_deg.to_radians().cos();
    const CHUNK: usize = 1 << 16;
    let parts: Vec<[Vec<u32>; 6]> = (tank.points.par_chunks(CHUNK))
        .zip(tank.normals.par_chunks(CHUNK))
        .enumerate()
        .map(|(c, (points, normals))| {
            let mut part: [Vec<u32>; 6] = Default::default();
            for (j, (&p, &n)) in points.iter().zip(normals).enumerate() {
                for (facing, &out) in part.iter_mut().zip(&outs) {
                    if p.dot(out) > 0.0 && n.dot(-out) > cos {
                        facing.push((c * CHUNK + j) as u32);
                    }
                }
            }
            part
        })
        .collect();
    std::array::from_fn(|k| parts.iter().flat_map(|p| p[k].iter().copied()).collect())
}

/// Fits hull surface `surface` among the points `half` facing it.
pub fn fit(
    tank: &TankCloud,
    surface: HullSurface,
    half: Vec<u32>,
    side: Side,
    cfg: &Config,
    extent: &CloudExtent,
) -> std::result::Result<Surface, NotFound> {
    let not_found = |why: String| NotFound { surface, why };
    let out = surface.outward(side);
    if half.len() < cfg.hull.min_candidates {
        return Err(not_found(format!(
            "only {} points face it from inside the tank; the scan may not cover it",
            half.len()
        )));
    }
    let mut depth: Vec<f32> = half
        .par_iter()
        .map(|&i| tank.points[i as usize].dot(out))
        .collect();
    let extremity = quantile(&mut depth, cfg.hull.extremity_quantile);
    let cand: Vec<u32> = half
        .par_iter()
        .copied()
        .filter(|&i| tank.points[i as usize].dot(out) >= extremity - cfg.hull.depth_m)
        .collect();
    let con = [NormalConstraint::within(out, cfg.hull.normal_angle_deg)];
    let seed = cfg.seed ^ (cfg.streams.hull + surface.class().code() as u64);
    let tilt_of = |plane: &Plane| plane.normal.dot(-out).abs().min(1.0).acos().to_degrees();
    let off_square = |tilt_deg: f32, inliers: usize| {
        not_found(format!(
            "the best plane found stands {tilt_deg:.0}° off square to the tank ({inliers} points), \
             more than a hull plate ({:.0}°); a wall at an angle, or a scan that is not levelled",
            cfg.hull.max_tilt_deg
        ))
    };
    let fit = fit_plane(
        &tank.points,
        &cand,
        &cfg.ransac,
        &con,
        Scoring::Inliers,
        seed,
    )
    .ok_or_else(|| not_found(format!("no plane fits its {} candidates", cand.len())))?;
    let coverage = coverage(tank, extent, out, &fit.inliers, cfg.hull.coverage_cell_m);
    if coverage < cfg.hull.min_coverage {
        // A wall at an angle runs out of the band at the extremity: among all the points facing
        // this way, a plate that covers the tank but stands off square says why.
        let slanted = fit_plane(
            &tank.points,
            &half,
            &cfg.ransac,
            &con,
            Scoring::Inliers,
            seed,
        )
        .filter(|f| {
            tilt_of(&f.plane) > cfg.hull.max_tilt_deg
                && self::coverage(tank, extent, out, &f.inliers, cfg.hull.coverage_cell_m)
                    >= cfg.hull.min_coverage
        });
        if let Some(f) = slanted {
            return Err(off_square(tilt_of(&f.plane), f.inliers.len()));
        }
        return Err(not_found(format!(
            "the best plane found covers only {:.0} % of the tank's extent ({} points); the scan \
             may not cover it",
            coverage * 100.0,
            fit.inliers.len()
        )));
    }
    plate_test(tank, &cand, &fit.plane, cfg).map_err(not_found)?;
    let tilt_deg = tilt_of(&fit.plane);
    if tilt_deg > cfg.hull.max_tilt_deg {
        return Err(off_square(tilt_deg, fit.inliers.len()));
    }
    Ok(Surface {
        plane: fit.plane.oriented_towards(-out),
        inliers: fit.inliers,
    })
}

/// The internals cloud (Sec. II-E): the points farther than the removal distance (0.8 m) from every
/// fitted hull plane and the hopper, which also takes the longitudinals on the plates.
pub fn internals(tank: &TankCloud, hull: &Hull, cfg: &Config) -> Vec<u32> {
    let removal = cfg.hull.removal_distance_m;
    let planes: Vec<_> = hull.found().map(|(_, s)| s.plane).collect();
    tank.select(|p, _| {
        planes
            .iter()
            .all(|pl| pl.signed_distance(p).abs() > removal)
    })
}

/// Points in the removal band of the hull plates `near` names but off every plate (farther than
/// the RANSAC inlier distance from each), outside the other plates' bands, with normals `keep`
/// accepts: the parts of the internal structure that the band takes with the longitudinals (the
/// roots of the webframes, the inner metre of every stringer deck).
pub fn in_band(
    tank: &TankCloud,
    hull: &Hull,
    cfg: &Config,
    near: impl Fn(HullSurface) -> bool,
    keep: impl Fn(Vec3) -> bool + Sync,
) -> Vec<u32> {
    let removal = cfg.hull.removal_distance_m;
    let off_plate = cfg.ransac.inlier_distance_m;
    let (mine, others): (Vec<_>, Vec<_>) = hull.found().partition(|(h, _)| near(*h));
    let mine: Vec<Plane> = mine.into_iter().map(|(_, s)| s.plane).collect();
    let others: Vec<Plane> = others.into_iter().map(|(_, s)| s.plane).collect();
    tank.select(|p, n| {
        keep(n)
            && mine.iter().any(|pl| {
                let d = pl.signed_distance(p);
                d > off_plate && d <= removal
            })
            && !mine
                .iter()
                .any(|pl| pl.signed_distance(p).abs() <= off_plate)
            && !others
                .iter()
                .any(|pl| pl.signed_distance(p).abs() <= removal)
    })
}

/// All six cardinal surfaces (the hopper is the next stage's); a warning for each one not found.
/// A cloud with none of them is not a tank.
pub fn run(ctx: &mut Context, tank: &TankCloud) -> Result<Hull> {
    let mut hull = Hull::default();
    let extent = cloud_extent(tank);
    let (side, cfg) = (ctx.side, ctx.cfg);
    let fits: Vec<_> = (HullSurface::CARDINAL.into_par_iter())
        .zip(facing(tank, side, cfg))
        .map(|(s, half)| (s, fit(tank, s, half, side, cfg, &extent)))
        .collect();
    let mut reasons = Vec::new();
    for (surface, result) in fits {
        match result {
            Ok(s) => hull.set(surface, s),
            Err(why) => reasons.push(why),
        }
    }
    if reasons.len() == HullSurface::CARDINAL.len() {
        let others: Vec<&str> = reasons[1..].iter().map(|r| r.surface.key()).collect();
        return Err(TanksegError::NotATank {
            reason: format!(
                "none of its six hull surfaces is there — {} (and no better for {})",
                reasons[0],
                others.join(", ")
            ),
        });
    }
    for why in reasons {
        ctx.warn_about([why.surface.key()], not_found(&why.to_string()));
    }
    Ok(hull)
}

/// A box of walls with nothing of a tank inside (a room, a hold, a container) is not a cargo
/// tank: refused once no webframe and no stringer deck was found in it, and no hopper either, or
/// fewer than five of the six cardinal plates (a sloping plane in a partial box of walls is a
/// ramp, a roof light or furniture as easily as a hopper).
pub fn not_a_room(hull: &Hull, webframes: usize, decks: usize) -> Result<()> {
    let walls = hull
        .found()
        .filter(|(h, _)| *h != HullSurface::Hopper)
        .count();
    let hopper = hull.get(HullSurface::Hopper).is_some();
    if webframes > 0 || decks > 0 || (hopper && walls >= 5) {
        return Ok(());
    }
    Err(TanksegError::NotATank {
        reason: format!(
            "it looks like a room or a box: {walls} of its six walls were found{}, but no webframe \
             and no stringer deck (a cargo tank has both)",
            if hopper { " and a sloping plane" } else { ", no hopper plate" }
        ),
    })
}

/// Whether a fitted plane is a plate's (see [`Concentration`]), or why not.
pub fn plate_test(
    tank: &TankCloud,
    candidates: &[u32],
    plane: &Plane,
    cfg: &Config,
) -> std::result::Result<(), String> {
    let c = Concentration::of(
        &tank.points,
        candidates,
        plane,
        cfg.ransac.inlier_distance_m,
    );
    if c.is_plate(cfg.hull.min_plate_share, cfg.hull.min_plate_contrast) {
        return Ok(());
    }
    Err(format!(
        "its best plane is no plate: it holds {:.0} % of the points facing that way (a plate most) and \
         is only {:.0}× as dense as their layers 0.5–1 m off it; a volume or a curved surface",
        c.share * 100.0,
        c.contrast
    ))
}

/// The warning for a hull surface not found, `why` starting with its key.
pub fn not_found(why: &str) -> String {
    format!("hull surface not found — {why}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;
    use crate::testing::BoxTank;
    use glam::Vec3;

    #[test]
    fn six_planes_exactly_where_the_plates_are() {
        let tank = BoxTank::default();
        let cloud = tank.cloud();
        let cfg = Config::default();
        let mut ctx = Context::new(&cfg, tank.side, &Silent);
        let hull = run(&mut ctx, &cloud).unwrap();
        assert!(ctx.warnings().is_empty(), "{:?}", ctx.warnings());
        let expect = [
            (HullSurface::Bottom, Vec3::Z, -tank.height / 2.0),
            (HullSurface::Deck, -Vec3::Z, tank.height / 2.0),
            (HullSurface::OuterSideShell, Vec3::Y, -tank.width / 2.0),
            (HullSurface::InnerSide, -Vec3::Y, tank.width / 2.0),
            (HullSurface::ForeBulkhead, -Vec3::X, tank.length / 2.0),
            (HullSurface::AftBulkhead, Vec3::X, -tank.length / 2.0),
        ];
        for (s, inward, at) in expect {
            let p = hull.get(s).unwrap().plane;
            assert!(p.normal.dot(inward) > 0.99999, "{s:?} {:?}", p);
            let on = inward.abs() * at;
            assert!(p.signed_distance(on).abs() < 1e-3, "{s:?}: {:?}", p);
        }
    }

    #[test]
    fn a_missing_surface_is_reported_not_invented() {
        let tank = BoxTank::default();
        let mut cloud = tank.cloud();
        let keep: Vec<usize> = (0..cloud.len())
            .filter(|&i| cloud.points[i].z < tank.height / 2.0 - 0.01)
            .collect();
        cloud = TankCloud {
            points: keep.iter().map(|&i| cloud.points[i]).collect(),
            normals: keep.iter().map(|&i| cloud.normals[i]).collect(),
        };
        let cfg = Config::default();
        let deck = HullSurface::CARDINAL
            .iter()
            .position(|&s| s == HullSurface::Deck);
        let half = facing(&cloud, tank.side, &cfg)[deck.unwrap()].clone();
        let err = fit(
            &cloud,
            HullSurface::Deck,
            half,
            tank.side,
            &cfg,
            &cloud_extent(&cloud),
        )
        .err()
        .unwrap();
        assert_eq!(err.surface, HullSurface::Deck, "{err}");
    }
}

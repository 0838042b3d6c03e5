//! Stage 3 — Hull surfaces (paper, Sec. II-C): for each of the six cardinal directions of the tank
//! frame, take the points in that half-space whose normals are within 45° of the expected hull normal
//! and that lie within a depth band of the extremity, and fit a plane by RANSAC. Guiding each fit by
//! its direction avoids the order sensitivity of iterative fit-and-remove.

use crate::config::Config;
use crate::geometry::quantile;
use crate::ransac::{fit_plane, NormalConstraint, Scoring};
use crate::tank::{HullSurface, Side, Surface, TankCloud};

/// Fewest candidates worth a fit: below this the scan does not cover the surface.
const MIN_CANDIDATES: usize = 50;

/// One cardinal surface, or why it was not found.
pub fn fit(tank: &TankCloud, surface: HullSurface, side: Side, cfg: &Config) -> Result<Surface, String> {
    let out = surface.outward(side);
    let cos = cfg.hull.normal_angle_deg.to_radians().cos();
    let half: Vec<u32> = tank.select(|p, n| p.dot(out) > 0.0 && n.dot(-out) > cos);
    if half.len() < MIN_CANDIDATES {
        return Err(format!(
            "{}: only {} points face it from inside the tank; the scan may not cover it",
            surface.key(),
            half.len()
        ));
    }
    let mut depth: Vec<f32> = half.iter().map(|&i| tank.points[i as usize].dot(out)).collect();
    let extremity = quantile(&mut depth, cfg.hull.extremity_quantile);
    let cand: Vec<u32> =
        half.into_iter().filter(|&i| tank.points[i as usize].dot(out) >= extremity - cfg.hull.depth_m).collect();
    let con = [NormalConstraint::within(out, cfg.hull.normal_angle_deg)];
    let seed = cfg.seed ^ (0x4011 + surface as u64);
    let fit = fit_plane(&tank.points, &cand, &cfg.ransac, &con, Scoring::Inliers, seed)
        .ok_or_else(|| format!("{}: no plane fits its {} candidates", surface.key(), cand.len()))?;
    Ok(Surface { plane: fit.plane.oriented_towards(-out), inliers: fit.inliers })
}

/// All six cardinal surfaces; the array is indexed by [`HullSurface::index`] (hopper slot left empty).
pub fn run(tank: &TankCloud, side: Side, cfg: &Config, warnings: &mut Vec<String>) -> [Option<Surface>; 7] {
    let mut hull: [Option<Surface>; 7] = Default::default();
    for surface in HullSurface::CARDINAL {
        match fit(tank, surface, side, cfg) {
            Ok(s) => hull[surface.index()] = Some(s),
            Err(why) => warnings.push(format!("hull surface not found — {why}")),
        }
    }
    hull
}

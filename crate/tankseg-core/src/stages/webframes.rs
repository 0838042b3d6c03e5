//! Stage 5 — Webframes (paper, Sec. II-E): on the internals cloud (hull and hopper bands removed),
//! points near the deck, on a narrow slice about the centre line, with normals along x, are binned
//! along x; each histogram peak seeds a RANSAC fit on the internals within 1 m of it, and DBSCAN keeps
//! the fit's largest connected part. The count follows from the peaks: no prior number is needed.
//!
//! Beyond the paper: a peak only becomes a webframe when its part spans a good share of the tank's
//! section (ring frames span all of it), so a bracket or a manhole rim cannot pass as one; the
//! part is traced through the hull's removal band too (off the plates), since the band takes all
//! but 0.7 m of a 1.5 m deep ring's webs and the decks cut what is left; a fit that is not a frame
//! (the face plates of decks along a bulkhead, facing along x) is taken out of the window and the
//! window fitted again. Peaks are also taken from the same slice above the bottom (a ring whose
//! deck transverse is unseen at the middle is still seen there), and a frame is fitted wherever
//! the others' even spacing expects one (between two, or in a long end bay) and no peak gave one.

use crate::config::Config;
use crate::dbscan::{dbscan, largest_cluster};
use crate::error::Result;
use crate::footprint::Footprint;
use crate::geometry::{quantile, Moments, Plane};
use crate::histogram::{scaled_min_height, suppress_close, Histogram};
use crate::progress::Stage;
use crate::ransac::{fit_plane, inliers_of, NormalConstraint, Scoring};
use crate::stages::{hull, Along, Context};
use crate::tank::{Hull, HullSurface, Surface, TankBox, TankCloud, Webframe};
use crate::Class;
use glam::{Vec2, Vec3};
use rayon::prelude::*;

pub struct WebframeResult {
    pub webframes: Vec<Webframe>,
    /// Internals with the webframes' points taken out, for the stringer stage.
    pub remaining: Vec<u32>,
}

/// Whether a plate's points span at least `fraction` of the tank's width and height, as a ring
/// frame spans all of its section (1 % quantiles: a few stray points do not count).
fn spans_section(pts: &[Vec3], surface: &Surface, bounds: &TankBox, fraction: f32) -> bool {
    let span = |axis: usize| {
        let mut v: Vec<f32> = surface
            .inliers
            .iter()
            .map(|&i| pts[i as usize][axis])
            .collect();
        quantile(&mut v.clone(), 0.99) - quantile(&mut v, 0.01)
    };
    let size = bounds.size();
    span(1) >= fraction * size.y && span(2) >= fraction * size.z
}

/// Every webframe, aft to fore, and the internals cloud without them.
pub fn run(ctx: &mut Context, tank: &TankCloud, hull: &Hull) -> Result<WebframeResult> {
    let cfg = ctx.cfg;
    let w = &cfg.webframes;
    let internals = hull::internals(tank, hull, cfg);
    // The paper seeds webframes under the deck's middle; beyond it, above the bottom's middle
    // too (a ring whose deck transverse the drone did not see there is still a ring).
    let slices: Vec<&Surface> = [HullSurface::Deck, HullSurface::Bottom]
        .iter()
        .filter_map(|&h| hull.get(h))
        .collect();
    if slices.is_empty() {
        ctx.warn(
            "webframes not searched: they are located from the deck and the bottom, neither of \
             which was found",
        );
        ctx.warn(NONE_FOUND);
        return Ok(WebframeResult {
            webframes: Vec::new(),
            remaining: internals,
        });
    }
    let bounds = TankBox::new(tank, hull);
    let centre_y = 0.5 * (bounds.min.y + bounds.max.y);
    let pts = &tank.points;
    let nrm = &tank.normals;
    let threshold = scaled_min_height(w.min_peak_points, tank.len(), &cfg.peaks);
    let mut peaks: Vec<(f32, f32, ())> = Vec::new();
    for plate in slices {
        // The plate's normal points into the tank: its band is in front of it.
        let near: Vec<f32> = internals
            .par_iter()
            .map(|&i| i as usize)
            .filter(|&i| {
                let inside = plate.plane.signed_distance(pts[i]);
                (0.0..=w.deck_band_m).contains(&inside)
                    && (pts[i].y - centre_y).abs() < w.slice_half_width_m
                    && nrm[i].x.abs() > w.min_abs_nx
            })
            .map(|i| pts[i].x)
            .collect();
        let hist = Histogram::new(near.iter().copied(), bounds.min.x, bounds.max.x, w.bins);
        peaks.extend(
            (hist.local_maxima(threshold).into_iter())
                .map(|b| (hist.centre(b), hist.counts[b] as f32, ())),
        );
    }
    let peaks = suppress_close(peaks, w.min_peak_distance_m);

    // The removal band takes a ring's roots on every plate, and all but 0.7 m of a 1.5 m deep
    // ring's webs: the frame is traced through them (its fit still uses the internals alone).
    let roots = hull::in_band(tank, hull, cfg, |_| true, |n| n.x.abs() > w.min_abs_nx);
    // Every peak's window reads the internals' and the roots' x (an internal point not facing
    // along the tank is in none).
    let facing = |i: usize| {
        if nrm[i].x.abs() > w.min_abs_nx {
            pts[i].x
        } else {
            f32::NAN
        }
    };
    let (internals_x, roots_x) = (
        Along::new(&internals, facing),
        Along::new(&roots, |i| pts[i].x),
    );
    // A peak's webframe, or why there is none.
    let fit_at = |k: usize, xp: f32| -> std::result::Result<Webframe, String> {
        let mut why = "no plane facing along the tank fits the points around it".to_string();
        let mut window = internals_x.window(xp, w.window_m);
        let band = roots_x.window(xp, w.window_m);
        // A window may hold another plate facing along x with more points than the frame's (the
        // face plates on the free edges of decks along a bulkhead): a fit that is not a frame is
        // taken out and the window fitted again.
        for attempt in 0..w.fits_per_peak {
            let con = [NormalConstraint::within(Vec3::X, w.max_tilt_deg)];
            let seed = cfg.seed ^ cfg.streams.webframes ^ (k as u64) << 20 ^ (attempt as u64) << 40;
            let Some(fit) = fit_plane(pts, &window, &cfg.ransac, &con, Scoring::Inliers, seed)
            else {
                break;
            };
            let mut with_roots = window.clone();
            with_roots.extend(&band);
            let Some(surface) = largest_part(pts, &with_roots, fit.plane, cfg) else {
                break;
            };
            // The refit on the frame's part may lean further than the fit's constraint allowed.
            let tilt_deg = surface.plane.normal.x.abs().min(1.0).acos().to_degrees();
            if tilt_deg > w.max_tilt_deg {
                return Err(format!(
                    "its plane stands {tilt_deg:.0}° off square to the tank (a webframe within \
                     {:.0}°)",
                    w.max_tilt_deg
                ));
            }
            if spans_section(pts, &surface, &bounds, w.min_span_fraction) {
                return Ok(Webframe { x: 0.0, surface });
            }
            why = format!(
                "its best plane spans less than {:.0} % of the tank's width and height (a ring \
                 frame spans all of it): a bracket, a manhole rim or a face plate",
                100.0 * w.min_span_fraction
            );
            let off_fit: Vec<u32> = window
                .iter()
                .copied()
                .filter(|&i| {
                    fit.plane.signed_distance(pts[i as usize]).abs() > cfg.ransac.inlier_distance_m
                })
                .collect();
            window = off_fit;
        }
        Err(why)
    };
    let mut found: Vec<(f32, Webframe)> = Vec::new();
    // The peaks that gave no webframe, with why (said as unconfirmed unless a webframe stands there).
    let mut rejected: Vec<(f32, f32, String)> = Vec::new();
    for (k, &(xp, height, ())) in peaks.iter().enumerate() {
        ctx.progress(Stage::Webframes, k as f32 / peaks.len() as f32)?;
        match fit_at(k, xp) {
            Ok(wf) => found.push((wf.surface.inliers.len() as f32, wf)),
            Err(why) => rejected.push((xp, height, why)),
        }
    }
    // Beyond the paper: where the others' even spacing expects a webframe (between two, or in a
    // long end bay) and the slices showed no peak (those parts of its transverses unseen), the
    // frame is fitted there all the same: a ring seen elsewhere is still a webframe.
    let placed: Vec<f32> = found.iter().map(|(_, wf)| x_of(wf)).collect();
    let ends = crate::confidence::bulkheads_x(hull);
    for (j, xp) in crate::confidence::expected(&placed, ends)
        .into_iter()
        .enumerate()
    {
        if let Ok(wf) = fit_at(peaks.len() + j, xp) {
            found.push((wf.surface.inliers.len() as f32, wf));
        }
    }
    // Two peaks may have led to the same plate.
    let found: Vec<(f32, f32, Webframe)> = found
        .into_iter()
        .map(|(score, wf)| (x_of(&wf), score, wf))
        .collect();
    let mut webframes: Vec<Webframe> = suppress_close(found, w.min_peak_distance_m)
        .into_iter()
        .map(|(_, _, wf)| wf)
        .collect();

    // Positions are read where all webframes are: at the mean (y, z) of their parts.
    let mut centre = Moments::default();
    for wf in &webframes {
        for &i in &wf.surface.inliers {
            centre.add(pts[i as usize]);
        }
    }
    let c = centre.centroid().as_vec3();
    for wf in &mut webframes {
        let p = wf.surface.plane.oriented_towards(Vec3::X);
        wf.x = -(p.d + p.normal.y * c.y + p.normal.z * c.z) / p.normal.x;
    }
    webframes.sort_by(|a, b| a.x.total_cmp(&b.x));
    let mut heights: Vec<f32> = peaks.iter().map(|p| p.1).collect();
    let typical = quantile(&mut heights, 0.5);
    for (xp, height, why) in rejected {
        if webframes
            .iter()
            .all(|wf| (wf.x - xp).abs() > w.min_peak_distance_m)
        {
            ctx.unconfirmed(
                Class::Webframe,
                xp,
                format!(
                    "a webframe-like peak ({:.0} % of the median peak's points) was not confirmed: \
                     {why}",
                    100.0 * height / typical
                ),
            );
        }
    }

    let remaining = remove_members(tank, &internals, webframes.iter().map(|w| &w.surface), cfg);
    if webframes.is_empty() {
        ctx.warn(NONE_FOUND);
    }
    Ok(WebframeResult {
        webframes,
        remaining,
    })
}

const NONE_FOUND: &str = "no webframes found";

/// Where a webframe's plane crosses the tank's x axis.
fn x_of(wf: &Webframe) -> f32 {
    -wf.surface.plane.d / wf.surface.plane.normal.x
}

/// The largest connected part of a plane fit among `window`, refit by least squares (Sec. II-E3).
pub fn largest_part(pts: &[Vec3], window: &[u32], plane: Plane, cfg: &Config) -> Option<Surface> {
    let dist = cfg.ransac.inlier_distance_m;
    let mut plane = plane;
    let mut part = Vec::new();
    for _ in 0..2 {
        let inliers = inliers_of(pts, window, &plane, dist);
        let flat: Vec<Vec2> = inliers
            .iter()
            .map(|&i| Footprint::project(&plane, pts[i as usize]))
            .collect();
        let labels = dbscan(
            &flat,
            cfg.webframes.dbscan_eps_m,
            cfg.webframes.dbscan_min_points,
        );
        part = largest_cluster(&labels)
            .into_iter()
            .map(|j| inliers[j])
            .collect::<Vec<u32>>();
        plane = Moments::of(pts, &part)
            .plane()?
            .oriented_towards(plane.normal);
    }
    (part.len() >= 3).then_some(Surface {
        plane,
        inliers: part,
    })
}

/// `internals` without the points on the given member plates (within the inlier distance, inside
/// each plate's extent), as the paper removes each stage's inliers before the next; and without
/// their face plates (points standing square to a plate within `labels.face_plate_reach_m`): the
/// horizontal face plate of a deck transverse, 0.2 m from a sparsely seen top deck, would
/// otherwise draw that deck's fit towards it.
pub fn remove_members<'a>(
    tank: &TankCloud,
    internals: &[u32],
    members: impl Iterator<Item = &'a Surface>,
    cfg: &Config,
) -> Vec<u32> {
    let pts = &tank.points;
    let extents: Vec<(Plane, Footprint)> = members
        .map(|s| {
            let seeds: Vec<Vec3> = s.inliers.iter().map(|&i| pts[i as usize]).collect();
            (
                s.plane,
                Footprint::grow(&s.plane, cfg.labels.footprint_cell_m, &seeds, &[]),
            )
        })
        .collect();
    let dist = cfg.ransac.inlier_distance_m;
    let reach = cfg.labels.face_plate_reach_m;
    let square = cfg.labels.hull_normal_angle_deg.to_radians().cos();
    internals
        .par_iter()
        .copied()
        .filter(|&i| {
            let (p, n) = (pts[i as usize], tank.normals[i as usize]);
            !extents.iter().any(|(pl, fp)| {
                let d = pl.signed_distance(p).abs();
                let on = d <= dist || (d <= reach && n.dot(pl.normal).abs() < square);
                on && fp.contains(p)
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;
    use crate::testing::BoxTank;

    #[test]
    fn finds_every_webframe_at_its_position_without_knowing_the_count() {
        for xs in [
            vec![-6.0, -1.0, 4.0, 9.0],
            vec![-8.0, -3.5, 1.0, 5.5, 10.0],
            vec![0.5],
        ] {
            let tank = BoxTank {
                webframe_x: xs.clone(),
                ..Default::default()
            };
            let cloud = tank.cloud();
            let cfg = Config::default();
            let mut ctx = Context::new(&cfg, tank.side, &Silent);
            let hull = hull::run(&mut ctx, &cloud).unwrap();
            let internals = hull::internals(&cloud, &hull, &cfg);
            let found = run(&mut ctx, &cloud, &hull).unwrap();
            let got: Vec<f32> = found.webframes.iter().map(|w| w.x).collect();
            assert_eq!(got.len(), xs.len(), "{got:?} vs {xs:?}");
            for (g, e) in got.iter().zip(&xs) {
                assert!((g - e).abs() < 1e-3, "{got:?} vs {xs:?}");
            }
            // Their points are taken out of the internals for the stringer stage.
            assert!(found.remaining.len() < internals.len());
        }
    }
}

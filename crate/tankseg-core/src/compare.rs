//! Survey against survey (issue 32 §2): what changed in a tank between two scans of it, years
//! apart, from other positions, with other drift and other coverage.
//!
//! 1. **Alignment.** The two are put in one frame by their structural datum (the aft bulkhead,
//!    inner side and bottom planes each survey found: the contract's datum), then refined on the
//!    hull plates' points: point-to-plane ICP (Chen & Medioni) from the current survey's plate
//!    points to the previous survey's nearest point of the same plate, Tukey-weighted so dents and
//!    strays do not pull it, for a bounded number of iterations. Its residual is reported.
//! 2. **Members.** Webframes matched by their place from the aft bulkhead, stringer decks by their
//!    height above the bottom; each spacing's change, "no detectable change" within
//!    [`SPACING_LOD_M`].
//! 3. **Deformations.** Matched by plate and place; the depth change's ± at 95 % combines both
//!    surveys' (M3C2's LoD95 idea): a change within it is no detectable change. A deformation
//!    one survey reports and the other does not is measured in the other's points at the same
//!    place, so "new" means the plate was seen there before and was flat within its detection
//!    threshold, not only that it was not reported.
//! 4. **Coverage.** Each hull plate's covered share in both; holes gained and lost.
//!
//! Depths are each survey's own deviation from its own plate's undeformed shape: they do not
//! depend on the alignment, which only says what is the same place.

use crate::class::Class;
use crate::neighbours::NearestIndex;
use crate::report::{DeformationInfo, FromDatum, HoleInfo, Report};
use crate::tank::HullSurface;
use glam::{DMat3, DVec3, Vec3};
use rayon::prelude::*;
use serde::Serialize;

/// A spacing change within this is no detectable change, m: the paper's webframe spacing accuracy
/// (0.01 m, Sec. IV) for each survey, combined (√2 × 0.01).
pub const SPACING_LOD_M: f64 = 0.014;
/// Members this far apart (m, along the tank or up) in the two surveys are the same member:
/// under a tenth of any spacing drawings give, over any registration error.
pub const MEMBER_MATCH_M: f64 = 0.3;
/// Deformations on the same plate this close (m, or half the larger one's extent) are one.
pub const DEFORMATION_MATCH_M: f64 = 0.5;
/// Where a deformation's depth is read in the other survey's points: within this of its deepest
/// point, then twice it where too few points lie there, m.
pub const READ_RADIUS_M: f64 = 0.2;
/// Points that read a depth; fewer and the place was not seen.
pub const READ_MIN_POINTS: usize = 8;
/// ICP: its most iterations, the current survey's plate points it uses, and the farthest a
/// correspondence may be (m): beyond it a point has no counterpart (the other survey did not
/// see there).
pub const ICP_MAX_ITERATIONS: usize = 30;
pub const ICP_POINTS: usize = 100_000;
pub const ICP_MAX_DISTANCE_M: f64 = 0.3;
/// A refinement beyond these moved the datum's alignment more than two surveys' datum plates can
/// disagree where both are well seen (millimetres): one of them is off, and the report says so.
pub const REFINEMENT_WARNING_M: f64 = 0.03;
pub const REFINEMENT_WARNING_DEG: f64 = 0.3;

/// One survey: its report and its points (a bundle's sample or a scan's cloud), in its own input
/// coordinates and units.
pub struct Survey<'a> {
    pub report: &'a Report,
    pub offset: DVec3,
    pub points: &'a [Vec3],
    pub labels: &'a [u8],
    pub instances: &'a [u16],
    /// Per point, the deviation from its plate (NaN off plates); `None`: no depths to read.
    pub deviation: Option<&'a [f32]>,
}

/// A rigid transform from the current survey's coordinates to the previous one's, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rigid {
    pub rotation: DMat3,
    pub translation: DVec3,
}

impl Rigid {
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.rotation * p + self.translation
    }

    pub fn inverse(&self) -> Rigid {
        let r = self.rotation.transpose();
        Rigid {
            rotation: r,
            translation: -(r * self.translation),
        }
    }

    /// The rotation's angle, degrees.
    pub fn angle_deg(&self) -> f64 {
        let m = self.rotation;
        let trace = m.x_axis.x + m.y_axis.y + m.z_axis.z;
        ((trace - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees()
    }
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Alignment {
    /// "datum, refined on the hull plates" or "datum" (the refinement not constrained).
    pub method: String,
    /// The transform from the current survey's input coordinates (metres) to the previous's:
    /// row-major rotation and translation.
    pub rotation: [[f64; 3]; 3],
    pub translation_m: [f64; 3],
    pub rotation_deg: f64,
    /// What the refinement moved beyond the datum's alignment.
    pub refinement_rotation_deg: f64,
    pub refinement_translation_m: f64,
    pub iterations: usize,
    pub converged: bool,
    /// Plate points used, and those within the robust weight's reach at the end.
    pub points: usize,
    pub inliers: usize,
    /// Point-to-plane distances of the inliers after alignment, m.
    pub residual_rms_m: f64,
    pub residual_median_m: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MemberChange {
    /// "webframe:3" in each survey (`null` where that survey did not find it).
    pub previous_id: Option<String>,
    pub current_id: Option<String>,
    /// From the aft bulkhead (webframes) or above the bottom (stringer decks), m.
    pub previous_m: Option<f64>,
    pub current_m: Option<f64>,
    pub moved_m: Option<f64>,
    /// "same", "not found before", "not found now".
    pub status: String,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SpacingChange {
    /// The two members' ids in the current survey.
    pub between: [String; 2],
    pub previous_m: f64,
    pub current_m: f64,
    pub change_m: f64,
    /// Beyond [`SPACING_LOD_M`].
    pub detectable: bool,
}

/// A deformation's change. Statuses: `new` (seen flat before), `grown`, `shrunk`, `unchanged`
/// (no detectable change), `gone` (flat now), `not seen before`, `not seen now` (no points
/// there in that survey).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct DeformationChange {
    pub status: String,
    pub member: String,
    pub surface: Class,
    /// Input coordinates of the current survey (of the previous one for those not seen now).
    pub centre: [f64; 3],
    #[serde(flatten)]
    pub from_datum: FromDatum,
    pub location: String,
    /// Depth in each survey, m, + into the tank: as reported where it reports the deformation,
    /// else read from its points there (`_read`); `null` where it did not see the place.
    pub previous_depth_m: Option<f64>,
    pub current_depth_m: Option<f64>,
    pub previous_read: bool,
    pub current_read: bool,
    pub change_m: Option<f64>,
    /// ± of the change at 95 %: both surveys' ± combined.
    pub change_uncertainty_m: Option<f64>,
    pub limit_m: f64,
    pub exceeds_limit_now: bool,
    /// Reported by a survey; false: an area whose deviation changed beyond both surveys'
    /// detection that neither reports (found cell by cell, its depths read there).
    pub reported: bool,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CoverageChange {
    pub surface: HullSurface,
    pub previous_fraction: f64,
    pub current_fraction: f64,
    pub change: f64,
    /// Holes of the current survey the previous did not have (coverage lost), and the
    /// previous's the current fills (gained).
    pub holes_lost: Vec<HoleInfo>,
    pub holes_gained: Vec<HoleInfo>,
}

#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct ChangeSummary {
    pub deformations_new: usize,
    pub deformations_grown: usize,
    pub deformations_shrunk: usize,
    pub deformations_gone: usize,
    pub deformations_unchanged: usize,
    pub deformations_not_comparable: usize,
    pub spacings_changed: usize,
    pub members_not_matched: usize,
    /// In words, for a report's first line.
    pub text: String,
}

/// change.json (docs/change-format.md).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Change {
    pub tankseg_version: String,
    pub previous: String,
    pub current: String,
    pub alignment: Alignment,
    pub summary: ChangeSummary,
    pub webframes: Vec<MemberChange>,
    pub webframe_spacings: Vec<SpacingChange>,
    pub stringer_decks: Vec<MemberChange>,
    pub stringer_spacings: Vec<SpacingChange>,
    pub deformations: Vec<DeformationChange>,
    pub coverage: Vec<CoverageChange>,
    pub warnings: Vec<String>,
}

/// The structural datum's frame of a survey, metres: origin where the three datum planes meet,
/// axes along the tank (off the aft bulkhead), across and up (off the bottom).
fn datum_frame(r: &Report, which: &str) -> Result<(DMat3, DVec3), String> {
    let scale = r.input.units.metres();
    let plane = |s: HullSurface| -> Result<(DVec3, f64), String> {
        let p = r.hull.get(&s).and_then(|p| p.as_ref()).ok_or_else(|| {
            format!(
                "the {which} survey did not find its {}: the two cannot be aligned by the \
                 structural datum (aft bulkhead, inner side, bottom)",
                s.class().name().to_lowercase()
            )
        })?;
        let n = DVec3::from_slice(&p.plane[..3]);
        Ok((n / n.length(), p.plane[3] * scale / n.length()))
    };
    let (aft, inner, bottom) = (
        plane(HullSurface::AftBulkhead)?,
        plane(HullSurface::InnerSide)?,
        plane(HullSurface::Bottom)?,
    );
    let normals = DMat3::from_cols(aft.0, inner.0, bottom.0).transpose();
    if normals.determinant().abs() < 0.5 {
        return Err(format!(
            "the {which} survey's aft bulkhead, inner side and bottom are not near square to \
             each other: they give no frame to align by"
        ));
    }
    let origin = normals.inverse() * DVec3::new(-aft.1, -inner.1, -bottom.1);
    let up = bottom.0;
    let along = (aft.0 - up * aft.0.dot(up)).normalize();
    let across = up.cross(along);
    Ok((DMat3::from_cols(along, across, up), origin))
}

/// A survey's points in metres, f64.
fn at(s: &Survey, i: usize) -> DVec3 {
    (s.offset + s.points[i].as_dvec3()) * s.report.input.units.metres()
}

fn hull_of(label: u8) -> Option<HullSurface> {
    HullSurface::ALL
        .into_iter()
        .find(|h| h.class().code() == label)
}

/// The plate's inward unit normal in the previous survey (its input coordinates' directions).
fn normal_of(r: &Report, h: HullSurface) -> Option<DVec3> {
    let p = r.hull.get(&h)?.as_ref()?;
    Some(DVec3::from_slice(&p.plane[..3]).normalize())
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    v[mid]
}

/// Aligns `current` to `previous`: by the datum, then point-to-plane ICP on the hull plates.
pub fn align(previous: &Survey, current: &Survey) -> Result<(Rigid, Alignment), String> {
    let (f_prev, o_prev) = datum_frame(previous.report, "previous")?;
    let (f_cur, o_cur) = datum_frame(current.report, "current")?;
    let rotation = f_prev * f_cur.transpose();
    let datum = Rigid {
        rotation,
        translation: o_prev - rotation * o_cur,
    };
    // The previous survey's plate points, about its datum origin (f32 keeps millimetres there).
    let plate_points: Vec<usize> = (0..previous.points.len())
        .filter(|&i| hull_of(previous.labels[i]).is_some())
        .collect();
    let local: Vec<Vec3> = (plate_points.iter())
        .map(|&i| (at(previous, i) - o_prev).as_vec3())
        .collect();
    let normals: Vec<Option<DVec3>> = (0..=255u8)
        .map(|l| hull_of(l).and_then(|h| normal_of(previous.report, h)))
        .collect();
    let current_plates: Vec<usize> = (0..current.points.len())
        .filter(|&i| hull_of(current.labels[i]).is_some())
        .collect();
    let stride = current_plates.len().div_ceil(ICP_POINTS).max(1);
    let sample: Vec<(DVec3, u8)> = (current_plates.iter().step_by(stride))
        .map(|&i| (at(current, i), current.labels[i]))
        .collect();
    let mut report = Alignment {
        method: "datum".into(),
        rotation: [[0.0; 3]; 3],
        translation_m: [0.0; 3],
        rotation_deg: 0.0,
        refinement_rotation_deg: 0.0,
        refinement_translation_m: 0.0,
        iterations: 0,
        converged: false,
        points: sample.len(),
        inliers: 0,
        residual_rms_m: f64::NAN,
        residual_median_m: f64::NAN,
    };
    let mut t = datum;
    if local.len() >= 100 && sample.len() >= 100 {
        let index = NearestIndex::new(&local, 8, 0.5);
        // Residuals and their plate normals at a transform: (point about the origin, n, r).
        let pairs = |t: &Rigid| -> Vec<(DVec3, DVec3, f64)> {
            (sample.par_iter())
                .filter_map(|&(p, label)| {
                    let moved = t.apply(p) - o_prev;
                    let (d2, g) = index.nearest(moved.as_vec3(), ICP_MAX_DISTANCE_M as f32)?;
                    let j = index.order[g] as usize;
                    if (d2 as f64).sqrt() > ICP_MAX_DISTANCE_M
                        || previous.labels[plate_points[j]] != label
                    {
                        return None;
                    }
                    let n = normals[label as usize]?;
                    Some((moved, n, n.dot(moved - local[j].as_dvec3())))
                })
                .collect()
        };
        let mut converged = false;
        let mut iterations = 0;
        let mut ok = true;
        while iterations < ICP_MAX_ITERATIONS {
            iterations += 1;
            let found = pairs(&t);
            if found.len() < 100 {
                ok = false;
                break;
            }
            let sigma = (1.4826 * median(found.iter().map(|f| f.2.abs()).collect())).max(0.002);
            let c = 4.685 * sigma;
            let mut a = nalgebra::Matrix6::<f64>::zeros();
            let mut b = nalgebra::Vector6::<f64>::zeros();
            for &(p, n, r) in &found {
                if r.abs() >= c {
                    continue;
                }
                let w = (1.0 - (r / c).powi(2)).powi(2);
                let pn = p.cross(n);
                let j = nalgebra::Vector6::new(pn.x, pn.y, pn.z, n.x, n.y, n.z);
                a += w * j * j.transpose();
                b += w * r * j;
            }
            let eigen = a.symmetric_eigenvalues();
            let (lo, hi) = (eigen.min(), eigen.max());
            if !(lo > hi * 1e-9) {
                ok = false;
                break;
            }
            let Some(x) = a.cholesky().map(|ch| ch.solve(&(-b))) else {
                ok = false;
                break;
            };
            let omega = DVec3::new(x[0], x[1], x[2]);
            let tau = DVec3::new(x[3], x[4], x[5]);
            let step = match omega.length() {
                0.0 => DMat3::IDENTITY,
                angle => DMat3::from_axis_angle(omega / angle, angle),
            };
            // About the previous datum origin: p' = E (R p + t − o) + τ + o.
            t = Rigid {
                rotation: step * t.rotation,
                translation: step * (t.translation - o_prev) + tau + o_prev,
            };
            if omega.length() < 1e-7 && tau.length() < 1e-6 {
                converged = true;
                break;
            }
        }
        if ok {
            let found = pairs(&t);
            let sigma = (1.4826 * median(found.iter().map(|f| f.2.abs()).collect())).max(0.002);
            let inliers: Vec<f64> = (found.iter())
                .map(|f| f.2)
                .filter(|r| r.abs() < 4.685 * sigma)
                .collect();
            report.method = "datum, refined on the hull plates (point-to-plane ICP)".into();
            report.iterations = iterations;
            report.converged = converged;
            report.inliers = inliers.len();
            report.residual_rms_m =
                (inliers.iter().map(|r| r * r).sum::<f64>() / inliers.len().max(1) as f64).sqrt();
            report.residual_median_m = median(inliers.iter().map(|r| r.abs()).collect());
            let moved = Rigid {
                rotation: t.rotation * datum.rotation.transpose(),
                translation: DVec3::ZERO,
            };
            report.refinement_rotation_deg = moved.angle_deg();
            report.refinement_translation_m = (t.apply(o_cur) - datum.apply(o_cur)).length();
        } else {
            t = datum;
        }
    }
    let r = t.rotation.transpose();
    report.rotation = [
        r.x_axis.to_array(),
        r.y_axis.to_array(),
        r.z_axis.to_array(),
    ];
    report.translation_m = t.translation.to_array();
    report.rotation_deg = t.angle_deg();
    Ok((t, report))
}

/// A depth read in a survey's points at `centre` (its coordinates, metres) on `surface`'s
/// points: the median deviation within [`READ_RADIUS_M`] and its ± at 95 % (the median's
/// standard error); `None` where the survey has too few points there (or no deviations). Which
/// webframe or deck it is need not be said: no two stand within the radius.
fn read_depth(s: &Survey, centre: DVec3, surface: Class) -> Option<(f64, f64)> {
    let dev = s.deviation?;
    let code = surface.code();
    for radius in [READ_RADIUS_M, 2.0 * READ_RADIUS_M] {
        let near: Vec<f64> = (0..s.points.len())
            .into_par_iter()
            .filter(|&i| {
                s.labels[i] == code && dev[i].is_finite() && at(s, i).distance(centre) <= radius
            })
            // Deviations are measured in metres whatever the scan's unit.
            .map(|i| dev[i] as f64)
            .collect();
        if near.len() >= READ_MIN_POINTS {
            let n = near.len() as f64;
            let m = median(near.clone());
            let mad = 1.4826 * median(near.iter().map(|v| (v - m).abs()).collect());
            return Some((m, 1.96 * 1.2533 * mad / n.sqrt()));
        }
    }
    None
}

fn centre_of(d: &DeformationInfo, r: &Report) -> DVec3 {
    DVec3::from_array(d.centre) * r.input.units.metres()
}

/// The status of a depth change: its size against its ±.
fn graded(previous: f64, current: f64, pm: f64) -> &'static str {
    let change = current - previous;
    if change.abs() <= pm {
        "unchanged"
    } else if current.abs() > previous.abs() {
        "grown"
    } else {
        "shrunk"
    }
}

fn deformation_changes(previous: &Survey, current: &Survey, t: &Rigid) -> Vec<DeformationChange> {
    let (rp, rc) = (previous.report, current.report);
    let back = t.inverse();
    // Greedy by distance: each previous deformation to at most one current one.
    let mut candidates = Vec::new();
    for (i, c) in rc.deformations.iter().enumerate() {
        for (j, p) in rp.deformations.iter().enumerate() {
            // Webframes and decks may be numbered otherwise in the two: the place says which.
            if c.surface != p.surface {
                continue;
            }
            let d = t.apply(centre_of(c, rc)).distance(centre_of(p, rp));
            let reach = DEFORMATION_MATCH_M.max(0.5 * c.extent_m[0].max(p.extent_m[0]));
            if d <= reach {
                candidates.push((d, i, j));
            }
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut cur_of, mut prev_of) = (
        vec![None; rc.deformations.len()],
        vec![None; rp.deformations.len()],
    );
    for (_, i, j) in candidates {
        if cur_of[i].is_none() && prev_of[j].is_none() {
            cur_of[i] = Some(j);
            prev_of[j] = Some(i);
        }
    }
    let mut out = Vec::new();
    for (i, c) in rc.deformations.iter().enumerate() {
        let mut change = DeformationChange {
            status: String::new(),
            member: c.member.clone(),
            surface: c.surface,
            centre: c.centre,
            from_datum: c.from_datum.clone(),
            location: c.location.clone(),
            previous_depth_m: None,
            current_depth_m: Some(c.depth_m),
            previous_read: false,
            current_read: false,
            change_m: None,
            change_uncertainty_m: None,
            limit_m: c.limit_m,
            exceeds_limit_now: c.exceeds_limit,
            reported: true,
        };
        match cur_of[i] {
            Some(j) => {
                let p = &rp.deformations[j];
                let pm = p.depth_uncertainty_m.hypot(c.depth_uncertainty_m);
                change.previous_depth_m = Some(p.depth_m);
                change.change_m = Some(c.depth_m - p.depth_m);
                change.change_uncertainty_m = Some(pm);
                change.status = graded(p.depth_m, c.depth_m, pm).into();
            }
            None => match read_depth(previous, t.apply(centre_of(c, rc)), c.surface) {
                None => change.status = "not seen before".into(),
                Some((before, pm_read)) => {
                    let pm = pm_read.hypot(c.depth_uncertainty_m);
                    change.previous_depth_m = Some(before);
                    change.previous_read = true;
                    change.change_m = Some(c.depth_m - before);
                    change.change_uncertainty_m = Some(pm);
                    change.status = if before.abs() < c.threshold_m {
                        "new".into()
                    } else {
                        graded(before, c.depth_m, pm).into()
                    };
                }
            },
        }
        out.push(change);
    }
    for (j, p) in rp.deformations.iter().enumerate() {
        if prev_of[j].is_some() {
            continue;
        }
        let here = back.apply(centre_of(p, rp));
        let mut change = DeformationChange {
            status: String::new(),
            member: p.member.clone(),
            surface: p.surface,
            centre: p.centre,
            from_datum: p.from_datum.clone(),
            location: p.location.clone(),
            previous_depth_m: Some(p.depth_m),
            current_depth_m: None,
            previous_read: false,
            current_read: false,
            change_m: None,
            change_uncertainty_m: None,
            limit_m: p.limit_m,
            exceeds_limit_now: false,
            reported: true,
        };
        match read_depth(current, here, p.surface) {
            None => change.status = "not seen now".into(),
            Some((now, pm_read)) => {
                let pm = pm_read.hypot(p.depth_uncertainty_m);
                change.centre = (here / rc.input.units.metres()).to_array();
                change.current_depth_m = Some(now);
                change.current_read = true;
                change.change_m = Some(now - p.depth_m);
                change.change_uncertainty_m = Some(pm);
                change.status = if now.abs() < p.threshold_m {
                    "gone".into()
                } else {
                    graded(p.depth_m, now, pm).into()
                };
            }
        }
        out.push(change);
    }
    out
}

/// Members matched by their place from the datum (`place`: metres, `None` where unmeasured).
fn member_changes(
    previous: &[(String, Option<f64>)],
    current: &[(String, Option<f64>)],
) -> (Vec<MemberChange>, Vec<Option<usize>>) {
    let mut match_of = vec![None; current.len()];
    let mut taken = vec![false; previous.len()];
    for (i, (_, c)) in current.iter().enumerate() {
        let Some(c) = c else { continue };
        let best = (previous.iter().enumerate())
            .filter(|(j, (_, p))| !taken[*j] && p.is_some_and(|p| (p - c).abs() <= MEMBER_MATCH_M))
            .min_by(|a, b| {
                let d = |x: &Option<f64>| (x.unwrap() - c).abs();
                d(&a.1 .1).total_cmp(&d(&b.1 .1))
            });
        if let Some((j, _)) = best {
            taken[j] = true;
            match_of[i] = Some(j);
        }
    }
    let round = |v: f64| (v * 1000.0).round() / 1000.0 + 0.0;
    let mut out: Vec<MemberChange> = (current.iter().enumerate())
        .map(|(i, (id, c))| {
            let p = match_of[i].map(|j| &previous[j]);
            MemberChange {
                previous_id: p.map(|p| p.0.clone()),
                current_id: Some(id.clone()),
                previous_m: p.and_then(|p| p.1),
                current_m: *c,
                moved_m: p.and_then(|p| Some(round(c.as_ref()? - p.1?))),
                status: if p.is_some() {
                    "same"
                } else {
                    "not found before"
                }
                .into(),
            }
        })
        .collect();
    for (j, p) in previous.iter().enumerate() {
        if !taken[j] {
            out.push(MemberChange {
                previous_id: Some(p.0.clone()),
                current_id: None,
                previous_m: p.1,
                current_m: None,
                moved_m: None,
                status: "not found now".into(),
            });
        }
    }
    (out, match_of)
}

/// Spacing changes between members consecutive in both surveys.
fn spacing_changes(
    current: &[(String, Option<f64>)],
    current_spacings: &[f64],
    previous_spacings: &[f64],
    match_of: &[Option<usize>],
) -> Vec<SpacingChange> {
    (0..current_spacings.len())
        .filter_map(|i| {
            let (a, b) = (match_of.get(i)?.as_ref()?, match_of.get(i + 1)?.as_ref()?);
            (*b == a + 1).then_some(())?;
            let (prev, cur) = (*previous_spacings.get(*a)?, current_spacings[i]);
            let change = cur - prev;
            Some(SpacingChange {
                between: [current[i].0.clone(), current[i + 1].0.clone()],
                previous_m: prev,
                current_m: cur,
                change_m: (change * 10000.0).round() / 10000.0 + 0.0,
                detectable: change.abs() > SPACING_LOD_M,
            })
        })
        .collect()
}

fn coverage_changes(rp: &Report, rc: &Report, t: &Rigid) -> Vec<CoverageChange> {
    let same = |a: &HoleInfo, ra: &Report, b: &HoleInfo, rb: &Report, to_b: &Rigid| {
        let ca = to_b.apply(DVec3::from_array(a.centre) * ra.input.units.metres());
        let cb = DVec3::from_array(b.centre) * rb.input.units.metres();
        a.member == b.member && ca.distance(cb) <= 1.0_f64.max(a.area_m2.max(b.area_m2).sqrt())
    };
    let back = t.inverse();
    HullSurface::ALL
        .into_iter()
        .filter_map(|h| {
            let (p, c) = (rp.coverage.get(&h)?, rc.coverage.get(&h)?);
            let lost = (c.holes.iter())
                .filter(|hc| !p.holes.iter().any(|hp| same(hc, rc, hp, rp, t)))
                .cloned()
                .collect();
            let gained = (p.holes.iter())
                .filter(|hp| !c.holes.iter().any(|hc| same(hp, rp, hc, rc, &back)))
                .cloned()
                .collect();
            Some(CoverageChange {
                surface: h,
                previous_fraction: p.covered_fraction,
                current_fraction: c.covered_fraction,
                change: ((c.covered_fraction - p.covered_fraction) * 1000.0).round() / 1000.0 + 0.0,
                holes_lost: lost,
                holes_gained: gained,
            })
        })
        .collect()
}

/// The side of the cells [`point_changes`] compares the two surveys' deviations in, m: a few
/// times the scanners' spacing, under any deformation a survey reports.
pub const CHANGE_CELL_M: f64 = 0.25;
/// Points a cell needs in each survey for its change to be said.
pub const CHANGE_CELL_MIN_POINTS: u32 = 3;

/// A cell of a plate: its label and its place in the previous survey's coordinates, in
/// [`CHANGE_CELL_M`] steps.
type CellKey = (u8, i64, i64, i64);

/// Deviations of one survey's points in one cell.
#[derive(Clone, Copy, Default)]
struct CellStats {
    sum: f64,
    sum2: f64,
    n: u32,
}

impl CellStats {
    fn add(&mut self, d: f64) {
        self.sum += d;
        self.sum2 += d * d;
        self.n += 1;
    }

    fn mean(&self) -> f64 {
        self.sum / self.n as f64
    }

    /// The mean's variance (the points' spread over their count), its spread floored at
    /// [`AREA_MIN_SPREAD_M`]: a few points that agree by chance prove nothing.
    fn mean_variance(&self) -> f64 {
        let n = self.n as f64;
        let var = ((self.sum2 - self.sum * self.sum / n) / (n - 1.0).max(1.0)).max(0.0);
        var.max(AREA_MIN_SPREAD_M * AREA_MIN_SPREAD_M) / n
    }
}

type Cells = rustc_hash::FxHashMap<CellKey, CellStats>;

/// Both surveys' deviations cell by cell, and each current point's cell (`None` off plates).
struct CellMaps {
    before: Cells,
    now: Cells,
    keys: Vec<Option<CellKey>>,
}

fn cell_maps(previous: &Survey, current: &Survey, t: &Rigid) -> Option<CellMaps> {
    let (dp, dc) = (previous.deviation?, current.deviation?);
    let key = |p: DVec3, label: u8| {
        let c = (p / CHANGE_CELL_M).floor();
        (label, c.x as i64, c.y as i64, c.z as i64)
    };
    let mut before = Cells::default();
    for (i, &d) in dp.iter().enumerate().take(previous.points.len()) {
        if d.is_finite() {
            let k = key(at(previous, i), previous.labels[i]);
            before.entry(k).or_default().add(d as f64);
        }
    }
    let keys: Vec<Option<CellKey>> = (0..current.points.len())
        .into_par_iter()
        .map(|i| {
            dc[i]
                .is_finite()
                .then(|| key(t.apply(at(current, i)), current.labels[i]))
        })
        .collect();
    let mut now = Cells::default();
    for (i, k) in keys.iter().enumerate() {
        if let Some(k) = k {
            now.entry(*k).or_default().add(dc[i] as f64);
        }
    }
    Some(CellMaps { before, now, keys })
}

/// Per point of `current`, how much its plate's deviation changed since `previous` (m, + into
/// the tank), cell by cell: the mean deviation of each survey's points of the same plate in the
/// same cell of the previous survey's coordinates, the current's minus the previous's; NaN where
/// either survey has too few points there, or the point lies on no plate.
pub fn point_changes(previous: &Survey, current: &Survey, t: &Rigid) -> Vec<f32> {
    let Some(m) = cell_maps(previous, current, t) else {
        return vec![f32::NAN; current.points.len()];
    };
    let mean = |c: &Cells, k| {
        c.get(k)
            .filter(|e| e.n >= CHANGE_CELL_MIN_POINTS)
            .map(CellStats::mean)
    };
    m.keys
        .par_iter()
        .map(|k| {
            let k = k.as_ref()?;
            Some((mean(&m.now, k)? - mean(&m.before, k)?) as f32)
        })
        .map(|c| c.unwrap_or(f32::NAN))
        .collect()
}

/// A changed area needs its cells' changes beyond this many times their LoD95 (so that among the
/// tens of thousands of cells of a tank, chance makes none), each of at least
/// [`AREA_MIN_CHANGE_M`], over at least [`AREA_MIN_CELLS`] touching cells of one plate.
pub const AREA_LOD_FACTOR: f64 = 2.0;
pub const AREA_MIN_CHANGE_M: f64 = 0.015;
/// About 0.4 m² of plate: under any deformation worth a report, over any chance cluster.
pub const AREA_MIN_CELLS: usize = 6;
/// Points a cell needs in each survey to be weighed for a changed area.
pub const AREA_MIN_POINTS: u32 = 5;
/// The least spread of a cell's deviations reckoned with, m (a scanner's range noise is more).
pub const AREA_MIN_SPREAD_M: f64 = 0.005;

/// Areas of plate whose deviation changed beyond both surveys' detection where neither survey
/// reports a deformation (M3C2's idea, cell by cell: a survey's own detection may miss a dent the
/// other did not have): each as a deformation change, not reported, its depths read in the
/// cells. `reported`: the deformations compared, their centres in the previous survey's
/// coordinates.
fn changed_areas(
    previous: &Survey,
    current: &Survey,
    t: &Rigid,
    reported: &[(Class, DVec3)],
) -> Vec<DeformationChange> {
    let Some(m) = cell_maps(previous, current, t) else {
        return Vec::new();
    };
    let significant: rustc_hash::FxHashMap<CellKey, (f64, f64, f64)> = (m.now.iter())
        .filter_map(|(k, c)| {
            let p = m.before.get(k)?;
            if c.n < AREA_MIN_POINTS || p.n < AREA_MIN_POINTS {
                return None;
            }
            let delta = c.mean() - p.mean();
            let lod = 1.96 * (c.mean_variance() + p.mean_variance()).sqrt();
            (delta.abs() > AREA_LOD_FACTOR * lod && delta.abs() >= AREA_MIN_CHANGE_M)
                .then_some((*k, (delta, p.mean(), lod)))
        })
        .collect();
    let mut seen = rustc_hash::FxHashSet::default();
    let mut keys: Vec<CellKey> = significant.keys().copied().collect();
    keys.sort();
    let mut out = Vec::new();
    let back = t.inverse();
    for start in keys {
        if !seen.insert(start) {
            continue;
        }
        let sign = significant[&start].0.signum();
        let (mut cluster, mut stack) = (vec![start], vec![start]);
        while let Some((l, x, y, z)) = stack.pop() {
            for (dx, dy, dz) in
                (-1..=1).flat_map(|a| (-1..=1).flat_map(move |b| (-1..=1).map(move |c| (a, b, c))))
            {
                let n = (l, x + dx, y + dy, z + dz);
                if significant.get(&n).is_some_and(|v| v.0.signum() == sign) && seen.insert(n) {
                    cluster.push(n);
                    stack.push(n);
                }
            }
        }
        if cluster.len() < AREA_MIN_CELLS {
            continue;
        }
        let peak = *cluster
            .iter()
            .max_by(|a, b| significant[a].0.abs().total_cmp(&significant[b].0.abs()))
            .expect("a cluster has cells");
        let (delta, before, lod) = significant[&peak];
        let centre_prev =
            (DVec3::new(peak.1 as f64, peak.2 as f64, peak.3 as f64) + 0.5) * CHANGE_CELL_M;
        let Some(surface) = Class::from_code(peak.0) else {
            continue;
        };
        let near_reported = reported
            .iter()
            .any(|(s, c)| *s == surface && c.distance(centre_prev) <= 2.0 * DEFORMATION_MATCH_M);
        if near_reported {
            continue;
        }
        let now = before + delta;
        let centre = back.apply(centre_prev) / current.report.input.units.metres();
        let area_m2 = cluster.len() as f64 * CHANGE_CELL_M * CHANGE_CELL_M;
        let round = |v: f64| (v * 10000.0).round() / 10000.0 + 0.0;
        out.push(DeformationChange {
            status: if before.abs() < AREA_MIN_CHANGE_M {
                "new"
            } else {
                graded(before, now, lod)
            }
            .into(),
            member: String::new(),
            surface,
            centre: centre.to_array(),
            from_datum: from_datum(current.report, centre * current.report.input.units.metres()),
            location: format!(
                "{}, an area of {area_m2:.1} m² that neither survey reports as a deformation",
                surface.name().to_lowercase()
            ),
            previous_depth_m: Some(round(before)),
            current_depth_m: Some(round(now)),
            previous_read: true,
            current_read: true,
            change_m: Some(round(delta)),
            change_uncertainty_m: Some(round(lod)),
            limit_m: 0.0,
            exceeds_limit_now: false,
            reported: false,
        });
    }
    out
}

/// A point's place from a survey's datum planes (metres, its input coordinates): its distance
/// from the aft bulkhead, the inner side and the bottom, each along that plate's normal.
fn from_datum(r: &Report, p: DVec3) -> FromDatum {
    let scale = r.input.units.metres();
    let from = |s: HullSurface| {
        let plane = r.hull.get(&s)?.as_ref()?.plane;
        let n = DVec3::from_slice(&plane[..3]);
        Some((((n.dot(p) + plane[3] * scale) / n.length()) * 1000.0).round() / 1000.0 + 0.0)
    };
    FromDatum {
        x_from_aft_m: from(HullSurface::AftBulkhead),
        y_from_inner_m: from(HullSurface::InnerSide),
        z_from_bottom_m: from(HullSurface::Bottom),
        frame_number: None,
    }
}

/// What changed from `previous` to `current`; `names`: how each is called (file, vessel, date).
pub fn compare(previous: &Survey, current: &Survey, names: (&str, &str)) -> Result<Change, String> {
    compare_aligned(previous, current, names).map(|(change, _)| change)
}

/// [`compare`], and the alignment it found (for [`point_changes`]).
pub fn compare_aligned(
    previous: &Survey,
    current: &Survey,
    names: (&str, &str),
) -> Result<(Change, Rigid), String> {
    let (rp, rc) = (previous.report, current.report);
    if rp.input.side != rc.input.side {
        return Err(format!(
            "the previous survey is of a {} tank and this one of a {} tank: compare two surveys \
             of one tank",
            rp.input.side.name(),
            rc.input.side.name()
        ));
    }
    let (t, alignment) = align(previous, current)?;
    let mut warnings = Vec::new();
    if previous.deviation.is_none() {
        warnings.push(
            "the previous survey carries no per-point deviations (a bundle written before 2.0): \
             deformations it did not report cannot be read there"
                .into(),
        );
    }
    for (r, which) in [(rp, "previous"), (rc, "current")] {
        for s in [
            HullSurface::AftBulkhead,
            HullSurface::InnerSide,
            HullSurface::Bottom,
        ] {
            let doubted = (r.hull.get(&s).and_then(|p| p.as_ref())).filter(|p| {
                p.confidence.value < f64::from(crate::confidence::Confidence::RELIABLE)
            });
            if let Some(p) = doubted {
                warnings.push(format!(
                    "the {which} survey's {} is doubted (confidence {:.2}): the alignment by the \
                     datum and every place measured from it (the members' moved_m) may be off by \
                     as much as that plate is",
                    s.class().name().to_lowercase(),
                    p.confidence.value
                ));
            }
        }
    }
    if alignment.refinement_translation_m > REFINEMENT_WARNING_M
        || alignment.refinement_rotation_deg > REFINEMENT_WARNING_DEG
    {
        warnings.push(format!(
            "the refinement on the hull plates moved the datum's alignment by {:.3} m and {:.2}°: \
             a datum plate of one survey is likely off (not fully seen, or another plate taken \
             for it); the members' places from the datum (moved_m) differ by as much, their \
             spacings do not",
            alignment.refinement_translation_m, alignment.refinement_rotation_deg
        ));
    }
    if alignment.method == "datum" {
        warnings.push(
            "the refinement on the hull plates found too few common points or was not \
             constrained: the surveys are aligned by the datum planes alone"
                .into(),
        );
    }
    let webframes = |r: &Report| -> Vec<(String, Option<f64>)> {
        (r.webframes.iter())
            .map(|w| (w.id.clone(), w.x_from_aft_m))
            .collect()
    };
    let decks = |r: &Report| -> Vec<(String, Option<f64>)> {
        (r.stringer_decks.iter())
            .map(|s| (s.id.clone(), s.z_from_bottom_m))
            .collect()
    };
    let (wc, wp) = (webframes(rc), webframes(rp));
    let (webframe_changes, w_match) = member_changes(&wp, &wc);
    let webframe_spacings =
        spacing_changes(&wc, &rc.webframe_spacings, &rp.webframe_spacings, &w_match);
    let (sc, sp) = (decks(rc), decks(rp));
    let (deck_changes, s_match) = member_changes(&sp, &sc);
    let stringer_spacings =
        spacing_changes(&sc, &rc.stringer_spacings, &rp.stringer_spacings, &s_match);
    let mut deformations = deformation_changes(previous, current, &t);
    let compared: Vec<(Class, DVec3)> = (deformations.iter())
        .map(|d| {
            let scale = match d.status.as_str() {
                "not seen now" => rp.input.units.metres(),
                _ => rc.input.units.metres(),
            };
            let c = DVec3::from_array(d.centre) * scale;
            let in_previous = match d.status.as_str() {
                "not seen now" => c,
                _ => t.apply(c),
            };
            (d.surface, in_previous)
        })
        .collect();
    deformations.extend(changed_areas(previous, current, &t, &compared));
    let coverage = coverage_changes(rp, rc, &t);
    let count = |s: &str| deformations.iter().filter(|d| d.status == s).count();
    let mut summary = ChangeSummary {
        deformations_new: count("new"),
        deformations_grown: count("grown"),
        deformations_shrunk: count("shrunk"),
        deformations_gone: count("gone"),
        deformations_unchanged: count("unchanged"),
        deformations_not_comparable: count("not seen before") + count("not seen now"),
        spacings_changed: (webframe_spacings.iter().chain(&stringer_spacings))
            .filter(|s| s.detectable)
            .count(),
        members_not_matched: (webframe_changes.iter().chain(&deck_changes))
            .filter(|m| m.status != "same")
            .count(),
        text: String::new(),
    };
    let s = &summary;
    let mut said = Vec::new();
    for (n, what) in [
        (s.deformations_new, "new"),
        (s.deformations_grown, "grown"),
        (s.deformations_shrunk, "shrunk"),
        (s.deformations_gone, "gone"),
    ] {
        if n > 0 {
            said.push(format!("{n} {what}"));
        }
    }
    let deformations_said = match said.is_empty() {
        true => "no deformation changed detectably".to_string(),
        false => format!("deformations: {}", said.join(", ")),
    };
    summary.text = format!(
        "{deformations_said}; {} unchanged; {}{}; aligned to {:.1} mm (rms)",
        s.deformations_unchanged,
        match s.spacings_changed {
            0 => "no spacing changed detectably".to_string(),
            n => format!("{n} spacings changed beyond {SPACING_LOD_M} m"),
        },
        match s.deformations_not_comparable {
            0 => String::new(),
            n => format!("; {n} deformations where only one survey saw the plate"),
        },
        alignment.residual_rms_m * 1000.0
    );
    let change = Change {
        tankseg_version: env!("CARGO_PKG_VERSION").into(),
        previous: names.0.into(),
        current: names.1.into(),
        alignment,
        summary,
        webframes: webframe_changes,
        webframe_spacings,
        stringer_decks: deck_changes,
        stringer_spacings,
        deformations,
        coverage,
        warnings,
    };
    Ok((change, t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rigid_transform_and_its_inverse_undo_each_other() {
        let t = Rigid {
            rotation: DMat3::from_axis_angle(DVec3::new(0.2, -0.3, 0.9).normalize(), 0.4),
            translation: DVec3::new(120.0, -4.0, 7.5),
        };
        let p = DVec3::new(3.0, 40.0, -2.0);
        assert!(t.inverse().apply(t.apply(p)).distance(p) < 1e-9);
        assert!((t.angle_deg() - 0.4f64.to_degrees()).abs() < 1e-9);
    }

    #[test]
    fn a_change_within_its_uncertainty_is_no_change() {
        assert_eq!(graded(-0.05, -0.055, 0.01), "unchanged");
        assert_eq!(graded(-0.05, -0.09, 0.01), "grown");
        assert_eq!(graded(-0.09, -0.05, 0.01), "shrunk");
        assert_eq!(graded(0.03, 0.06, 0.01), "grown");
    }

    #[test]
    fn members_match_by_place_and_spacings_compare_where_both_are_consecutive() {
        let m = |v: &[(&str, f64)]| -> Vec<(String, Option<f64>)> {
            v.iter().map(|(i, x)| (i.to_string(), Some(*x))).collect()
        };
        let prev = m(&[("w1", 2.8), ("w2", 7.65), ("w3", 12.5), ("w4", 17.35)]);
        // The current survey misses the second and finds one more at the end.
        let cur = m(&[("w1", 2.801), ("w2", 12.49), ("w3", 17.36), ("w4", 22.2)]);
        let (changes, matched) = member_changes(&prev, &cur);
        assert_eq!(matched, [Some(0), Some(2), Some(3), None]);
        assert_eq!(changes[0].moved_m, Some(0.001));
        assert_eq!(changes[3].status, "not found before");
        assert_eq!(changes[4].previous_id.as_deref(), Some("w2"));
        assert_eq!(changes[4].status, "not found now");
        let spacings = spacing_changes(&cur, &[9.689, 4.87, 4.84], &[4.85, 4.85, 4.85], &matched);
        // Only w2–w3 (previous w3–w4) are consecutive in both.
        assert_eq!(spacings.len(), 1);
        assert_eq!(spacings[0].between, ["w2".to_string(), "w3".to_string()]);
        assert!((spacings[0].change_m - 0.02).abs() < 1e-9 && spacings[0].detectable);
    }
}

//! `report.json`, exactly as ../shared/contracts/segmentation-output.md fixes it.

use crate::{Axis, Class, HullSurface, Side, Units};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Report {
    pub tankseg_version: String,
    pub input: InputInfo,
    pub frame: FrameInfo,
    /// Keys: bottom, deck, outer_side_shell, inner_side, fore_bulkhead, aft_bulkhead, hopper;
    /// `null` when not found (a warning says why).
    pub hull: BTreeMap<HullSurface, Option<PlaneInfo>>,
    pub webframes: Vec<WebframeInfo>,
    pub webframe_spacings: Vec<f64>,
    pub stringer_decks: Vec<StringerInfo>,
    pub stringer_spacings: Vec<f64>,
    /// Each hull plate's stiffeners as members, plate by plate, by number (reports written
    /// before them: none).
    #[serde(default)]
    pub stiffeners: Vec<StiffenerInfo>,
    /// Beyond the limit first, then deepest first (the contract's "Deformations and coverage";
    /// reports written before it read as empty).
    #[serde(default)]
    pub deformations: Vec<DeformationInfo>,
    /// Keyed as `hull`, one entry per surface found.
    #[serde(default)]
    pub coverage: BTreeMap<HullSurface, CoverageInfo>,
    /// Where the scan itself is at fault (a plate scanned as two layers).
    #[serde(default)]
    pub scan_quality: Vec<ScanQualityInfo>,
    /// Members considered and not confirmed: histogram peaks that did not verify, webframes the
    /// others' spacing expects where none was found.
    #[serde(default)]
    pub unconfirmed: Vec<UnconfirmedInfo>,
    /// One row per member (hull surfaces, webframes, stringer decks, stiffeners): where it is from
    /// the datum, what was seen of it, its holes, deformations and confidence
    /// ([`crate::members`]; reports written before it: none).
    #[serde(default)]
    pub members: Vec<MemberInfo>,
    /// The members an ESP Code close-up survey names for this tank, each seen, partly seen or not
    /// (reports written before it: none).
    #[serde(default)]
    pub close_up_survey: Option<CloseUpSurveyInfo>,
    /// Which members each warning is about: one entry per (member, warning), the warning by its
    /// index in `warnings` (reports written before it: none).
    #[serde(default)]
    pub member_warnings: Vec<MemberWarningInfo>,
    /// The ship's frame numbering the positions are also given in, where the user gave it
    /// (drawing values; [`Report::number_frames`]).
    #[serde(default)]
    pub frame_numbering: Option<FrameNumberingInfo>,
    pub warnings: Vec<String>,
    /// Keyed by [`crate::Stage::key`].
    pub timings_ms: BTreeMap<String, f64>,
}

/// The ship's frame numbering, as a drawing gives it: the frame number of the aft-most webframe
/// and the frame spacing (issue 30 §2).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct FrameNumbering {
    pub first_frame: i32,
    pub frame_spacing_m: f64,
}

impl std::str::FromStr for FrameNumbering {
    type Err = String;

    /// "62,0.97" (or "62 0.97", "Fr. 62; 0.97 m"): the first webframe's frame and the spacing.
    fn from_str(text: &str) -> Result<FrameNumbering, String> {
        let words: Vec<&str> = text
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .map(|w| w.trim_start_matches("Fr.").trim_end_matches('m'))
            .filter(|w| !w.is_empty())
            .collect();
        let usage = || {
            format!(
                "'{text}': give the first webframe's frame number and the frame spacing in \
                 metres, e.g. 62,0.97"
            )
        };
        let [first, spacing] = words.as_slice() else {
            return Err(usage());
        };
        let first_frame: i32 = first.parse().map_err(|_| usage())?;
        let frame_spacing_m: f64 = spacing.parse().map_err(|_| usage())?;
        // Ships' frames stand 0.5–1 m apart (some 3.6 m web spacings in frames of 0.9): a
        // spacing outside 0.1–10 m is no frame spacing in metres.
        if !(0.1..=10.0).contains(&frame_spacing_m) {
            return Err(format!(
                "a frame spacing of {frame_spacing_m} m: frames stand 0.1–10 m apart (in metres)"
            ));
        }
        Ok(FrameNumbering {
            first_frame,
            frame_spacing_m,
        })
    }
}

impl FrameNumbering {
    /// "Fr. 64 + 0.35 m" for a position `from_first_m` along the tank from the first webframe:
    /// the frame at or aft of it, and how far fore of that frame it lies, to the centimetre
    /// (within `snap_m` of a frame, that frame alone).
    fn words(&self, from_first_m: f64, snap_m: f64) -> String {
        let s = self.frame_spacing_m;
        let mut n = (from_first_m / s).floor();
        let mut rest = from_first_m - n * s;
        if s - rest < snap_m {
            n += 1.0;
            rest -= s;
        }
        let frame = self.first_frame as i64 + n as i64;
        let cm = (rest * 100.0).round() / 100.0;
        match rest.abs() < snap_m || cm == 0.0 {
            true => format!("Fr. {frame}"),
            false => format!("Fr. {frame} + {cm:.2} m"),
        }
    }

    /// Any position along the tank.
    pub fn position(&self, from_first_m: f64) -> String {
        self.words(from_first_m, 0.005)
    }

    /// A webframe: the frame it stands at, within the 5 cm a scan and a drawing differ by.
    pub fn member(&self, from_first_m: f64) -> String {
        self.words(from_first_m, 0.05)
    }
}

/// What report.json says of the frame numbering it was given.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct FrameNumberingInfo {
    pub first_frame: i32,
    pub frame_spacing_m: f64,
    /// The webframes' median spacing in frames (5.0: a web frame every fifth frame); `null` with
    /// fewer than two webframes.
    pub frames_per_webframe: Option<f64>,
}

impl Report {
    /// Every position along the tank also in the ship's frames (`frame_number`: "Fr. 64" on each
    /// webframe, "Fr. 64 + 0.35 m" on each finding), counted from the aft-most webframe found as
    /// `numbering.first_frame`; `None` clears them. Without that webframe, or without the aft
    /// bulkhead the positions are measured from, there is nothing to count from: said.
    pub fn number_frames(&mut self, numbering: Option<&FrameNumbering>) {
        // Counted in the tank frame from the aft-most webframe: no other plate is needed.
        let first = self.webframes.first().map(|w| w.x);
        let numbered = numbering.zip(first);
        for w in &mut self.webframes {
            w.frame_number = numbered.map(|(n, x0)| n.member(w.x - x0));
        }
        let place = |f: &mut FromDatum, x: f64| {
            f.frame_number = numbered.map(|(n, x0)| n.position(x - x0));
        };
        // A finding on a webframe is at that webframe's frame (its deepest point stands off the
        // plane by its depth: "Fr. 71 + 0.91 m" for a bulge on Fr. 72).
        let webframe_frame: BTreeMap<String, Option<String>> = (self.webframes.iter())
            .map(|w| (w.id.clone(), w.frame_number.clone()))
            .collect();
        for d in &mut self.deformations {
            place(&mut d.from_datum, d.tank_position.x_m);
            if let Some(named) = webframe_frame.get(&d.member) {
                d.from_datum.frame_number = named.clone();
            }
        }
        for d in &mut self.scan_quality {
            place(&mut d.from_datum, d.tank_position.x_m);
        }
        for c in self.coverage.values_mut() {
            for h in &mut c.holes {
                place(&mut h.from_datum, h.tank_position.x_m);
            }
        }
        // Members carry positions from the aft bulkhead: counted from the first webframe's.
        let first_from_aft = self.webframes.first().and_then(|w| w.x_from_aft_m);
        let from_aft = |x: Option<f64>| -> Option<String> {
            let (n, x0) = numbering.zip(first_from_aft)?;
            Some(n.position(x? - x0))
        };
        for m in &mut self.members {
            m.from_datum.frame_number = match webframe_frame.get(&m.id) {
                Some(named) => named.clone(),
                None => from_aft(m.from_datum.x_from_aft_m),
            };
            for u in &mut m.unseen {
                u.from_datum.frame_number = from_aft(u.from_datum.x_from_aft_m);
            }
        }
        let member_frames: BTreeMap<&str, Option<String>> = (self.members.iter())
            .map(|m| (m.id.as_str(), m.from_datum.frame_number.clone()))
            .collect();
        for kind in self.close_up_survey.iter_mut().flat_map(|c| &mut c.kinds) {
            for m in &mut kind.members {
                m.frame_number = match &m.member {
                    Some(id) => member_frames.get(id.as_str()).cloned().flatten(),
                    None => from_aft(m.x_from_aft_m),
                };
            }
        }
        const NO_FRAMES: &str = "frame numbers";
        self.warnings.retain(|w| !w.starts_with(NO_FRAMES));
        let mut spacings: Vec<f64> = self.webframe_spacings.clone();
        spacings.sort_by(f64::total_cmp);
        let median = spacings.get(spacings.len() / 2).copied();
        self.frame_numbering = numbering.map(|n| FrameNumberingInfo {
            first_frame: n.first_frame,
            frame_spacing_m: n.frame_spacing_m,
            frames_per_webframe: median.map(|s| (s / n.frame_spacing_m * 100.0).round() / 100.0),
        });
        let Some(n) = numbering else { return };
        // Counted from the aft-most webframe found, which need not be the tank's.
        let aft_found = self
            .hull
            .get(&HullSurface::AftBulkhead)
            .is_some_and(|p| p.is_some());
        let expected_aft = first.is_some_and(|x0| {
            (self.unconfirmed.iter()).any(|u| u.expected_webframe() && u.x.is_some_and(|x| x < x0))
        });
        if first.is_some() && (!aft_found || expected_aft) {
            let why = match aft_found {
                false => {
                    "the aft bulkhead was not found, so the scan may not reach the tank's \
                          aft end"
                }
                true => {
                    "a webframe is expected aft of it by the others' spacing and was not \
                         found"
                }
            };
            self.warnings.push(format!(
                "{NO_FRAMES} count from the aft-most webframe found (Fr. {}) and {why}: check one \
                 webframe's frame against the drawing",
                n.first_frame
            ));
        }
        if first.is_none() {
            self.warnings.push(format!(
                "{NO_FRAMES} are not given: they count from the aft-most webframe, and none was \
                 found"
            ));
        } else if let Some(s) = median {
            // Web frames stand on frames: a spacing in a fraction of frames is a wrong frame
            // spacing (or a webframe missed).
            let frames = s / n.frame_spacing_m;
            if (frames - frames.round()).abs() > 0.1 || frames.round() < 1.0 {
                self.warnings.push(format!(
                    "{NO_FRAMES} may be wrong: the webframes stand {s:.2} m apart, {frames:.2} \
                     frames of {} m, where web frames stand on frames: check the frame spacing",
                    n.frame_spacing_m
                ));
            }
        }
    }

    /// The deformations graded against `limits` instead (the page's limits inputs), by the
    /// pipeline's own rule, and in its order: beyond the limit first, then the deepest. A
    /// deformation on a surface no limit names keeps its grade.
    pub fn regrade(&mut self, limits: &crate::config::DistortionLimits) {
        use crate::stages::findings::Grade;
        for d in &mut self.deformations {
            let limit_m = as_written(limits.of(d.surface));
            let grade = Grade::of(d.depth_m, d.depth_uncertainty_m, d.cut_off, limit_m);
            d.limit_m = limit_m;
            d.exceeds_limit = grade.exceeds_limit;
            d.verifiable = grade.verifiable;
        }
        self.deformations.sort_by(|a, b| {
            Grade::order((a.exceeds_limit, a.depth_m), (b.exceeds_limit, b.depth_m))
        });
    }

    /// The report's tank frame in a cloud's local coordinates (input minus `offset`).
    pub fn tank_frame(&self, offset: glam::DVec3) -> crate::TankFrame {
        let v = |a: [f64; 3]| glam::DVec3::from(a).as_vec3();
        crate::TankFrame {
            origin: (glam::DVec3::from(self.frame.origin) - offset).as_vec3(),
            x_axis: v(self.frame.x_axis),
            y_axis: v(self.frame.y_axis),
            z_axis: v(self.frame.z_axis),
        }
    }

    /// Every plate the report fitted, with its member, plane in input coordinates: the hull
    /// surfaces found, then the webframes and the stringer decks.
    pub fn plates(&self) -> Vec<(crate::Member, [f64; 4])> {
        use crate::Member;
        let hull = crate::HullSurface::ALL.iter().filter_map(|h| {
            let found = self.hull.get(h)?.as_ref()?;
            Some((Member::hull(h.class()), found.plane))
        });
        let numbered = |class, planes: Vec<[f64; 4]>| {
            planes
                .into_iter()
                .enumerate()
                .map(move |(i, p)| (Member::numbered(class, i), p))
        };
        hull.chain(numbered(
            crate::Class::Webframe,
            self.webframes.iter().map(|w| w.plane).collect(),
        ))
        .chain(numbered(
            crate::Class::StringerDeck,
            self.stringer_decks.iter().map(|d| d.plane).collect(),
        ))
        .collect()
    }

    /// Sets the time a stage took (a front end's own: writing the results).
    pub fn set_time(&mut self, stage: crate::Stage, time: std::time::Duration) {
        self.timings_ms
            .insert(stage.key().to_string(), time.as_secs_f64() * 1000.0);
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct InputInfo {
    pub name: String,
    pub points_read: usize,
    pub points_used: usize,
    pub side: Side,
    /// The points the stages segmented: all of them, or for a scan above the point budget
    /// (`sampled`) an even sample, from whose structures every point was then labelled.
    #[serde(default)]
    pub points_segmented: usize,
    #[serde(default)]
    pub sampled: bool,
    /// How far the scan stood off level and was levelled before the stages, degrees (0: it was
    /// level, within `frame.level_min_tilt_deg`).
    #[serde(default)]
    pub levelled_deg: f64,
    /// The input axis taken as up (`"z"` for a gravity-aligned scan; reports written before it
    /// read as `"z"`).
    #[serde(default = "z_up")]
    pub up: Axis,
    /// The unit the input was in, converted to metres (`"m"`; reports written before it read as
    /// `"m"`).
    #[serde(default = "metres")]
    pub units: Units,
}

fn metres() -> Units {
    Units::Metres
}

fn z_up() -> Axis {
    Axis::Z
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FrameInfo {
    pub origin: [f64; 3],
    pub x_axis: [f64; 3],
    pub y_axis: [f64; 3],
    pub z_axis: [f64; 3],
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PlaneInfo {
    /// `[a, b, c, d]`, unit normal, in input coordinates; hull normals point into the tank.
    pub plane: [f64; 4],
    pub inliers: usize,
    #[serde(default)]
    pub confidence: ConfidenceInfo,
}

/// How far a member can be relied on (`crate::confidence`): below 0.5, not without looking.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ConfidenceInfo {
    pub value: f64,
    pub doubts: Vec<String>,
}

/// Reports written before confidence was assessed carry none: nothing was doubted.
impl Default for ConfidenceInfo {
    fn default() -> ConfidenceInfo {
        ConfidenceInfo {
            value: 1.0,
            doubts: Vec::new(),
        }
    }
}

impl From<&crate::confidence::Confidence> for ConfidenceInfo {
    fn from(c: &crate::confidence::Confidence) -> ConfidenceInfo {
        ConfidenceInfo {
            // Two decimals: the doubts carry the figures.
            value: (c.value as f64 * 100.0).round() / 100.0,
            doubts: c.doubts.clone(),
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct WebframeInfo {
    /// `webframe:N`, N as the labels' instance.
    #[serde(default)]
    pub id: String,
    /// Along `frame.x_axis` from `frame.origin`, m.
    pub x: f64,
    /// Along `frame.x_axis` from the aft bulkhead's plane, m (`null` without it).
    #[serde(default)]
    pub x_from_aft_m: Option<f64>,
    /// The ship's frame it stands at ("Fr. 62"), where the user gave the frame numbering.
    #[serde(default)]
    pub frame_number: Option<String>,
    pub plane: [f64; 4],
    pub inliers: usize,
    #[serde(default)]
    pub confidence: ConfidenceInfo,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StringerInfo {
    /// `stringer_deck:N`, N as the labels' instance.
    #[serde(default)]
    pub id: String,
    /// Along `frame.z_axis` from `frame.origin`, m.
    pub z: f64,
    /// Up from the bottom's plane, m (`null` without it).
    #[serde(default)]
    pub z_from_bottom_m: Option<f64>,
    pub plane: [f64; 4],
    pub inliers: usize,
    #[serde(default)]
    pub confidence: ConfidenceInfo,
}

/// A stiffener on a hull plate (the contract's `stiffeners`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StiffenerInfo {
    /// `stiffener:inner_side:12`.
    pub id: String,
    /// The hull plate it stiffens.
    pub plate: HullSurface,
    /// 1-based, per plate: side walls, hopper and bulkhead horizontals from the bottom up; deck
    /// and bottom longitudinals and bulkhead verticals from the inner side outward.
    pub number: u16,
    /// Its points' `instance` in the labels: 1000 × the plate's label code + number.
    pub instance: u16,
    /// Along the plate's numbering axis from `measured_from`'s plane (from the plate's first
    /// stiffener where that is `null`: the datum plate was not found), m.
    pub position_m: f64,
    pub measured_from: Option<HullSurface>,
    /// To the next stiffener found on the plate (`null` for its last), m.
    pub spacing_to_next_m: Option<f64>,
    /// Web points its position was taken from.
    pub points: usize,
    pub confidence: ConfidenceInfo,
    /// The middle of its traced web (input coordinates) and the unit direction the web runs
    /// there: where the view draws the plate's spacings (absent in reports written before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f64; 3]>,
}

/// A member considered and not confirmed.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct UnconfirmedInfo {
    /// `webframe` or `stringer_deck`.
    pub kind: Class,
    /// Webframes: along `frame.x_axis` from `frame.origin` and from the aft bulkhead, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_from_aft_m: Option<f64>,
    /// Stringer decks: along `frame.z_axis` from `frame.origin` and up from the bottom, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_from_bottom_m: Option<f64>,
    pub why: String,
}

impl UnconfirmedInfo {
    /// A webframe the others' spacing expects and that was not found (not a peak that did not
    /// verify): a webframe unseen.
    pub fn expected_webframe(&self) -> bool {
        self.kind == Class::Webframe && self.why.starts_with(crate::confidence::EXPECTED)
    }
}

/// Where a finding lies from the structure (the contract's datum): along `frame.x_axis` from the
/// aft bulkhead's plane (+ toward the bow), across from the inner side's (+ toward the outer side
/// shell), up from the bottom's; `null` where that plate was not found (a warning says which).
/// Two scans of one tank with other coverage give the same, which positions from the cloud's
/// middle do not.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct FromDatum {
    #[serde(default)]
    pub x_from_aft_m: Option<f64>,
    #[serde(default)]
    pub y_from_inner_m: Option<f64>,
    #[serde(default)]
    pub z_from_bottom_m: Option<f64>,
    /// Along the tank in the ship's frames ("Fr. 64 + 0.35 m"), where the user gave the frame
    /// numbering; else `null`.
    #[serde(default)]
    pub frame_number: Option<String>,
}

/// A position in the tank frame, as `webframes[].x` and `stringer_decks[].z`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct TankPosition {
    pub x_m: f64,
    pub y_m: f64,
    pub z_m: f64,
}

impl TankPosition {
    pub fn of(p: glam::Vec3) -> TankPosition {
        TankPosition {
            x_m: p.x as f64,
            y_m: p.y as f64,
            z_m: p.z as f64,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct DeformationInfo {
    /// The member's id (`inner_side`, `webframe:3`, …); empty in reports written before it.
    #[serde(default)]
    pub member: String,
    /// A hull key, or `webframe` / `stringer_deck`.
    pub surface: Class,
    /// 1-based, for webframes and stringer decks.
    pub instance: Option<u16>,
    /// The deepest point, input coordinates.
    pub centre: [f64; 3],
    /// Signed deviation there from the plate's undeformed shape, + towards the tank's interior.
    pub depth_m: f64,
    pub area_m2: f64,
    pub extent_m: [f64; 2],
    pub tank_position: TankPosition,
    #[serde(flatten)]
    pub from_datum: FromDatum,
    pub location: String,
    pub limit_m: f64,
    /// Beyond the limit at 95 %: |depth_m| − depth_uncertainty_m exceeds limit_m.
    pub exceeds_limit: bool,
    /// Whether the measurement grades it against its limit: false where the limit lies within
    /// depth_m ± depth_uncertainty_m, so neither "exceeded" nor "within" holds at 95 % ("cannot be
    /// verified here"). Reports written before it read as graded.
    #[serde(default = "graded")]
    pub verifiable: bool,
    /// The plate's detection threshold (|deviation| beyond it makes the region), m.
    pub threshold_m: f64,
    /// The plate's 95 % level of detection at the deepest point (M3C2's LoD95: the cell's and the
    /// reference's standard errors and the scan's registration smear), m; the region's cells clear
    /// it. 0 in reports written before it was measured.
    #[serde(default)]
    pub level_of_detection_m: f64,
    /// ± of depth_m at 95 %, m (0 in reports written before it was measured).
    #[serde(default)]
    pub depth_uncertainty_m: f64,
    /// It runs on to where no deformation is read (next to another structure, a deck's end): its
    /// depth is of the part measured, and it may be deeper (false in reports written before it).
    #[serde(default)]
    pub cut_off: bool,
}

fn graded() -> bool {
    true
}

/// A setting as its user wrote it: 0.1 m, not the 0.10000000149 of its f32 widened.
pub fn as_written(limit_m: f32) -> f64 {
    limit_m.to_string().parse().unwrap_or(limit_m as f64)
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CoverageInfo {
    pub covered_fraction: f64,
    /// Largest first.
    pub holes: Vec<HoleInfo>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct HoleInfo {
    /// The member's id (its hull key); empty in reports written before it.
    #[serde(default)]
    pub member: String,
    pub centre: [f64; 3],
    pub area_m2: f64,
    pub tank_position: TankPosition,
    #[serde(flatten)]
    pub from_datum: FromDatum,
    pub location: String,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ScanQualityInfo {
    /// `double_surface`: the plate is scanned as two parallel layers.
    pub kind: String,
    /// The member's id (`inner_side`, `webframe:3`); empty in reports written before it.
    #[serde(default)]
    pub member: String,
    pub surface: Class,
    pub instance: Option<u16>,
    pub centre: [f64; 3],
    pub separation_m: f64,
    pub area_m2: f64,
    pub tank_position: TankPosition,
    #[serde(flatten)]
    pub from_datum: FromDatum,
    pub location: String,
}

/// A warning about a member: the contract's "warnings name their member by `member`" (the
/// `warnings` list stays strings).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MemberWarningInfo {
    pub member: String,
    /// Its index in `warnings`.
    pub warning: usize,
}

/// A member of the tank (the contract's `members`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MemberInfo {
    /// As elsewhere in the report: `inner_side`, `webframe:3`, `stringer_deck:2`,
    /// `stiffener:inner_side:12`.
    pub id: String,
    /// `hull_surface`, `webframe`, `stringer_deck` or `stiffener`.
    pub kind: String,
    /// In words: "inner side", "webframe 3", "inner side L12", "aft bulkhead stiffener 4".
    pub name: String,
    /// The middle of its points (a stiffener's: of its traced web), input coordinates.
    pub centre: [f64; 3],
    /// Where it stands from the datum, on the axes it has a place on (a webframe along the tank,
    /// a stringer deck up, a longitudinal across and up); `null` on the others.
    #[serde(flatten)]
    pub from_datum: FromDatum,
    /// The share of it the scan saw: a hull surface's or stringer deck's covered share of its
    /// outline, a web frame ring's of its run along the plating, a stiffener's traced length
    /// against its plate's best-traced one; `null` where not measured.
    pub seen_fraction: Option<f64>,
    /// Its unscanned holes (a ring's gaps along the plating).
    pub holes: usize,
    pub deformations: usize,
    pub confidence: ConfidenceInfo,
    /// A web frame ring's parts along each hull plate (its deck transverse along the deck, its
    /// bottom transverse along the bottom and hopper).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parts: Vec<RingPartInfo>,
    /// Where it was not seen: a ring's gaps, a stringer deck's holes (a hull surface's are its
    /// `coverage` entry's).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unseen: Vec<UnseenInfo>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RingPartInfo {
    /// The hull plate this part of the ring stands on.
    pub along: HullSurface,
    pub length_m: f64,
    pub seen_fraction: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct UnseenInfo {
    /// Its middle, input coordinates.
    pub centre: [f64; 3],
    #[serde(flatten)]
    pub from_datum: FromDatum,
    /// A ring's gap: its length along the plating, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_m: Option<f64>,
    /// A hole: its area, m².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area_m2: Option<f64>,
    pub location: String,
}

/// The close-up survey's question (ESP Code, IMO Res. A.1049(27), Annex B; IACS Rec. 42 for a
/// remote inspection): of each kind of member it names for a cargo tank, which were seen.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CloseUpSurveyInfo {
    /// Seen from this share of a member seen; not seen below `not_seen_share`.
    pub seen_share: f64,
    pub not_seen_share: f64,
    pub kinds: Vec<CloseUpKindInfo>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CloseUpKindInfo {
    /// `web_frame_ring`, `deck_transverse`, `bottom_transverse`, `transverse_bulkhead`.
    pub kind: String,
    pub name: String,
    pub members: Vec<CloseUpMemberInfo>,
    /// How many of them were seen, of how many the tank has (found, and expected where not).
    pub seen: usize,
    pub of: usize,
    /// What the scan covers of the kind, as the Code's requirements count: `"all"`, `"30 %"`
    /// (at least 30 % of them seen), `"less than 30 %"`, or `"not known"` (none found, or the
    /// scan may stop short of a tank's end: `note` says why).
    pub covers: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CloseUpMemberInfo {
    /// The member's id (`webframe:3`; `null` for one expected and not found).
    pub member: Option<String>,
    pub name: String,
    /// Along the tank from the aft bulkhead, m.
    pub x_from_aft_m: Option<f64>,
    #[serde(default)]
    pub frame_number: Option<String>,
    pub seen_fraction: f64,
    /// `seen`, `partly_seen`, `not_seen`.
    pub status: String,
    /// Where a ring seen as a whole is partly seen because a part of it is not: its least-seen
    /// part along the plating.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub least_seen_part: Option<RingPartInfo>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_numbers_read_and_said_as_a_drawing_gives_them() {
        let n: FrameNumbering = "62,0.97".parse().unwrap();
        assert_eq!(n, "Fr. 62; 0.97 m".parse().unwrap());
        assert_eq!(n.member(4.85), "Fr. 67");
        assert_eq!(n.member(4.85 - 0.03), "Fr. 67");
        assert_eq!(n.member(4.85 + 0.12), "Fr. 67 + 0.12 m");
        // Webframes and findings read alike: the frame at or aft, and how far fore of it.
        assert_eq!(n.member(4.85 - 0.12), "Fr. 66 + 0.85 m");
        assert_eq!(n.position(2.0 * 0.97 + 0.35), "Fr. 64 + 0.35 m");
        assert_eq!(n.position(-0.5), "Fr. 61 + 0.47 m");
        assert_eq!(n.position(0.0), "Fr. 62");
        // 3 mm aft of a frame is that frame, not the one before plus a whole spacing (a
        // helper's hunt: "Fr. 61 + 0.97 m").
        assert_eq!(n.position(-0.003), "Fr. 62");
        assert_eq!(n.position(-0.006), "Fr. 61 + 0.96 m");
        for bad in ["62", "62,0.97,3", "x,0.97", "62,970"] {
            assert!(bad.parse::<FrameNumbering>().is_err(), "{bad}");
        }
        assert!("62,970"
            .parse::<FrameNumbering>()
            .unwrap_err()
            .contains("in metres"));
    }
}

//! What the view shows, derived in one place from a segmented cloud and its report: the tank
//! frame the camera's views look along, the hull planes of the cutaway, the spacing dimensions
//! and the plate outlines. The renderer only draws a scene; nothing here touches WebGL, so it is
//! tested natively.

use crate::dimensions::Spacings;
pub use crate::dimensions::{DimensionKind, DimensionLabel, Showing};
use glam::{DVec3, Vec3};
use tankseg_core::geometry::Plane;
use tankseg_core::member::Member;
use tankseg_core::outline::{self, Outline};
use tankseg_core::{Class, HullSurface, Report, TankFrame};

/// A finding marked in the view: a ring on its plate (local coordinates).
#[derive(Clone, Copy, Debug)]
pub struct Marker {
    pub centre: Vec3,
    /// The plate's unit normal, on the side the camera looks from.
    pub normal: Vec3,
    pub radius_m: f32,
}

/// How far from a finding the camera looks at it, m: close enough to see a 0.3 m dent, and under
/// the next stringer deck up (3.2 m or more apart).
const FOCUS_DISTANCE_M: (f32, f32) = (3.0, 8.0);
/// Segments of the marker's ring.
const MARKER_SEGMENTS: usize = 48;
/// The marker's colour: no class colour is near it.
const MARKER_RGB: [u8; 3] = [255, 40, 220];

/// Overlay lines as the renderer takes them: pairs of points (local) and an RGBA colour per line.
#[derive(Clone, Debug, Default)]
pub struct Lines {
    pub segments: Vec<[Vec3; 2]>,
    pub colours: Vec<[f32; 4]>,
}

impl Lines {
    pub(crate) fn push(&mut self, segment: [Vec3; 2], rgb: [u8; 3], alpha: f32) {
        let [r, g, b] = rgb.map(|c| c as f32 / 255.0);
        self.segments.push(segment);
        self.colours.push([r, g, b, alpha]);
    }
}

/// A segmented cloud with its report, and everything the view derives from them.
pub struct Scene {
    offset: DVec3,
    /// x, y, z per point, relative to `offset`, input order.
    positions: Vec<f32>,
    labels: Vec<u8>,
    instances: Vec<u16>,
    /// Per point, the signed deviation from its plate (m, NaN off plates), where known.
    deviation: Option<Vec<f32>>,
    /// Per point, how much that deviation changed since a previous survey (m, NaN where either
    /// survey did not see the plate), once compared.
    change: Option<Vec<f32>>,
    report: Report,
    frame: TankFrame,
    /// In label order (bottom … hopper), local, normals toward the tank's inside.
    hull_planes: [Option<Plane>; 7],
    outlines: Vec<Outline>,
    spacings: Spacings,
    marker: Option<Marker>,
    /// The member shown alone (its id and member), and the labels drawn then (every other
    /// point [`ISOLATED_AWAY`]).
    isolated: Option<(String, Member, Vec<u8>)>,
}

/// The label code the view draws no point with: every point but the isolated member's, while one
/// is (no class has it).
pub const ISOLATED_AWAY: u8 = 254;

impl Scene {
    /// A scene of `positions` (x, y, z per point, relative to `offset`, the input coordinates of
    /// the local origin), their labels and instances (contract codes) and the report.
    pub fn new(
        positions: Vec<f32>,
        labels: Vec<u8>,
        instances: Vec<u16>,
        offset: DVec3,
        report: Report,
    ) -> Result<Scene, String> {
        let n = labels.len();
        if positions.len() != 3 * n || instances.len() != n {
            return Err("the cloud's arrays do not have matching lengths".into());
        }
        let frame = report.tank_frame(offset);
        let points: &[Vec3] = bytemuck::cast_slice(&positions);
        let outlines = outline::of_report(&report, offset, points, &labels, &instances);
        let hull_planes = HullSurface::ALL.map(|h| {
            let found = report.hull.get(h.key())?.as_ref()?;
            let p = Plane::from_input(found.plane, offset);
            Some(p.oriented_towards_point(frame.origin))
        });
        let spacings = Spacings::of_report(&report, &frame, offset, &outlines, &hull_planes);
        Ok(Scene {
            offset,
            positions,
            labels,
            instances,
            deviation: None,
            change: None,
            report,
            frame,
            hull_planes,
            outlines,
            spacings,
            marker: None,
            isolated: None,
        })
    }

    /// The tank's extent along its own axes (tank coordinates): the 0.5th to 99.5th percentile
    /// of an even sample of the points on each axis, so that a few strays far off do not make the
    /// tank a dot in the views.
    pub fn tank_extent(&self) -> (Vec3, Vec3) {
        const SAMPLE: usize = 200_000;
        let step = (self.points().len() / SAMPLE).max(1);
        let tank: Vec<Vec3> = (self.points().iter().step_by(step))
            .filter(|p| p.is_finite())
            .map(|&p| self.frame.to_tank(p))
            .collect();
        if tank.is_empty() {
            return (Vec3::splat(-1.0), Vec3::splat(1.0));
        }
        let mut lo = Vec3::ZERO;
        let mut hi = Vec3::ZERO;
        for axis in 0..3 {
            let mut v: Vec<f32> = tank.iter().map(|p| p[axis]).collect();
            let at = |v: &mut Vec<f32>, q: f64| {
                let k = ((v.len() - 1) as f64 * q).round() as usize;
                *v.select_nth_unstable_by(k, f32::total_cmp).1
            };
            lo[axis] = at(&mut v, 0.005);
            hi[axis] = at(&mut v, 0.995);
        }
        (lo, hi)
    }

    pub fn offset(&self) -> DVec3 {
        self.offset
    }

    /// x, y, z per point (local), input order.
    pub fn positions(&self) -> &[f32] {
        &self.positions
    }

    pub fn points(&self) -> &[Vec3] {
        bytemuck::cast_slice(&self.positions)
    }

    pub fn labels(&self) -> &[u8] {
        &self.labels
    }

    /// The labels the view draws with: the points', or while a member is isolated, its points'
    /// and [`ISOLATED_AWAY`] for the others.
    pub fn drawn_labels(&self) -> &[u8] {
        self.isolated.as_ref().map_or(&self.labels, |(.., l)| l)
    }

    /// Whether point `k` is the member's (a hull surface's: any point of its class).
    fn is_members(&self, member: Member, k: usize) -> bool {
        self.labels[k] == member.class.code()
            && (member.instance == 0 || self.instances[k] == member.instance)
    }

    /// Shows the member report.json names `id` alone (`None`: every point again); false, and
    /// nothing changed, for an id that names no member with points here.
    pub fn isolate(&mut self, id: Option<&str>) -> bool {
        let Some(id) = id else {
            self.isolated = None;
            return true;
        };
        let Some(member) = Member::from_id(id) else {
            return false;
        };
        let n = self.labels.len();
        if !(0..n).any(|k| self.is_members(member, k)) {
            return false;
        }
        let drawn = (0..n)
            .map(|k| match self.is_members(member, k) {
                true => self.labels[k],
                false => ISOLATED_AWAY,
            })
            .collect();
        self.isolated = Some((id.to_string(), member, drawn));
        true
    }

    /// The camera (position, target, up; local) that sees the whole member report.json names
    /// `id` square from its open side (a stiffener from its plate's): the middle of its points'
    /// extent in the plate (2–98th percentiles: a stray point labelled so does not push the
    /// camera away) filling the view's height (a canvas is as wide or wider). `None` where it has no points here. The finding's mark
    /// goes.
    pub fn frame_member(&mut self, id: &str) -> Option<[Vec3; 3]> {
        let member = Member::from_id(id)?;
        let normal = match member.class {
            Class::Stiffener => self.plate_normal(id.split(':').nth(1)?, 0)?,
            c => self.plate_normal(c.key(), member.instance)?,
        };
        // Across and up the screen, as the camera will look.
        let up = self.up_for(normal);
        let u = normal.cross(up).normalize();
        let v = u.cross(normal);
        let points = self.points();
        let mut on: [Vec<f32>; 3] = Default::default();
        for k in (0..self.labels.len()).filter(|&k| self.is_members(member, k)) {
            let p = points[k];
            for (axis, d) in on.iter_mut().zip([u, v, normal]) {
                axis.push(p.dot(d));
            }
        }
        if on[0].is_empty() {
            return None;
        }
        let [(u0, u1), (v0, v1), (n0, n1)] = on.map(|mut a| {
            a.sort_by(f32::total_cmp);
            let at = |q: f32| a[((a.len() - 1) as f32 * q).round() as usize];
            (at(0.02), at(0.98))
        });
        let centre = u * 0.5 * (u0 + u1) + v * 0.5 * (v0 + v1) + normal * 0.5 * (n0 + n1);
        let half = 0.5 * (u1 - u0).max(v1 - v0);
        let fit = half / (0.5 * crate::camera::FIELD_OF_VIEW_DEG.to_radians()).tan();
        let distance = (1.1 * fit + 0.5 * (n1 - n0)).max(FOCUS_DISTANCE_M.0);
        self.marker = None;
        Some([centre + normal * distance, centre, up])
    }

    /// The id of the member shown alone, if one is.
    pub fn isolated(&self) -> Option<&str> {
        self.isolated.as_ref().map(|(id, ..)| id.as_str())
    }

    fn alone(&self) -> Option<Member> {
        self.isolated.as_ref().map(|&(_, m, _)| m)
    }

    pub fn instances(&self) -> &[u16] {
        &self.instances
    }

    /// Gives the scene its points' deviations (the findings' map, input order).
    pub fn set_deviation(&mut self, deviation: Vec<f32>) -> Result<(), String> {
        self.deviation = Some(self.per_point(deviation, "deviation")?);
        Ok(())
    }

    /// `values` if it holds one per point.
    fn per_point(&self, values: Vec<f32>, what: &str) -> Result<Vec<f32>, String> {
        match values.len() == self.labels.len() {
            true => Ok(values),
            false => Err(format!("the {what} map does not have one value per point")),
        }
    }

    pub fn deviation(&self) -> Option<&[f32]> {
        self.deviation.as_deref()
    }

    /// Gives the scene its points' change since a previous survey (input order).
    pub fn set_change(&mut self, change: Vec<f32>) -> Result<(), String> {
        self.change = Some(self.per_point(change, "change")?);
        Ok(())
    }

    pub fn change(&self) -> Option<&[f32]> {
        self.change.as_deref()
    }

    /// The unit normal of the plate `surface` (a hull key, `webframe` or `stringer_deck`, with its
    /// 1-based `instance`) on the side a camera looks at it from, local: into the tank for a hull
    /// surface, towards the tank's middle for a webframe, up for a stringer deck.
    pub fn plate_normal(&self, surface: &str, instance: u16) -> Option<Vec3> {
        let of_input = |plane: [f64; 4]| Plane::from_input(plane, self.offset);
        let nth = |n: usize| (instance as usize).checked_sub(1).filter(|&i| i < n);
        match Class::from_key(surface)? {
            Class::Webframe => {
                let w = &self.report.webframes[nth(self.report.webframes.len())?];
                Some(
                    of_input(w.plane)
                        .oriented_towards_point(self.frame.origin)
                        .normal,
                )
            }
            Class::StringerDeck => {
                let d = &self.report.stringer_decks[nth(self.report.stringer_decks.len())?];
                let n = of_input(d.plane).normal;
                Some(if n.z < 0.0 { -n } else { n })
            }
            c => Some(self.hull_planes[c.hull_surface()?.index()]?.normal),
        }
    }

    /// Marks the finding on `surface` (see [`Scene::plate_normal`]) at `centre` (input
    /// coordinates) about `radius_m` across, and gives the camera (position, target, up; local)
    /// that looks at it square from the plate's open side; `None` for a plate the report lacks.
    pub fn focus(
        &mut self,
        surface: &str,
        instance: u16,
        centre: DVec3,
        radius_m: f32,
    ) -> Option<[Vec3; 3]> {
        let normal = self.plate_normal(surface, instance)?;
        let centre = (centre - self.offset).as_vec3();
        if !centre.is_finite() {
            return None;
        }
        let radius_m = radius_m.clamp(0.3, 5.0);
        self.marker = Some(Marker {
            centre,
            normal,
            radius_m,
        });
        // The ring a fifth or so of the view's height, with the plate around it.
        let distance = (7.0 * radius_m).clamp(FOCUS_DISTANCE_M.0, FOCUS_DISTANCE_M.1);
        Some([centre + normal * distance, centre, self.up_for(normal)])
    }

    /// The camera's up looking along `-normal`: looking down on a deck or up at one, the bow is
    /// up the screen.
    fn up_for(&self, normal: Vec3) -> Vec3 {
        if normal.dot(self.frame.z_axis).abs() > 0.8 {
            self.frame.x_axis
        } else {
            self.frame.z_axis
        }
    }

    /// Marks a finding in the view (none: no mark).
    pub fn set_marker(&mut self, marker: Option<Marker>) {
        self.marker = marker;
    }

    pub fn marker(&self) -> Option<Marker> {
        self.marker
    }

    pub fn report(&self) -> &Report {
        &self.report
    }

    /// Grades the report's deformations against `limits` (the pipeline's rule, [`Report::regrade`]):
    /// the report shown is the one graded, written to report.json and to a bundle.
    pub fn regrade(&mut self, limits: &tankseg_core::config::DistortionLimits) {
        self.report.regrade(limits);
    }

    /// Positions along the tank in the ship's frames too ([`Report::number_frames`]).
    pub fn number_frames(&mut self, numbering: Option<&tankseg_core::report::FrameNumbering>) {
        self.report.number_frames(numbering);
    }

    /// The tank frame in local coordinates.
    pub fn frame(&self) -> &TankFrame {
        &self.frame
    }

    /// The hull planes in label order, local, normals toward the tank's inside.
    pub fn hull_planes(&self) -> &[Option<Plane>; 7] {
        &self.hull_planes
    }

    pub fn outlines(&self) -> &[Outline] {
        &self.outlines
    }

    pub fn dimension_labels(&self) -> &[DimensionLabel] {
        self.spacings.labels()
    }

    /// Where each dimension label shows: x, y and its opacity, three numbers a label, in the
    /// order of [`Scene::dimension_labels`]. `project` gives a local point's screen position and
    /// whether it is in view; a label out of view, not asked for, or whose dimension is seen
    /// end-on has opacity 0 ([`Showing`]).
    pub fn label_positions(
        &self,
        project: impl Fn(Vec3) -> (f32, f32, bool),
        showing: &Showing,
    ) -> Vec<f32> {
        self.dimension_labels()
            .iter()
            .flat_map(|l| {
                let (x, y, visible) = project(l.anchor);
                let opacity = if visible {
                    self.spacings.label_opacity(l, showing, self.alone())
                } else {
                    0.0
                };
                [x, y, opacity]
            })
            .collect()
    }

    /// A camera (position, target, up; local coordinates) in input coordinates.
    pub fn camera_in_input(&self, [position, target, up]: [Vec3; 3]) -> [DVec3; 3] {
        let o = self.offset;
        [
            o + position.as_dvec3(),
            o + target.as_dvec3(),
            up.as_dvec3(),
        ]
    }

    /// A camera given in input coordinates (a bundle's) in local ones; `None` unless every number
    /// is finite.
    pub fn camera_from_input(&self, [position, target, up]: [DVec3; 3]) -> Option<[Vec3; 3]> {
        let finite = [position, target, up].iter().all(|v| v.is_finite());
        let local = |v: DVec3| (v - self.offset).as_vec3();
        finite.then(|| [local(position), local(target), up.as_vec3()])
    }

    /// How much of the webframe or stringer dimensions shows when the camera looks along
    /// `view_dir` (local): 0 seen end-on, 1 from the side.
    pub fn dimension_opacity(&self, kind: DimensionKind, view_dir: Vec3) -> f32 {
        self.spacings.opacity(kind, view_dir)
    }

    /// The overlay lines as `showing` says: the dimensions (faded end-on; the stiffeners' on
    /// request), the marked finding and the outline of every plate whose class is shown, in its
    /// class colour.
    pub fn lines(&self, showing: &Showing) -> Lines {
        let mut out = Lines::default();
        self.spacings.draw(showing, self.alone(), &mut out);
        if let Some(m) = self.marker {
            // A ring a little off the plate on the camera's side, so the plate does not hide it.
            let (a, b) = m.normal.any_orthonormal_pair();
            let at = |k: usize| {
                let t = k as f32 / MARKER_SEGMENTS as f32 * std::f32::consts::TAU;
                m.centre + m.normal * 0.03 + (a * t.cos() + b * t.sin()) * m.radius_m
            };
            for k in 0..MARKER_SEGMENTS {
                out.push([at(k), at(k + 1)], MARKER_RGB, 1.0);
            }
            let stem = [m.centre, m.centre + m.normal * m.radius_m.max(0.5)];
            out.push(stem, MARKER_RGB, 1.0);
        }
        if showing.outlines {
            let shown = |o: &&Outline| (showing.hidden_mask >> o.member.class.slot()) & 1 == 0;
            for o in self.outlines.iter().filter(shown) {
                for k in 0..4 {
                    let side = [o.corners[k], o.corners[(k + 1) % 4]];
                    out.push(side, o.member.class.colour(), 1.0);
                }
            }
        }
        out
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use tankseg_core::report::{
        FrameInfo, InputInfo, PlaneInfo, StiffenerInfo, StringerInfo, WebframeInfo,
    };
    use tankseg_core::{HullSurface, Side};

    /// A 20 × 10 × 8 m box tank turned 30° about z and shifted far from the origin, two webframes
    /// and two decks along the side walls, and a cloud of points on its decks and webframes.
    pub(crate) fn scene() -> Scene {
        scene_with(&[])
    }

    /// The box tank with longitudinals on its outer side shell at (x, z, number) in the tank
    /// frame, the webs running along the tank (every other one traced the other way).
    fn scene_with(longitudinals: &[(f64, f64, u16)]) -> Scene {
        let offset = DVec3::new(500_000.0, 6_200_000.0, 10.0);
        let origin = offset + DVec3::new(3.0, -2.0, 1.0);
        let (s, c) = 30f64.to_radians().sin_cos();
        let x = DVec3::new(c, s, 0.0);
        let y = DVec3::new(-s, c, 0.0);
        // A plane through the tank-frame point `t` with tank-frame normal `n`, in input
        // coordinates.
        let plane = |n: DVec3, t: DVec3| {
            let world_n = x * n.x + y * n.y + DVec3::Z * n.z;
            let p = origin + x * t.x + y * t.y + DVec3::Z * t.z;
            [world_n.x, world_n.y, world_n.z, -world_n.dot(p)]
        };
        let hull_plane = |n: DVec3, t: DVec3| {
            Some(PlaneInfo {
                plane: plane(n, t),
                inliers: 1000,
                confidence: Default::default(),
            })
        };
        let hull = [
            ("bottom", hull_plane(DVec3::Z, DVec3::new(0.0, 0.0, -4.0))),
            ("deck", hull_plane(-DVec3::Z, DVec3::new(0.0, 0.0, 4.0))),
            (
                "outer_side_shell",
                hull_plane(DVec3::Y, DVec3::new(0.0, -5.0, 0.0)),
            ),
            (
                "inner_side",
                hull_plane(-DVec3::Y, DVec3::new(0.0, 5.0, 0.0)),
            ),
            (
                "fore_bulkhead",
                hull_plane(-DVec3::X, DVec3::new(10.0, 0.0, 0.0)),
            ),
            (
                "aft_bulkhead",
                hull_plane(DVec3::X, DVec3::new(-10.0, 0.0, 0.0)),
            ),
            ("hopper", None),
        ]
        .into_iter()
        .map(|(k, v)| (HullSurface::from_key(k).unwrap(), v))
        .collect();
        let report = Report {
            tankseg_version: "test".into(),
            input: InputInfo {
                name: "box".into(),
                points_read: 0,
                points_used: 0,
                side: Side::Starboard,
                points_segmented: 0,
                sampled: false,
                levelled_deg: 0.0,
                up: tankseg_core::Axis::Z,
                units: tankseg_core::Units::Metres,
            },
            frame: FrameInfo {
                origin: origin.to_array(),
                x_axis: x.to_array(),
                y_axis: y.to_array(),
                z_axis: [0.0, 0.0, 1.0],
            },
            hull,
            webframes: [-2.5, 2.5]
                .map(|wx| WebframeInfo {
                    id: String::new(),
                    x: wx,
                    x_from_aft_m: None,
                    frame_number: None,
                    plane: plane(DVec3::X, DVec3::new(wx, 0.0, 0.0)),
                    inliers: 100,
                    confidence: Default::default(),
                })
                .to_vec(),
            webframe_spacings: vec![5.0],
            stringer_decks: [2.0, -1.0]
                .map(|z| StringerInfo {
                    id: String::new(),
                    z,
                    z_from_bottom_m: None,
                    plane: plane(DVec3::Z, DVec3::new(0.0, 0.0, z)),
                    inliers: 100,
                    confidence: Default::default(),
                })
                .to_vec(),
            stringer_spacings: vec![3.0],
            stiffeners: longitudinals
                .iter()
                .enumerate()
                .map(|(i, &(sx, sz, number))| {
                    let next = longitudinals.get(i + 1);
                    let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                    StiffenerInfo {
                        id: format!("stiffener:outer_side_shell:{number}"),
                        plate: HullSurface::OuterSideShell,
                        number,
                        instance: 3000 + number,
                        position_m: sz + 4.0,
                        measured_from: Some(HullSurface::Bottom),
                        spacing_to_next_m: next.map(|n| n.1 - sz),
                        points: 500,
                        confidence: Default::default(),
                        centre: Some((origin + x * sx + y * -5.0 + DVec3::Z * sz).to_array()),
                        direction: Some((x * sign).to_array()),
                    }
                })
                .collect(),
            deformations: Vec::new(),
            coverage: Default::default(),
            scan_quality: Vec::new(),
            unconfirmed: Vec::new(),
            members: Vec::new(),
            close_up_survey: None,
            member_warnings: Vec::new(),
            frame_numbering: None,
            warnings: vec![],
            timings_ms: Default::default(),
        };
        // Points: each deck 2 m wide along the outer side shell (y from -5 to -3), each webframe
        // across the whole section.
        let frame = report.tank_frame(offset);
        let (mut positions, mut labels, mut instances) = (Vec::new(), Vec::new(), Vec::new());
        let mut push = |t: Vec3, class: Class, instance: u16| {
            positions.extend(frame.to_local(t).to_array());
            labels.push(class.code());
            instances.push(instance);
        };
        for (k, z) in [2.0f32, -1.0].into_iter().enumerate() {
            for i in 0..=40 {
                for j in 0..=4 {
                    let t = Vec3::new(-10.0 + i as f32 * 0.5, -5.0 + j as f32 * 0.5, z);
                    push(t, Class::StringerDeck, k as u16 + 1);
                }
            }
        }
        for (k, wx) in [-2.5f32, 2.5].into_iter().enumerate() {
            for i in 0..=20 {
                for j in 0..=16 {
                    let t = Vec3::new(wx, -5.0 + i as f32 * 0.5, -4.0 + j as f32 * 0.5);
                    push(t, Class::Webframe, k as u16 + 1);
                }
            }
        }
        // With longitudinals, the side shell they stand on and their webs.
        if !longitudinals.is_empty() {
            for i in 0..=40 {
                for j in 0..=16 {
                    let t = Vec3::new(-10.0 + i as f32 * 0.5, -5.0, -4.0 + j as f32 * 0.5);
                    push(t, Class::OuterSideShell, 0);
                }
            }
        }
        for &(_, sz, number) in longitudinals {
            for i in 0..=40 {
                let t = Vec3::new(-10.0 + i as f32 * 0.5, -4.8, sz as f32);
                push(t, Class::Stiffener, 3000 + number);
            }
        }
        Scene::new(positions, labels, instances, offset, report).unwrap()
    }

    /// Looking along `view_dir` from the tank's middle, nothing asked for but the dimensions.
    fn looking(view_dir: Vec3) -> Showing {
        Showing {
            view_dir,
            eye: Vec3::ZERO,
            outlines: false,
            stiffener_spacings: false,
            hidden_mask: 0,
        }
    }

    /// A plate's stiffener spacings: drawn on request, across the stiffeners where their webs'
    /// middles are on average, in front of the plate; each label names the two stiffeners and
    /// shows near the eye only; a number skipped spans the gap; hidden with the plate.
    #[test]
    fn stiffener_spacings_are_drawn_across_their_plate_on_request() {
        let s = scene_with(&[
            (1.0, -2.0, 1),
            (-2.0, -1.2, 2),
            (3.0, -0.4, 3),
            (6.0, 1.2, 5),
        ]);
        let stiffener_labels: Vec<&DimensionLabel> = s
            .dimension_labels()
            .iter()
            .filter(|l| l.kind == DimensionKind::Stiffener)
            .collect();
        let texts: Vec<&str> = stiffener_labels.iter().map(|l| l.text.as_str()).collect();
        assert_eq!(texts, ["L1–L2 0.800 m", "L2–L3 0.800 m", "L3–L5 1.600 m"]);
        assert_eq!(
            stiffener_labels.iter().map(|l| l.index).collect::<Vec<_>>(),
            [0, 1, 2]
        );
        // 0.7 m in front of the plate (y = -5), at the webs' median x (3.0 after 1.0), half-way.
        let anchor = |k: usize| s.frame().to_tank(stiffener_labels[k].anchor);
        assert!(
            (anchor(0) - Vec3::new(3.0, -4.3, -1.6)).length() < 1e-3,
            "{}",
            anchor(0)
        );
        assert!(
            (anchor(2) - Vec3::new(3.0, -4.3, 0.4)).length() < 1e-3,
            "{}",
            anchor(2)
        );
        // From the side (looking at the plate), near: shown; not asked for, far or hidden: not.
        let near = Showing {
            eye: s.frame().to_local(Vec3::new(3.0, 0.0, 0.0)),
            stiffener_spacings: true,
            ..looking(s.frame().direction_to_local(-Vec3::Y))
        };
        let opacity = |showing: &Showing| {
            let at = s.label_positions(|_| (0.0, 0.0, true), showing);
            let labels = s.dimension_labels();
            (0..labels.len())
                .filter(|&k| labels[k].kind == DimensionKind::Stiffener)
                .map(|k| at[3 * k + 2])
                .collect::<Vec<f32>>()
        };
        assert_eq!(opacity(&near), [1.0; 3]);
        let plain = s.lines(&looking(near.view_dir)).segments.len();
        // Four ticks and three lines between them.
        assert_eq!(s.lines(&near).segments.len() - plain, 4 + 3);
        assert_eq!(
            opacity(&Showing {
                stiffener_spacings: false,
                ..near
            }),
            [0.0; 3]
        );
        let far = Showing {
            eye: s.frame().to_local(Vec3::new(3.0, 30.0, 0.0)),
            ..near
        };
        assert_eq!(opacity(&far), [0.0; 3]);
        let plate_hidden = Showing {
            hidden_mask: 1 << Class::OuterSideShell.slot(),
            ..near
        };
        assert_eq!(opacity(&plate_hidden), [0.0; 3]);
        assert_eq!(s.lines(&plate_hidden).segments.len(), plain);
        // Seen end-on (looking up the plate, along the spacings): faded out.
        let up = Showing {
            view_dir: s.frame().z_axis,
            ..near
        };
        assert_eq!(opacity(&up), [0.0; 3]);
        // Shown alone, a member keeps only its own dimensions: its plate's stiffener spacings.
        let mut s = s;
        let count = |s: &Scene, kind: DimensionKind| {
            let at = s.label_positions(|_| (0.0, 0.0, true), &near);
            let labels = s.dimension_labels();
            (0..labels.len())
                .filter(|&k| labels[k].kind == kind && at[3 * k + 2] > 0.0)
                .count()
        };
        assert_eq!(count(&s, DimensionKind::Stringer), 1);
        for (alone, stiffener, stringer) in [
            ("outer_side_shell", 3, 0),
            ("stiffener:outer_side_shell:2", 3, 0),
            ("stringer_deck:1", 0, 1),
        ] {
            s.isolate(Some(alone));
            assert_eq!(s.isolated(), Some(alone), "{alone}");
            let counts = (
                count(&s, DimensionKind::Stiffener),
                count(&s, DimensionKind::Stringer),
            );
            assert_eq!(counts, (stiffener, stringer), "{alone}");
        }
        s.isolate(Some("webframe:1"));
        assert_eq!(
            s.lines(&near).segments.len(),
            3,
            "two ticks and the Δx line"
        );
    }

    #[test]
    fn dimensions_sit_where_the_structure_is() {
        let s = scene();
        let to_tank = |p: Vec3| s.frame().to_tank(p);
        let texts: Vec<&str> = s
            .dimension_labels()
            .iter()
            .map(|l| l.text.as_str())
            .collect();
        assert_eq!(texts, ["Δx1 5.000 m", "Δz1 3.000 m"]);
        // Δx half-way between the webframes, 1 m under the deck, over the centre line.
        let dx = to_tank(s.dimension_labels()[0].anchor);
        assert!((dx - Vec3::new(0.0, 0.0, 3.0)).length() < 1e-3, "{dx}");
        // Δz half-way between the decks, 1 m from the aft bulkhead, over the decks (y = -4).
        let dz = to_tank(s.dimension_labels()[1].anchor);
        assert!((dz - Vec3::new(-9.0, -4.0, 0.5)).length() < 1e-3, "{dz}");
    }

    #[test]
    fn outlines_and_cutaway_planes_come_from_the_report() {
        let s = scene();
        assert_eq!(s.outlines().len(), 4);
        let deck = s
            .outlines()
            .iter()
            .find(|o| o.member.class == Class::StringerDeck && o.member.instance == 1)
            .unwrap();
        for c in deck.corners {
            let t = s.frame().to_tank(c);
            assert!(
                (t.z - 2.0).abs() < 1e-3 && t.y > -5.01 && t.y < -2.99,
                "{t}"
            );
        }
        // Six hull planes, each with the tank's inside on its positive side; no hopper.
        let inside = s.frame().origin;
        for (k, p) in s.hull_planes().iter().enumerate() {
            match p {
                Some(p) => assert!(p.signed_distance(inside) > 3.0, "plane {k}: {p:?}"),
                None => assert_eq!(k, HullSurface::Hopper.index()),
            }
        }
    }

    #[test]
    fn end_on_dimensions_fade_out() {
        let s = scene();
        let x = s.frame().x_axis;
        // Looking down: the Δz dimensions are end-on, the Δx ones seen whole.
        assert_eq!(s.dimension_opacity(DimensionKind::Stringer, -Vec3::Z), 0.0);
        assert_eq!(s.dimension_opacity(DimensionKind::Webframe, -Vec3::Z), 1.0);
        // Looking along the tank: the other way round.
        assert_eq!(s.dimension_opacity(DimensionKind::Webframe, x), 0.0);
        assert_eq!(s.dimension_opacity(DimensionKind::Stringer, x), 1.0);
        // 25° off the tank's axis: half faded.
        let tilted =
            (x * 25f32.to_radians().cos() + Vec3::Z * 25f32.to_radians().sin()).normalize();
        let half = s.dimension_opacity(DimensionKind::Webframe, tilted);
        assert!((half - 0.5).abs() < 0.01, "{half}");
        // End-on lines are not drawn; outlines only when asked for.
        let top = s.lines(&looking(-Vec3::Z));
        assert_eq!(top.segments.len(), 3, "two ticks and one Δx line");
        let outlines = Showing {
            outlines: true,
            ..looking(-Vec3::Z)
        };
        assert_eq!(s.lines(&outlines).segments.len(), 3 + 4 * 4);
        // A hidden class's outlines go with its points.
        let hidden = 1 << s.outlines()[0].member.class.slot();
        let shown = s
            .outlines()
            .iter()
            .filter(|o| o.member.class != s.outlines()[0].member.class)
            .count();
        let without = Showing {
            hidden_mask: hidden,
            ..outlines
        };
        assert_eq!(s.lines(&without).segments.len(), 3 + 4 * shown);
    }

    /// The labels the page places over the view: seen from above, the Δx label on screen and
    /// whole, the Δz one (end-on) faded out; behind the camera, none.
    #[test]
    fn dimension_labels_are_placed_through_the_camera() {
        use crate::camera::{OrbitCamera, View};
        let s = scene();
        let mut camera = OrbitCamera::new(three_d::Viewport::new_at_origo(800, 600));
        let (lo, hi) = crate::bounds(s.positions());
        camera.fit(lo, hi);
        let (tank_lo, tank_hi) = s.tank_extent();
        let f = s.frame();
        camera.set_tank_frame(f.origin, f.x_axis, f.y_axis, tank_lo, tank_hi);
        camera.view(View::Top);
        let [eye, target, _] = camera.state();
        let showing = Showing {
            eye,
            ..looking((target - eye).normalize())
        };
        let at = s.label_positions(|p| camera.project(p), &showing);
        assert_eq!(at.len(), 6);
        let (x, y, opacity) = (at[0], at[1], at[2]);
        assert!(
            (0.0..=800.0).contains(&x) && (0.0..=600.0).contains(&y),
            "{x}, {y}"
        );
        assert_eq!(opacity, 1.0);
        assert_eq!(at[5], 0.0, "Δz end-on from above");
        let hidden = s.label_positions(|_| (0.0, 0.0, false), &looking(Vec3::X));
        assert!(hidden.chunks(3).all(|l| l[2] == 0.0));
    }

    /// A camera in input coordinates (as a bundle carries it) and back is the same camera; one
    /// with a number not finite is refused.
    #[test]
    fn cameras_travel_in_input_coordinates() {
        let s = scene();
        let local = [Vec3::new(1.0, -2.0, 3.0), Vec3::new(0.5, 0.0, 0.0), Vec3::Z];
        let input = s.camera_in_input(local);
        assert_eq!(input[0], s.offset() + DVec3::new(1.0, -2.0, 3.0));
        assert_eq!(input[2], DVec3::Z);
        assert_eq!(s.camera_from_input(input), Some(local));
        assert_eq!(s.camera_from_input([DVec3::NAN, input[1], input[2]]), None);
    }

    #[test]
    fn a_finding_is_seen_square_from_the_open_side_of_its_plate() {
        let mut s = scene();
        let (offset, frame) = (s.offset(), *s.frame());
        let input = |t: Vec3| offset + frame.to_local(t).as_dvec3();
        // On the outer side shell (tank-frame y = -5): the camera inside the tank, in front of it.
        let at = input(Vec3::new(3.0, -5.0, 1.0));
        let [eye, target, up] = s.focus("outer_side_shell", 0, at, 0.6).unwrap();
        let (eye, target) = (s.frame().to_tank(eye), s.frame().to_tank(target));
        assert!(
            (target - Vec3::new(3.0, -5.0, 1.0)).length() < 1e-3,
            "{target}"
        );
        assert!((eye - Vec3::new(3.0, -0.8, 1.0)).length() < 1e-3, "{eye}");
        assert_eq!(up, Vec3::Z);
        let m = s.marker().unwrap();
        assert!((m.radius_m - 0.6).abs() < 1e-6);
        let with = s.lines(&looking(Vec3::Y)).segments.len();
        s.set_marker(None);
        assert_eq!(
            with - s.lines(&looking(Vec3::Y)).segments.len(),
            MARKER_SEGMENTS + 1
        );
        // Stringer deck 2 (z = -1): looked at from above, the bow up the screen.
        let at = input(Vec3::new(0.0, -4.0, -1.0));
        let [eye, _, up] = s.focus("stringer_deck", 2, at, 0.2).unwrap();
        let eye = s.frame().to_tank(eye);
        assert!((eye - Vec3::new(0.0, -4.0, 2.0)).length() < 1e-3, "{eye}");
        assert!((up - s.frame().x_axis).length() < 1e-6);
        // A plate the report does not have: nothing marked.
        s.set_marker(None);
        assert!(s.focus("hopper", 0, at, 1.0).is_none());
        assert!(s.focus("webframe", 3, at, 1.0).is_none());
        assert!(s.focus("webframe", 0, at, 1.0).is_none());
        assert!(s.marker().is_none());
    }

    /// A member isolated: its points alone keep their label, the rest are drawn as none; an id
    /// naming nothing here changes nothing; every point again on asking.
    #[test]
    fn a_member_is_shown_alone() {
        let mut s = scene();
        let webframe_2 =
            |k: usize| s.labels()[k] == Class::Webframe.code() && s.instances()[k] == 2;
        let theirs: Vec<bool> = (0..s.labels().len()).map(webframe_2).collect();
        assert!(s.isolate(Some("webframe:2")));
        assert_eq!(s.isolated(), Some("webframe:2"));
        for (k, &l) in s.drawn_labels().iter().enumerate() {
            let expected = if theirs[k] {
                Class::Webframe.code()
            } else {
                ISOLATED_AWAY
            };
            assert_eq!(l, expected, "point {k}");
        }
        for nothing in [
            "stringer_deck:3",
            "hopper",
            "webframe:x",
            "stiffener:deck:1",
        ] {
            assert!(!s.isolate(Some(nothing)), "{nothing}");
            assert_eq!(s.isolated(), Some("webframe:2"));
        }
        assert!(s.isolate(Some("stringer_deck:1")));
        let deck_points = s
            .drawn_labels()
            .iter()
            .filter(|&&l| l != ISOLATED_AWAY)
            .count();
        assert_eq!(deck_points, 41 * 5);
        assert!(s.isolate(None));
        assert_eq!((s.isolated(), s.drawn_labels()), (None, s.labels()));
    }

    /// A member framed whole: a 10 × 8 m webframe seen square from the tank's middle, its extent
    /// filling the view; a stringer deck from above; nothing for a member without points.
    #[test]
    fn a_member_is_framed_whole() {
        let mut s = scene();
        let to_tank = |s: &Scene, p: Vec3| s.frame().to_tank(p);
        let [eye, target, up] = s.frame_member("webframe:2").unwrap();
        let (eye, target) = (to_tank(&s, eye), to_tank(&s, target));
        assert!(
            (target - Vec3::new(2.5, 0.0, 0.0)).length() < 0.05,
            "{target}"
        );
        // Half its 10 m width over tan(22.5°), and a tenth more.
        let fit = 1.1 * 5.0 / 22.5f32.to_radians().tan();
        assert!(
            (eye - Vec3::new(2.5 - fit, 0.0, 0.0)).length() < 0.3,
            "{eye} vs {fit}"
        );
        assert_eq!(up, s.frame().z_axis);
        assert!(s.marker().is_none());
        let [eye, target, up] = s.frame_member("stringer_deck:2").unwrap();
        let (eye, target) = (to_tank(&s, eye), to_tank(&s, target));
        assert!(
            (target - Vec3::new(0.0, -4.0, -1.0)).length() < 0.05,
            "{target}"
        );
        assert!(
            eye.z > target.z + 10.0 && (eye.x, eye.y) == (target.x, target.y),
            "{eye}"
        );
        assert!((up - s.frame().x_axis).length() < 1e-6);
        for nothing in ["hopper", "webframe:9", "stiffener:deck:1", "deck"] {
            assert!(s.frame_member(nothing).is_none(), "{nothing}");
        }
    }

    /// The tank's extent along its axes: the box's (its webframes span it, its decks run from
    /// -10 to 10 m along), and a stray 200 m off changes nothing.
    #[test]
    fn the_tank_extent_ignores_a_far_stray() {
        let s = scene();
        let (lo, hi) = s.tank_extent();
        assert!(
            (lo.x + 10.0).abs() < 0.6 && (hi.x - 10.0).abs() < 0.6,
            "{lo} – {hi}"
        );
        let mut positions = s.positions().to_vec();
        let far = s.frame().to_local(Vec3::new(200.0, 0.0, 0.0));
        positions[..3].copy_from_slice(&far.to_array());
        let strayed = Scene::new(
            positions,
            s.labels().to_vec(),
            s.instances().to_vec(),
            s.offset(),
            s.report().clone(),
        )
        .unwrap();
        let (lo2, hi2) = strayed.tank_extent();
        assert!(
            (hi2 - hi).length() < 0.6 && (lo2 - lo).length() < 0.6,
            "{lo2} – {hi2}"
        );
    }

    #[test]
    fn mismatched_arrays_are_refused() {
        let s = scene();
        let report = s.report().clone();
        let err = Scene::new(vec![0.0; 5], vec![0; 2], vec![0; 2], DVec3::ZERO, report)
            .err()
            .unwrap();
        assert!(err.contains("matching lengths"), "{err}");
    }
}

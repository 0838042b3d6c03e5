//! What the view shows, derived in one place from a segmented cloud and its report: the tank
//! frame the camera's views look along, the hull planes of the cutaway, the spacing dimensions
//! and the plate outlines. The renderer only draws a scene; nothing here touches WebGL, so it is
//! tested natively.

use glam::{DVec3, Vec3};
use tankseg_core::geometry::Plane;
use tankseg_core::outline::{self, Outline};
use tankseg_core::{Class, HullSurface, Report, TankFrame};

/// Half length of a dimension's end ticks, m.
const TICK_M: f32 = 0.6;
/// Dimensions seen end-on say nothing and pile their labels on one spot: they fade out between
/// these angles between the dimension and the view direction, degrees.
const END_ON_DEG: (f32, f32) = (20.0, 30.0);

/// The two kinds of spacing dimension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DimensionKind {
    /// Δx between consecutive webframes, drawn under the deck along the tank.
    Webframe,
    /// Δz between consecutive stringer decks, drawn up the tank near the aft end.
    Stringer,
}

impl DimensionKind {
    pub const ALL: [DimensionKind; 2] = [DimensionKind::Webframe, DimensionKind::Stringer];

    pub fn key(self) -> &'static str {
        match self {
            DimensionKind::Webframe => "webframe",
            DimensionKind::Stringer => "stringer",
        }
    }

    /// The symbol a spacing of this kind is written with, in the view and the tables.
    pub fn symbol(self) -> &'static str {
        match self {
            DimensionKind::Webframe => "Δx",
            DimensionKind::Stringer => "Δz",
        }
    }

    fn colour(self) -> [u8; 3] {
        match self {
            DimensionKind::Webframe => [255, 255, 255],
            DimensionKind::Stringer => [255, 240, 120],
        }
    }
}

/// One spacing's label: its text and where it sits (local coordinates).
#[derive(Clone, Debug)]
pub struct DimensionLabel {
    pub kind: DimensionKind,
    /// The spacing's index in the report's list.
    pub index: usize,
    pub text: String,
    pub anchor: Vec3,
}

/// The dimensions of one kind: their lines and labels, all along one direction.
#[derive(Clone, Debug)]
struct Dimensions {
    kind: DimensionKind,
    /// Unit direction the dimensions measure along (local coordinates).
    along: Vec3,
    lines: Vec<[Vec3; 2]>,
}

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

/// A segmented cloud with its report, and everything the view derives from them.
pub struct Scene {
    offset: DVec3,
    /// x, y, z per point, relative to `offset`, input order.
    positions: Vec<f32>,
    labels: Vec<u8>,
    instances: Vec<u16>,
    /// Per point, the signed deviation from its plate (m, NaN off plates), where known.
    deviation: Option<Vec<f32>>,
    report: Report,
    frame: TankFrame,
    /// In label order (bottom … hopper), local, normals toward the tank's inside.
    hull_planes: [Option<Plane>; 7],
    outlines: Vec<Outline>,
    dimensions: [Dimensions; 2],
    dimension_labels: Vec<DimensionLabel>,
    marker: Option<Marker>,
}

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
        let (dimensions, dimension_labels) = dimensions(&report, &frame, offset, &outlines);
        Ok(Scene {
            offset,
            positions,
            labels,
            instances,
            deviation: None,
            report,
            frame,
            hull_planes,
            outlines,
            dimensions,
            dimension_labels,
            marker: None,
        })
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

    pub fn instances(&self) -> &[u16] {
        &self.instances
    }

    /// Gives the scene its points' deviations (the findings' map, input order).
    pub fn set_deviation(&mut self, deviation: Vec<f32>) -> Result<(), String> {
        if deviation.len() != self.labels.len() {
            return Err("the deviation map does not have one value per point".into());
        }
        self.deviation = Some(deviation);
        Ok(())
    }

    pub fn deviation(&self) -> Option<&[f32]> {
        self.deviation.as_deref()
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
        // Looking down on a deck or up at one, the bow is up the screen.
        let up = if normal.dot(self.frame.z_axis).abs() > 0.8 {
            self.frame.x_axis
        } else {
            self.frame.z_axis
        };
        Some([centre + normal * distance, centre, up])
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
        &self.dimension_labels
    }

    /// How much of a kind of dimension shows when the camera looks along `view_dir` (local): 0
    /// seen end-on, 1 from the side.
    /// Where each dimension label shows: x, y and its opacity, three numbers a label, in the
    /// order of [`Scene::dimension_labels`]. `project` gives a local point's screen position and
    /// whether it is in view; a label out of view, or whose dimension is seen end-on along
    /// `view_dir`, has opacity 0.
    pub fn label_positions(
        &self,
        project: impl Fn(Vec3) -> (f32, f32, bool),
        view_dir: Vec3,
    ) -> Vec<f32> {
        self.dimension_labels()
            .iter()
            .flat_map(|l| {
                let (x, y, visible) = project(l.anchor);
                let opacity = if visible {
                    self.dimension_opacity(l.kind, view_dir)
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

    pub fn dimension_opacity(&self, kind: DimensionKind, view_dir: Vec3) -> f32 {
        let along = self
            .dimensions
            .iter()
            .find(|d| d.kind == kind)
            .map(|d| d.along);
        let Some(along) = along else { return 0.0 };
        let angle = along
            .dot(view_dir.normalize_or_zero())
            .abs()
            .min(1.0)
            .acos()
            .to_degrees();
        ((angle - END_ON_DEG.0) / (END_ON_DEG.1 - END_ON_DEG.0)).clamp(0.0, 1.0)
    }

    /// The overlay lines seen along `view_dir`: the dimensions (faded end-on) and, with
    /// `outlines`, the outline of every plate whose class is shown (bit `slot` of `hidden_mask`
    /// clear), in its class colour.
    pub fn lines(&self, view_dir: Vec3, outlines: bool, hidden_mask: u32) -> Lines {
        let mut out = Lines::default();
        let rgba = |rgb: [u8; 3], alpha: f32| {
            let [r, g, b] = rgb.map(|c| c as f32 / 255.0);
            [r, g, b, alpha]
        };
        for d in &self.dimensions {
            let alpha = self.dimension_opacity(d.kind, view_dir);
            if alpha > 0.0 {
                out.segments.extend(&d.lines);
                out.colours.extend(std::iter::repeat_n(
                    rgba(d.kind.colour(), alpha),
                    d.lines.len(),
                ));
            }
        }
        if let Some(m) = self.marker {
            // A ring a little off the plate on the camera's side, so the plate does not hide it.
            let (a, b) = m.normal.any_orthonormal_pair();
            let at = |k: usize| {
                let t = k as f32 / MARKER_SEGMENTS as f32 * std::f32::consts::TAU;
                m.centre + m.normal * 0.03 + (a * t.cos() + b * t.sin()) * m.radius_m
            };
            for k in 0..MARKER_SEGMENTS {
                out.segments.push([at(k), at(k + 1)]);
                out.colours.push(rgba(MARKER_RGB, 1.0));
            }
            out.segments
                .push([m.centre, m.centre + m.normal * m.radius_m.max(0.5)]);
            out.colours.push(rgba(MARKER_RGB, 1.0));
        }
        if outlines {
            let shown = |o: &&Outline| (hidden_mask >> o.member.class.slot()) & 1 == 0;
            for o in self.outlines.iter().filter(shown) {
                for k in 0..4 {
                    out.segments.push([o.corners[k], o.corners[(k + 1) % 4]]);
                    out.colours.push(rgba(o.member.class.colour(), 1.0));
                }
            }
        }
        out
    }
}

/// The spacing dimensions of a report (the webframes' Δx and the stringer decks' Δz), placed from
/// the hull planes and the stringer decks' outlines; local coordinates.
fn dimensions(
    report: &Report,
    frame: &TankFrame,
    offset: DVec3,
    outlines: &[Outline],
) -> ([Dimensions; 2], Vec<DimensionLabel>) {
    // Where a hull plane crosses a tank axis through the frame origin (tank frame), if it is
    // found and not nearly parallel to that axis.
    let crossing = |key: &str, axis: usize, fallback: f32| {
        report
            .hull
            .get(key)
            .and_then(|s| s.as_ref())
            .map(|s| frame.plane_to_tank(&Plane::from_input(s.plane, offset)))
            .filter(|p| p.normal[axis].abs() >= 0.3)
            .map_or(fallback, |p| -p.d / p.normal[axis])
    };
    let at = |x: f32, y: f32, z: f32| frame.to_local(Vec3::new(x, y, z));
    let mut labels = Vec::new();

    // Δx along the tank, just under the deck, over the tank's centre line.
    let z_deck = crossing(Class::Deck.key(), 2, 20.0);
    let y_mid = 0.5
        * (crossing(Class::OuterSideShell.key(), 1, 0.0)
            + crossing(Class::InnerSide.key(), 1, 0.0));
    let wf = &report.webframes;
    let z_dim = z_deck - 1.0;
    let xs: Vec<f32> = wf.iter().map(|w| w.x as f32).collect();
    let webframe_lines = chain(
        DimensionKind::Webframe,
        &xs,
        &report.webframe_spacings,
        |x, tick| at(x, y_mid, z_dim + tick),
        &mut labels,
    );

    // Δz up the tank, over the stringer decks (their outlines say where they run), near the aft
    // end.
    let decks = &report.stringer_decks;
    let deck_corners: Vec<f32> = outlines
        .iter()
        .filter(|o| o.member.class == Class::StringerDeck)
        .flat_map(|o| o.corners.map(|c| frame.to_tank(c).y))
        .collect();
    let y_dim = if deck_corners.is_empty() {
        y_mid
    } else {
        deck_corners.iter().sum::<f32>() / deck_corners.len() as f32
    };
    let x_aft = crossing(
        Class::AftBulkhead.key(),
        0,
        wf.first().map_or(0.0, |w| w.x as f32 - 3.0),
    );
    let x_dim = x_aft + 1.0;
    let zs: Vec<f32> = decks.iter().map(|d| d.z as f32).collect();
    let stringer_lines = chain(
        DimensionKind::Stringer,
        &zs,
        &report.stringer_spacings,
        |z, tick| at(x_dim, y_dim + tick, z),
        &mut labels,
    );
    let sets = [
        Dimensions {
            kind: DimensionKind::Webframe,
            along: frame.x_axis,
            lines: webframe_lines,
        },
        Dimensions {
            kind: DimensionKind::Stringer,
            along: frame.z_axis,
            lines: stringer_lines,
        },
    ];
    (sets, labels)
}

/// A chain of dimensions along one axis: a tick across it at each position, and a line and a
/// label between consecutive ones. `at(position, across)` places a point (local coordinates).
fn chain(
    kind: DimensionKind,
    positions: &[f32],
    spacings: &[f64],
    at: impl Fn(f32, f32) -> Vec3,
    labels: &mut Vec<DimensionLabel>,
) -> Vec<[Vec3; 2]> {
    let symbol = kind.symbol();
    let mut lines = Vec::new();
    for (i, &p) in positions.iter().enumerate() {
        lines.push([at(p, -TICK_M), at(p, TICK_M)]);
        if let (Some(&next), Some(s)) = (positions.get(i + 1), spacings.get(i)) {
            lines.push([at(p, 0.0), at(next, 0.0)]);
            labels.push(DimensionLabel {
                kind,
                index: i,
                text: format!("{symbol}{} {s:.2} m", i + 1),
                anchor: at(0.5 * (p + next), 0.0),
            });
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use tankseg_core::report::{FrameInfo, InputInfo, PlaneInfo, StringerInfo, WebframeInfo};
    use tankseg_core::{HullSurface, Side};

    /// A 20 × 10 × 8 m box tank turned 30° about z and shifted far from the origin, two webframes
    /// and two decks along the side walls, and a cloud of points on its decks and webframes.
    fn scene() -> Scene {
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
            stiffeners: Vec::new(),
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
        Scene::new(positions, labels, instances, offset, report).unwrap()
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
        assert_eq!(texts, ["Δx1 5.00 m", "Δz1 3.00 m"]);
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
        let top = s.lines(-Vec3::Z, false, 0);
        assert_eq!(top.segments.len(), 3, "two ticks and one Δx line");
        assert_eq!(s.lines(-Vec3::Z, true, 0).segments.len(), 3 + 4 * 4);
        // A hidden class's outlines go with its points.
        let hidden = 1 << s.outlines()[0].member.class.slot();
        let shown = s
            .outlines()
            .iter()
            .filter(|o| o.member.class != s.outlines()[0].member.class)
            .count();
        assert_eq!(
            s.lines(-Vec3::Z, true, hidden).segments.len(),
            3 + 4 * shown
        );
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
        camera.set_tank_frame(s.frame().origin, s.frame().x_axis, s.frame().y_axis);
        camera.view(View::Top);
        let [eye, target, _] = camera.state();
        let at = s.label_positions(|p| camera.project(p), (target - eye).normalize());
        assert_eq!(at.len(), 6);
        let (x, y, opacity) = (at[0], at[1], at[2]);
        assert!(
            (0.0..=800.0).contains(&x) && (0.0..=600.0).contains(&y),
            "{x}, {y}"
        );
        assert_eq!(opacity, 1.0);
        assert_eq!(at[5], 0.0, "Δz end-on from above");
        let hidden = s.label_positions(|_| (0.0, 0.0, false), Vec3::X);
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
        let with = s.lines(Vec3::Y, false, 0).segments.len();
        s.set_marker(None);
        assert_eq!(
            with - s.lines(Vec3::Y, false, 0).segments.len(),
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

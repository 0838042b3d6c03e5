//! Points picked in the view, for measuring and point notes: the point drawn nearest the camera
//! under the cursor, and what it is in the ship's terms (its coordinates, its place from the
//! structural datum and in the frames, its member, its deviation from the plate). Pure
//! computation on the scene: tested natively.

use crate::scene::{Scene, ISOLATED_AWAY};
use glam::{DVec3, Vec3};
use tankseg_core::datum::{round_mm, Datum};
use tankseg_core::geometry::Plane;
use tankseg_core::member::Member;
use tankseg_core::report::{FrameNumbering, FromDatum};
use tankseg_core::{Class, HullSurface};

/// What the view draws, as far as picking must know: a point picked is one the user sees.
#[derive(Clone, Copy, Debug)]
pub struct Drawn {
    /// The eye (local): the cutaway hides each hull plate it is outside of.
    pub eye: Vec3,
    pub cutaway: bool,
    /// Bit `slot` set: the class is hidden.
    pub hidden_mask: u32,
}

/// A point of the scene, as the user would read it off the drawing.
#[derive(Clone, Debug, PartialEq)]
pub struct PointInfo {
    /// Its index in the scene (input order).
    pub index: usize,
    /// Input coordinates (m).
    pub input: DVec3,
    /// Tank frame (m): x along the tank, y across, z up, from the frame's origin.
    pub tank: Vec3,
    /// From the aft bulkhead, the inner side and the bottom (each `None` where that plate was not
    /// found), and its frame where the drawing's numbering is given.
    pub from_datum: FromDatum,
    /// The member it is on (report.json's id and name), if any.
    pub member: Option<(String, String)>,
    /// Its signed deviation from its plate (m, + into the tank), where it lies on one.
    pub deviation_m: Option<f32>,
}

impl Scene {
    /// The point drawn nearest the camera within `radius_px` of `at` (screen pixels, as `project`
    /// gives a local point's position and whether it is in view); `None` where no point shown is
    /// there. Hidden classes, hull plates cut away and points of other members while one is shown
    /// alone are not drawn, and not picked.
    pub fn pick(
        &self,
        project: impl Fn(Vec3) -> (f32, f32, bool),
        drawn: &Drawn,
        at: [f32; 2],
        radius_px: f32,
    ) -> Option<usize> {
        let cut: Vec<bool> = (self.hull_planes().iter())
            .map(|p| drawn.cutaway && p.is_some_and(|p| p.signed_distance(drawn.eye) < 0.0))
            .collect();
        let shown = |label: u8| {
            if label == ISOLATED_AWAY {
                return false;
            }
            let slot = Class::slot_of_code(label);
            let hull_cut = (1..=HullSurface::ALL.len()).contains(&slot) && cut[slot - 1];
            !hull_cut && (drawn.hidden_mask >> slot) & 1 == 0
        };
        let r2 = radius_px * radius_px;
        let mut best: Option<(f32, usize)> = None;
        for (k, (&p, &label)) in self.points().iter().zip(self.drawn_labels()).enumerate() {
            if !shown(label) {
                continue;
            }
            let (x, y, visible) = project(p);
            let (dx, dy) = (x - at[0], y - at[1]);
            if !visible || dx * dx + dy * dy > r2 {
                continue;
            }
            let depth = (p - drawn.eye).length_squared();
            if best.is_none_or(|(d, _)| depth < d) {
                best = Some((depth, k));
            }
        }
        best.map(|(_, k)| k)
    }

    /// What point `index` is, in the ship's terms; `None` past the cloud's end.
    pub fn point_info(&self, index: usize) -> Option<PointInfo> {
        let local = *self.points().get(index)?;
        let tank = self.frame().to_tank(local);
        let report = self.report();
        let mut from_datum = self.datum().at(tank);
        // Frames are counted from the aft-most webframe, as report.json's are.
        let first = report.webframes.first().and_then(|w| w.x_from_aft_m);
        if let (Some(n), Some(x0), Some(x)) =
            (report.frame_numbering, first, from_datum.x_from_aft_m)
        {
            let numbering = FrameNumbering {
                first_frame: n.first_frame,
                frame_spacing_m: n.frame_spacing_m,
            };
            from_datum.frame_number = Some(numbering.position(x - x0));
        }
        let point = Member {
            class: Class::from_code(self.labels()[index])?,
            instance: self.instances()[index],
        };
        let point = match point.class.hull_surface() {
            Some(_) => Member::hull(point.class),
            None => point,
        };
        let member = (report.members.iter())
            .find(|m| Member::from_id(&m.id) == Some(point))
            .map(|m| (m.id.clone(), m.name.clone()));
        let deviation_m = (self.deviation())
            .map(|d| d[index])
            .filter(|d| d.is_finite());
        Some(PointInfo {
            index,
            input: self.offset() + local.as_dvec3(),
            tank,
            from_datum,
            member,
            deviation_m,
        })
    }

    /// The structural datum of the scene's tank: its aft bulkhead, inner side and bottom, in the
    /// tank frame, as report.json measures from them.
    pub fn datum(&self) -> Datum {
        let f = self.frame();
        // A local plane n·p + d = 0 with p = origin + R t is (Rᵀn)·t + (n·origin + d) = 0.
        let in_tank = |h: HullSurface| {
            let p = self.hull_planes()[h.index()]?;
            let n = p.normal;
            let normal = Vec3::new(n.dot(f.x_axis), n.dot(f.y_axis), n.dot(f.z_axis));
            Some(Plane {
                normal,
                d: n.dot(f.origin) + p.d,
            })
        };
        Datum {
            aft: in_tank(HullSurface::AftBulkhead),
            inner: in_tank(HullSurface::InnerSide),
            bottom: in_tank(HullSurface::Bottom),
            outward: match self.report().input.side {
                tankseg_core::Side::Port => 1.0,
                tankseg_core::Side::Starboard => -1.0,
            },
        }
    }
}

/// A distance between two points picked, and its components along the tank frame's axes (m,
/// rounded to the millimetre as drawings give them).
pub fn components(a: &PointInfo, b: &PointInfo) -> (f64, [f64; 3]) {
    let d = b.tank - a.tank;
    (round_mm(d.length()), [d.x, d.y, d.z].map(round_mm))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::scene;

    /// A camera looking straight down the tank's z from 20 m above the origin: a point's screen
    /// position is its x, y scaled (one pixel a centimetre), every point in view.
    fn from_above(p: Vec3) -> (f32, f32, bool) {
        (p.x * 100.0, p.y * 100.0, true)
    }

    fn drawn() -> Drawn {
        Drawn {
            eye: Vec3::new(0.0, 0.0, 20.0),
            cutaway: false,
            hidden_mask: 0,
        }
    }

    /// Of the points under the cursor, the one nearest the eye; a hidden class is passed over;
    /// nothing under the cursor is none.
    #[test]
    fn the_point_nearest_the_eye_under_the_cursor_is_picked() {
        let mut s = scene();
        let eye = drawn().eye;
        let target = s.points()[7];
        let at = [target.x * 100.0, target.y * 100.0];
        let k = s.pick(from_above, &drawn(), at, 3.0).expect("a point");
        let under: Vec<usize> = (0..s.points().len())
            .filter(|&j| {
                let p = s.points()[j];
                (p.x * 100.0 - at[0]).hypot(p.y * 100.0 - at[1]) <= 3.0
            })
            .collect();
        let nearest = (under.iter().copied())
            .min_by(|&a, &b| {
                let d = |j: usize| (s.points()[j] - eye).length();
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        assert_eq!(k, nearest);
        let slot = Class::slot_of_code(s.labels()[k]);
        let hidden = Drawn {
            hidden_mask: 1 << slot,
            ..drawn()
        };
        if let Some(j) = s.pick(from_above, &hidden, at, 3.0) {
            assert_ne!(Class::slot_of_code(s.labels()[j]), slot);
        }
        assert_eq!(s.pick(from_above, &drawn(), [1e6, 1e6], 3.0), None);
        // A member shown alone: nothing else is picked.
        assert!(s.isolate(Some("webframe:2")));
        if let Some(j) = s.pick(from_above, &drawn(), at, 3.0) {
            assert_eq!(
                (s.labels()[j], s.instances()[j]),
                (Class::Webframe.code(), 2)
            );
        }
    }

    /// A point's coordinates, its place from the datum (the box's aft bulkhead at tank x = -10,
    /// its inner side at y = 5 on a starboard tank, its bottom at z = -4) and its member; two
    /// points' distance and components along the tank.
    #[test]
    fn a_point_is_described_in_the_ships_terms() {
        let s = scene();
        let mut report = s.report().clone();
        report.members.push(tankseg_core::report::MemberInfo {
            id: "webframe:2".into(),
            kind: "webframe".into(),
            name: "webframe 2".into(),
            centre: [0.0; 3],
            from_datum: Default::default(),
            seen_fraction: None,
            holes: 0,
            deformations: 0,
            confidence: Default::default(),
            parts: Vec::new(),
            unseen: Vec::new(),
        });
        let s = Scene::new(
            s.positions().to_vec(),
            s.labels().to_vec(),
            s.instances().to_vec(),
            s.offset(),
            report,
        )
        .unwrap();
        let k = (0..s.labels().len())
            .find(|&k| s.labels()[k] == Class::Webframe.code() && s.instances()[k] == 2)
            .unwrap();
        let info = s.point_info(k).unwrap();
        assert_eq!(info.index, k);
        assert!((info.input - (s.offset() + s.points()[k].as_dvec3())).length() < 1e-9);
        assert_eq!(info.tank, s.frame().to_tank(s.points()[k]));
        assert_eq!(
            info.member,
            Some(("webframe:2".into(), "webframe 2".into()))
        );
        let t = info.tank.as_dvec3();
        let d = &info.from_datum;
        let near = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 0.002);
        assert!(near(d.x_from_aft_m, t.x + 10.0), "{d:?} at {t}");
        assert!(near(d.y_from_inner_m, 5.0 - t.y), "{d:?} at {t}");
        assert!(near(d.z_from_bottom_m, t.z + 4.0), "{d:?} at {t}");
        assert_eq!(info.deviation_m, None);
        let j = (0..s.labels().len()).rev().find(|&j| j != k).unwrap();
        let other = s.point_info(j).unwrap();
        let (d, c) = components(&info, &other);
        let expected = (other.tank - info.tank).length() as f64;
        assert!((d - expected).abs() < 0.001, "{d} vs {expected}");
        assert!((c.iter().map(|v| v * v).sum::<f64>().sqrt() - d).abs() < 0.002);
        assert!(s.point_info(s.labels().len()).is_none());
    }
}

//! The tank's plates: the hull and hopper, the longitudinals and the bulkheads' stiffeners, the
//! ring webframes with their openings, face plates and manholes, the stringer decks.

use super::{Plate, Polygon, Shape, TankLayout, Wall};
use glam::{Vec2, Vec3};
use tankseg_core::tank::Side;
use tankseg_core::Class;

impl TankLayout {
    /// All plates of the tank for a tank on `side`.
    pub fn plates(&self, side: Side) -> Vec<Plate> {
        let s = side.outer_sign();
        let (l, w, h) = (self.length(), self.width_m, self.height_m);
        let (hl, hw) = (l / 2.0, w / 2.0);
        let (x, y, z) = (Vec3::X, Vec3::Y, Vec3::Z);
        // Hull and hopper. Plates are full rectangles: what lies behind the hopper
        // is never seen from inside the tank.
        let mut plates = vec![
            Plate::new(
                Vec3::new(-hl, -hw, 0.0),
                x,
                y,
                Vec2::new(l, w),
                Class::Bottom,
                0,
            ),
            Plate::new(
                Vec3::new(-hl, -hw, h),
                x,
                y,
                Vec2::new(l, w),
                Class::Deck,
                0,
            ),
            Plate::new(
                Vec3::new(-hl, s * hw, 0.0),
                x,
                z,
                Vec2::new(l, h),
                Class::OuterSideShell,
                0,
            ),
            Plate::new(
                Vec3::new(-hl, -s * hw, 0.0),
                x,
                z,
                Vec2::new(l, h),
                Class::InnerSide,
                0,
            ),
            Plate::new(
                Vec3::new(hl, -hw, 0.0),
                y,
                z,
                Vec2::new(w, h),
                Class::ForeBulkhead,
                0,
            ),
            Plate::new(
                Vec3::new(-hl, -hw, 0.0),
                y,
                z,
                Vec2::new(w, h),
                Class::AftBulkhead,
                0,
            ),
        ];
        let hop_bottom = Vec3::new(-hl, s * (hw - self.hopper_width_m), 0.0);
        let hop_top = Vec3::new(-hl, s * hw, self.hopper_height_m);
        let hop_dir = hop_top - hop_bottom;
        plates.push(Plate::new(
            hop_bottom,
            x,
            hop_dir,
            Vec2::new(l, hop_dir.length()),
            Class::Hopper,
            0,
        ));
        // Knuckle shelf where the hopper meets the side shell: horizontal, not a deck.
        let shelf = 0.6;
        let shelf_y = if s > 0.0 { hw - shelf } else { -hw };
        plates.push(Plate::new(
            Vec3::new(-hl, shelf_y, self.hopper_height_m),
            x,
            y,
            Vec2::new(l, shelf),
            Class::Other,
            0,
        ));

        self.longitudinals(side, &mut plates);
        self.ring_frames(side, &mut plates);
        self.stringer_decks(side, &mut plates);
        plates
    }

    /// T-profile longitudinals on every hull plate: a web square to the plate and a flange.
    fn longitudinals(&self, side: Side, plates: &mut Vec<Plate>) {
        let s = side.outer_sign();
        let (l, w, h) = (self.length(), self.width_m, self.height_m);
        let (hl, hw) = (l / 2.0, w / 2.0);
        let (dep, fl, sp) = (
            self.stiffener_depth_m,
            self.stiffener_flange_m,
            self.stiffener_spacing_m,
        );
        let mut t_profile = |root: Vec3, run: Vec3, run_len: f32, inward: Vec3| {
            let across = run.cross(inward).normalize();
            plates.push(Plate::new(
                root,
                run,
                inward,
                Vec2::new(run_len, dep),
                Class::Stiffener,
                0,
            ));
            let f0 = root + inward * dep - across * (fl / 2.0);
            plates.push(Plate::new(
                f0,
                run,
                across,
                Vec2::new(run_len, fl),
                Class::Stiffener,
                0,
            ));
        };
        let steps = |from: f32, to: f32| {
            let n = ((to - from) / sp).floor() as i32;
            (1..=n).map(move |k| from + k as f32 * sp)
        };
        let x0 = Vec3::new(-hl, 0.0, 0.0);
        for zk in steps(self.hopper_height_m, h - 0.4) {
            t_profile(
                x0 + Vec3::new(0.0, s * hw, zk),
                Vec3::X,
                l,
                Vec3::new(0.0, -s, 0.0),
            );
        }
        for zk in steps(0.0, h - 0.4) {
            t_profile(
                x0 + Vec3::new(0.0, -s * hw, zk),
                Vec3::X,
                l,
                Vec3::new(0.0, s, 0.0),
            );
        }
        let bottom_from = -hw + if s < 0.0 { self.hopper_width_m } else { 0.0 };
        let bottom_to = hw - if s > 0.0 { self.hopper_width_m } else { 0.0 };
        for yk in steps(bottom_from, bottom_to - 0.2) {
            t_profile(x0 + Vec3::new(0.0, yk, 0.0), Vec3::X, l, Vec3::Z);
        }
        for yk in steps(-hw, hw - 0.4) {
            t_profile(x0 + Vec3::new(0.0, yk, h), Vec3::X, l, -Vec3::Z);
        }
        let hop_bottom = Vec3::new(-hl, s * (hw - self.hopper_width_m), 0.0);
        let hop_dir = Vec3::new(0.0, s * self.hopper_width_m, self.hopper_height_m);
        let hop_len = hop_dir.length();
        let hop_in = Vec3::new(0.0, -s * self.hopper_height_m, self.hopper_width_m).normalize();
        for t in steps(0.0, hop_len - 0.3) {
            t_profile(hop_bottom + hop_dir / hop_len * t, Vec3::X, l, hop_in);
        }
        for yk in steps(-hw, hw - 0.4) {
            t_profile(Vec3::new(hl, yk, 0.0), Vec3::Z, h, -Vec3::X);
            t_profile(Vec3::new(-hl, yk, 0.0), Vec3::Z, h, Vec3::X);
        }
    }

    /// The opening of a ring frame, as a convex polygon in the frame's (y + w/2, z) coordinates.
    pub(super) fn ring_opening(&self, side: Side) -> Polygon {
        let s = side.outer_sign();
        let (w, h) = (self.width_m, self.height_m);
        let hw = w / 2.0;
        let d = self.ring_depth_m;
        let (db, hh, hwid) = (
            self.bottom_transverse_depth_m,
            self.hopper_height_m,
            self.hopper_width_m,
        );
        // In (y, z) for a starboard tank (hopper at −y); mirrored for port.
        let knee = Vec2::new(-hw + hwid, 0.0);
        let n_h = Vec2::new(hh, hwid).normalize();
        let y_at_bottom = knee.x + (d - n_h.y * db) / n_h.x;
        let z_at_side = (d - n_h.x * (-hw + d - knee.x)) / n_h.y;
        let mut pts = vec![
            Vec2::new(-hw + d, h - d),
            Vec2::new(hw - d, h - d),
            Vec2::new(hw - d, db),
            Vec2::new(y_at_bottom.max(-hw + d), db),
            Vec2::new(-hw + d, z_at_side.max(db)),
        ];
        for p in &mut pts {
            if s > 0.0 {
                p.x = -p.x;
            }
            p.x += hw;
        }
        Polygon(pts)
    }

    /// Ring webframes: a transverse plate with a large central opening and manholes, and a face plate
    /// along the opening's edge. Brackets under the stringer decks between the frames.
    fn ring_frames(&self, side: Side, plates: &mut Vec<Plate>) {
        let (w, h) = (self.width_m, self.height_m);
        let hw = w / 2.0;
        let opening = self.ring_opening(side);
        let d = self.ring_depth_m;
        let manholes = [
            Polygon::ellipse(Vec2::new(d / 2.0, h * 0.55), Vec2::new(0.3, 0.4)),
            Polygon::ellipse(Vec2::new(w - d / 2.0, h * 0.55), Vec2::new(0.3, 0.4)),
            Polygon::ellipse(
                Vec2::new(w * 0.5, self.bottom_transverse_depth_m * 0.45),
                Vec2::new(0.4, 0.3),
            ),
            Polygon::ellipse(
                Vec2::new(w * 0.3, self.bottom_transverse_depth_m * 0.45),
                Vec2::new(0.4, 0.3),
            ),
        ];
        let xs = self.webframe_x();
        for (i, &xw) in xs.iter().enumerate() {
            let inst = i as u16 + 1;
            let mut holes = vec![opening.clone()];
            holes.extend(manholes.iter().cloned());
            plates.push(
                Plate::new(
                    Vec3::new(xw, -hw, 0.0),
                    Vec3::Y,
                    Vec3::Z,
                    Vec2::new(w, h),
                    Class::Webframe,
                    inst,
                )
                .with_holes(holes),
            );
            let fw = self.face_plate_width_m;
            let n = opening.0.len();
            for k in 0..n {
                let (a, b) = (opening.0[k], opening.0[(k + 1) % n]);
                let start = Vec3::new(xw - fw / 2.0, a.x - hw, a.y);
                let edge = Vec3::new(0.0, b.x - a.x, b.y - a.y);
                plates.push(Plate::new(
                    start,
                    edge,
                    Vec3::X,
                    Vec2::new(edge.length(), fw),
                    Class::Webframe,
                    inst,
                ));
            }
        }
        // Brackets: triangular vertical plates under each stringer deck, half-way between webframes.
        let mut bays: Vec<f32> = xs.windows(2).map(|p| 0.5 * (p[0] + p[1])).collect();
        if xs.len() < 2 {
            bays.push(0.0);
        }
        let s = side.outer_sign();
        for (wall, sign) in [(Wall::Outer, s), (Wall::Inner, -s)] {
            for &zk in self.deck_heights_on(wall) {
                for &xb in &bays {
                    let wall = sign;
                    let root = Vec3::new(xb, wall * hw, zk);
                    let out = Vec3::new(0.0, -wall, 0.0);
                    let mut p = Plate::new(
                        root,
                        out,
                        -Vec3::Z,
                        Vec2::new(self.stringer_width_m * 0.7, 1.2),
                        Class::Other,
                        0,
                    );
                    p.shape = Shape::Triangle;
                    plates.push(p);
                }
            }
        }
    }

    /// Stringer decks along their walls, with access openings and a face plate on the free edge.
    fn stringer_decks(&self, side: Side, plates: &mut Vec<Plate>) {
        let s = side.outer_sign();
        let l = self.length();
        let (hl, hw) = (l / 2.0, self.width_m / 2.0);
        let (sw, fw) = (self.stringer_width_m, self.face_plate_width_m);
        // Access openings every 3.7 m along a deck of the given length, a third of the way out.
        let openings = |length: f32| -> Vec<Polygon> {
            let mut v = Vec::new();
            let mut a = 1.6;
            while a + 1.2 < length {
                v.push(Polygon::rect(a, sw * 0.35, a + 1.2, sw * 0.35 + 0.6));
                a += 3.7;
            }
            v
        };
        // A deck from `root` along `run` (its wall) for `length`, reaching out along `out`.
        let mut deck = |root: Vec3, run: Vec3, out: Vec3, length: f32, z: f32| {
            let instance = self.deck_instance(z);
            let root = root + Vec3::Z * z;
            plates.push(
                Plate::new(
                    root,
                    run,
                    out,
                    Vec2::new(length, sw),
                    Class::StringerDeck,
                    instance,
                )
                .with_holes(openings(length)),
            );
            plates.push(Plate::new(
                root + out * sw - Vec3::Z * (fw / 2.0),
                run,
                Vec3::Z,
                Vec2::new(length, fw),
                Class::StringerDeck,
                instance,
            ));
        };
        for (wall, y) in [(Wall::Outer, s * hw), (Wall::Inner, -s * hw)] {
            for &z in self.deck_heights_on(wall) {
                let out = Vec3::new(0.0, -y.signum(), 0.0);
                deck(Vec3::new(-hl, y, 0.0), Vec3::X, out, l, z);
            }
        }
        for &z in self.deck_heights_on(Wall::Bulkheads) {
            deck(Vec3::new(-hl, -hw, 0.0), Vec3::Y, Vec3::X, self.width_m, z);
            deck(Vec3::new(hl, -hw, 0.0), Vec3::Y, -Vec3::X, self.width_m, z);
        }
    }
}

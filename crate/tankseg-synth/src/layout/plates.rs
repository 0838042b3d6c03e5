//! The tank's plates: the hull and hopper, the longitudinals and the bulkheads' stiffeners, the
//! ring webframes with their openings, face plates and manholes, the stringer decks.

use super::{Plate, Polygon, Shape, StiffenerRoot, TankLayout, Wall};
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

    /// T-profile longitudinals on every hull plate: a web square to the plate and a flange, both
    /// labelled with the stiffener's instance (the contract's 1000 × plate code + number).
    fn longitudinals(&self, side: Side, plates: &mut Vec<Plate>) {
        let (dep, fl) = (self.stiffener_depth_m, self.stiffener_flange_m);
        for st in self.stiffeners(side) {
            let instance = 1000 * st.plate.code() as u16 + st.number;
            let across = st.run.cross(st.inward).normalize();
            plates.push(Plate::new(
                st.root,
                st.run,
                st.inward,
                Vec2::new(st.run_len_m, dep),
                Class::Stiffener,
                instance,
            ));
            let f0 = st.root + st.inward * dep - across * (fl / 2.0);
            plates.push(Plate::new(
                f0,
                st.run,
                across,
                Vec2::new(st.run_len_m, fl),
                Class::Stiffener,
                instance,
            ));
        }
    }

    /// Every stiffener of the tank on `side`, numbered per plate as the contract numbers them: side
    /// walls and hopper from the bottom up, deck, bottom and the bulkheads' verticals from the inner
    /// side outward.
    pub fn stiffeners(&self, side: Side) -> Vec<StiffenerRoot> {
        let s = side.outer_sign();
        let (l, w, h) = (self.length(), self.width_m, self.height_m);
        let (hl, hw) = (l / 2.0, w / 2.0);
        let sp = self.stiffener_spacing_m;
        let steps = |from: f32, to: f32| {
            let n = ((to - from) / sp).floor() as i32;
            (1..=n).map(move |k| from + k as f32 * sp)
        };
        let mut out = Vec::new();
        let mut plate = |class: Class, roots: Vec<(Vec3, f32)>, run: Vec3, run_len_m, inward| {
            let mut roots = roots;
            roots.sort_by(|a, b| a.1.total_cmp(&b.1));
            for (k, (root, position_m)) in roots.into_iter().enumerate() {
                out.push(StiffenerRoot {
                    plate: class,
                    number: k as u16 + 1,
                    root,
                    run,
                    run_len_m,
                    inward,
                    position_m,
                });
            }
        };
        // Across from the inner side (at y = −s·hw), + toward the outer side shell.
        let from_inner = |y: f32| s * y + hw;
        let x0 = Vec3::new(-hl, 0.0, 0.0);
        let wall = |y: f32, from: f32| -> Vec<(Vec3, f32)> {
            steps(from, h - 0.4)
                .map(|z| (x0 + Vec3::new(0.0, y, z), z))
                .collect()
        };
        plate(
            Class::OuterSideShell,
            wall(s * hw, self.hopper_height_m),
            Vec3::X,
            l,
            Vec3::new(0.0, -s, 0.0),
        );
        plate(
            Class::InnerSide,
            wall(-s * hw, 0.0),
            Vec3::X,
            l,
            Vec3::new(0.0, s, 0.0),
        );
        let bottom_from = -hw + if s < 0.0 { self.hopper_width_m } else { 0.0 };
        let bottom_to = hw - if s > 0.0 { self.hopper_width_m } else { 0.0 };
        let across = |from: f32, to: f32, z: f32| -> Vec<(Vec3, f32)> {
            steps(from, to)
                .map(|y| (x0 + Vec3::new(0.0, y, z), from_inner(y)))
                .collect()
        };
        plate(
            Class::Bottom,
            across(bottom_from, bottom_to - 0.2, 0.0),
            Vec3::X,
            l,
            Vec3::Z,
        );
        plate(Class::Deck, across(-hw, hw - 0.4, h), Vec3::X, l, -Vec3::Z);
        let hop_bottom = Vec3::new(-hl, s * (hw - self.hopper_width_m), 0.0);
        let hop_dir = Vec3::new(0.0, s * self.hopper_width_m, self.hopper_height_m);
        let hop_len = hop_dir.length();
        let hop_in = Vec3::new(0.0, -s * self.hopper_height_m, self.hopper_width_m).normalize();
        let hopper = steps(0.0, hop_len - 0.3)
            .map(|t| (hop_bottom + hop_dir / hop_len * t, t))
            .collect();
        plate(Class::Hopper, hopper, Vec3::X, l, hop_in);
        for (class, x, inward) in [
            (Class::ForeBulkhead, hl, -Vec3::X),
            (Class::AftBulkhead, -hl, Vec3::X),
        ] {
            let verticals = steps(-hw, hw - 0.4)
                .map(|y| (Vec3::new(x, y, 0.0), from_inner(y)))
                .collect();
            plate(class, verticals, Vec3::Z, h, inward);
        }
        out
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

//! Small constructed tanks for the stages' unit tests: plates sampled on a grid, with exact inward
//! normals, in the tank frame (x fore, y port, z up; origin at mid-length, centre line, mid-height).

use crate::tank::{Side, TankCloud};
use glam::Vec3;

pub struct BoxTank {
    pub length: f32,
    pub width: f32,
    pub height: f32,
    pub side: Side,
    pub webframe_x: Vec<f32>,
    pub stringer_z: Vec<f32>,
    pub spacing: f32,
}

impl Default for BoxTank {
    fn default() -> Self {
        BoxTank {
            length: 24.0,
            width: 16.0,
            height: 20.0,
            side: Side::Starboard,
            webframe_x: vec![-6.0, -1.0, 4.0, 9.0],
            stringer_z: vec![6.0, 1.0, -3.0],
            spacing: 0.15,
        }
    }
}

impl BoxTank {
    /// Samples every plate; returns points and inward normals in the tank frame.
    pub fn cloud(&self) -> TankCloud {
        let (hl, hw, hh) = (self.length / 2.0, self.width / 2.0, self.height / 2.0);
        let s = self.side.outer_sign();
        let mut t = TankCloud::default();
        let step = self.spacing;
        let plate = |o: Vec3, u: Vec3, v: Vec3, lu: f32, lv: f32, n: Vec3, t: &mut TankCloud| {
            let (nu, nv) = ((lu / step) as i32, (lv / step) as i32);
            for i in 0..=nu {
                for j in 0..=nv {
                    t.points
                        .push(o + u * (i as f32 * step) + v * (j as f32 * step));
                    t.normals.push(n);
                }
            }
        };
        let hop = 3.0; // hopper: 3 m up the outer side, 3 m in along the bottom
        let (x, y, z) = (Vec3::X, Vec3::Y, Vec3::Z);
        // Bottom (minus the hopper's corner), deck, sides, bulkheads.
        let bottom_y0 = if s < 0.0 { -hw + hop } else { -hw };
        plate(
            Vec3::new(-hl, bottom_y0, -hh),
            x,
            y,
            self.length,
            self.width - hop,
            z,
            &mut t,
        );
        plate(
            Vec3::new(-hl, -hw, hh),
            x,
            y,
            self.length,
            self.width,
            -z,
            &mut t,
        );
        plate(
            Vec3::new(-hl, s * hw, -hh + hop),
            x,
            z,
            self.length,
            self.height - hop,
            -y * s,
            &mut t,
        );
        plate(
            Vec3::new(-hl, -s * hw, -hh),
            x,
            z,
            self.length,
            self.height,
            y * s,
            &mut t,
        );
        plate(
            Vec3::new(hl, -hw, -hh),
            y,
            z,
            self.width,
            self.height,
            -x,
            &mut t,
        );
        plate(
            Vec3::new(-hl, -hw, -hh),
            y,
            z,
            self.width,
            self.height,
            x,
            &mut t,
        );
        let hop_dir = Vec3::new(0.0, s, 1.0).normalize();
        let hop_n = Vec3::new(0.0, -s, 1.0).normalize();
        plate(
            Vec3::new(-hl, s * (hw - hop), -hh),
            x,
            hop_dir,
            self.length,
            hop * 2f32.sqrt(),
            hop_n,
            &mut t,
        );
        // Webframes: ring plates 2.5 m deep along the deck, sides and bottom.
        for &xw in &self.webframe_x {
            let o = Vec3::new(xw, -hw, -hh);
            for (o2, u, v, lu, lv) in [
                (o + z * (self.height - 2.5), y, z, self.width, 2.5),
                (o, y, z, self.width, 2.5),
                (o + z * 2.5, y, z, 2.5, self.height - 5.0),
                (
                    o + z * 2.5 + y * (self.width - 2.5),
                    y,
                    z,
                    2.5,
                    self.height - 5.0,
                ),
            ] {
                plate(o2, u, v, lu, lv, if xw < 0.0 { x } else { -x }, &mut t);
            }
        }
        // Stringer decks along both long walls, 2.5 m wide, seen from above.
        for &zs in &self.stringer_z {
            plate(Vec3::new(-hl, -hw, zs), x, y, self.length, 2.5, z, &mut t);
            plate(
                Vec3::new(-hl, hw - 2.5, zs),
                x,
                y,
                self.length,
                2.5,
                z,
                &mut t,
            );
        }
        t
    }
}

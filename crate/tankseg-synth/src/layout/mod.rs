//! The tank's structure in its own frame (x fore, y port, z up from the bottom, x = 0 mid-length,
//! y = 0 on the centre line), as flat plates with holes.

mod plates;

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};
use tankseg_core::Class;

/// The shape of a tank. Defaults follow the paper's tanks: ~25 m long, five webframes 4.85 m apart,
/// four stringer decks with spacings 5.53, 5.53 and 3.20 m.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default)]
pub struct TankLayout {
    /// Length between the bulkheads; `None`: the webframes' span plus `end_bay_m` at each end.
    pub length_m: Option<f32>,
    pub end_bay_m: f32,
    pub width_m: f32,
    pub height_m: f32,
    pub hopper_height_m: f32,
    pub hopper_width_m: f32,
    pub webframes: usize,
    pub webframe_spacing_m: f32,
    /// Depth of the ring frame's deck transverse, side webs and hopper web (from the plate inward).
    pub ring_depth_m: f32,
    /// Depth of the bottom transverse.
    pub bottom_transverse_depth_m: f32,
    /// Width of the face plate (flange) along the ring's opening and on each stringer deck's free
    /// edge, centred on the web.
    pub face_plate_width_m: f32,
    /// Heights of the stringer decks above the bottom, top first.
    pub stringer_heights_m: Vec<f32>,
    /// Heights of the decks on the inner side when they differ from the outer side's (top first).
    pub inner_stringer_heights_m: Option<Vec<f32>>,
    /// How far a stringer deck reaches out from its wall.
    pub stringer_width_m: f32,
    /// Which walls the stringer decks run along.
    pub stringer_walls: StringerWalls,
    pub stiffener_spacing_m: f32,
    pub stiffener_depth_m: f32,
    pub stiffener_flange_m: f32,
}

impl Default for TankLayout {
    fn default() -> Self {
        TankLayout {
            length_m: None,
            end_bay_m: 2.8,
            width_m: 18.0,
            height_m: 22.0,
            hopper_height_m: 3.5,
            hopper_width_m: 3.5,
            webframes: 5,
            webframe_spacing_m: 4.85,
            ring_depth_m: 2.0,
            bottom_transverse_depth_m: 2.5,
            face_plate_width_m: 0.3,
            stringer_heights_m: vec![19.5, 13.97, 8.44, 5.24],
            inner_stringer_heights_m: None,
            stringer_width_m: 2.5,
            stringer_walls: StringerWalls::Sides,
            stiffener_spacing_m: 0.8,
            stiffener_depth_m: 0.3,
            stiffener_flange_m: 0.1,
        }
    }
}

/// The walls stringer decks run along: the two long walls (side shell and inner side), one of
/// them, the two transverse bulkheads, or all four.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StringerWalls {
    Sides,
    /// The outer side shell only.
    Outer,
    /// The inner side only.
    Inner,
    Bulkheads,
    All,
}

impl StringerWalls {
    fn outer(self) -> bool {
        matches!(
            self,
            StringerWalls::Sides | StringerWalls::Outer | StringerWalls::All
        )
    }
    fn inner(self) -> bool {
        matches!(
            self,
            StringerWalls::Sides | StringerWalls::Inner | StringerWalls::All
        )
    }
    /// Whether decks run along the transverse bulkheads.
    pub fn bulkheads(self) -> bool {
        matches!(self, StringerWalls::Bulkheads | StringerWalls::All)
    }
}

impl std::str::FromStr for StringerWalls {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sides" => Ok(StringerWalls::Sides),
            "outer" => Ok(StringerWalls::Outer),
            "inner" => Ok(StringerWalls::Inner),
            "bulkheads" => Ok(StringerWalls::Bulkheads),
            "all" => Ok(StringerWalls::All),
            other => Err(format!(
                "unknown stringer walls '{other}': use sides, outer, inner, bulkheads or all"
            )),
        }
    }
}

/// A convex polygon in a plate's (u, v) coordinates.
#[derive(Clone, Debug)]
pub struct Polygon(pub Vec<Vec2>);

impl Polygon {
    pub fn rect(u0: f32, v0: f32, u1: f32, v1: f32) -> Polygon {
        Polygon(vec![
            Vec2::new(u0, v0),
            Vec2::new(u1, v0),
            Vec2::new(u1, v1),
            Vec2::new(u0, v1),
        ])
    }

    pub fn ellipse(centre: Vec2, half: Vec2) -> Polygon {
        Polygon(
            (0..16)
                .map(|k| {
                    let a = k as f32 * std::f32::consts::TAU / 16.0;
                    centre + Vec2::new(a.cos() * half.x, a.sin() * half.y)
                })
                .collect(),
        )
    }

    pub fn contains(&self, p: Vec2) -> bool {
        let n = self.0.len();
        let mut sign = 0f32;
        for i in 0..n {
            let (a, b) = (self.0[i], self.0[(i + 1) % n]);
            let c = (b - a).perp_dot(p - a);
            if c != 0.0 {
                if sign != 0.0 && c.signum() != sign {
                    return false;
                }
                sign = c.signum();
            }
        }
        true
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    Rect,
    /// The right triangle with legs along u and v from the origin.
    Triangle,
}

/// Where a stiffener stands on its hull plate, in the tank's (layout) coordinates.
#[derive(Clone, Copy, Debug)]
pub struct StiffenerRoot {
    /// The hull plate it stiffens.
    pub plate: Class,
    /// 1-based, per plate, in the contract's order.
    pub number: u16,
    /// The web's root on the plate's mid-plane, at the stiffener's start.
    pub root: Vec3,
    pub run: Vec3,
    pub run_len_m: f32,
    /// Into the tank, square to the plate.
    pub inward: Vec3,
    /// Along the plate's numbering axis from its datum's mid-plane (the bottom's for side walls
    /// and hopper, the inner side's for the rest), m.
    pub position_m: f32,
}

/// One flat plate: `origin + a·u + b·v` for `a ∈ [0, size.x]`, `b ∈ [0, size.y]`, minus holes.
#[derive(Clone, Debug)]
pub struct Plate {
    pub origin: Vec3,
    pub u: Vec3,
    pub v: Vec3,
    pub normal: Vec3,
    pub size: Vec2,
    pub shape: Shape,
    pub holes: Vec<Polygon>,
    /// The class the plate's points are labelled with.
    pub class: Class,
    pub instance: u16,
}

impl Plate {
    pub fn new(origin: Vec3, u: Vec3, v: Vec3, size: Vec2, class: Class, instance: u16) -> Plate {
        let (u, v) = (u.normalize(), v.normalize());
        Plate {
            origin,
            u,
            v,
            normal: u.cross(v).normalize(),
            size,
            shape: Shape::Rect,
            holes: Vec::new(),
            class,
            instance,
        }
    }

    fn with_holes(mut self, holes: Vec<Polygon>) -> Plate {
        self.holes = holes;
        self
    }

    /// Ray parameter of the hit, if the ray `p + t·d` meets the plate at `t_min < t < t_max`.
    #[inline]
    pub fn intersect(&self, p: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<f32> {
        let den = d.dot(self.normal);
        if den.abs() < 1e-9 {
            return None;
        }
        let t = (self.origin - p).dot(self.normal) / den;
        if t <= t_min || t >= t_max {
            return None;
        }
        let q = p + d * t - self.origin;
        let (a, b) = (q.dot(self.u), q.dot(self.v));
        if a < 0.0 || b < 0.0 || a > self.size.x || b > self.size.y {
            return None;
        }
        if self.shape == Shape::Triangle && a / self.size.x + b / self.size.y > 1.0 {
            return None;
        }
        let ab = Vec2::new(a, b);
        if self.holes.iter().any(|h| h.contains(ab)) {
            return None;
        }
        Some(t)
    }
}

impl TankLayout {
    pub fn length(&self) -> f32 {
        self.length_m.unwrap_or(
            (self.webframes.max(1) - 1) as f32 * self.webframe_spacing_m + 2.0 * self.end_bay_m,
        )
    }

    /// Webframe positions along x, aft to fore.
    pub fn webframe_x(&self) -> Vec<f32> {
        let n = self.webframes;
        (0..n)
            .map(|i| (i as f32 - (n as f32 - 1.0) / 2.0) * self.webframe_spacing_m)
            .collect()
    }

    /// Heights of the decks on the walls `walls` asks for, top first: the outer side and bulkheads
    /// use `stringer_heights_m`, the inner side its own heights where given.
    fn deck_heights_on(&self, wall: Wall) -> &[f32] {
        let w = self.stringer_walls;
        let on = match wall {
            Wall::Outer => w.outer(),
            Wall::Inner => w.inner(),
            Wall::Bulkheads => w.bulkheads(),
        };
        match (on, wall) {
            (false, _) => &[],
            (true, Wall::Inner) => self
                .inner_stringer_heights_m
                .as_deref()
                .unwrap_or(&self.stringer_heights_m),
            (true, _) => &self.stringer_heights_m,
        }
    }

    /// Every distinct stringer deck height, top first: deck k (1-based instance) is at
    /// `stringer_levels()[k - 1]`.
    pub fn stringer_levels(&self) -> Vec<f32> {
        let mut z: Vec<f32> = [Wall::Outer, Wall::Inner, Wall::Bulkheads]
            .iter()
            .flat_map(|&w| self.deck_heights_on(w).iter().copied())
            .collect();
        z.sort_by(|a, b| b.total_cmp(a));
        z.dedup_by(|a, b| (*a - *b).abs() < 1e-3);
        z
    }

    fn deck_instance(&self, z: f32) -> u16 {
        let levels = self.stringer_levels();
        levels
            .iter()
            .position(|&l| (l - z).abs() < 1e-3)
            .unwrap_or(0) as u16
            + 1
    }

    pub fn validate(&self) -> Result<(), String> {
        let (l, w, h) = (self.length(), self.width_m, self.height_m);
        if !(l > 4.0 && w > 4.0 && h > 4.0) {
            return Err(format!("tank {l} × {w} × {h} m is too small"));
        }
        if let Some(&x) = self.webframe_x().last() {
            if x + 1.5 > l / 2.0 {
                return Err(format!(
                    "{} webframes {} m apart do not fit a {l} m tank",
                    self.webframes, self.webframe_spacing_m
                ));
            }
        }
        let inner = self.inner_stringer_heights_m.as_deref().unwrap_or(&[]);
        for &z in self.stringer_heights_m.iter().chain(inner) {
            if z <= self.hopper_height_m + 0.5 || z >= h - 1.0 {
                return Err(format!(
                    "stringer deck at {z} m is not between {} m (0.5 m above the hopper) and {} m \
                     (1 m under the deck)",
                    self.hopper_height_m + 0.5,
                    h - 1.0
                ));
            }
        }
        if [&self.stringer_heights_m[..], inner]
            .iter()
            .any(|zs| zs.windows(2).any(|p| p[0] <= p[1]))
        {
            return Err("stringer heights must be listed top first, strictly decreasing".into());
        }
        if self.inner_stringer_heights_m.is_some() && !self.stringer_walls.inner() {
            return Err("inner stringer heights need decks on the inner side".into());
        }
        let sizes = [
            ("ring depth", self.ring_depth_m, 0.3, w.min(h) / 2.0 - 1.0),
            ("face plate width", self.face_plate_width_m, 0.0, 1.0),
            ("stiffener spacing", self.stiffener_spacing_m, 0.2, 5.0),
            ("stiffener depth", self.stiffener_depth_m, 0.0, 1.0),
            ("stringer width", self.stringer_width_m, 0.3, w / 2.0),
        ];
        for (what, v, lo, hi) in sizes {
            if !(v > lo && v < hi) {
                return Err(format!("{what} {v} m: must be between {lo} and {hi} m"));
            }
        }
        if self.stringer_width_m * 2.0 + 2.0 > w {
            return Err("stringer decks are too wide for the tank".into());
        }
        Ok(())
    }
}

/// A wall stringer decks run along.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Wall {
    Outer,
    Inner,
    Bulkheads,
}

#[cfg(test)]
mod tests {
    use super::*;
    use tankseg_core::tank::Side;

    #[test]
    fn polygon_and_plate_hits() {
        let sq = Polygon::rect(0.0, 0.0, 1.0, 1.0);
        assert!(sq.contains(Vec2::new(0.5, 0.5)));
        assert!(!sq.contains(Vec2::new(1.5, 0.5)));
        let plate = Plate::new(
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec2::new(2.0, 2.0),
            Class::Bottom,
            0,
        )
        .with_holes(vec![Polygon::rect(0.5, 0.5, 1.0, 1.0)]);
        assert_eq!(
            plate.intersect(Vec3::new(0.2, 0.2, 3.0), -Vec3::Z, 0.0, 100.0),
            Some(3.0)
        );
        assert_eq!(
            plate.intersect(Vec3::new(0.7, 0.7, 3.0), -Vec3::Z, 0.0, 100.0),
            None
        );
        assert_eq!(
            plate.intersect(Vec3::new(3.0, 0.7, 3.0), -Vec3::Z, 0.0, 100.0),
            None
        );
    }

    #[test]
    fn default_layout_is_the_papers_tank() {
        let t = TankLayout::default();
        assert!((t.length() - 25.0).abs() < 1e-4);
        let x = t.webframe_x();
        assert_eq!(x.len(), 5);
        assert!((x[1] - x[0] - 4.85).abs() < 1e-5);
        let dz: Vec<f32> = t
            .stringer_heights_m
            .windows(2)
            .map(|p| p[0] - p[1])
            .collect();
        assert!(
            (dz[0] - 5.53).abs() < 1e-4
                && (dz[1] - 5.53).abs() < 1e-4
                && (dz[2] - 3.20).abs() < 1e-4
        );
        t.validate().unwrap();
        for side in [Side::Port, Side::Starboard] {
            let opening = t.ring_opening(side);
            // The opening leaves a ring: its centre is open, points next to the walls are not.
            assert!(opening.contains(Vec2::new(t.width_m / 2.0, t.height_m / 2.0)));
            assert!(!opening.contains(Vec2::new(0.5, t.height_m / 2.0)));
            assert!(!opening.contains(Vec2::new(t.width_m - 0.5, 1.0)));
        }
    }
}

//! The tank's own vocabulary: sides, the tank-aligned frame and box, hull surfaces, webframes,
//! stringer decks.

use crate::class::Class;
use crate::geometry::{robust_extent, Plane, Tails};
use glam::{DVec3, Vec3};
use serde::{Deserialize, Serialize};

/// Which side of the ship the tank is on; it decides where the hopper and the outer side shell are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Port,
    Starboard,
}

impl std::fmt::Display for Side {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Side {
    /// Sign of the tank frame's y (toward port) on which the outer side shell and the hopper lie.
    pub fn outer_sign(self) -> f32 {
        match self {
            Side::Port => 1.0,
            Side::Starboard => -1.0,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Side::Port => "port",
            Side::Starboard => "starboard",
        }
    }
}

impl std::str::FromStr for Side {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "port" | "p" => Ok(Side::Port),
            "starboard" | "stbd" | "s" => Ok(Side::Starboard),
            other => Err(format!(
                "unknown tank side '{other}': use 'port' or 'starboard'"
            )),
        }
    }
}

/// A cloud in metres. Coordinates are stored in f32 relative to `offset` (f64), so scans in large
/// world coordinates (UTM-like) keep millimetre precision.
#[derive(Clone, Debug, Default)]
pub struct Cloud {
    pub offset: DVec3,
    pub points: Vec<Vec3>,
    /// What the scan carried besides positions, point for point; the pipeline does not use it
    /// (it fits its own normals), the views and writers do.
    pub attributes: Attributes,
    /// What the reader had to say about the file (lines it skipped, a cut last line): the
    /// report's warnings carry it.
    pub notes: Vec<String>,
}

impl Cloud {
    /// A cloud of bare positions (no attributes).
    pub fn new(offset: DVec3, points: Vec<Vec3>) -> Cloud {
        Cloud {
            offset,
            points,
            attributes: Attributes::default(),
            notes: Vec::new(),
        }
    }

    /// Its positions (not its attributes) in another unit: every coordinate times `factor`.
    pub fn scaled_positions(&self, factor: f64) -> Cloud {
        Cloud::new(
            self.offset * factor,
            self.points.iter().map(|&p| p * factor as f32).collect(),
        )
    }
}

/// Per-point attributes a scan file may carry, each `None` when the file has none.
#[derive(Clone, Debug, Default)]
pub struct Attributes {
    /// Return intensity scaled to 0–1 from the file's own range.
    pub intensity: Option<Vec<f32>>,
    /// sRGB colour.
    pub colour: Option<Vec<[u8; 3]>>,
    /// Normals as the file gave them.
    pub normals: Option<Vec<Vec3>>,
}

/// The tank-aligned frame (ship convention): x toward the bow, y toward port, z up. Up is the
/// scan's vertical as the frame stage found it: the input's z, or for a scan that was not levelled
/// the normal of its decks.
#[derive(Clone, Copy, Debug)]
pub struct TankFrame {
    /// Origin in the cloud's local (offset-relative) coordinates.
    pub origin: Vec3,
    pub x_axis: Vec3,
    pub y_axis: Vec3,
    pub z_axis: Vec3,
}

impl TankFrame {
    /// A frame from a horizontal longitudinal axis, the input's z up; y follows as z × x
    /// (right-handed).
    pub fn from_x_axis(origin: Vec3, x_axis: Vec3) -> TankFrame {
        let x = Vec3::new(x_axis.x, x_axis.y, 0.0).normalize();
        TankFrame {
            origin,
            x_axis: x,
            y_axis: Vec3::Z.cross(x),
            z_axis: Vec3::Z,
        }
    }

    /// The same frame turned 180° about its z (both horizontal axes flipped).
    pub fn turned(self) -> TankFrame {
        TankFrame {
            x_axis: -self.x_axis,
            y_axis: -self.y_axis,
            ..self
        }
    }

    /// The frame with its origin and axes turned by `r` (about the local coordinates' origin): a
    /// frame found in levelled coordinates, brought back to the scan's own.
    pub fn rotated(self, r: glam::Quat) -> TankFrame {
        TankFrame {
            origin: r * self.origin,
            x_axis: (r * self.x_axis).normalize(),
            y_axis: (r * self.y_axis).normalize(),
            z_axis: (r * self.z_axis).normalize(),
        }
    }

    #[inline]
    pub fn to_tank(&self, p: Vec3) -> Vec3 {
        let q = p - self.origin;
        Vec3::new(q.dot(self.x_axis), q.dot(self.y_axis), q.dot(self.z_axis))
    }

    #[inline]
    pub fn direction_to_tank(&self, n: Vec3) -> Vec3 {
        Vec3::new(n.dot(self.x_axis), n.dot(self.y_axis), n.dot(self.z_axis))
    }

    /// A plane in the cloud's local coordinates in the tank frame.
    pub fn plane_to_tank(&self, local: &Plane) -> Plane {
        Plane {
            normal: self.direction_to_tank(local.normal),
            d: local.d + local.normal.dot(self.origin),
        }
    }

    /// A tank-frame direction in the cloud's local coordinates.
    pub fn direction_to_local(&self, t: Vec3) -> Vec3 {
        self.x_axis * t.x + self.y_axis * t.y + self.z_axis * t.z
    }

    /// A tank-frame point in the cloud's local coordinates.
    pub fn to_local(&self, t: Vec3) -> Vec3 {
        self.origin + self.direction_to_local(t)
    }

    /// A tank-frame plane in the input's coordinates `[a, b, c, d]` (f64, `offset` added back).
    pub fn plane_to_input(&self, plane: &Plane, offset: DVec3) -> [f64; 4] {
        let world_n = self.direction_to_local(plane.normal).as_dvec3().normalize();
        let origin = offset + self.origin.as_dvec3();
        [
            world_n.x,
            world_n.y,
            world_n.z,
            plane.d as f64 - world_n.dot(origin),
        ]
    }
}

/// An axis of the input's coordinates, either way: which one is up (report.json `input.up`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    X,
    NegX,
    Y,
    NegY,
    Z,
    NegZ,
}

impl Axis {
    /// +z (as the paper's scans are) first: the order the up axis is looked for in.
    pub const ALL: [Axis; 6] = [
        Axis::Z,
        Axis::NegZ,
        Axis::Y,
        Axis::NegY,
        Axis::X,
        Axis::NegX,
    ];

    pub fn key(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::NegX => "-x",
            Axis::Y => "y",
            Axis::NegY => "-y",
            Axis::Z => "z",
            Axis::NegZ => "-z",
        }
    }

    pub fn from_key(key: &str) -> Option<Axis> {
        Self::ALL.into_iter().find(|a| a.key() == key)
    }

    pub fn vector(self) -> Vec3 {
        match self {
            Axis::X => Vec3::X,
            Axis::NegX => -Vec3::X,
            Axis::Y => Vec3::Y,
            Axis::NegY => -Vec3::Y,
            Axis::Z => Vec3::Z,
            Axis::NegZ => -Vec3::Z,
        }
    }

    /// The rotation that stands this axis up (+z), the tank's horizontal turned as little as
    /// possible.
    pub fn turn_up(self) -> glam::Quat {
        glam::Quat::from_rotation_arc(self.vector(), Vec3::Z)
    }
}

crate::class::by_key!(Axis, "axis");

/// A length unit scans are written in (report.json `input.units`: the input's unit, converted to
/// metres before any stage).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Units {
    Metres,
    Feet,
    Inches,
    Millimetres,
    Centimetres,
}

impl Units {
    /// In the order exporters write them: the order a scan's size is read in where two fit.
    pub const ALL: [Units; 5] = [
        Units::Metres,
        Units::Feet,
        Units::Millimetres,
        Units::Inches,
        Units::Centimetres,
    ];

    pub fn key(self) -> &'static str {
        match self {
            Units::Metres => "m",
            Units::Feet => "ft",
            Units::Inches => "in",
            Units::Millimetres => "mm",
            Units::Centimetres => "cm",
        }
    }

    pub fn from_key(key: &str) -> Option<Units> {
        Self::ALL.into_iter().find(|u| u.key() == key)
    }

    /// One of it, in metres (international foot and inch).
    pub fn metres(self) -> f64 {
        match self {
            Units::Metres => 1.0,
            Units::Feet => 0.3048,
            Units::Inches => 0.0254,
            Units::Millimetres => 0.001,
            Units::Centimetres => 0.01,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Units::Metres => "metres",
            Units::Feet => "feet",
            Units::Inches => "inches",
            Units::Millimetres => "millimetres",
            Units::Centimetres => "centimetres",
        }
    }
}

crate::class::by_key!(Units, "unit");

/// The seven hull surfaces, in the contract's label order. Written in report.json by its
/// [`HullSurface::key`], and ordered, hashed and looked up (`hull["bottom"]`) by it too.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HullSurface {
    Bottom,
    Deck,
    OuterSideShell,
    InnerSide,
    ForeBulkhead,
    AftBulkhead,
    Hopper,
}

impl HullSurface {
    pub const ALL: [HullSurface; 7] = [
        HullSurface::Bottom,
        HullSurface::Deck,
        HullSurface::OuterSideShell,
        HullSurface::InnerSide,
        HullSurface::ForeBulkhead,
        HullSurface::AftBulkhead,
        HullSurface::Hopper,
    ];
    /// The six fitted by guided RANSAC along the frame's cardinal directions (Sec. II-C).
    pub const CARDINAL: [HullSurface; 6] = [
        HullSurface::Bottom,
        HullSurface::Deck,
        HullSurface::OuterSideShell,
        HullSurface::InnerSide,
        HullSurface::ForeBulkhead,
        HullSurface::AftBulkhead,
    ];
    /// The four walls stringer decks run along.
    pub const WALLS: [HullSurface; 4] = [
        HullSurface::ForeBulkhead,
        HullSurface::AftBulkhead,
        HullSurface::InnerSide,
        HullSurface::OuterSideShell,
    ];

    /// One of the four vertical [`HullSurface::WALLS`].
    pub fn is_wall(self) -> bool {
        Self::WALLS.contains(&self)
    }

    /// The segment class of the surface's points.
    pub fn class(self) -> Class {
        match self {
            HullSurface::Bottom => Class::Bottom,
            HullSurface::Deck => Class::Deck,
            HullSurface::OuterSideShell => Class::OuterSideShell,
            HullSurface::InnerSide => Class::InnerSide,
            HullSurface::ForeBulkhead => Class::ForeBulkhead,
            HullSurface::AftBulkhead => Class::AftBulkhead,
            HullSurface::Hopper => Class::Hopper,
        }
    }

    /// The key in report.json.
    pub fn key(self) -> &'static str {
        self.class().key()
    }

    /// The surface whose [`HullSurface::key`] is `key`.
    pub fn from_key(key: &str) -> Option<HullSurface> {
        Self::ALL.into_iter().find(|h| h.key() == key)
    }

    /// Position in [`HullSurface::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Outward direction of a cardinal surface in the tank frame (from the tank's inside toward it).
    pub fn outward(self, side: Side) -> Vec3 {
        let s = side.outer_sign();
        match self {
            HullSurface::Bottom => -Vec3::Z,
            HullSurface::Deck => Vec3::Z,
            HullSurface::OuterSideShell => Vec3::Y * s,
            HullSurface::InnerSide => -Vec3::Y * s,
            HullSurface::ForeBulkhead => Vec3::X,
            HullSurface::AftBulkhead => -Vec3::X,
            HullSurface::Hopper => Vec3::new(0.0, s, -1.0).normalize(),
        }
    }
}

crate::class::by_key!(HullSurface, "hull surface");

impl Ord for HullSurface {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.key().cmp(other.key())
    }
}

impl PartialOrd for HullSurface {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl std::hash::Hash for HullSurface {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.key().hash(state);
    }
}

impl std::borrow::Borrow<str> for HullSurface {
    fn borrow(&self) -> &str {
        self.key()
    }
}

/// A fitted plate: plane in the tank frame (normal toward the tank's inside for hull surfaces) and the
/// indices (into the tank cloud) of its inliers.
#[derive(Clone, Debug)]
pub struct Surface {
    pub plane: Plane,
    pub inliers: Vec<u32>,
}

/// The hull surfaces found: one slot per [`HullSurface`], `None` where the surface was not found
/// (a warning says why).
#[derive(Clone, Debug, Default)]
pub struct Hull([Option<Surface>; 7]);

impl Hull {
    pub fn get(&self, surface: HullSurface) -> Option<&Surface> {
        self.0[surface.index()].as_ref()
    }

    pub fn set(&mut self, surface: HullSurface, found: Surface) {
        self.0[surface.index()] = Some(found);
    }

    /// The surfaces found, in [`HullSurface::ALL`] order.
    pub fn found(&self) -> impl Iterator<Item = (HullSurface, &Surface)> {
        HullSurface::ALL
            .into_iter()
            .filter_map(|h| self.get(h).map(|s| (h, s)))
    }
}

/// The tank's box in the tank frame: the hull planes where found, else the points' extent.
#[derive(Clone, Copy, Debug)]
pub struct TankBox {
    pub min: Vec3,
    pub max: Vec3,
}

impl TankBox {
    pub fn new(tank: &TankCloud, hull: &Hull) -> TankBox {
        let bounds = [0, 1, 2].map(|axis| robust_extent(&tank.points, |p| p[axis], Tails::Span));
        // Where a cardinal plane crosses its axis at the frame origin.
        let plane_at = |s: HullSurface, axis: usize| {
            hull.get(s)
                .map(|h| -h.plane.d / h.plane.normal[axis])
                .filter(|v| v.is_finite())
        };
        let (outer, inner) = (
            plane_at(HullSurface::OuterSideShell, 1),
            plane_at(HullSurface::InnerSide, 1),
        );
        let (ylo, yhi) = match (outer, inner) {
            (Some(a), Some(b)) => (a.min(b), a.max(b)),
            _ => (bounds[1][0], bounds[1][1]),
        };
        TankBox {
            min: Vec3::new(
                plane_at(HullSurface::AftBulkhead, 0).unwrap_or(bounds[0][0]),
                ylo,
                plane_at(HullSurface::Bottom, 2).unwrap_or(bounds[2][0]),
            ),
            max: Vec3::new(
                plane_at(HullSurface::ForeBulkhead, 0).unwrap_or(bounds[0][1]),
                yhi,
                plane_at(HullSurface::Deck, 2).unwrap_or(bounds[2][1]),
            ),
        }
    }

    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }
}

#[derive(Clone, Debug)]
pub struct Webframe {
    /// Position along the tank frame's x axis, m.
    pub x: f32,
    pub surface: Surface,
}

#[derive(Clone, Debug)]
pub struct StringerDeck {
    /// Height along the tank frame's z axis, m.
    pub z: f32,
    pub surface: Surface,
}

/// Points and inward normals expressed in a [`TankFrame`].
#[derive(Clone, Debug, Default)]
pub struct TankCloud {
    pub points: Vec<Vec3>,
    pub normals: Vec<Vec3>,
}

impl TankCloud {
    pub fn new(frame: &TankFrame, points: &[Vec3], normals: &[Vec3]) -> TankCloud {
        use rayon::prelude::*;
        TankCloud {
            points: points.par_iter().map(|p| frame.to_tank(*p)).collect(),
            normals: normals
                .par_iter()
                .map(|n| frame.direction_to_tank(*n))
                .collect(),
        }
    }

    /// [`TankCloud::new`] from points and normals not needed in the scan's frame any more: turned
    /// in place (fresh arrays of 10 M points cost their page faults, ~0.1 s).
    pub fn turned(frame: &TankFrame, mut points: Vec<Vec3>, mut normals: Vec<Vec3>) -> TankCloud {
        use rayon::prelude::*;
        points.par_iter_mut().for_each(|p| *p = frame.to_tank(*p));
        (normals.par_iter_mut()).for_each(|n| *n = frame.direction_to_tank(*n));
        TankCloud { points, normals }
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Indices of the points satisfying `keep(point, normal)`, in order.
    pub fn select(&self, keep: impl Fn(Vec3, Vec3) -> bool + Sync) -> Vec<u32> {
        use rayon::prelude::*;
        (0..self.points.len() as u32)
            .into_par_iter()
            .filter(|&i| keep(self.points[i as usize], self.normals[i as usize]))
            .collect()
    }
}

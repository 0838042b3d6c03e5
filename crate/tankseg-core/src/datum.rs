//! Where positions are measured from in the ship's terms (the contract's "Structural datum"): the
//! aft bulkhead along the tank, the inner side across it, the bottom up, as the hull stage found
//! them. Two scans of one tank with other coverage give the same positions from these, which
//! positions from the cloud's middle do not.

use crate::geometry::Plane;
use crate::report::FromDatum;
use crate::tank::{Hull, HullSurface, Side};
use glam::Vec3;

/// Where positions are measured from in the ship's terms (the contract's datum): the aft
/// bulkhead (along the tank), the inner side (across, + toward the outer side shell) and the
/// bottom (up), as found, in the tank frame.
pub struct Datum {
    pub aft: Option<Plane>,
    pub inner: Option<Plane>,
    pub bottom: Option<Plane>,
    /// +1 where the outer side shell lies on the tank frame's +y side (a port tank), else −1.
    pub outward: f32,
}

/// Millimetres are what a drawing gives.
pub fn round_mm(v: f32) -> f64 {
    // + 0.0: a value rounded to zero from below is 0, not -0 ("-0.0" in the JSON).
    (v as f64 * 1000.0).round() / 1000.0 + 0.0
}

impl Datum {
    /// How far `p` lies from `plane` along tank axis `axis`, measured at `p`'s other coordinates.
    pub fn along(plane: &Option<Plane>, axis: usize, p: Vec3) -> Option<f32> {
        let plane = plane.as_ref()?;
        let n = plane.normal;
        let on_plane = -(plane.d + n.dot(p) - n[axis] * p[axis]) / n[axis];
        Some(p[axis] - on_plane).filter(|v| v.is_finite())
    }

    /// The aft bulkhead's and the bottom's crossing of the frame's axes (webframes and stringer
    /// decks are planes: their positions are read there too).
    pub fn aft_x(&self) -> Option<f32> {
        Self::along(&self.aft, 0, Vec3::ZERO).map(|v| -v)
    }

    pub fn bottom_z(&self) -> Option<f32> {
        Self::along(&self.bottom, 2, Vec3::ZERO).map(|v| -v)
    }

    /// A finding's position from the structure.
    pub fn at(&self, p: Vec3) -> FromDatum {
        FromDatum {
            x_from_aft_m: Self::along(&self.aft, 0, p).map(round_mm),
            y_from_inner_m: Self::along(&self.inner, 1, p).map(|v| round_mm(v * self.outward)),
            z_from_bottom_m: Self::along(&self.bottom, 2, p).map(round_mm),
            frame_number: None,
        }
    }

    /// The warnings for a datum missing where positions need it, each with the plate missing.
    pub fn missing(&self, along: bool, across: bool, up: bool) -> Vec<(HullSurface, String)> {
        let mut out = Vec::new();
        if along && self.aft.is_none() {
            out.push((
                HullSurface::AftBulkhead,
                "positions along the tank are not given from the aft bulkhead (x_from_aft_m is \
                 null): it was not found"
                    .to_string(),
            ));
        }
        if across && self.inner.is_none() {
            out.push((
                HullSurface::InnerSide,
                "positions across the tank are not given from the inner side (y_from_inner_m is \
                 null): it was not found"
                    .to_string(),
            ));
        }
        if up && self.bottom.is_none() {
            out.push((
                HullSurface::Bottom,
                "heights are not given from the bottom (z_from_bottom_m is null): it was not found"
                    .to_string(),
            ));
        }
        out
    }
}

impl Datum {
    /// The datum of a tank on `side` whose hull plates are `hull` (tank frame).
    pub fn of(hull: &Hull, side: Side) -> Datum {
        let plane = |h: HullSurface| hull.get(h).map(|s| s.plane);
        Datum {
            aft: plane(HullSurface::AftBulkhead),
            inner: plane(HullSurface::InnerSide),
            bottom: plane(HullSurface::Bottom),
            outward: match side {
                Side::Port => 1.0,
                Side::Starboard => -1.0,
            },
        }
    }
}

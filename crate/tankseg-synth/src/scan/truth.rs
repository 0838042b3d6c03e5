//! The exact truth of a generated scan, in its input coordinates.

use super::ScanParams;
use crate::layout::TankLayout;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use tankseg_core::tank::Side;

/// Exact truth of a scan, in the scan's (input) coordinates unless named "tank".
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Truth {
    pub side: Side,
    /// Tank frame of the truth: origin (bottom, mid-length, centre line) and axes, input coordinates.
    pub origin: [f64; 3],
    pub x_axis: [f64; 3],
    pub y_axis: [f64; 3],
    /// Hull planes `[a, b, c, d]` with normals into the tank, keyed as in report.json.
    pub hull: Vec<(String, [f64; 4])>,
    /// Webframe positions along the tank's x, aft to fore.
    pub webframe_x: Vec<f64>,
    pub webframe_spacings: Vec<f64>,
    /// Stringer deck heights above the bottom, top first.
    pub stringer_z: Vec<f64>,
    pub stringer_spacings: Vec<f64>,
    /// Every stiffener, per plate in the contract's numbering (truths written before it: none).
    #[serde(default)]
    pub stiffeners: Vec<StiffenerTruth>,
    pub layout: TankLayout,
    pub scan: ScanParams,
}

/// A stiffener as report.json's `stiffeners` gives it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StiffenerTruth {
    /// The hull key of its plate.
    pub plate: String,
    pub number: u16,
    /// Along the plate's numbering axis from its datum plate's inner face, m.
    pub position_m: f64,
}

/// The truth of a scan of `layout` on `side`, in the input coordinates its world pose (`yaw`,
/// `offset`) gives.
pub(super) fn truth(
    layout: &TankLayout,
    params: &ScanParams,
    side: Side,
    yaw: f64,
    offset: DVec3,
) -> Truth {
    let (sy, cy) = yaw.sin_cos();
    let to_input = |p: DVec3| DVec3::new(cy * p.x - sy * p.y, sy * p.x + cy * p.y, p.z) + offset;
    let (l, h) = (layout.length(), layout.height_m);
    let x_axis = [cy, sy, 0.0];
    let y_axis = [-sy, cy, 0.0];
    // A hull plate is seen from inside the tank: its truth is the inner face, half the plate's
    // thickness in from the mid-plane the layout gives.
    let face = 0.5 * params.plate_thickness_m as f64;
    let plane = |normal_tank: DVec3, point_tank: DVec3| {
        let point_tank = point_tank + normal_tank * face;
        let n = DVec3::new(
            cy * normal_tank.x - sy * normal_tank.y,
            sy * normal_tank.x + cy * normal_tank.y,
            normal_tank.z,
        );
        let p = to_input(point_tank);
        [n.x, n.y, n.z, -n.dot(p)]
    };
    let s = side.outer_sign() as f64;
    let (hl, hw) = (l as f64 / 2.0, layout.width_m as f64 / 2.0);
    let hop_in = DVec3::new(
        0.0,
        -s * layout.hopper_height_m as f64,
        layout.hopper_width_m as f64,
    )
    .normalize();
    let hull = vec![
        ("bottom".to_string(), plane(DVec3::Z, DVec3::ZERO)),
        (
            "deck".to_string(),
            plane(-DVec3::Z, DVec3::new(0.0, 0.0, h as f64)),
        ),
        (
            "outer_side_shell".to_string(),
            plane(DVec3::new(0.0, -s, 0.0), DVec3::new(0.0, s * hw, 0.0)),
        ),
        (
            "inner_side".to_string(),
            plane(DVec3::new(0.0, s, 0.0), DVec3::new(0.0, -s * hw, 0.0)),
        ),
        (
            "fore_bulkhead".to_string(),
            plane(-DVec3::X, DVec3::new(hl, 0.0, 0.0)),
        ),
        (
            "aft_bulkhead".to_string(),
            plane(DVec3::X, DVec3::new(-hl, 0.0, 0.0)),
        ),
        (
            "hopper".to_string(),
            plane(
                hop_in,
                DVec3::new(0.0, s * hw, layout.hopper_height_m as f64),
            ),
        ),
    ];
    let webframe_x: Vec<f64> = layout.webframe_x().iter().map(|&x| x as f64).collect();
    let stringer_z: Vec<f64> = layout.stringer_levels().iter().map(|&z| z as f64).collect();
    // Each stiffener's web meets its plate's inner face, `face` in from the mid-plane its root is
    // on, and is measured from the datum's inner face: up from the bottom's for the side walls and
    // the hopper, across from the inner side's (+ outward) for the rest.
    let stiffeners = layout
        .stiffeners(side)
        .into_iter()
        .map(|st| {
            let inward = st.inward.as_dvec3();
            let (axis, datum_dir) = match st.plate {
                tankseg_core::Class::OuterSideShell | tankseg_core::Class::InnerSide => {
                    (DVec3::Z, DVec3::Z)
                }
                tankseg_core::Class::Hopper => {
                    let up = inward.cross(st.run.as_dvec3()).normalize();
                    (up * up.z.signum(), DVec3::Z)
                }
                _ => (DVec3::new(0.0, s, 0.0), DVec3::new(0.0, s, 0.0)),
            };
            StiffenerTruth {
                plate: st.plate.key().to_string(),
                number: st.number,
                position_m: st.position_m as f64
                    + face * (inward.dot(datum_dir) - 1.0) / axis.dot(datum_dir),
            }
        })
        .collect();
    Truth {
        stiffeners,
        side,
        origin: offset.to_array(),
        x_axis,
        y_axis,
        hull,
        webframe_spacings: webframe_x.windows(2).map(|p| p[1] - p[0]).collect(),
        webframe_x,
        stringer_spacings: stringer_z.windows(2).map(|p| p[0] - p[1]).collect(),
        stringer_z,
        layout: layout.clone(),
        scan: params.clone(),
    }
}

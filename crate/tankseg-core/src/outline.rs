//! Outlines of the fitted structures, for drawing: each plate as the rectangle its labelled points
//! cover, in its own plane. Front ends draw them over the cloud (the browser's "plane outlines").

use crate::geometry::Plane;
use crate::member::{Member, MemberIndex};
use crate::report::Report;
use glam::{DVec3, Vec3};

/// One structure's rectangle: its member, as in the per-point labels; `corners` in the cloud's
/// local (offset-relative) coordinates, in order around the rectangle.
#[derive(Clone, Debug)]
pub struct Outline {
    pub member: Member,
    pub corners: [Vec3; 4],
}

/// Below this many labelled points a structure has no meaningful extent to draw.
const MIN_POINTS: usize = 10;

/// The outline of every plate `report` fitted, from its labelled points: `points` relative to
/// `offset`, `labels` and `instances` per point (the contract's labels, any order, any subset of
/// the cloud: a bundle's sample gives the same rectangles).
pub fn of_report(
    report: &Report,
    offset: DVec3,
    points: &[Vec3],
    labels: &[u8],
    instances: &[u16],
) -> Vec<Outline> {
    let frame = report.tank_frame(offset);
    let structures: Vec<(Member, Plane)> = report
        .plates()
        .into_iter()
        .map(|(member, p)| (member, frame.plane_to_tank(&Plane::from_input(p, offset))))
        .collect();

    // One pass over the cloud: per structure, the extent of its points along two in-plane axes.
    let axes: Vec<(Vec3, Vec3)> = structures
        .iter()
        .map(|(_, p)| in_plane_axes(p.normal))
        .collect();
    let slot_of = MemberIndex::new(structures.iter().enumerate().map(|(s, (m, _))| (*m, s)));
    let mut extent = vec![([f32::MAX; 2], [f32::MIN; 2], 0usize); structures.len()];
    for ((p, &label), &instance) in points.iter().zip(labels).zip(instances) {
        let Some(&s) = slot_of.get(label, instance) else {
            continue;
        };
        let t = frame.to_tank(*p);
        let (u, v) = axes[s];
        let e = &mut extent[s];
        for (k, c) in [t.dot(u), t.dot(v)].into_iter().enumerate() {
            e.0[k] = e.0[k].min(c);
            e.1[k] = e.1[k].max(c);
        }
        e.2 += 1;
    }
    structures
        .iter()
        .zip(&axes)
        .zip(&extent)
        .filter(|(_, e)| e.2 >= MIN_POINTS)
        .map(|(((member, plane), &(u, v)), (lo, hi, _))| {
            let on_plane = -plane.d * plane.normal;
            let corner = |a: f32, b: f32| frame.to_local(on_plane + u * a + v * b);
            Outline {
                member: *member,
                corners: [
                    corner(lo[0], lo[1]),
                    corner(hi[0], lo[1]),
                    corner(hi[0], hi[1]),
                    corner(lo[0], hi[1]),
                ],
            }
        })
        .collect()
}

/// Two unit axes spanning a plane (tank frame): x and y for near-horizontal plates, else the
/// horizontal in-plane direction and the one up the plate.
pub(crate) fn in_plane_axes(normal: Vec3) -> (Vec3, Vec3) {
    if normal.z.abs() > 0.7 {
        let u = (Vec3::X - normal * normal.x).normalize();
        (u, normal.cross(u).normalize())
    } else {
        let u = Vec3::Z.cross(normal).normalize();
        (u, normal.cross(u).normalize())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_span_the_plane() {
        for n in [
            Vec3::Z,
            Vec3::X,
            Vec3::Y,
            Vec3::new(0.0, 0.7, 0.7).normalize(),
            Vec3::new(0.1, -0.99, 0.0).normalize(),
        ] {
            let (u, v) = in_plane_axes(n);
            assert!(
                u.dot(n).abs() < 1e-5 && v.dot(n).abs() < 1e-5 && u.dot(v).abs() < 1e-5,
                "{n}"
            );
            assert!((u.length() - 1.0).abs() < 1e-5 && (v.length() - 1.0).abs() < 1e-5);
        }
    }
}

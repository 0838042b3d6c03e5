//! A drone's LiDAR scan of a [`TankLayout`]: ray casting from poses along a flight through the tank.

mod params;
mod truth;

pub use params::{
    demo_params, Dent, DentShape, Drift, ScanParams, Unscanned, DEMO_POINTS, DEMO_SEED,
};
pub use truth::{StiffenerTruth, Truth};

use crate::layout::{Plate, TankLayout};
use glam::{DVec3, Vec3};
use params::{class_code, PLACED_WITHIN_M};
use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use tankseg_core::tank::Side;
use tankseg_core::Class;
use truth::truth;

#[derive(Clone)]
pub struct SynthScan {
    pub points: Vec<Vec3>,
    /// Contract label per point ([`Class`] codes; outliers are noise).
    pub labels: Vec<u8>,
    pub instances: Vec<u16>,
    pub truth: Truth,
}

/// Poses per scan: enough for a dense flight, each casting the same share of the rays.
const POSES: usize = 720;

/// The unscanned patches and dents of `params`, each with its class code: each must lie on a plate
/// of its class (one off its plate would change nothing, and the truth would hold one that is
/// not in the scan).
#[allow(clippy::type_complexity)]
fn placed<'a>(
    params: &'a ScanParams,
    plates: &[Plate],
    side: Side,
) -> Result<(Vec<(u8, Vec3, f32)>, Vec<(u8, &'a Dent)>), String> {
    let on_a_plate = |what: &str, class: &str, centre: [f32; 3]| {
        let code = class_code(class, what)?;
        let c = Vec3::from(centre);
        let reach = PLACED_WITHIN_M;
        if plates.iter().any(|p| {
            p.class.code() == code
                && p.intersect(c + p.normal * reach, -p.normal, 0.0, 2.0 * reach)
                    .is_some()
        }) {
            Ok(code)
        } else {
            Err(format!(
                "the {what} at {centre:?} is not on any {class} plate of this {} tank: its centre \
                 must lie within {reach} m of one (tank frame, m: x along the tank, y across it, z \
                 up from the bottom)",
                side.name()
            ))
        }
    };
    let unscanned: Vec<(u8, Vec3, f32)> = params
        .unscanned
        .iter()
        .map(|u| {
            let code = on_a_plate("unscanned patch", &u.class, u.centre_m)?;
            Ok((code, Vec3::from(u.centre_m), u.radius_m))
        })
        .collect::<Result<_, String>>()?;
    let dents: Vec<(u8, &Dent)> = params
        .dents
        .iter()
        .map(|d| Ok((on_a_plate("dent", &d.class, d.centre_m)?, d)))
        .collect::<Result<_, String>>()?;
    Ok((unscanned, dents))
}

/// The odometry's world frame: a random yaw and offset (gravity stays +z), or none.
fn world_pose(params: &ScanParams) -> (f64, DVec3) {
    let mut rng = Pcg64Mcg::seed_from_u64(params.seed ^ 0x5eed);
    if params.random_pose {
        let yaw = uniform(&mut rng) as f64 * std::f64::consts::TAU;
        let off = DVec3::new(
            uniform(&mut rng) as f64 * 200.0 - 100.0,
            uniform(&mut rng) as f64 * 200.0 - 100.0,
            uniform(&mut rng) as f64 * 4.0 - 2.0,
        );
        (yaw, off)
    } else {
        (0.0, DVec3::ZERO)
    }
}

/// Generates a scan. Deterministic for a given seed, whatever the thread count.
pub fn generate(layout: &TankLayout, params: &ScanParams, side: Side) -> Result<SynthScan, String> {
    layout.validate()?;
    if params.points < 1000 {
        return Err("a scan needs at least 1000 points".into());
    }
    if !(0.0..0.5).contains(&params.outlier_fraction)
        || !(0.0..=1.0).contains(&params.top_stringer_coverage)
    {
        return Err(
            "outlier fraction must be in [0, 0.5) and top stringer coverage in [0, 1]".into(),
        );
    }
    let plates = layout.plates(side);
    let (unscanned, dents) = placed(params, &plates, side)?;
    let centre = Vec3::new(0.0, 0.0, layout.height_m / 2.0);
    let path = flight_path(layout);
    let per_pose = params.points.div_ceil(POSES);
    let (l, h) = (layout.length(), layout.height_m);
    let top_deck = (!layout.stringer_levels().is_empty()).then_some(1u16);

    let chunks: Vec<Vec<(Vec3, u8, u16)>> = (0..POSES)
        .into_par_iter()
        .map(|k| {
            let mut rng =
                Pcg64Mcg::seed_from_u64(params.seed.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ k as u64);
            let s = k as f32 / (POSES - 1) as f32; // flight time, 0..1
            let pose = point_on_path(&path, s);
            let step = if s >= 0.5 { params.drift.step_m } else { 0.0 };
            let drift_t = drift_direction(params.seed) * (params.drift.translation_m * s + step);
            let drift_yaw = (params.drift.yaw_deg * s).to_radians();
            let (sy, cy) = drift_yaw.sin_cos();
            let drifted =
                |p: Vec3| Vec3::new(cy * p.x - sy * p.y, sy * p.x + cy * p.y, p.z) + drift_t;
            let mut out = Vec::with_capacity(per_pose);
            let mut tries = 0;
            while out.len() < per_pose && tries < per_pose * 4 {
                tries += 1;
                if uniform(&mut rng) < params.outlier_fraction {
                    out.push((
                        drifted(outlier(&mut rng, pose, l, layout.width_m, h)),
                        Class::Noise.code(),
                        0,
                    ));
                    continue;
                }
                let d = random_direction(&mut rng);
                let Some((t, plate)) = cast(&plates, pose, d) else {
                    continue;
                };
                if plate.class == Class::StringerDeck
                    && Some(plate.instance) == top_deck
                    && uniform(&mut rng) >= params.top_stringer_coverage
                {
                    continue;
                }
                let hit = pose + d * t;
                if unscanned
                    .iter()
                    .any(|&(c, centre, r)| c == plate.class.code() && hit.distance(centre) < r)
                {
                    continue;
                }
                let dent: f32 = dents
                    .iter()
                    .filter(|(c, _)| *c == plate.class.code())
                    .map(|(_, dent)| dent.displacement(hit, plate))
                    .sum();
                let wave = waviness(hit, plate, params.waviness_m);
                let towards_drone = if plate.normal.dot(d) < 0.0 {
                    plate.normal
                } else {
                    -plate.normal
                };
                let noisy = pose
                    + d * (t + params.range_bias_m + gaussian(&mut rng) * params.range_noise_m)
                    + plate.normal * wave
                    + towards_drone * (0.5 * params.plate_thickness_m)
                    + inward(plate, centre) * dent;
                out.push((drifted(noisy), plate.class.code(), plate.instance));
            }
            out
        })
        .collect();

    let (yaw, offset) = world_pose(params);
    let (sy, cy) = yaw.sin_cos();
    let to_input = |p: DVec3| DVec3::new(cy * p.x - sy * p.y, sy * p.x + cy * p.y, p.z) + offset;
    let (mut points, mut labels, mut instances) = (Vec::new(), Vec::new(), Vec::new());
    for (p, lab, inst) in chunks.into_iter().flatten().take(params.points) {
        points.push(to_input(p.as_dvec3()).as_vec3());
        labels.push(lab);
        instances.push(inst);
    }

    let truth = truth(layout, params, side, yaw, offset);
    Ok(SynthScan {
        points,
        labels,
        instances,
        truth,
    })
}

/// The nearest plate along the ray.
fn cast(plates: &[Plate], p: Vec3, d: Vec3) -> Option<(f32, &Plate)> {
    let mut best: Option<(f32, &Plate)> = None;
    for plate in plates {
        let t_max = best.map_or(200.0, |b| b.0);
        if let Some(t) = plate.intersect(p, d, 0.05, t_max) {
            best = Some((t, plate));
        }
    }
    best
}

/// A lawn-mower flight through the webframes' openings: passes along the tank at several heights,
/// alternating sides of the centre line, so every frame is seen many times over the flight.
fn flight_path(layout: &TankLayout) -> Vec<Vec3> {
    let l = layout.length();
    // Clear of the bulkheads, and of decks along them.
    let end = if layout.stringer_walls.bulkheads() {
        layout.stringer_width_m + 0.8
    } else {
        1.2
    };
    let xa = -l / 2.0 + end;
    let xf = l / 2.0 - end;
    let lane = (layout.width_m / 2.0 - layout.ring_depth_m - 1.0).clamp(0.5, 2.5);
    let lo = layout.bottom_transverse_depth_m + 1.0;
    let hi = layout.height_m - layout.ring_depth_m - 1.0;
    let levels = 5;
    let mut path = Vec::new();
    for k in 0..levels {
        let z = lo + (hi - lo) * k as f32 / (levels - 1) as f32;
        let (y0, y1) = if k % 2 == 0 {
            (-lane, lane)
        } else {
            (lane, -lane)
        };
        path.push(Vec3::new(xa, y0, z));
        path.push(Vec3::new(xf, y0, z));
        path.push(Vec3::new(xf, y1, z));
        path.push(Vec3::new(xa, y1, z));
    }
    path
}

/// The point at fraction `s` of the path's length.
fn point_on_path(path: &[Vec3], s: f32) -> Vec3 {
    let lengths: Vec<f32> = path.windows(2).map(|w| w[0].distance(w[1])).collect();
    let mut remaining = s * lengths.iter().sum::<f32>();
    for (w, len) in path.windows(2).zip(&lengths) {
        if remaining <= *len {
            return w[0].lerp(w[1], remaining / len.max(1e-6));
        }
        remaining -= len;
    }
    *path.last().unwrap()
}

/// The plate's normal signed as report.json's deviations: into the tank (towards `centre`) for
/// hull plates, towards the bow for webframes, up for stringer decks.
fn inward(plate: &Plate, centre: Vec3) -> Vec3 {
    let towards = match plate.class {
        Class::Webframe => Vec3::X,
        Class::StringerDeck => Vec3::Z,
        _ => centre - plate.origin,
    };
    if plate.normal.dot(towards) >= 0.0 {
        plate.normal
    } else {
        -plate.normal
    }
}

fn drift_direction(seed: u64) -> Vec3 {
    let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0xd21f7);
    random_direction(&mut rng)
}

/// Plates are not perfectly flat: two gentle ripples along their normal, a long one (2.5–6 m,
/// 0.7 of the amplitude) and a short one (0.8–2 m, 0.3), each with a direction, wavelengths and
/// phases of its own on every plate. A method tuned to one known ripple would not see others.
fn waviness(hit: Vec3, plate: &Plate, amplitude: f32) -> f32 {
    if amplitude == 0.0 {
        return 0.0;
    }
    // The plate's own: from what it is and where, not from the flight's seed.
    // (A stiffener's number left out: numbering them did not change a scan's plates.)
    let instance = match plate.class {
        Class::Stiffener => 0,
        _ => plate.instance,
    };
    let key = (plate.class.code() as u64) << 48
        ^ (instance as u64) << 32
        ^ plate.origin.x.to_bits() as u64
        ^ (plate.origin.y.to_bits() as u64).rotate_left(11)
        ^ (plate.origin.z.to_bits() as u64).rotate_left(22);
    let mut rng = Pcg64Mcg::seed_from_u64(key);
    let q = hit - plate.origin;
    let (a, b) = (q.dot(plate.u), q.dot(plate.v));
    let tau = std::f32::consts::TAU;
    let mut wave = 0.0;
    for (share, shortest, longest) in [(0.7, 2.5, 6.0), (0.3, 0.8, 2.0)] {
        let length = shortest + (longest - shortest) * uniform(&mut rng);
        let (sin, cos) = (uniform(&mut rng) * tau).sin_cos();
        let (along, across) = (a * cos + b * sin, b * cos - a * sin);
        let (p1, p2) = (uniform(&mut rng) * tau, uniform(&mut rng) * tau);
        wave +=
            share * (along * tau / length + p1).sin() * (across * tau / (1.3 * length) + p2).cos();
    }
    amplitude * wave
}

/// A spurious return: mid-air (dust, multipath) somewhere between the drone and the walls.
fn outlier(rng: &mut Pcg64Mcg, pose: Vec3, l: f32, w: f32, h: f32) -> Vec3 {
    let target = Vec3::new(
        (uniform(rng) - 0.5) * l,
        (uniform(rng) - 0.5) * w,
        uniform(rng) * h,
    );
    pose.lerp(target, 0.1 + 0.85 * uniform(rng))
}

pub(crate) fn uniform(rng: &mut Pcg64Mcg) -> f32 {
    (rng.next_u32() >> 8) as f32 / (1u32 << 24) as f32
}

fn gaussian(rng: &mut Pcg64Mcg) -> f32 {
    let u1 = uniform(rng).max(1e-7);
    let u2 = uniform(rng);
    (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
}

pub(crate) fn random_direction(rng: &mut Pcg64Mcg) -> Vec3 {
    let z = uniform(rng) * 2.0 - 1.0;
    let a = uniform(rng) * std::f32::consts::TAU;
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * a.cos(), r * a.sin(), z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_labelled() {
        let layout = TankLayout::default();
        let params = ScanParams {
            points: 20_000,
            ..Default::default()
        };
        let a = generate(&layout, &params, Side::Starboard).unwrap();
        let b = generate(&layout, &params, Side::Starboard).unwrap();
        assert_eq!(a.points.len(), 20_000);
        assert_eq!(a.points, b.points);
        for code in [1u8, 2, 3, 4, 5, 6, 7, 8, 9, 10, 255] {
            assert!(a.labels.contains(&code), "no point labelled {code}");
        }
        let outliers = a.labels.iter().filter(|&&l| l == 255).count() as f32 / 20_000.0;
        assert!((outliers - 0.02).abs() < 0.01);
    }

    #[test]
    fn points_lie_on_their_truth_planes() {
        let layout = TankLayout::default();
        for thickness in [0.0, 0.02] {
            let params = ScanParams {
                points: 20_000,
                range_noise_m: 0.0,
                outlier_fraction: 0.0,
                plate_thickness_m: thickness,
                ..Default::default()
            };
            hull_points_on_truth_planes(&generate(&layout, &params, Side::Port).unwrap());
        }
    }

    /// Plates with a thickness show a face to either side of their mid-plane (a webframe both),
    /// and a range bias moves every point along its ray.
    #[test]
    fn thick_plates_show_their_faces_and_a_range_bias_moves_points_along_their_rays() {
        let layout = TankLayout::default();
        let params = ScanParams {
            points: 100_000,
            range_noise_m: 0.0,
            outlier_fraction: 0.0,
            plate_thickness_m: 0.02,
            ..Default::default()
        };
        let scan = generate(&layout, &params, Side::Starboard).unwrap();
        let pts = tank_frame(&scan);
        let (mut fore, mut aft) = (0, 0);
        for ((p, &l), &k) in pts.iter().zip(&scan.labels).zip(&scan.instances) {
            if l == Class::Webframe.code() {
                let off = p.x - scan.truth.webframe_x[k as usize - 1] as f32;
                fore += ((off - 0.01).abs() < 1e-3) as usize;
                aft += ((off + 0.01).abs() < 1e-3) as usize;
            }
        }
        assert!(
            fore > 200 && aft > 200,
            "webframe faces: {fore} fore, {aft} aft"
        );
        let biased = ScanParams {
            plate_thickness_m: 0.0,
            range_bias_m: 0.05,
            ..params.clone()
        };
        let plain = ScanParams {
            plate_thickness_m: 0.0,
            ..params
        };
        let (a, b) = (
            generate(&layout, &biased, Side::Starboard).unwrap(),
            generate(&layout, &plain, Side::Starboard).unwrap(),
        );
        let moved: Vec<f32> = a
            .points
            .iter()
            .zip(&b.points)
            .map(|(p, q)| p.distance(*q))
            .collect();
        assert!(
            moved.iter().all(|&m| (m - 0.05).abs() < 1e-3),
            "{:?}",
            &moved[..5]
        );
    }

    fn hull_points_on_truth_planes(scan: &SynthScan) {
        for (key, plane) in &scan.truth.hull {
            let code = tankseg_core::HullSurface::ALL
                .into_iter()
                .find(|h| h.key() == key)
                .unwrap()
                .class()
                .code();
            let mut n = 0;
            for (p, _) in scan
                .points
                .iter()
                .zip(&scan.labels)
                .filter(|(_, l)| **l == code)
            {
                let p = p.as_dvec3();
                let d = plane[0] * p.x + plane[1] * p.y + plane[2] * p.z + plane[3];
                assert!(d.abs() < 1e-3, "{key}: {d}");
                n += 1;
            }
            assert!(n > 50, "{key}: {n} points");
        }
    }

    /// The webs of the webframes and the plates of the stringer decks lie on their truth planes
    /// (x = webframe_x in the tank frame, z = stringer_z): what the accuracy tests measure against.
    #[test]
    fn webframe_and_deck_points_lie_on_their_truth_planes() {
        let layout = TankLayout::default();
        let params = ScanParams {
            points: 200_000,
            range_noise_m: 0.0,
            outlier_fraction: 0.0,
            ..Default::default()
        };
        let scan = generate(&layout, &params, Side::Starboard).unwrap();
        let t = &scan.truth;
        let pts = tank_frame(&scan);
        let (mut web, mut deck) = (
            vec![0usize; t.webframe_x.len()],
            vec![0usize; t.stringer_z.len()],
        );
        for ((p, &l), &k) in pts.iter().zip(&scan.labels).zip(&scan.instances) {
            let k = k as usize;
            if l == Class::Webframe.code() && (p.x - t.webframe_x[k - 1] as f32).abs() < 1e-3 {
                web[k - 1] += 1;
            }
            if l == Class::StringerDeck.code() && (p.z - t.stringer_z[k - 1] as f32).abs() < 1e-3 {
                deck[k - 1] += 1;
            }
        }
        // Most of each member's points are on its plane (the rest on its face plates).
        let count = |class: Class, k: usize| {
            (scan.labels.iter().zip(&scan.instances))
                .filter(|(&l, &i)| l == class.code() && i as usize == k)
                .count()
        };
        for (i, &n) in web.iter().enumerate() {
            let all = count(Class::Webframe, i + 1);
            assert!(
                n as f64 > 0.7 * all as f64,
                "webframe {}: {n} of {all} on x = {}",
                i + 1,
                t.webframe_x[i]
            );
        }
        for (i, &n) in deck.iter().enumerate() {
            let all = count(Class::StringerDeck, i + 1);
            assert!(
                n as f64 > 0.7 * all as f64,
                "deck {}: {n} of {all} on z = {}",
                i + 1,
                t.stringer_z[i]
            );
        }
    }

    #[test]
    fn dent_shapes_have_their_profiles() {
        let plate = TankLayout::default()
            .plates(Side::Starboard)
            .into_iter()
            .find(|p| p.class == Class::Bottom)
            .unwrap();
        let (u, v) = (plate.u, plate.v);
        let at = |shape: &str, q: Vec3| {
            let d: Dent = format!("bottom:0,0,0,1,-0.1{shape}").parse().unwrap();
            d.displacement(q, &plate)
        };
        let close = |a: f32, b: f32| (a - b).abs() < 1e-5;
        for shape in ["", ",bell", ",flat", ",skewed", ",crease"] {
            assert!(close(at(shape, Vec3::ZERO), -0.1), "{shape} at its centre");
            assert!(
                close(at(shape, 1.01 * u), 0.0) && close(at(shape, 1.01 * v), 0.0),
                "{shape} beyond its rim"
            );
        }
        assert!(close(at("", 0.5 * u), -0.05));
        assert!(close(at(",flat", 0.45 * u), -0.1) && close(at(",flat", 0.75 * v), -0.05));
        assert!(close(at(",skewed", -0.5 * u), 0.0) && close(at(",skewed", 0.5 * u), -0.05));
        assert!(close(at(",skewed", 0.35 * v), -0.05));
        assert!(close(at(",crease", u / 3.0), 0.0) && close(at(",crease", u / 6.0), -0.05));
        assert!(close(at(",crease", 0.5 * v), -0.05));
        // Not on a parallel plate of the class a metre away (the next webframe).
        assert!(close(at(",skewed", plate.normal), 0.0) && close(at(",crease", plate.normal), 0.0));
        assert!("bottom:0,0,0,1,-0.1,round"
            .parse::<Dent>()
            .unwrap_err()
            .contains("unknown shape 'round'"));
    }

    #[test]
    fn bad_layouts_are_refused() {
        let layout = TankLayout {
            webframes: 9,
            length_m: Some(20.0),
            ..Default::default()
        };
        assert!(generate(&layout, &ScanParams::default(), Side::Port).is_err());
        let layout = TankLayout {
            stringer_heights_m: vec![2.0],
            ..Default::default()
        };
        assert!(generate(&layout, &ScanParams::default(), Side::Port).is_err());
    }

    /// In the tank frame (the generator's own, before the random pose).
    fn tank_frame(scan: &SynthScan) -> Vec<Vec3> {
        let o = DVec3::from(scan.truth.origin);
        let (x, y) = (
            DVec3::from(scan.truth.x_axis),
            DVec3::from(scan.truth.y_axis),
        );
        scan.points
            .iter()
            .map(|p| {
                let q = p.as_dvec3() - o;
                Vec3::new(q.dot(x) as f32, q.dot(y) as f32, q.z as f32)
            })
            .collect()
    }

    #[test]
    fn unscanned_patches_hold_no_points_of_their_class() {
        let layout = TankLayout::default();
        let params = ScanParams {
            points: 200_000,
            outlier_fraction: 0.0,
            range_noise_m: 0.0,
            unscanned: vec!["bottom:2,1,0,3".parse().unwrap()],
            ..Default::default()
        };
        let scan = generate(&layout, &params, Side::Starboard).unwrap();
        let near = |p: &Vec3| p.distance(Vec3::new(2.0, 1.0, 0.0));
        let pts = tank_frame(&scan);
        let bottom = Class::Bottom.code();
        let (inside, ring) = pts
            .iter()
            .zip(&scan.labels)
            .filter(|(_, &l)| l == bottom)
            .fold((0, 0), |(i, r), (p, _)| {
                (
                    i + (near(p) < 2.9) as usize,
                    r + (3.1..4.0).contains(&near(p)) as usize,
                )
            });
        assert_eq!(inside, 0);
        assert!(ring > 100, "the bottom around the patch is scanned: {ring}");
        assert!("bottom:1,2".parse::<crate::Unscanned>().is_err());
        assert!("hull:1,2,3,4".parse::<crate::Unscanned>().is_err());
    }

    #[test]
    fn decks_at_other_heights_per_wall_and_their_face_plates() {
        let layout = TankLayout {
            stringer_heights_m: vec![19.5, 13.97],
            inner_stringer_heights_m: Some(vec![17.0]),
            ..Default::default()
        };
        let params = ScanParams {
            points: 200_000,
            outlier_fraction: 0.0,
            range_noise_m: 0.0,
            ..Default::default()
        };
        let scan = generate(&layout, &params, Side::Starboard).unwrap();
        assert_eq!(scan.truth.stringer_z.len(), 3);
        assert!((scan.truth.stringer_z[1] - 17.0).abs() < 1e-5);
        assert!((scan.truth.stringer_spacings[0] - 2.5).abs() < 1e-5);
        let pts = tank_frame(&scan);
        // Starboard: the outer side shell at -y, the inner side at +y.
        let hw = layout.width_m / 2.0;
        let mut free_edge = [0usize; 3];
        for ((p, &l), &k) in pts.iter().zip(&scan.labels).zip(&scan.instances) {
            if l != Class::StringerDeck.code() {
                continue;
            }
            let z = scan.truth.stringer_z[k as usize - 1] as f32;
            assert!((p.z - z).abs() <= 0.151, "deck {k} point at z {}", p.z);
            let inner = k == 2;
            assert_eq!(p.y > 0.0, inner, "deck {k} on the wrong wall");
            // The face plate stands on the free edge, 2.5 m out.
            if (p.y.abs() - (hw - layout.stringer_width_m)).abs() < 0.01 && (p.z - z).abs() > 0.02 {
                free_edge[k as usize - 1] += 1;
            }
        }
        assert!(
            free_edge.iter().all(|&n| n > 5),
            "face plate points per deck {free_edge:?}"
        );
    }
}

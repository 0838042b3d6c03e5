//! `tankseg generate` and `tankseg demo`: synthetic scans with their truth.

use crate::bar::Bar;
use crate::failure::Failure;
use crate::output::Output;
use crate::{args::GenerateArgs, run_pipeline, summary, text};
use std::path::Path;
use tankseg_core::{Cloud, Config, Scan, Side};
use tankseg_synth::{Drift, ScanParams, TankLayout};

/// `tankseg generate`: a synthetic scan of the layout its arguments give, and its truth.
pub fn generate(a: GenerateArgs) -> Result<(), Failure> {
    let mut layout = TankLayout {
        webframes: a.webframes,
        webframe_spacing_m: a.webframe_spacing,
        length_m: a.length,
        width_m: a.width,
        height_m: a.height,
        hopper_height_m: a.hopper_height,
        hopper_width_m: a.hopper_width,
        stringer_walls: a.stringer_walls,
        ..Default::default()
    };
    if let Some(z) = a.stringers {
        layout.stringer_heights_m = z;
    }
    layout.inner_stringer_heights_m = a.inner_stringers;
    for (value, field) in [
        (a.stringer_width, &mut layout.stringer_width_m),
        (a.ring_depth, &mut layout.ring_depth_m),
        (a.face_plate, &mut layout.face_plate_width_m),
        (a.stiffener_spacing, &mut layout.stiffener_spacing_m),
        (a.stiffener_depth, &mut layout.stiffener_depth_m),
    ] {
        if let Some(v) = value {
            *field = v;
        }
    }
    let drift = match a.drift.as_deref() {
        None => Drift::default(),
        Some([t, yaw]) => Drift {
            translation_m: *t,
            yaw_deg: *yaw,
            step_m: 0.0,
        },
        Some([t, yaw, step]) => Drift {
            translation_m: *t,
            yaw_deg: *yaw,
            step_m: *step,
        },
        Some(_) => {
            return Err(
                "--drift takes two or three numbers: translation in m, yaw in degrees and a jump half-way in m, e.g. 0.25,0.5 or 0,0,0.25"
                    .into(),
            )
        }
    };
    let params = ScanParams {
        points: a.points,
        seed: a.seed,
        range_noise_m: a.noise,
        outlier_fraction: a.outliers,
        waviness_m: a.waviness,
        plate_thickness_m: a.plate_thickness,
        range_bias_m: a.range_bias,
        drift,
        top_stringer_coverage: a.top_stringer_coverage,
        random_pose: true,
        unscanned: a.unscanned,
        dents: a
            .dent
            .into_iter()
            .chain(if a.demo_dents {
                tankseg_synth::Dent::demo(a.side)
            } else {
                Vec::new()
            })
            .collect(),
    };
    let truths: Vec<&Path> = [&a.truth, &a.truth_labels]
        .into_iter()
        .flatten()
        .map(|p| p.as_path())
        .collect();
    // Written in the format its name says (a `.las` once held a PLY).
    let name = a.out.to_string_lossy().into_owned();
    tankseg_formats::point_format_of(&name)
        .map_err(|e| Failure::Output(format!("{}: {e}", a.out.display())))?;
    let out = Output::create(&a.out, &[], &truths)?;
    let truth_out = match &a.truth {
        Some(p) => Some(Output::create(
            p,
            &[],
            a.truth_labels.as_deref().as_slice(),
        )?),
        None => None,
    };
    let truth_labels_out = match &a.truth_labels {
        Some(p) => Some(Output::create(p, &[], &[])?),
        None => None,
    };
    let scan = tankseg_synth::generate(&layout, &params, a.side)?;
    let points: Vec<glam::DVec3> = scan.points.iter().map(|p| p.as_dvec3()).collect();
    out.write(|file| tankseg_formats::write_points_to(file, &name, &points))?;
    if let Some(out) = truth_out {
        let json = serde_json::to_string_pretty(&scan.truth).expect("truth serialises");
        out.write_bytes((json + "\n").as_bytes())?;
    }
    if let Some(out) = truth_labels_out {
        out.write_buffered(|w| {
            tankseg_formats::ply::write_labels(
                w,
                Default::default(),
                &scan.points,
                &scan.labels,
                &scan.instances,
                None,
            )
        })?;
    }
    eprintln!(
        "wrote {} points of a {} tank ({} webframes, {} stringer decks) to {}",
        scan.points.len(),
        a.side.name(),
        layout.webframes,
        layout.stringer_levels().len(),
        text::printable(&a.out.display().to_string())
    );
    Ok(())
}

/// `tankseg demo`: the page's demo tank generated, segmented and compared with its truth.
pub fn demo(points: usize, side: Side) -> Result<(), Failure> {
    let layout = TankLayout::default();
    let params = tankseg_synth::demo_params(side, points, tankseg_synth::DEMO_SEED);
    eprintln!(
        "generating the demo tank: {points} points, {} side…",
        side.name()
    );
    let generated = tankseg_synth::generate(&layout, &params, side)?;
    let cloud = Cloud::new(Default::default(), generated.points);
    let scan = Scan {
        name: "demo tank",
        cloud: &cloud,
        read_time: None,
    };
    let bar = Bar::new();
    let outcome = run_pipeline(&scan, side, &Config::default(), &bar)
        .map_err(|e| Failure::Internal(format!("the demo tank: {e}")))?;
    bar.finish();
    summary::print(&outcome.report);
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "truth: webframe spacings {} m; stringer spacings {} m",
        fmt(&generated.truth.webframe_spacings),
        fmt(&generated.truth.stringer_spacings)
    );
    for d in &generated.truth.scan.dents {
        println!(
            "truth: {} {:+.0} mm, radius {:.1} m, at ({:.1}, {:.1}, {:.1}) m in the tank frame",
            d.class,
            d.depth_m * 1000.0,
            d.radius_m,
            d.centre_m[0],
            d.centre_m[1],
            d.centre_m[2]
        );
    }
    Ok(())
}

//! The files of the result on screen: what the page downloads and shares, and the bundles it
//! opens.

use tankseg_formats::{bundle, FormatError, Labelled, LabelsFormat, PointLabels};
use tankseg_viewer::scene::Scene;

/// The scene's labels as a file (input order and coordinates): the contract's labels PLY, or
/// LAS/LAZ (classification, instance in the point source ID, segment colours in RGB).
pub fn labels_file(scene: &Scene, format: LabelsFormat) -> Result<Vec<u8>, FormatError> {
    let n = scene.labels().len();
    let out = std::io::Cursor::new(Vec::with_capacity(n * 15 + 256));
    let (out, _) = tankseg_formats::write_labels(
        out,
        format,
        scene.offset(),
        scene.points(),
        labelled(scene).per_point,
    )?;
    Ok(out.into_inner())
}

/// The scene's cloud and labels, as the writers take them.
fn labelled(scene: &Scene) -> Labelled<'_> {
    Labelled {
        offset: scene.offset(),
        points: scene.points(),
        per_point: PointLabels {
            labels: scene.labels(),
            instances: scene.instances(),
            deviation: scene.deviation(),
        },
    }
}

/// A results bundle (docs/bundle-format.md) of the scene, decimated to `budget` points: its report
/// is the scene's, whatever `meta` held.
pub fn bundle_file(
    scene: &Scene,
    meta: bundle::Meta,
    budget: usize,
) -> Result<Vec<u8>, FormatError> {
    let meta = bundle::Meta {
        report: serde_json::to_value(scene.report()).expect("a report serialises"),
        ..meta
    };
    let keep = bundle::decimate(scene.labels().len(), budget.max(1));
    let mut out = Vec::new();
    bundle::write(&mut out, meta, labelled(scene), &keep)?;
    Ok(out)
}

/// A bundle's scene and metadata, read and checked whole. A bundle is someone else's file: every
/// failure is a message. The metadata's report is the scene's, as this tankseg reads it: every
/// field there, those a 1.x bundle lacks (the findings) at their defaults, so that the page
/// finds nothing missing once it has started to show it.
pub fn open_bundle(bytes: &[u8]) -> Result<(Scene, bundle::Meta), String> {
    let mut b = bundle::read(bytes).map_err(|e| e.to_string())?;
    let report = serde_json::from_value(std::mem::take(&mut b.meta.report))
        .map_err(|e| format!("the bundle's report is not one this tankseg reads: {e}"))?;
    let positions: Vec<f32> = b.points.iter().flat_map(|p| p.to_array()).collect();
    let mut scene = Scene::new(positions, b.labels, b.instances, b.offset, report)?;
    if let Some(d) = b.deviation {
        scene.set_deviation(d)?;
    }
    b.meta.report = serde_json::to_value(scene.report()).expect("a report serialises");
    Ok((scene, b.meta))
}

#[cfg(test)]
mod tests {
    use super::*;
    use tankseg_core::{Config, Silent};
    use tankseg_synth::{ScanParams, TankLayout};

    /// A small generated tank, segmented, as the page holds it.
    fn scene() -> Scene {
        let side = tankseg_core::Side::Starboard;
        let params = ScanParams {
            points: 300_000,
            seed: 3,
            ..Default::default()
        };
        let scan = tankseg_synth::generate(&TankLayout::default(), &params, side).unwrap();
        let cloud = tankseg_core::Cloud::new(glam::DVec3::new(1000.0, -50.0, 2.0), scan.points);
        let input = tankseg_core::Scan {
            name: "t",
            cloud: &cloud,
            read_time: None,
        };
        let out = tankseg_core::run(&input, side, &Config::default(), &Silent, &|| {
            std::time::Duration::ZERO
        })
        .unwrap();
        let positions = cloud.points.iter().flat_map(|p| p.to_array()).collect();
        let labels = out.segmentation.labels;
        let mut scene = Scene::new(
            positions,
            labels.label,
            labels.instance,
            cloud.offset,
            out.report,
        )
        .unwrap();
        scene
            .set_deviation(out.segmentation.findings.deviation)
            .unwrap();
        scene
    }

    #[test]
    fn labels_files_hold_every_point() {
        let s = scene();
        let ply = labels_file(&s, LabelsFormat::Ply).unwrap();
        let (points, labels, _) =
            tankseg_formats::ply::read_labels(&mut std::io::Cursor::new(&ply)).unwrap();
        assert_eq!(labels, s.labels());
        assert!((points[7] - (s.offset() + s.points()[7].as_dvec3())).length() < 1e-3);
        let laz = labels_file(&s, LabelsFormat::Laz).unwrap();
        let (_, labels, instances) =
            tankseg_formats::las::read_labels(std::io::Cursor::new(laz)).unwrap();
        assert_eq!(labels, s.labels());
        assert_eq!(instances, s.instances());
    }

    #[test]
    fn a_bundle_opens_as_the_same_scene() {
        let s = scene();
        let bytes = bundle_file(&s, bundle::Meta::default(), 100_000).unwrap();
        let (opened, meta) = open_bundle(&bytes).unwrap();
        assert_eq!(meta.cloud.points, 100_000);
        // The deviation map travels, to its 0.1 mm quantum, NaN off plates.
        let keep = bundle::decimate(s.labels().len(), 100_000);
        let (sent, got) = (s.deviation().unwrap(), opened.deviation().unwrap());
        let on_plates = keep
            .iter()
            .filter(|&&i| sent[i as usize].is_finite())
            .count();
        assert!(on_plates > 30_000, "{on_plates} of the sample on plates");
        for (k, &i) in keep.iter().enumerate() {
            let (a, b) = (sent[i as usize], got[k]);
            assert!(
                a.is_nan() && b.is_nan() || (a - b).abs() <= 0.6e-4,
                "{a} vs {b}"
            );
        }
        // (through JSON: equal to the last digit or two)
        let (a, b) = (opened.report(), s.report());
        assert_eq!(a.webframes.len(), b.webframes.len());
        for (x, y) in a.webframe_spacings.iter().zip(&b.webframe_spacings) {
            assert!((x - y).abs() < 1e-9);
        }
        // The sample's outlines and dimensions are those of the whole cloud, to a few cm.
        assert_eq!(opened.outlines().len(), s.outlines().len());
        let input = |scene: &Scene, p: glam::Vec3| scene.offset() + p.as_dvec3();
        for (a, b) in opened.dimension_labels().iter().zip(s.dimension_labels()) {
            assert_eq!(a.text, b.text);
            let d = input(&opened, a.anchor).distance(input(&s, b.anchor));
            assert!(d < 0.2, "{a:?} vs {b:?}: {d} m apart");
        }
        // A bundle whose report is not a report is refused with a reason.
        // (a bundle another writer made, its report whatever it wrote)
        let with_report = |report: serde_json::Value| {
            let mut out = Vec::new();
            let meta = bundle::Meta {
                report,
                ..Default::default()
            };
            let keep = bundle::decimate(s.labels().len(), 1000);
            bundle::write(&mut out, meta, labelled(&s), &keep).unwrap();
            out
        };
        let bad = with_report(serde_json::json!({"hull": 3}));
        let err = open_bundle(&bad).err().unwrap();
        assert!(err.contains("report is not one"), "{err}");
        // A report from before the findings (format 1.x) opens with them empty, there for the page.
        let mut old = serde_json::to_value(s.report()).unwrap();
        for key in ["deformations", "coverage", "scan_quality"] {
            old.as_object_mut().unwrap().remove(key);
        }
        let old = with_report(old);
        let report = open_bundle(&old).unwrap().1.report;
        assert_eq!(report["deformations"], serde_json::json!([]));
        assert_eq!(report["coverage"], serde_json::json!({}));
        assert_eq!(report["scan_quality"], serde_json::json!([]));
    }
}

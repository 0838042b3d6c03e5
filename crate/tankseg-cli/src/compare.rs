//! `tankseg compare`: a survey against the previous one of the same tank
//! ([`tankseg_core::compare`]), written as change.json (docs/change-format.md); the current
//! survey's bundle may carry the previous survey's findings.

use crate::args::CompareArgs;
use crate::failure::Failure;
use crate::output::Output;
use crate::text::printable;
use glam::{DVec3, Vec3};
use std::path::Path;
use tankseg_core::compare::{compare as compare_surveys, Change, Survey};
use tankseg_core::{Report, Side};
use tankseg_formats::bundle;

/// A survey read from a bundle (its fields) or segmented from a scan (`segmented`), with what
/// its bundle said of it.
struct Loaded {
    report: Option<Report>,
    offset: DVec3,
    points: Vec<Vec3>,
    labels: Vec<u8>,
    instances: Vec<u16>,
    deviation: Option<Vec<f32>>,
    info: bundle::Info,
    cad: bundle::Cad,
    /// The scan's cloud and outcome, for the current survey's bundle.
    segmented: Option<(tankseg_core::Cloud, tankseg_core::Outcome)>,
}

impl Loaded {
    fn survey(&self) -> Survey<'_> {
        match &self.segmented {
            Some((cloud, outcome)) => {
                let s = &outcome.segmentation;
                Survey {
                    report: &outcome.report,
                    offset: cloud.offset,
                    points: &cloud.points,
                    labels: &s.labels.label,
                    instances: &s.labels.instance,
                    deviation: Some(&s.findings.deviation),
                }
            }
            None => Survey {
                report: self
                    .report
                    .as_ref()
                    .expect("a bundle's survey has its report"),
                offset: self.offset,
                points: &self.points,
                labels: &self.labels,
                instances: &self.instances,
                deviation: self.deviation.as_deref(),
            },
        }
    }

    /// How change.json names it: vessel, tank and date where its bundle gives them, else the
    /// file's name.
    fn name(&self, path: &Path) -> String {
        let i = &self.info;
        let said: Vec<&str> = [i.vessel.as_str(), i.tank.as_str(), i.date.as_str()]
            .into_iter()
            .filter(|s| !s.trim().is_empty())
            .collect();
        match said.is_empty() {
            true => crate::display_name(path),
            false => format!("{} ({})", said.join(" "), crate::display_name(path)),
        }
    }
}

fn load(path: &Path, side: Option<Side>, a: &CompareArgs) -> Result<Loaded, Failure> {
    let bytes =
        std::fs::read(path).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
    if bytes.starts_with(bundle::MAGIC) {
        let b =
            bundle::read(&bytes).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
        let report: Report = serde_json::from_value(b.meta.report).map_err(|e| {
            Failure::Input(format!(
                "{}: its report cannot be read: {e}",
                path.display()
            ))
        })?;
        if let Some(side) = side.filter(|s| *s != report.input.side) {
            return Err(Failure::Input(format!(
                "{}: --side {} is given, but this bundle is of a {} tank",
                path.display(),
                side.name(),
                report.input.side.name()
            )));
        }
        return Ok(Loaded {
            report: Some(report),
            offset: b.offset,
            points: b.points,
            labels: b.labels,
            instances: b.instances,
            deviation: b.deviation,
            info: b.meta.info,
            cad: b.meta.cad,
            segmented: None,
        });
    }
    drop(bytes);
    let side = side.ok_or_else(|| {
        Failure::Input(format!(
            "{} is a scan, not a bundle: give --side (port or starboard) to segment it",
            path.display()
        ))
    })?;
    let (cloud, outcome) = crate::segment_scan(path, side, &a.run)?;
    Ok(Loaded {
        report: None,
        offset: DVec3::ZERO,
        points: Vec::new(),
        labels: Vec::new(),
        instances: Vec::new(),
        deviation: None,
        info: bundle::Info::default(),
        cad: bundle::Cad::default(),
        segmented: Some((cloud, outcome)),
    })
}

pub fn compare(a: &CompareArgs) -> Result<(), Failure> {
    let inputs = [a.previous.as_path(), a.current.as_path()];
    let out = Output::create(&a.out, &inputs, &[])?;
    let bundle_out = match &a.bundle {
        Some(p) => Some(Output::create(p, &inputs, &[&a.out])?),
        None => None,
    };
    let previous = load(&a.previous, a.side, a)?;
    let current = load(&a.current, a.side, a)?;
    if bundle_out.is_some() && current.segmented.is_none() {
        return Err(Failure::Input(
            "--bundle writes the current survey's bundle from its scan: the current survey given \
             is a bundle already"
                .into(),
        ));
    }
    let names = (previous.name(&a.previous), current.name(&a.current));
    let mut change = compare_surveys(&previous.survey(), &current.survey(), (&names.0, &names.1))
        .map_err(Failure::Input)?;
    // Both bundles name their tank: two names are two tanks, whatever their plates say.
    let named = |i: &bundle::Info| {
        let n = format!("{} {}", i.vessel.trim(), i.tank.trim());
        Some(n.trim().to_string()).filter(|n| !n.is_empty())
    };
    if let (Some(p), Some(c)) = (named(&previous.info), named(&current.info)) {
        if p != c {
            change.warnings.push(format!(
                "the previous survey is of {p}, this one of {c}: is it the same tank?"
            ));
        }
    }
    let json = serde_json::to_string_pretty(&change).expect("change serialises") + "\n";
    out.write_bytes(json.as_bytes())?;
    if let (Some(out), Some((cloud, outcome))) = (bundle_out, &current.segmented) {
        let info = bundle::Info {
            vessel: a
                .vessel
                .clone()
                .unwrap_or_else(|| previous.info.vessel.clone()),
            tank: a.tank.clone().unwrap_or_else(|| previous.info.tank.clone()),
            date: a.date.clone(),
            ..previous.info.clone()
        };
        let carried = bundle::Previous {
            report: serde_json::to_value(previous.survey().report).expect("report serialises"),
            info: previous.info.clone(),
            change: serde_json::to_value(&change).expect("change serialises"),
        };
        let (bytes, _) = crate::bundle_bytes(
            cloud,
            outcome,
            info,
            previous.cad.clone(),
            a.points,
            Some(carried),
        )
        .map_err(|e| Failure::writing(out.path(), e))?;
        out.write_bytes(&bytes)?;
    }
    print_summary(&change);
    Ok(())
}

/// What changed, on stderr: the summary and every change beyond its ±.
fn print_summary(c: &Change) {
    eprintln!(
        "aligned by {} ({} iteration{}, residual {:.1} mm rms over {} plate points)",
        c.alignment.method,
        c.alignment.iterations,
        if c.alignment.iterations == 1 { "" } else { "s" },
        c.alignment.residual_rms_m * 1000.0,
        c.alignment.inliers
    );
    for d in &c.deformations {
        if d.status == "unchanged" {
            continue;
        }
        let mm = |v: Option<f64>| v.map_or("—".into(), |v| format!("{:+.0} mm", v * 1000.0));
        eprintln!(
            "  {:<15} {}: {} → {} ({} ± {:.0} mm)",
            d.status,
            printable(&d.location),
            mm(d.previous_depth_m),
            mm(d.current_depth_m),
            mm(d.change_m),
            d.change_uncertainty_m.unwrap_or(f64::NAN) * 1000.0
        );
    }
    for s in c.webframe_spacings.iter().chain(&c.stringer_spacings) {
        if s.detectable {
            eprintln!(
                "  spacing {}–{}: {:.3} → {:.3} m ({:+.3} m)",
                s.between[0], s.between[1], s.previous_m, s.current_m, s.change_m
            );
        }
    }
    for w in &c.warnings {
        eprintln!("warning: {}", printable(w));
    }
    eprintln!("{}", printable(&c.summary.text));
}

//! `tankseg table`: the fleet table ([`tankseg_core::fleet`]) of reports, bundles and folders
//! of them (a batch's output), written as CSV, Markdown or HTML.

use crate::failure::Failure;
use crate::output::Output;
use std::path::{Path, PathBuf};
use tankseg_core::fleet::{Drawing, DrawingText, FleetTable, Tank};
use tankseg_core::Report;
use tankseg_formats::bundle;

/// A tank read from a file: its name, report, and the drawing values its bundle carries.
struct Read {
    tank: Tank,
    drawing: Option<DrawingText>,
    path: PathBuf,
}

/// Where the table goes (none: Markdown on standard output).
pub struct TableOutputs {
    pub csv: Option<PathBuf>,
    pub markdown: Option<PathBuf>,
    pub html: Option<PathBuf>,
}

pub fn table(
    inputs: &[PathBuf],
    drawing: Option<&Path>,
    out: &TableOutputs,
) -> Result<(), Failure> {
    let mut read = Vec::new();
    for input in inputs {
        if input.is_dir() {
            read.extend(folder(input)?);
        } else {
            read.push(tank(input, None)?);
        }
    }
    if read.is_empty() {
        return Err(Failure::Input(
            "no report.json or .tankseg bundle among the inputs".into(),
        ));
    }
    let drawing = match drawing {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
            let typed: DrawingText = serde_json::from_str(&text).map_err(|e| {
                Failure::Input(format!(
                    "{}: not a drawing file ({e}); it is JSON with webframe_spacing_m, \
                     stringer_spacings_m, stiffener_spacing_m and tolerance_m, as typed in the page",
                    path.display()
                ))
            })?;
            Drawing::read(&typed).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?
        }
        // The first bundle's drawing values, as its sender typed them.
        None => match read.iter().find_map(|r| r.drawing.clone()) {
            Some(typed) => Drawing::read(&typed).unwrap_or_default(),
            None => Drawing::default(),
        },
    };
    let drawing = Drawing {
        tolerance_m: if drawing.tolerance_m > 0.0 {
            drawing.tolerance_m
        } else {
            tankseg_core::fleet::DEFAULT_TOLERANCE_M
        },
        ..drawing
    };
    let (tanks, paths): (Vec<Tank>, Vec<PathBuf>) =
        read.into_iter().map(|r| (r.tank, r.path)).unzip();
    let links: Vec<Option<String>> = (paths.iter())
        .map(|p| Some(p.display().to_string()))
        .collect();
    let paths: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
    let table = FleetTable::of(&tanks, &drawing);
    let mut written = Vec::new();
    let targets: [(&Option<PathBuf>, String); 3] = [
        (&out.csv, table.csv()),
        (&out.markdown, table.markdown()),
        (&out.html, table.html(&links)),
    ];
    for (path, text) in targets {
        if let Some(path) = path {
            Output::create(path, &paths, &written)?.write_bytes(text.as_bytes())?;
            written.push(path.as_path());
        }
    }
    if written.is_empty() {
        print!("{}", table.markdown());
    }
    Ok(())
}

/// Every tank in a folder: its bundles, and its report.json files that no bundle beside them
/// carries (a batch writes both per row); a row's folder names it where its bundle does not.
fn folder(dir: &Path) -> Result<Vec<Read>, Failure> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Failure::Input(format!("{}: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    let mut out = Vec::new();
    let (bundles, reports): (Vec<&PathBuf>, Vec<&PathBuf>) = entries
        .iter()
        .filter(|p| p.is_file())
        .filter(|p| {
            let name = p.file_name().unwrap_or_default().to_string_lossy();
            name.ends_with(".tankseg") || name.ends_with("report.json")
        })
        .partition(|p| p.extension().is_some_and(|e| e == "tankseg"));
    let chosen = if bundles.is_empty() { reports } else { bundles };
    let named = dir.file_name().map(|n| n.to_string_lossy().into_owned());
    for p in chosen {
        out.push(tank(p, named.clone())?);
    }
    for sub in entries.iter().filter(|p| p.is_dir()) {
        out.extend(folder(sub)?);
    }
    Ok(out)
}

/// A report.json or a bundle; its name: the bundle's vessel and tank, else `folder`'s or the
/// file's.
fn tank(path: &Path, folder: Option<String>) -> Result<Read, Failure> {
    let bytes =
        std::fs::read(path).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
    let file_name = || {
        let stem = path
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        folder
            .clone()
            .filter(|_| stem == "report" || stem == "bundle")
            .unwrap_or(stem)
    };
    if bytes.starts_with(bundle::MAGIC) {
        let b =
            bundle::read(&bytes).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
        let report: Report = serde_json::from_value(b.meta.report).map_err(|e| {
            Failure::Input(format!(
                "{}: its report cannot be read: {e}",
                path.display()
            ))
        })?;
        let info = &b.meta.info;
        let name = [info.vessel.as_str(), info.tank.as_str()]
            .iter()
            .filter(|s| !s.trim().is_empty())
            .copied()
            .collect::<Vec<_>>()
            .join(" ");
        let cad = &b.meta.cad;
        let drawing = DrawingText {
            webframe_spacing_m: cad.webframe_spacing_m.clone(),
            stringer_spacings_m: cad.stringer_spacings_m.clone(),
            stiffener_spacing_m: cad.stiffener_spacing_m.clone(),
            tolerance_m: cad.tolerance_m.clone(),
        };
        let typed = [
            &drawing.webframe_spacing_m,
            &drawing.stringer_spacings_m,
            &drawing.stiffener_spacing_m,
        ]
        .iter()
        .any(|t| !t.trim().is_empty());
        return Ok(Read {
            tank: Tank {
                name: if name.is_empty() { file_name() } else { name },
                report,
            },
            drawing: typed.then_some(drawing),
            path: path.to_path_buf(),
        });
    }
    let report: Report = serde_json::from_slice(&bytes).map_err(|e| {
        Failure::Input(format!(
            "{}: neither a tankseg report.json nor a .tankseg bundle ({e})",
            path.display()
        ))
    })?;
    Ok(Read {
        tank: Tank {
            name: file_name(),
            report,
        },
        drawing: None,
        path: path.to_path_buf(),
    })
}

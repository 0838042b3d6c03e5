//! `tankseg table`: the fleet table ([`tankseg_core::fleet`]) of reports, bundles and folders
//! of them (a batch's output), written as CSV, Markdown or HTML.

use crate::failure::Failure;
use crate::output::Output;
use std::path::{Path, PathBuf};
use tankseg_core::fleet::{Drawing, DrawingText, FleetTable, Tank};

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
    let given = match drawing {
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
            Some((path, typed))
        }
        None => None,
    };
    let carried = read.iter().filter_map(|r| r.drawing.as_ref());
    let drawing = Drawing::chosen(given.as_ref().map(|g| &g.1), carried).map_err(|e| {
        let path = given
            .as_ref()
            .map(|g| g.0.display().to_string())
            .unwrap_or_default();
        Failure::Input(format!("{path}: {e}"))
    })?;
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
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    let read = tankseg_formats::fleet::fleet_tank(&bytes, &stem, folder.as_deref())
        .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
    Ok(Read {
        tank: read.tank,
        drawing: read.drawing,
        path: path.to_path_buf(),
    })
}

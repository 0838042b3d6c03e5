//! A tank of the fleet table ([`tankseg_core::fleet`]) from the file it comes in: a report.json,
//! or a bundle (named by its vessel and tank, carrying the drawing values its sender typed).
//! The CLI's `tankseg table` and the page's *Open several…* read tanks alike through this.

use crate::bundle;
use tankseg_core::fleet::{DrawingText, Tank};
use tankseg_core::Report;

/// A tank read from a file, and the drawing values its bundle carries (where any was typed).
pub struct FleetTank {
    pub tank: Tank,
    pub drawing: Option<DrawingText>,
    /// It came in a bundle (the page can open it).
    pub bundle: bool,
}

/// Reads a report.json or a bundle's bytes; `file_name` names the tank where no bundle does
/// (a file called report or bundle is named by `folder`, where given: a batch's row folder).
pub fn fleet_tank(
    bytes: &[u8],
    file_stem: &str,
    folder: Option<&str>,
) -> Result<FleetTank, String> {
    let file_name = || match folder {
        Some(f) if file_stem == "report" || file_stem == "bundle" => f.to_string(),
        _ => file_stem.to_string(),
    };
    if bytes.starts_with(bundle::MAGIC) {
        let b = bundle::read(bytes).map_err(|e| e.to_string())?;
        let report: Report = serde_json::from_value(b.meta.report)
            .map_err(|e| format!("its report cannot be read: {e}"))?;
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
        return Ok(FleetTank {
            tank: Tank {
                name: if name.is_empty() { file_name() } else { name },
                report,
            },
            drawing: typed.then_some(drawing),
            bundle: true,
        });
    }
    let report: Report = serde_json::from_slice(bytes)
        .map_err(|e| format!("neither a tankseg report.json nor a .tankseg bundle ({e})"))?;
    Ok(FleetTank {
        tank: Tank {
            name: file_name(),
            report,
        },
        drawing: None,
        bundle: false,
    })
}

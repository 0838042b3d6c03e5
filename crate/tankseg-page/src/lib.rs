//! tankseg's page module: the WebAssembly the page's main thread runs (the pipeline runs in the
//! compute worker, `tankseg-wasm`). It holds the result on screen as a [`Scene`] and draws it with
//! the viewer's renderer, writes the files a user downloads or shares from it (labels PLY/LAZ, the
//! results bundle), opens bundles, and gives the page the contract's tables so that the JS holds
//! no copy of them. The JS shell (`web/`) only wires the page to it.

mod files;
#[cfg(target_arch = "wasm32")]
mod viewer;

pub use files::{bundle_file, labels_file, open_bundle};
#[cfg(target_arch = "wasm32")]
pub use viewer::{read_bundle, OpenedBundle, Viewer};

use tankseg_core::{Class, Stage};
use tankseg_viewer::scene::{DimensionKind, Scene};
use wasm_bindgen::prelude::*;

pub use tankseg_panic::{panic_for_test, take_panic_message};

/// Installs the hook that keeps a panic's message: the page reports it in its banner instead of
/// leaving a dead view (see `tankseg_panic`).
#[wasm_bindgen(start)]
pub fn start() {
    tankseg_panic::install();
}

/// The contract's classes (`slot`, `code`, `key`, `name`, `colour`, `hull`), JSON: the page's
/// legend and tables name and colour them from here.
#[wasm_bindgen]
pub fn class_table() -> String {
    serde_json::to_string(&Class::table()).expect("the table serialises")
}

/// tankseg's version, as report.json's `tankseg_version` gives it.
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

/// The page's demo tank (`tankseg_synth::demo_params`): its points and seed, JSON.
#[wasm_bindgen]
pub fn demo_tank() -> String {
    serde_json::json!({"points": tankseg_synth::DEMO_POINTS, "seed": tankseg_synth::DEMO_SEED})
        .to_string()
}

/// Whether a file starting with `head` is a results bundle (its magic, docs/bundle-format.md).
#[wasm_bindgen]
pub fn is_bundle(head: &[u8]) -> bool {
    head.starts_with(tankseg_formats::bundle::MAGIC)
}

/// The run's stages (`key` of `timings_ms`, `name` for progress), in order, JSON.
#[wasm_bindgen]
pub fn stage_table() -> String {
    serde_json::to_string(&Stage::table()).expect("the table serialises")
}

/// The extensions of every scan format tankseg reads, for the file picker (".ply,.las,…").
#[wasm_bindgen]
pub fn scan_accept() -> String {
    tankseg_formats::Format::accept()
}

/// The permissible distortion limits (`key` as in the config's `findings.limits`, `name`, the
/// report's `surfaces` it grades, the default `limit_m`), JSON: the page's limits inputs.
#[wasm_bindgen]
pub fn limit_table() -> String {
    let limits = tankseg_core::config::DistortionLimits::default();
    let rows: Vec<serde_json::Value> = limits
        .table()
        .iter()
        .map(|(key, name, classes, limit_m)| {
            let surfaces: Vec<&str> = classes.iter().map(|c| c.key()).collect();
            serde_json::json!({"key": key, "name": name, "surfaces": surfaces, "limit_m": limit_m})
        })
        .collect();
    serde_json::Value::Array(rows).to_string()
}

/// The spacings' symbols by kind (`{"webframe": "Δx", "stringer": "Δz"}`), JSON, as the view's
/// dimensions write them.
#[wasm_bindgen]
pub fn spacing_symbols() -> String {
    let symbols: serde_json::Map<String, serde_json::Value> = DimensionKind::ALL
        .iter()
        .map(|k| (k.key().to_string(), k.symbol().into()))
        .collect();
    serde_json::Value::Object(symbols).to_string()
}

/// A drawing value as typed (`kind`: `webframe`, `stringers`, `stiffener` or `tolerance`), read
/// as people write it (`tankseg_core::drawing::read`), JSON: `{"values_m": [..], "said": ".."}`,
/// or `null` where empty; an error says what cannot be meant.
#[wasm_bindgen]
pub fn read_drawing_value(kind: &str, text: &str) -> Result<String, JsError> {
    use tankseg_core::drawing::{read, DrawingValue};
    let kind = match kind {
        "webframe" => DrawingValue::WebframeSpacing,
        "stringers" => DrawingValue::StringerSpacings,
        "stiffener" => DrawingValue::StiffenerSpacing,
        "tolerance" => DrawingValue::Tolerance,
        other => return Err(JsError::new(&format!("no drawing value {other}"))),
    };
    let read = read(kind, text).map_err(|e| JsError::new(&e))?;
    let json = read.map(|u| serde_json::json!({"values_m": u.values_m, "said": u.said}));
    Ok(serde_json::Value::from(json).to_string())
}

/// The fleet table (the paper's Table I for a fleet, `tankseg_core::fleet`) of reports and
/// bundles opened together (`files`: each file's bytes, `names`: their file names): JSON `{table,
/// legend, bundles}` — `bundles[k]`: tank k came in a bundle, which the page can open. The
/// drawing is the first bundle's, as `tankseg table` takes it, else the page's
/// (`drawing_json`, as `DrawingText`; all empty: none). A file that is neither is an error
/// naming it.
#[wasm_bindgen]
pub fn fleet_table(
    files: js_sys::Array,
    names: Vec<String>,
    drawing_json: &str,
) -> Result<String, JsError> {
    use tankseg_core::fleet::{Drawing, DrawingText, FleetTable};
    let mut read = Vec::new();
    for (bytes, name) in files.iter().zip(&names) {
        let bytes = js_sys::Uint8Array::new(&bytes).to_vec();
        let stem = std::path::Path::new(name)
            .file_stem()
            .map_or(name.clone(), |s| s.to_string_lossy().into_owned());
        let tank = tankseg_formats::fleet::fleet_tank(&bytes, &stem, None)
            .map_err(|e| JsError::new(&format!("{name}: {e}")))?;
        read.push(tank);
    }
    if read.is_empty() {
        return Err(JsError::new("no report.json or .tankseg bundle given"));
    }
    let typed: DrawingText = serde_json::from_str(drawing_json)
        .map_err(|e| JsError::new(&format!("bad drawing values: {e}")))?;
    let carried = read.iter().any(|r| r.drawing.is_some());
    let given = !carried
        && [
            &typed.webframe_spacing_m,
            &typed.stringer_spacings_m,
            &typed.stiffener_spacing_m,
        ]
        .iter()
        .any(|t| !t.trim().is_empty());
    let drawing = Drawing::chosen(
        given.then_some(&typed),
        read.iter().filter_map(|r| r.drawing.as_ref()),
    )
    .map_err(|e| JsError::new(&e))?;
    let bundles: Vec<bool> = read.iter().map(|r| r.bundle).collect();
    let tanks: Vec<_> = read.into_iter().map(|r| r.tank).collect();
    let table = FleetTable::of(&tanks, &drawing);
    let json = serde_json::json!({"table": table, "legend": table.legend(), "bundles": bundles});
    Ok(json.to_string())
}

/// Where the drawing's spacings and the members found (`positions`, increasing, as the list
/// orders them) disagree in number (`tankseg_core::drawing::count_mismatch`; `lo`, `hi`: the
/// tank's ends on that axis where known), JSON: the ways the scan cannot tell apart, `[{"not_found":
/// [positions], "not_drawn": [indices]}]`, best first; `[]` where they agree.
#[wasm_bindgen]
pub fn drawing_count_mismatch(
    positions: Vec<f64>,
    spacings: Vec<f64>,
    lo: Option<f64>,
    hi: Option<f64>,
) -> String {
    let within = lo.zip(hi);
    let ways = tankseg_core::drawing::count_mismatch(&positions, &spacings, within);
    let json: Vec<serde_json::Value> = ways
        .into_iter()
        .map(|m| serde_json::json!({"not_found": m.not_found, "not_drawn": m.not_drawn}))
        .collect();
    serde_json::Value::from(json).to_string()
}

/// The rule a deformation is found by, with the defaults the page runs on (`detection_sigmas`,
/// `min_detection_m` of the config's findings), JSON: the findings' note says it.
#[wasm_bindgen]
pub fn detection_rule() -> String {
    let f = tankseg_core::config::FindingsConfig::default();
    serde_json::json!({"detection_sigmas": f.detection_sigmas, "min_detection_m": f.min_detection_m})
        .to_string()
}

/// A scene from the worker's result: positions (x, y, z per point relative to `offset`, the input
/// coordinates of the local origin), labels, instances, the deviation map (if any) and
/// report.json.
pub fn scene_of_result(
    positions: Vec<f32>,
    labels: Vec<u8>,
    instances: Vec<u16>,
    deviation: Option<Vec<f32>>,
    offset: &[f64],
    report_json: &str,
) -> Result<Scene, String> {
    let report = serde_json::from_str(report_json).map_err(|e| format!("bad report: {e}"))?;
    let offset: [f64; 3] = offset
        .try_into()
        .map_err(|_| "the offset must hold three numbers".to_string())?;
    let mut scene = Scene::new(positions, labels, instances, offset.into(), report)?;
    if let Some(d) = deviation {
        scene.set_deviation(d)?;
    }
    Ok(scene)
}

//! `--config` files and `tankseg config`.

use crate::args::RunArgs;
use crate::failure::Failure;
use crate::text;
use std::path::Path;
use tankseg_core::Config;

/// The config a run's `--config` file gives (the defaults without one), checked against its
/// bounds, with `--up` and `--units` where given.
pub fn load_config(run: &RunArgs) -> Result<Config, Failure> {
    let mut cfg = match &run.config {
        Some(path) => read_config(path)?,
        None => Config::default(),
    };
    if let Some(up) = run.up.0 {
        cfg.frame.up = Some(up);
    }
    if let Some(units) = run.units.0 {
        cfg.frame.units = Some(units);
    }
    Ok(cfg)
}

fn read_config(path: &Path) -> Result<Config, Failure> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read the config {}: {e}", path.display()))?;
    let cfg: Config =
        serde_json::from_str(&text).map_err(|e| format!("bad config {}: {e}", path.display()))?;
    cfg.validate()
        .map_err(|e| format!("bad config {}: {e}", path.display()))?;
    Ok(cfg)
}

/// `tankseg config`: the parameters, each with its default and bound over its description; or
/// the defaults as a config file. A reader that stops early (`| head`) ends it quietly.
pub fn print_config(json: bool) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = (|| -> std::io::Result<()> {
        if json {
            let defaults = serde_json::to_string_pretty(&Config::default()).expect("serialises");
            return writeln!(out, "{defaults}");
        }
        for p in Config::parameters() {
            writeln!(
                out,
                "{} = {}    ({})",
                p.key,
                p.default,
                p.bound.describe(&p.key)
            )?;
            for line in text::wrapped(&p.description, 92) {
                writeln!(out, "    {line}")?;
            }
        }
        Ok(())
    })();
}

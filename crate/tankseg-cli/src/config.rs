//! `--config` files and `tankseg config`.

use crate::failure::Failure;
use crate::text;
use std::path::Path;
use tankseg_core::Config;

/// The config a `--config` file gives (the defaults without one), checked against its bounds.
pub fn load_config(path: Option<&Path>) -> Result<Config, Failure> {
    let Some(path) = path else {
        return Ok(Config::default());
    };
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

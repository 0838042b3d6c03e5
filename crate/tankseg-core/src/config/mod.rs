//! Every tunable of the pipeline, in one place. Defaults are the paper's values where it gives one
//! (cited as "paper:"); the rest are ours, each with why.
//!
//! Thresholds the paper gives as point counts (histogram peak heights of 500 points on ~10 M-point
//! clouds) are scaled with the cloud: the threshold used is `min_peak_points × points_used /
//! reference_points`, so a 1 M-point scan of the same tank needs 50 points per bin and a 30 M-point
//! scan 1 500. Histogram counts of a given structure grow in proportion to the points of the whole
//! scan, so this keeps the same structures above threshold at any density ([`PeakConfig`]).
//!
//! Each section is declared with [`section!`]: every tunable's name, type, default, bound and
//! description together, so that [`Config::validate`] checks a config file against the same
//! declaration, and `tankseg config` lists them all ([`Config::parameters`]).
//!
//! Not here: constants that change how fast a result is reached, never the result (the neighbour
//! search's and the labels' grids' cell sizes, chunk sizes), and statistical constants (the 1.96
//! of a 95 % interval); each stays beside its code with its reason.

mod bounds;
mod findings;
mod structure;

pub use bounds::{Bound, ConfigError, Parameter, Tunable};
pub use findings::{DistortionLimits, FindingsConfig, StatisticsConfig};
pub use structure::{
    ConfidenceConfig, FrameConfig, HopperConfig, HullConfig, LabelConfig, PreprocessConfig,
    RansacConfig, StiffenerWebConfig, StringerConfig, WebframeConfig,
};

use bounds::section;

section! {
    pub struct Config {
        /// Seed of every random choice (RANSAC); a fixed seed gives identical output on any thread count.
        seed: u64 = 0x7a5e6, Any;
        /// Each guided fit draws from its own stream of `seed`.
        streams: SeedStreams = SeedStreams::default(), Section;
        preprocess: PreprocessConfig = PreprocessConfig::default(), Section;
        ransac: RansacConfig = RansacConfig::default(), Section;
        frame: FrameConfig = FrameConfig::default(), Section;
        hull: HullConfig = HullConfig::default(), Section;
        hopper: HopperConfig = HopperConfig::default(), Section;
        webframes: WebframeConfig = WebframeConfig::default(), Section;
        stringers: StringerConfig = StringerConfig::default(), Section;
        /// How the paper's point-count thresholds scale with the cloud (shared by webframes and
        /// stringer decks).
        peaks: PeakConfig = PeakConfig::default(), Section;
        labels: LabelConfig = LabelConfig::default(), Section;
        findings: FindingsConfig = FindingsConfig::default(), Section;
        sampling: SamplingConfig = SamplingConfig::default(), Section;
        confidence: ConfidenceConfig = ConfidenceConfig::default(), Section;
    }
}

section! {
    /// Salts that give each guided fit its own random stream of [`Config::seed`] (ours: any distinct
    /// values do; fits with several hypotheses sets also mix in their index).
    pub struct SeedStreams {
        /// The outer side shell's fit, which refines the frame.
        shell: u64 = 0x5e11, Any;
        /// Plus the surface's label code.
        hull: u64 = 0x4011, Any;
        /// The hopper's fit.
        hopper: u64 = 0x4099e, Any;
        /// Each webframe's fits.
        webframes: u64 = 0x3eb0, Any;
        /// Each stringer deck's fit.
        stringers: u64 = 0x57a1, Any;
        /// The largest horizontal plate, which levels a tilted scan.
        level: u64 = 0x1e7e1, Any;
    }
}

section! {
    /// The paper's histogram peak heights are point counts at its cloud size; see the module doc.
    pub struct PeakConfig {
        /// Cloud size the paper's point-count thresholds refer to. Paper: "approximately 10 million".
        reference_points: f32 = 10_000_000.0, Positive;
        /// A scaled peak height is never below this many points (ours: a tiny cloud's threshold would
        /// otherwise fall to one or two points, and every stray bin would be a peak).
        min_points: f32 = 5.0, Positive;
    }
}

section! {
    /// Scans of more points than `max_points` are segmented on an even random sample of that many,
    /// then every point is labelled from the structures found ([`crate::stages::sample`]). Ours: the
    /// paper's scans are ~10 M points; a sample of that size keeps its density, and the neighbour
    /// search and memory grow faster than the points beyond it. Front ends lower it to what their
    /// memory holds.
    pub struct SamplingConfig {
        /// Scans of more points are segmented on an even sample of this many, every point then
        /// labelled (ours: the paper's ~10 M; front ends lower it to their memory).
        max_points: usize = 12_000_000, AtLeast(1);
    }
}

impl Config {
    /// Checks a config file's values: each against the bound declared with it, then those that
    /// must agree with each other.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check("", Bound::Section)?;
        // (key, value) at most (key, value): each pair a lower and an upper end.
        // As written: 0.3, not the 0.30000001 of an f32 widened.
        let f = |v: f32| v.to_string().parse().unwrap_or(v as f64);
        let c = &self.confidence;
        let fr = &self.frame;
        let st = &self.findings.statistics;
        let pairs = [
            (
                ("preprocess.min_points", self.preprocess.min_points as f64),
                ("sampling.max_points", self.sampling.max_points as f64),
            ),
            (
                ("frame.min_extent_m", f(fr.min_extent_m)),
                ("frame.max_extent_m", f(fr.max_extent_m)),
            ),
            (
                ("frame.units_min_spacing_m", f(fr.units_min_spacing_m)),
                ("frame.units_max_spacing_m", f(fr.units_max_spacing_m)),
            ),
            (
                ("frame.level_min_tilt_deg", f(fr.level_min_tilt_deg)),
                ("frame.level_max_tilt_deg", f(fr.level_max_tilt_deg)),
            ),
            (
                ("frame.level_plate_cone_deg", f(fr.level_plate_cone_deg)),
                ("frame.level_narrow_cone_deg", f(fr.level_narrow_cone_deg)),
            ),
            (
                ("frame.level_narrow_cone_deg", f(fr.level_narrow_cone_deg)),
                ("frame.level_search_cone_deg", f(fr.level_search_cone_deg)),
            ),
            (
                ("confidence.few_points_share", f(c.few_points_share)),
                ("confidence.sparse_points_share", f(c.sparse_points_share)),
            ),
            (
                (
                    "findings.statistics.min_calibration_fits",
                    st.min_calibration_fits as f64,
                ),
                (
                    "findings.statistics.calibration_fits",
                    st.calibration_fits as f64,
                ),
            ),
        ];
        for ((low_key, low), (high_key, high)) in pairs {
            if low > high {
                return Err(ConfigError {
                    key: low_key.into(),
                    must_be: format!("at most {high_key} ({high})"),
                    got: low.to_string(),
                });
            }
        }
        Ok(())
    }

    /// Every tunable, by its key in a config file, with its default, bound and description.
    pub fn parameters() -> Vec<Parameter> {
        let mut out = Vec::new();
        Config::default().parameters("", Bound::Section, "", &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::{Bound, Config};

    /// Where in a config one parameter lives.
    type Field = fn(&mut Config) -> &mut f32;

    #[test]
    fn an_angle_outside_0_to_90_degrees_or_nan_is_refused_by_name() {
        assert_eq!(Config::default().validate(), Ok(()));
        let setters: [(&str, Field); 3] = [
            ("frame.shell_normal_angle_deg", |c| {
                &mut c.frame.shell_normal_angle_deg
            }),
            ("labels.stiffener_web_min_tilt_deg", |c| {
                &mut c.labels.stiffener_web_min_tilt_deg
            }),
            ("findings.normal_angle_deg", |c| {
                &mut c.findings.normal_angle_deg
            }),
        ];
        for (name, at) in setters {
            for bad in [f32::NAN, 0.0, 90.0, -10.0] {
                let mut cfg = Config::default();
                *at(&mut cfg) = bad;
                let e = cfg.validate().unwrap_err().to_string();
                assert!(e.starts_with(&format!("{name} must be an angle")), "{e}");
            }
        }
    }

    /// The keys the parameters list are exactly the config file's: every value a user can set
    /// has a declared bound, and a description unless its neighbour's covers it.
    #[test]
    fn every_key_of_a_config_file_is_declared_with_its_bound() {
        fn leaves(v: &serde_json::Value, at: &str, out: &mut Vec<String>) {
            match v.as_object() {
                Some(o) => o
                    .iter()
                    .for_each(|(k, v)| leaves(v, &super::bounds::key_of(at, k), out)),
                None => out.push(at.to_string()),
            }
        }
        let mut file = Vec::new();
        leaves(
            &serde_json::to_value(Config::default()).unwrap(),
            "",
            &mut file,
        );
        let mut declared: Vec<String> = Config::parameters().into_iter().map(|p| p.key).collect();
        file.sort();
        declared.sort();
        assert_eq!(file, declared);
        assert!(file.len() > 120, "{}", file.len());
        let undescribed: Vec<_> = Config::parameters()
            .into_iter()
            .filter(|p| p.description.is_empty() && p.bound != Bound::Section)
            .map(|p| p.key)
            .collect();
        assert!(undescribed.len() <= 12, "{undescribed:?}");
    }

    /// A share above 1, a negative count's stand-in (a zero where at least one is needed) and
    /// contradicting extents are refused, each naming its key and what it must be.
    #[test]
    fn shares_counts_and_pairs_are_refused_by_name() {
        let refusal = |edit: fn(&mut Config)| {
            let mut cfg = Config::default();
            edit(&mut cfg);
            cfg.validate().unwrap_err().to_string()
        };
        assert_eq!(
            refusal(|c| c.hull.min_coverage = 1.5),
            "hull.min_coverage must be a share above 0 and at most 1 (got 1.5)"
        );
        assert_eq!(
            refusal(|c| c.webframes.bins = 2),
            "webframes.bins must be a number from 3 to 100000 (got 2)"
        );
        // Sizes and counts whose extremes would allocate without bound or never end (a
        // helper's hunt: a 1 µm hull coverage cell asked for 553 TB; a 1 km exclusion margin
        // and a 1e9-sweep bridge ran on for minutes).
        assert_eq!(
            refusal(|c| c.hull.coverage_cell_m = 1e-6),
            "hull.coverage_cell_m must be a number of metres from 0.05 to 10 (got 0.000001)"
        );
        assert_eq!(
            refusal(|c| c.findings.exclusion_margin_m = 1e6),
            "findings.exclusion_margin_m must be a number of metres from 0 to 10 (got 1000000)"
        );
        assert_eq!(
            refusal(|c| c.findings.statistics.bridge_iterations = 1_000_000_000),
            "findings.statistics.bridge_iterations must be a number from 1 to 10000 (got 1000000000)"
        );
        // Pairs name both ends.
        assert_eq!(
            refusal(|c| c.confidence.few_points_share = 0.9),
            "confidence.few_points_share must be at most confidence.sparse_points_share (0.3) (got 0.9)"
        );
        assert_eq!(
            refusal(|c| c.findings.statistics.calibration_fits = 4),
            "findings.statistics.min_calibration_fits must be at most findings.statistics.calibration_fits (4) (got 12)"
        );
        assert_eq!(
            refusal(|c| c.findings.limits.hopper_m = -0.01),
            "findings.limits.hopper_m must be a positive number of metres (got -0.01)"
        );
        assert_eq!(
            refusal(|c| c.findings.min_area_m2 = 0.0),
            "findings.min_area_m2 must be a positive number of square metres (got 0)"
        );
        assert_eq!(
            refusal(|c| c.frame.min_extent_m = 200.0),
            "frame.min_extent_m must be at most frame.max_extent_m (150) (got 200)"
        );
        assert_eq!(
            refusal(|c| c.peaks.reference_points = f32::INFINITY),
            "peaks.reference_points must be a positive number (got inf)"
        );
    }
}

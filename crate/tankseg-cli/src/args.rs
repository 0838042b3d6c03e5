//! The command line's arguments (clap).

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use tankseg_core::Side;

#[derive(Parser)]
#[command(
    name = "tankseg",
    version,
    about = "Semantic segmentation of LiDAR scans of ship cargo tanks"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Segment a scan: hull surfaces, webframes, stringer decks; print a summary, write report and labels.
    Segment {
        #[arg(help = format!("The scan: {} (detected from the content)", tankseg_formats::Format::list()))]
        scan: PathBuf,
        /// Which side of the ship the tank is on: port or starboard.
        #[arg(long)]
        side: Side,
        /// Write report.json (the output contract) here.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Write the per-point labels here: `.ply` (the contract's labels PLY), or `.las` / `.laz`
        /// (classification 64 + label, instance in the point source ID, segment colours in RGB).
        #[arg(long)]
        labels: Option<PathBuf>,
        /// Write the members table here as CSV (every hull surface, webframe, stringer deck and
        /// stiffener: its place from the datum, frame, seen share, holes, deformations,
        /// confidence).
        #[arg(long)]
        members: Option<PathBuf>,
        #[command(flatten)]
        run: RunArgs,
    },
    /// Generate a synthetic drone scan of a cargo tank, with its exact truth.
    Generate(GenerateArgs),
    /// Segment a scan and write a results bundle (.tankseg) a ship owner can open in the page.
    Share(ShareArgs),
    /// Convert a scan to another format (by the output's extension).
    Convert {
        input: PathBuf,
        output: PathBuf,
        /// Most points to read (default: what this machine's memory allows).
        #[arg(long)]
        max_points: Option<u64>,
    },
    /// Time every stage on a generated scan (default 10 M points): medians and peak memory.
    Bench {
        #[arg(long, default_value_t = 10_000_000)]
        points: usize,
        #[arg(long, default_value_t = 3)]
        runs: usize,
        /// Benchmark this scan instead of a generated one (needs --side).
        #[arg(long)]
        scan: Option<PathBuf>,
        #[arg(long, default_value = "starboard")]
        side: Side,
        /// Time reading the scan in every format instead (throughput and memory per format).
        #[arg(long)]
        formats: bool,
        /// Fail (exit 4) when the median end-to-end time is above this, s: a gate on speed.
        #[arg(long)]
        max_seconds: Option<f64>,
        /// Fail (exit 4) when the median peak RSS is above this, GB: a gate on memory.
        #[arg(long)]
        max_rss_gb: Option<f64>,
    },
    /// List every pipeline parameter a --config file may set: its key, default, bound and what
    /// it does (with the source of its default).
    Config {
        /// Write the defaults as a config file instead (JSON), to copy and edit.
        #[arg(long)]
        json: bool,
    },
    /// The paper's Table I for a fleet: sister tanks' webframe, stringer deck and stiffener
    /// spacings side by side against the drawing, each tank's deviation, beyond the tolerance
    /// marked. Markdown on standard output unless --csv, --markdown or --html say where.
    Table {
        /// report.json files, .tankseg bundles (named by their vessel and tank), or folders
        /// holding them (a batch's output).
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// The drawing: JSON with webframe_spacing_m, stringer_spacings_m (top first),
        /// stiffener_spacing_m and tolerance_m, written as in the page ("4,85", "4850 mm",
        /// "5.53, 5.53, 3.20"). Default: the first bundle's drawing values.
        #[arg(long)]
        drawing: Option<PathBuf>,
        #[arg(long)]
        csv: Option<PathBuf>,
        #[arg(long)]
        markdown: Option<PathBuf>,
        /// A standalone HTML page, each tank's column linked to its file.
        #[arg(long)]
        html: Option<PathBuf>,
    },
    /// Segment every scan of a manifest (CSV: scan,side,vessel,tank,drawing,frames) into a
    /// folder, a subfolder per row (report.json, labels.laz, bundle.tankseg, status.json); a
    /// shard of it on an array-job engine (Kubernetes, Slurm, AWS Batch); rows done for the same
    /// input are skipped. Exit 2 when only bad scans failed (not worth retrying).
    Batch(BatchArgs),
    /// A survey against the previous one of the same tank: aligned by the structural datum and
    /// refined on the hull plates; each spacing's change, each deformation new, grown, shrunk,
    /// unchanged or gone (its depth change ± at 95 %), coverage gained and lost; change.json.
    Compare(CompareArgs),
    /// Generate the built-in demo tank (the page's), segment it and compare with its truth.
    Demo {
        #[arg(long, default_value_t = tankseg_synth::DEMO_POINTS)]
        points: usize,
        #[arg(long, default_value = "starboard")]
        side: Side,
    },
}

#[derive(Args)]
pub struct BatchArgs {
    /// The manifest: CSV with a header; scan paths and drawing files relative to its folder.
    pub manifest: PathBuf,
    /// The output folder (shared by every shard).
    #[arg(long)]
    pub out: PathBuf,
    /// Take shard I of N (every N-th row from row I, I from 0). Default: the index of a
    /// Kubernetes Indexed Job (JOB_COMPLETION_INDEX), a Slurm array (SLURM_ARRAY_TASK_ID) or an
    /// AWS Batch array (AWS_BATCH_JOB_ARRAY_INDEX), else every row.
    #[arg(long)]
    pub shard: Option<crate::batch::Shard>,
    /// How many shards there are, where the engine does not say (a Kubernetes Job's
    /// completions).
    #[arg(long)]
    pub shards: Option<usize>,
    /// Points kept in each row's bundle (an even sample of the cloud).
    #[arg(long, default_value_t = 2_000_000)]
    pub bundle_points: usize,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Args)]
pub struct CompareArgs {
    /// The previous survey: a .tankseg bundle (or a scan, with --side).
    pub previous: PathBuf,
    /// The current survey: a scan (with --side) or a bundle.
    pub current: PathBuf,
    /// Write change.json here (docs/change-format.md).
    #[arg(long)]
    pub out: PathBuf,
    /// The tank's side, for a survey given as a scan.
    #[arg(long)]
    pub side: Option<Side>,
    /// Also write the current survey's bundle here, carrying the previous survey's findings and
    /// the change (not its points); its vessel, tank and drawing values are the previous
    /// bundle's unless given.
    #[arg(long)]
    pub bundle: Option<PathBuf>,
    /// Points kept in that bundle.
    #[arg(long, default_value_t = 2_000_000)]
    pub points: usize,
    #[arg(long)]
    pub vessel: Option<String>,
    #[arg(long)]
    pub tank: Option<String>,
    /// The current survey's date.
    #[arg(long, default_value = "")]
    pub date: String,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Args)]
pub struct ShareArgs {
    pub scan: PathBuf,
    #[arg(long)]
    pub side: Side,
    #[arg(long)]
    pub out: PathBuf,
    /// Points kept in the bundle (an even sample of the cloud).
    #[arg(long, default_value_t = 2_000_000)]
    pub points: usize,
    #[arg(long, default_value = "")]
    pub title: String,
    #[arg(long, default_value = "")]
    pub vessel: String,
    #[arg(long, default_value = "")]
    pub tank: String,
    #[arg(long, default_value = "")]
    pub date: String,
    /// The survey's header: the vessel's IMO number, the inspector, the class society, the
    /// scanner.
    #[arg(long, default_value = "")]
    pub imo: String,
    #[arg(long, default_value = "")]
    pub inspector: String,
    #[arg(long, default_value = "")]
    pub class_society: String,
    #[arg(long, default_value = "")]
    pub scanner: String,
    /// Drawing values: the webframe spacing, the stringer spacings top first and the stiffener
    /// spacing (m).
    #[arg(long, default_value = "")]
    pub cad_webframe: String,
    #[arg(long, default_value = "")]
    pub cad_stringers: String,
    #[arg(long, default_value = "")]
    pub cad_stiffener: String,
    #[arg(long, default_value = "0.01")]
    pub tolerance: String,
    #[command(flatten)]
    pub run: RunArgs,
}

/// How a scan is segmented: the pipeline's parameters, which way is up, how many points.
#[derive(Args, Clone, Debug, Default)]
pub struct RunArgs {
    /// Pipeline parameters (JSON; missing fields keep the paper's defaults; `tankseg config`
    /// lists them).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Which axis of the scan is up: auto (found from the structure, +z unless the scan is a
    /// whole tank only another way up), or z, -z, y, -y, x, -x.
    #[arg(long, default_value = "auto", allow_hyphen_values = true)]
    pub up: Auto<tankseg_core::Axis>,
    /// The unit the scan is written in: auto (found from the tank's size and its members'
    /// spacings), or m, ft, mm, in, cm.
    #[arg(long, default_value = "auto")]
    pub units: Auto<tankseg_core::Units>,
    /// Most points to take on (default: what this machine's memory allows).
    #[arg(long)]
    pub max_points: Option<u64>,
    /// The ship's frame numbering, from the drawing: the aft-most webframe's frame number and the
    /// frame spacing in metres (e.g. 62,0.97); positions along the tank are then also given as
    /// "Fr. 64 + 0.35 m" and webframes named by their frame.
    #[arg(long, allow_hyphen_values = true)]
    pub frames: Option<tankseg_core::report::FrameNumbering>,
}

/// `--up`, `--units`: one of the choices, or `auto` (found from the scan).
#[derive(Clone, Copy, Debug)]
pub struct Auto<T>(pub Option<T>);

impl<T> Default for Auto<T> {
    fn default() -> Auto<T> {
        Auto(None)
    }
}

/// A choice `Auto` reads by its key.
pub trait Keyed: Sized + Copy + 'static {
    const WHAT: &'static str;
    const ALL: &'static [Self];
    fn key(self) -> &'static str;
}

impl Keyed for tankseg_core::Axis {
    const WHAT: &'static str = "axis";
    const ALL: &'static [Self] = &tankseg_core::Axis::ALL;
    fn key(self) -> &'static str {
        tankseg_core::Axis::key(self)
    }
}

impl Keyed for tankseg_core::Units {
    const WHAT: &'static str = "unit";
    const ALL: &'static [Self] = &tankseg_core::Units::ALL;
    fn key(self) -> &'static str {
        tankseg_core::Units::key(self)
    }
}

impl<T: Keyed> std::str::FromStr for Auto<T> {
    type Err = String;

    fn from_str(s: &str) -> Result<Auto<T>, String> {
        if s == "auto" {
            return Ok(Auto(None));
        }
        T::ALL
            .iter()
            .find(|t| t.key() == s)
            .map(|&t| Auto(Some(t)))
            .ok_or_else(|| {
                let keys: Vec<&str> = T::ALL.iter().map(|t| t.key()).collect();
                format!("'{s}' is no {}: auto, {}", T::WHAT, keys.join(", "))
            })
    }
}

#[derive(Args)]
pub struct GenerateArgs {
    #[arg(long)]
    pub side: Side,
    #[arg(long, default_value_t = 1_000_000)]
    pub points: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long, default_value_t = 5)]
    pub webframes: usize,
    #[arg(long, default_value_t = 4.85)]
    pub webframe_spacing: f32,
    /// Stringer deck heights above the bottom, m, top first (e.g. 19.5,13.97,8.44,5.24).
    #[arg(long, value_delimiter = ',')]
    pub stringers: Option<Vec<f32>>,
    /// Tank length, m (default: the webframes' span plus 2.8 m at each end).
    #[arg(long)]
    pub length: Option<f32>,
    /// Tank width (between the side shells) and height (bottom to deck), m.
    #[arg(long, default_value_t = 18.0)]
    pub width: f32,
    #[arg(long, default_value_t = 22.0)]
    pub height: f32,
    /// Walls the stringer decks run along: sides, outer, inner, bulkheads or all.
    #[arg(long, default_value = "sides")]
    pub stringer_walls: tankseg_synth::StringerWalls,
    /// Heights of the inner side's decks when they differ from --stringers, m, top first.
    #[arg(long, value_delimiter = ',')]
    pub inner_stringers: Option<Vec<f32>>,
    /// How far the stringer decks reach out from their wall, m (default 2.5).
    #[arg(long)]
    pub stringer_width: Option<f32>,
    /// Depth of the ring frames' webs from the plate inward, m (default 2.0).
    #[arg(long)]
    pub ring_depth: Option<f32>,
    /// Width of the face plates on the rings' openings and the decks' free edges, m (default 0.3).
    #[arg(long)]
    pub face_plate: Option<f32>,
    /// Longitudinals and bulkhead stiffeners: spacing and depth, m (defaults 0.8 and 0.3).
    #[arg(long)]
    pub stiffener_spacing: Option<f32>,
    #[arg(long)]
    pub stiffener_depth: Option<f32>,
    /// Hopper: how far it rises up the outer side and reaches in along the bottom, m.
    #[arg(long, default_value_t = 3.5)]
    pub hopper_height: f32,
    #[arg(long, default_value_t = 3.5)]
    pub hopper_width: f32,
    /// Range noise σ, m.
    #[arg(long, default_value_t = 0.02)]
    pub noise: f32,
    /// Share of outlier points.
    #[arg(long, default_value_t = 0.02)]
    pub outliers: f32,
    /// Odometry drift at the end of the flight: translation in m and yaw in degrees, e.g. 0.25,0.5;
    /// a third number is a jump half-way through the flight, m (a failed loop closure).
    #[arg(long, value_delimiter = ',')]
    pub drift: Option<Vec<f32>>,
    /// Waviness of the plates, m.
    #[arg(long, default_value_t = 0.0)]
    pub waviness: f32,
    /// Plate thickness, m: each face seen lies half of it off the plate's mid-plane.
    #[arg(long, default_value_t = 0.0)]
    pub plate_thickness: f32,
    /// A systematic range error, m: every return this much farther along its ray.
    #[arg(long, default_value_t = 0.0)]
    pub range_bias: f32,
    /// Share of the top stringer deck's points kept (sparse coverage).
    #[arg(long, default_value_t = 1.0)]
    pub top_stringer_coverage: f32,
    /// A patch the drone did not see, CLASS:X,Y,Z,R in the tank frame, m (repeatable), e.g.
    /// inner_side:2,-9,12,1.3.
    #[arg(long)]
    pub unscanned: Vec<tankseg_synth::Unscanned>,
    /// A dent (depth < 0) or bulge (> 0), CLASS:X,Y,Z,RADIUS,DEPTH[,SHAPE] in the tank frame, m,
    /// depth + into the tank (repeatable), e.g. inner_side:2,9,6,0.8,-0.06 (a starboard tank's
    /// inner side is at y +9 m, a port tank's at -9 m). SHAPE: bell (the default), flat (a flat
    /// floor), skewed (lopsided), crease (a V-shaped fold).
    #[arg(long)]
    pub dent: Vec<tankseg_synth::Dent>,
    /// Add the page's demo tank's three dents (mirrored to --side): with the default layout,
    /// --points 1000000 and --seed 1 this is the page's demo tank.
    #[arg(long)]
    pub demo_dents: bool,
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long)]
    pub truth: Option<PathBuf>,
    #[arg(long)]
    pub truth_labels: Option<PathBuf>,
}

//! Every tunable of the pipeline, in one place. Defaults are the paper's values where it gives one
//! (cited as "paper:"); the rest are ours, each with why.
//!
//! Thresholds the paper gives as point counts (histogram peak heights of 500 points on ~10 M-point
//! clouds) are scaled with the cloud: the threshold used is `min_peak_points × points_used /
//! reference_points`, so a 1 M-point scan of the same tank needs 50 points per bin and a 30 M-point
//! scan 1 500. Histogram counts of a given structure grow in proportion to the points of the whole
//! scan, so this keeps the same structures above threshold at any density ([`PeakConfig`]).
//!
//! Not here: the neighbour search's speed constants (cell size, search radius margin), which
//! change how fast the exact k-nearest search is, never its result.

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// Seed of every random choice (RANSAC); a fixed seed gives identical output on any thread count.
    pub seed: u64,
    /// Each guided fit draws from its own stream of `seed`.
    pub streams: SeedStreams,
    pub preprocess: PreprocessConfig,
    pub ransac: RansacConfig,
    pub frame: FrameConfig,
    pub hull: HullConfig,
    pub hopper: HopperConfig,
    pub webframes: WebframeConfig,
    pub stringers: StringerConfig,
    /// How the paper's point-count thresholds scale with the cloud (shared by webframes and
    /// stringer decks).
    pub peaks: PeakConfig,
    pub labels: LabelConfig,
    pub findings: FindingsConfig,
    pub sampling: SamplingConfig,
    pub confidence: ConfidenceConfig,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            seed: 0x7a5e6,
            streams: SeedStreams::default(),
            preprocess: PreprocessConfig::default(),
            ransac: RansacConfig::default(),
            frame: FrameConfig::default(),
            hull: HullConfig::default(),
            hopper: HopperConfig::default(),
            webframes: WebframeConfig::default(),
            stringers: StringerConfig::default(),
            peaks: PeakConfig::default(),
            labels: LabelConfig::default(),
            findings: FindingsConfig::default(),
            sampling: SamplingConfig::default(),
            confidence: ConfidenceConfig::default(),
        }
    }
}

/// Salts that give each guided fit its own random stream of [`Config::seed`] (ours: any distinct
/// values do; fits with several hypotheses sets also mix in their index).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SeedStreams {
    pub shell: u64,
    /// Plus the surface's label code.
    pub hull: u64,
    pub hopper: u64,
    pub webframes: u64,
    pub stringers: u64,
    /// The largest horizontal plate, which levels a tilted scan.
    pub level: u64,
}

impl Default for SeedStreams {
    fn default() -> Self {
        SeedStreams {
            shell: 0x5e11,
            hull: 0x4011,
            hopper: 0x4099e,
            webframes: 0x3eb0,
            stringers: 0x57a1,
            level: 0x1e7e1,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PreprocessConfig {
    /// Neighbours per point for outlier removal and normals. Paper: k = 50.
    pub neighbours: usize,
    /// A point is an outlier when its mean neighbour distance exceeds mean + this × σ. Paper: 3σ.
    pub outlier_std_ratio: f32,
    /// Fewest points left after preprocessing to attempt a segmentation at all (ours).
    pub min_points: usize,
    /// Farthest a neighbour is looked for (ours): a point with fewer than k neighbours within it
    /// is isolated by any standard, and its missing neighbours count as lying at this distance.
    pub max_neighbour_distance_m: f32,
    /// A point SOR flags is kept when it lies on a sparse surface (ours, see the stage's doc): its
    /// neighbours are planar, surface variation λ_min / Σλ below this (a plane has 0, an isotropic
    /// blob 1/3)...
    pub sparse_surface_max_variation: f32,
    /// ...and it sits on their plane, off it by less than this share of its mean neighbour
    /// distance.
    pub sparse_surface_max_offset: f32,
    /// Points in one cube of this side coincide (ours: far below any scanner's range noise).
    /// Beyond k + 1 of them the rest only repeat them: they are not searched (so that a million
    /// copies of one point cannot cost a million squared distances) and take the labels of the
    /// point they repeat. Real scans never pile 51 returns into a millimetre.
    pub coincident_m: f32,
    /// A cloud whose bulk (central 90 % on each axis) is wider than this is not in metres (ours:
    /// the largest cargo tanks are ~60 m).
    pub max_extent_m: f32,
    /// A point farther outside the bulk than this share of its largest side (plus
    /// `max_neighbour_distance_m`) is a stray and left out (ours: a tank's own points lie within
    /// a few metres of its bulk, strays from reflections or bad exports hundreds of metres off).
    pub stray_margin: f32,
}

impl Default for PreprocessConfig {
    fn default() -> Self {
        PreprocessConfig {
            neighbours: 50,
            outlier_std_ratio: 3.0,
            min_points: 10_000,
            max_neighbour_distance_m: 0.75,
            sparse_surface_max_variation: 0.05,
            sparse_surface_max_offset: 0.2,
            coincident_m: 0.001,
            max_extent_m: 500.0,
            stray_margin: 0.5,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RansacConfig {
    /// Paper: "All RANSAC fits use an inlier distance threshold of 0.1 m".
    pub inlier_distance_m: f32,
    /// Hypotheses per fit. The paper's guided candidate sets are dominated by the target surface, so
    /// few are needed (ours: 400 leaves a 1e-9 chance of missing a surface holding 20 % of them).
    pub iterations: usize,
    /// Hypotheses are scored on at most this many candidates; the winner is then refit on all (ours).
    pub score_sample: usize,
    /// Least-squares refits of the winner on its inliers (ours: spacing accuracy depends on it).
    pub refits: usize,
}

impl Default for RansacConfig {
    fn default() -> Self {
        RansacConfig {
            inlier_distance_m: 0.1,
            iterations: 400,
            score_sample: 20_000,
            refits: 3,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrameConfig {
    /// Half height of the horizontal slice whose normals give the axes. Paper: ±0.5 m.
    pub slice_half_height_m: f32,
    /// Band inside the transverse extremity holding the outer side shell's candidates. Paper: 1 m.
    pub shell_band_m: f32,
    /// Normals within this angle of the outward direction are shell candidates (ours: the hull's 45°).
    pub shell_normal_angle_deg: f32,
    /// The frame is estimated on an even sample of at most this many points (ours): the axes come
    /// from statistics and plane fits that millions of points fix far beyond the scan's accuracy.
    pub max_points: usize,
    /// Fewest points on the slice to estimate axes from (ours).
    pub min_slice_points: usize,
    /// A slice normal counts as a wall's when |nz| is below this (ours)...
    pub wall_max_abs_nz: f32,
    /// ...and a tank has at least this share of such normals at mid height (ours: measured on
    /// synthetic tanks 48–80 %, less where a stringer deck crosses the slice; a floor or a single
    /// wall gives next to none).
    pub min_wall_normal_fraction: f32,
    /// Plausible tank extents, m (ours): smaller is a room or a box, larger is not a tank (or not
    /// in metres).
    pub min_extent_m: f32,
    pub max_extent_m: f32,
    /// The hopper decides the longitudinal axis against the extents when its fit across holds more
    /// than this many times the inliers of its fit along (ours).
    pub hopper_axis_ratio: usize,
    /// A scan whose decks stand more than this off level is levelled first, and says so (ours:
    /// a drone's levelling is good to a few tenths of a degree, and below this the plane fits
    /// take the tilt in their stride).
    pub level_min_tilt_deg: f32,
    /// ...and one tilted more than this is refused, naming the angle (ours: beyond it the decks'
    /// and walls' normals no longer tell up from across reliably).
    pub level_max_tilt_deg: f32,
}

impl Default for FrameConfig {
    fn default() -> Self {
        FrameConfig {
            slice_half_height_m: 0.5,
            shell_band_m: 1.0,
            shell_normal_angle_deg: 45.0,
            max_points: 2_000_000,
            min_slice_points: 100,
            wall_max_abs_nz: 0.5,
            min_wall_normal_fraction: 0.25,
            min_extent_m: 3.0,
            max_extent_m: 150.0,
            hopper_axis_ratio: 2,
            level_min_tilt_deg: 0.5,
            level_max_tilt_deg: 15.0,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HullConfig {
    /// Candidates' normals within this angle of the expected hull normal. Paper: 45°.
    pub normal_angle_deg: f32,
    /// Candidates within this depth of the extremity along each direction. The paper gives no value
    /// for the hull; it uses 1 m for the outer side shell, and so do we.
    pub depth_m: f32,
    /// The extremity is this quantile of positions along the direction, not the maximum, so a stray
    /// point left by outlier removal cannot move it (ours).
    pub extremity_quantile: f32,
    /// Points within this distance of a hull plane or the hopper are removed before looking for
    /// webframes and stringers; large enough to take the longitudinal stiffeners too. Paper: 0.8 m.
    pub removal_distance_m: f32,
    /// Fewest candidates worth a fit (ours): below this the scan does not cover the surface.
    pub min_candidates: usize,
    /// A hull surface spans the tank (ours): its inliers fill at least this share of the cells of
    /// the cloud's extent in the plate's two directions. A row of face plates or flanges near the
    /// hull may reach across the tank, but fills far less.
    pub min_coverage: f32,
    /// Side of those cells, m (ours).
    pub coverage_cell_m: f32,
    /// A hull surface (and the hopper) is a plate: its plane holds at least this share of its
    /// candidates... (ours: measured on generated tanks 0.59–1.0, with clutter and drift; a
    /// uniform volume gives 0.32, a pipe 0.41, a sphere 0.2)
    pub min_plate_share: f32,
    /// ...or is this many times denser than the candidates 0.5–1 m off it (ours: generated tanks
    /// 66 and far more, even with a second layer from drift; a uniform volume ≤ 16, a pipe ≤ 13).
    pub min_plate_contrast: f32,
    /// A fitted hull plane more than this off its cardinal direction of the tank frame is not a
    /// hull plate (ours: a tank's plates are square to within a degree or two, drift adds
    /// about as much; a room's wall 20° off is not a bulkhead, and an unlevelled scan is said).
    pub max_tilt_deg: f32,
}

impl Default for HullConfig {
    fn default() -> Self {
        HullConfig {
            normal_angle_deg: 45.0,
            depth_m: 1.0,
            extremity_quantile: 0.999,
            removal_distance_m: 0.8,
            min_candidates: 50,
            min_coverage: 0.3,
            coverage_cell_m: 1.0,
            min_plate_share: 0.5,
            min_plate_contrast: 40.0,
            max_tilt_deg: 10.0,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HopperConfig {
    /// Candidates' normals: |nx| below this. Paper: 0.1. Ours 0.3: a hopper's normals are noisy (its
    /// longitudinals stand 0.3 m proud every 0.8 m, inside a k = 50 neighbourhood), and with 0.1
    /// whole hoppers lost nearly all their candidates; the plate itself must still satisfy 0.1
    /// (`plate_max_abs_nx`).
    pub max_abs_nx: f32,
    /// The fitted plate's normal: |nx| below this. Paper: 0.1 (its candidate rule).
    pub plate_max_abs_nx: f32,
    /// Paper: |ny| < 0.9.
    pub max_abs_ny: f32,
    /// Paper: |nz| < 0.9.
    pub max_abs_nz: f32,
    /// The plate faces the tank: its normal is within this angle of 45° inward (ours). Within the
    /// band above, normals leaning inward are within 40° of it; the webs of the hopper's
    /// longitudinals, leaning outward, at least 50°.
    pub inward_max_angle_deg: f32,
    /// The plate's inliers span at least this much across its slope (central 90 %, ours:
    /// hoppers rise 2–6 m; the blended normals along a room's floor-to-wall corner make a strip
    /// one neighbourhood wide).
    pub min_width_m: f32,
    /// ...and along at least this share of the tank's length (central 90 %, ours: the paper's
    /// hopper spans the full longitudinal length; a slope a few metres long is a bracket, a
    /// chute, or a room's furniture).
    pub min_length_share: f32,
}

impl Default for HopperConfig {
    fn default() -> Self {
        HopperConfig {
            max_abs_nx: 0.3,
            plate_max_abs_nx: 0.1,
            max_abs_ny: 0.9,
            max_abs_nz: 0.9,
            inward_max_angle_deg: 40.0,
            min_width_m: 1.0,
            min_length_share: 0.5,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WebframeConfig {
    /// Candidates within this distance below the deck plane. Paper: 1.5 m.
    pub deck_band_m: f32,
    /// Candidates within this half width of the tank's centre line. Paper: |y| < 0.5 m.
    pub slice_half_width_m: f32,
    /// Candidates' normals with |n·ex| above this. Paper: 0.8.
    pub min_abs_nx: f32,
    /// Histogram bins over the longitudinal extent. Paper: 100.
    pub bins: usize,
    /// Minimum peak height at `peaks.reference_points`, scaled with the cloud (see the module
    /// doc). Paper: 500.
    pub min_peak_points: f32,
    /// Peaks closer than this are one webframe (ours: webframes stand metres apart).
    pub min_peak_distance_m: f32,
    /// Points within this distance of a peak feed its plane fit. Paper: 1.0 m.
    pub window_m: f32,
    /// DBSCAN neighbourhood radius for the inlier refinement (the paper gives none; ours: several
    /// point spacings of a sparse drone scan).
    pub dbscan_eps_m: f32,
    /// DBSCAN core-point neighbour count (ours).
    pub dbscan_min_points: usize,
    /// A webframe is a transverse ring frame: its largest cluster spans at least this fraction of the
    /// tank's height and of its width (ours; real ring frames span the whole section).
    pub min_span_fraction: f32,
    /// Largest tilt of a webframe's normal from the longitudinal axis (ours).
    pub max_tilt_deg: f32,
    /// Plane fits tried per peak, each without the previous fit's inliers, until one is a frame
    /// (ours: the face plates of decks along a bulkhead can outnumber a shallow ring near it).
    pub fits_per_peak: usize,
}

impl Default for WebframeConfig {
    fn default() -> Self {
        WebframeConfig {
            deck_band_m: 1.5,
            slice_half_width_m: 0.5,
            min_abs_nx: 0.8,
            bins: 100,
            min_peak_points: 500.0,
            min_peak_distance_m: 1.5,
            window_m: 1.0,
            dbscan_eps_m: 0.3,
            dbscan_min_points: 8,
            min_span_fraction: 0.4,
            max_tilt_deg: 10.0,
            fits_per_peak: 3,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StringerConfig {
    /// Candidates' normals with |n·ez| above this. Paper: 0.8.
    pub min_abs_nz: f32,
    /// Candidates within this distance of the chosen wall. Paper: 4 m.
    pub wall_band_m: f32,
    /// Histogram bins over the vertical extent. Paper: 100.
    pub bins: usize,
    /// Minimum peak height at `peaks.reference_points`, scaled with the cloud. Paper: 500.
    pub min_peak_points: f32,
    /// Peaks down to this share of that height are tried too (ours: a top deck the drone saw
    /// from afar keeps a few per cent of its returns, and its peak falls below the paper's
    /// height; the verification, not the height, tells a deck, and the confidence says it is
    /// thinly seen).
    pub weak_peak_share: f32,
    /// Paper: minimum inter-peak distance 3 m. Ours: 2 m, applied among verified plates only (real
    /// decks may be 2.5 m apart; the verification, not the distance, keeps flanges out).
    pub min_peak_distance_m: f32,
    /// Candidates within this distance of a peak feed its plane fit. Paper: 0.5 m.
    pub window_m: f32,
    /// Side of the square cells in which a deck's coverage is counted (ours): the plane fit prefers
    /// the surface covering most of the deck's area over one that merely has most points, so the
    /// many flanges and face plates at nearly the same height cannot outvote a sparsely seen deck.
    pub coverage_cell_m: f32,
    /// A stringer deck runs along its wall: its inliers cover at least this fraction of the wall's
    /// length (ours; flanges of webframes and brackets are short).
    pub min_length_fraction: f32,
    /// A stringer deck is a platform: its inliers reach at least this far out from the wall (ours;
    /// real decks are 1–3.5 m wide, the webs of longitudinals 0.2–0.5 m deep, the knuckle shelf
    /// ~0.6 m; the 90th percentile of a 1 m deck's points is 0.9 m out).
    pub min_width_m: f32,
    /// A deck's plane is fitted on its points at least this far out from the wall, where it has
    /// them (ours: the webs of the longitudinals stand 0.2–0.5 m out of the wall every 0.7–0.9 m
    /// up it, decks reach 1–3.5 m; a sparsely seen deck's fit was drawn to the web next to it,
    /// 0.1–0.25 m off).
    pub clear_of_wall_m: f32,
    /// Largest tilt of a deck's normal from vertical (ours: decks are level with the bottom to a
    /// fraction of a degree, while a steeper plane through a narrow deck and the webs of the
    /// longitudinals beside it covers more cells).
    pub max_tilt_deg: f32,
    /// A deck's candidates per metre of thickness on its plane, over those in the slabs from two to
    /// four inlier distances off it, at least this (ours: a plate gives tens, scattered returns ~1).
    pub min_contrast: f32,
    /// Bins along the wall in which a deck's length is counted, m (ours).
    pub length_bin_m: f32,
}

impl Default for StringerConfig {
    fn default() -> Self {
        StringerConfig {
            min_abs_nz: 0.8,
            wall_band_m: 4.0,
            bins: 100,
            min_peak_points: 500.0,
            weak_peak_share: 0.2,
            clear_of_wall_m: 0.5,
            min_peak_distance_m: 2.0,
            window_m: 0.5,
            coverage_cell_m: 0.5,
            min_length_fraction: 0.5,
            min_width_m: 0.7,
            max_tilt_deg: 3.0,
            min_contrast: 3.0,
            length_bin_m: 1.0,
        }
    }
}

/// The paper's histogram peak heights are point counts at its cloud size; see the module doc.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PeakConfig {
    /// Cloud size the paper's point-count thresholds refer to. Paper: "approximately 10 million".
    pub reference_points: f32,
    /// A scaled peak height is never below this many points (ours: a tiny cloud's threshold would
    /// otherwise fall to one or two points, and every stray bin would be a peak).
    pub min_points: f32,
}

impl Default for PeakConfig {
    fn default() -> Self {
        PeakConfig {
            reference_points: 10_000_000.0,
            min_points: 5.0,
        }
    }
}

/// When a member found is doubted (`crate::confidence`): every rule compares it with its peers in
/// the same scan (ours, all of them: there is no paper figure for this).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConfidenceConfig {
    /// A member holding less than this share of what its peers hold (points for its area, for
    /// the hull; the median member's points, for webframes and decks) is placed from too few
    /// points to rely on.
    pub few_points_share: f32,
    /// Below this share it is sparse: doubted, less strongly.
    pub sparse_points_share: f32,
    /// A hull plate with less of its outline scanned than this is doubted.
    pub min_covered_fraction: f32,
    /// A member standing more than this off square to the tank (level, for decks) is doubted
    /// (webframes and decks are fitted within 10–15°; real ones are square within a degree).
    pub max_tilt_deg: f32,
    /// A hull plate whose points scatter about its plane more than this many times the median
    /// plate's, and by more than `min_scatter_m`, is doubted.
    pub max_scatter_ratio: f32,
    pub min_scatter_m: f32,
    /// A webframe whose points span less than this share of the tank's section is doubted (ring
    /// frames span all of it).
    pub min_section_span: f32,
    /// A webframe spacing farther than this from the median spacing doubts both its webframes
    /// (the paper's spacings agree with the drawing within 0.01 m).
    pub spacing_tolerance_m: f32,
}

impl Default for ConfidenceConfig {
    fn default() -> Self {
        ConfidenceConfig {
            few_points_share: 0.1,
            sparse_points_share: 0.3,
            min_covered_fraction: 0.6,
            max_tilt_deg: 2.0,
            max_scatter_ratio: 2.0,
            min_scatter_m: 0.02,
            min_section_span: 0.6,
            spacing_tolerance_m: 0.015,
        }
    }
}

/// Scans of more points than `max_points` are segmented on an even random sample of that many,
/// then every point is labelled from the structures found ([`crate::stages::sample`]). Ours: the
/// paper's scans are ~10 M points; a sample of that size keeps its density, and the neighbour
/// search and memory grow faster than the points beyond it. Front ends lower it to what their
/// memory holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SamplingConfig {
    pub max_points: usize,
}

impl Default for SamplingConfig {
    fn default() -> Self {
        SamplingConfig {
            max_points: 12_000_000,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LabelConfig {
    /// A point belongs to a fitted structure within this distance of its plane (ours: wider than the
    /// RANSAC inlier distance so that the noise tails and face plates are painted too).
    pub distance_m: f32,
    /// Cell size of the occupancy footprints that bound each structure's extent (ours).
    pub footprint_cell_m: f32,
    /// Hull points must have normals within this angle of the plate's: this keeps the webs of the
    /// longitudinal stiffeners, which stand square to the plate, off the hull (ours).
    pub hull_normal_angle_deg: f32,
    /// A hull plate's own points lie within this many σ of its plane, σ its inliers' measured
    /// spread (ours: 3σ holds 99.7 % of Gaussian range noise).
    pub hull_band_sigmas: f32,
    /// The band is never narrower than this (ours: a few millimetres of plate thickness and
    /// waviness a fit cannot follow).
    pub hull_band_min_m: f32,
    /// Beyond the band (up to `distance_m`) a point joins the hull only with a normal this close
    /// to the plate's: there, stiffener webs near their roots have normals tilted by the corner
    /// they stand in (ours).
    pub hull_off_band_normal_angle_deg: f32,
    /// A point standing square to a webframe or stringer deck within this distance of its plane
    /// (and inside its footprint, away from the hull's stiffeners) is on its face plate (ours: face
    /// plates are 0.15–0.6 m wide, centred on the web).
    pub face_plate_reach_m: f32,
    /// A stringer deck's face plate stands on its free edge: this far across it, on one side, the
    /// deck's footprint ends (ours: beyond the footprint's margin, up to ~2 m where its 0.5 m cells
    /// lie diagonal to the edge; a bracket under the deck has the deck on both sides, as decks run
    /// for metres along their walls).
    pub face_plate_edge_probe_m: f32,
    /// Points this close to a hull plate that are on no other structure are its longitudinal
    /// stiffeners (ours: T-profiles stand 0.2–0.5 m proud of the plate).
    pub stiffener_depth_m: f32,
    /// A point supports a structure's footprint when it is on its plane and |n · plane normal|
    /// exceeds this (ours: the normal within ~37° of the plate's).
    pub support_min_abs_cos: f32,
    /// The webs of the stiffeners are traced on each hull plate from their points above the
    /// plate's band, in strips along the webs this wide (ours: a fifth of the 0.5–0.9 m between
    /// stiffeners, so one strip sees one web)...
    pub stiffener_trace_width_m: f32,
    /// ...and this long, each strip's web taken as straight (ours: webs are straight for metres,
    /// and a web seen at a grazing angle has only a few points per metre).
    pub stiffener_trace_length_m: f32,
    /// A point above a hull plate's band traces a web when its normal leans at least this far off
    /// the plate's (ours: a plate's own normals lean a few degrees at most; a shallow stiffener's
    /// web, within a neighbourhood of its plate and flange, leans less than the 25° off the band
    /// that would make it a stiffener point, yet its in-plane lean still points across the web).
    pub stiffener_web_min_tilt_deg: f32,
    /// A point standing proud of its hull plate's own level there (the plate's mean, which a dent
    /// lifts with it) by more than this many of the plate's bands is not the plate: it is a
    /// stiffener's flange (ours: 2 × the 3σ band, so a plate point needs a 6σ error to leave; a
    /// shallow stiffener's flange stands within `distance_m` of the plane).
    pub flange_min_height_bands: f32,
}

impl Default for LabelConfig {
    fn default() -> Self {
        LabelConfig {
            distance_m: 0.15,
            footprint_cell_m: 0.5,
            hull_normal_angle_deg: 60.0,
            face_plate_reach_m: 0.35,
            face_plate_edge_probe_m: 2.5,
            hull_band_sigmas: 3.0,
            hull_band_min_m: 0.03,
            hull_off_band_normal_angle_deg: 25.0,
            stiffener_depth_m: 0.6,
            support_min_abs_cos: 0.8,
            stiffener_trace_width_m: 0.1,
            stiffener_trace_length_m: 2.0,
            stiffener_web_min_tilt_deg: 10.0,
            flange_min_height_bands: 2.0,
        }
    }
}

/// The inspection findings (deviation map, deformations, coverage; not in the paper: all ours but
/// the limits).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FindingsConfig {
    /// A plate point counts for the deviation map when its normal is within this angle of the
    /// plate's: face plates and stiffener webs stand square to it; the flank of a dent as deep as
    /// a fifth of its radius leans ~30° (ours).
    pub normal_angle_deg: f32,
    /// Cell of the grid the undeformed reference surface is estimated on (ours: a few hundred
    /// points per cell on a 10 M-point scan, well below the 1.5 m of a dent's radius).
    pub reference_cell_m: f32,
    /// First pass: the median of the cells within this radius. A dent of radius ≤ 1.5 m covers
    /// less than a quarter of the window, so the median is not pulled by it (ours).
    pub reference_radius_m: f32,
    /// Second pass: the cells' own medians, bridged across those deviating from the first pass
    /// and this margin around them (ours: the flank of a dent beyond the threshold).
    pub exclusion_margin_m: f32,
    /// Cell of the deformation grid (ours: resolves a 0.4 m dent); made coarser on sparse scans so
    /// that a cell holds at least `min_cell_points` points.
    pub cell_m: f32,
    pub min_cell_points: usize,
    /// Detection threshold: this many σ of the plate's cell deviations (ours: 3σ)…
    pub detection_sigmas: f32,
    /// …never below this (ours: the 15 mm; the paper's scans have 2 cm range noise).
    pub min_detection_m: f32,
    /// A fixed threshold instead of the measured one, m.
    pub detection_threshold_m: Option<f32>,
    /// A deformation covers at least this area (ours: four 0.1 m cells).
    pub min_area_m2: f32,
    /// No deformation is read this close to a cell where a quarter of the plate's points face
    /// another way: another structure stands there (a free edge's face plate, half its 0.3 m off
    /// the plate; a wall's longitudinals under a deck) and mixes its points into the cells (ours:
    /// a 0.1–0.2 m cell and the noise around it).
    pub edge_margin_m: f32,
    /// A stringer deck's cells this close to its wall and its ends (the border of its points)
    /// read no deformation: a wall's longitudinals run parallel to the deck at whatever height the
    /// deck meets them, and one just above or under it hides the deck behind its web (ours: webs
    /// 0.2–0.5 m deep, as `stringers.clear_of_wall_m`; a 0.45 m web 6 cm above a deck read as a
    /// +64 mm bulge along it).
    pub stringer_deck_wall_margin_m: f32,
    /// Parts of a stringer deck's points narrower than this between where the deck ends (the
    /// border of its points and its open regions, `stringer_deck_open_area_m2`) read no
    /// deformation: not the deck (1.5 m wide or more) but a strip of another member parallel to
    /// it, as a deck transverse's face plate a few centimetres above it, labelled the deck's and
    /// running across the tank (ours: face plates 0.15–0.8 m wide and the noise around them; 5–7 cm
    /// above a deck they read as bulges of 17–44 mm beyond its free edge).
    pub stringer_deck_min_width_m: f32,
    /// Empty regions among a stringer deck's points from this area up are where the deck ends
    /// (beyond its free edge, between the webframes' face plates that cross the tank above it),
    /// not holes in it (the shadow of a bracket, an unscanned patch), m² (ours: the shadows
    /// between a deck's brackets are ~1 m²; the tank's middle between two webframes is tens).
    pub stringer_deck_open_area_m2: f32,
    /// Permissible distortion per surface kind.
    pub limits: DistortionLimits,
    /// Cell of the coverage grid (ours).
    pub coverage_cell_m: f32,
    /// Unscanned regions of a surface from this area up are reported as holes (the 0.5 m²).
    pub min_hole_area_m2: f32,
    /// A point sees its plate's plating when it lies no farther than this in front of the plate's
    /// reference (ours: a stiffener's flange stands its depth, 0.15–0.3 m, off the plate; the
    /// plating behind it is not seen).
    pub plating_band_m: f32,
    /// Two layers of one plate at least this far apart, each ≥ 20 % of a cell's points, are a
    /// double surface (registration drift) rather than noise (ours)…
    pub double_min_separation_m: f32,
    /// …and this many of the layers' own σ apart (ours: a single noisy layer split in two is ~2.7σ,
    /// an evenly smeared one 3.5σ).
    pub double_separation_sigmas: f32,
    /// Double-surface regions from this area up are reported (ours).
    pub double_min_area_m2: f32,
}

impl Default for FindingsConfig {
    fn default() -> Self {
        FindingsConfig {
            normal_angle_deg: 35.0,
            reference_cell_m: 0.5,
            reference_radius_m: 3.0,
            exclusion_margin_m: 0.5,
            cell_m: 0.1,
            min_cell_points: 6,
            detection_sigmas: 3.0,
            min_detection_m: 0.015,
            detection_threshold_m: None,
            min_area_m2: 0.04,
            edge_margin_m: 0.2,
            stringer_deck_wall_margin_m: 0.5,
            stringer_deck_min_width_m: 1.0,
            stringer_deck_open_area_m2: 4.0,
            limits: DistortionLimits::default(),
            coverage_cell_m: 0.25,
            min_hole_area_m2: 0.5,
            plating_band_m: 0.1,
            double_min_separation_m: 0.05,
            double_separation_sigmas: 4.0,
            double_min_area_m2: 1.0,
        }
    }
}

/// Permissible distortion (unfairness) of plating, m: by default the "limit" column of IACS
/// Recommendation No. 47 (Shipbuilding and Repair Quality Standard), Part A, Table 6.9 "Fairness of
/// plating between frames", as we read it — new-construction limits, the strictest published;
/// surveyors set their class society's in-service criteria here (or in the page).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DistortionLimits {
    /// Tank top (the cargo tank's bottom in a double hull): 8 mm.
    pub bottom_m: f32,
    /// Strength deck, parallel part: 8 mm.
    pub deck_m: f32,
    /// Shell plate, parallel part: 8 mm.
    pub outer_side_shell_m: f32,
    /// Longitudinal bulkhead: 8 mm.
    pub inner_side_m: f32,
    /// Transverse bulkheads: 8 mm.
    pub bulkhead_m: f32,
    /// Hopper plate (a tank boundary, as the bulkheads): 8 mm.
    pub hopper_m: f32,
    /// Interior members (web of girders): 7 mm.
    pub webframe_m: f32,
    /// Interior members: 7 mm.
    pub stringer_deck_m: f32,
}

impl Default for DistortionLimits {
    fn default() -> Self {
        DistortionLimits {
            bottom_m: 0.008,
            deck_m: 0.008,
            outer_side_shell_m: 0.008,
            inner_side_m: 0.008,
            bulkhead_m: 0.008,
            hopper_m: 0.008,
            webframe_m: 0.007,
            stringer_deck_m: 0.007,
        }
    }
}

impl DistortionLimits {
    /// The limit for a plate of `class` (the stringer decks' for any class no limit names).
    pub fn of(&self, class: crate::Class) -> f32 {
        self.table()
            .iter()
            .find(|(_, _, classes, _)| classes.contains(&class))
            .map_or(self.stringer_deck_m, |&(_, _, _, v)| v)
    }

    /// Every limit: its key (the field), what it applies to in words, the classes it grades, and
    /// its value, m. The page's limits inputs are made from this.
    pub fn table(&self) -> [(&'static str, &'static str, &'static [crate::Class], f32); 8] {
        use crate::Class as C;
        [
            ("bottom_m", "Bottom (tank top)", &[C::Bottom], self.bottom_m),
            ("deck_m", "Deck", &[C::Deck], self.deck_m),
            (
                "outer_side_shell_m",
                "Outer side shell",
                &[C::OuterSideShell],
                self.outer_side_shell_m,
            ),
            (
                "inner_side_m",
                "Inner side (longitudinal bulkhead)",
                &[C::InnerSide],
                self.inner_side_m,
            ),
            (
                "bulkhead_m",
                "Transverse bulkheads",
                &[C::ForeBulkhead, C::AftBulkhead],
                self.bulkhead_m,
            ),
            ("hopper_m", "Hopper plate", &[C::Hopper], self.hopper_m),
            ("webframe_m", "Webframes", &[C::Webframe], self.webframe_m),
            (
                "stringer_deck_m",
                "Stringer decks",
                &[C::StringerDeck],
                self.stringer_deck_m,
            ),
        ]
    }
}

impl Config {
    /// Checks values a hand-written config file could get wrong.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("ransac.inlier_distance_m", self.ransac.inlier_distance_m),
            ("hull.depth_m", self.hull.depth_m),
            ("hull.removal_distance_m", self.hull.removal_distance_m),
            ("webframes.window_m", self.webframes.window_m),
            ("webframes.dbscan_eps_m", self.webframes.dbscan_eps_m),
            ("peaks.reference_points", self.peaks.reference_points),
            ("hull.coverage_cell_m", self.hull.coverage_cell_m),
            ("stringers.length_bin_m", self.stringers.length_bin_m),
            ("preprocess.coincident_m", self.preprocess.coincident_m),
            ("preprocess.stray_margin", self.preprocess.stray_margin),
            ("hopper.min_width_m", self.hopper.min_width_m),
            ("hopper.min_length_share", self.hopper.min_length_share),
            ("stringers.weak_peak_share", self.stringers.weak_peak_share),
            ("stringers.clear_of_wall_m", self.stringers.clear_of_wall_m),
            (
                "confidence.few_points_share",
                self.confidence.few_points_share,
            ),
            (
                "confidence.sparse_points_share",
                self.confidence.sparse_points_share,
            ),
            (
                "confidence.min_covered_fraction",
                self.confidence.min_covered_fraction,
            ),
            (
                "confidence.max_scatter_ratio",
                self.confidence.max_scatter_ratio,
            ),
            ("confidence.min_scatter_m", self.confidence.min_scatter_m),
            (
                "confidence.min_section_span",
                self.confidence.min_section_span,
            ),
            (
                "confidence.spacing_tolerance_m",
                self.confidence.spacing_tolerance_m,
            ),
            (
                "preprocess.max_neighbour_distance_m",
                self.preprocess.max_neighbour_distance_m,
            ),
            ("stringers.window_m", self.stringers.window_m),
            ("stringers.coverage_cell_m", self.stringers.coverage_cell_m),
            ("labels.distance_m", self.labels.distance_m),
            ("labels.face_plate_reach_m", self.labels.face_plate_reach_m),
            (
                "labels.face_plate_edge_probe_m",
                self.labels.face_plate_edge_probe_m,
            ),
            ("labels.hull_band_sigmas", self.labels.hull_band_sigmas),
            ("labels.hull_band_min_m", self.labels.hull_band_min_m),
            ("labels.footprint_cell_m", self.labels.footprint_cell_m),
            (
                "labels.stiffener_trace_width_m",
                self.labels.stiffener_trace_width_m,
            ),
            (
                "labels.stiffener_trace_length_m",
                self.labels.stiffener_trace_length_m,
            ),
            (
                "labels.flange_min_height_bands",
                self.labels.flange_min_height_bands,
            ),
            ("findings.reference_cell_m", self.findings.reference_cell_m),
            (
                "findings.reference_radius_m",
                self.findings.reference_radius_m,
            ),
            ("findings.cell_m", self.findings.cell_m),
            ("findings.detection_sigmas", self.findings.detection_sigmas),
            ("findings.min_detection_m", self.findings.min_detection_m),
            ("findings.min_area_m2", self.findings.min_area_m2),
            ("findings.edge_margin_m", self.findings.edge_margin_m),
            (
                "findings.stringer_deck_wall_margin_m",
                self.findings.stringer_deck_wall_margin_m,
            ),
            (
                "findings.stringer_deck_min_width_m",
                self.findings.stringer_deck_min_width_m,
            ),
            (
                "findings.stringer_deck_open_area_m2",
                self.findings.stringer_deck_open_area_m2,
            ),
            ("findings.coverage_cell_m", self.findings.coverage_cell_m),
            ("findings.min_hole_area_m2", self.findings.min_hole_area_m2),
            ("findings.plating_band_m", self.findings.plating_band_m),
            (
                "findings.double_min_separation_m",
                self.findings.double_min_separation_m,
            ),
            (
                "findings.double_separation_sigmas",
                self.findings.double_separation_sigmas,
            ),
            (
                "findings.double_min_area_m2",
                self.findings.double_min_area_m2,
            ),
            (
                "findings.detection_threshold_m",
                self.findings.detection_threshold_m.unwrap_or(1.0),
            ),
        ];
        for (name, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!(
                    "{name} must be a positive number of metres (got {v})"
                ));
            }
        }
        for (name, _, _, v) in self.findings.limits.table() {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!(
                    "findings.limits.{name} must be a positive number of metres (got {v})"
                ));
            }
        }
        // Every angle is between two directions of a plate or a member: one outside (0°, 90°)
        // (or NaN, which every comparison fails) would silently keep or drop every point.
        let angles = [
            (
                "frame.shell_normal_angle_deg",
                self.frame.shell_normal_angle_deg,
            ),
            ("frame.level_min_tilt_deg", self.frame.level_min_tilt_deg),
            ("frame.level_max_tilt_deg", self.frame.level_max_tilt_deg),
            ("hull.normal_angle_deg", self.hull.normal_angle_deg),
            ("hull.max_tilt_deg", self.hull.max_tilt_deg),
            ("confidence.max_tilt_deg", self.confidence.max_tilt_deg),
            (
                "hopper.inward_max_angle_deg",
                self.hopper.inward_max_angle_deg,
            ),
            ("webframes.max_tilt_deg", self.webframes.max_tilt_deg),
            ("stringers.max_tilt_deg", self.stringers.max_tilt_deg),
            (
                "labels.hull_normal_angle_deg",
                self.labels.hull_normal_angle_deg,
            ),
            (
                "labels.hull_off_band_normal_angle_deg",
                self.labels.hull_off_band_normal_angle_deg,
            ),
            (
                "labels.stiffener_web_min_tilt_deg",
                self.labels.stiffener_web_min_tilt_deg,
            ),
            ("findings.normal_angle_deg", self.findings.normal_angle_deg),
        ];
        for (name, v) in angles {
            if !(v > 0.0 && v < 90.0) {
                return Err(format!(
                    "{name} must be an angle between 0 and 90 degrees (got {v})"
                ));
            }
        }
        let f = &self.findings;
        if !(f.exclusion_margin_m >= 0.0 && f.min_cell_points > 0) {
            return Err("findings.exclusion_margin_m must be at least 0 and findings.min_cell_points positive".into());
        }
        if self.sampling.max_points < self.preprocess.min_points {
            return Err(format!(
                "sampling.max_points must be at least preprocess.min_points ({})",
                self.preprocess.min_points
            ));
        }
        if self.preprocess.neighbours < 3 {
            return Err("preprocess.neighbours must be at least 3".into());
        }
        if self.ransac.iterations == 0
            || self.webframes.fits_per_peak == 0
            || self.webframes.bins < 3
            || self.stringers.bins < 3
        {
            return Err("ransac.iterations and webframes.fits_per_peak must be positive and histogram bins at least 3".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::Config;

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
                let e = cfg.validate().unwrap_err();
                assert!(e.starts_with(&format!("{name} must be an angle")), "{e}");
            }
        }
    }
}

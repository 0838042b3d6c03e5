//! The segmentation's tunables, stage by stage (paper sections 3.1–3.4) and the labels' and
//! confidence's that follow them.

use super::bounds::section;

section! {
    pub struct PreprocessConfig {
        /// Neighbours per point for outlier removal and normals. Paper: k = 50.
        neighbours: usize = 50, AtLeast(3);
        /// A point is an outlier when its mean neighbour distance exceeds mean + this × σ. Paper: 3σ.
        outlier_std_ratio: f32 = 3.0, Positive;
        /// Fewest points left after preprocessing to attempt a segmentation at all (ours).
        min_points: usize = 10_000, AtLeast(1);
        /// Farthest a neighbour is looked for (ours): a point with fewer than k neighbours within it
        /// is isolated by any standard, and its missing neighbours count as lying at this distance.
        max_neighbour_distance_m: f32 = 0.75, Positive;
        /// A point SOR flags is kept when it lies on a sparse surface (ours, see the stage's doc): its
        /// neighbours are planar, surface variation λ_min / Σλ below this (a plane has 0, an isotropic
        /// blob 1/3)...
        sparse_surface_max_variation: f32 = 0.05, Share;
        /// ...and it sits on their plane, off it by less than this share of its mean neighbour
        /// distance.
        sparse_surface_max_offset: f32 = 0.2, Positive;
        /// Points in one cube of this side coincide (ours: far below any scanner's range noise).
        /// Beyond k + 1 of them the rest only repeat them: they are not searched (so that a million
        /// copies of one point cannot cost a million squared distances) and take the labels of the
        /// point they repeat. Real scans never pile 51 returns into a millimetre.
        coincident_m: f32 = 0.001, Positive;
        /// A point farther outside the bulk than this share of its largest side (plus
        /// `max_neighbour_distance_m`) is a stray and left out (ours: a tank's own points lie within
        /// a few metres of its bulk, strays from reflections or bad exports hundreds of metres off).
        stray_margin: f32 = 0.5, Positive;
    }
}

section! {
    pub struct RansacConfig {
        /// Paper: "All RANSAC fits use an inlier distance threshold of 0.1 m".
        inlier_distance_m: f32 = 0.1, Positive;
        /// Hypotheses per fit. The paper's guided candidate sets are dominated by the target surface, so
        /// few are needed (ours: 400 leaves a 1e-9 chance of missing a surface holding 20 % of them).
        iterations: usize = 400, Between(1.0, 100_000.0);
        /// Hypotheses are scored on at most this many candidates; the winner is then refit on all (ours).
        score_sample: usize = 20_000, Between(100.0, 10_000_000.0);
        /// Least-squares refits of the winner on its inliers (ours: spacing accuracy depends on it).
        refits: usize = 3, Between(0.0, 100.0);
    }
}

section! {
    pub struct FrameConfig {
        /// Half height of the horizontal slice whose normals give the axes. Paper: ±0.5 m.
        slice_half_height_m: f32 = 0.5, Positive;
        /// Band inside the transverse extremity holding the outer side shell's candidates. Paper: 1 m.
        shell_band_m: f32 = 1.0, Positive;
        /// Normals within this angle of the outward direction are shell candidates (ours: the hull's 45°).
        shell_normal_angle_deg: f32 = 45.0, Angle;
        /// The frame is estimated on an even sample of at most this many points (ours): the axes come
        /// from statistics and plane fits that millions of points fix far beyond the scan's accuracy.
        max_points: usize = 2_000_000, AtLeast(10_000);
        /// Fewest points on the slice to estimate axes from (ours).
        min_slice_points: usize = 100, AtLeast(1);
        /// A slice normal counts as a wall's when |nz| is below this (ours)...
        wall_max_abs_nz: f32 = 0.5, Share;
        /// ...and a tank has at least this share of such normals at mid height (ours: measured on
        /// synthetic tanks 48–80 %, less where a stringer deck crosses the slice; a floor or a single
        /// wall gives next to none).
        min_wall_normal_fraction: f32 = 0.25, Share;
        /// Plausible tank extents, m (ours): smaller is a room or a box, larger is not a tank (or not
        /// in metres).
        min_extent_m: f32 = 3.0, Positive;
        /// ...and at most this, m (ours).
        max_extent_m: f32 = 150.0, Positive;
        /// The hopper decides the longitudinal axis against the extents when its fit across holds more
        /// than this many times the inliers of its fit along (ours).
        hopper_axis_ratio: usize = 2, AtLeast(1);
        /// A scan whose decks stand more than this off level is levelled first, and says so (ours:
        /// a drone's levelling is good to a few tenths of a degree, and below this the plane fits
        /// take the tilt in their stride).
        level_min_tilt_deg: f32 = 0.5, Angle;
        /// ...and one tilted more than this is refused, naming the angle (ours: beyond it the decks'
        /// and walls' normals no longer tell up from across reliably).
        level_max_tilt_deg: f32 = 15.0, Angle;
        /// The largest horizontal plate's normal is looked for among normals within this angle of
        /// the input's vertical (ours: twice the largest tilt levelled)...
        level_search_cone_deg: f32 = 30.0, Angle;
        /// ...then within this of their mean, which the walls' and the hopper's no longer reach
        /// (ours)...
        level_narrow_cone_deg: f32 = 12.0, Angle;
        /// ...and the plate is fitted on the normals within this of that mean, constrained to it
        /// (ours).
        level_plate_cone_deg: f32 = 10.0, Angle;
        /// Fewest normals a cone's mean is taken from (ours).
        level_min_normals: usize = 100, AtLeast(1);
        /// Which input axis is up: "z", "-z", "y", "-y", "x" or "-x"; null (the default) finds it
        /// from the structure: +z unless the scan is a whole tank only another way up (ours: many
        /// exporters write Y-up clouds; a scan upside down has its hopper at the top).
        up: Option<crate::Axis> = None, Any;
        /// The other ways up are tried on an even sample of at most this many points (ours: the
        /// stages find a tank's members on a few hundred thousand).
        up_trial_points: usize = 300_000, AtLeast(10_000);
        /// The unit the scan is written in: "m", "ft", "mm", "in" or "cm"; null (the default) finds it from
        /// the tank's size (its bulk, the central 90 % on each axis, within `min_extent_m` to
        /// `max_extent_m` in that unit) and, where two units fit, from its members' spacings
        /// (ours: exporters write feet, inches and millimetres with nothing in the file saying so).
        units: Option<crate::Units> = None, Any;
        /// A tank's webframes and stringer decks stand at least this far apart, m... (ours: tankers'
        /// web frames and stringers stand 3–6 m apart; metres read as feet put them 1–2 m apart)
        units_min_spacing_m: f32 = 2.0, Positive;
        /// ...and at most this (ours: feet read as metres put them 10–20 m apart).
        units_max_spacing_m: f32 = 8.0, Positive;
    }
}

section! {
    pub struct HullConfig {
        /// Candidates' normals within this angle of the expected hull normal. Paper: 45°.
        normal_angle_deg: f32 = 45.0, Angle;
        /// Candidates within this depth of the extremity along each direction. The paper gives no value
        /// for the hull; it uses 1 m for the outer side shell, and so do we.
        depth_m: f32 = 1.0, Positive;
        /// The extremity is this quantile of positions along the direction, not the maximum, so a stray
        /// point left by outlier removal cannot move it (ours).
        extremity_quantile: f32 = 0.999, Share;
        /// Points within this distance of a hull plane or the hopper are removed before looking for
        /// webframes and stringers; large enough to take the longitudinal stiffeners too. Paper: 0.8 m.
        removal_distance_m: f32 = 0.8, Positive;
        /// Fewest candidates worth a fit (ours): below this the scan does not cover the surface.
        min_candidates: usize = 50, AtLeast(1);
        /// A hull surface spans the tank (ours): its inliers fill at least this share of the cells of
        /// the cloud's extent in the plate's two directions. A row of face plates or flanges near the
        /// hull may reach across the tank, but fills far less.
        min_coverage: f32 = 0.3, Share;
        /// Side of those cells, m (ours).
        coverage_cell_m: f32 = 1.0, Between(0.05, 10.0);
        /// A hull surface (and the hopper) is a plate: its plane holds at least this share of its
        /// candidates... (ours: measured on generated tanks 0.59–1.0, with clutter and drift; a
        /// uniform volume gives 0.32, a pipe 0.41, a sphere 0.2)
        min_plate_share: f32 = 0.5, Share;
        /// ...or is this many times denser than the candidates 0.5–1 m off it (ours: generated tanks
        /// 66 and far more, even with a second layer from drift; a uniform volume ≤ 16, a pipe ≤ 13).
        min_plate_contrast: f32 = 40.0, Positive;
        /// A fitted hull plane more than this off its cardinal direction of the tank frame is not a
        /// hull plate (ours: a tank's plates are square to within a degree or two, drift adds
        /// about as much; a room's wall 20° off is not a bulkhead, and an unlevelled scan is said).
        max_tilt_deg: f32 = 10.0, Angle;
    }
}

section! {
    pub struct HopperConfig {
        /// Candidates' normals: |nx| below this. Paper: 0.1. Ours 0.3: a hopper's normals are noisy (its
        /// longitudinals stand 0.3 m proud every 0.8 m, inside a k = 50 neighbourhood), and with 0.1
        /// whole hoppers lost nearly all their candidates; the plate itself must still satisfy 0.1
        /// (`plate_max_abs_nx`).
        max_abs_nx: f32 = 0.3, Share;
        /// The fitted plate's normal: |nx| below this. Paper: 0.1 (its candidate rule).
        plate_max_abs_nx: f32 = 0.1, Share;
        /// Paper: |ny| < 0.9.
        max_abs_ny: f32 = 0.9, Share;
        /// Paper: |nz| < 0.9.
        max_abs_nz: f32 = 0.9, Share;
        /// The plate faces the tank: its normal is within this angle of 45° inward (ours). Within the
        /// band above, normals leaning inward are within 40° of it; the webs of the hopper's
        /// longitudinals, leaning outward, at least 50°.
        inward_max_angle_deg: f32 = 40.0, Angle;
        /// The plate's inliers span at least this much across its slope (central 90 %, ours:
        /// hoppers rise 2–6 m; the blended normals along a room's floor-to-wall corner make a strip
        /// one neighbourhood wide).
        min_width_m: f32 = 1.0, Positive;
        /// ...and along at least this share of the tank's length (central 90 %, ours: the paper's
        /// hopper spans the full longitudinal length; a slope a few metres long is a bracket, a
        /// chute, or a room's furniture).
        min_length_share: f32 = 0.5, Share;
    }
}

section! {
    pub struct WebframeConfig {
        /// Candidates within this distance below the deck plane (and, ours, above the bottom's).
        /// Paper: 1.5 m.
        deck_band_m: f32 = 1.5, Positive;
        /// Candidates within this half width of the tank's centre line. Paper: |y| < 0.5 m.
        slice_half_width_m: f32 = 0.5, Positive;
        /// Candidates' normals with |n·ex| above this. Paper: 0.8.
        min_abs_nx: f32 = 0.8, Share;
        /// Histogram bins over the longitudinal extent. Paper: 100.
        bins: usize = 100, Between(3.0, 100_000.0);
        /// Minimum peak height at `peaks.reference_points`, scaled with the cloud (see the module
        /// doc). Paper: 500.
        min_peak_points: f32 = 500.0, Positive;
        /// Peaks closer than this are one webframe (ours: webframes stand metres apart).
        min_peak_distance_m: f32 = 1.5, Positive;
        /// Points within this distance of a peak feed its plane fit. Paper: 1.0 m.
        window_m: f32 = 1.0, Positive;
        /// DBSCAN neighbourhood radius for the inlier refinement (the paper gives none; ours: several
        /// point spacings of a sparse drone scan).
        dbscan_eps_m: f32 = 0.3, Positive;
        /// DBSCAN core-point neighbour count (ours).
        dbscan_min_points: usize = 8, AtLeast(1);
        /// A webframe is a transverse ring frame: its largest cluster spans at least this fraction of the
        /// tank's height and of its width (ours; real ring frames span the whole section).
        min_span_fraction: f32 = 0.4, Share;
        /// Largest tilt of a webframe's normal from the longitudinal axis (ours).
        max_tilt_deg: f32 = 10.0, Angle;
        /// Plane fits tried per peak, each without the previous fit's inliers, until one is a frame
        /// (ours: the face plates of decks along a bulkhead can outnumber a shallow ring near it).
        fits_per_peak: usize = 3, Between(1.0, 100.0);
    }
}

section! {
    pub struct StringerConfig {
        /// Candidates' normals with |n·ez| above this. Paper: 0.8.
        min_abs_nz: f32 = 0.8, Share;
        /// Candidates within this distance of the chosen wall. Paper: 4 m.
        wall_band_m: f32 = 4.0, Positive;
        /// Histogram bins over the vertical extent. Paper: 100.
        bins: usize = 100, Between(3.0, 100_000.0);
        /// Minimum peak height at `peaks.reference_points`, scaled with the cloud. Paper: 500.
        min_peak_points: f32 = 500.0, Positive;
        /// Peaks down to this share of that height are tried too (ours: a top deck the drone saw
        /// from afar keeps a few per cent of its returns, and its peak falls below the paper's
        /// height; the verification, not the height, tells a deck, and the confidence says it is
        /// thinly seen).
        weak_peak_share: f32 = 0.2, Share;
        /// Paper: minimum inter-peak distance 3 m. Ours: 2 m, applied among verified plates only (real
        /// decks may be 2.5 m apart; the verification, not the distance, keeps flanges out).
        min_peak_distance_m: f32 = 2.0, Positive;
        /// Candidates within this distance of a peak feed its plane fit. Paper: 0.5 m.
        window_m: f32 = 0.5, Positive;
        /// Side of the square cells in which a deck's coverage is counted (ours): the plane fit prefers
        /// the surface covering most of the deck's area over one that merely has most points, so the
        /// many flanges and face plates at nearly the same height cannot outvote a sparsely seen deck.
        coverage_cell_m: f32 = 0.5, Between(0.05, 10.0);
        /// A stringer deck runs along its wall: its inliers cover at least this fraction of the wall's
        /// length (ours; flanges of webframes and brackets are short).
        min_length_fraction: f32 = 0.5, Share;
        /// A stringer deck is a platform: its inliers reach at least this far out from the wall (ours;
        /// real decks are 1–3.5 m wide, the webs of longitudinals 0.2–0.5 m deep, the knuckle shelf
        /// ~0.6 m; the 90th percentile of a 1 m deck's points is 0.9 m out).
        min_width_m: f32 = 0.7, Positive;
        /// A deck's plane is fitted on its points at least this far out from the wall, where it has
        /// them (ours: the webs of the longitudinals stand 0.2–0.5 m out of the wall every 0.7–0.9 m
        /// up it, decks reach 1–3.5 m; a sparsely seen deck's fit was drawn to the web next to it,
        /// 0.1–0.25 m off).
        clear_of_wall_m: f32 = 0.5, Positive;
        /// Largest tilt of a deck's normal from vertical (ours: decks are level with the bottom to a
        /// fraction of a degree, while a steeper plane through a narrow deck and the webs of the
        /// longitudinals beside it covers more cells).
        max_tilt_deg: f32 = 3.0, Angle;
        /// A deck's candidates per metre of thickness on its plane, over those in the slabs from two to
        /// four inlier distances off it, at least this (ours: a plate gives tens, scattered returns ~1).
        min_contrast: f32 = 3.0, Positive;
        /// Bins along the wall in which a deck's length is counted, m (ours).
        length_bin_m: f32 = 1.0, Between(0.05, 10.0);
        /// A deck is fitted on its points beyond the longitudinals' webs alone when it has this
        /// many there (ours).
        clear_min_points: usize = 50, AtLeast(3);
        /// An unconfirmed peak is said when its plate holds at least this share of a confirmed
        /// deck's points (ours: a top deck seen with 2 % of its returns holds about that).
        unconfirmed_min_share: f32 = 0.015, Share;
    }
}

section! {
    /// When a member found is doubted (`crate::confidence`): every rule compares it with its peers in
    /// the same scan (ours, all of them: there is no paper figure for this).
    pub struct ConfidenceConfig {
        /// A member holding less than this share of what its peers hold (points for its area, for
        /// the hull; the median member's points, for webframes and decks) is placed from too few
        /// points to rely on.
        few_points_share: f32 = 0.1, Share;
        /// Below this share it is sparse: doubted, less strongly.
        sparse_points_share: f32 = 0.3, Share;
        /// A hull plate with less of its outline scanned than this is doubted.
        min_covered_fraction: f32 = 0.6, Share;
        /// A member standing more than this off square to the tank (level, for decks) is doubted
        /// (webframes and decks are fitted within 10–15°; real ones are square within a degree).
        max_tilt_deg: f32 = 2.0, Angle;
        /// A hull plate whose points scatter about its plane more than this many times the median
        /// plate's, and by more than `min_scatter_m`, is doubted.
        max_scatter_ratio: f32 = 2.0, Positive;
        /// ...by more than this, m.
        min_scatter_m: f32 = 0.02, Positive;
        /// A webframe whose points span less than this share of the tank's section is doubted (ring
        /// frames span all of it).
        min_section_span: f32 = 0.6, Share;
        /// A webframe spacing farther than this from the median spacing doubts both its webframes
        /// (the paper's spacings agree with the drawing within 0.01 m).
        spacing_tolerance_m: f32 = 0.015, Positive;
    }
}

section! {
    pub struct LabelConfig {
        /// A point belongs to a fitted structure within this distance of its plane (ours: wider than the
        /// RANSAC inlier distance so that the noise tails and face plates are painted too).
        distance_m: f32 = 0.15, Positive;
        /// Cell size of the occupancy footprints that bound each structure's extent (ours).
        footprint_cell_m: f32 = 0.5, Between(0.05, 10.0);
        /// Hull points must have normals within this angle of the plate's: this keeps the webs of the
        /// longitudinal stiffeners, which stand square to the plate, off the hull (ours).
        hull_normal_angle_deg: f32 = 60.0, Angle;
        /// A hull plate's own points lie within this many σ of its plane, σ its inliers' measured
        /// spread (ours: 3σ holds 99.7 % of Gaussian range noise).
        hull_band_sigmas: f32 = 3.0, Positive;
        /// The band is never narrower than this (ours: a few millimetres of plate thickness and
        /// waviness a fit cannot follow).
        hull_band_min_m: f32 = 0.03, Positive;
        /// Beyond the band (up to `distance_m`) a point joins the hull only with a normal this close
        /// to the plate's: there, stiffener webs near their roots have normals tilted by the corner
        /// they stand in (ours).
        hull_off_band_normal_angle_deg: f32 = 25.0, Angle;
        /// A point standing square to a webframe or stringer deck within this distance of its plane
        /// (and inside its footprint, away from the hull's stiffeners) is on its face plate (ours: face
        /// plates are 0.15–0.6 m wide, centred on the web).
        face_plate_reach_m: f32 = 0.35, Positive;
        /// A stringer deck's face plate stands on its free edge: this far across it, on one side, the
        /// deck's footprint ends (ours: beyond the footprint's margin, up to ~2 m where its 0.5 m cells
        /// lie diagonal to the edge; a bracket under the deck has the deck on both sides, as decks run
        /// for metres along their walls).
        face_plate_edge_probe_m: f32 = 2.5, Positive;
        /// Points this close to a hull plate that are on no other structure are its longitudinal
        /// stiffeners (ours: T-profiles stand 0.2–0.5 m proud of the plate).
        stiffener_depth_m: f32 = 0.6, Positive;
        /// A point supports a structure's footprint when it is on its plane and |n · plane normal|
        /// exceeds this (ours: the normal within ~37° of the plate's).
        support_min_abs_cos: f32 = 0.8, Share;
        /// How the stiffeners' webs are traced on each hull plate.
        stiffener_webs: StiffenerWebConfig = StiffenerWebConfig::default(), Section;
        /// A point above a hull plate's band traces a web when its normal leans at least this far off
        /// the plate's (ours: a plate's own normals lean a few degrees at most; a shallow stiffener's
        /// web, within a neighbourhood of its plate and flange, leans less than the 25° off the band
        /// that would make it a stiffener point, yet its in-plane lean still points across the web).
        stiffener_web_min_tilt_deg: f32 = 10.0, Angle;
        /// A point standing proud of its hull plate's own level there (the plate's mean, which a dent
        /// lifts with it) by more than this many of the plate's bands is not the plate: it is a
        /// stiffener's flange (ours: 2 × the 3σ band, so a plate point needs a 6σ error to leave; a
        /// shallow stiffener's flange stands within `distance_m` of the plane).
        flange_min_height_bands: f32 = 2.0, Positive;
    }
}

section! {
    /// How a hull plate's stiffener webs are traced ([`crate::stiffener_webs`]; ours, all of them).
    #[derive(Copy)]
    pub struct StiffenerWebConfig {
        /// The webs of the stiffeners are traced on each hull plate from their points above the
        /// plate's band, in strips along the webs this wide (ours: a fifth of the 0.5–0.9 m between
        /// stiffeners, so one strip sees one web)...
        strip_width_m: f32 = 0.1, Positive;
        /// ...and this long, each strip's web taken as straight (ours: webs are straight for metres,
        /// and a web seen at a grazing angle has only a few points per metre).
        strip_length_m: f32 = 2.0, Positive;
        /// Web normals are binned by their in-plane angle (mod 180°) in steps of this many degrees.
        angle_bin_deg: f32 = 5.0, Angle;
        /// A web point belongs to a direction when its in-plane normal is within this of it.
        angle_tolerance_deg: f32 = 15.0, Angle;
        /// A second direction of stiffeners on the same plate counts when it holds this share of
        /// the first's web points (stiffeners crossing, e.g. a bulkhead's horizontal and vertical
        /// ones).
        second_direction_share: f32 = 0.25, Share;
        /// A strip's trace is used only from this many web points (fewer give no reliable
        /// position).
        min_trace_points: u32 = 4, AtLeast(1);
        /// A trace's window moves to the mean of its points at most this many times, or until it
        /// moves less than `mean_shift_settled_m`.
        mean_shift_steps: usize = 8, AtLeast(1);
        /// A window moving less than this has settled, m.
        mean_shift_settled_m: f32 = 0.001, Positive;
        /// The plate's own level (its mean distance from the plane) is taken in cells this size:
        /// under a dent's radius (0.3 m and more), so a dent lifts the level with it.
        level_cell_m: f32 = 0.2, Between(0.01, 10.0);
        /// A plate's stiffeners as members ([`crate::stiffener_webs::StiffenerWebs::lines`]): traces of the main
        /// direction farther apart across the webs than this are of two stiffeners (ours: a web's
        /// traces agree within a few centimetres; stiffeners stand 0.4 m apart and more).
        line_gap_m: f32 = 0.15, Positive;
        /// A stiffener's position is the mean of its traces within this of their median (ours: a
        /// web's traces spread ±1–2 cm with the noise; a bracket's or a neighbour's stray farther).
        line_trim_m: f32 = 0.04, Positive;
        /// The webs' drift across the plate per metre along them is at most this (ours: the
        /// direction from shallow webs' normals was seen 1–2° off; 0.05 m/m is 3°).
        max_drift: f32 = 0.05, Positive;
        /// A stiffener is a member where its web is traced in this many strips at least...
        line_min_strips: u32 = 2, AtLeast(1);
        /// ...and in this share of the strips of the plate's best-traced stiffener (a bracket or a
        /// pipe support leaves a trace or two; a stiffener runs the plate's length).
        line_min_share: f32 = 0.25, Share;
        /// A stiffener farther than this share off (whole multiples of) the plate's typical
        /// spacing from each neighbour is doubted: it may be a corner's shelf or bracket, or
        /// misplaced; so is a first or last line by a corner (ours: drawings space a plate's
        /// stiffeners evenly to the centimetre).
        end_spacing_tolerance: f32 = 0.1, Share;
        /// A stiffener seen by fewer than this share of its plate's typical stiffener's web points
        /// is doubted (ours: one hidden behind a stringer deck, traced from a few points a metre,
        /// lands 3–4 cm off).
        few_points_share: f32 = 0.3, Share;
        /// ...as is one seen by fewer web points than this, whatever its plate's (ours: a 10 M
        /// point scan sees a stiffener by thousands, a sparse one by tens).
        line_min_points: u32 = 100, AtLeast(1);
        /// A stiffener within this of a stringer deck or another hull plate running along it is
        /// doubted: a deck hides it in part and its brackets' points pull its trace (ours: 3 cm off
        /// at 0.14 m from one); by a corner, the other plate's flanges lean as its web (13 cm off
        /// at 0.27 m from the deck). A line this close to a webframe running along it is the
        /// webframe's web meeting the plate, no stiffener.
        beside_plate_m: f32 = 0.3, Positive;
        /// A plate's first or last line within this of another hull plate running along it, and off
        /// the plate's spacing, is that plate's structure (its stiffeners' flanges: they stand as
        /// deep as their webs, 0.2–0.45 m; a knuckle shelf), not a stiffener.
        corner_structure_m: f32 = 0.5, Positive;
        /// A plate's lines standing more than this apart (their median spacing) are no stiffeners
        /// (ours: longitudinals and bulkhead stiffeners stand 0.5–1.1 m apart; a sparse scan's
        /// side shell shows the webframes' roots 4–5 m apart as lines).
        max_spacing_m: f32 = 1.6, Positive;
        /// A line between two that stand the plate's typical spacing apart, within this share of
        /// it, and seen less than either is no stiffener (ours: drawings space a plate's
        /// stiffeners evenly; the end of a stringer deck's face plate on a bulkhead is such a line).
        spacing_tolerance: f32 = 0.25, Share;
        /// ...and where its web stands square to the plate: the mean sine of its points' lean off
        /// the plate's normal at least this (ours: a web's ~0.9 (noise and its corners take some);
        /// a horizontal knuckle shelf in front of a 45° hopper, 0.7).
        line_min_square: f32 = 0.8, Share;
        /// A stiffener point takes the number of the stiffener whose web is within this, in the
        /// plate's plane (ours: a flange reaches 0.05–0.1 m to either side of its web).
        member_reach_m: f32 = 0.25, Positive;
        /// A finding this close to a stiffener's web, in the plate's plane, is located "at" it
        /// rather than between it and its neighbour (half a longitudinal's flange, 0.1–0.15 m
        /// wide).
        at_stiffener_m: f32 = 0.06, Positive;
        /// A plate's first stiffener standing farther than this many of its spacings from where
        /// the plate meets the next plate on its datum's side may not be its first: the numbers
        /// are doubted (drawings put the first within a spacing of the plate's edge; ours: one
        /// spacing on the walls, less on the others).
        first_max_spacings: f32 = 1.25, Positive;
        /// A line within this of another hull plate it runs along is the corner's structure (a
        /// knuckle shelf at the hopper's top, 0.01 m from it), not a stiffener (ours: a first
        /// stiffener may stand 0.2 m from the plate's corner)...
        line_min_from_plate_m: f32 = 0.1, Positive;
        /// ...a plate running along the line: |its normal · the line's direction| under this.
        corner_max_abs_cos: f32 = 0.3, Share;
    }
}

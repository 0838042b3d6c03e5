//! The inspection findings' tunables (not in the paper: all ours but the limits).

use super::bounds::section;

section! {
    /// The inspection findings (deviation map, deformations, coverage; not in the paper: all ours but
    /// the limits).
    pub struct FindingsConfig {
        /// A plate point counts for the deviation map when its normal is within this angle of the
        /// plate's: face plates and stiffener webs stand square to it; the flank of a dent as deep as
        /// a fifth of its radius leans ~30° (ours).
        normal_angle_deg: f32 = 35.0, Angle;
        /// Cell of the grid the undeformed reference surface is estimated on (ours: a few hundred
        /// points per cell on a 10 M-point scan, well below the 1.5 m of a dent's radius).
        reference_cell_m: f32 = 0.5, Between(0.05, 10.0);
        /// First pass: the median of the cells within this radius. A dent of radius ≤ 1.5 m covers
        /// less than a quarter of the window, so the median is not pulled by it (ours).
        reference_radius_m: f32 = 3.0, Between(0.5, 20.0);
        /// Second pass: the cells' own medians, bridged across those deviating from the first pass
        /// and this margin around them (ours: the flank of a dent beyond the threshold).
        exclusion_margin_m: f32 = 0.5, Between(0.0, 10.0);
        /// Cell of the deformation grid (ours: resolves a 0.4 m dent); made coarser on sparse scans so
        /// that a cell holds at least `min_cell_points` points.
        cell_m: f32 = 0.1, Between(0.01, 2.0);
        /// ...and at least this many points a cell.
        min_cell_points: usize = 6, AtLeast(1);
        /// Detection threshold: this many σ of the plate's cell deviations (ours: 3σ)…
        detection_sigmas: f32 = 3.0, Positive;
        /// …never below this (ours: the 15 mm; the paper's scans have 2 cm range noise).
        min_detection_m: f32 = 0.015, Positive;
        /// A fixed threshold instead of the measured one, m.
        detection_threshold_m: Option<f32> = None, Positive;
        /// A deformation covers at least this area (ours: four 0.1 m cells).
        min_area_m2: f32 = 0.04, Positive;
        /// No deformation is read this close to a cell where a quarter of the plate's points face
        /// another way: another structure stands there (a free edge's face plate, half its 0.3 m off
        /// the plate; a wall's longitudinals under a deck) and mixes its points into the cells (ours:
        /// a 0.1–0.2 m cell and the noise around it).
        edge_margin_m: f32 = 0.2, Positive;
        /// A stringer deck's cells this close to its wall and its ends (the border of its points)
        /// read no deformation: a wall's longitudinals run parallel to the deck at whatever height the
        /// deck meets them, and one just above or under it hides the deck behind its web (ours: webs
        /// 0.2–0.5 m deep, as `stringers.clear_of_wall_m`; a 0.45 m web 6 cm above a deck read as a
        /// +64 mm bulge along it).
        stringer_deck_wall_margin_m: f32 = 0.5, Positive;
        /// Parts of a stringer deck's points narrower than this between where the deck ends (the
        /// border of its points and its open regions, `stringer_deck_open_area_m2`) read no
        /// deformation: not the deck (1.5 m wide or more) but a strip of another member parallel to
        /// it, as a deck transverse's face plate a few centimetres above it, labelled the deck's and
        /// running across the tank (ours: face plates 0.15–0.8 m wide and the noise around them; 5–7 cm
        /// above a deck they read as bulges of 17–44 mm beyond its free edge).
        stringer_deck_min_width_m: f32 = 1.0, Positive;
        /// Empty regions among a stringer deck's points from this area up are where the deck ends
        /// (beyond its free edge, between the webframes' face plates that cross the tank above it),
        /// not holes in it (the shadow of a bracket, an unscanned patch), m² (ours: the shadows
        /// between a deck's brackets are ~1 m²; the tank's middle between two webframes is tens).
        stringer_deck_open_area_m2: f32 = 4.0, Positive;
        /// Permissible distortion per surface kind.
        limits: DistortionLimits = DistortionLimits::default(), Section;
        /// Cell of the coverage grid (ours).
        coverage_cell_m: f32 = 0.25, Between(0.01, 10.0);
        /// Unscanned regions of a surface from this area up are reported as holes (the 0.5 m²).
        min_hole_area_m2: f32 = 0.5, Positive;
        /// A point sees its plate's plating when it lies no farther than this in front of the plate's
        /// reference (ours: a stiffener's flange stands its depth, 0.15–0.3 m, off the plate; the
        /// plating behind it is not seen).
        plating_band_m: f32 = 0.1, Positive;
        /// Two layers of one plate at least this far apart, each ≥ 20 % of a cell's points, are a
        /// double surface (registration drift) rather than noise (ours)…
        double_min_separation_m: f32 = 0.05, Positive;
        /// …and this many of the layers' own σ apart (ours: a single noisy layer split in two is ~2.7σ,
        /// an evenly smeared one 3.5σ).
        double_separation_sigmas: f32 = 4.0, Positive;
        /// Double-surface regions from this area up are reported (ours).
        double_min_area_m2: f32 = 1.0, Positive;
        /// A web frame ring's coverage is read in the band of its web within this of the hull
        /// plating it stands on, where every ring has web whatever its opening (ours: rings 1.2–2.4 m
        /// deep, their manholes' outer edges 0.9 m in; real deck transverses 1.5–4 m deep)…
        ring_band_m: f32 = 1.0, Between(0.1, 10.0);
        /// …in steps of this along the plating…
        ring_step_m: f32 = 0.25, Between(0.01, 10.0);
        /// …a step seen with at least this many of the ring's points in the band (a stray point is
        /// not a seen web; a 200 k-point scan puts ~10 in a step).
        ring_min_points: usize = 3, AtLeast(1);
        /// Unseen runs along a ring's plating from this length up are its gaps (ours: as a hole's
        /// 0.5 m², two steps across the band).
        ring_min_gap_m: f32 = 0.5, Positive;
        /// A member counts as seen for the close-up survey from this share of it seen, and as not
        /// seen below `close_up_not_seen_share` (a surveyor's choice; IACS Rec. 42 leaves it to the
        /// class society: 90 % as the issue asks).
        close_up_seen_share: f32 = 0.9, Share;
        /// (see `close_up_seen_share`)
        close_up_not_seen_share: f32 = 0.1, Share;
        /// The counts and levels its statistics rest on.
        statistics: StatisticsConfig = StatisticsConfig::default(), Section;
    }
}

section! {
    /// Permissible distortion (unfairness) of plating, m: by default the "limit" column of IACS
    /// Recommendation No. 47 (Shipbuilding and Repair Quality Standard), Part A, Table 6.9 "Fairness of
    /// plating between frames", as we read it — new-construction limits, the strictest published;
    /// surveyors set their class society's in-service criteria here (or in the page).
    pub struct DistortionLimits {
        /// Tank top (the cargo tank's bottom in a double hull): 8 mm.
        bottom_m: f32 = 0.008, Positive;
        /// Strength deck, parallel part: 8 mm.
        deck_m: f32 = 0.008, Positive;
        /// Shell plate, parallel part: 8 mm.
        outer_side_shell_m: f32 = 0.008, Positive;
        /// Longitudinal bulkhead: 8 mm.
        inner_side_m: f32 = 0.008, Positive;
        /// Transverse bulkheads: 8 mm.
        bulkhead_m: f32 = 0.008, Positive;
        /// Hopper plate (a tank boundary, as the bulkheads): 8 mm.
        hopper_m: f32 = 0.008, Positive;
        /// Interior members (web of girders): 7 mm.
        webframe_m: f32 = 0.007, Positive;
        /// Interior members: 7 mm.
        stringer_deck_m: f32 = 0.007, Positive;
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

section! {
    /// The counts and levels the findings' statistics rest on: how many points or cells make an
    /// estimate, and how far it must clear its uncertainty (ours, all of them).
    pub struct StatisticsConfig {
        /// Below this many points a cell's median is not used for the reference.
        reference_min_points: usize = 5, AtLeast(1);
        /// A cell tested for two layers holds at least this many points.
        layer_test_min_points: usize = 20, AtLeast(2);
        /// Doubled patches of fewer cells are stray (a stiffener's flange in one cell).
        double_min_patch_cells: usize = 2, AtLeast(1);
        /// Each layer of a double surface holds at least this share of the cell's points.
        min_layer_share: f32 = 0.2, Share;
        /// The depth of a region is read from a quadratic through at least this many points around
        /// its deepest cell.
        depth_fit_min_points: usize = 40, AtLeast(6);
        /// A region's depth fit is repeated at up to about this many places where the plate does
        /// not deviate, and counts their scatter with at least `min_calibration_fits`.
        calibration_fits: usize = 48, Between(1.0, 10_000.0);
        /// (see `calibration_fits`)
        min_calibration_fits: usize = 12, AtLeast(2);
        /// A region's depth clears its level of detection by this many of its standard errors to
        /// be reported.
        detection_standard_errors: f32 = 3.0, Positive;
        /// A cell where more than this share of the plate's points face another way holds another
        /// structure's points (within a plate, noise leaves ~0 facing away; a face plate's cell
        /// ~0.5–1).
        max_away_share: f32 = 0.25, Share;
        /// Such a cell is an edge when it lies within this many cells of where the plate's points
        /// end.
        edge_reach_cells: f32 = 2.0, Positive;
        /// The reference is bridged across the cells it leaves out by this many relaxation sweeps
        /// (enough to cross the widest bridged region of a plate).
        bridge_iterations: usize = 400, Between(1.0, 10_000.0);
        /// A reference cell counts for the registration smear with this many points (its fourth
        /// moment needs them).
        smear_min_points: usize = 60, AtLeast(5);
        /// A registration smear is taken where the plate's mean excess kurtosis lies this many of
        /// its standard errors below zero.
        smear_significance: f32 = 3.0, Positive;
        /// The reference's unpredictability across a bridge is measured at lags up to this many
        /// cells...
        max_lag_cells: usize = 6, AtLeast(1);
        /// ...each lag's second differences counting with this many pairs.
        lag_min_pairs: usize = 20, AtLeast(2);
    }
}

//! The pipeline against exact truth on realistic synthetic tanks: hull 7/7, exact webframe and
//! stringer counts, spacings, positions, instances and labels within [`Tolerances::REALISTIC`].

use tankseg_core::Side;
use tankseg_synth::{Drift, ScanParams, StringerWalls, TankLayout};
use tankseg_tests::{check, run, Tolerances};

fn params(points: usize, seed: u64) -> ScanParams {
    ScanParams {
        points,
        seed,
        ..Default::default()
    }
}

#[test]
fn paper_tank_starboard() {
    check(
        &run(
            &TankLayout::default(),
            &params(1_500_000, 11),
            Side::Starboard,
        ),
        Tolerances::REALISTIC,
    );
}

#[test]
fn paper_tank_port() {
    check(
        &run(&TankLayout::default(), &params(1_500_000, 12), Side::Port),
        Tolerances::REALISTIC,
    );
}

#[test]
fn six_webframes_three_stringers_noisy_with_outliers() {
    let layout = TankLayout {
        webframes: 6,
        webframe_spacing_m: 4.0,
        stringer_heights_m: vec![18.2, 12.6, 7.3],
        ..Default::default()
    };
    let p = ScanParams {
        range_noise_m: 0.03,
        outlier_fraction: 0.04,
        ..params(1_500_000, 13)
    };
    check(&run(&layout, &p, Side::Starboard), Tolerances::REALISTIC);
}

#[test]
fn four_webframes_five_stringers_with_drift() {
    let layout = TankLayout {
        webframes: 4,
        webframe_spacing_m: 5.3,
        width_m: 20.0,
        height_m: 24.0,
        stringer_heights_m: vec![21.0, 17.4, 13.9, 10.1, 6.6],
        ..Default::default()
    };
    let p = ScanParams {
        drift: Drift {
            translation_m: 0.1,
            yaw_deg: 0.2,
            step_m: 0.0,
        },
        ..params(1_500_000, 14)
    };
    check(&run(&layout, &p, Side::Port), Tolerances::REALISTIC);
}

#[test]
fn lowest_stringer_deck_high_above_the_bottom() {
    let layout = TankLayout {
        stringer_heights_m: vec![19.4, 15.6, 11.8],
        ..Default::default()
    };
    check(
        &run(&layout, &params(1_200_000, 15), Side::Starboard),
        Tolerances::REALISTIC,
    );
}

/// Three webframes in a tank wider than it is long: the extents alone would swap the axes (the
/// paper assumes length > width); the hopper's direction tells them apart.
#[test]
fn short_wide_tank_three_webframes() {
    let layout = TankLayout {
        webframes: 3,
        webframe_spacing_m: 4.0,
        width_m: 23.6,
        height_m: 23.7,
        stringer_heights_m: vec![20.5, 17.2, 11.7, 7.3],
        ..Default::default()
    };
    let p = ScanParams {
        outlier_fraction: 0.05,
        ..params(1_000_000, 16)
    };
    check(&run(&layout, &p, Side::Port), Tolerances::REALISTIC);
}

/// Stringer decks along the transverse bulkheads instead of the long walls.
#[test]
fn stringer_decks_on_the_bulkheads() {
    let layout = TankLayout {
        stringer_walls: StringerWalls::Bulkheads,
        ..Default::default()
    };
    check(
        &run(&layout, &params(1_200_000, 17), Side::Starboard),
        Tolerances::REALISTIC,
    );
}

/// Stringer decks all round the tank.
#[test]
fn stringer_decks_on_all_four_walls() {
    let layout = TankLayout {
        stringer_walls: StringerWalls::All,
        ..Default::default()
    };
    check(
        &run(&layout, &params(1_200_000, 18), Side::Port),
        Tolerances::REALISTIC,
    );
}

/// Plates 15 mm thick (interior members seen on both faces) and a scanner that reads 8 mm long:
/// the hull planes are the inner faces, the spacings those of the mid-planes.
#[test]
fn thick_plates_and_a_range_bias() {
    let p = ScanParams {
        plate_thickness_m: 0.015,
        range_bias_m: 0.008,
        waviness_m: 0.005,
        ..params(1_200_000, 19)
    };
    check(
        &run(&TankLayout::default(), &p, Side::Starboard),
        Tolerances::REALISTIC,
    );
}

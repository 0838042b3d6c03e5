//! The whole pipeline on arbitrary bytes (`tankseg_synth::perturb::FuzzCase`): a small generated
//! tank tilted, in other units, cropped, thinned, with strays, NaN points and copies, or raw
//! coordinates. A result or a typed error is fine; a panic, an abort or a hang is a bug.
//! `tests/totality.rs` runs a short pass of the same decoder in the test suite.
#![no_main]

use tankseg_synth::perturb::FuzzCase;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok((points, side)) = FuzzCase::from_bytes(data).cloud() else {
        return;
    };
    let cloud = tankseg_core::Cloud::new(glam::DVec3::new(512_000.0, 6_199_000.0, 12.0), points);
    let cfg = tankseg_core::Config::default();
    let _ = tankseg_core::segment(&cloud, side, &cfg, &tankseg_core::Silent, &|| {
        std::time::Duration::ZERO
    });
});

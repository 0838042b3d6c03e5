//! Synthetic scans of a mid-section cargo tank of a crude-oil tanker, as an inspection drone's LiDAR
//! sees them, with exact ground truth. Pure computation (no file system, no OS threads required), so
//! the browser can generate its demo tank.
//!
//! - [`layout`]: the tank's structure as a list of plates (hull, hopper, ring webframes with face plates
//!   and manholes, stringer decks with openings, T-profile longitudinals, brackets, a knuckle shelf).
//! - [`scan`]: ray casting from a drone trajectory (occlusion, density falling with range), range
//!   noise, outliers, wavy plates, dents, odometry drift, then a random yaw and offset.
//! - [`perturb`]: what flights and exporters do to a scan afterwards (tilts, units, crops, strays,
//!   NaN points, copies), tanks drawn at random, and clouds that are not tanks, for the tests.

pub mod layout;
pub mod perturb;
pub mod scan;

pub use layout::{StringerWalls, TankLayout};
pub use scan::{
    demo_params, generate, Dent, DentShape, Drift, ScanParams, StiffenerTruth, SynthScan, Truth,
    Unscanned, DEMO_POINTS, DEMO_SEED,
};

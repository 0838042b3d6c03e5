//! `report.json`, exactly as ../shared/contracts/segmentation-output.md fixes it.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Report {
    pub tankseg_version: String,
    pub input: InputInfo,
    pub frame: FrameInfo,
    /// Keys: bottom, deck, outer_side_shell, inner_side, fore_bulkhead, aft_bulkhead, hopper;
    /// `null` when not found (a warning says why).
    pub hull: BTreeMap<String, Option<PlaneInfo>>,
    pub webframes: Vec<WebframeInfo>,
    pub webframe_spacings: Vec<f64>,
    pub stringer_decks: Vec<StringerInfo>,
    pub stringer_spacings: Vec<f64>,
    pub warnings: Vec<String>,
    /// Keyed by [`crate::Stage::key`].
    pub timings_ms: BTreeMap<String, f64>,
}

impl Report {
    /// Sets the time a stage took (a front end's own: writing the results).
    pub fn set_time(&mut self, stage: crate::Stage, time: std::time::Duration) {
        self.timings_ms
            .insert(stage.key().to_string(), time.as_secs_f64() * 1000.0);
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct InputInfo {
    pub name: String,
    pub points_read: usize,
    pub points_used: usize,
    pub side: String,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FrameInfo {
    pub origin: [f64; 3],
    pub x_axis: [f64; 3],
    pub y_axis: [f64; 3],
    pub z_axis: [f64; 3],
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PlaneInfo {
    /// `[a, b, c, d]`, unit normal, in input coordinates; hull normals point into the tank.
    pub plane: [f64; 4],
    pub inliers: usize,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct WebframeInfo {
    /// Along `frame.x_axis` from `frame.origin`, m.
    pub x: f64,
    pub plane: [f64; 4],
    pub inliers: usize,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StringerInfo {
    /// Along `frame.z_axis` from `frame.origin`, m.
    pub z: f64,
    pub plane: [f64; 4],
    pub inliers: usize,
}

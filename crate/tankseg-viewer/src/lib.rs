//! tankseg's 3D view: the segmented cloud drawn as GL points in segment colours, with overlay lines
//! (spacing dimensions, plate outlines), on a WebGL2 canvas through three-d. A plain (one-thread,
//! stable) module on the page's main thread; the cloud arrives from the compute worker as arrays.
//!
//! Every point is drawn. The points are uploaded in a shuffled order so that any prefix is an even
//! sample of the cloud: while the camera moves only the first [`MOVING_POINT_BUDGET`] are drawn.

// Everything that touches WebGL exists only in the wasm build; the rest is tested natively.
#[cfg(target_arch = "wasm32")]
mod camera;
#[cfg(target_arch = "wasm32")]
mod lines;
pub mod order;
#[cfg(target_arch = "wasm32")]
mod points;
#[cfg(target_arch = "wasm32")]
mod viewer;

#[cfg(target_arch = "wasm32")]
pub use viewer::{Viewer, MOVING_POINT_BUDGET};

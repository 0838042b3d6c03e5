//! tankseg's 3D view. [`scene::Scene`] derives everything the view shows from a segmented cloud
//! and its report (tank frame, cutaway planes, spacing dimensions, plate outlines); the renderer
//! draws a scene as GL points with overlay lines on a WebGL2 canvas through three-d. The page's
//! wasm module (`tankseg-page`) holds both; nothing here knows the page.
//!
//! Every point is drawn. The points are uploaded in a shuffled order so that any prefix is an even
//! sample of the cloud: while the camera moves only the first [`MOVING_POINT_BUDGET`] are drawn.

pub mod order;
pub mod scene;

// Everything that touches WebGL exists only in the wasm build; the rest is tested natively.
#[cfg(target_arch = "wasm32")]
mod camera;
#[cfg(target_arch = "wasm32")]
mod lines;
#[cfg(target_arch = "wasm32")]
mod points;
#[cfg(target_arch = "wasm32")]
mod renderer;

#[cfg(target_arch = "wasm32")]
pub use renderer::{ColourMode, Renderer, View};

/// Points drawn while the camera moves, so that orbiting stays fluid on an ordinary laptop GPU.
pub const MOVING_POINT_BUDGET: u32 = 2_000_000;

//! tankseg's 3D view. [`scene::Scene`] derives everything the view shows from a segmented cloud
//! and its report (tank frame, cutaway planes, spacing dimensions, plate outlines); the renderer
//! draws a scene as GL points with overlay lines on a WebGL2 canvas through three-d. The page's
//! wasm module (`tankseg-page`) holds both; nothing here knows the page.
//!
//! The GPU holds at most a point budget (chosen from the device). A cloud within it is uploaded
//! whole; a larger one through its level of detail ([`lod::Lod`]): at each rest of the camera, an
//! even sample that is densest near the eye. Either way the points are uploaded in a shuffled
//! order, so that any prefix is an even sample: while the camera moves only the first
//! [`MOVING_POINT_BUDGET`] are drawn.

pub mod dimensions;
pub mod lod;
pub mod order;
pub mod pick;
pub mod scene;

// Everything that touches WebGL exists only in the wasm build; the rest (the camera too) is tested
// natively.
pub mod camera;
#[cfg(target_arch = "wasm32")]
mod lines;
#[cfg(target_arch = "wasm32")]
mod points;
#[cfg(target_arch = "wasm32")]
mod renderer;

pub use camera::View;
#[cfg(target_arch = "wasm32")]
pub use renderer::{ColourMode, Renderer};

/// Points drawn while the camera moves, so that orbiting stays fluid on an ordinary laptop GPU.
pub const MOVING_POINT_BUDGET: u32 = 2_000_000;

/// Points on the GPU where the device does not say (a hardware GPU): ≥ 5 M drawn at rest on a
/// laptop GPU.
pub const DEFAULT_POINT_BUDGET: u32 = 8_000_000;

/// Points on the GPU with a software renderer (SwiftShader, llvmpipe): every frame costs CPU time.
pub const SOFTWARE_POINT_BUDGET: u32 = 4_000_000;

/// The bounding box of x, y, z triples.
pub fn bounds(positions: &[f32]) -> (glam::Vec3, glam::Vec3) {
    let mut lo = glam::Vec3::splat(f32::MAX);
    let mut hi = glam::Vec3::splat(f32::MIN);
    for p in positions.chunks_exact(3) {
        let v = glam::Vec3::from_slice(p);
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo.x > hi.x {
        (glam::Vec3::ZERO, glam::Vec3::ONE)
    } else {
        (lo, hi)
    }
}

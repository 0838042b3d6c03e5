//! The [`Renderer`]: draws a [`Scene`] on a WebGL2 canvas — the cloud, the overlays, the camera.

use crate::camera::{self, View};
use crate::lod::Eye;
use crate::pick::Drawn;
use crate::scene::{Scene, Showing};
use crate::{lines, points, MOVING_POINT_BUDGET};

use glam::Vec3;
use three_d::{ClearState, Context, RenderTarget, Viewport};
use wasm_bindgen::prelude::wasm_bindgen;

/// How the points are coloured.
#[wasm_bindgen]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColourMode {
    /// By segment class (the legend's colours).
    Segment = 0,
    /// By height, blue to red.
    Height = 1,
    /// By the scan's own colours (intensity or RGB), once given with
    /// [`Renderer::set_file_colours`].
    File = 2,
    /// By the signed deviation from the plate (blue away from the tank, white, red into it; grey
    /// off plates), once the scene has deviations.
    Deviation = 3,
    /// By the change of that deviation since a previous survey, coloured as the deviation (grey
    /// where either survey did not see the plate), once compared.
    Change = 4,
}

pub struct Renderer {
    context: Context,
    camera: camera::OrbitCamera,
    points: points::PointsLayer,
    lines: lines::LinesLayer,
    /// Draw every plate's outline.
    pub outlines: bool,
    /// Draw each plate's stiffener spacings.
    pub stiffener_spacings: bool,
    /// Points drawn while the camera moves (the page lowers it where frames take too long).
    pub moving_budget: u32,
    width: u32,
    height: u32,
}

impl Renderer {
    /// A renderer on a WebGL2 context whose drawing buffer is `width` × `height` pixels.
    pub fn new(
        gl: web_sys::WebGl2RenderingContext,
        width: u32,
        height: u32,
    ) -> Result<Renderer, String> {
        let glow = three_d::context::Context::from_webgl2_context(gl);
        // three-d takes its GL context in an Arc; the page's module has one thread.
        #[allow(clippy::arc_with_non_send_sync)]
        let glow = std::sync::Arc::new(glow);
        let context =
            Context::from_gl_context(glow).map_err(|e| format!("cannot start WebGL2: {e}"))?;
        let (width, height) = (width.max(1), height.max(1));
        Ok(Renderer {
            points: points::PointsLayer::new(&context)?,
            lines: lines::LinesLayer::new(&context)?,
            camera: camera::OrbitCamera::new(Viewport::new_at_origo(width, height)),
            context,
            moving_budget: MOVING_POINT_BUDGET,
            outlines: false,
            stiffener_spacings: false,
            width,
            height,
        })
    }

    /// Uploads a scene's cloud and points the camera at it, from the oblique view.
    pub fn show(&mut self, scene: &Scene) {
        let (lo, hi) = crate::bounds(scene.positions());
        self.points.upload(cloud_of(scene));
        self.points.hull_planes = Some(scene.hull_planes().map(|p| match p {
            Some(p) => three_d::vec4(p.normal.x, p.normal.y, p.normal.z, p.d),
            // A plate not found never hides anything.
            None => three_d::vec4(0.0, 0.0, 0.0, 1.0),
        }));
        self.camera.fit(lo, hi);
        let f = scene.frame();
        let (tank_lo, tank_hi) = scene.tank_extent();
        self.camera
            .set_tank_frame(f.origin, f.x_axis, f.y_axis, tank_lo, tank_hi);
        self.camera.view(View::Reset);
    }

    /// Uploads `scene`'s per-point values again (its change map given).
    pub fn refill(&mut self, scene: &Scene) {
        self.points.refill(cloud_of(scene));
    }

    /// Draws `scene`'s labels again after a member was isolated in it or shown with the rest.
    pub fn relabel(&mut self, scene: &Scene) {
        self.points.refill_labels(scene.drawn_labels());
    }

    /// Points the GPU holds at most; `scene` (the one shown, if any) is uploaded again under it.
    pub fn set_point_budget(&mut self, points: u32, scene: Option<&Scene>) {
        self.points.set_budget(points, scene.map(cloud_of));
    }

    pub fn point_budget(&self) -> u32 {
        self.points.budget
    }

    /// The points on the GPU: all, or the level of detail's selection.
    pub fn drawn_points(&self) -> usize {
        self.points.drawn()
    }

    /// Whether the cloud is drawn through its level of detail.
    pub fn has_level_of_detail(&self) -> bool {
        self.points.has_lod()
    }

    /// The scan's own colours (intensity as grey, or RGB): 3 bytes per point, input order.
    pub fn set_file_colours(&mut self, rgb: Vec<u8>) -> Result<(), String> {
        if rgb.len() != 3 * self.points.total() {
            return Err("the colours do not match the cloud's points".into());
        }
        self.points.upload_file_colours(rgb);
        Ok(())
    }

    /// The deviation shown full blue or red, m.
    pub fn set_deviation_scale(&mut self, metres: f32) {
        if metres.is_finite() && metres > 0.0 {
            self.points.deviation_scale_m = metres;
        }
    }

    /// Bit `slot` set = the class is hidden (slots: `Class::slot`).
    pub fn set_hidden_mask(&mut self, mask: u32) {
        self.points.hidden_mask = mask;
    }

    pub fn set_colour_mode(&mut self, mode: ColourMode) {
        self.points.colour_mode = mode;
    }

    /// Hide each hull plate while the camera is outside it (see the points shader).
    pub fn set_cutaway(&mut self, on: bool) {
        self.points.cutaway = on;
    }

    /// Point size in CSS pixels; `pixel_ratio` is the device's.
    pub fn set_point_size(&mut self, size: f32, pixel_ratio: f32) {
        self.points.point_size_px = (size * pixel_ratio).clamp(1.0, 64.0);
    }

    pub fn resize(&mut self, width: u32, height: u32) {
        self.width = width.max(1);
        self.height = height.max(1);
        self.camera
            .set_viewport(Viewport::new_at_origo(self.width, self.height));
    }

    pub fn orbit(&mut self, dx_px: f32, dy_px: f32) {
        self.camera.orbit(dx_px, dy_px, self.height);
    }

    pub fn pan(&mut self, dx_px: f32, dy_px: f32) {
        self.camera.pan(dx_px, dy_px, self.height);
    }

    /// Zoom by wheel steps (positive: closer).
    pub fn zoom(&mut self, steps: f32) {
        self.camera.zoom(steps);
    }

    pub fn view(&mut self, view: View) {
        self.camera.view(view);
    }

    /// The direction the camera looks in (local coordinates, unit).
    pub fn view_direction(&self) -> Vec3 {
        let [position, target, _] = self.camera.state();
        (target - position).normalize_or(Vec3::NEG_Z)
    }

    /// Draws a frame of `scene`; `moving` draws an even sample of at most
    /// [`MOVING_POINT_BUDGET`] points. At rest, a cloud over the budget is drawn from a selection
    /// made for where the camera now is.
    pub fn render(&mut self, scene: Option<&Scene>, moving: bool) {
        let target = RenderTarget::screen(&self.context, self.width, self.height);
        target.clear(ClearState::color_and_depth(0.06, 0.07, 0.09, 1.0, 1.0));
        let Some(scene) = scene else { return };
        if !moving {
            self.points.refresh(self.eye(), cloud_of(scene));
        }
        let camera = self.camera.camera();
        let (z_lo, z_hi) = self.camera.height_range();
        let budget = moving.then_some(self.moving_budget);
        self.points.draw(camera, z_lo, z_hi, budget);
        self.lines.upload(&scene.lines(&self.showing()));
        self.lines.draw(self.camera.camera());
    }

    /// How the camera looks and what the overlays are asked to show.
    pub fn showing(&self) -> Showing {
        Showing {
            view_dir: self.view_direction(),
            eye: self.camera.state()[0],
            outlines: self.outlines,
            stiffener_spacings: self.stiffener_spacings,
            hidden_mask: self.points.hidden_mask,
        }
    }

    /// What is drawn, for picking a point the user sees.
    pub fn drawn(&self) -> Drawn {
        Drawn {
            eye: self.camera.state()[0],
            cutaway: self.points.cutaway,
            hidden_mask: self.points.hidden_mask,
        }
    }

    /// The camera for the level of detail: where it is, where it looks, how wide it sees.
    fn eye(&self) -> Eye {
        let [position, ..] = self.camera.state();
        let aspect = self.width as f32 / self.height as f32;
        Eye {
            position,
            forward: self.view_direction(),
            half_angle_rad: ((camera::FIELD_OF_VIEW_DEG / 2.0).to_radians().tan()
                * (1.0 + aspect * aspect).sqrt())
            .atan(),
        }
    }

    /// Screen position (CSS pixels from the canvas's top left) of a local point, and whether it is
    /// in front of the camera and inside the view.
    pub fn project(&self, p: Vec3, css_scale: f32) -> (f32, f32, bool) {
        let (x, y, visible) = self.camera.project(p);
        (x / css_scale, y / css_scale, visible)
    }

    /// The heights coloured from blue to red in the Height colours (local z).
    pub fn height_range(&self) -> (f32, f32) {
        self.camera.height_range()
    }

    /// Camera position, target and up (local coordinates).
    pub fn camera_state(&self) -> [Vec3; 3] {
        self.camera.state()
    }

    pub fn set_camera_state(&mut self, state: [Vec3; 3]) {
        self.camera.set_state(state);
    }
}

fn cloud_of(scene: &Scene) -> points::Cloud<'_> {
    points::Cloud {
        positions: scene.positions(),
        labels: scene.drawn_labels(),
        deviation: scene.deviation(),
        change: scene.change(),
    }
}

//! The [`Viewer`] the page drives: a WebGL2 canvas, the cloud, the overlays, the camera.

use crate::{camera, lines, points};

use glam::DVec3;
use tankseg_core::{Class, Stage};
use three_d::{ClearState, Context, RenderTarget, Viewport};
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::HtmlCanvasElement;

/// Points drawn while the camera moves, so that orbiting stays fluid on an ordinary laptop GPU.
pub const MOVING_POINT_BUDGET: u32 = 2_000_000;

/// The cloud as the user loaded it (input order), kept to write the labels PLY.
struct CloudData {
    offset: DVec3,
    positions: Vec<f32>,
    labels: Vec<u8>,
    instances: Vec<u16>,
}

/// The contract's classes (`slot`, `code`, `key`, `name`, `colour`), JSON: the page's legend and
/// tables name and colour them from here.
#[wasm_bindgen]
pub fn class_table() -> String {
    serde_json::to_string(&Class::table()).expect("the table serialises")
}

/// The run's stages (`key` of `timings_ms`, `name` for progress), in order, JSON.
#[wasm_bindgen]
pub fn stage_table() -> String {
    serde_json::to_string(&Stage::table()).expect("the table serialises")
}

#[wasm_bindgen]
pub struct Viewer {
    context: Context,
    camera: camera::OrbitCamera,
    points: points::PointsLayer,
    lines: lines::LinesLayer,
    data: Option<CloudData>,
    width: u32,
    height: u32,
}

#[wasm_bindgen]
impl Viewer {
    /// A viewer drawing on `canvas` (WebGL2). `width`/`height` are the drawing buffer's pixels.
    #[wasm_bindgen(constructor)]
    pub fn new(canvas: HtmlCanvasElement) -> Result<Viewer, JsError> {
        let options = js_sys::Object::new();
        // The page reads pixels back (tests, screenshots); the cost is one buffer copy per frame.
        js_sys::Reflect::set(&options, &"preserveDrawingBuffer".into(), &true.into())
            .map_err(|_| JsError::new("cannot set WebGL options"))?;
        let gl = canvas
            .get_context_with_context_options("webgl2", &options)
            .map_err(|_| JsError::new("this browser cannot create a WebGL2 context"))?
            .ok_or_else(|| {
                JsError::new("WebGL2 is not available in this browser (or it is disabled)")
            })?
            .dyn_into::<web_sys::WebGl2RenderingContext>()
            .map_err(|_| JsError::new("the canvas did not give a WebGL2 context"))?;
        let glow = three_d::context::Context::from_webgl2_context(gl);
        let context = Context::from_gl_context(std::sync::Arc::new(glow))
            .map_err(|e| JsError::new(&format!("cannot start WebGL2: {e}")))?;
        let (width, height) = (canvas.width().max(1), canvas.height().max(1));
        Ok(Viewer {
            points: points::PointsLayer::new(&context)?,
            lines: lines::LinesLayer::new(&context)?,
            camera: camera::OrbitCamera::new(Viewport::new_at_origo(width, height)),
            context,
            data: None,
            width,
            height,
        })
    }

    /// Shows a cloud: `positions` x, y, z per point relative to `offset` (input coordinates of the
    /// local origin), with its labels and instances (contract codes). The view is reset to it.
    pub fn set_cloud(
        &mut self,
        positions: Vec<f32>,
        labels: Vec<u8>,
        instances: Vec<u16>,
        offset: Vec<f64>,
    ) -> Result<(), JsError> {
        let n = labels.len();
        if positions.len() != 3 * n || instances.len() != n || offset.len() != 3 {
            return Err(JsError::new(
                "the cloud's arrays do not have matching lengths",
            ));
        }
        let (lo, hi) = points::bounds(&positions);
        self.points.upload(&positions, &labels);
        self.camera.fit(lo, hi);
        self.data = Some(CloudData {
            offset: DVec3::from_slice(&offset),
            positions,
            labels,
            instances,
        });
        Ok(())
    }

    /// The tank frame (local coordinates) the axis views look along.
    pub fn set_tank_frame(&mut self, origin: Vec<f32>, x_axis: Vec<f32>, y_axis: Vec<f32>) {
        let v = |a: &[f32]| glam::Vec3::new(a[0], a[1], a[2]);
        if origin.len() == 3 && x_axis.len() == 3 && y_axis.len() == 3 {
            self.camera
                .set_tank_frame(v(&origin), v(&x_axis), v(&y_axis));
        }
    }

    /// Hull planes for the cutaway: 7 × (a, b, c, d) in local coordinates with normals toward the
    /// tank's inside, in label order (bottom … hopper); a zero normal marks a plate not found.
    pub fn set_hull_planes(&mut self, planes: Vec<f32>) {
        self.points.hull_planes = (planes.len() == 28).then(|| {
            std::array::from_fn(|k| {
                three_d::vec4(
                    planes[4 * k],
                    planes[4 * k + 1],
                    planes[4 * k + 2],
                    planes[4 * k + 3],
                )
            })
        });
    }

    /// Hide each hull plate while the camera is outside it (see the points shader).
    pub fn set_cutaway(&mut self, on: bool) {
        self.points.cutaway = on;
    }

    /// Overlay lines: pairs of points (x, y, z local) and an RGB colour per line.
    pub fn set_lines(&mut self, segments: Vec<f32>, colours: Vec<u8>) {
        self.lines.upload(&segments, &colours);
    }

    /// Bit `slot` set = the class is hidden (slots: [`Class::slot`]).
    pub fn set_hidden_mask(&mut self, mask: u32) {
        self.points.hidden_mask = mask;
    }

    /// Colour by segment (0), by height (1), or by the file's own colours (2, once given with
    /// [`Viewer::set_file_colours`]).
    pub fn set_colour_mode(&mut self, mode: i32) {
        self.points.colour_mode = mode.clamp(0, 2);
    }

    /// The file's own colours (intensity as grey, or RGB): 3 bytes per point, input order.
    pub fn set_file_colours(&mut self, rgb: Vec<u8>) -> Result<(), JsError> {
        if rgb.len() != 3 * self.point_count() {
            return Err(JsError::new("the colours do not match the cloud's points"));
        }
        self.points.upload_file_colours(&rgb);
        Ok(())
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

    /// One of "reset", "top", "side", "end".
    pub fn view(&mut self, name: &str) -> Result<(), JsError> {
        self.camera.view(name).map_err(|e| JsError::new(&e))
    }

    /// Draws a frame; `moving` draws an even sample of at most [`MOVING_POINT_BUDGET`] points.
    pub fn render(&mut self, moving: bool) {
        let target = RenderTarget::screen(&self.context, self.width, self.height);
        target.clear(ClearState::color_and_depth(0.06, 0.07, 0.09, 1.0, 1.0));
        let camera = self.camera.camera();
        let (z_lo, z_hi) = self.camera.height_range();
        let budget = if moving {
            Some(MOVING_POINT_BUDGET)
        } else {
            None
        };
        self.points.draw(camera, z_lo, z_hi, budget);
        self.lines.draw(camera);
    }

    /// Screen positions (CSS pixels from the canvas's top left) of anchors given as x, y, z local:
    /// x, y, and 1 if in front of the camera and inside the view (else 0), per anchor.
    pub fn project(&self, anchors: Vec<f32>, css_scale: f32) -> Vec<f32> {
        anchors
            .chunks_exact(3)
            .flat_map(|a| {
                let (x, y, visible) = self.camera.project(glam::Vec3::new(a[0], a[1], a[2]));
                [
                    x / css_scale,
                    y / css_scale,
                    if visible { 1.0 } else { 0.0 },
                ]
            })
            .collect()
    }

    /// The cloud shown and its points as vectors (for the writers).
    fn cloud(&self) -> Result<(&CloudData, Vec<glam::Vec3>), JsError> {
        let d = self
            .data
            .as_ref()
            .ok_or_else(|| JsError::new("no segmented cloud: segment a scan first"))?;
        Ok((
            d,
            d.positions
                .chunks_exact(3)
                .map(glam::Vec3::from_slice)
                .collect(),
        ))
    }

    /// The contract's labels PLY of the cloud shown (input order and coordinates).
    pub fn labels_ply(&self) -> Result<Vec<u8>, JsError> {
        let (d, points) = self.cloud()?;
        let mut out = Vec::with_capacity(points.len() * 15 + 256);
        tankseg_formats::ply::write_labels(&mut out, d.offset, &points, &d.labels, &d.instances)
            .map_err(|e| JsError::new(&e.to_string()))?;
        Ok(out)
    }

    /// The labels as LAZ (classification 64 + label, instance in the point source ID, segment
    /// colours in RGB): opens coloured in CloudCompare and Potree.
    pub fn labels_laz(&self) -> Result<Vec<u8>, JsError> {
        let (d, points) = self.cloud()?;
        let out = std::io::Cursor::new(Vec::with_capacity(points.len() * 4));
        tankseg_formats::las::write_labels(out, true, d.offset, &points, &d.labels, &d.instances)
            .map(|c| c.into_inner())
            .map_err(|e| JsError::new(&e.to_string()))
    }

    /// A results bundle (docs/bundle-format.md) of the cloud shown, decimated to `budget` points;
    /// `meta_json` is the bundle's metadata (report, info, drawing values, view) as the page has it.
    pub fn write_bundle(&self, meta_json: &str, budget: usize) -> Result<Vec<u8>, JsError> {
        use tankseg_formats::bundle;
        let (d, points) = self.cloud()?;
        let meta: bundle::Meta = serde_json::from_str(meta_json)
            .map_err(|e| JsError::new(&format!("bad bundle metadata: {e}")))?;
        let keep = bundle::decimate(points.len(), budget.max(1));
        let mut out = Vec::new();
        bundle::write(
            &mut out,
            meta,
            d.offset,
            &points,
            &d.labels,
            &d.instances,
            &keep,
        )
        .map_err(|e| JsError::new(&e.to_string()))?;
        Ok(out)
    }

    /// Opens a results bundle: shows its cloud and gives back its metadata (JSON) and, in
    /// `offset`, the input coordinates of the cloud's local origin.
    pub fn open_bundle(&mut self, bytes: &[u8]) -> Result<js_sys::Array, JsError> {
        let b = tankseg_formats::bundle::read(bytes).map_err(|e| JsError::new(&e.to_string()))?;
        let positions: Vec<f32> = b.points.iter().flat_map(|p| p.to_array()).collect();
        let meta = serde_json::to_string(&b.meta).expect("metadata serialises");
        let offset = b.offset.to_array().to_vec();
        self.set_cloud(positions, b.labels, b.instances, offset.clone())?;
        let offset_js: js_sys::Array = offset.iter().map(|&v| JsValue::from_f64(v)).collect();
        Ok(js_sys::Array::of2(&meta.into(), &offset_js))
    }

    /// Camera position, target and up (local coordinates), 9 numbers.
    pub fn camera_state(&self) -> Vec<f32> {
        self.camera
            .state()
            .iter()
            .flat_map(|v| v.to_array())
            .collect()
    }

    pub fn set_camera_state(&mut self, s: Vec<f32>) {
        if s.len() == 9 && s.iter().all(|v| v.is_finite()) {
            let v = |k: usize| glam::Vec3::new(s[k], s[k + 1], s[k + 2]);
            self.camera.set_state([v(0), v(3), v(6)]);
        }
    }

    /// The labels of the cloud shown (input order).
    pub fn labels(&self) -> Vec<u8> {
        self.data
            .as_ref()
            .map_or_else(Vec::new, |d| d.labels.clone())
    }

    pub fn point_count(&self) -> usize {
        self.data.as_ref().map_or(0, |d| d.labels.len())
    }
}

//! The [`Viewer`] the page drives: the result on screen (a [`Scene`]) and the renderer drawing it.

use crate::files;
use tankseg_formats::{bundle, LabelsFormat};
use tankseg_viewer::scene::Scene;
use tankseg_viewer::{ColourMode, Renderer, View};
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::HtmlCanvasElement;

fn js_error(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

#[wasm_bindgen]
pub struct Viewer {
    /// None: no WebGL2 here (an office PC, a remote desktop): the results and their tables
    /// without the 3D view.
    renderer: Option<Renderer>,
    scene: Option<Scene>,
}

#[wasm_bindgen]
impl Viewer {
    /// A viewer drawing on `canvas` (WebGL2), sized to its drawing buffer.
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
        let software = is_software(&gl);
        let mut renderer = Renderer::new(gl, canvas.width(), canvas.height()).map_err(js_error)?;
        let budget = if software {
            tankseg_viewer::SOFTWARE_POINT_BUDGET
        } else {
            tankseg_viewer::DEFAULT_POINT_BUDGET
        };
        renderer.set_point_budget(budget, None);
        Ok(Viewer {
            renderer: Some(renderer),
            scene: None,
        })
    }

    /// A viewer without the 3D view, where WebGL2 cannot start: the result, its report and its
    /// files as with a view; what draws does nothing.
    #[wasm_bindgen(js_name = withoutView)]
    pub fn without_view() -> Viewer {
        Viewer {
            renderer: None,
            scene: None,
        }
    }

    /// Whether the 3D view draws (false: [`Viewer::without_view`]).
    pub fn has_view(&self) -> bool {
        self.renderer.is_some()
    }

    /// Shows a segmentation: `positions` x, y, z per point relative to `offset` (input
    /// coordinates of the local origin), labels and instances (contract codes), the deviation
    /// from the plates (m, NaN off plates; may be absent), report.json. The view is reset to it.
    pub fn set_result(
        &mut self,
        positions: Vec<f32>,
        labels: Vec<u8>,
        instances: Vec<u16>,
        deviation: Option<Vec<f32>>,
        offset: Vec<f64>,
        report_json: &str,
    ) -> Result<(), JsError> {
        let scene = crate::scene_of_result(
            positions,
            labels,
            instances,
            deviation,
            &offset,
            report_json,
        )
        .map_err(js_error)?;
        self.show(scene);
        Ok(())
    }

    /// Shows a bundle [`read_bundle`] opened (the object is used up).
    pub fn show_bundle(&mut self, bundle: OpenedBundle) {
        self.show(bundle.scene);
    }

    fn show(&mut self, scene: Scene) {
        if let Some(r) = &mut self.renderer {
            r.show(&scene);
        }
        self.scene = Some(scene);
    }

    /// The spacing dimensions' labels, JSON: `[{kind: "webframe" | "stringer" | "stiffener",
    /// index, text}]` (a stiffener spacing's index: its first stiffener's in `stiffeners`),
    /// in the order of [`Viewer::label_positions`].
    pub fn dimension_labels(&self) -> String {
        let labels: Vec<serde_json::Value> = self
            .scene()
            .map(|s| s.dimension_labels())
            .unwrap_or_default()
            .iter()
            .map(|l| serde_json::json!({"kind": l.kind.key(), "index": l.index, "text": l.text}))
            .collect();
        serde_json::Value::Array(labels).to_string()
    }

    /// Where each dimension label shows: x, y (CSS pixels from the canvas's top left) and its
    /// opacity (0: behind the camera, outside the view, or its dimension seen end-on).
    pub fn label_positions(&self, css_scale: f32) -> Vec<f32> {
        let (Some(scene), Some(r)) = (self.scene(), &self.renderer) else {
            return Vec::new();
        };
        scene.label_positions(|p| r.project(p, css_scale), &r.showing())
    }

    /// Whether the result has plate outlines to draw.
    pub fn has_outlines(&self) -> bool {
        self.scene().is_some_and(|s| !s.outlines().is_empty())
    }

    pub fn set_outlines(&mut self, on: bool) {
        if let Some(r) = &mut self.renderer {
            r.outlines = on;
        }
    }

    /// Whether the result has stiffener spacings to draw (reports written before stiffeners had
    /// a place have none).
    pub fn has_stiffener_spacings(&self) -> bool {
        self.scene().is_some_and(|s| {
            s.dimension_labels()
                .iter()
                .any(|l| l.kind == tankseg_viewer::scene::DimensionKind::Stiffener)
        })
    }

    /// Draw each plate's stiffener spacings (their labels show within some 15 m of the eye).
    pub fn set_stiffener_spacings(&mut self, on: bool) {
        if let Some(r) = &mut self.renderer {
            r.stiffener_spacings = on;
        }
    }

    /// Bit `slot` set = the class is hidden (slots as in the class table).
    pub fn set_hidden_mask(&mut self, mask: u32) {
        if let Some(r) = &mut self.renderer {
            r.set_hidden_mask(mask);
        }
    }

    pub fn set_colour_mode(&mut self, mode: ColourMode) {
        if let Some(r) = &mut self.renderer {
            r.set_colour_mode(mode);
        }
    }

    /// The Height colours' scale, JSON: `{"lo_m", "hi_m", "above_bottom"}` — the heights shown
    /// full blue and full red, above the bottom's plane where it was found (else the cloud's
    /// own z).
    pub fn height_scale(&self) -> String {
        let Some((lo, hi)) = self.renderer.as_ref().map(Renderer::height_range) else {
            return "null".into();
        };
        let bottom = self.scene().and_then(|s| {
            let plane = s.hull_planes()[tankseg_core::HullSurface::Bottom.index()]?;
            let o = s.frame().origin;
            Some(move |z: f32| plane.signed_distance(glam::Vec3::new(o.x, o.y, z)))
        });
        let (lo, hi, above) = match bottom {
            Some(up) => (up(lo), up(hi), true),
            None => (lo, hi, false),
        };
        serde_json::json!({"lo_m": lo, "hi_m": hi, "above_bottom": above}).to_string()
    }

    /// Whether the result shown has a deviation map (the Deviation colours).
    pub fn has_deviation(&self) -> bool {
        self.scene().is_some_and(|s| s.deviation().is_some())
    }

    /// The deviation shown full blue or red, mm.
    pub fn set_deviation_scale_mm(&mut self, mm: f32) {
        if let Some(r) = &mut self.renderer {
            r.set_deviation_scale(mm / 1000.0);
        }
    }

    /// Shows the member report.json names `id` alone (`""`: every point again); false, and
    /// nothing changed, where no member of that id has points in the result shown.
    pub fn isolate(&mut self, id: &str) -> bool {
        let Some(scene) = self.scene.as_mut() else {
            return false;
        };
        let done = scene.isolate(Some(id).filter(|id| !id.is_empty()));
        if let (true, Some(r)) = (done, &mut self.renderer) {
            r.relabel(scene);
        }
        done
    }

    /// Shows the member report.json names `id` alone and the camera where it sees all of it;
    /// false, and nothing changed, where it has no points in the result shown.
    pub fn show_member(&mut self, id: &str) -> bool {
        let Some(scene) = self.scene.as_mut() else {
            return false;
        };
        let Some(camera) = scene.frame_member(id) else {
            return false;
        };
        scene.isolate(Some(id));
        if let Some(r) = &mut self.renderer {
            r.relabel(scene);
            r.set_camera_state(camera);
        }
        true
    }

    /// The id of the member shown alone, if one is.
    pub fn isolated(&self) -> Option<String> {
        self.scene()?.isolated().map(str::to_string)
    }

    /// Flies to a finding on `surface` (a hull key, `webframe` or `stringer_deck`; `instance`
    /// 1-based for those, else 0) at `x, y, z` (input coordinates), about `radius_m` across, and
    /// marks it; false where the result has no such plate.
    pub fn focus(
        &mut self,
        surface: &str,
        instance: u16,
        x: f64,
        y: f64,
        z: f64,
        radius_m: f32,
    ) -> bool {
        let Some(scene) = self.scene.as_mut() else {
            return false;
        };
        match scene.focus(surface, instance, glam::DVec3::new(x, y, z), radius_m) {
            Some(camera) => {
                if let Some(r) = &mut self.renderer {
                    r.set_camera_state(camera);
                }
                true
            }
            None => false,
        }
    }

    /// Removes the finding's mark.
    pub fn clear_marker(&mut self) {
        if let Some(s) = self.scene.as_mut() {
            s.set_marker(None);
        }
    }

    /// The scan's own colours (intensity as grey, or RGB): 3 bytes per point, input order.
    pub fn set_file_colours(&mut self, rgb: Vec<u8>) -> Result<(), JsError> {
        match &mut self.renderer {
            Some(r) => r.set_file_colours(rgb).map_err(js_error),
            None => Ok(()),
        }
    }

    pub fn set_cutaway(&mut self, on: bool) {
        if let Some(r) = &mut self.renderer {
            r.set_cutaway(on);
        }
    }

    /// Point size in CSS pixels; `pixel_ratio` is the device's.
    pub fn set_point_size(&mut self, size: f32, pixel_ratio: f32) {
        if let Some(r) = &mut self.renderer {
            r.set_point_size(size, pixel_ratio);
        }
    }

    pub fn resize(&mut self, width: u32, height: u32) {
        if let Some(r) = &mut self.renderer {
            r.resize(width, height);
        }
    }

    pub fn orbit(&mut self, dx_px: f32, dy_px: f32) {
        if let Some(r) = &mut self.renderer {
            r.orbit(dx_px, dy_px);
        }
    }

    pub fn pan(&mut self, dx_px: f32, dy_px: f32) {
        if let Some(r) = &mut self.renderer {
            r.pan(dx_px, dy_px);
        }
    }

    /// Zoom by wheel steps (positive: closer).
    pub fn zoom(&mut self, steps: f32) {
        if let Some(r) = &mut self.renderer {
            r.zoom(steps);
        }
    }

    pub fn view(&mut self, view: View) {
        if let Some(r) = &mut self.renderer {
            r.view(view);
        }
    }

    /// Draws a frame; `moving` draws an even sample of the points.
    pub fn render(&mut self, moving: bool) {
        if let Some(r) = &mut self.renderer {
            r.render(self.scene.as_ref(), moving);
        }
    }

    /// Camera position, target and up, in input coordinates: 9 numbers (none without a view).
    pub fn camera_state(&self) -> Vec<f64> {
        let Some(local) = self.renderer.as_ref().map(Renderer::camera_state) else {
            return Vec::new();
        };
        let input = match self.scene() {
            Some(scene) => scene.camera_in_input(local),
            None => local.map(|v| v.as_dvec3()),
        };
        input.iter().flat_map(|v| v.to_array()).collect()
    }

    /// Sets the camera from [`Viewer::camera_state`]'s numbers (ignored unless nine finite ones,
    /// with a result shown).
    pub fn set_camera_state(&mut self, s: Vec<f64>) {
        let (Some(scene), Ok(s)) = (self.scene(), <[f64; 9]>::try_from(s)) else {
            return;
        };
        let v = |k: usize| glam::DVec3::new(s[k], s[k + 1], s[k + 2]);
        if let (Some(local), Some(r)) = (
            scene.camera_from_input([v(0), v(3), v(6)]),
            &mut self.renderer,
        ) {
            r.set_camera_state(local);
        }
    }

    /// The point drawn nearest the camera under `x, y` (CSS pixels from the canvas's top left;
    /// `css_scale` drawing-buffer pixels per CSS pixel), within `radius_css` pixels, in the
    /// ship's terms (JSON, see [`point_json`]); `null` where no point shown is there.
    pub fn pick(&self, x: f32, y: f32, css_scale: f32, radius_css: f32) -> String {
        let (Some(scene), Some(r)) = (self.scene(), &self.renderer) else {
            return "null".into();
        };
        let picked = scene.pick(|p| r.project(p, css_scale), &r.drawn(), [x, y], radius_css);
        let info = picked.and_then(|k| scene.point_info(k));
        info.map_or("null".into(), |i| point_json(&i).to_string())
    }

    /// Where a point given in input coordinates shows: x, y (CSS pixels from the canvas's top
    /// left) and 1 where it is in front of the camera and inside the view, else 0; empty without
    /// a view or a result.
    pub fn project(&self, x: f64, y: f64, z: f64, css_scale: f32) -> Vec<f32> {
        let (Some(scene), Some(r)) = (self.scene(), &self.renderer) else {
            return Vec::new();
        };
        let local = (glam::DVec3::new(x, y, z) - scene.offset()).as_vec3();
        let (sx, sy, visible) = r.project(local, css_scale);
        vec![sx, sy, f32::from(u8::from(visible))]
    }

    /// Two points of the result (indices [`Viewer::pick`] gave): their distance and its
    /// components along the tank, m to the millimetre (JSON `{distance_m, along_m, across_m,
    /// up_m, a, b}`, `a` and `b` as [`Viewer::pick`]'s).
    pub fn measure(&self, a: usize, b: usize) -> Result<String, JsError> {
        let scene = self.shown()?;
        let point = |k| {
            scene
                .point_info(k)
                .ok_or_else(|| JsError::new("no such point in the result shown"))
        };
        let (a, b) = (point(a)?, point(b)?);
        let (distance, [along, across, up]) = tankseg_viewer::pick::components(&a, &b);
        Ok(serde_json::json!({
            "distance_m": distance, "along_m": along, "across_m": across, "up_m": up,
            "a": point_json(&a), "b": point_json(&b),
        })
        .to_string())
    }

    /// The contract's labels PLY of the result shown (input order and coordinates).
    pub fn labels_ply(&self) -> Result<Vec<u8>, JsError> {
        files::labels_file(self.shown()?, LabelsFormat::Ply).map_err(js_error)
    }

    /// The labels as LAZ (classification 64 + label, instance in the point source ID, segment
    /// colours in RGB): opens coloured in CloudCompare and Potree.
    pub fn labels_laz(&self) -> Result<Vec<u8>, JsError> {
        files::labels_file(self.shown()?, LabelsFormat::Laz).map_err(js_error)
    }

    /// report.json of the result shown, as graded last (JSON): the page's one report; its tables
    /// are filled from it, and it is what report.json and bundles carry.
    pub fn report_json(&self) -> Result<String, JsError> {
        Ok(serde_json::to_string(self.shown()?.report()).expect("a report serialises"))
    }

    /// The members table of the result shown as CSV ([`tankseg_core::members::csv`]).
    pub fn members_csv(&self) -> Result<String, JsError> {
        Ok(tankseg_core::members::csv(self.shown()?.report()))
    }

    /// Grades the deformations of the result shown against `limits_json` (the config's
    /// `findings.limits`: a limit in metres per key), by the pipeline's own rule and in its order.
    pub fn regrade(&mut self, limits_json: &str) -> Result<(), JsError> {
        let limits: tankseg_core::config::DistortionLimits = serde_json::from_str(limits_json)
            .map_err(|e| JsError::new(&format!("the limits cannot be read: {e}")))?;
        let scene = self
            .scene
            .as_mut()
            .ok_or_else(|| JsError::new("no segmented cloud: segment a scan first"))?;
        scene.regrade(&limits);
        Ok(())
    }

    /// Names the result's webframes by the ship's frames and places its findings in them, from
    /// the drawing's "62, 0.97" (the aft-most webframe's frame, the frame spacing in metres);
    /// empty clears them. A numbering that is none is an error saying what is wanted.
    pub fn number_frames(&mut self, text: &str) -> Result<(), JsError> {
        let numbering: Option<tankseg_core::report::FrameNumbering> = match text.trim() {
            "" => None,
            t => Some(t.parse().map_err(|e: String| JsError::new(&e))?),
        };
        let scene = self
            .scene
            .as_mut()
            .ok_or_else(|| JsError::new("no segmented cloud: segment a scan first"))?;
        scene.number_frames(numbering.as_ref());
        Ok(())
    }

    /// A results bundle (docs/bundle-format.md) of the result shown, decimated to `budget`
    /// points, carrying its report; `meta_json` is the rest of its metadata (info, drawing values,
    /// view) as the page has it.
    pub fn write_bundle(&self, meta_json: &str, budget: usize) -> Result<Vec<u8>, JsError> {
        let meta: bundle::Meta = serde_json::from_str(meta_json)
            .map_err(|e| JsError::new(&format!("bad bundle metadata: {e}")))?;
        files::bundle_file(self.shown()?, meta, budget).map_err(js_error)
    }

    /// Compares the result shown with a previous survey of the tank, a bundle
    /// ([`tankseg_core::compare`]): JSON `{change, previous: {report, info, change}}` — the
    /// change (docs/change-format.md) and what a bundle of this result carries of the previous
    /// survey (`meta.previous`). The scene's points get their change since (the Change colours).
    pub fn compare_with(&mut self, bytes: &[u8], previous_name: &str) -> Result<String, JsError> {
        use tankseg_core::compare::{compare_aligned, point_changes, Survey};
        let b = bundle::read(bytes).map_err(js_error)?;
        let report: tankseg_core::Report =
            serde_json::from_value(b.meta.report.clone()).map_err(|e| {
                JsError::new(&format!("the previous survey's report cannot be read: {e}"))
            })?;
        let scene = self.shown()?;
        let points: Vec<glam::Vec3> = (scene.positions().chunks_exact(3))
            .map(glam::Vec3::from_slice)
            .collect();
        let current = Survey {
            report: scene.report(),
            offset: scene.offset(),
            points: &points,
            labels: scene.labels(),
            instances: scene.instances(),
            deviation: scene.deviation(),
        };
        let previous = Survey {
            report: &report,
            offset: b.offset,
            points: &b.points,
            labels: &b.labels,
            instances: &b.instances,
            deviation: b.deviation.as_deref(),
        };
        let i = &b.meta.info;
        let said: Vec<&str> = [i.vessel.as_str(), i.tank.as_str(), i.date.as_str()]
            .into_iter()
            .filter(|s| !s.trim().is_empty())
            .collect();
        let named = match said.is_empty() {
            true => previous_name.to_string(),
            false => format!("{} ({previous_name})", said.join(" ")),
        };
        let current_name = scene.report().input.name.clone();
        let (change, t) = compare_aligned(&previous, &current, (&named, &current_name))
            .map_err(|e| JsError::new(&e))?;
        let per_point = point_changes(&previous, &current, &t);
        drop(points);
        let change = serde_json::to_value(&change).expect("change serialises");
        let out = serde_json::json!({
            "change": change,
            "previous": {"report": b.meta.report, "info": b.meta.info, "change": change},
        });
        let scene = self.scene.as_mut().expect("shown above");
        scene.set_change(per_point).map_err(|e| JsError::new(&e))?;
        if let (Some(r), Some(s)) = (&mut self.renderer, &self.scene) {
            r.refill(s);
        }
        Ok(out.to_string())
    }

    /// Whether the result shown has been compared with a previous survey (the Change colours).
    pub fn has_change(&self) -> bool {
        self.scene().is_some_and(|s| s.change().is_some())
    }

    /// Points drawn while the camera moves: the page lowers it where a moving frame takes longer
    /// than it should (a software renderer), and raises it back where there is time.
    pub fn set_moving_budget(&mut self, points: u32) {
        if let Some(r) = &mut self.renderer {
            // Below some 50 000 points a moving tank is no longer recognisable.
            r.moving_budget = points.clamp(50_000, tankseg_viewer::MOVING_POINT_BUDGET);
        }
    }

    pub fn moving_budget(&self) -> u32 {
        self.renderer.as_ref().map_or(0, |r| r.moving_budget)
    }

    /// Which way the bow (tank +x) and port (+y: the frame is right-handed, z up) point on the
    /// screen, for the compass: dx, dy for each (CSS pixels for a tenth of the camera's distance,
    /// from its target; y down). Empty without a view or a result.
    pub fn tank_axes(&self, css_scale: f32) -> Vec<f32> {
        let (Some(scene), Some(r)) = (self.scene(), &self.renderer) else {
            return Vec::new();
        };
        let [eye, target, _] = r.camera_state();
        let step = (eye - target).length() * 0.1;
        let (x0, y0, _) = r.project(target, css_scale);
        let f = scene.frame();
        [f.x_axis, f.y_axis]
            .iter()
            .flat_map(|&axis| {
                let (x, y, _) = r.project(target + axis * step, css_scale);
                [x - x0, y - y0]
            })
            .collect()
    }

    /// Points the GPU holds at most (chosen from the device: fewer with a software renderer).
    pub fn point_budget(&self) -> u32 {
        self.renderer.as_ref().map_or(0, Renderer::point_budget)
    }

    /// The result shown (if any) is uploaded again under the new budget; the camera stays.
    pub fn set_point_budget(&mut self, points: u32) {
        if let Some(r) = &mut self.renderer {
            r.set_point_budget(points, self.scene.as_ref());
        }
    }

    /// The points on the GPU now: all of the result's, or, for a cloud over the budget, the level
    /// of detail's selection for the camera's last rest.
    pub fn drawn_points(&self) -> usize {
        self.renderer.as_ref().map_or(0, Renderer::drawn_points)
    }

    /// Whether the result is over the point budget and drawn through its level of detail.
    pub fn level_of_detail(&self) -> bool {
        self.renderer
            .as_ref()
            .is_some_and(Renderer::has_level_of_detail)
    }

    /// How many points of the result shown carry each label, by contract code (256 entries):
    /// the legend's counts, without a pass over every label in JS (1.3 s at 100 M points).
    pub fn label_counts(&self) -> Vec<u32> {
        let mut counts = vec![0u32; 256];
        for &l in self.scene().map_or(&[][..], |s| s.labels()) {
            counts[l as usize] += 1;
        }
        counts
    }

    pub fn point_count(&self) -> usize {
        self.scene().map_or(0, |s| s.labels().len())
    }
}

impl Viewer {
    fn scene(&self) -> Option<&Scene> {
        self.scene.as_ref()
    }

    fn shown(&self) -> Result<&Scene, JsError> {
        self.scene()
            .ok_or_else(|| JsError::new("no segmented cloud: segment a scan first"))
    }
}

/// A results bundle read and checked whole, its scene built, not shown yet: the page may still ask
/// the user, and a refused bundle has changed nothing.
#[wasm_bindgen]
pub struct OpenedBundle {
    scene: Scene,
    meta: String,
}

#[wasm_bindgen]
impl OpenedBundle {
    /// The metadata, JSON, its report as the scene reads it (see [`files::open_bundle`]).
    pub fn meta_json(&self) -> String {
        self.meta.clone()
    }

    /// The input coordinates of the cloud's local origin.
    pub fn offset(&self) -> Vec<f64> {
        self.scene.offset().to_array().to_vec()
    }
}

/// Opens a results bundle; every failure is a message, and nothing is shown (see
/// [`Viewer::show_bundle`]).
#[wasm_bindgen]
pub fn read_bundle(bytes: &[u8]) -> Result<OpenedBundle, JsError> {
    let (scene, meta) = files::open_bundle(bytes).map_err(|e| JsError::new(&e))?;
    let meta = serde_json::to_string(&meta).expect("metadata serialises");
    Ok(OpenedBundle { scene, meta })
}

/// A point picked, JSON: `{index, input: [x, y, z], tank: [x, y, z], x_from_aft_m,
/// y_from_inner_m, z_from_bottom_m, frame_number, member, member_name, deviation_m}` (null where
/// not known; metres, the datum's to the millimetre).
fn point_json(p: &tankseg_viewer::pick::PointInfo) -> serde_json::Value {
    let (member, name) = p.member.clone().unzip();
    serde_json::json!({
        "index": p.index,
        "input": p.input.to_array(),
        "tank": p.tank.to_array().map(tankseg_core::datum::round_mm),
        "x_from_aft_m": p.from_datum.x_from_aft_m,
        "y_from_inner_m": p.from_datum.y_from_inner_m,
        "z_from_bottom_m": p.from_datum.z_from_bottom_m,
        "frame_number": p.from_datum.frame_number,
        "member": member,
        "member_name": name,
        "deviation_m": p.deviation_m.map(tankseg_core::datum::round_mm),
    })
}

/// Whether WebGL runs on the CPU (SwiftShader, llvmpipe), by the renderer's name.
fn is_software(gl: &web_sys::WebGl2RenderingContext) -> bool {
    /// `WEBGL_debug_renderer_info`'s UNMASKED_RENDERER_WEBGL.
    const UNMASKED_RENDERER: u32 = 0x9246;
    let unmasked = gl
        .get_extension("WEBGL_debug_renderer_info")
        .ok()
        .flatten()
        .and_then(|_| gl.get_parameter(UNMASKED_RENDERER).ok());
    let name = unmasked
        .or_else(|| {
            gl.get_parameter(web_sys::WebGl2RenderingContext::RENDERER)
                .ok()
        })
        .and_then(|v| v.as_string())
        .unwrap_or_default()
        .to_lowercase();
    ["swiftshader", "llvmpipe", "software", "softpipe"]
        .iter()
        .any(|s| name.contains(s))
}

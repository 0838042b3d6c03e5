//! The orbiting camera: around a target, +z always up (a tank is gravity-aligned), with views
//! along the tank frame's axes.

use glam::Vec3;
use three_d::{degrees, Camera, Viewport};

/// The vertical field of view.
pub const FIELD_OF_VIEW_DEG: f32 = 45.0;

fn cg(v: Vec3) -> three_d::Vec3 {
    three_d::vec3(v.x, v.y, v.z)
}

fn gl(v: three_d::Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// Views along the tank frame's axes.
#[cfg_attr(target_arch = "wasm32", wasm_bindgen::prelude::wasm_bindgen)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Oblique, from aft and the outer side, above.
    Reset = 0,
    /// Straight down, the bow up the screen.
    Top = 1,
    /// From the outer side.
    Side = 2,
    /// From aft, along the tank.
    End = 3,
}

pub struct OrbitCamera {
    camera: Camera,
    lo: Vec3,
    hi: Vec3,
    /// Tank frame origin, horizontal axes and up (local coordinates).
    frame: (Vec3, Vec3, Vec3, Vec3),
    /// The corners of the box the views frame (local): the tank's own, along its axes, once
    /// given; until then the cloud's box.
    framed: [Vec3; 8],
    /// The view the camera is at, until the user moves it: a resized canvas is framed again.
    fitted: Option<View>,
}

/// The corners of a box, `lo`–`hi` along the axes `x`, `y`, `z` from `origin`.
fn corners(origin: Vec3, [x, y, z]: [Vec3; 3], lo: Vec3, hi: Vec3) -> [Vec3; 8] {
    std::array::from_fn(|k| {
        let pick = |bit: usize, axis: usize| if k & bit == 0 { lo[axis] } else { hi[axis] };
        origin + x * pick(1, 0) + y * pick(2, 1) + z * pick(4, 2)
    })
}

/// How much wider than the box's tight fit a view is framed.
const FRAME_MARGIN: f32 = 1.06;

impl OrbitCamera {
    pub fn new(viewport: Viewport) -> OrbitCamera {
        let camera = Camera::new_perspective(
            viewport,
            three_d::vec3(30.0, -30.0, 20.0),
            three_d::vec3(0.0, 0.0, 0.0),
            three_d::vec3(0.0, 0.0, 1.0),
            degrees(FIELD_OF_VIEW_DEG),
            0.1,
            1000.0,
        );
        OrbitCamera {
            camera,
            lo: Vec3::splat(-10.0),
            hi: Vec3::splat(10.0),
            frame: (Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z),
            framed: corners(
                Vec3::ZERO,
                [Vec3::X, Vec3::Y, Vec3::Z],
                Vec3::splat(-10.0),
                Vec3::splat(10.0),
            ),
            fitted: None,
        }
    }

    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// A canvas resized: a view the user has not moved from is framed again for its shape.
    pub fn set_viewport(&mut self, viewport: Viewport) {
        self.camera.set_viewport(viewport);
        if let Some(view) = self.fitted {
            self.view(view);
        }
    }

    fn centre(&self) -> Vec3 {
        (self.lo + self.hi) * 0.5
    }

    fn radius(&self) -> f32 {
        ((self.hi - self.lo).length() * 0.5).max(1.0)
    }

    /// Frames the box `lo`–`hi` from an oblique view.
    pub fn fit(&mut self, lo: Vec3, hi: Vec3) {
        self.lo = lo;
        self.hi = hi;
        let c = self.centre();
        self.frame = (c, Vec3::X, Vec3::Y, Vec3::Z);
        self.framed = corners(Vec3::ZERO, [Vec3::X, Vec3::Y, Vec3::Z], lo, hi);
        self.look_from(Vec3::new(0.55, -0.65, 0.5).normalize());
        self.fitted = Some(View::Reset);
    }

    /// The tank frame (local origin and horizontal axes), and the tank's extent along its axes
    /// (`lo`–`hi`, tank coordinates) that the views frame.
    pub fn set_tank_frame(&mut self, origin: Vec3, x_axis: Vec3, y_axis: Vec3, lo: Vec3, hi: Vec3) {
        let (x, y) = (x_axis.normalize_or(Vec3::X), y_axis.normalize_or(Vec3::Y));
        let z = x.cross(y).normalize_or(Vec3::Z);
        self.frame = (origin, x, y, z);
        if lo.cmple(hi).all() && lo.is_finite() && hi.is_finite() {
            self.framed = corners(origin, [x, y, z], lo, hi);
        }
    }

    /// Places the camera on `direction` from the framed box's middle, as near as it can be with
    /// every corner of the box in view at the canvas's shape, up the screen the tank's up (its
    /// bow, looking straight down).
    fn look_from(&mut self, direction: Vec3) {
        let c = self.framed.iter().copied().sum::<Vec3>() / 8.0;
        let up = if direction.dot(self.frame.3).abs() > 0.99 {
            self.frame.1
        } else {
            self.frame.3
        };
        let screen_up = (up - direction * up.dot(direction)).normalize_or(Vec3::Z);
        let right = screen_up.cross(direction);
        let vp = self.camera.viewport();
        let tan_v = (FIELD_OF_VIEW_DEG / 2.0).to_radians().tan();
        let tan_h = tan_v * vp.width.max(1) as f32 / vp.height.max(1) as f32;
        // A corner at v from the target is in view from distance D along `direction` where
        // |v·right| ≤ (D − v·direction) tan_h, and so for up.
        let fit = |c: Vec3| {
            (self.framed.iter())
                .map(|&p| {
                    let v = p - c;
                    let toward = v.dot(direction);
                    (toward + v.dot(right).abs() / tan_h)
                        .max(toward + v.dot(screen_up).abs() / tan_v)
                })
                .fold(1.0f32, f32::max)
        };
        // In perspective the nearest corners show largest: the box's middle is not its picture's.
        // The target moves until the picture is centred, which lets the camera come closer.
        let mut c = c;
        for _ in 0..6 {
            let d = fit(c);
            let (mut lo, mut hi) = (glam::Vec2::splat(f32::MAX), glam::Vec2::splat(f32::MIN));
            for &p in &self.framed {
                let v = p - c;
                let depth = (d - v.dot(direction)).max(1e-3);
                let s = glam::Vec2::new(
                    v.dot(right) / (depth * tan_h),
                    v.dot(screen_up) / (depth * tan_v),
                );
                lo = lo.min(s);
                hi = hi.max(s);
            }
            let mid = (lo + hi) * 0.5;
            c += (right * mid.x * tan_h + screen_up * mid.y * tan_v) * d;
        }
        let distance = fit(c) * FRAME_MARGIN;
        self.camera
            .set_view(cg(c + direction * distance), cg(c), cg(up));
        self.update_clip();
    }

    pub fn view(&mut self, view: View) {
        let (_, x, y, z) = self.frame;
        match view {
            View::Reset => self.look_from((x * -0.55 - y * 0.65 + z * 0.5).normalize()),
            View::Top => self.look_from(z),
            View::Side => self.look_from(-y),
            View::End => self.look_from(-x),
        }
        self.fitted = Some(view);
    }

    /// Orbits by a drag of `dx`, `dy` pixels (a full-height drag is half a turn).
    pub fn orbit(&mut self, dx: f32, dy: f32, height_px: u32) {
        self.fitted = None;
        let k = std::f32::consts::PI / height_px.max(1) as f32;
        let z = self.frame.3;
        if gl(self.camera.up()).dot(z) < 0.99 {
            // Leaving the top view: orbit about the tank's up again.
            let (p, t) = (self.camera.position(), self.camera.target());
            self.camera.set_view(p, t, cg(z));
        }
        let target = self.camera.target();
        self.camera
            .rotate_around_with_fixed_up(target, -dx * k, dy * k);
        self.update_clip();
    }

    /// Moves the target with a drag, so the point under the cursor follows it.
    pub fn pan(&mut self, dx: f32, dy: f32, height_px: u32) {
        self.fitted = None;
        let distance = gl(self.camera.position() - self.camera.target()).length();
        let metres_per_px = 2.0 * distance * 22.5f32.to_radians().tan() / height_px.max(1) as f32;
        let right = gl(self.camera.right_direction()).normalize();
        let up = gl(self.camera.up_orthogonal()).normalize();
        let shift = (-right * dx + up * dy) * metres_per_px;
        self.camera.translate(cg(shift));
    }

    /// Wheel zoom toward the target: each step 10 % closer (negative: farther).
    pub fn zoom(&mut self, steps: f32) {
        self.fitted = None;
        let (p, t) = (gl(self.camera.position()), gl(self.camera.target()));
        let d = (p - t).length();
        let new_d = (d * 0.9f32.powf(steps)).clamp(0.2, self.radius() * 20.0);
        let dir = (p - t) / d.max(1e-6);
        let up = self.camera.up();
        self.camera.set_view(cg(t + dir * new_d), cg(t), up);
        self.update_clip();
    }

    /// Near and far planes that keep the whole cloud in depth range from where the camera is.
    fn update_clip(&mut self) {
        let d = (gl(self.camera.position()) - self.centre()).length();
        let r = self.radius();
        self.camera.set_perspective_projection(
            degrees(FIELD_OF_VIEW_DEG),
            (d - 2.0 * r).max(0.05),
            d + 4.0 * r,
        );
    }

    /// Position, target and up.
    pub fn state(&self) -> [Vec3; 3] {
        [
            gl(self.camera.position()),
            gl(self.camera.target()),
            gl(self.camera.up()),
        ]
    }

    pub fn set_state(&mut self, [position, target, up]: [Vec3; 3]) {
        if (position - target).length() > 1e-3 {
            self.fitted = None;
            self.camera
                .set_view(cg(position), cg(target), cg(up.normalize_or(Vec3::Z)));
            self.update_clip();
        }
    }

    /// Heights of the cloud's lowest and highest points, for colouring by height.
    pub fn height_range(&self) -> (f32, f32) {
        (self.lo.z, self.hi.z)
    }

    /// Pixel position (origin top left, drawing-buffer pixels) and whether it is in view.
    pub fn project(&self, p: Vec3) -> (f32, f32, bool) {
        let clip = self.camera.projection() * self.camera.view() * cg(p).extend(1.0);
        if clip.w <= 0.0 {
            return (0.0, 0.0, false);
        }
        let ndc = Vec3::new(clip.x / clip.w, clip.y / clip.w, clip.z / clip.w);
        let vp = self.camera.viewport();
        let x = (ndc.x * 0.5 + 0.5) * vp.width as f32;
        let y = (0.5 - ndc.y * 0.5) * vp.height as f32;
        let visible = ndc.x.abs() <= 1.0 && ndc.y.abs() <= 1.0;
        (x, y, visible)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> OrbitCamera {
        let mut c = OrbitCamera::new(Viewport::new_at_origo(800, 600));
        c.fit(Vec3::new(-10.0, -5.0, 0.0), Vec3::new(10.0, 5.0, 8.0));
        c
    }

    /// Fitted to a box, every corner of it is in view and its picture mid-screen.
    #[test]
    fn a_fitted_box_is_all_in_view() {
        let c = camera();
        let (mut lo, mut hi) = (glam::Vec2::splat(f32::MAX), glam::Vec2::splat(f32::MIN));
        for k in 0..8 {
            let corner = Vec3::new(
                if k & 1 == 0 { -10.0 } else { 10.0 },
                if k & 2 == 0 { -5.0 } else { 5.0 },
                if k & 4 == 0 { 0.0 } else { 8.0 },
            );
            let (x, y, visible) = c.project(corner);
            assert!(visible, "corner {corner} out of view");
            lo = lo.min(glam::Vec2::new(x, y));
            hi = hi.max(glam::Vec2::new(x, y));
        }
        let mid = (lo + hi) * 0.5;
        // Centred for the tight fit; the margin, from farther back, shifts it a little.
        assert!(
            (mid - glam::Vec2::new(400.0, 300.0)).length() < 8.0,
            "{mid}"
        );
        // Behind the camera: not in view.
        let [eye, target, _] = c.state();
        assert!(!c.project(eye + (eye - target)).2);
    }

    /// From the top the bow is up the screen; from the side and the end the tank's up is.
    #[test]
    fn views_look_along_the_tank_frame() {
        let mut c = camera();
        c.view(View::Top);
        let (_, y_fore, _) = c.project(Vec3::new(5.0, 0.0, 4.0));
        let (_, y_aft, _) = c.project(Vec3::new(-5.0, 0.0, 4.0));
        assert!(
            y_fore < y_aft,
            "the bow is up the screen: {y_fore} vs {y_aft}"
        );
        for view in [View::Side, View::End, View::Reset] {
            c.view(view);
            let (_, y_high, _) = c.project(Vec3::new(0.0, 0.0, 8.0));
            let (_, y_low, _) = c.project(Vec3::new(0.0, 0.0, 0.0));
            assert!(y_high < y_low, "{view:?}: up is up");
        }
        c.view(View::Side);
        let [eye, target, _] = c.state();
        assert!((eye - target).normalize().dot(-Vec3::Y) > 0.999);
    }

    /// Where a box's corners show, as shares of the canvas's width and height from its middle
    /// (1: at the edge): the widest.
    fn reach(c: &OrbitCamera, corners: &[Vec3; 8]) -> (f32, f32) {
        let vp = c.camera().viewport();
        let (w, h) = (vp.width as f32, vp.height as f32);
        corners.iter().fold((0.0f32, 0.0f32), |(rx, ry), &p| {
            let (x, y, visible) = c.project(p);
            assert!(visible, "{p} out of view");
            (
                rx.max((x / w - 0.5).abs() * 2.0),
                ry.max((y / h - 0.5).abs() * 2.0),
            )
        })
    }

    /// Each view frames the tank's own box, turned in the cloud's axes, tightly: every corner in
    /// view, the box reaching the canvas's edge in one direction (within the margin), on a wide
    /// canvas and on a narrow one; a canvas resized is framed again, unless the user moved away.
    #[test]
    fn views_fill_the_canvas_and_follow_its_shape() {
        let (s, co) = 20f32.to_radians().sin_cos();
        let (x, y) = (Vec3::new(co, s, 0.0), Vec3::new(-s, co, 0.0));
        let origin = Vec3::new(3.0, -2.0, 11.0);
        let (lo, hi) = (Vec3::new(-12.5, -9.0, -11.0), Vec3::new(12.5, 9.0, 11.0));
        let box_ = corners(origin, [x, y, Vec3::Z], lo, hi);
        for (w, h) in [(1280, 720), (400, 720)] {
            let mut c = OrbitCamera::new(Viewport::new_at_origo(w, h));
            c.fit(Vec3::splat(-30.0), Vec3::splat(30.0));
            c.set_tank_frame(origin, x, y, lo, hi);
            for view in [View::Reset, View::Top, View::Side, View::End] {
                c.view(view);
                let (rx, ry) = reach(&c, &box_);
                let fill = rx.max(ry);
                assert!(
                    fill > 0.9 / FRAME_MARGIN && fill <= 1.0,
                    "{view:?} at {w}×{h}: {rx:.2} × {ry:.2}"
                );
            }
        }
        let mut c = OrbitCamera::new(Viewport::new_at_origo(1280, 720));
        c.fit(Vec3::splat(-30.0), Vec3::splat(30.0));
        c.set_tank_frame(origin, x, y, lo, hi);
        c.view(View::Side);
        c.set_viewport(Viewport::new_at_origo(500, 720));
        let (rx, _) = reach(&c, &box_);
        assert!(
            rx > 0.9 / FRAME_MARGIN && rx <= 1.0,
            "refitted when narrowed: {rx}"
        );
        c.orbit(30.0, 0.0, 720);
        let moved = c.state();
        c.set_viewport(Viewport::new_at_origo(1280, 720));
        assert_eq!(
            c.state(),
            moved,
            "a camera the user moved stays where it is"
        );
    }

    /// Orbiting keeps the distance and the tank's up; zooming moves a tenth closer a step, never
    /// nearer than 0.2 m; a state set is the state read, and a degenerate one is ignored.
    #[test]
    fn orbit_zoom_and_state() {
        let mut c = camera();
        let distance = |c: &OrbitCamera| {
            let [eye, target, _] = c.state();
            (eye - target).length()
        };
        let d0 = distance(&c);
        c.orbit(200.0, 50.0, 600);
        assert!((distance(&c) - d0).abs() < 1e-3 * d0);
        assert!(c.state()[2].dot(Vec3::Z) > 0.999);
        c.zoom(1.0);
        assert!((distance(&c) - 0.9 * d0).abs() < 1e-3 * d0);
        c.zoom(200.0);
        assert!((distance(&c) - 0.2).abs() < 1e-4);
        let s = [
            Vec3::new(3.0, -20.0, 6.0),
            Vec3::new(0.0, 0.0, 4.0),
            Vec3::Z,
        ];
        c.set_state(s);
        for (a, b) in c.state().iter().zip(&s) {
            assert!((*a - *b).length() < 1e-4, "{a} vs {b}");
        }
        c.set_state([Vec3::ONE, Vec3::ONE, Vec3::Z]);
        assert!(
            (c.state()[0] - s[0]).length() < 1e-4,
            "a camera at its target is ignored"
        );
    }
}

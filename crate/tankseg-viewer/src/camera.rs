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
}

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
        }
    }

    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    pub fn set_viewport(&mut self, viewport: Viewport) {
        self.camera.set_viewport(viewport);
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
        self.look_from(Vec3::new(0.55, -0.65, 0.5).normalize());
    }

    pub fn set_tank_frame(&mut self, origin: Vec3, x_axis: Vec3, y_axis: Vec3) {
        let (x, y) = (x_axis.normalize_or(Vec3::X), y_axis.normalize_or(Vec3::Y));
        self.frame = (origin, x, y, x.cross(y).normalize_or(Vec3::Z));
    }

    /// Places the camera on `direction` from the centre, far enough to see the whole cloud.
    fn look_from(&mut self, direction: Vec3) {
        let r = self.radius();
        let distance = r / (22.5f32.to_radians().tan()) * 1.05;
        let c = self.centre();
        // Looking straight down, the tank's x axis is up on the screen.
        let up = if direction.dot(self.frame.3).abs() > 0.99 {
            self.frame.1
        } else {
            self.frame.3
        };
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
    }

    /// Orbits by a drag of `dx`, `dy` pixels (a full-height drag is half a turn).
    pub fn orbit(&mut self, dx: f32, dy: f32, height_px: u32) {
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
        let distance = gl(self.camera.position() - self.camera.target()).length();
        let metres_per_px = 2.0 * distance * 22.5f32.to_radians().tan() / height_px.max(1) as f32;
        let right = gl(self.camera.right_direction()).normalize();
        let up = gl(self.camera.up_orthogonal()).normalize();
        let shift = (-right * dx + up * dy) * metres_per_px;
        self.camera.translate(cg(shift));
    }

    /// Wheel zoom toward the target: each step 10 % closer (negative: farther).
    pub fn zoom(&mut self, steps: f32) {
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

    /// Fitted to a box, every corner of it is in view and its centre mid-screen.
    #[test]
    fn a_fitted_box_is_all_in_view() {
        let c = camera();
        for k in 0..8 {
            let corner = Vec3::new(
                if k & 1 == 0 { -10.0 } else { 10.0 },
                if k & 2 == 0 { -5.0 } else { 5.0 },
                if k & 4 == 0 { 0.0 } else { 8.0 },
            );
            assert!(c.project(corner).2, "corner {corner} out of view");
        }
        let (x, y, visible) = c.project(Vec3::new(0.0, 0.0, 4.0));
        assert!(
            visible && (x - 400.0).abs() < 1.0 && (y - 300.0).abs() < 1.0,
            "{x}, {y}"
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

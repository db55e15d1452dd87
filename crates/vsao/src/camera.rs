//! The perspective camera and the image conventions every pass and the reference share.
//!
//! Conventions, fixed once here:
//! - view space is right-handed, the camera looks down −z, +x is image right, +y is image up;
//! - *view depth* is the distance along the camera's forward axis, `depth_vs = −z_vs`, positive in
//!   front of the camera;
//! - pixel `(x, y)` has its centre at `(x + 0.5, y + 0.5)`, row 0 at the top of the image;
//! - clip space is wgpu's: NDC depth in [0, 1].

use glam::{Mat4, Vec2, Vec3, Vec4};

use crate::bounds::Bounds;
use crate::error::{Error, Param, Result};

/// Vertical field of view of an automatically framed camera, in degrees.
pub const AUTO_FOV_Y_DEG: f32 = 40.0;
/// Direction, from the scene's centre, of an automatically framed camera: in front, a little to
/// the right and above, so floors and contacts are seen at an angle.
const AUTO_VIEW_DIR: Vec3 = Vec3::new(0.45, 0.5, 1.0);

/// A perspective pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view, degrees, in (0, 180).
    pub fov_y_deg: f32,
    /// Near and far clip distances along the forward axis, world units, 0 < near < far.
    pub near: f32,
    pub far: f32,
}

impl Camera {
    /// Frames `bounds` so the whole box is in view from the default direction, with near and far
    /// hugging the box.
    pub fn frame(bounds: &Bounds, aspect: f32) -> Camera {
        let center = bounds.center();
        let radius = (0.5 * bounds.extent().length()).max(1e-3);
        let half_fov = (0.5 * AUTO_FOV_Y_DEG).to_radians();
        // The narrower of the two fields of view must hold the bounding sphere.
        let half_fov_x = (half_fov.tan() * aspect).atan();
        let distance = radius / half_fov.min(half_fov_x).sin();
        let eye = center + AUTO_VIEW_DIR.normalize() * distance;
        Camera {
            eye,
            target: center,
            up: Vec3::Y,
            fov_y_deg: AUTO_FOV_Y_DEG,
            near: (distance - 1.05 * radius).max(1e-3 * distance),
            far: distance + 1.05 * radius,
        }
    }

    /// Rejects what has no view: eye at the target, zero or parallel up, a fov outside (0, 180),
    /// and near/far out of order.
    pub fn validate(&self) -> Result<()> {
        let vectors = [(Param::Eye, self.eye), (Param::Target, self.target), (Param::Up, self.up)];
        if let Some((param, v)) = vectors.into_iter().find(|(_, v)| !v.is_finite()) {
            return Err(Error::invalid(param, format!("{},{},{} must be finite", v.x, v.y, v.z)));
        }
        let numbers = [(Param::Fov, self.fov_y_deg), (Param::Near, self.near), (Param::Far, self.far)];
        if let Some((param, x)) = numbers.into_iter().find(|(_, x)| !x.is_finite()) {
            return Err(Error::invalid(param, format!("{x} must be a finite number")));
        }
        let forward = self.target - self.eye;
        if forward.length_squared() <= f32::EPSILON * self.eye.length_squared().max(1.0) {
            return Err(Error::invalid(
                Param::Eye,
                format!("{},{},{} equals the target: the camera has no direction", self.eye.x, self.eye.y, self.eye.z),
            ));
        }
        if self.up.length_squared() == 0.0 {
            return Err(Error::invalid(Param::Up, "is the zero vector"));
        }
        if forward.normalize().cross(self.up.normalize()).length() < 1e-4 {
            return Err(Error::invalid(Param::Up, "is parallel to the view direction"));
        }
        if !(self.fov_y_deg > 0.0 && self.fov_y_deg < 180.0) {
            return Err(Error::invalid(Param::Fov, format!("{} is outside (0, 180) degrees", self.fov_y_deg)));
        }
        if self.near <= 0.0 {
            return Err(Error::invalid(Param::Near, format!("{} must be > 0", self.near)));
        }
        if self.far <= self.near {
            return Err(Error::invalid(Param::Far, format!("{} must be greater than near {}", self.far, self.near)));
        }
        Ok(())
    }

    /// The camera turned by `degrees` about the up axis through the target, counter-clockwise
    /// seen from +up (right-handed): eye' = target + Rot(up, degrees)·(eye − target); target, up,
    /// field of view, near and far are kept.
    pub fn orbited(&self, degrees: f32) -> Camera {
        let turn = glam::Quat::from_axis_angle(self.up.normalize(), degrees.to_radians());
        Camera { eye: self.target + turn * (self.eye - self.target), ..*self }
    }

    /// Frame `i` of `n` of an orbit of `degrees` in all: [`Camera::orbited`] by degrees·i/(n − 1),
    /// from this camera at frame 0 to the whole turn at frame n − 1 (this camera for n = 1).
    pub fn orbit_frame(&self, degrees: f32, i: u32, n: u32) -> Camera {
        if n <= 1 {
            return *self;
        }
        self.orbited(degrees * i as f32 / (n - 1) as f32)
    }

    /// The nearest and farthest view depth of `bounds`' corners (negative behind the camera).
    pub fn depth_extent(&self, bounds: &Bounds) -> (f32, f32) {
        let view_from_world = self.view_from_world();
        let depths = bounds.corners().map(|c| -view_from_world.transform_point3(c).z);
        (depths.iter().cloned().fold(f32::INFINITY, f32::min), depths.iter().cloned().fold(f32::NEG_INFINITY, f32::max))
    }

    /// Narrows near and far to the depths `bounds` spans from the camera, where they reach past
    /// them: nothing outside the bounds is drawn, so nothing visible changes, and the depth
    /// buffer's precision goes to the scene. A file's camera with near 0.05 and far 10⁶ (a CAD
    /// export's) otherwise leaves a 32-bit depth buffer steps of about 3 units at 1,500 units'
    /// depth (n/z² of depth a unit against 2⁻²⁴ a step), and surfaces that near each other fight
    /// in it. An infinite far becomes the farthest depth, or 10⁴ near with nothing in front.
    pub fn clip_to(&mut self, bounds: &Bounds) {
        let (nearest, farthest) = self.depth_extent(bounds);
        if farthest > 0.0 {
            let far = self.far.min(farthest * 1.05);
            let near = if nearest > 0.0 { self.near.max(nearest * 0.95) } else { self.near };
            if near < far {
                (self.near, self.far) = (near, far);
            }
        }
        if !self.far.is_finite() {
            self.far = self.near * 1.0e4;
        }
    }

    /// Near and far hugging `bounds` as seen from the camera.
    pub fn fit_near_far(&mut self, bounds: &Bounds) {
        let (nearest, farthest) = self.depth_extent(bounds);
        let far = farthest.max(1e-3) * 1.05;
        let near = (nearest * 0.95).max(far * 1e-3);
        (self.near, self.far) = (near, far);
    }

    pub fn view_from_world(&self) -> Mat4 {
        // Right-handed look-at: rows are the camera's right, up and backward axes.
        let back = (self.eye - self.target).normalize();
        let right = self.up.cross(back).normalize();
        let up = back.cross(right);
        Mat4::from_cols(
            Vec4::new(right.x, up.x, back.x, 0.0),
            Vec4::new(right.y, up.y, back.y, 0.0),
            Vec4::new(right.z, up.z, back.z, 0.0),
            Vec4::new(-right.dot(self.eye), -up.dot(self.eye), -back.dot(self.eye), 1.0),
        )
    }

    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        // Right-handed perspective onto wgpu's clip space: view depth near → NDC z 0, far → 1.
        let f = 1.0 / (0.5 * self.fov_y_deg.to_radians()).tan();
        let (n, fr) = (self.near, self.far);
        Mat4::from_cols(
            Vec4::new(f / aspect, 0.0, 0.0, 0.0),
            Vec4::new(0.0, f, 0.0, 0.0),
            Vec4::new(0.0, 0.0, fr / (n - fr), -1.0),
            Vec4::new(0.0, 0.0, n * fr / (n - fr), 0.0),
        )
    }
}

/// A camera bound to an image size: the projection the passes use, and its CPU twin.
#[derive(Clone, Copy, Debug)]
pub struct View {
    pub camera: Camera,
    pub width: u32,
    pub height: u32,
    pub view_from_world: Mat4,
    pub clip_from_view: Mat4,
}

impl View {
    pub fn new(camera: Camera, width: u32, height: u32) -> View {
        let aspect = width as f32 / height as f32;
        View { camera, width, height, view_from_world: camera.view_from_world(), clip_from_view: camera.clip_from_view(aspect) }
    }

    /// A view from an engine's matrices. `view_from_world` must be rigid (a rotation and a
    /// translation) and `clip_from_view` a symmetric, right-handed perspective onto wgpu's clip
    /// space (view depth `near` → NDC z 0, `far` → 1) with the image's aspect ratio, as
    /// `glam::camera::rh::proj::directx::perspective` makes (WebGPU's convention). Every pass
    /// rebuilds view-space positions from the field of
    /// view these imply, so the view is remade from the camera they describe, and matrices that
    /// camera cannot reproduce are refused with what is wrong: an off-axis, orthographic,
    /// reverse-Z or infinite-far projection, or a view matrix with scale or shear.
    ///
    /// ```
    /// use vsao::glam::camera::rh::{proj::directx, view};
    /// use vsao::glam::Vec3;
    /// let look = view::look_at_mat4(Vec3::new(0.0, 2.0, 6.0), Vec3::ZERO, Vec3::Y);
    /// let proj = directx::perspective(50f32.to_radians(), 640.0 / 480.0, 0.1, 100.0);
    /// let view = vsao::View::from_matrices(look, proj, 640, 480).unwrap();
    /// assert!((view.camera.fov_y_deg - 50.0).abs() < 1e-3);
    /// let reverse_z = directx::perspective(50f32.to_radians(), 640.0 / 480.0, 100.0, 0.1);
    /// assert!(vsao::View::from_matrices(look, reverse_z, 640, 480).is_err());
    /// ```
    pub fn from_matrices(view_from_world: Mat4, clip_from_view: Mat4, width: u32, height: u32) -> Result<View> {
        let bad = |what: &str| Err(Error::Setting(format!("clip_from_view: {what}")));
        if width == 0 || height == 0 {
            return Err(Error::Setting(format!("view size {width}x{height}: width and height must be at least 1")));
        }
        let p = clip_from_view;
        if !p.is_finite() {
            return bad("not finite");
        }
        if p.z_axis.w != -1.0 || p.w_axis.w != 0.0 {
            return bad(
                "not a right-handed perspective (clip w must be −z_view): orthographic and left-handed projections are not supported",
            );
        }
        if p.z_axis.x != 0.0 || p.z_axis.y != 0.0 || p.x_axis.y != 0.0 || p.y_axis.x != 0.0 {
            return bad("an off-axis or sheared projection; the passes need a symmetric frustum");
        }
        // z_clip = a·z_view + b with a = far/(near − far), b = near·far/(near − far): a < −1 for
        // any near < far; a = −1 is an infinite far plane and a > 0 reverse-Z.
        let (a, b) = (p.z_axis.z, p.w_axis.z);
        if a == -1.0 {
            return bad("an infinite far plane; the depth bins need a finite far");
        }
        if a > -1.0 {
            return bad("reverse-Z (near maps to 1); the passes take near to 0 and far to 1");
        }
        let (near, far) = (b / a, b / (a + 1.0));
        let f = p.y_axis.y;
        let aspect = width as f32 / height as f32;
        if f <= 0.0 || ((p.x_axis.x * aspect) / f - 1.0).abs() > 1e-4 {
            return bad("its aspect ratio is not the image's, or its y axis is flipped");
        }
        let m = view_from_world;
        let r = glam::Mat3::from_mat4(m);
        if (r.transpose() * r - glam::Mat3::IDENTITY).to_cols_array().iter().any(|e| e.abs() > 1e-4)
            || (r.determinant() - 1.0).abs() > 1e-4
            || m.row(3) != Vec4::W
        {
            return Err(Error::Setting("view_from_world: not a rotation and a translation (scale, shear or a mirror)".into()));
        }
        let eye = -(r.transpose() * m.w_axis.truncate());
        let (up, back) = (r.row(1), r.row(2));
        let camera = Camera { eye, target: eye - back, up, fov_y_deg: 2.0 * (1.0 / f).atan().to_degrees(), near, far };
        camera.validate()?;
        let view = View::new(camera, width, height);
        // The camera must give back the caller's matrices, or the passes and the caller disagree.
        let close = |x: Mat4, y: Mat4| x.abs_diff_eq(y, 1e-3 * y.to_cols_array().iter().fold(1.0f32, |m, e| m.max(e.abs())));
        if !close(view.view_from_world, view_from_world) || !close(view.clip_from_view, clip_from_view) {
            return Err(Error::Setting("view_from_world, clip_from_view: no camera vsao can rebuild gives these matrices".into()));
        }
        Ok(view)
    }

    /// Half-extents of the image plane at view depth 1: `(tan(fov_x/2), tan(fov_y/2))`.
    pub fn tan_half_fov(&self) -> Vec2 {
        let ty = (0.5 * self.camera.fov_y_deg.to_radians()).tan();
        Vec2::new(ty * self.width as f32 / self.height as f32, ty)
    }

    /// The view-space direction, scaled to view depth 1, through a point of the image given in
    /// pixels (`px` may be fractional; `(x + 0.5, y + 0.5)` is the centre of pixel `(x, y)`).
    pub fn ray_vs(&self, px: Vec2) -> Vec3 {
        let ndc = Vec2::new(2.0 * px.x / self.width as f32 - 1.0, 1.0 - 2.0 * px.y / self.height as f32);
        let t = self.tan_half_fov();
        Vec3::new(ndc.x * t.x, ndc.y * t.y, -1.0)
    }

    /// View-space position of the pixel-centre ray at view depth `depth_vs`.
    pub fn position_vs(&self, x: u32, y: u32, depth_vs: f32) -> Vec3 {
        self.ray_vs(Vec2::new(x as f32 + 0.5, y as f32 + 0.5)) * depth_vs
    }

    /// The view widened by `fraction` of its width and height on each side (the guard band), with
    /// the same eye, pixel size and centre, and the margins in pixels: pixel `(x, y)` of this view
    /// is pixel `(x + mx, y + my)` of the wide one, on the same ray.
    pub fn with_guard_band(&self, fraction: f32) -> (View, (u32, u32)) {
        let (mx, my) = ((fraction * self.width as f32).round() as u32, (fraction * self.height as f32).round() as u32);
        if (mx, my) == (0, 0) {
            return (*self, (0, 0));
        }
        let (w, h) = (self.width + 2 * mx, self.height + 2 * my);
        // Same pixel size: the half-extents grow with the pixel counts. View::new derives the
        // horizontal one from the aspect, tan_x = tan_y·W/H, which then grows by W'/W as well.
        let tan_y = (0.5 * self.camera.fov_y_deg.to_radians()).tan() * h as f32 / self.height as f32;
        let camera = Camera { fov_y_deg: 2.0 * tan_y.atan().to_degrees(), ..self.camera };
        (View::new(camera, w, h), (mx, my))
    }

    /// Projects a view-space point to pixel coordinates (fractional) and its view depth.
    pub fn project_vs(&self, p_vs: Vec3) -> (Vec2, f32) {
        let depth = -p_vs.z;
        let t = self.tan_half_fov();
        let ndc = Vec2::new(p_vs.x / (depth * t.x), p_vs.y / (depth * t.y));
        let px = Vec2::new((ndc.x + 1.0) * 0.5 * self.width as f32, (1.0 - ndc.y) * 0.5 * self.height as f32);
        (px, depth)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A quarter turn about +Y takes an eye on +Z to +X, counter-clockwise seen from above; the
    /// orbit's frames go from the camera to the whole turn.
    #[test]
    fn an_orbit_turns_counter_clockwise_about_up_through_the_target() {
        let cam =
            Camera { eye: Vec3::new(1.0, 2.0, 5.0), target: Vec3::new(1.0, 0.0, 0.0), up: Vec3::Y, fov_y_deg: 40.0, near: 1.0, far: 9.0 };
        let q = cam.orbited(90.0);
        assert!(q.eye.abs_diff_eq(Vec3::new(6.0, 2.0, 0.0), 1e-5), "{}", q.eye);
        assert_eq!((q.target, q.up, q.near, q.far), (cam.target, cam.up, cam.near, cam.far));
        assert_eq!(cam.orbit_frame(10.0, 0, 16), cam);
        assert!(cam.orbit_frame(10.0, 15, 16).eye.abs_diff_eq(cam.orbited(10.0).eye, 1e-6));
        assert!(cam.orbit_frame(10.0, 5, 16).eye.abs_diff_eq(cam.orbited(10.0 / 3.0).eye, 1e-5));
        assert_eq!(cam.orbit_frame(10.0, 0, 1), cam);
    }

    /// An engine's matrices give back the view vsao builds for the same camera; what vsao cannot
    /// rebuild is refused by name.
    #[test]
    fn views_from_matrices_round_trip_and_refuse_what_they_cannot_rebuild() {
        let cam = camera();
        let own = View::new(cam, 320, 200);
        let view = View::from_matrices(own.view_from_world, own.clip_from_view, 320, 200).unwrap();
        assert!(view.view_from_world.abs_diff_eq(own.view_from_world, 1e-5));
        assert!(view.clip_from_view.abs_diff_eq(own.clip_from_view, 1e-4));
        assert!((view.camera.near - cam.near).abs() < 1e-4 && (view.camera.far - cam.far).abs() < 1e-2);
        assert!(view.ray_vs(Vec2::new(3.5, 7.5)).abs_diff_eq(own.ray_vs(Vec2::new(3.5, 7.5)), 1e-5));
        // glam's own constructors, as engines use them.
        use glam::camera::rh::{proj::directx, view::look_at_mat4};
        let look = look_at_mat4(cam.eye, cam.target, cam.up);
        let proj = directx::perspective(cam.fov_y_deg.to_radians(), 1.6, cam.near, cam.far);
        assert!(View::from_matrices(look, proj, 320, 200).is_ok());
        let refused = |v: Mat4, p: Mat4, w: u32, h: u32| View::from_matrices(v, p, w, h).unwrap_err().to_string();
        let reverse = directx::perspective(cam.fov_y_deg.to_radians(), 1.6, cam.far, cam.near);
        assert!(refused(look, reverse, 320, 200).contains("reverse-Z"));
        let infinite = directx::perspective_infinite(cam.fov_y_deg.to_radians(), 1.6, cam.near);
        assert!(refused(look, infinite, 320, 200).contains("infinite"));
        let ortho = directx::orthographic(-1.0, 1.0, -1.0, 1.0, cam.near, cam.far);
        assert!(refused(look, ortho, 320, 200).contains("orthographic"));
        let mut off_axis = proj;
        off_axis.z_axis.x = 0.1;
        assert!(refused(look, off_axis, 320, 200).contains("off-axis"));
        assert!(refused(look, proj, 200, 200).contains("aspect"));
        assert!(refused(look * Mat4::from_scale(Vec3::splat(2.0)), proj, 320, 200).contains("view_from_world"));
    }

    fn camera() -> Camera {
        Camera { eye: Vec3::new(1.0, 2.0, 5.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 50.0, near: 0.5, far: 20.0 }
    }

    #[test]
    fn cpu_projection_agrees_with_the_clip_matrix() {
        let view = View::new(camera(), 64, 32);
        let p_ws = Vec3::new(0.3, -0.4, 0.7);
        let p_vs = view.view_from_world.transform_point3(p_ws);
        let clip = view.clip_from_view * p_vs.extend(1.0);
        let ndc = clip.truncate() / clip.w;
        let px_from_matrix = Vec2::new((ndc.x + 1.0) * 32.0, (1.0 - ndc.y) * 16.0);
        let (px, depth) = view.project_vs(p_vs);
        assert!((px - px_from_matrix).length() < 1e-3, "{px} vs {px_from_matrix}");
        assert!((depth + p_vs.z).abs() < 1e-6);
        let back = view.ray_vs(px) * depth;
        assert!((back - p_vs).length() < 1e-4);
    }

    /// A file's planes far wider than the scene close in on it; planes inside it, or a camera
    /// inside it, keep what they clip.
    #[test]
    fn clip_to_narrows_planes_that_reach_past_the_scene() {
        let bounds = Bounds { min: Vec3::splat(-10.0), max: Vec3::splat(10.0) };
        let mut far_away =
            Camera { eye: Vec3::new(0.0, 0.0, 1000.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 20.0, near: 0.05, far: 1.0e6 };
        far_away.clip_to(&bounds);
        assert!((far_away.near - 990.0 * 0.95).abs() < 1e-2 && (far_away.far - 1010.0 * 1.05).abs() < 1e-2, "{far_away:?}");
        let mut tight = Camera { near: 995.0, far: 1005.0, ..far_away };
        tight.clip_to(&bounds);
        assert_eq!((tight.near, tight.far), (995.0, 1005.0), "planes within the scene clip what they clipped");
        let mut inside = Camera { eye: Vec3::new(0.0, 0.0, 5.0), near: 0.05, far: f32::INFINITY, ..far_away };
        inside.clip_to(&bounds);
        assert_eq!(inside.near, 0.05, "a camera inside the bounds keeps its near");
        assert!((inside.far - 15.0 * 1.05).abs() < 1e-4, "an infinite far becomes the farthest depth: {}", inside.far);
        let mut behind =
            Camera { eye: Vec3::new(0.0, 0.0, 50.0), target: Vec3::new(0.0, 0.0, 60.0), near: 0.1, far: f32::INFINITY, ..far_away };
        behind.clip_to(&bounds);
        assert_eq!((behind.near, behind.far), (0.1, 1000.0), "nothing in front: an infinite far is 10⁴ near");
    }

    #[test]
    fn validate_rejects_degenerate_cameras() {
        assert!(camera().validate().is_ok());
        let mut c = camera();
        c.target = c.eye;
        assert!(c.validate().unwrap_err().to_string().contains("`eye` 1,2,5 equals the target"));
        let mut c = camera();
        c.up = Vec3::ZERO;
        assert!(c.validate().unwrap_err().to_string().contains("zero vector"));
        for fov in [0.0, 180.0, -5.0, f32::NAN] {
            let mut c = camera();
            c.fov_y_deg = fov;
            assert!(c.validate().is_err(), "fov {fov}");
        }
    }

    #[test]
    fn framing_keeps_the_box_in_view_and_between_near_and_far() {
        let b = Bounds { min: Vec3::new(-1.0, 0.0, -2.0), max: Vec3::new(3.0, 1.0, 0.5) };
        let cam = Camera::frame(&b, 1.5);
        let view = View::new(cam, 150, 100);
        for c in b.corners() {
            let (px, d) = view.project_vs(view.view_from_world.transform_point3(c));
            assert!(px.x >= 0.0 && px.x <= 150.0 && px.y >= 0.0 && px.y <= 100.0, "{c} -> {px}");
            assert!(d > cam.near && d < cam.far);
        }
    }
}

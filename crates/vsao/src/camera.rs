//! The perspective camera and the image conventions every pass and the reference share.
//!
//! Conventions, fixed once here:
//! - view space is right-handed, the camera looks down −z, +x is image right, +y is image up;
//! - *view depth* is the distance along the camera's forward axis, `depth_vs = −z_vs`, positive in
//!   front of the camera;
//! - pixel `(x, y)` has its centre at `(x + 0.5, y + 0.5)`, row 0 at the top of the image;
//! - clip space is wgpu's: NDC depth in [0, 1].

use glam::{Mat4, Vec2, Vec3, Vec4};

use crate::error::{Error, Result};
use crate::scene::Bounds;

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
        let finite = self.eye.is_finite() && self.target.is_finite() && self.up.is_finite();
        if !finite || !self.fov_y_deg.is_finite() || !self.near.is_finite() || !self.far.is_finite() {
            return Err(Error::Setting("camera values must be finite numbers".into()));
        }
        let forward = self.target - self.eye;
        if forward.length_squared() <= f32::EPSILON * self.eye.length_squared().max(1.0) {
            return Err(Error::Setting(format!("--eye equals --target ({:?}): the camera has no direction", self.eye)));
        }
        if self.up.length_squared() == 0.0 {
            return Err(Error::Setting("--up is the zero vector".into()));
        }
        if forward.normalize().cross(self.up.normalize()).length() < 1e-4 {
            return Err(Error::Setting("--up is parallel to the view direction".into()));
        }
        if !(self.fov_y_deg > 0.0 && self.fov_y_deg < 180.0) {
            return Err(Error::Setting(format!("--fov {} is outside (0, 180) degrees", self.fov_y_deg)));
        }
        if !(self.near > 0.0 && self.far > self.near) {
            return Err(Error::Setting(format!("near {} and far {} must satisfy 0 < near < far", self.near, self.far)));
        }
        Ok(())
    }

    /// The nearest and farthest view depth of `bounds`' corners (negative behind the camera).
    pub fn depth_extent(&self, bounds: &Bounds) -> (f32, f32) {
        let view_from_world = self.view_from_world();
        let depths = bounds.corners().map(|c| -view_from_world.transform_point3(c).z);
        (depths.iter().cloned().fold(f32::INFINITY, f32::min), depths.iter().cloned().fold(f32::NEG_INFINITY, f32::max))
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

    #[test]
    fn validate_rejects_degenerate_cameras() {
        assert!(camera().validate().is_ok());
        let mut c = camera();
        c.target = c.eye;
        assert!(c.validate().unwrap_err().to_string().contains("--eye equals --target"));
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

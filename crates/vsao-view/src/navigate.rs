//! Moving the camera: orbit around a target, or fly through the scene.
//!
//! Both move a [`vsao::Camera`] and keep its field of view; near and far are refitted to the
//! scene after every move, as `vsao render` fits them for a camera given by flags.

use vsao::glam::Vec3;
use vsao::Camera;

/// How mouse drags and keys move the camera.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Drag: turn around the target. Right or middle drag: pan. Wheel: move towards the target.
    Orbit,
    /// Drag: look around from the eye. W A S D, Q E: move forward, left, back, right, down, up.
    Fly,
}

/// Radians the camera turns per pixel dragged.
const TURN_PER_PIXEL: f32 = 0.005;
/// Nearest the view direction comes to the up vector, in radians, so the view keeps a horizon.
const POLE_MARGIN: f32 = 0.02;
/// Fraction of the distance to the target one wheel notch (one "line", 50 points) moves.
const DOLLY_PER_POINT: f32 = 0.002;

/// Turns `cam` by `dx`, `dy` pixels of drag: around the target (orbit) or around the eye (fly).
pub fn turn(cam: &mut Camera, mode: Mode, dx: f32, dy: f32) {
    let up = cam.up.normalize();
    let offset = cam.eye - cam.target;
    // Yaw around the up vector, pitch around the camera's right axis, pitch clamped short of the
    // poles: past them the view would flip.
    let yaw = -dx * TURN_PER_PIXEL;
    let pitch = -dy * TURN_PER_PIXEL;
    let (pivot, arm) = match mode {
        Mode::Orbit => (cam.target, offset),
        Mode::Fly => (cam.eye, -offset),
    };
    let length = arm.length();
    if length <= 0.0 {
        return;
    }
    let dir = arm / length;
    let elevation = dir.dot(up).clamp(-1.0, 1.0).asin();
    let max = std::f32::consts::FRAC_PI_2 - POLE_MARGIN;
    // Orbit: dragging down lifts the eye over the target (as if the scene were grabbed and
    // tilted towards the viewer); fly: dragging up looks up.
    let sign = if mode == Mode::Orbit { -1.0 } else { 1.0 };
    let new_elevation = (elevation + sign * pitch).clamp(-max, max);
    let horizontal = (dir - up * dir.dot(up)).normalize_or(up.any_orthonormal_vector());
    let side = up.cross(horizontal);
    let (s, c) = yaw.sin_cos();
    let turned = horizontal * c + side * s;
    let new_dir = turned * new_elevation.cos() + up * new_elevation.sin();
    match mode {
        Mode::Orbit => cam.eye = pivot + new_dir * length,
        Mode::Fly => cam.target = pivot + new_dir * length,
    }
}

/// Moves eye and target together by `dx`, `dy` pixels of drag in the image plane, so that the
/// point under the cursor at the target's depth follows it; `height` is the image's in pixels.
pub fn pan(cam: &mut Camera, dx: f32, dy: f32, height: f32) {
    let (right, up, _) = basis(cam);
    let distance = (cam.eye - cam.target).length();
    // World units per pixel at the target's depth.
    let scale = 2.0 * distance * (0.5 * cam.fov_y_deg.to_radians()).tan() / height.max(1.0);
    let shift = (-right * dx + up * dy) * scale;
    cam.eye += shift;
    cam.target += shift;
}

/// Moves the eye towards the target by `points` of wheel scroll (positive: closer), never onto it.
pub fn dolly(cam: &mut Camera, points: f32) {
    let offset = cam.eye - cam.target;
    let factor = (1.0 - points * DOLLY_PER_POINT).clamp(0.2, 5.0);
    let new = offset * factor;
    if new.length() > 1e-4 {
        cam.eye = cam.target + new;
    }
}

/// Moves eye and target together along the camera's axes: `forward`, `right`, `up` in world units.
pub fn fly(cam: &mut Camera, forward: f32, right: f32, up: f32) {
    let (r, _, f) = basis(cam);
    let shift = f * forward + r * right + cam.up.normalize() * up;
    cam.eye += shift;
    cam.target += shift;
}

/// The camera's right, up and forward unit vectors.
fn basis(cam: &Camera) -> (Vec3, Vec3, Vec3) {
    let forward = (cam.target - cam.eye).normalize();
    let right = forward.cross(cam.up).normalize_or(forward.any_orthonormal_vector());
    (right, right.cross(forward), forward)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        Camera { eye: Vec3::new(0.0, 0.0, 5.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 40.0, near: 0.1, far: 10.0 }
    }

    #[test]
    fn orbiting_keeps_the_distance_and_the_target() {
        let mut cam = camera();
        turn(&mut cam, Mode::Orbit, 120.0, 40.0);
        assert_eq!(cam.target, Vec3::ZERO);
        assert!(((cam.eye - cam.target).length() - 5.0).abs() < 1e-4);
        // Dragging down by 40 px lifts the eye by 40 · TURN_PER_PIXEL radians.
        let elevation = (cam.eye.y / 5.0).asin();
        assert!((elevation - 40.0 * TURN_PER_PIXEL).abs() < 1e-4, "{elevation}");
    }

    #[test]
    fn orbiting_stops_short_of_the_pole() {
        let mut cam = camera();
        turn(&mut cam, Mode::Orbit, 0.0, 1e5);
        let dir = (cam.eye - cam.target).normalize();
        assert!(dir.y < 1.0 && dir.y > (std::f32::consts::FRAC_PI_2 - POLE_MARGIN).sin() - 1e-4);
        // The view still has a horizon: forward and up are not parallel.
        assert!(dir.cross(Vec3::Y).length() > 1e-3);
    }

    #[test]
    fn flying_turns_around_the_eye_and_moves_both() {
        let mut cam = camera();
        turn(&mut cam, Mode::Fly, 100.0, 0.0);
        assert_eq!(cam.eye, Vec3::new(0.0, 0.0, 5.0));
        let before = cam;
        fly(&mut cam, 1.0, 0.0, 0.0);
        let forward = (before.target - before.eye).normalize();
        assert!((cam.eye - before.eye - forward).length() < 1e-5);
        assert!((cam.target - before.target - forward).length() < 1e-5);
    }

    #[test]
    fn panning_moves_the_target_by_the_dragged_image_distance() {
        let mut cam = camera();
        // Half the image's height at the target's depth is distance · tan(fov / 2).
        pan(&mut cam, 0.0, 100.0, 200.0);
        let expected = 5.0 * 20f32.to_radians().tan();
        assert!((cam.target.y - expected).abs() < 1e-4, "{}", cam.target.y);
        assert!((cam.eye - cam.target - Vec3::new(0.0, 0.0, 5.0)).length() < 1e-5);
    }

    #[test]
    fn dollying_never_reaches_the_target() {
        let mut cam = camera();
        for _ in 0..100 {
            dolly(&mut cam, 1e4);
        }
        assert!((cam.eye - cam.target).length() > 0.0);
        dolly(&mut cam, -50.0);
        assert!(cam.eye.z > 0.0);
    }
}

//! Helpers shared by the GPU tests: one headless device, scenes and views.

#![allow(dead_code)]

use glam::Vec3;
use vsao::{Camera, GpuContext, Mesh, Renderer, Scene, View};

/// A renderer on the default adapter (lavapipe in CI). Tests that need a GPU fail loudly without
/// one: CI installs lavapipe, so a missing adapter is a broken machine, not a skip.
pub fn renderer() -> Renderer {
    let ctx = GpuContext::new_headless().expect("a GPU adapter (install mesa-vulkan-drivers for lavapipe)");
    Renderer::new(ctx).expect("pipelines")
}

pub fn camera(eye: Vec3, target: Vec3, fov: f32, near: f32, far: f32) -> Camera {
    Camera { eye, target, up: Vec3::Y, fov_y_deg: fov, near, far }
}

pub fn view(camera: Camera, w: u32, h: u32) -> View {
    View::new(camera, w, h)
}

pub fn scene_of(mesh: Mesh) -> Scene {
    Scene::from_mesh("test", mesh).unwrap()
}

//! Helpers shared by the GPU tests: one headless device, scenes and views.

#![allow(dead_code)]

use glam::Vec3;
use vsao::image_io::AoImage;
use vsao::{Camera, GpuContext, Mesh, Method, Renderer, Scene, SceneGeometry, Settings, View};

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

/// Renders `method` for `mesh` and reads the AO back.
pub fn render_ao(r: &mut Renderer, mesh: &Mesh, view: &View, settings: &Settings, method: Method) -> AoImage {
    let geometry = SceneGeometry::upload(r.context(), mesh).unwrap();
    r.render(&vsao::FrameInput::new(&geometry, view, settings, method)).unwrap();
    r.last_frame().read_ao().unwrap()
}

/// Cosine-weighted AO limited to radius R on a floor at distance d from a tall wall:
/// 1 − (acos a − a√(1−a²))/π with a = d/R.
pub fn half_space_visibility(d: f32, radius: f32) -> f32 {
    let a = (d / radius).min(1.0);
    1.0 - (a.acos() - a * (1.0 - a * a).sqrt()) / std::f32::consts::PI
}

/// One distance of [`wall_floor_means`]: the floor's mean visibility there, the closed form, and
/// the number of pixels averaged.
pub struct FloorMean {
    pub d: f32,
    pub mean: f32,
    pub expected: f32,
    pub pixels: usize,
}

/// Renders the built-in `wall` scene at 192² and averages the floor pixels at distances 0.25,
/// 0.5, 1 and 1.5 from the wall (its front face is the plane z = −2; the floor top is y = 0),
/// within 0.03 of each distance, beside the closed form for each.
pub fn wall_floor_means(r: &mut Renderer, settings: &Settings, method: Method) -> Vec<FloorMean> {
    wall_floor_means_within(r, settings, method, 0.03)
}

/// As [`wall_floor_means`], averaging within `half_width` of each distance. The closed form is
/// nearly linear across a strip this narrow, so the strip's mean is its value at the centre.
pub fn wall_floor_means_within(r: &mut Renderer, settings: &Settings, method: Method, half_width: f32) -> Vec<FloorMean> {
    let scene = vsao::scene::builtin("wall").unwrap();
    let (w, h) = (192, 192);
    let view = View::new(scene.camera.unwrap(), w, h);
    let ao = render_ao(r, &scene.mesh, &view, settings, method);
    let depth = r.last_frame().read_depth().unwrap();
    let world_from_view = view.view_from_world.inverse();
    [0.25f32, 0.5, 1.0, 1.5]
        .iter()
        .map(|&d| {
            let (mut sum, mut n) = (0.0, 0);
            for y in 0..h {
                for x in 0..w {
                    let i = (y * w + x) as usize;
                    if !depth.covered[i] {
                        continue;
                    }
                    let p_ws = world_from_view.transform_point3(view.position_vs(x, y, depth.value[i]));
                    if p_ws.y.abs() < 1e-3 && (p_ws.z - (-2.0 + d)).abs() < half_width && p_ws.x.abs() < 2.0 {
                        sum += ao.value[i];
                        n += 1;
                    }
                }
            }
            assert!(n > 20, "d = {d}: only {n} floor pixels found");
            FloorMean { d, mean: sum / n as f32, expected: half_space_visibility(d, settings.radius), pixels: n }
        })
        .collect()
}

/// A smooth-shaded cylinder (its side's normals radial, one vertex ring a cap) of `segments`
/// sides, along +y, capped flat.
pub fn smooth_cylinder(radius: f32, height: f32, segments: u32) -> vsao::Mesh {
    let mut m = vsao::Mesh::default();
    let ring = |y: f32| {
        (0..segments).map(move |s| {
            let phi = std::f32::consts::TAU * s as f32 / segments as f32;
            (Vec3::new(radius * phi.cos(), y, -radius * phi.sin()), Vec3::new(phi.cos(), 0.0, -phi.sin()))
        })
    };
    // The side: two rings with radial normals.
    for (p, n) in ring(0.0).chain(ring(height)) {
        m.positions.push(p);
        m.normals.push(n);
    }
    for s in 0..segments {
        let (a, b, c, d) = (s, (s + 1) % segments, segments + s, segments + (s + 1) % segments);
        m.indices.extend_from_slice(&[a, b, d, a, d, c]);
    }
    // The caps: two more rings with flat normals, fanned around their centres.
    for (y, up) in [(0.0, -Vec3::Y), (height, Vec3::Y)] {
        let centre = m.positions.len() as u32;
        m.positions.push(Vec3::new(0.0, y, 0.0));
        m.normals.push(up);
        for (p, _) in ring(y) {
            m.positions.push(p);
            m.normals.push(up);
        }
        for s in 0..segments {
            let (a, b) = (centre + 1 + s, centre + 1 + (s + 1) % segments);
            let triangle = if up.y > 0.0 { [centre, a, b] } else { [centre, b, a] };
            m.indices.extend_from_slice(&triangle);
        }
    }
    m
}

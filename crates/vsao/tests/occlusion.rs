//! The VSAO occlusion pass against closed forms.

mod common;

use glam::Vec3;
use vsao::scene::{builtin, shapes};
use vsao::settings::Estimator;
use vsao::{Camera, Method, Renderer, SceneGeometry, Settings, View};

fn render(r: &mut Renderer, mesh: &vsao::Mesh, view: &View, settings: &Settings) -> vsao::image_io::AoImage {
    common::render_ao(r, mesh, view, settings, Method::VsaoFull)
}

#[test]
fn plane_alone_is_unoccluded() {
    let mut r = common::renderer();
    let mesh = builtin("plane").unwrap().mesh;
    let cam = Camera { eye: Vec3::new(0.5, 3.0, 5.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 45.0, near: 0.5, far: 20.0 };
    let view = View::new(cam, 96, 96);
    for estimator in [Estimator::Area, Estimator::Visibility] {
        let s = Settings { radius: 1.0, estimator, ..Settings::paper() };
        let ao = render(&mut r, &mesh, &view, &s);
        let top: Vec<f32> = (0..96 * 96).filter(|&i| ao.covered[i]).map(|i| ao.value[i]).collect();
        assert!(top.len() > 2000);
        let min = top.iter().cloned().fold(1.0, f32::min);
        let mean = top.iter().sum::<f32>() / top.len() as f32;
        // The slab's own solid lies under every tangent plane, so nothing may occlude; the slab's
        // far edge (its side faces) is the only geometry above any pixel's horizon.
        assert!(mean > 0.995, "{estimator:?}: mean visibility {mean}");
        let darker = top.iter().filter(|&&v| v < 0.97).count();
        assert!(darker * 100 < top.len(), "{estimator:?}: {darker} pixels darker than 0.97 (min {min})");
    }
}

#[test]
fn inside_a_small_closed_box_is_fully_occluded() {
    let mut r = common::renderer();
    // A hollow box: an outer closed cube around a closed inner cube, so the walls are solid and
    // the cavity (1.2 across) is empty and smaller than the radius. The camera stands outside;
    // its near plane cuts into the cavity, so the G-buffer sees the cavity's far wall while the
    // voxels still hold the front wall (rasterized in front of the near plane).
    let mut mesh = shapes::cuboid(Vec3::splat(-3.0), Vec3::splat(3.0));
    mesh.append(&shapes::cuboid(Vec3::splat(-0.6), Vec3::splat(0.6)));
    let cam =
        Camera { eye: Vec3::new(0.05, 0.03, 5.0), target: Vec3::new(0.05, 0.03, 0.0), up: Vec3::Y, fov_y_deg: 40.0, near: 4.7, far: 12.0 };
    let view = View::new(cam, 64, 64);
    if !r.unclipped_near() {
        eprintln!("skipped: the adapter lacks DEPTH_CLIP_CONTROL, so the front wall is not voxelized");
        return;
    }
    for estimator in [Estimator::Visibility, Estimator::Area] {
        // From any point of the cavity every direction enters a wall within 1.5.
        let s = Settings { radius: 2.0, estimator, ..Settings::paper() };
        let ao = render(&mut r, &mesh, &view, &s);
        let depth = r.read_depth().unwrap();
        let mut checked = 0;
        for y in 0..64 {
            for x in 0..64 {
                // Pixels that see the middle of the cavity's far wall, at z = −0.6 (view depth
                // 5.6). Nearer its edges, samples into the side walls leave the screen.
                let p_ws = cam.eye + view.position_vs(x, y, depth.at(x, y));
                let middle = (p_ws.x - cam.eye.x).abs() < 0.45 && (p_ws.y - cam.eye.y).abs() < 0.45;
                if depth.is_covered(x, y) && (depth.at(x, y) - 5.6).abs() < 1e-3 && middle {
                    let v = ao.at(x, y);
                    assert!(v < 0.05, "{estimator:?}: visibility {v} at {x},{y} inside a closed box");
                    checked += 1;
                }
            }
        }
        assert!(checked > 150, "only {checked} pixels see the cavity's far wall");
    }
}

#[test]
fn floor_beside_a_wall_follows_the_half_space_closed_form() {
    let mut r = common::renderer();
    // Many samples and bins: the closed form holds for VSAO in that limit.
    let s = Settings { radius: 2.0, samples: 256, steps: 8, bins: 512, ..Settings::paper() };
    for common::FloorMean { d, mean, expected, pixels: n } in common::wall_floor_means(&mut r, &s, Method::VsaoFull) {
        // Stated tolerance: 0.04 absolute, for voxel quantization at 512 bins and 8 steps.
        assert!((mean - expected).abs() < 0.04, "d = {d}: VSAO {mean:.4}, closed form {expected:.4} over {n} pixels");
        eprintln!("d = {d}: VSAO {mean:.4}, closed form {expected:.4} over {n} pixels");
    }
}

#[test]
fn fixed_seed_gives_the_same_image() {
    let mut r = common::renderer();
    let scene = builtin("default").unwrap();
    let view = View::new(scene.camera.unwrap(), 64, 48);
    let s = Settings { radius: 1.0, samples: 8, ..Settings::paper() };
    let a = render(&mut r, &scene.mesh, &view, &s);
    let b = render(&mut r, &scene.mesh, &view, &s);
    assert_eq!(a, b);
    let c = render(&mut r, &scene.mesh, &view, &Settings { seed: 7, ..s });
    assert_ne!(a.value, c.value, "the seed must change the sample pattern");
}

/// The embedding path: AO over a caller's own G-buffer textures equals AO over vsao's.
#[test]
fn callers_gbuffer_gives_the_same_ao() {
    let mut r = common::renderer();
    let scene = builtin("default").unwrap();
    let view = View::new(scene.camera.unwrap(), 64, 48);
    let s = Settings { radius: 1.0, samples: 8, ..Settings::paper() };
    let geometry = SceneGeometry::upload(&r.ctx, &scene.mesh).unwrap();
    r.render(&geometry, &view, &s, Method::VsaoFull).unwrap();
    let own = r.read_ao().unwrap();
    // "The engine's" G-buffer: drawn by a separate renderer on the same device into its textures.
    let mut engine = Renderer::new(r.ctx.clone()).unwrap();
    let gbuffer = vsao::gbuffer::GBuffer::new(&r.ctx, 64, 48);
    engine.render(&geometry, &view, &s, Method::VsaoFull).unwrap();
    let mut enc = r.ctx.device.create_command_encoder(&Default::default());
    let (theirs_depth, theirs_normal) = engine.gbuffer_textures().unwrap();
    enc.copy_texture_to_texture(theirs_depth.as_image_copy(), gbuffer.depth_vs.as_image_copy(), theirs_depth.size());
    enc.copy_texture_to_texture(theirs_normal.as_image_copy(), gbuffer.normal_vs.as_image_copy(), theirs_normal.size());
    r.ctx.queue.submit([enc.finish()]);
    r.render_with_gbuffer(&geometry, &view, &s, Method::VsaoFull, &gbuffer.depth_vs, &gbuffer.normal_vs).unwrap();
    assert_eq!(r.read_ao().unwrap(), own);
    // A G-buffer of the wrong size is refused with a clear error.
    let small = vsao::gbuffer::GBuffer::new(&r.ctx, 32, 32);
    let err = r.render_with_gbuffer(&geometry, &view, &s, Method::VsaoFull, &small.depth_vs, &small.normal_vs).unwrap_err();
    assert!(err.to_string().contains("expected R32Float 64x48"), "{err}");
}

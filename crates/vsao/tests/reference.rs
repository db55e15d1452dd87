//! The ray-traced reference against closed forms, with tolerances from the sample count.

mod common;

use common::half_space_visibility;
use glam::Vec3;
use vsao::reference::RayScene;
use vsao::scene::{builtin, shapes};
use vsao::{Camera, View};

#[test]
fn plane_alone_gives_one() {
    let scene = builtin("plane").unwrap();
    let rs = RayScene::new(&scene.mesh).unwrap();
    let cam = Camera { eye: Vec3::new(0.5, 3.0, 5.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 45.0, near: 0.5, far: 20.0 };
    let img = rs.render(&View::new(cam, 48, 48), 16, 1.0, 0, &|_| {}).unwrap().ao;
    let covered: Vec<f32> = (0..48 * 48).filter(|&i| img.covered[i]).map(|i| img.value[i]).collect();
    assert!(covered.len() > 1000);
    assert!(covered.iter().all(|&v| v == 1.0), "nothing is above a lone plane");
}

/// The rays' offset scales with the hit's coordinates, not the scene's extent: a floor of many
/// small coplanar triangles, 0.05 across, lying some 300 from the origin (where one f32 step is
/// 1.5·10⁻⁵, more than a scene-extent offset of 10⁻⁴ × 0.05), is unoccluded everywhere, and a wall
/// standing on it still occludes it.
#[test]
fn rays_leave_a_small_surface_far_from_the_origin() {
    let at = Vec3::new(200.0, 180.0, -150.0);
    let size = 0.05;
    let mut floor = vsao::Mesh::default();
    for i in 0..8 {
        for j in 0..8 {
            let o = at + Vec3::new(i as f32, 0.0, j as f32) * (size / 8.0);
            floor.append(&shapes::quad(o, Vec3::X * (size / 8.0), Vec3::Z * (size / 8.0)));
        }
    }
    let cam = Camera {
        eye: at + Vec3::new(0.3, 0.8, 1.0) * size,
        target: at + Vec3::new(0.5, 0.0, 0.5) * size,
        up: Vec3::Y,
        fov_y_deg: 50.0,
        near: 0.01 * size,
        far: 10.0 * size,
    };
    let view = View::new(cam, 48, 48);
    let img = RayScene::new(&floor).unwrap().render(&view, 32, 0.3 * size, 0, &|_| {}).unwrap().ao;
    let covered: Vec<f32> = (0..48 * 48).filter(|&i| img.covered[i]).map(|i| img.value[i]).collect();
    assert!(covered.len() > 500, "{} floor pixels", covered.len());
    let dark = covered.iter().filter(|&&v| v < 1.0).count();
    assert_eq!(dark, 0, "{dark} of {} pixels of a lone floor see an occluder", covered.len());
    let mut walled = floor.clone();
    walled.append(&shapes::cuboid(at, at + Vec3::new(0.1, 1.0, 1.0) * size));
    let img = RayScene::new(&walled).unwrap().render(&view, 32, 0.3 * size, 0, &|_| {}).unwrap().ao;
    assert!((0..48 * 48).any(|i| img.covered[i] && img.value[i] < 0.8), "the wall occludes the floor beside it");
}

#[test]
fn inside_a_small_closed_box_gives_zero() {
    let mesh = shapes::cuboid(Vec3::splat(-0.5), Vec3::splat(0.5));
    let rs = RayScene::new(&mesh).unwrap();
    let cam =
        Camera { eye: Vec3::new(0.1, 0.05, 0.2), target: Vec3::new(0.0, 0.0, -1.0), up: Vec3::Y, fov_y_deg: 90.0, near: 0.01, far: 5.0 };
    let img = rs.render(&View::new(cam, 32, 32), 32, 2.0, 0, &|_| {}).unwrap().ao;
    assert!(img.covered.iter().all(|&c| c));
    let leaks: Vec<(usize, f32)> = img.value.iter().cloned().enumerate().filter(|&(_, v)| v != 0.0).collect();
    assert!(leaks.is_empty(), "every ray from inside meets a wall within the radius: {leaks:?}");
}

/// The floor beside the wall: per pixel, the closed form at that pixel's own distance d; the
/// mean over a band of pixels must agree within 4 standard errors of the estimate.
#[test]
fn floor_beside_a_wall_matches_the_half_space_formula() {
    let scene = builtin("wall").unwrap();
    let rs = RayScene::new(&scene.mesh).unwrap();
    let view = View::new(scene.camera.unwrap(), 128, 128);
    let (spp, radius) = (64, 2.0);
    let out = rs.render(&view, spp, radius, 1, &|_| {}).unwrap();
    let world_from_view = view.view_from_world.inverse();
    for (lo, hi) in [(0.1f32, 0.3f32), (0.4, 0.7), (0.9, 1.2), (1.4, 1.9), (2.1, 3.0)] {
        let (mut sum, mut expect, mut var, mut n) = (0.0f64, 0.0f64, 0.0f64, 0);
        for y in 0..128 {
            for x in 0..128 {
                let i = (y * 128 + x) as usize;
                if !out.depth.covered[i] {
                    continue;
                }
                let p = world_from_view.transform_point3(view.position_vs(x, y, out.depth.value[i]));
                let d = p.z + 2.0;
                if p.y.abs() < 1e-3 && d >= lo && d < hi && p.x.abs() < 3.0 {
                    let e = half_space_visibility(d, radius) as f64;
                    sum += out.ao.value[i] as f64;
                    expect += e;
                    // Each pixel's estimate is a mean of spp Bernoulli(e) draws: variance e(1−e)/spp
                    // for independent draws, an upper bound for the stratified ones.
                    var += e * (1.0 - e) / spp as f64;
                    n += 1;
                }
            }
        }
        assert!(n > 30, "band {lo}..{hi}: {n} pixels");
        let (mean, expected, sigma) = (sum / n as f64, expect / n as f64, var.sqrt() / n as f64);
        assert!((mean - expected).abs() <= 4.0 * sigma + 1e-6, "band {lo}..{hi}: {mean:.4} vs {expected:.4} (σ {sigma:.5}, {n} px)");
    }
}

#[test]
fn fixed_seed_is_deterministic() {
    let scene = builtin("default").unwrap();
    let rs = RayScene::new(&scene.mesh).unwrap();
    let view = View::new(scene.camera.unwrap(), 32, 24);
    let a = rs.render(&view, 8, 1.0, 5, &|_| {}).unwrap().ao;
    let b = rs.render(&view, 8, 1.0, 5, &|_| {}).unwrap().ao;
    assert_eq!(a, b);
}

/// A convex shape alone is unoccluded: nothing lies over its geometric hemisphere. Its smooth
/// normals tilt from its facets' by at most half the angle between facets, α, which puts a
/// share (α − sin α cos α)/π of a cosine-weighted hemisphere below the facet, into the shape
/// itself: under 0.4% for 22.5° facets. At the silhouettes, where a pixel's interpolated normal
/// may face away from the camera though its triangle does not, the side is the triangle's: no
/// pixel is more than 0.1 darker than 1, the closed form, seen head on or from above at a
/// grazing angle.
#[test]
fn silhouettes_of_smooth_convex_shapes_are_not_dark() {
    let shapes = [("sphere", shapes::uv_sphere(Vec3::new(0.0, 0.5, 0.0), 0.5, 16, 8)), ("cylinder", common::smooth_cylinder(0.4, 1.0, 16))];
    for (name, mesh) in shapes {
        let rs = RayScene::new(&mesh).unwrap();
        for eye in [Vec3::new(0.0, 0.5, 3.0), Vec3::new(0.3, 2.8, 1.2)] {
            let cam = Camera { eye, target: Vec3::new(0.0, 0.5, 0.0), up: Vec3::Y, fov_y_deg: 40.0, near: 0.1, far: 10.0 };
            let img = rs.render(&View::new(cam, 96, 96), 64, 0.5, 0, &|_| {}).unwrap().ao;
            let covered: Vec<f32> = (0..96 * 96).filter(|&i| img.covered[i]).map(|i| img.value[i]).collect();
            assert!(covered.len() > 1000, "{name}: the shape fills the view");
            let darkest = covered.iter().copied().fold(1.0f32, f32::min);
            assert!(darkest >= 0.9, "{name} from {eye}: a pixel at {darkest}, where the closed form is 1");
        }
    }
}

/// A point at a right-angled crease of two large planes sees half its hemisphere: 1/2, the wall
/// closed form at d = 0. Along the crease no pixel falls below 0.3 (the pixels nearest the crease
/// lie up to a pixel's footprint from it, so they read at or above 1/2 less the 64 rays' noise).
#[test]
fn a_right_angled_crease_is_half_open() {
    let mut mesh = shapes::quad(Vec3::new(-4.0, 0.0, 4.0), Vec3::new(8.0, 0.0, 0.0), Vec3::new(0.0, 0.0, -8.0));
    mesh.append(&shapes::quad(Vec3::new(-4.0, 0.0, -1.0), Vec3::new(8.0, 0.0, 0.0), Vec3::new(0.0, 4.0, 0.0)));
    let rs = RayScene::new(&mesh).unwrap();
    for eye in [Vec3::new(0.3, 2.0, 4.0), Vec3::new(-2.0, 0.6, 3.0)] {
        let cam = Camera { eye, target: Vec3::new(0.0, 0.0, -1.0), up: Vec3::Y, fov_y_deg: 50.0, near: 0.1, far: 20.0 };
        let view = View::new(cam, 128, 96);
        let img = rs.render(&view, 64, 1.0, 0, &|_| {}).unwrap();
        let (ao, depth) = (&img.ao, &img.depth);
        // Pixels whose surface point lies within 0.02 of the crease line (y = 0, z = −1).
        let world_from_view = view.view_from_world.inverse();
        let mut crease = Vec::new();
        for y in 0..96u32 {
            for x in 0..128u32 {
                let i = (y * 128 + x) as usize;
                if !ao.covered[i] {
                    continue;
                }
                let ray = view.ray_vs(glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
                let p = world_from_view.transform_point3(ray * depth.value[i] / -ray.z);
                if p.y.abs() < 0.02 && (p.z + 1.0).abs() < 0.02 {
                    crease.push(ao.value[i]);
                }
            }
        }
        assert!(crease.len() > 20, "the crease is in view from {eye}: {} pixels", crease.len());
        let darkest = crease.iter().copied().fold(1.0f32, f32::min);
        let mean = crease.iter().sum::<f32>() / crease.len() as f32;
        eprintln!("crease from {eye}: {} pixels, mean {mean:.3}, darkest {darkest:.3}", crease.len());
        assert!(darkest >= 0.3, "a crease pixel at {darkest} from {eye}, where the closed form is 0.5");
    }
}

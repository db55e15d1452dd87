//! The screen-space baselines (SSAO, GTAO, VBAO, VBAO over two layers) against closed forms and
//! the reference, and the halo they are compared on.

mod common;

use glam::Vec3;
use vsao::scene::{builtin, shapes};
use vsao::settings::GtaoConstants;
use vsao::testing::sampling::GOLDEN;
use vsao::testing::screen_space::GTAO_PIXEL_TOO_CLOSE;
use vsao::{Camera, Method, Settings, View};

use common::render_ao as render;

#[test]
fn plane_alone_is_unoccluded() {
    let mut r = common::renderer();
    let mesh = builtin("plane").unwrap().mesh;
    let cam = Camera { eye: Vec3::new(0.5, 3.0, 5.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 45.0, near: 0.5, far: 20.0 };
    let view = View::new(cam, 96, 96);
    let s = Settings { radius: 1.0, ..Settings::paper() };
    for method in [Method::Ssao, Method::Gtao, Method::Vbao, Method::Vbao2Layer] {
        let ao = render(&mut r, &mesh, &view, &s, method);
        let top: Vec<f32> = (0..96 * 96).filter(|&i| ao.covered[i]).map(|i| ao.value[i]).collect();
        let mean = top.iter().sum::<f32>() / top.len() as f32;
        let darker = top.iter().filter(|&&v| v < 0.95).count();
        eprintln!("{}: mean {mean:.4}, {darker} of {} pixels under 0.95", method.name(), top.len());
        // GTAO's 3 slices integrate the plane's visibility only on average over the slice angle.
        assert!(mean > 0.98, "{}: mean visibility {mean} on a plane", method.name());
        if method != Method::Gtao {
            assert!(darker * 100 < top.len(), "{}: {darker} pixels darker than 0.95", method.name());
        }
    }
}

#[test]
fn ssao_follows_the_half_space_closed_form() {
    // The wall is seen face on and is thick: everything behind its front face is solid, which is
    // what SSAO assumes, so SSAO too must reach the closed form with many samples.
    let mut r = common::renderer();
    let s = Settings { radius: 2.0, samples: 256, steps: 8, ..Settings::paper() };
    for common::FloorMean { d, mean, expected, pixels } in common::wall_floor_means(&mut r, &s, Method::Ssao) {
        eprintln!("d = {d}: SSAO {mean:.4}, closed form {expected:.4}");
        // Tolerance: four standard errors of the strip's mean over its binary directions, and 0.02
        // for the depth bias (2% of R, which moves the wall by as much) and pixel-quantized taps.
        let sigma = (expected * (1.0 - expected) / s.samples as f32 / pixels as f32).sqrt();
        assert!((mean - expected).abs() < 4.0 * sigma + 0.02, "d = {d}: SSAO {mean:.4}, closed form {expected:.4}");
    }
}

#[test]
fn gtao_horizon_integral_follows_the_half_space_closed_form() {
    // The horizon integral is exact for a floor and a tall wall (the occluded directions of each
    // slice run from the floor up to the horizon), so with XeGTAO's heuristics off and many slices
    // and steps, GTAO must reach the closed form; with the defaults it must be close.
    let mut r = common::renderer();
    let s = Settings { radius: 2.0, gtao: GtaoConstants::exact(32, 32), ..Settings::paper() };
    for common::FloorMean { d, mean, expected, .. } in common::wall_floor_means(&mut r, &s, Method::Gtao) {
        eprintln!("d = {d}: GTAO (exact) {mean:.4}, closed form {expected:.4}");
        // Stated tolerance: 0.02 (measured 0.0083 at most), for horizon taps rounded to pixel
        // centres.
        assert!((mean - expected).abs() < 0.02, "d = {d}: GTAO {mean:.4}, closed form {expected:.4}");
    }
}

/// GTAO at XeGTAO's tuned defaults (radius × 1.457, a falloff over the outer 61.5%, visibility to
/// the power 2.2) is a different estimate from the cosine-weighted AO, not a noisy one, so no
/// closed form bounds it; it is checked instead against a CPU model of the same computation on the
/// frame's own G-buffer, XeGTAO's `XeGTAO_MainPass` step by step. The two agree to f32 rounding
/// of sin, cos, acos and pow on two processors (measured: every pixel within 0.0002 on lavapipe),
/// but where a sample's offset lies on a rounding boundary and goes to the next pixel on one of
/// them; a half percent of the pixels may do so.
#[test]
fn gtao_at_xegtaos_defaults_is_its_cpu_model() {
    let mut r = common::renderer();
    let c = GtaoConstants::default();
    let s = Settings { radius: 2.0, gtao: c, ..Settings::paper() };
    for (scene, size) in [("wall", 128), ("default", 128)] {
        let scene = builtin(scene).unwrap();
        let view = View::new(scene.camera.unwrap(), size, size);
        let ao = render(&mut r, &scene.mesh, &view, &s, Method::Gtao);
        let depth = r.last_frame().read_depth().unwrap();
        let normals = r.last_frame().read_normals().unwrap();
        let model = gtao_model(&view, &depth.value, &normals, s.radius, s.seed, c);
        let (mut n, mut close, mut sum_gpu, mut sum_model, mut worst) = (0usize, 0usize, 0.0f64, 0.0f64, 0.0f32);
        for ((&got, &want), _) in ao.value.iter().zip(&model).zip(&depth.covered).filter(|(_, &c)| c) {
            let diff = (got - want).abs();
            n += 1;
            close += (diff < 1e-3) as usize;
            worst = worst.max(diff);
            sum_gpu += got as f64;
            sum_model += want as f64;
        }
        let mean_diff = ((sum_gpu - sum_model) / n as f64).abs();
        eprintln!(
            "{}: {close} of {n} pixels within 0.001 of the CPU model, worst {worst:.4}, means {:.5} and {:.5}",
            scene.name,
            sum_gpu / n as f64,
            sum_model / n as f64
        );
        assert!(close * 1000 >= n * 995, "{}: only {close} of {n} pixels within 0.001 of the CPU model", scene.name);
        assert!(mean_diff < 2e-4, "{}: the image's mean is {mean_diff:.5} off the model's", scene.name);
    }
}

/// XeGTAO's main pass on the CPU, as `gtao` in shaders/screen_space.wgsl computes it, over a
/// G-buffer (view depth, 0 on background; view-space normals): visibility a pixel, 1 on background.
fn gtao_model(view: &View, depth: &[f32], normals: &[Vec3], radius: f32, seed: u32, c: GtaoConstants) -> Vec<f32> {
    use glam::Vec2;
    use std::f32::consts::{FRAC_PI_2, PI};
    let (w, h) = (view.width, view.height);
    let tan = view.tan_half_fov();
    let position = |px: Vec2, z: f32| Vec3::new((2.0 * px.x / w as f32 - 1.0) * tan.x, (1.0 - 2.0 * px.y / h as f32) * tan.y, -1.0) * z;
    let depth_at = |q: Vec2| {
        if q.x < 0.0 || q.y < 0.0 || q.x >= w as f32 || q.y >= h as f32 {
            return 0.0;
        }
        depth[(q.y as u32 * w + q.x as u32) as usize]
    };
    let effect_radius = radius * c.radius_multiplier;
    // One side's horizon cosine after the sample at `q`, with XeGTAO's falloff.
    let horizon = |p: Vec3, view_vec: Vec3, q: Vec2, low: f32, horizon_cos: f32| {
        let z = depth_at(q);
        if z <= 0.0 {
            return horizon_cos;
        }
        let delta = position(q.floor() + 0.5, z) - p;
        let dist = delta.length();
        if dist <= 0.0 {
            return horizon_cos;
        }
        let falloff_range = c.falloff_range * effect_radius;
        let falloff_from = effect_radius * (1.0 - c.falloff_range);
        let falloff_base = Vec3::new(delta.x, delta.y, delta.z * (1.0 + c.thin_occluder_compensation)).length();
        let mut weight = if falloff_base <= effect_radius { 1.0 } else { 0.0 };
        if falloff_range > 0.0 {
            weight = ((falloff_from - falloff_base) / falloff_range + 1.0).clamp(0.0, 1.0);
        }
        let cos_h = low + (delta.dot(view_vec) / dist - low) * weight;
        horizon_cos.max(cos_h)
    };
    let mut out = vec![1.0; depth.len()];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let d = depth[i];
            if d <= 0.0 {
                continue;
            }
            let centre = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let p = position(centre, d * 0.99999);
            let n = normals[i].normalize();
            let view_vec = (-p).normalize();
            let pixel_size = 2.0 * tan.x / w as f32 * d;
            let noise = vsao::testing::sampling::gpu_pixel_jitter(x, y, seed);
            let radius_px = effect_radius / pixel_size;
            if radius_px < GTAO_PIXEL_TOO_CLOSE {
                continue;
            }
            let mut visibility = ((10.0 - radius_px) / 100.0).clamp(0.0, 1.0) * 0.5;
            let min_s = GTAO_PIXEL_TOO_CLOSE / radius_px;
            for slice in 0..c.slices {
                let phi = (slice as f32 + noise.x) / c.slices as f32 * PI;
                let direction = Vec3::new(phi.cos(), phi.sin(), 0.0);
                let ortho = (direction - direction.dot(view_vec) * view_vec).normalize();
                let axis = ortho.cross(view_vec).normalize();
                let projected = n - axis * n.dot(axis);
                let mut projected_length = projected.length();
                let cos_norm = (projected.dot(view_vec) / projected_length.max(1e-6)).clamp(0.0, 1.0);
                let gamma = ortho.dot(projected).signum() * cos_norm.acos();
                let omega = Vec2::new(phi.cos(), -phi.sin()) * radius_px;
                let (low0, low1) = ((gamma + FRAC_PI_2).cos(), (gamma - FRAC_PI_2).cos());
                let (mut cos0, mut cos1) = (low0, low1);
                for step in 0..c.steps {
                    let step_noise = (noise.y + (slice + step * c.steps) as f32 * GOLDEN).fract();
                    let s = ((step as f32 + step_noise) / c.steps as f32).powf(c.sample_distribution_power) + min_s;
                    // WGSL's round() takes ties to even.
                    let offset = Vec2::new((s * omega.x).round_ties_even(), (s * omega.y).round_ties_even());
                    cos0 = horizon(p, view_vec, centre + offset, low0, cos0);
                    cos1 = horizon(p, view_vec, centre - offset, low1, cos1);
                }
                projected_length += (1.0 - projected_length) * 0.05;
                let h0 = gamma + (-cos1.clamp(-1.0, 1.0).acos() - gamma).clamp(-FRAC_PI_2, FRAC_PI_2);
                let h1 = gamma + (cos0.clamp(-1.0, 1.0).acos() - gamma).clamp(-FRAC_PI_2, FRAC_PI_2);
                let arc = |h: f32| (cos_norm + 2.0 * h * gamma.sin() - (2.0 * h - gamma).cos()) / 4.0;
                visibility += projected_length * (arc(h0) + arc(h1));
            }
            visibility /= c.slices as f32;
            out[i] = visibility.clamp(0.0, 1.0).powf(c.final_value_power).max(0.03);
        }
    }
    out
}

#[test]
fn bad_gtao_constants_are_refused() {
    let mut r = common::renderer();
    let scene = builtin("default").unwrap();
    let geometry = vsao::SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
    let view = View::new(scene.camera.unwrap(), 16, 16);
    for c in [GtaoConstants { slices: 0, ..Default::default() }, GtaoConstants { falloff_range: f32::NAN, ..Default::default() }] {
        let s = Settings { gtao: c, ..Settings::paper() };
        let e = r.render(&vsao::FrameInput::new(&geometry, &view, &s, Method::Gtao)).unwrap_err();
        assert!(matches!(e, vsao::Error::Setting(_)), "{e}");
    }
}

#[test]
fn a_wall_far_behind_a_pillar_stays_unoccluded() {
    // A pillar 2R and more in front of a wall: no point of the wall is within R of it, so the
    // wall's true visibility is 1. Wall pixels beside the pillar's silhouette have step points
    // that project onto the pillar; VSAO finds those voxels empty, and SSAO's range check (depth
    // difference < R) rejects the pillar. Without the check SSAO would draw a halo here.
    let mut r = common::renderer();
    let mut mesh = shapes::cuboid(Vec3::new(-4.0, -3.0, -1.0), Vec3::new(4.0, 3.0, 0.0));
    mesh.append(&shapes::cuboid(Vec3::new(-0.3, -3.0, 2.0), Vec3::new(0.3, 3.0, 2.6)));
    let cam = Camera { eye: Vec3::new(0.0, 0.0, 8.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 40.0, near: 0.5, far: 20.0 };
    let view = View::new(cam, 128, 128);
    let s = Settings { radius: 0.6, samples: 64, ..Settings::paper() };
    for method in [Method::VsaoFull, Method::Ssao] {
        let ao = render(&mut r, &mesh, &view, &s, method);
        let depth = r.last_frame().read_depth().unwrap();
        let wall: Vec<f32> = (0..128 * 128).filter(|&i| (depth.value[i] - 8.0).abs() < 1e-3).map(|i| ao.value[i]).collect();
        let mean = wall.iter().sum::<f32>() / wall.len() as f32;
        eprintln!("{}: wall mean {mean:.4} over {} pixels", method.name(), wall.len());
        assert!(mean > 0.99, "{}: wall behind a far pillar has mean visibility {mean}", method.name());
    }
}

#[test]
fn vbao_follows_the_half_space_closed_form() {
    // The wall is thick and tall: with a thickness beyond R every depth sample of it occludes to
    // the horizon, as the true wall does, so with many slices and samples VBAO's cosine-weighted
    // sector integral must reach the closed form (measured within 0.006); with the defaults (4 × 4)
    // its sparse samples miss part of the wall.
    let mut r = common::renderer();
    let vbao = vsao::settings::VbaoConstants { slices: 32, steps: 32 };
    let s = Settings { radius: 2.0, thickness: Some(100.0), vbao, ..Settings::paper() };
    // Two layers: the wall's back is nearer than the gap (the thickness) behind its front, so
    // there is no second layer in front of the floor, and the same closed form holds.
    for method in [Method::Vbao, Method::Vbao2Layer] {
        for common::FloorMean { d, mean, expected, .. } in common::wall_floor_means(&mut r, &s, method) {
            eprintln!("d = {d}: {} (32 × 32) {mean:.4}, closed form {expected:.4}", method.name());
            // Stated tolerance: 0.02, for the 32 sectors (π/32 of the slice each) and pixel-quantized taps.
            assert!((mean - expected).abs() < 0.02, "d = {d}: {} {mean:.4}, closed form {expected:.4}", method.name());
        }
    }
    assert!(Settings { vbao: vsao::settings::VbaoConstants { slices: 0, steps: 4 }, ..s }.validate().is_err());
}

/// Wall pixels (view depth 8) beside the thin pillar, within R of it sideways.
fn wall_beside_pillar(view: &View, depth: &vsao::image_io::AoImage) -> Vec<usize> {
    (0..128 * 128)
        .filter(|&i| {
            let (x, y) = ((i % 128) as u32, (i / 128) as u32);
            let p = view.position_vs(x, y, depth.value[i]);
            (depth.value[i] - 8.0).abs() < 1e-3 && (0.3..1.3).contains(&p.x.abs()) && p.y.abs() < 2.0
        })
        .collect()
}

#[test]
fn thin_pillar_near_a_wall_darkens_ssao_beyond_the_reference() {
    // A thin pillar 0.55R in front of a wall: SSAO takes everything behind the pillar's face as
    // solid, so wall pixels beside the pillar see step points "inside" a pillar that is really
    // 0.25 thick, and darken more than the true occlusion. VSAO sees the pillar's back face. Its
    // steps (R/8) are shorter than the pillar is thick, so its rays do not step over the pillar.
    let mut r = common::renderer();
    let mut mesh = shapes::cuboid(Vec3::new(-4.0, -3.0, -1.0), Vec3::new(4.0, 3.0, 0.0));
    mesh.append(&shapes::cuboid(Vec3::new(-0.3, -3.0, 0.55), Vec3::new(0.3, 3.0, 0.8)));
    let cam = Camera { eye: Vec3::new(0.0, 0.0, 8.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 40.0, near: 0.5, far: 20.0 };
    let view = View::new(cam, 128, 128);
    let s = Settings { radius: 1.0, samples: 64, steps: 8, ..Settings::paper() };
    let rs = vsao::reference::RayScene::new(&mesh).unwrap();
    let reference = rs.render(&view, 256, s.radius, 1, &|_| {}).unwrap().ao;
    let mut bias = Vec::new();
    for method in [Method::VsaoFull, Method::Ssao] {
        let ao = render(&mut r, &mesh, &view, &s, method);
        let band = wall_beside_pillar(&view, &r.last_frame().read_depth().unwrap());
        assert!(band.len() > 500, "only {} wall pixels beside the pillar", band.len());
        let b = band.iter().map(|&i| ao.value[i] - reference.value[i]).sum::<f32>() / band.len() as f32;
        eprintln!("{}: mean(AO - reference) beside the pillar {b:+.4} over {} pixels", method.name(), band.len());
        bias.push(b);
    }
    // Stated tolerances: VSAO within 0.02 of the reference on average; SSAO darker by over 0.03.
    assert!(bias[0].abs() < 0.02, "vsao is off the reference by {} beside the pillar", bias[0]);
    // And at the default settings (multiresolution, 12 directions traversed exactly, denoised,
    // a guard band): the same 0.02, plus four standard errors of the band's mean over its binary
    // directions (each pixel's σ at most sqrt(v(1 − v)/12)).
    let d = Settings { radius: 1.0, ..Settings::default() };
    let ao = render(&mut r, &mesh, &view, &d, Method::Vsao);
    let band = wall_beside_pillar(&view, &r.last_frame().read_depth().unwrap());
    let n = band.len() as f32;
    let b = band.iter().map(|&i| ao.value[i] - reference.value[i]).sum::<f32>() / n;
    let var: f32 = band.iter().map(|&i| reference.value[i] * (1.0 - reference.value[i]) / d.samples as f32).sum();
    let tolerance = 0.02 + 4.0 * var.sqrt() / n;
    eprintln!("vsao at the defaults: mean(AO - reference) beside the pillar {b:+.4} (tolerance {tolerance:.4})");
    assert!(b.abs() < tolerance, "vsao at the defaults is off the reference by {b:+.4} beside the pillar");
    assert!(bias[1] < -0.03, "ssao is not darker than the reference beside a thin pillar: {}", bias[1]);
    // VBAO with the pillar's true thickness (0.25) and many samples sees what is behind it, as VSAO
    // does: within 0.03 of the reference, against SSAO's darkening (measured +0.023: a sector is
    // marked only when the pillar covers its centre, so the thin pillar's edges count open).
    let sv = Settings { thickness: Some(0.25), vbao: vsao::settings::VbaoConstants { slices: 16, steps: 16 }, ..s };
    let ao = render(&mut r, &mesh, &view, &sv, Method::Vbao);
    let band = wall_beside_pillar(&view, &r.last_frame().read_depth().unwrap());
    let b = band.iter().map(|&i| ao.value[i] - reference.value[i]).sum::<f32>() / band.len() as f32;
    eprintln!("vbao (16 × 16, thickness 0.25): mean(AO - reference) beside the pillar {b:+.4}");
    assert!(b.abs() < 0.03, "vbao is off the reference by {b} beside the pillar");
    // Over two layers the pillar's back face is the second layer where the pillar is seen, and
    // it too is extruded by the thickness, into the empty space between pillar and wall: darker
    // than the reference (measured −0.041), but less wrong than SSAO, which takes all of that
    // space as solid.
    let ao = render(&mut r, &mesh, &view, &sv, Method::Vbao2Layer);
    let b2 = band.iter().map(|&i| ao.value[i] - reference.value[i]).sum::<f32>() / band.len() as f32;
    eprintln!("vbao-2layer (16 × 16, thickness 0.25): mean(AO - reference) beside the pillar {b2:+.4}");
    assert!(b2 < 0.0 && b2.abs() < 0.75 * bias[1].abs(), "vbao-2layer beside the pillar {b2:+.4}, ssao {:+.4}", bias[1]);
}

#[test]
fn a_hidden_occluder_is_seen_by_the_second_layer() {
    // A box on the floor, and floor points beside it that it occludes (R = 1). A plate near the
    // camera, over 2 from the floor points, hides the box's whole projection but not the points.
    // The depth buffer holds the plate where the box is: one-layer VBAO finds no occluder there;
    // the second layer (the nearest surface a gap behind the plate) is the box, and VBAO over two
    // layers sees it. The voxels hold the box behind the plate too.
    let mut r = common::renderer();
    let mut visible = shapes::cuboid(Vec3::new(-4.0, -0.2, -4.0), Vec3::new(4.0, 0.0, 4.0));
    visible.append(&shapes::cuboid(Vec3::new(0.3, 0.01, -0.5), Vec3::new(1.0, 1.0, 0.5)));
    let mut mesh = visible.clone();
    mesh.append(&shapes::cuboid(Vec3::new(0.13, 0.88, 2.95), Vec3::new(0.6, 1.58, 3.0)));
    let cam = Camera { eye: Vec3::new(0.0, 2.0, 6.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 40.0, near: 0.5, far: 20.0 };
    let (w, h) = (160u32, 160u32);
    let view = View::new(cam, w, h);
    let vbao = vsao::settings::VbaoConstants { slices: 16, steps: 16 };
    let s = Settings { radius: 1.0, samples: 64, denoise: 0, guard_band: Some(0.0), vbao, ..Settings::default() };
    let rs = vsao::reference::RayScene::new(&mesh).unwrap();
    let reference = rs.render(&view, 256, s.radius, 1, &|_| {}).unwrap().ao;
    // The plate is over 2 from the region, beyond R: the reference is the same without it.
    let mut off = Vec::new();
    for (method, m) in [(Method::Vbao, &mesh), (Method::Vbao2Layer, &mesh), (Method::Vbao, &visible), (Method::VsaoFull, &mesh)] {
        let ao = render(&mut r, m, &view, &s, method);
        let depth = r.last_frame().read_depth().unwrap();
        let world_from_view = view.view_from_world.inverse();
        // Floor points 0.1 to 0.65 from the box's face, beside it.
        let region: Vec<usize> = (0..(w * h) as usize)
            .filter(|&i| {
                let p = world_from_view.transform_point3(view.position_vs(i as u32 % w, i as u32 / w, depth.value[i]));
                depth.covered[i] && p.y.abs() < 1e-3 && (-0.35..0.2).contains(&p.x) && p.z.abs() < 0.45
            })
            .collect();
        assert!(region.len() > 100, "{} floor pixels beside the box", region.len());
        let bias = region.iter().map(|&i| ao.value[i] - reference.value[i]).sum::<f32>() / region.len() as f32;
        let want = region.iter().map(|&i| reference.value[i]).sum::<f32>() / region.len() as f32;
        eprintln!("{}: mean(AO − reference) {bias:+.4} over {} pixels (reference {want:.4})", method.name(), region.len());
        assert!(want < 0.85, "the box occludes the region in the reference ({want:.4})");
        off.push(bias);
    }
    // VBAO's own error with the box in view (its thickness R/4 makes the box thin): the second
    // layer, with the box hidden, must find it as well as the first finds it in view, and one
    // layer must miss it.
    eprintln!("vbao with the plate removed: {:+.4}", off[2]);
    assert!(off[0] > off[2] + 0.05, "one layer misses the hidden box: {:+.4} against {:+.4} in view", off[0], off[2]);
    assert!((off[1] - off[2]).abs() < 0.02, "two layers see it as one sees it in view: {:+.4} against {:+.4}", off[1], off[2]);
    assert!(off[3].abs() < 0.03, "the voxels see it: {:+.4}", off[3]);
}

#[test]
fn fixed_seed_gives_the_same_image() {
    let mut r = common::renderer();
    let scene = builtin("default").unwrap();
    let view = View::new(scene.camera.unwrap(), 64, 48);
    let s = Settings { radius: 1.0, samples: 8, ..Settings::paper() };
    for method in [Method::Ssao, Method::Gtao] {
        let a = render(&mut r, &scene.mesh, &view, &s, method);
        let b = render(&mut r, &scene.mesh, &view, &s, method);
        assert_eq!(a, b, "{}", method.name());
        let c = render(&mut r, &scene.mesh, &view, &Settings { seed: 7, ..s }, method);
        assert_ne!(a.value, c.value, "{}: the seed must change the sample pattern", method.name());
    }
}

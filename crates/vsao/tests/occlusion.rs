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
    if !r.context().has_depth_clip_control() {
        eprintln!("skipped: the adapter lacks DEPTH_CLIP_CONTROL, so the front wall is not voxelized");
        return;
    }
    for estimator in [Estimator::Visibility, Estimator::Area] {
        // From any point of the cavity every direction enters a wall within 1.5.
        let s = Settings { radius: 2.0, estimator, ..Settings::paper() };
        let ao = render(&mut r, &mesh, &view, &s);
        let depth = r.last_frame().read_depth().unwrap();
        let mut checked = 0;
        for y in 0..64 {
            for x in 0..64 {
                // Pixels that see the middle of the cavity's far wall, at z = −0.6 (view depth
                // 5.6). Nearer its edges, samples into the side walls leave the screen.
                let p_ws = cam.eye + view.position_vs(x, y, depth.at(x, y));
                let middle = (p_ws.x - cam.eye.x).abs() < 0.45 && (p_ws.y - cam.eye.y).abs() < 0.45;
                if depth.is_covered(x, y) && (depth.at(x, y) - 5.6).abs() < 1e-3 && middle {
                    // Every direction's point at R lies in a wall, so every direction is blocked:
                    // visibility is exactly 0, for the area estimator too (it counts a hit less
                    // than fully only where the voxel straddles the tangent plane, and none of
                    // these hits does).
                    let v = ao.at(x, y);
                    assert_eq!(v, 0.0, "{estimator:?}: visibility {v} at {x},{y} inside a closed box");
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
        // Tolerance: four standard errors of the strip's mean over its binary directions, and 0.01
        // for the voxels: the wall's face is placed to half a bin (the 12-deep range in 512 bins,
        // about 1% of R), and the AO's slope in d/R is under 1.
        let sigma = (expected * (1.0 - expected) / s.samples as f32 / n as f32).sqrt();
        let tolerance = 4.0 * sigma + 0.01;
        assert!((mean - expected).abs() < tolerance, "d = {d}: VSAO {mean:.4}, closed form {expected:.4} over {n} pixels");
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
    let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
    r.render(&vsao::FrameInput::new(&geometry, &view, &s, Method::VsaoFull)).unwrap();
    let own = r.last_frame().read_ao().unwrap();
    // "The engine's" G-buffer: drawn by a separate renderer on the same device into its textures.
    let mut engine = Renderer::new(r.context().clone()).unwrap();
    let gbuffer = vsao::testing::gbuffer::GBuffer::new(r.context(), 64, 48);
    engine.render(&vsao::FrameInput::new(&geometry, &view, &s, Method::VsaoFull)).unwrap();
    let mut enc = r.context().device.create_command_encoder(&Default::default());
    let (theirs_depth, theirs_normal) = engine.last_frame().gbuffer_textures().unwrap();
    enc.copy_texture_to_texture(theirs_depth.as_image_copy(), gbuffer.depth_vs.as_image_copy(), theirs_depth.size());
    enc.copy_texture_to_texture(theirs_normal.as_image_copy(), gbuffer.normal_vs.as_image_copy(), theirs_normal.size());
    r.context().queue.submit([enc.finish()]);
    r.render(&vsao::FrameInput::new(&geometry, &view, &s, Method::VsaoFull).with_gbuffer(&gbuffer.depth_vs, &gbuffer.normal_vs)).unwrap();
    assert_eq!(r.last_frame().read_ao().unwrap(), own);
    // The same textures again: their bind groups and the fit's buffer are kept. A blocking frame
    // reads back the fitted bin range and, where the adapter has them, the timestamps, each
    // through a staging buffer; that is all it creates.
    let fit = Settings { depth_range: vsao::settings::DepthRange::FitView, ..s };
    r.render(&vsao::FrameInput::new(&geometry, &view, &fit, Method::VsaoFull).with_gbuffer(&gbuffer.depth_vs, &gbuffer.normal_vs)).unwrap();
    let (buffers, textures) = r.context().created();
    r.render(&vsao::FrameInput::new(&geometry, &view, &fit, Method::VsaoFull).with_gbuffer(&gbuffer.depth_vs, &gbuffer.normal_vs)).unwrap();
    let readbacks = 1 + r.context().has_timestamps() as u64;
    assert_eq!(r.context().created(), (buffers + readbacks, textures), "a frame over the same G-buffer creates only its read-backs");
    // At the defaults, whose exact traversal reads the geometric normals, with the caller's
    // geometric normals too: the same image again. The tilted top of a cube makes them differ
    // from the shading normals.
    let cube = SceneGeometry::upload(r.context(), &cube_with_tilted_top(30.0)).unwrap();
    let above = view_of_the_cubes_top(64, 48);
    let d = Settings { radius: 2.0, ..Settings::default() };
    r.render(&vsao::FrameInput::new(&cube, &above, &d, Method::VsaoFull)).unwrap();
    let own = r.last_frame().read_ao().unwrap();
    engine.render(&vsao::FrameInput::new(&cube, &above, &d, Method::VsaoFull)).unwrap();
    let (theirs_depth, theirs_normal) = engine.last_frame().gbuffer_textures().unwrap();
    let theirs_geometric = engine.last_frame().geometric_normal_texture().unwrap();
    let geometric = vsao::testing::gbuffer::GBuffer::new(r.context(), 64, 48).geometric_normal_vs;
    let mut enc = r.context().device.create_command_encoder(&Default::default());
    enc.copy_texture_to_texture(theirs_depth.as_image_copy(), gbuffer.depth_vs.as_image_copy(), theirs_depth.size());
    enc.copy_texture_to_texture(theirs_normal.as_image_copy(), gbuffer.normal_vs.as_image_copy(), theirs_normal.size());
    enc.copy_texture_to_texture(theirs_geometric.as_image_copy(), geometric.as_image_copy(), theirs_geometric.size());
    r.context().queue.submit([enc.finish()]);
    let input = vsao::FrameInput::new(&cube, &above, &d, Method::VsaoFull);
    r.render(&input.with_gbuffer_and_geometric_normals(&gbuffer.depth_vs, &gbuffer.normal_vs, &geometric)).unwrap();
    assert_eq!(r.last_frame().read_ao().unwrap(), own);
    // Without them the shading normals stand in, for the plane of the solid too: the tilted top's
    // mean moves away from the closed form (0.933, `directions_below_the_triangle_…`).
    r.render(&input.with_gbuffer(&gbuffer.depth_vs, &gbuffer.normal_vs)).unwrap();
    let without = r.last_frame().read_ao().unwrap();
    assert_ne!(without, own, "the geometric normals must reach the occlusion pass");
    // A G-buffer of the wrong size is refused with a clear error.
    let small = vsao::testing::gbuffer::GBuffer::new(r.context(), 32, 32);
    let err = r
        .render(&vsao::FrameInput::new(&geometry, &view, &s, Method::VsaoFull).with_gbuffer(&small.depth_vs, &small.normal_vs))
        .unwrap_err();
    assert!(err.to_string().contains("expected R32Float 64x48"), "{err}");
}

/// The closed form at the defaults (exact traversal, 12 directions, two denoise passes, the guard
/// band), noise included. The tolerance is 0.02 in every distance bin for vsao-full, the traversal
/// itself; the noise part of it is bounded from the number of directions averaged: at most
/// sqrt(v(1−v)/N) for N independent binary directions (the R2-rotated directions of neighbouring
/// pixels are better spread than independent ones, and the denoiser only reweights the same
/// estimates), and 3σ must leave at least half the tolerance to the grid's own error.
///
/// Multiresolution (vsao) adds its upsampling's error: the flat floor beside the wall carries no
/// curvature or depth edge, so it is upsampled from 8-pixel texels, from the smooth side only, since
/// its refined neighbours at the crease are not valid parents. Measured at d = R/8: +0.014 to +0.022
/// depending on where the texels fall (the guard band's margin moves them). Its tolerance is 0.03.
#[test]
fn floor_beside_a_wall_follows_the_closed_form_at_the_defaults() {
    let mut r = common::renderer();
    let seeds = 10;
    for method in [Method::Vsao, Method::VsaoFull] {
        let mut sums: Vec<(f32, f32, f32, usize)> = Vec::new();
        for seed in 0..seeds {
            let s = Settings { radius: 2.0, seed, ..Settings::default() };
            for (k, m) in common::wall_floor_means_within(&mut r, &s, method, 0.06).into_iter().enumerate() {
                if sums.len() <= k {
                    sums.push((m.d, 0.0, m.expected, 0));
                }
                sums[k].1 += m.mean * m.pixels as f32;
                sums[k].3 += m.pixels;
            }
        }
        for (d, sum, expected, pixels) in sums {
            let mean = sum / pixels as f32;
            let directions = pixels as f32 * Settings::default().samples as f32;
            let sigma = (expected * (1.0 - expected) / directions).sqrt();
            eprintln!("{}: d = {d}: {mean:.4} against {expected:.4} (3σ noise {:.4}, {pixels} pixel-frames)", method.name(), 3.0 * sigma);
            assert!(3.0 * sigma < 0.01, "too few directions to test d = {d} to 0.02: 3σ = {}", 3.0 * sigma);
            let tolerance = if method == Method::VsaoFull { 0.02 } else { 0.03 };
            assert!((mean - expected).abs() < tolerance, "{}: d = {d}: {mean:.4}, closed form {expected:.4}", method.name());
        }
    }
}

/// The floor under a thin slab hovering at R/3. The paper's two point steps at R/2 and R step
/// over a 0.02-thick slab and see almost nothing; the exact traversal must find it, within 0.03
/// of the reference. The camera stands in the gap outside the slab's edge: the floor under the
/// slab and the slab's underside are both seen, and everything a direction from the floor can
/// reach lies on screen. The slab's underside is seen at a grazing angle, where a pixel's
/// footprint is long in depth; the voxels, sampled on pixel-centre rays, hold the slab only where
/// that footprint is shorter than the slab's depth along a ray. Hence the narrow field of view:
/// at 70° and 256 pixels the exact traversal measured 0.154 against the reference's 0.123, at 48°
/// 0.127 against 0.124.
#[test]
fn a_thin_slab_hovering_over_the_floor_darkens_it() {
    let mut r = common::renderer();
    let radius = 1.5;
    let h = radius / 3.0;
    let mut mesh = vsao::scene::shapes::cuboid(Vec3::new(-5.0, -0.3, -5.0), Vec3::new(5.0, 0.0, 5.0));
    mesh.append(&vsao::scene::shapes::cuboid(Vec3::new(-1.5, h, -1.5), Vec3::new(1.5, h + 0.02, 1.5)));
    let cam = common::camera(Vec3::new(0.0, 0.3, 2.6), Vec3::new(0.0, 0.2, 0.0), 48.0, 0.2, 20.0);
    let (w, h_px) = (256, 192);
    let view = View::new(cam, w, h_px);
    let rs = vsao::reference::RayScene::new(&mesh).unwrap();
    let reference = rs.render(&view, 256, radius, 1, &|_| {}).unwrap().ao;
    let mut means = Vec::new();
    for (name, s) in [("exact", Settings { radius, ..Settings::default() }), ("paper", Settings { radius, ..Settings::paper() })] {
        let ao = render(&mut r, &mesh, &view, &s);
        let depth = r.last_frame().read_depth().unwrap();
        let world_from_view = view.view_from_world.inverse();
        let (mut sum, mut sum_ref, mut n) = (0.0, 0.0, 0);
        for y in 0..h_px {
            for x in 0..w {
                let i = (y * w + x) as usize;
                if !depth.covered[i] {
                    continue;
                }
                let p = world_from_view.transform_point3(view.position_vs(x, y, depth.value[i]));
                // The middle of the floor under the slab.
                if p.y.abs() < 1e-3 && p.x.abs() < 0.6 && p.z.abs() < 0.6 {
                    sum += ao.value[i];
                    sum_ref += reference.value[i];
                    n += 1;
                }
            }
        }
        assert!(n > 100, "only {n} floor pixels under the slab");
        let (mean, mean_ref) = (sum / n as f32, sum_ref / n as f32);
        eprintln!("{name}: {mean:.4} under the slab, reference {mean_ref:.4}, {n} pixels");
        means.push((mean, mean_ref));
    }
    let (exact, reference_mean) = means[0];
    assert!(reference_mean < 0.5, "the slab must darken the floor in the reference: {reference_mean}");
    assert!((exact - reference_mean).abs() < 0.03, "exact traversal {exact:.4} against the reference {reference_mean:.4}");
    assert!(means[1].0 - reference_mean > 0.2, "point stepping was expected to miss the slab: {:.4}", means[1].0);
}

/// A concave crease stays dark and a lone plane stays exactly open under the exact traversal:
/// the surface's own solid is never an occluder, a neighbouring surface always is.
#[test]
fn exact_traversal_keeps_planes_open_and_creases_dark() {
    let mut r = common::renderer();
    let plane = builtin("plane").unwrap().mesh;
    let cam = Camera { eye: Vec3::new(0.5, 3.0, 5.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 45.0, near: 0.5, far: 20.0 };
    let view = View::new(cam, 96, 96);
    let s = Settings { radius: 1.0, denoise: 0, ..Settings::default() };
    let ao = render(&mut r, &plane, &view, &s);
    let top: Vec<f32> = (0..96 * 96).filter(|&i| ao.covered[i]).map(|i| ao.value[i]).collect();
    let open = top.iter().filter(|&&v| v == 1.0).count();
    // The slab's far edge (its side faces) is the only geometry above any pixel's horizon.
    assert!(open * 100 >= top.len() * 99, "{open} of {} plane pixels exactly open", top.len());
    // The floor right at the wall (d within 0.05 of it, R = 2) has visibility just over one half.
    // 256 directions and no denoiser, so that the tolerance below, from the sample count, is tight.
    let s = Settings { radius: 2.0, samples: 256, denoise: 0, ..Settings::default() };
    let scene = builtin("wall").unwrap();
    let view = View::new(scene.camera.unwrap(), 192, 192);
    let ao = render(&mut r, &scene.mesh, &view, &s);
    let depth = r.last_frame().read_depth().unwrap();
    let world_from_view = view.view_from_world.inverse();
    let crease: Vec<f32> = (0..192 * 192)
        .filter(|&i| depth.covered[i])
        .filter(|&i| {
            let p = world_from_view.transform_point3(view.position_vs(i as u32 % 192, i as u32 / 192, depth.value[i]));
            p.y.abs() < 1e-3 && p.z < -1.95 && p.x.abs() < 2.0
        })
        .map(|i| ao.value[i])
        .collect();
    assert!(crease.len() > 20);
    let mean = crease.iter().sum::<f32>() / crease.len() as f32;
    // The strip's mean over d ∈ [0, 0.05] is the closed form at its middle (it is linear there,
    // slope 2/π per unit of d/R). Tolerance: four standard errors of the mean of the strip's
    // binary directions, and 0.01 for the wall's face placed to half a pixel (0.02 in d, which
    // moves the visibility by 0.006).
    let expected = common::half_space_visibility(0.025, 2.0);
    let sigma = (expected * (1.0 - expected) / (s.samples as usize * crease.len()) as f32).sqrt();
    eprintln!("the crease: {mean:.4} against {expected:.4} over {} pixels, tolerance {:.4}", crease.len(), 4.0 * sigma + 0.01);
    assert!((mean - expected).abs() < 4.0 * sigma + 0.01, "the crease: {mean:.4} against {expected:.4}");
}

/// Grids too large for one binding are split into 128-bin slabs, and the column pyramid shares
/// the grid's buffer only when both fit one binding; small tests force each shape and must get the
/// same image bit for bit.
#[test]
fn every_grid_shape_gives_the_same_image() {
    let mut r = common::renderer();
    let scene = builtin("default").unwrap();
    let view = View::new(scene.camera.unwrap(), 64, 48);
    for s in [Settings { radius: 1.5, ..Settings::default() }, Settings { radius: 1.5, ..Settings::paper() }] {
        let wide = view.with_guard_band(r.guard_band(&view, &scene.mesh.bounds(), &s, vsao::Method::Vsao)).0;
        let grid_bytes = vsao::testing::voxelize::VoxelLayout::new(wide.width, wide.height, s.bins).slab_bytes();
        // Grid and pyramid in one buffer; the grid alone in one; the grid in slabs.
        let mut images = Vec::new();
        for (bytes, shape) in [
            (vsao::testing::voxelize::SINGLE_BINDING_BYTES, (1, true)),
            (grid_bytes, (1, false)),
            (0, ((s.bins / 32).min(vsao::testing::voxelize::MAX_SLABS), false)),
        ] {
            vsao::testing::set_single_binding_bytes(&mut r, bytes);
            images.push(render(&mut r, &scene.mesh, &view, &s));
            let g = r.last_frame().grid_shape().unwrap();
            assert_eq!((g.slabs, g.pyramid_in_grid), shape, "{bytes} bytes a binding");
        }
        assert_eq!(images[0], images[1], "{:?}: the pyramid in the grid's buffer or its own", s.traversal);
        assert_eq!(images[0], images[2], "{:?}: the grid in one buffer or in slabs", s.traversal);
    }
}

/// The guard band: a tall wall just beyond the image's left edge darkens the floor beside it on
/// screen, as in the reference, which sees the whole scene; without the band (and without the
/// world grid, which would hold the wall too) those directions leave the screen and count as
/// open. The image keeps its size and its pixels' rays.
#[test]
fn the_guard_band_lets_a_wall_just_off_screen_occlude() {
    let mut r = common::renderer();
    let radius = 1.5;
    let mut mesh = vsao::scene::shapes::cuboid(Vec3::new(-6.0, -0.3, -6.0), Vec3::new(6.0, 0.0, 6.0));
    // The wall's face at x = −2.0; the camera looks straight down from 8 at x ∈ [−1.99, 1.99], so
    // the wall is just off screen, and a 25% band (x to ±0.375 of the depth) holds its face up to
    // a height of 2.7, above any direction's reach of R.
    mesh.append(&vsao::scene::shapes::cuboid(Vec3::new(-3.0, 0.01, -6.0), Vec3::new(-2.0, 4.0, 6.0)));
    let cam = Camera { eye: Vec3::new(0.0, 8.0, 0.0), target: Vec3::ZERO, up: -Vec3::Z, fov_y_deg: 28.0, near: 0.5, far: 12.0 };
    let (w, h) = (96, 96);
    let view = View::new(cam, w, h);
    let rs = vsao::reference::RayScene::new(&mesh).unwrap();
    let reference = rs.render(&view, 256, radius, 1, &|_| {}).unwrap().ao;
    let mut means = Vec::new();
    let mut depths = Vec::new();
    for guard_band in [0.0, 0.25] {
        let s = Settings { radius, guard_band: Some(guard_band), world_grid: false, ..Settings::default() };
        let ao = render(&mut r, &mesh, &view, &s);
        assert_eq!((ao.width, ao.height), (w, h), "the image keeps its size");
        let depth = r.last_frame().read_depth().unwrap();
        // The left tenth of the image: the floor within 0.41 of the wall.
        let left: Vec<usize> = (0..h).flat_map(|y| (0..w / 10).map(move |x| (y * w + x) as usize)).filter(|&i| depth.covered[i]).collect();
        assert!(left.len() > 500);
        let mean = |img: &vsao::image_io::AoImage| left.iter().map(|&i| img.value[i]).sum::<f32>() / left.len() as f32;
        eprintln!("guard band {guard_band}: {:.4} at the left edge, reference {:.4}", mean(&ao), mean(&reference));
        means.push((mean(&ao), mean(&reference)));
        depths.push(depth);
    }
    let (without, with, reference) = (means[0].0, means[1].0, means[0].1);
    assert!(without - reference > 0.1, "without a guard band the off-screen wall was expected to be missed: {without:.4}");
    assert!((with - reference).abs() < 0.03, "with the guard band {with:.4}, reference {reference:.4}");
    // The same rays: the guard-banded frame's depth, cropped, is the plain frame's.
    for (a, b) in depths[0].value.iter().zip(&depths[1].value) {
        assert!((a - b).abs() <= 1e-5 * a.abs().max(1.0), "depth {a} against {b}");
    }
}

/// A closed unit cube standing on y = 0 whose top face's vertex normals lean `theta_deg` towards
/// +x: its shading normal there is tilted against its triangles' normal (+y).
fn cube_with_tilted_top(theta_deg: f32) -> vsao::Mesh {
    let theta = theta_deg.to_radians();
    let mut mesh = shapes::cuboid(Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5));
    mesh.normals.iter_mut().filter(|n| n.y > 0.99).for_each(|n| *n = Vec3::new(theta.sin(), theta.cos(), 0.0));
    mesh
}

/// A view from above onto the top of [`cube_with_tilted_top`].
fn view_of_the_cubes_top(w: u32, h: u32) -> View {
    View::new(common::camera(Vec3::new(0.4, 3.5, 1.6), Vec3::new(0.0, 0.5, 0.0), 35.0, 0.5, 10.0), w, h)
}

/// A shading normal tilted θ from its triangle's plane leans its hemisphere below the surface:
/// that part of the cosine lobe, (1 − cos θ)/2 of it, enters the surface. On the top of a closed
/// cube smaller than R every such direction meets the cube's inside (the reference traces it
/// there) while every direction above the top face leaves the convex cube, so the top's
/// visibility is (1 + cos θ)/2. vsao counts the directions below the triangle as blocked, from
/// the G-buffer's geometric normals. The tolerance is 4σ of the mean over the top's pixels,
/// σ ≤ sqrt(v(1 − v)/(N·P)) for N directions at each of P pixels, plus 0.002 for the f16
/// normals; the control, θ = 0, sees nothing.
#[test]
fn directions_below_the_triangle_are_blocked_as_the_reference_finds_them() {
    let mut r = common::renderer();
    let view = view_of_the_cubes_top(64, 64);
    let world_from_view = view.view_from_world.inverse();
    let (spp, radius) = (128, 2.0);
    for theta in [0.0_f32, 30.0] {
        let mesh = cube_with_tilted_top(theta);
        let expected = (1.0 + theta.to_radians().cos()) / 2.0;
        let reference = vsao::reference::RayScene::new(&mesh).unwrap().render(&view, spp, radius, 1, &|_| {}).unwrap();
        // The top face's pixels, from the reference's depth, a pixel in from its edges.
        let top: Vec<usize> = (0..64 * 64)
            .filter(|&i| reference.depth.covered[i])
            .filter(|&i| {
                let (x, y) = (i as u32 % 64, i as u32 / 64);
                let p = world_from_view.transform_point3(view.position_vs(x, y, reference.depth.value[i]));
                (p.y - 1.0).abs() < 1e-3 && p.x.abs() < 0.47 && p.z.abs() < 0.47
            })
            .collect();
        assert!(top.len() > 400, "{} top pixels", top.len());
        let mean = |img: &vsao::image_io::AoImage| top.iter().map(|&i| img.value[i]).sum::<f32>() / top.len() as f32;
        let tolerance = |n: u32| 4.0 * (expected * (1.0 - expected) / (n as f32 * top.len() as f32)).sqrt() + 0.002;
        let reference_mean = mean(&reference.ao);
        assert!(
            (reference_mean - expected).abs() <= tolerance(spp),
            "θ = {theta}°: the reference's top {reference_mean:.4}, closed form {expected:.4}"
        );
        for method in [Method::Vsao, Method::VsaoFull] {
            let s = Settings { radius, ..Settings::default() };
            let ao = common::render_ao(&mut r, &mesh, &view, &s, method);
            let got = mean(&ao);
            eprintln!("θ = {theta}°, {}: top {got:.4}, reference {reference_mean:.4}, closed form {expected:.4}", method.name());
            assert!(
                (got - expected).abs() <= tolerance(s.samples),
                "θ = {theta}°, {}: top {got:.4}, closed form {expected:.4}",
                method.name()
            );
        }
    }
}

/// Cosine-weighted visibility of a floor point at distance d from a long straight step of height
/// h, both far below R: ½(1 + a/√(1 + a²)) with a = d/h. Derivation (docs/estimator.md, "The
/// near field"): a direction at zenith angle θ and azimuth φ from the step's normal meets the
/// step's face below h when tan θ > a / cos φ, a share cos²θ₀/2 = cos²φ / (2(cos²φ + a²)) of the
/// cosine lobe at that azimuth; over φ ∈ (−π/2, π/2) that integrates to (1 − a/√(1 + a²))/2. It
/// is ½ at the step's foot (a right-angled crease) and tends to 1 far from it.
fn low_step_visibility(d: f32, h: f32) -> f32 {
    let a = d / h;
    0.5 * (1.0 + a / (1.0 + a * a).sqrt())
}

/// A step lower than the grid's margin occludes the floor at its foot: a closed plate 0.4 bin
/// high (the bins span the camera's clip range) lying on the floor, seen from above. Its voxels
/// lie within a bin of the floor's plane, where the voxels cannot tell it from the floor's own
/// solid, so without the near field vsao-full sees the foot open; with it the G-buffer's depths
/// find the step. Measured over the floor pixels within a pixel's footprint of the step, against
/// the closed form [`low_step_visibility`] and the reference. The tolerance is 4σ of the band's
/// mean from its samples (σ ≤ sqrt(v(1 − v)/(N·P))) plus 0.02 for the near field's own model: it
/// takes the neighbouring pixel's surface to reach that pixel's edge, wherever in the pixel the
/// step stands (measured: 0.719 against the closed form's 0.693, σ = 0.007). The reference's is 4σ
/// plus 0.01 for what the closed form leaves out: the plate's finite length and R.
#[test]
fn a_step_lower_than_a_bin_occludes_the_floor_at_its_foot() {
    let mut r = common::renderer();
    let (w, h_px) = (128, 128);
    let cam = common::camera(Vec3::new(0.0, 3.0, 0.5), Vec3::ZERO, 30.0, 0.5, 20.0);
    let view = View::new(cam, w, h_px);
    let bins = 512;
    let step = 0.4 * (cam.far - cam.near) / bins as f32;
    let mut mesh = shapes::cuboid(Vec3::new(-5.0, -0.3, -5.0), Vec3::new(5.0, 0.0, 5.0));
    mesh.append(&shapes::cuboid(Vec3::new(0.0, 0.0, -3.0), Vec3::new(3.0, step, 3.0)));
    let radius = 1.0;
    let base = Settings { radius, bins, depth_range: vsao::settings::DepthRange::Camera, ..Settings::default() };
    let spp = 256;
    let reference = vsao::reference::RayScene::new(&mesh).unwrap().render(&view, spp, radius, 1, &|_| {}).unwrap();
    let world_from_view = view.view_from_world.inverse();
    let tan_half = (0.5 * cam.fov_y_deg.to_radians()).tan();
    // The floor's pixels within a footprint of the step, and the closed form at each.
    let mut band = Vec::new();
    for i in 0..(w * h_px) as usize {
        if !reference.depth.covered[i] {
            continue;
        }
        let (x, y) = (i as u32 % w, i as u32 / w);
        let depth = reference.depth.value[i];
        let p = world_from_view.transform_point3(view.position_vs(x, y, depth));
        let footprint = depth * 2.0 * tan_half / h_px as f32;
        if p.y.abs() < 1e-4 && p.x < 0.0 && -p.x < footprint && p.z.abs() < 0.4 {
            band.push((i, low_step_visibility(-p.x, step)));
        }
    }
    assert!(band.len() > 40, "{} pixels at the step's foot", band.len());
    let mean = |img: &vsao::image_io::AoImage| band.iter().map(|&(i, _)| img.value[i]).sum::<f32>() / band.len() as f32;
    let expected = band.iter().map(|&(_, v)| v).sum::<f32>() / band.len() as f32;
    let sigma = |n: u32| (expected * (1.0 - expected) / (n as f32 * band.len() as f32)).sqrt();
    let reference_mean = mean(&reference.ao);
    assert!(
        (reference_mean - expected).abs() <= 4.0 * sigma(spp) + 0.01,
        "the reference's foot {reference_mean:.4}, closed form {expected:.4}"
    );
    let mut got = Vec::new();
    for near_field in [true, false] {
        let s = Settings { near_field, samples: 64, denoise: 0, ..base };
        let ao = render(&mut r, &mesh, &view, &s);
        let m = mean(&ao);
        eprintln!("near field {near_field}: foot {m:.4}, reference {reference_mean:.4}, closed form {expected:.4}, {} pixels", band.len());
        got.push((m, s.samples));
    }
    let (with, n) = got[0];
    assert!((with - expected).abs() <= 4.0 * sigma(n) + 0.02, "with the near field: foot {with:.4}, closed form {expected:.4}");
    // Without it the voxels cannot see the step: the foot stays open, the control.
    assert!(got[1].0 > 0.97, "without the near field: foot {:.4}, expected about 1", got[1].0);
}

/// However many directions a point takes, all of them are traced. A CPU adapter (lavapipe) ends
/// an invocation's loops after 65,535 iterations in all, silently, so a point of many long
/// directions came out too open; the pass shares such a point's directions among several
/// invocations (occlusion.wgsl, `SPLIT`). Inside the room at a quarter of its diagonal with a fine
/// world grid, most directions leave the screen and run a few hundred world voxels: 1024 directions
/// a point are several times the limit in one invocation. Their image's mean must be that of a
/// few directions a point, within the few directions' noise.
#[test]
fn many_directions_are_all_traced() {
    let mut r = common::renderer();
    let scene = builtin("room").unwrap();
    // A narrow view, so that its pixels are small and the directions run long on the screen and
    // in the world grid beyond it.
    let camera = Camera { fov_y_deg: scene.camera.unwrap().fov_y_deg / 4.0, ..scene.camera.unwrap() };
    let view = View::new(camera, 32, 32);
    let radius = 0.25 * scene.mesh.bounds().extent().length();
    let base = Settings { radius, world_voxel: Some(radius / 256.0), denoise: 0, ..Settings::default() };
    // 1024 directions a pixel (8 parts of 128) in both of the pass's pipelines: every pixel's
    // (vsao-full) and the levels' (vsao with one level, whose texels are the pixels, so that
    // their estimates are independent as below; coarse texels take more directions, down the same
    // path).
    for (method, levels) in [(Method::VsaoFull, 4), (Method::Vsao, 1)] {
        let (few, many) = (64, 1024);
        let mean_of = |r: &mut Renderer, samples: u32| {
            let ao = common::render_ao(r, &scene.mesh, &view, &Settings { samples, levels, ..base }, method);
            let v: Vec<f64> = (0..32 * 32).filter(|&i| ao.covered[i]).map(|i| ao.value[i] as f64).collect();
            (v.iter().sum::<f64>() / v.len() as f64, v)
        };
        let (few_mean, few_values) = mean_of(&mut r, few);
        let (many_mean, _) = mean_of(&mut r, many);
        // Each pixel's estimate is a mean of binary directions, whose variance is at most
        // v(1 − v)/n (stratified directions have less): the two means differ by four standard
        // errors at most.
        let n = few_values.len() as f64;
        let variance: f64 = few_values.iter().map(|v| v * (1.0 - v) * (1.0 / few as f64 + 1.0 / many as f64)).sum::<f64>() / (n * n);
        let tolerance = 4.0 * variance.sqrt();
        eprintln!("{method:?}: {many} directions {many_mean:.4}, {few} directions {few_mean:.4}, tolerance {tolerance:.4}");
        assert!((many_mean - few_mean).abs() < tolerance, "{method:?}: {many} directions {many_mean:.4}, {few} {few_mean:.4}");
    }
}

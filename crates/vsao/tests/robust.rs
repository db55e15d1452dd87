//! Robust voxelization of real geometry: closed meshes by plain parity (bit for bit as before),
//! overlapping closed meshes united, nearly closed meshes with their inverted tails clipped, and
//! sheets (single-sided planes, lidless boxes) given shells; each GPU grid against its CPU model,
//! and the open scenes' AO against the reference.

mod common;

use glam::Vec3;
use vsao::image_io::AoImage;
use vsao::scene::{builtin, shapes};
use vsao::settings::{DepthRange, Voxelizer};
use vsao::testing::voxelize::{voxelize_cpu, voxelize_cpu_plan, CpuShell, CpuVoxels};
use vsao::tools::VoxelDraws;
use vsao::{Mesh, Method, Renderer, SceneGeometry, Settings, View};

/// A sphere with a ring of triangles near its south pole left out: nearly closed (a scan with
/// an open base).
fn holed_sphere(center: Vec3, radius: f32) -> Mesh {
    let mut m = shapes::uv_sphere(center, radius, 32, 16);
    // Four triangles of the fan around the south pole go.
    let south = m.positions.len() as u32 - 1;
    let mut dropped = 0;
    let mut kept = Vec::new();
    for t in m.indices.chunks_exact(3) {
        if t.contains(&south) && dropped < 4 {
            dropped += 1;
        } else {
            kept.extend_from_slice(t);
        }
    }
    m.indices = kept;
    m
}

/// Columns, outside the model's ambiguous ones, where `gpu` lacks a bit the model must have or has
/// one it may not (the two bounds differ only at the far end of shells; see `CpuVoxels`).
fn mismatches(gpu: &[u32], model: &CpuVoxels, words: usize) -> Vec<usize> {
    (0..gpu.len() / words)
        .filter(|&p| {
            let r = p * words..(p + 1) * words;
            let outside =
                gpu[r.clone()].iter().zip(&model.words[r.clone()]).zip(&model.upper[r]).any(|((g, lo), hi)| g & lo != *lo || g & !hi != 0);
            outside && !model.ambiguous[p]
        })
        .collect()
}

/// Voxelizes `mesh` on the GPU with `settings` and checks the grid against the CPU model of
/// `draws`; returns the grid.
fn check_plan(
    r: &mut Renderer,
    name: &str,
    mesh: &Mesh,
    geometry: &SceneGeometry,
    draws: &VoxelDraws,
    view: &View,
    settings: &Settings,
) -> Vec<u32> {
    let stats = r.render(&vsao::FrameInput::new(geometry, view, settings, Method::VsaoFull)).unwrap();
    let (gpu, range) = r.last_frame().read_voxels().unwrap();
    assert_eq!(range, stats.range);
    assert_eq!(stats.voxels.united, draws.plan.needs_scratch(), "{name}: layers united exactly where the plan has several");
    let model = voxelize_cpu_plan(mesh, draws, view, range, settings.bins, r.context().has_depth_clip_control(), &CpuShell::default());
    let words = (settings.bins / 32) as usize;
    let columns = gpu.len() / words;
    let ambiguous = model.ambiguous.iter().filter(|&&a| a).count();
    assert!(model.words.iter().any(|&w| w != 0), "{name}: the model found nothing; the test would be vacuous");
    assert!(ambiguous * 10 < columns, "{name}: {ambiguous} of {columns} columns ambiguous");
    let bad = mismatches(&gpu, &model, words);
    assert!(
        bad.is_empty(),
        "{name} {:?} {} bins: {} of {columns} unambiguous columns differ, first at pixel {}",
        settings.voxelizer,
        settings.bins,
        bad.len(),
        bad.first().copied().unwrap_or(0)
    );
    eprintln!("{name} {:?} {} bins: {ambiguous} ambiguous columns of {columns}", settings.voxelizer, settings.bins);
    gpu
}

fn small_view(scene: &vsao::Scene, w: u32, h: u32) -> View {
    View::new(scene.default_camera(w as f32 / h as f32), w, h)
}

#[test]
fn robust_voxelization_matches_its_cpu_model() {
    let mut r = common::renderer();
    let mut holed = holed_sphere(Vec3::new(0.0, 0.8, 0.0), 0.8);
    holed.append(&shapes::cuboid(Vec3::new(-3.0, -0.3, -3.0), Vec3::new(3.0, 0.0, 3.0)));
    // A nearly closed sphere overlapping a closed box: one clipped layer, and the box's layer.
    let mut holed_in_box = holed_sphere(Vec3::ZERO, 1.0);
    holed_in_box.append(&shapes::cuboid(Vec3::new(0.3, -0.6, -0.6), Vec3::new(1.6, 0.6, 0.6)));
    let cases: Vec<(String, Mesh, View)> = ["overlap", "open-box", "flipped-floor", "room"]
        .iter()
        .map(|name| {
            let s = builtin(name).unwrap();
            let view = small_view(&s, 96, 80);
            (name.to_string(), s.mesh, view)
        })
        .chain([
            (
                "holed sphere on a slab".to_string(),
                holed,
                View::new(common::camera(Vec3::new(1.5, 3.0, 3.5), Vec3::new(0.0, 0.5, 0.0), 45.0, 0.5, 20.0), 96, 80),
            ),
            (
                "holed sphere in a box".to_string(),
                holed_in_box,
                View::new(common::camera(Vec3::new(0.8, -2.0, 3.5), Vec3::ZERO, 45.0, 0.5, 20.0), 96, 80),
            ),
        ])
        .collect();
    for (name, mesh, view) in &cases {
        let draws = VoxelDraws::plan(mesh);
        let geometry = SceneGeometry::upload(r.context(), mesh).unwrap();
        for (bins, voxelizer, depth_range) in [
            (128, Voxelizer::Mask, DepthRange::FitScene),
            (512, Voxelizer::Parity, DepthRange::FitView),
            (512, Voxelizer::Mask, DepthRange::FitView),
        ] {
            let settings = Settings { bins, voxelizer, depth_range, guard_band: Some(0.0), ..Settings::default() };
            check_plan(&mut r, name, mesh, &geometry, &draws, view, &settings);
        }
        // The grid split into slabs (as a wide guard band at 1024² needs on a 128 MiB binding),
        // the union scratch in as many: the same grid bit for bit.
        let settings = Settings { bins: 256, guard_band: Some(0.0), ..Settings::default() };
        let one = check_plan(&mut r, name, mesh, &geometry, &draws, view, &settings);
        vsao::testing::set_single_binding_bytes(&mut r, 0);
        let split = check_plan(&mut r, name, mesh, &geometry, &draws, view, &settings);
        assert!(r.last_frame().grid_shape().unwrap().slabs > 1, "{name}: the grid was meant to be split");
        assert!(one == split, "{name}: the grid in slabs differs from the grid in one buffer");
        vsao::testing::set_single_binding_bytes(&mut r, vsao::testing::voxelize::SINGLE_BINDING_BYTES);
    }
    // The cases cover every kind of layer and the shells.
    let plans: Vec<VoxelDraws> = cases.iter().map(|(_, m, _)| VoxelDraws::plan(m)).collect();
    assert!(plans.iter().any(|p| p.plan.layers.iter().filter(|l| !l.clip).count() > 1), "no union of closed layers");
    assert!(plans.iter().any(|p| p.plan.layers.iter().any(|l| l.clip)), "no clipped layer");
    assert!(plans.iter().any(|p| !p.plan.shell.is_empty()), "no sheets");
}

/// The regression for closed scenes: their plan is one parity layer with no shells, and the GPU
/// grid is plain parity's (the CPU model of the paper's voxelization) bit for bit.
#[test]
fn closed_scenes_voxelize_by_plain_parity_bit_for_bit() {
    let mut r = common::renderer();
    for name in vsao::scene::CLOSED_SCENES {
        let scene = builtin(name).unwrap();
        let plan = VoxelDraws::plan(&scene.mesh).plan;
        assert_eq!(plan.layers.len(), 1, "{name}: closed, apart solids are one layer");
        assert!(!plan.layers[0].clip && plan.shell.is_empty(), "{name}");
        assert_eq!(plan.counts.open, 0, "{name}");
        let view = small_view(&scene, 80, 64);
        let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
        for voxelizer in [Voxelizer::Mask, Voxelizer::Parity] {
            let settings = Settings { bins: 256, voxelizer, guard_band: Some(0.0), ..Settings::default() };
            r.render(&vsao::FrameInput::new(&geometry, &view, &settings, Method::VsaoFull)).unwrap();
            let (gpu, range) = r.last_frame().read_voxels().unwrap();
            let model = voxelize_cpu(&scene.mesh, &view, range, 256, r.context().has_depth_clip_control());
            assert!(mismatches(&gpu, &model, 8).is_empty(), "{name} {voxelizer:?}: differs from plain parity");
        }
    }
}

/// Two closed boxes that interpenetrate: every voxel whose centre is inside both is occupied
/// (their union), where plain parity leaves the overlap empty (inside both = even).
#[test]
fn overlapping_closed_boxes_unite() {
    let mut r = common::renderer();
    let scene = builtin("overlap").unwrap();
    let view = small_view(&scene, 96, 80);
    // The boxes of the `overlap` scene; the overlap is x ∈ [−0.3, 0.4], y ∈ [0.01, 0.8], z ∈ [−0.3, 0.6].
    let inside_both = |p: Vec3| p.x > -0.3 && p.x < 0.4 && p.y > 0.01 && p.y < 0.8 && p.z > -0.3 && p.z < 0.6;
    let settings = Settings { bins: 256, guard_band: Some(0.0), depth_range: DepthRange::FitScene, ..Settings::default() };
    let mut occupied_share = Vec::new();
    for robust in [true, false] {
        let m = &scene.mesh;
        let geometry =
            if robust { SceneGeometry::upload(r.context(), m).unwrap() } else { SceneGeometry::upload_plain(r.context(), m).unwrap() };
        let stats = r.render(&vsao::FrameInput::new(&geometry, &view, &settings, Method::VsaoFull)).unwrap();
        assert_eq!(stats.voxels.united, robust);
        let (grid, range) = r.last_frame().read_voxels().unwrap();
        let (mut inside, mut set) = (0usize, 0usize);
        let dz = (range.far - range.near) / 256.0;
        let world_from_view = view.view_from_world.inverse();
        for y in 0..view.height {
            for x in 0..view.width {
                let ray = view.ray_vs(glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
                for b in 0..256u32 {
                    let depth = range.near + (b as f32 + 0.5) * dz;
                    if inside_both(world_from_view.transform_point3(ray * depth)) {
                        inside += 1;
                        let word = grid[((y * view.width + x) * 8 + b / 32) as usize];
                        set += ((word >> (b % 32)) & 1) as usize;
                    }
                }
            }
        }
        assert!(inside > 1000, "the overlap must cover voxels: {inside}");
        occupied_share.push(set as f64 / inside as f64);
    }
    eprintln!("voxels inside both boxes occupied: union {:.4}, plain parity {:.4}", occupied_share[0], occupied_share[1]);
    // Only voxels within float error of a face may differ: under 2% either way.
    assert!(occupied_share[0] > 0.98, "union: {:.4}", occupied_share[0]);
    assert!(occupied_share[1] < 0.02, "plain parity: {:.4}", occupied_share[1]);
}

/// Mean AO over `pixels` of an image.
fn mean(img: &AoImage, pixels: &[usize]) -> f32 {
    pixels.iter().map(|&i| img.value[i]).sum::<f32>() / pixels.len() as f32
}

/// The pixels whose visible point (from the frame's depth) satisfies `keep`.
fn pixels_where(r: &Renderer, view: &View, keep: impl Fn(Vec3) -> bool) -> Vec<usize> {
    let depth = r.last_frame().read_depth().unwrap();
    let world_from_view = view.view_from_world.inverse();
    (0..(view.width * view.height) as usize)
        .filter(|&i| {
            let (x, y) = ((i as u32 % view.width) as f32 + 0.5, (i as u32 / view.width) as f32 + 0.5);
            depth.covered[i] && keep(world_from_view.transform_point3(view.ray_vs(glam::Vec2::new(x, y)) * depth.value[i]))
        })
        .collect()
}

/// The lidless box's floor inside it, the flipped floor, and the floor around a single-sided wall
/// standing on it, alone and welded to its floor, against the reference at 25% of the scene's
/// diagonal. The reference's 256 rays a pixel leave a standard error under 0.002 on a region's
/// mean over hundreds of pixels; the tolerance, 0.03, is the grid's and the directions' own error
/// (12 a pixel, denoised), as in the closed-form tests. Where plain parity is wrong (the wall's
/// tail fills the space behind it, as seen from the camera), it is checked to miss by more than
/// the tolerance, so that the test can tell.
#[test]
fn sheets_and_flipped_floors_match_the_reference() {
    let mut r = common::renderer();
    let scene_view = |name: &str| {
        let s = builtin(name).unwrap();
        let view = small_view(&s, 96, 96);
        (s.mesh, view)
    };
    let wall = {
        let mut m = shapes::cuboid(Vec3::new(-4.0, -0.3, -4.0), Vec3::new(4.0, 0.0, 4.0));
        m.append(&shapes::quad(Vec3::new(-1.0, 0.01, 0.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 1.5, 0.0)));
        let view = View::new(common::camera(Vec3::new(0.5, 3.0, 5.0), Vec3::new(0.0, 0.4, 0.0), 45.0, 0.5, 20.0), 96, 96);
        (m, view)
    };
    // The same wall welded along one edge to a closed lens (a flattened sphere) for a floor: one
    // component, with 3 holes' edges among about 1,500 (nearly closed by that share), but
    // branching along the edge the wall shares with the lens, so a sheet (mesh::Component). Parity
    // fills the space the wall hides down to the lens: taken for nearly closed (parity, its tail
    // clipped), the region below comes out 0.035 darker than the reference.
    let welded_wall = {
        let mut m = shapes::transformed(shapes::uv_sphere(Vec3::ZERO, 1.0, 32, 16), glam::Mat4::from_scale(Vec3::new(4.0, 0.1, 4.0)));
        // The meridian edge along +x from the second ring of the upper half to the third.
        let mut meridian: Vec<Vec3> = m.positions.iter().copied().filter(|p| p.z == 0.0 && p.x > 0.0 && p.y > 0.0).collect();
        meridian.sort_by(|p, q| p.x.total_cmp(&q.x));
        meridian.dedup();
        let (a, c) = (meridian[1], meridian[2]);
        let up = Vec3::new(0.0, 1.5, 0.0);
        let mut wall = Mesh { positions: vec![a, c, c + up, a + up], normals: Vec::new(), indices: vec![0, 1, 2, 0, 2, 3] };
        wall.compute_normals(vsao::scene::DEFAULT_CREASE_ANGLE_DEG);
        m.append(&wall);
        let kinds: Vec<_> = m.components().iter().map(|c| c.kind()).collect();
        assert_eq!(kinds, [vsao::scene::ComponentKind::Sheet], "the wall is welded to the lens");
        let view = View::new(common::camera(Vec3::new(1.9, 3.0, 5.0), Vec3::new(1.9, 0.4, 0.0), 45.0, 0.5, 20.0), 96, 96);
        (m, view)
    };
    type Region = fn(Vec3) -> bool;
    let cases: [(&str, (Mesh, View), Region, f32); 4] = [
        // Inside the lidless box (x, z ∈ [−1, 1]), on its bottom.
        ("open-box", scene_view("open-box"), |p| p.x.abs() < 0.9 && p.z.abs() < 0.9 && p.y < 0.1, 0.0),
        // The upside-down floor near the box and the sphere standing on it.
        ("flipped-floor", scene_view("flipped-floor"), |p| p.y.abs() < 1e-3 && p.x.abs() < 2.5 && p.z.abs() < 2.0, 0.0),
        // The floor beside and in front of the wall (its plane is z = 0, x ∈ [−1, 1]).
        ("single-sided wall", wall, |p| p.y.abs() < 1e-3 && p.z > -0.5 && p.x.abs() < 2.0 && p.z < 1.5, 0.03),
        // The lens's top beside and in front of the welded wall (z = 0, x ∈ [1.5, 2.2]).
        ("wall welded to its floor", welded_wall, |p| p.y > 0.05 && p.z > -0.5 && (p.x - 1.9).abs() < 1.0 && p.z < 0.8, 0.03),
    ];
    for (name, (mesh, view), region, plain_gap) in cases {
        let radius = 0.25 * mesh.bounds().extent().length();
        let reference = vsao::reference::RayScene::new(&mesh).unwrap().render(&view, 256, radius, 1, &|_| {}).unwrap().ao;
        let settings = Settings { radius, ..Settings::default() };
        let ao = common::render_ao(&mut r, &mesh, &view, &settings, Method::VsaoFull);
        let pixels = pixels_where(&r, &view, region);
        assert!(pixels.len() > 300, "{name}: {} pixels in the region", pixels.len());
        let (got, want) = (mean(&ao, &pixels), mean(&reference, &pixels));
        eprintln!("{name}: {got:.4} against the reference {want:.4} over {} pixels", pixels.len());
        assert!((got - want).abs() < 0.03, "{name}: {got:.4} against the reference {want:.4}");
        assert!(want > 0.2 && want < 0.95, "{name}: the region must be partly occluded in the reference: {want:.4}");
        let plain = SceneGeometry::upload_plain(r.context(), &mesh).unwrap();
        r.render(&vsao::FrameInput::new(&plain, &view, &settings, Method::VsaoFull)).unwrap();
        let parity = mean(&r.last_frame().read_ao().unwrap(), &pixels);
        eprintln!("{name}: plain parity {parity:.4}");
        if plain_gap > 0.0 {
            assert!((parity - want).abs() > plain_gap, "{name}: plain parity {parity:.4} was expected to be off the reference {want:.4}");
        }
    }
}

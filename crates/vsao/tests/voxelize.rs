//! The GPU voxel grid against its CPU model, bit for bit.

mod common;

use glam::{Mat4, Vec3};
use vsao::scene::shapes;
use vsao::settings::{DepthRange, Voxelizer};
use vsao::testing::voxelize::voxelize_cpu;
use vsao::BinRange;
use vsao::{Camera, Mesh, Method, Renderer, SceneGeometry, Settings, View};

/// Renders `mesh` with both voxelizers and compares each grid with the CPU model.
fn check(r: &mut Renderer, name: &str, mesh: &Mesh, view: &View, bins: u32, depth_range: DepthRange) -> Vec<u32> {
    let geometry = SceneGeometry::upload(r.context(), mesh).unwrap();
    let mut grids = Vec::new();
    for voxelizer in [Voxelizer::Mask, Voxelizer::Parity] {
        let settings = Settings { bins, depth_range, voxelizer, ..Settings::paper() };
        let stats = r.render(&vsao::FrameInput::new(&geometry, view, &settings, Method::VsaoFull)).unwrap();
        let (gpu, range) = r.last_frame().read_voxels().unwrap();
        assert_eq!(range, stats.range);
        let model = voxelize_cpu(mesh, view, range, bins, r.context().has_depth_clip_control());
        let cpu = &model.words;
        let words = (bins / 32) as usize;
        let columns = gpu.len() / words;
        let differs = |p: usize| gpu[p * words..(p + 1) * words] != cpu[p * words..(p + 1) * words];
        let mismatched: Vec<usize> = (0..columns).filter(|&p| differs(p) && !model.ambiguous[p]).collect();
        let ambiguous = model.ambiguous.iter().filter(|&&a| a).count();
        let occupied: u32 = cpu.iter().map(|w| w.count_ones()).sum();
        assert!(occupied > 0, "{name}: the CPU model found nothing; the test would be vacuous");
        // Columns the model marks ambiguous (a fragment within float error of a bin decision or a
        // triangle edge) are few; every other column must match bit for bit.
        assert!(ambiguous * 20 < columns, "{name}: {ambiguous} of {columns} columns ambiguous");
        assert!(
            mismatched.is_empty(),
            "{name} {voxelizer:?} {bins} bins: {} of {columns} unambiguous columns differ, first at pixel {} (gpu {:08x?}, cpu {:08x?})",
            mismatched.len(),
            mismatched[0],
            &gpu[mismatched[0] * words..(mismatched[0] + 1) * words],
            &cpu[mismatched[0] * words..(mismatched[0] + 1) * words],
        );
        let differing = (0..columns).filter(|&p| differs(p)).count();
        eprintln!("{name} {voxelizer:?} {bins} bins: {ambiguous} ambiguous columns, {differing} of them differ");
        grids.push(gpu);
    }
    assert_eq!(grids[0], grids[1], "{name}: the mask and parity voxelizers must agree");
    grids.pop().unwrap()
}

fn oblique_view(w: u32, h: u32) -> View {
    // Off-axis so that no pixel centre lies exactly on a mesh edge by symmetry.
    let cam =
        Camera { eye: Vec3::new(2.1, 1.7, 4.3), target: Vec3::new(0.03, -0.02, 0.01), up: Vec3::Y, fov_y_deg: 45.0, near: 1.0, far: 12.0 };
    View::new(cam, w, h)
}

#[test]
fn closed_meshes_match_the_cpu_model_at_128_and_512_bins() {
    let mut r = common::renderer();
    let view = oblique_view(96, 80);
    let two_boxes = {
        let mut m = shapes::cuboid(Vec3::new(-1.2, -0.5, -0.5), Vec3::new(-0.2, 0.5, 0.5));
        m.append(&shapes::cuboid(Vec3::new(0.3, -0.4, -0.9), Vec3::new(1.1, 0.6, 0.2)));
        m
    };
    let meshes = [
        ("sphere", shapes::uv_sphere(Vec3::ZERO, 1.0, 40, 20)),
        ("box", shapes::transformed(shapes::cuboid(Vec3::splat(-0.8), Vec3::splat(0.8)), Mat4::from_rotation_y(0.4))),
        ("two boxes", two_boxes),
        ("torus", shapes::torus(Vec3::ZERO, 1.0, 0.35, 48, 16)),
    ];
    for bins in [128, 512] {
        for (name, mesh) in &meshes {
            check(&mut r, name, mesh, &view, bins, DepthRange::FitScene);
        }
    }
}

#[test]
fn torus_hole_is_empty_and_its_tube_is_full() {
    let mut r = common::renderer();
    // Looking straight down the torus's axis: the centre pixel sees through the hole.
    let cam = Camera { eye: Vec3::new(0.0, 5.0, 0.0), target: Vec3::ZERO, up: Vec3::Z, fov_y_deg: 40.0, near: 1.0, far: 9.0 };
    let view = View::new(cam, 64, 64);
    let grid = check(&mut r, "torus top", &shapes::torus(Vec3::ZERO, 1.0, 0.35, 48, 16), &view, 128, DepthRange::Camera);
    let words = 4;
    let centre = (32 * 64 + 32) * words;
    assert!(grid[centre..centre + words].iter().all(|&w| w == 0), "the hole must be empty");
    // A pixel over the tube (radius 1 from the axis, seen at depth 5): bins around depth 5 are full.
    let (px, _) = view.project_vs(view.view_from_world.transform_point3(Vec3::new(1.0, 0.0, 0.0)));
    let p = (px.y as usize * 64 + px.x as usize) * words;
    let range = BinRange { near: 1.0, far: 9.0 };
    let bin = ((5.0 - range.near) / (range.far - range.near) * 128.0) as usize;
    assert!(grid[p + bin / 32] >> (bin % 32) & 1 == 1, "the tube's middle must be occupied");
}

/// A box whose front and back faces sit exactly on bin centres and bin edges, seen head on:
/// every fragment is a tie, and the GPU must break it as the CPU model does.
#[test]
fn faces_exactly_on_bin_centres_and_edges() {
    let mut r = common::renderer();
    let cam =
        Camera { eye: Vec3::new(0.0, 0.0, 0.0), target: Vec3::new(0.0, 0.0, -1.0), up: Vec3::Y, fov_y_deg: 50.0, near: 1.0, far: 129.0 };
    let view = View::new(cam, 48, 48);
    // 128 bins over [1, 129]: bin k spans [1 + k, 2 + k), centre at 1.5 + k.
    for (front, back) in [(5.5, 9.5), (5.0, 9.0), (5.5, 9.0)] {
        let mesh = shapes::cuboid(Vec3::new(-1.3, -1.1, -back), Vec3::new(1.2, 0.9, -front));
        let grid = check(&mut r, &format!("box {front}..{back}"), &mesh, &view, 128, DepthRange::Camera);
        let p = (24 * 48 + 24) * 4;
        let occupied: Vec<u32> = (0..128).filter(|&b| grid[p + b / 32] >> (b % 32) & 1 == 1).map(|b| b as u32).collect();
        // Bins whose centre 1.5 + k lies in [front, back).
        let expected: Vec<u32> = (0..128u32).filter(|&k| (1.5 + k as f32) >= front && (1.5 + k as f32) < back).collect();
        assert_eq!(occupied, expected, "box {front}..{back}");
    }
}

/// Geometry crossing the near and the far plane: a long box from in front of near to behind far.
#[test]
fn geometry_crossing_near_and_far() {
    let mut r = common::renderer();
    let cam =
        Camera { eye: Vec3::new(0.3, 0.2, 0.0), target: Vec3::new(0.3, 0.2, -1.0), up: Vec3::Y, fov_y_deg: 60.0, near: 2.0, far: 6.0 };
    let view = View::new(cam, 64, 48);
    let mesh = shapes::cuboid(Vec3::new(-0.7, -0.6, -8.0), Vec3::new(0.9, 0.5, -0.5));
    let grid = check(&mut r, "near-far box", &mesh, &view, 128, DepthRange::Camera);
    if r.context().has_depth_clip_control() {
        // The camera looks down the box from outside its front face (at depth 0.5, before near),
        // so along the centre ray every bin is inside.
        let p = (24 * 64 + 32) * 4;
        assert!(grid[p..p + 4].iter().all(|&w| w == u32::MAX), "{:08x?}", &grid[p..p + 4]);
    }
}

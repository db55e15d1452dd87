//! The world grid (`vsao::world_grid`): its build against the CPU model bit for bit, and the
//! traversal's handoff to it against closed forms, for occluders the view does not hold.

mod common;

use glam::{Mat4, Vec3};
use vsao::geometry::{Draw, VertexStream};
use vsao::scene::{shapes, Mesh};
use vsao::testing::world_grid::{coarse_bits, voxelize_cpu, WorldGridLayout};
use vsao::{GpuContext, SceneGeometry, Settings};

fn storage_buffer(ctx: &GpuContext, bytes: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    let mut padded = bytes.to_vec();
    padded.resize(bytes.len().div_ceil(4) * 4, 0);
    wgpu::util::DeviceExt::create_buffer_init(
        &ctx.device,
        &wgpu::util::BufferInitDescriptor { label: None, contents: &padded, usage: usage | wgpu::BufferUsages::STORAGE },
    )
}

fn set_voxels(words: &[u32]) -> u32 {
    words.iter().map(|w| w.count_ones()).sum()
}

/// The GPU's grid equals the CPU model's, word for word, for `mesh` uploaded as one draw.
fn check_mesh(r: &mut vsao::Renderer, name: &str, mesh: &Mesh, settings: &Settings) -> u32 {
    let geometry = SceneGeometry::upload(r.context(), mesh).unwrap();
    let (layout, gpu) = vsao::testing::read_world_grid(r, &geometry, settings).unwrap();
    assert_eq!(layout, WorldGridLayout::for_scene(&mesh.bounds(), settings.radius, settings.world_voxel).unwrap());
    let cpu = voxelize_cpu(mesh, &[Mat4::IDENTITY], &layout);
    let (gpu, coarse) = gpu.split_at(layout.words() as usize);
    assert_eq!(coarse, coarse_bits(&layout, &cpu), "{name}: the blocks' and regions' bits");
    let differing = gpu.iter().zip(&cpu).filter(|(a, b)| a != b).count();
    assert_eq!(
        differing,
        0,
        "{name}: {differing} of {} words differ ({} voxels set on the GPU, {} on the CPU)",
        cpu.len(),
        set_voxels(gpu),
        set_voxels(&cpu)
    );
    set_voxels(&cpu)
}

#[test]
fn world_grid_matches_the_cpu_model_bit_for_bit() {
    let mut r = common::renderer();
    let s = Settings { radius: 1.0, ..Settings::default() };
    // A sphere (every orientation of facet), a thin tilted plane and an axis-aligned one on a
    // voxel boundary.
    let sphere = shapes::uv_sphere(Vec3::new(0.1, 0.2, -0.3), 0.7, 24, 12);
    let n = check_mesh(&mut r, "sphere", &sphere, &s);
    assert!(n > 2000, "sphere: {n} voxels");
    let tilted = shapes::quad(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(2.0, 0.7, 0.0), Vec3::new(0.0, 0.3, 2.0));
    let n = check_mesh(&mut r, "tilted plane", &tilted, &s);
    assert!(n > 4000, "tilted plane: {n} voxels");
    let aligned = shapes::quad(Vec3::new(-1.0, 0.5, -1.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 2.0));
    let n = check_mesh(&mut r, "plane on a voxel boundary", &aligned, &s);
    // 0.5 is a multiple of the 1/128 voxel: the plane lies in the one layer of half-open voxels
    // above it, 257 voxels a side: 256 from -1 to 1 and those at 1, which hold the square's far
    // edges.
    let layout = WorldGridLayout::for_scene(&aligned.bounds(), 1.0, None).unwrap();
    let side = (2.0 / layout.voxel) as u32 + 1;
    assert_eq!(n, side * side, "one layer of {side}² voxels");
}

/// The same triangles as two engine draws, the second instanced twice (a quarter turn and a
/// scale of 2 along y, translations in halves, so that the GPU's transform gives the CPU's
/// floats), with `u16` indices in an interleaved buffer: the GPU's grid equals the CPU model's
/// of the moved triangles.
#[test]
fn world_grid_of_instanced_draws_matches_the_cpu_model() {
    let mut r = common::renderer();
    let ctx = r.context().clone();
    let floor = shapes::cuboid(Vec3::new(-2.0, -0.25, -2.0), Vec3::new(2.0, 0.0, 2.0));
    let cube = shapes::uv_sphere(Vec3::new(0.0, 0.5, 0.0), 0.4, 12, 6);
    let quarter = Mat4::from_cols_array(&[0.0, 0.0, -1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    let instances = [Mat4::from_translation(Vec3::new(-1.0, 0.0, -0.5)), Mat4::from_translation(Vec3::new(1.0, 0.0, 0.5)) * quarter];
    let floor_draw = Draw {
        positions: VertexStream::packed(storage_buffer(&ctx, bytemuck::cast_slice(&floor.positions), wgpu::BufferUsages::VERTEX)),
        normals: VertexStream::packed(storage_buffer(&ctx, bytemuck::cast_slice(&floor.normals), wgpu::BufferUsages::VERTEX)),
        indices: storage_buffer(&ctx, bytemuck::cast_slice(&floor.indices), wgpu::BufferUsages::INDEX),
        index_format: wgpu::IndexFormat::Uint32,
        index_range: 0..floor.indices.len() as u32,
        base_vertex: 0,
        instances: vec![Mat4::IDENTITY],
        sheet: false,
    };
    let mut interleaved = Vec::<f32>::new();
    for (q, n) in cube.positions.iter().zip(&cube.normals) {
        interleaved.extend_from_slice(&[q.x, q.y, q.z, 0.0, n.x, n.y, n.z]);
    }
    let vertices = storage_buffer(&ctx, bytemuck::cast_slice(&interleaved), wgpu::BufferUsages::VERTEX);
    let indices: Vec<u16> = cube.indices.iter().map(|&i| i as u16).collect();
    let cube_draw = Draw {
        positions: VertexStream { buffer: vertices.clone(), offset: 0, stride: 28 },
        normals: VertexStream { buffer: vertices, offset: 16, stride: 28 },
        indices: storage_buffer(&ctx, bytemuck::cast_slice(&indices), wgpu::BufferUsages::INDEX),
        index_format: wgpu::IndexFormat::Uint16,
        index_range: 0..indices.len() as u32,
        base_vertex: 0,
        instances: instances.to_vec(),
        sheet: false,
    };
    let mut whole = floor.clone();
    for m in instances {
        let mut moved = cube.clone();
        moved.transform(m);
        whole.append(&moved);
    }
    let settings = Settings { radius: 1.0, ..Settings::default() };
    let geometry = SceneGeometry::from_draws(&ctx, vec![floor_draw, cube_draw], whole.bounds()).unwrap();
    let (layout, gpu) = vsao::testing::read_world_grid(&mut r, &geometry, &settings).unwrap();
    let mut cpu = voxelize_cpu(&floor, &[Mat4::IDENTITY], &layout);
    for (w, c) in cpu.iter_mut().zip(voxelize_cpu(&cube, &instances, &layout)) {
        *w |= c;
    }
    let (gpu, coarse) = gpu.split_at(layout.words() as usize);
    assert_eq!(coarse, coarse_bits(&layout, &cpu), "the blocks' and regions' bits");
    let differing = gpu.iter().zip(&cpu).filter(|(a, b)| a != b).count();
    assert_eq!(differing, 0, "{differing} of {} words differ", cpu.len());
    assert!(set_voxels(&cpu) > 30_000, "{} voxels", set_voxels(&cpu));
}

/// A 2 × 2 floor at y = 0 as an engine draw whose buffers lack `STORAGE` usage; with `readable`,
/// beside it a small box whose buffers have it.
fn unreadable_floor(ctx: &GpuContext, readable: bool) -> SceneGeometry {
    let draw = |mesh: &Mesh, extra: wgpu::BufferUsages, sheet: bool| {
        let make = |bytes: &[u8], usage: wgpu::BufferUsages| {
            let usage = usage | extra;
            wgpu::util::DeviceExt::create_buffer_init(
                &ctx.device,
                &wgpu::util::BufferInitDescriptor { label: None, contents: bytes, usage },
            )
        };
        Draw {
            positions: VertexStream::packed(make(bytemuck::cast_slice(&mesh.positions), wgpu::BufferUsages::VERTEX)),
            normals: VertexStream::packed(make(bytemuck::cast_slice(&mesh.normals), wgpu::BufferUsages::VERTEX)),
            indices: make(bytemuck::cast_slice(&mesh.indices), wgpu::BufferUsages::INDEX),
            index_format: wgpu::IndexFormat::Uint32,
            index_range: 0..mesh.indices.len() as u32,
            base_vertex: 0,
            instances: vec![Mat4::IDENTITY],
            sheet,
        }
    };
    let quad = shapes::quad(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 2.0));
    let mut draws = vec![draw(&quad, wgpu::BufferUsages::empty(), true)];
    let mut bounds = quad.bounds();
    if readable {
        let cube = shapes::cuboid(Vec3::new(0.5, 0.0, -0.9), Vec3::new(0.8, 0.3, -0.6));
        draws.push(draw(&cube, wgpu::BufferUsages::STORAGE, false));
        bounds.grow(cube.bounds().max);
    }
    SceneGeometry::from_draws(ctx, draws, bounds).unwrap()
}

/// A draw whose buffers cannot be read as storage is left out of the grid, and said to be; where
/// no draw can be read, frames take the guard band's rule instead of a grid.
#[test]
fn draws_without_storage_usage_are_reported_and_left_out() {
    let mut r = common::renderer();
    let geometry = unreadable_floor(r.context(), false);
    let above = vsao::Camera { eye: Vec3::new(0.0, 2.0, 0.5), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 50.0, near: 0.1, far: 10.0 };
    let s = Settings { radius: 0.5, samples: 4, ..Settings::default() };
    let stats = r.render(&vsao::FrameInput::new(&geometry, &common::view(above, 32, 32), &s, vsao::Method::VsaoFull)).unwrap();
    assert!(stats.world_grid.is_none() && stats.guard_band > 0.0, "{:?}, band {}", stats.world_grid, stats.guard_band);
    let stats = r.update_world_grid(&geometry, &Settings { radius: 1.0, ..Settings::default() }).unwrap();
    assert_eq!(stats.skipped_draws, vec![0]);
    let (_, words) = vsao::testing::read_world_grid(&mut r, &geometry, &Settings { radius: 1.0, ..Settings::default() }).unwrap();
    assert_eq!(set_voxels(&words), 0, "neither voxels nor blocks");
}

/// Visibility `v` at the floor pixels whose world position `select` picks, and their count.
fn floor_mean(r: &mut vsao::Renderer, mesh: &Mesh, view: &vsao::View, s: &Settings, select: impl Fn(Vec3) -> bool) -> (f32, usize) {
    let ao = common::render_ao(r, mesh, view, s, vsao::Method::VsaoFull);
    let depth = r.last_frame().read_depth().unwrap();
    let world_from_view = view.view_from_world.inverse();
    let (mut sum, mut n) = (0.0, 0);
    for y in 0..view.height {
        for x in 0..view.width {
            let i = (y * view.width + x) as usize;
            if !depth.covered[i] {
                continue;
            }
            let p = world_from_view.transform_point3(view.position_vs(x, y, depth.value[i]));
            if p.y.abs() < 1e-3 && select(p) {
                sum += ao.value[i];
                n += 1;
            }
        }
    }
    (sum / n.max(1) as f32, n)
}

/// Four standard errors of a mean of `n` pixels of `samples` binary directions each, at
/// visibility `v`.
fn four_sigma(v: f32, samples: u32, n: usize) -> f32 {
    4.0 * (v * (1.0 - v) / (samples as f32 * n as f32)).sqrt()
}

/// A tall wall behind the camera, which looks away from it and down at the floor: the world grid
/// holds it, and the floor in front of it is as dark as the closed form says, within the noise
/// and the grid's resolution (a surface is known to the voxel it lies in: the closed form for the
/// wall a voxel nearer and a voxel farther bounds what the grid can give). Without the grid the
/// floor is lit.
#[test]
fn a_wall_behind_the_camera_darkens_the_floor_to_the_closed_form() {
    let mut r = common::renderer();
    let scene = vsao::scene::builtin("wall").unwrap(); // wall face at z = -2, floor top at y = 0
    let camera = common::camera(Vec3::new(0.0, 1.2, -1.4), Vec3::new(0.0, 0.0, 0.0), 70.0, 0.1, 20.0);
    let view = common::view(camera, 128, 128);
    let s = Settings { radius: 2.5, samples: 64, denoise: 0, ..Settings::default() };
    let voxel = WorldGridLayout::for_scene(&scene.mesh.bounds(), s.radius, None).unwrap().voxel;
    let world_from_view = view.view_from_world.inverse();
    for (x, y) in [(0, 0), (127, 0), (0, 127), (127, 127), (64, 64)] {
        let dir = world_from_view.transform_vector3(view.ray_vs(glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5)));
        assert!(dir.z > 0.0, "pixel ({x}, {y}) looks towards the wall");
    }
    for d in [1.0f32, 1.5, 2.0] {
        let strip = |p: Vec3| (p.z - (-2.0 + d)).abs() < 0.05 && p.x.abs() < 1.0;
        let (mean, n) = floor_mean(&mut r, &scene.mesh, &view, &s, strip);
        assert!(n > 50, "d = {d}: {n} pixels");
        let v = |d| common::half_space_visibility(d, s.radius);
        let (near, exact, far) = (v(d - voxel), v(d), v(d + voxel));
        let noise = four_sigma(exact, s.samples, n);
        eprintln!("d = {d}: {mean:.4} over {n} pixels; closed form {exact:.4}, a voxel nearer {near:.4}, farther {far:.4}, 4σ {noise:.4}");
        assert!(mean > near - noise && mean < far + noise, "d = {d}: {mean:.4} outside [{near:.4}, {far:.4}] ± {noise:.4}");
        let off = floor_mean(&mut r, &scene.mesh, &view, &Settings { world_grid: false, guard_band: Some(0.0), ..s }, strip).0;
        assert!(off > 0.99, "d = {d}: without the grid {off:.4}, which should be lit");
    }
}

/// A ceiling slab above the camera, which looks straight down at the floor: under a slab of
/// height h < R the floor sees h²/R², within the noise and the grid's resolution (the slab a
/// voxel lower or higher).
#[test]
fn a_ceiling_above_the_camera_darkens_the_floor_below_it() {
    let mut r = common::renderer();
    let (h, radius) = (1.0f32, 2.0f32);
    let mut mesh = shapes::cuboid(Vec3::new(-5.0, -0.5, -5.0), Vec3::new(5.0, 0.0, 5.0));
    mesh.append(&shapes::cuboid(Vec3::new(-5.0, h, -5.0), Vec3::new(5.0, h + 0.25, 5.0)));
    let camera = vsao::Camera { eye: Vec3::new(0.0, 0.6, 0.0), target: Vec3::ZERO, up: Vec3::Z, fov_y_deg: 60.0, near: 0.05, far: 10.0 };
    let view = common::view(camera, 96, 96);
    let s = Settings { radius, samples: 64, denoise: 0, ..Settings::default() };
    let voxel = WorldGridLayout::for_scene(&mesh.bounds(), s.radius, None).unwrap().voxel;
    let (mean, n) = floor_mean(&mut r, &mesh, &view, &s, |_| true);
    assert_eq!(n, 96 * 96, "the view sees only the floor");
    let (near, exact, far) = (((h - voxel) / radius).powi(2), (h / radius).powi(2), ((h + voxel) / radius).powi(2));
    let noise = four_sigma(exact, s.samples, n);
    eprintln!("{mean:.4} over {n} pixels; h²/R² {exact:.4}, a voxel lower {near:.4}, higher {far:.4}, 4σ {noise:.4}");
    assert!(mean > near - noise && mean < far + noise, "{mean:.4} outside [{near:.4}, {far:.4}] ± {noise:.4}");
    let off = floor_mean(&mut r, &mesh, &view, &Settings { world_grid: false, guard_band: Some(0.0), ..s }, |_| true).0;
    assert!(off > 0.9, "without the grid {off:.4}: the ceiling is out of view");
}

/// A direction towards a low wall beside the view is blocked whether the wall stands just inside
/// the frustum (the screen's voxels hold it) or just outside (the world grid does), and one that
/// passes over the wall is open in both; without the grid only the wall inside blocks.
#[test]
fn handoff_is_continuous_at_the_frustum_edge() {
    let mut r = common::renderer();
    let camera = common::camera(Vec3::new(0.0, 1.5, 3.0), Vec3::new(0.0, 0.0, -0.5), 40.0, 0.1, 20.0);
    let view = common::view(camera, 96, 96);
    let vs = view.view_from_world;
    // The x at which the point (x, y, z) projects to the image's right edge's `ndc`.
    let x_at = |y: f32, z: f32, ndc: f32| {
        let (mut lo, mut hi) = (-5.0f32, 5.0f32);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let p = vs.transform_point3(Vec3::new(mid, y, z));
            if p.x / (-p.z * view.tan_half_fov().x) < ndc {
                lo = mid
            } else {
                hi = mid
            }
        }
        lo
    };
    let s = Settings { radius: 1.5, ..Settings::default() };
    for (ndc, inside) in [(0.97f32, true), (1.03, false)] {
        // The wall's face is where the blocked direction meets it.
        let x0 = x_at(0.12, -0.5, ndc);
        let mut mesh = shapes::cuboid(Vec3::new(-4.0, -0.5, -4.0), Vec3::new(4.0, 0.0, 4.0));
        mesh.append(&shapes::cuboid(Vec3::new(x0, 0.0, -1.0), Vec3::new(x0 + 0.2, 0.3, 0.0)));
        let p_ws = Vec3::new(x0 - 0.4, 0.0, -0.5);
        let p = vs.transform_point3(p_ws);
        assert!(p.x / (-p.z * view.tan_half_fov().x) < 0.9, "the shaded point is in view");
        let n = vs.transform_vector3(Vec3::Y);
        let query = |dir: Vec3| vsao::testing::occlusion::TraceQuery { p, n, dir: vs.transform_vector3(dir.normalize()) };
        let queries = [query(Vec3::new(1.0, 0.3, 0.0)), query(Vec3::new(1.0, 1.2, 0.0))];
        for world_grid in [true, false] {
            let settings = Settings { world_grid, guard_band: Some(0.0), ..s };
            common::render_ao(&mut r, &mesh, &view, &settings, vsao::Method::VsaoFull);
            let t = vsao::testing::trace_segments(&r, &queries).unwrap();
            let label = format!("wall {} the frustum, world grid {world_grid}", if inside { "just inside" } else { "just outside" });
            assert_eq!(t[0].blocked(), world_grid || inside, "{label}: towards the wall: {:?}", t[0]);
            assert_eq!(
                (t[0].hit.is_some(), t[0].world_hit.is_some()),
                (t[0].blocked() && inside, t[0].blocked() && !inside),
                "{label}: {:?}",
                t[0]
            );
            assert!(!t[1].blocked(), "{label}: over the wall: {:?}", t[1]);
        }
    }
}

/// The world grid's debug image: on the default scene every surface the view shows lies in a set
/// voxel of the grid or beside one (no red), nearly all in one; a draw left out of the grid shows
/// red.
#[test]
fn the_world_grid_holds_what_the_view_shows() {
    use vsao::debug::{debug_image, DebugImage};
    let mut r = common::renderer();
    let scene = vsao::scene::builtin("default").unwrap();
    let view = common::view(scene.camera.unwrap(), 96, 72);
    let s = Settings { radius: 1.0, samples: 4, ..Settings::default() };
    common::render_ao(&mut r, &scene.mesh, &view, &s, vsao::Method::VsaoFull);
    let image = debug_image(&r, DebugImage::WorldGrid).unwrap();
    let count = |rgb: [u8; 3]| image.rgb.chunks_exact(3).filter(|p| *p == rgb).count();
    let (white, grey, red) = (count([255; 3]), count([128; 3]), count([255, 0, 0]));
    eprintln!("default scene: {white} pixels in a set voxel, {grey} beside one, {red} in neither");
    assert_eq!(red, 0);
    assert!(white > 20 * grey && white > 96 * 72 / 2, "{white} white, {grey} grey");
    // Without the grid there is no image of it.
    common::render_ao(&mut r, &scene.mesh, &view, &Settings { world_grid: false, ..s }, vsao::Method::VsaoFull);
    assert!(debug_image(&r, DebugImage::WorldGrid).is_err());
    // A floor whose buffers the build cannot read is missing from the grid (which holds the box
    // beside it), and shows.
    let geometry = unreadable_floor(r.context(), true);
    let above = vsao::Camera { eye: Vec3::new(0.0, 2.0, 0.5), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 50.0, near: 0.1, far: 10.0 };
    r.render(&vsao::FrameInput::new(&geometry, &common::view(above, 48, 48), &s, vsao::Method::VsaoFull)).unwrap();
    let image = debug_image(&r, DebugImage::WorldGrid).unwrap();
    assert!(image.rgb.chunks_exact(3).filter(|p| *p == [255, 0, 0]).count() > 500, "the left-out floor shows red");
}

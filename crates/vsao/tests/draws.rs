//! Geometry as engines hold it (`SceneGeometry::from_draws`): several draws, interleaved or
//! separate vertex streams at any stride and offset, `u16` and `u32` indices, a base vertex, and
//! instances with their own world transforms, against the same triangles uploaded as one mesh.

use glam::{Mat3, Mat4, Vec3};
use vsao::geometry::{Draw, VertexStream};
use vsao::scene::{shapes, Bounds, Mesh};
use vsao::{Camera, GpuContext, Method, Renderer, SceneGeometry, Settings, View};

fn buffer(ctx: &GpuContext, bytes: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    // Buffer sizes are multiples of 4 bytes; storage usage lets the world grid's build read them.
    let mut padded = bytes.to_vec();
    padded.resize(bytes.len().div_ceil(4) * 4, 0);
    let usage = usage | wgpu::BufferUsages::STORAGE;
    wgpu::util::DeviceExt::create_buffer_init(&ctx.device, &wgpu::util::BufferInitDescriptor { label: None, contents: &padded, usage })
}

/// `mesh` with `transform` applied on the CPU: positions by it, normals by its inverse transpose.
fn moved(mesh: &Mesh, transform: Mat4) -> Mesh {
    let normal = Mat3::from_mat4(transform).inverse().transpose();
    let mut m = mesh.clone();
    m.positions = mesh.positions.iter().map(|&p| transform.transform_point3(p)).collect();
    m.normals = mesh.normals.iter().map(|&n| (normal * n).normalize()).collect();
    m
}

/// A floor slab and a box, the box placed twice. Every coordinate and transform is a short dyadic
/// number (scale 2 along y, a quarter turn, translations in halves), so that the GPU's transform
/// and the CPU's give the same floats, whatever order the products are summed in.
struct Parts {
    floor: Mesh,
    cube: Mesh,
    instances: [Mat4; 2],
}

fn parts() -> Parts {
    let floor = shapes::cuboid(Vec3::new(-4.0, -0.25, -4.0), Vec3::new(4.0, 0.0, 4.0));
    let cube = shapes::cuboid(Vec3::new(-0.75, 0.0625, -0.75), Vec3::new(0.75, 0.75, 0.75));
    let second = Mat4::from_translation(Vec3::new(2.0, 0.0, 0.5))
        * Mat4::from_cols_array(&[0.0, 0.0, -1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    Parts { floor, cube, instances: [Mat4::from_translation(Vec3::new(-1.0, 0.0, -0.5)), second] }
}

fn whole(p: &Parts) -> Mesh {
    let mut m = p.floor.clone();
    for t in p.instances {
        m.append(&moved(&p.cube, t));
    }
    m
}

/// The floor as a `u32` draw of its own packed buffers with a base vertex; the box as one `u16`
/// draw of an interleaved buffer (position, padding, normal: 28 bytes a vertex) with two instances.
fn as_draws(ctx: &GpuContext, p: &Parts) -> Vec<Draw> {
    let base = 5u32;
    let mut positions = vec![Vec3::splat(9.0); base as usize];
    positions.extend(&p.floor.positions);
    let mut normals = vec![Vec3::Y; base as usize];
    normals.extend(&p.floor.normals);
    let floor = Draw {
        positions: VertexStream::packed(buffer(ctx, bytemuck::cast_slice(&positions), wgpu::BufferUsages::VERTEX)),
        normals: VertexStream::packed(buffer(ctx, bytemuck::cast_slice(&normals), wgpu::BufferUsages::VERTEX)),
        indices: buffer(ctx, bytemuck::cast_slice(&p.floor.indices), wgpu::BufferUsages::INDEX),
        index_format: wgpu::IndexFormat::Uint32,
        index_range: 0..p.floor.indices.len() as u32,
        base_vertex: base as i32,
        instances: vec![Mat4::IDENTITY],
        sheet: false,
    };
    let mut interleaved = Vec::<f32>::new();
    for (q, n) in p.cube.positions.iter().zip(&p.cube.normals) {
        interleaved.extend_from_slice(&[q.x, q.y, q.z, 0.0, n.x, n.y, n.z]);
    }
    let vertices = buffer(ctx, bytemuck::cast_slice(&interleaved), wgpu::BufferUsages::VERTEX);
    // Two unused triangles first: the draw's index range starts past them.
    let mut indices: Vec<u16> = vec![0; 6];
    indices.extend(p.cube.indices.iter().map(|&i| i as u16));
    let cube = Draw {
        positions: VertexStream { buffer: vertices.clone(), offset: 0, stride: 28 },
        normals: VertexStream { buffer: vertices, offset: 16, stride: 28 },
        indices: buffer(ctx, bytemuck::cast_slice(&indices), wgpu::BufferUsages::INDEX),
        index_format: wgpu::IndexFormat::Uint16,
        index_range: 6..indices.len() as u32,
        base_vertex: 0,
        instances: p.instances.to_vec(),
        sheet: false,
    };
    vec![floor, cube]
}

fn view_of(mesh: &Mesh) -> View {
    let mut cam = Camera::frame(&mesh.bounds(), 4.0 / 3.0);
    cam.eye = Vec3::new(3.0, 4.0, 6.0);
    cam.target = Vec3::new(0.5, 0.0, 0.0);
    cam.fit_near_far(&mesh.bounds());
    View::new(cam, 96, 72)
}

#[test]
fn draws_as_engines_hold_them_give_the_meshs_image() {
    let ctx = GpuContext::new_headless().unwrap();
    let mut r = Renderer::new(ctx.clone()).unwrap();
    let p = parts();
    let mesh = whole(&p);
    let view = view_of(&mesh);
    let settings = Settings { radius: 1.0, samples: 8, ..Settings::default() };
    let mine = SceneGeometry::upload_plain(&ctx, &mesh).unwrap();
    let theirs = SceneGeometry::from_draws(&ctx, as_draws(&ctx, &p), mesh.bounds()).unwrap();
    for method in [Method::Vsao, Method::VsaoFull, Method::Gtao] {
        r.render(&vsao::FrameInput::new(&mine, &view, &settings, method)).unwrap();
        let (want_ao, want_n, (want_grid, _)) =
            (r.last_frame().read_ao().unwrap(), r.last_frame().read_normals().unwrap(), r.last_frame().read_voxels().unwrap());
        let stats = r.render(&vsao::FrameInput::new(&theirs, &view, &settings, method)).unwrap();
        let (got_ao, got_n, (got_grid, _)) =
            (r.last_frame().read_ao().unwrap(), r.last_frame().read_normals().unwrap(), r.last_frame().read_voxels().unwrap());
        assert_eq!(got_n, want_n, "{}: the G-buffer's normals (the non-uniform scale's through the normals' matrix)", method.name());
        assert_eq!(got_ao, want_ao, "{}: the AO", method.name());
        if method.uses_voxels() {
            assert_eq!(got_grid, want_grid, "the voxel grid");
            assert_eq!((stats.voxels.components.closed, stats.voxels.components.open), (2, 0), "two closed draws");
        }
    }
    // Something is there to compare: the boxes occlude the floor around them.
    let ao = r.last_frame().read_ao().unwrap();
    assert!(ao.value.iter().zip(&ao.covered).any(|(&v, &c)| c && v < 0.7));
}

/// An instance whose transform mirrors reverses its triangles' winding on screen; the G-buffer
/// decides their side by that winding, turned back, so the mirrored box shades as the same box
/// mirrored on the CPU (`Mesh::transform`, which rewinds it): the same normals and the same AO.
#[test]
fn a_mirroring_instance_shades_as_its_mirrored_mesh() {
    let ctx = GpuContext::new_headless().unwrap();
    let mut r = Renderer::new(ctx.clone()).unwrap();
    let mut p = parts();
    p.instances = [p.instances[0], Mat4::from_translation(Vec3::new(1.5, 0.0, 0.5)) * Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0))];
    let mut mesh = p.floor.clone();
    for t in p.instances {
        let mut cube = p.cube.clone();
        cube.transform(t);
        mesh.append(&cube);
    }
    let view = view_of(&mesh);
    let settings = Settings { radius: 1.0, samples: 8, ..Settings::default() };
    let mine = SceneGeometry::upload_plain(&ctx, &mesh).unwrap();
    let theirs = SceneGeometry::from_draws(&ctx, as_draws(&ctx, &p), mesh.bounds()).unwrap();
    r.render(&vsao::FrameInput::new(&mine, &view, &settings, Method::Vsao)).unwrap();
    let (want_ao, want_n) = (r.last_frame().read_ao().unwrap(), r.last_frame().read_normals().unwrap());
    r.render(&vsao::FrameInput::new(&theirs, &view, &settings, Method::Vsao)).unwrap();
    let (got_ao, got_n) = (r.last_frame().read_ao().unwrap(), r.last_frame().read_normals().unwrap());
    let differ = got_n.iter().zip(&want_n).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "{differ} pixels' G-buffer normals differ");
    let differ = got_ao.value.iter().zip(&want_ao.value).filter(|(a, b)| a != b).count();
    assert!(differ == 0 && got_ao.covered == want_ao.covered, "{differ} pixels' AO differ");
    // The mirrored box's faces are seen, facing the camera.
    let camera_side = view.view_from_world.transform_vector3(Vec3::X);
    assert!(got_n.iter().filter(|n| n.dot(camera_side) > 0.9).count() > 50, "the boxes' +x faces");
}

/// A draw marked as a sheet is voxelized as the robust path voxelizes an open sheet of a mesh: a
/// shell behind it, the same grid bit for bit.
#[test]
fn a_sheet_draw_is_voxelized_as_a_meshs_sheet() {
    let ctx = GpuContext::new_headless().unwrap();
    let mut r = Renderer::new(ctx.clone()).unwrap();
    let cube = shapes::cuboid(Vec3::new(-0.5, 0.25, -0.5), Vec3::new(0.5, 1.25, 0.5));
    let plane = shapes::quad(Vec3::new(-3.0, 0.0, 3.0), Vec3::new(6.0, 0.0, 0.0), Vec3::new(0.0, 0.0, -6.0));
    let mut mesh = cube.clone();
    mesh.append(&plane);
    let view = view_of(&mesh);
    let settings = Settings { radius: 1.0, samples: 8, ..Settings::default() };
    let draw = |m: &Mesh, sheet| Draw {
        positions: VertexStream::packed(buffer(&ctx, bytemuck::cast_slice(&m.positions), wgpu::BufferUsages::VERTEX)),
        normals: VertexStream::packed(buffer(&ctx, bytemuck::cast_slice(&m.normals), wgpu::BufferUsages::VERTEX)),
        indices: buffer(&ctx, bytemuck::cast_slice(&m.indices), wgpu::BufferUsages::INDEX),
        index_format: wgpu::IndexFormat::Uint32,
        index_range: 0..m.indices.len() as u32,
        base_vertex: 0,
        instances: vec![Mat4::IDENTITY],
        sheet,
    };
    let uploaded = SceneGeometry::upload(&ctx, &mesh).unwrap();
    let s = r.render(&vsao::FrameInput::new(&uploaded, &view, &settings, Method::VsaoFull)).unwrap();
    assert_eq!((s.voxels.components.closed, s.voxels.components.open), (1, 1), "the mesh: a closed box and an open sheet");
    let (want, _) = r.last_frame().read_voxels().unwrap();
    let want_ao = r.last_frame().read_ao().unwrap();
    let draws = SceneGeometry::from_draws(&ctx, vec![draw(&cube, false), draw(&plane, true)], mesh.bounds()).unwrap();
    r.render(&vsao::FrameInput::new(&draws, &view, &settings, Method::VsaoFull)).unwrap();
    let (got, _) = r.last_frame().read_voxels().unwrap();
    assert_eq!(got, want, "the same grid");
    assert_eq!(r.last_frame().read_ao().unwrap(), want_ao);
    // The sheet has a shell: some column holds bins behind the plane alone.
    assert!(got.iter().any(|&w| w != 0));
}

#[test]
fn impossible_draws_are_refused_by_name() {
    let ctx = GpuContext::new_headless().unwrap();
    let p = parts();
    let bounds = whole(&p).bounds();
    type Spoil = Box<dyn Fn(&mut Draw)>;
    let cases: [(&str, Spoil); 5] = [
        ("`draws[1].positions.stride` 10", Box::new(|d| d.positions.stride = 10)),
        ("`draws[1].normals.offset` 6", Box::new(|d| d.normals.offset = 6)),
        ("`draws[1].index_range`", Box::new(|d| d.index_range.end -= 1)),
        ("`draws[1].instances`: a draw needs", Box::new(|d| d.instances.clear())),
        ("`draws[1].instances[1]`", Box::new(|d| d.instances[1] = Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0)))),
    ];
    for (needle, spoil) in cases {
        let mut draws = as_draws(&ctx, &p);
        spoil(&mut draws[1]);
        let e = SceneGeometry::from_draws(&ctx, draws, bounds).err().expect(needle).to_string();
        assert!(e.contains(needle), "{e} should name {needle}");
    }
    let inverted = Bounds { min: bounds.max, max: bounds.min };
    assert!(SceneGeometry::from_draws(&ctx, as_draws(&ctx, &p), inverted).err().unwrap().to_string().contains("`bounds`"));
}

#[test]
fn instances_moved_in_place_give_the_image_of_draws_made_where_they_went() {
    // The box's two instances moved by `set_instances` on the geometry of their old places: the
    // same image as draws made with the new places (the world grid off, since a grid built for
    // the old places is kept by design, docs/bevy.md), and the geometry keeps its identity.
    let ctx = GpuContext::new_headless().unwrap();
    let mut r = Renderer::new(ctx.clone()).unwrap();
    let p = parts();
    let mesh = whole(&p);
    let view = view_of(&mesh);
    let settings = Settings { radius: 1.0, samples: 8, world_grid: false, ..Settings::default() };
    let shift = Mat4::from_translation(Vec3::new(0.5, 0.0, -0.5));
    let there = Parts { instances: p.instances.map(|m| shift * m), ..parts() };
    let bounds = |p: &Parts| whole(p).bounds();
    let mut moved = SceneGeometry::from_draws(&ctx, as_draws(&ctx, &p), bounds(&p)).unwrap();
    r.render(&vsao::FrameInput::new(&moved, &view, &settings, Method::VsaoFull)).unwrap();
    moved.set_instances(&ctx, &[vec![Mat4::IDENTITY], there.instances.to_vec()], bounds(&there)).unwrap();
    r.render(&vsao::FrameInput::new(&moved, &view, &settings, Method::VsaoFull)).unwrap();
    let (got_ao, (got_grid, _)) = (r.last_frame().read_ao().unwrap(), r.last_frame().read_voxels().unwrap());
    let made = SceneGeometry::from_draws(&ctx, as_draws(&ctx, &there), bounds(&there)).unwrap();
    r.render(&vsao::FrameInput::new(&made, &view, &settings, Method::VsaoFull)).unwrap();
    let (want_ao, (want_grid, _)) = (r.last_frame().read_ao().unwrap(), r.last_frame().read_voxels().unwrap());
    assert_eq!(got_grid, want_grid, "the voxel grid of the new places");
    assert_eq!(got_ao, want_ao, "the AO of the new places");
    let wrong = moved.set_instances(&ctx, &[vec![Mat4::IDENTITY], vec![Mat4::IDENTITY]], bounds(&there));
    assert!(wrong.is_err_and(|e| e.to_string().contains("`instances[1]`")), "a draw's count cannot change");
    let singular = moved.set_instances(&ctx, &[vec![Mat4::ZERO], there.instances.to_vec()], bounds(&there));
    assert!(singular.is_err_and(|e| e.to_string().contains("`instances[0][0]`")));
}

//! The embed example's scene as the engine holds it, its camera and vsao's settings: shared
//! with the test that checks the example's image against vsao's own render of the same view.

use glam::Vec3;

/// The engine's image size.
pub const SIZE: (u32, u32) = (512, 384);
/// The red channel of the shading pass's albedo (main.rs's `SHADE_WGSL`).
#[allow(dead_code)]
pub const ALBEDO_RED: f32 = 0.8;

/// The settings vsao renders with: the temporal preset, whose frames blend into a history.
pub fn settings() -> vsao::Settings {
    vsao::Settings { radius: 1.0, ..vsao::Settings::temporal() }
}

/// The view of frame `frame`: the camera orbits the scene, a new view every frame.
pub fn view(frame: usize) -> vsao::View {
    let angle = 0.6 + 0.01 * frame as f32;
    let camera = vsao::Camera {
        eye: Vec3::new(5.0 * angle.cos(), 2.5, 5.0 * angle.sin()),
        target: Vec3::new(0.0, 0.5, 0.0),
        up: Vec3::Y,
        fov_y_deg: 45.0,
        near: 0.5,
        far: 20.0,
    };
    vsao::View::new(camera, SIZE.0, SIZE.1)
}

/// The engine's geometry as engines hold it: one interleaved vertex buffer (position, normal and
/// texture coordinates, 32 bytes a vertex) and one `u16` index buffer for two meshes, a floor slab
/// and a box; the box drawn twice, as two instances (one turned by 45°). All three are closed and
/// apart, as vsao's parity voxelization of a caller's draws needs.
pub fn engine_geometry(ctx: &vsao::GpuContext) -> Result<vsao::SceneGeometry, Box<dyn std::error::Error>> {
    let floor = vsao::scene::shapes::cuboid(Vec3::new(-3.0, -0.2, -3.0), Vec3::new(3.0, 0.0, 3.0));
    let cube = vsao::scene::shapes::cuboid(Vec3::new(-0.7, 0.01, -0.7), Vec3::new(0.7, 1.4, 0.7));
    let (mut vertices, mut indices) = (Vec::<f32>::new(), Vec::<u16>::new());
    let mut ranges = Vec::new();
    for mesh in [&floor, &cube] {
        let base = (vertices.len() / 8) as u16;
        let start = indices.len() as u32;
        for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
            vertices.extend_from_slice(&[p.x, p.y, p.z, n.x, n.y, n.z, 0.0, 0.0]);
        }
        indices.extend(mesh.indices.iter().map(|&i| base + i as u16));
        ranges.push(start..indices.len() as u32);
    }
    // wgpu wants buffer sizes in multiples of 4 bytes.
    if indices.len() % 2 == 1 {
        indices.push(0);
    }
    let buffer = |label, bytes: &[u8], usage| {
        wgpu::util::DeviceExt::create_buffer_init(
            &ctx.device,
            &wgpu::util::BufferInitDescriptor { label: Some(label), contents: bytes, usage },
        )
    };
    // STORAGE as well, so that the world grid's build can read them.
    let storage = wgpu::BufferUsages::STORAGE;
    let vertex_buffer = buffer("engine_vertices", bytemuck::cast_slice(&vertices), wgpu::BufferUsages::VERTEX | storage);
    let index_buffer = buffer("engine_indices", bytemuck::cast_slice(&indices), wgpu::BufferUsages::INDEX | storage);
    let draw = |range: std::ops::Range<u32>, instances: Vec<glam::Mat4>| vsao::geometry::Draw {
        positions: vsao::geometry::VertexStream { buffer: vertex_buffer.clone(), offset: 0, stride: 32 },
        normals: vsao::geometry::VertexStream { buffer: vertex_buffer.clone(), offset: 12, stride: 32 },
        indices: index_buffer.clone(),
        index_format: wgpu::IndexFormat::Uint16,
        index_range: range,
        base_vertex: 0,
        instances,
        sheet: false,
    };
    let turned = glam::Mat4::from_translation(Vec3::new(1.8, 0.0, 0.3)) * glam::Mat4::from_rotation_y(std::f32::consts::FRAC_PI_4);
    let draws = vec![draw(ranges[0].clone(), vec![glam::Mat4::IDENTITY]), draw(ranges[1].clone(), vec![glam::Mat4::IDENTITY, turned])];
    let bounds = vsao::scene::Bounds { min: Vec3::new(-3.0, -0.2, -3.0), max: Vec3::new(3.0, 1.4, 3.0) };
    Ok(vsao::SceneGeometry::from_draws(ctx, draws, bounds)?)
}

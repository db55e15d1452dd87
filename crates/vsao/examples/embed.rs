//! Embedding vsao in an engine: the engine owns the wgpu device and the scene's buffers; vsao
//! records its passes on that device and reads those buffers.
//!
//!     cargo run -p vsao --example embed -- out.png

use glam::Vec3;
use wgpu::util::DeviceExt;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "embed.png".into());

    // --- The engine's side: its instance, adapter and device, created its own way. ---
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))?;
    // Ask for what vsao can use, where the adapter has it; none of it is required.
    let features = adapter.features() & vsao::gpu::OPTIONAL_FEATURES;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("engine_device"),
        required_features: features,
        required_limits: adapter.limits(),
        ..Default::default()
    }))?;

    // The engine's geometry in its own buffers: a floor slab and a box resting on it.
    let mut mesh = vsao::scene::shapes::cuboid(Vec3::new(-3.0, -0.2, -3.0), Vec3::new(3.0, 0.0, 3.0));
    mesh.append(&vsao::scene::shapes::cuboid(Vec3::new(-0.7, 0.01, -0.7), Vec3::new(0.7, 1.4, 0.7)));
    let buffer = |label, bytes: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents: bytes, usage })
    };
    // Both are closed and apart, so plain parity voxelizes them right.
    let geometry = vsao::SceneGeometry::from_buffers(
        buffer("engine_positions", bytemuck::cast_slice(&mesh.positions), wgpu::BufferUsages::VERTEX),
        buffer("engine_normals", bytemuck::cast_slice(&mesh.normals), wgpu::BufferUsages::VERTEX),
        buffer("engine_indices", bytemuck::cast_slice(&mesh.indices), wgpu::BufferUsages::INDEX),
        mesh.indices.len() as u32,
        mesh.bounds(),
    );

    // --- vsao on the engine's device. ---
    let ctx = vsao::GpuContext::from_device(device, queue, adapter.get_info());
    let mut renderer = vsao::Renderer::new(ctx)?;
    let camera = vsao::Camera {
        eye: Vec3::new(3.0, 2.5, 4.0),
        target: Vec3::new(0.0, 0.5, 0.0),
        up: Vec3::Y,
        fov_y_deg: 45.0,
        near: 0.5,
        far: 20.0,
    };
    let view = vsao::View::new(camera, 512, 384);
    let settings = vsao::Settings { radius: 1.0, ..vsao::Settings::medium() };
    let stats = renderer.render(&geometry, &view, &settings, vsao::Method::VsaoFull)?;
    // An engine would bind the visibility texture directly; here it is read back and saved.
    let ao = renderer.read_ao()?;
    vsao::image_io::write_ao_png(std::path::Path::new(&out), &ao)?;
    println!("mean visibility {:.3}, GPU total {:?} ms -> {out}", ao.mean_covered().unwrap_or(1.0), stats.timings.total_ms());
    Ok(())
}

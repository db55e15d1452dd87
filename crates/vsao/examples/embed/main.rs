//! Embedding vsao in an engine's frame. The engine owns everything: a device created with
//! WebGPU's default limits, the scene's buffers, the command encoder and the submission. Every
//! frame vsao records its passes into the engine's encoder and returns; the engine then binds the
//! AO texture in a shading pass of its own and submits. The scene is drawn from the engine's own
//! buffers: interleaved vertices, 16-bit indices, instances. Nothing waits until the last frame, whose
//! shaded image is read back and saved.
//!
//! The scene, its views and its settings are in `scene.rs`.
//!
//!     cargo run --release -p vsao --example embed -- out.png [FRAMES]

use std::time::Instant;

mod scene;

/// The engine's shading pass: a grey albedo lit by ambient light, scaled by the AO.
const SHADE_WGSL: &str = "
@group(0) @binding(0) var ao: texture_2d<f32>;
@group(0) @binding(1) var shaded: texture_storage_2d<rgba8unorm, write>;

@compute @workgroup_size(8, 8)
fn shade(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= textureDimensions(ao)) {
        return;
    }
    let albedo = vec3f(0.8, 0.78, 0.75); // scene::ALBEDO_RED, then green and blue
    textureStore(shaded, id.xy, vec4f(albedo * textureLoad(ao, id.xy, 0).r, 1.0));
}
";

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = args.next().unwrap_or_else(|| "embed.png".into());
    let frames: usize = args.next().map(|f| f.parse()).transpose()?.unwrap_or(100);
    if frames == 0 {
        return Err("FRAMES must be at least 1".into());
    }

    // --- The engine's side: its instance, adapter and device, with WebGPU's default limits. ---
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))?;
    // Ask for what vsao can use, where the adapter has it; none of it is required.
    let features = adapter.features() & vsao::OPTIONAL_FEATURES;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("engine_device"),
        required_features: features,
        required_limits: wgpu::Limits::default(),
        ..Default::default()
    }))?;

    let (width, height) = scene::SIZE;
    let shaded = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("engine_shaded"),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let shade_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("engine_shade"),
        source: wgpu::ShaderSource::Wgsl(SHADE_WGSL.into()),
    });
    let shade = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("engine_shade"),
        layout: None,
        module: &shade_module,
        entry_point: Some("shade"),
        compilation_options: Default::default(),
        cache: None,
    });

    // --- vsao on the engine's device: it leaves the device's error handlers alone. ---
    let ctx = vsao::GpuContext::from_device(device.clone(), queue.clone(), adapter.get_info());
    let geometry = scene::engine_geometry(&ctx)?;
    let mut renderer = vsao::Renderer::new(ctx)?;
    renderer.set_frame_timing(true);
    let settings = scene::settings();
    let mut shade_group = None;
    let mut record_ms = Vec::with_capacity(frames);
    let mut previous: Option<vsao::View> = None;
    for frame in 0..frames {
        // The camera orbits: every frame is a new view. Each frame carries its index (its sample
        // directions) and the engine's last view, which the history is reprojected from; the
        // first frame is a camera cut, with no history.
        let view = scene::view(frame);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("engine_frame") });
        let start = Instant::now();
        let input = vsao::FrameInput::new(&geometry, &view, &settings, vsao::Method::Vsao).with_frame_index(frame as u32);
        let input = match &previous {
            Some(last) => input.with_previous_view(last),
            None => input.with_camera_cut(),
        };
        renderer.encode(&mut encoder, &input)?;
        previous = Some(view);
        record_ms.push(start.elapsed().as_secs_f64() * 1e3);
        // The AO texture is made with the first frame and kept: bind it once.
        let group = shade_group.get_or_insert_with(|| {
            let ao = renderer.ao_output().expect("a frame was recorded");
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("engine_shade"),
                layout: &shade.get_bind_group_layout(0),
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(ao.texture_view) },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(&shaded.create_view(&Default::default())),
                    },
                ],
            })
        });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("engine_shade"), timestamp_writes: None });
            pass.set_pipeline(&shade);
            pass.set_bind_group(0, &*group, &[]);
            pass.dispatch_workgroups(width.div_ceil(8), height.div_ceil(8), 1);
        }
        queue.submit([encoder.finish()]);
    }

    // --- The last frame, read back: the shaded image, as a grey PNG of its red channel. ---
    let row = (4 * width).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("engine_readback"),
        size: (row * height) as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        shaded.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: None },
        },
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
    );
    queue.submit([encoder.finish()]);
    readback.slice(..).map_async(wgpu::MapMode::Read, |_| {});
    device.poll(wgpu::PollType::wait_indefinitely())?;
    let value: Vec<f32> = {
        let bytes = readback.slice(..).get_mapped_range()?;
        (0..height).flat_map(|y| (0..width).map(move |x| (y * row + 4 * x) as usize)).map(|i| bytes[i] as f32 / 255.0).collect()
    };
    let image = vsao::image_io::AoImage { width, height, covered: vec![true; value.len()], value };
    vsao::image_io::write_ao_png(std::path::Path::new(&out), &image)?;

    record_ms.sort_by(f64::total_cmp);
    let timings = renderer.frame_timings();
    println!(
        "{frames} frames of {width}x{height} recorded into the engine's encoder: vsao's recording {:.3} ms a frame on the CPU (median; slowest {:.2} ms), GPU stages of a recent frame {} -> {out}",
        record_ms[record_ms.len() / 2],
        record_ms.last().copied().unwrap_or(0.0),
        timings.and_then(|t| t.total_ms()).map_or_else(|| "unavailable (no timestamp queries)".to_string(), |ms| format!("{ms:.1} ms")),
    );
    Ok(())
}

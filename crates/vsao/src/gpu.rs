//! The GPU context: a headless device of our own, or a caller's device that vsao renders into.

use std::sync::{Arc, Mutex};

use crate::error::{Error, Result};
use crate::shader::ShaderSource;

/// Features vsao uses when the adapter has them; none is required.
///
/// - `TIMESTAMP_QUERY`: per-stage GPU timings; without it timings are reported as unavailable.
/// - `DEPTH_CLIP_CONTROL`: the voxelization rasterizes geometry in front of the near plane instead
///   of clipping it, so a solid that crosses the near plane keeps its parity (§3).
pub const OPTIONAL_FEATURES: wgpu::Features =
    wgpu::Features::TIMESTAMP_QUERY.union(wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS).union(wgpu::Features::DEPTH_CLIP_CONTROL);

/// A device and queue vsao records its passes on, with what it knows of the adapter.
#[derive(Clone)]
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// Adapter name, driver and backend, for stats and `vsao info`.
    pub adapter_info: wgpu::AdapterInfo,
    /// GPU errors raised outside an error scope (device lost, say), kept to be reported as
    /// [`Error::Gpu`] at the next check instead of aborting the process.
    uncaptured: Arc<Mutex<Option<String>>>,
    /// The first error of a shader module vsao made ([`GpuContext::create_shader_module`]), with
    /// its lines given in their files: reported before the errors of the pipelines made from it.
    shader_error: Arc<Mutex<Option<String>>>,
    /// Buffers and textures vsao has created through this context (see [`GpuContext::created`]).
    created: Arc<[std::sync::atomic::AtomicU64; 2]>,
}

impl GpuContext {
    /// Creates a headless device. The adapter is chosen by wgpu's environment variables
    /// (`WGPU_BACKEND`, `WGPU_ADAPTER_NAME`, `WGPU_POWER_PREF`), else the default adapter, which
    /// on a machine without a GPU is Mesa's lavapipe.
    pub fn new_headless() -> Result<GpuContext> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        // Vulkan, Metal, DX12 (and the browser's WebGPU) unless WGPU_BACKEND says otherwise: GL
        // lacks the fragment-stage storage atomics the voxelization needs.
        desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(&instance, None)).map_err(|e| {
            Error::Adapter(format!(
                "{e} (install a Vulkan, Metal or DX12 driver; on headless Linux, Mesa's lavapipe: \
                     apt-get install mesa-vulkan-drivers)"
            ))
        })?;
        let info = adapter.get_info();
        let features = adapter.features() & OPTIONAL_FEATURES;
        // Take the adapter's own limits: the voxel grid wants the largest storage buffers it allows.
        let limits = adapter.limits();
        let desc = wgpu::DeviceDescriptor {
            label: Some("vsao_device"),
            required_features: features,
            required_limits: limits,
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        };
        let (device, queue) =
            pollster::block_on(adapter.request_device(&desc)).map_err(|e| Error::Adapter(format!("{}: {e}", info.name)))?;
        let ctx = GpuContext::from_device(device, queue, info);
        // The device is ours: its uncaptured errors and its loss become Error::Gpu at the next
        // check instead of wgpu's default panic.
        let sink = ctx.uncaptured.clone();
        ctx.device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut slot = sink.lock().unwrap_or_else(|p| p.into_inner());
            slot.get_or_insert_with(|| e.to_string());
        }));
        let lost = ctx.uncaptured.clone();
        ctx.device.set_device_lost_callback(move |reason, msg| {
            if reason != wgpu::DeviceLostReason::Destroyed {
                let mut slot = lost.lock().unwrap_or_else(|p| p.into_inner());
                slot.get_or_insert_with(|| format!("device lost: {msg}"));
            }
        });
        Ok(ctx)
    }

    /// Wraps a caller's device and queue. vsao uses whatever features and limits the device was
    /// created with: timestamps if it has `TIMESTAMP_QUERY`, near-plane handling if it has
    /// `DEPTH_CLIP_CONTROL`, grids split into as many slabs as its storage-buffer limit allows.
    /// The caller's uncaptured-error handler and device-lost callback stay the caller's: vsao's
    /// own errors come back from its calls, through error scopes around what it creates and
    /// records.
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue, adapter_info: wgpu::AdapterInfo) -> GpuContext {
        GpuContext { device, queue, adapter_info, uncaptured: Arc::default(), shader_error: Arc::default(), created: Arc::default() }
    }

    /// How many buffers and textures vsao has created on this context: a frame recorded with
    /// nothing changed since the last creates none.
    pub fn created(&self) -> (u64, u64) {
        let [b, t] = &*self.created;
        (b.load(std::sync::atomic::Ordering::Relaxed), t.load(std::sync::atomic::Ordering::Relaxed))
    }

    /// `Device::create_buffer`, counted.
    pub fn create_buffer(&self, desc: &wgpu::BufferDescriptor) -> wgpu::Buffer {
        self.created[0].fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.device.create_buffer(desc)
    }

    /// `DeviceExt::create_buffer_init`, counted.
    pub fn create_buffer_init(&self, desc: &wgpu::util::BufferInitDescriptor) -> wgpu::Buffer {
        self.created[0].fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        wgpu::util::DeviceExt::create_buffer_init(&self.device, desc)
    }

    /// `Device::create_texture`, counted.
    pub fn create_texture(&self, desc: &wgpu::TextureDescriptor) -> wgpu::Texture {
        self.created[1].fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.device.create_texture(desc)
    }

    /// `Device::create_shader_module` of a composed source. An error in it (naga's, which counts
    /// the lines of the whole source) is kept with its lines given in their files
    /// (`ShaderSource::map_message`), and reported as `Error::Gpu` by the enclosing
    /// [`GpuContext::scoped`] or the next [`GpuContext::check`].
    pub fn create_shader_module(&self, source: &ShaderSource) -> wgpu::ShaderModule {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = self.device.create_shader_module(source.descriptor());
        if let Some(e) = pollster::block_on(scope.pop()) {
            let mut slot = self.shader_error.lock().unwrap_or_else(|p| p.into_inner());
            slot.get_or_insert_with(|| source.map_message(&e.to_string()));
        }
        module
    }

    pub fn has_timestamps(&self) -> bool {
        self.device.features().contains(wgpu::Features::TIMESTAMP_QUERY)
    }

    pub fn has_depth_clip_control(&self) -> bool {
        self.device.features().contains(wgpu::Features::DEPTH_CLIP_CONTROL)
    }

    /// "name (backend, driver)" for stats and logs.
    pub fn adapter_label(&self) -> String {
        let i = &self.adapter_info;
        format!("{} ({:?}, {} {})", i.name, i.backend, i.driver, i.driver_info).trim_end().to_string()
    }

    /// Runs `f` inside validation and out-of-memory error scopes, so that a failed allocation or
    /// an invalid resource becomes an [`Error::Gpu`] naming `what`.
    pub fn scoped<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        let v = pollster::block_on(validation.pop());
        let o = pollster::block_on(oom.pop());
        if let Some(e) = o {
            return Err(Error::Gpu(format!("out of GPU memory in {what}: {e}")));
        }
        // A shader that does not compile invalidates the pipelines made from it: its own error is
        // the one that says what is wrong.
        if let Some(e) = Self::take(&self.shader_error) {
            return Err(Error::Gpu(format!("{what}: {e}")));
        }
        if let Some(e) = v {
            return Err(Error::Gpu(format!("{what}: {e}")));
        }
        self.check()?;
        Ok(value)
    }

    /// Waits for all submitted work, then reports any GPU error raised meanwhile.
    pub fn wait(&self) -> Result<()> {
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Error::Gpu(format!("waiting for the GPU: {e}")))?;
        self.check()
    }

    /// Reports a shader module's error, an uncaptured GPU error or a lost device, once.
    pub fn check(&self) -> Result<()> {
        match Self::take(&self.shader_error).or_else(|| Self::take(&self.uncaptured)) {
            Some(e) => Err(Error::Gpu(e)),
            None => Ok(()),
        }
    }

    fn take(slot: &Mutex<Option<String>>) -> Option<String> {
        slot.lock().unwrap_or_else(|p| p.into_inner()).take()
    }

    /// Reads a buffer back to the CPU, through a staging copy (`src` needs `COPY_SRC` usage).
    pub fn read_buffer(&self, src: &wgpu::Buffer) -> Result<Vec<u8>> {
        self.read_buffer_start(src, src.size())
    }

    /// Reads the first `size` bytes of a buffer back, as [`GpuContext::read_buffer`] reads it
    /// whole (`size` a multiple of 4).
    pub(crate) fn read_buffer_start(&self, src: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        let staging = self.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vsao_readback_buffer"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(src, 0, &staging, 0, size);
        self.queue.submit([enc.finish()]);
        self.map_and_read(&staging)
    }

    /// Maps a `MAP_READ` buffer, waits, and copies its bytes out.
    pub(crate) fn map_and_read(&self, staging: &wgpu::Buffer) -> Result<Vec<u8>> {
        let result = Arc::new(Mutex::new(None));
        let r = result.clone();
        staging.slice(..).map_async(wgpu::MapMode::Read, move |res| {
            *r.lock().unwrap_or_else(|p| p.into_inner()) = Some(res);
        });
        self.wait()?;
        match result.lock().unwrap_or_else(|p| p.into_inner()).take() {
            Some(Ok(())) => {}
            Some(Err(e)) => return Err(Error::Gpu(format!("reading back a buffer: {e}"))),
            None => return Err(Error::Gpu("reading back a buffer: the map never completed".into())),
        }
        let bytes = staging.slice(..).get_mapped_range().map_err(|e| Error::Gpu(format!("reading back a buffer: {e}")))?.to_vec();
        staging.unmap();
        Ok(bytes)
    }

    /// Reads a 2D texture of 4-byte texels back as raw bytes, rows tightly packed.
    pub fn read_texture(&self, tex: &wgpu::Texture) -> Result<Vec<u8>> {
        let (w, h) = (tex.width(), tex.height());
        let texel = tex.format().block_copy_size(None).ok_or_else(|| Error::Gpu("texture format has no copy size".into()))?;
        let row = w * texel;
        let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let staging = self.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vsao_readback_texture"),
            size: (padded * h) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            tex.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &staging,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(h) },
            },
            tex.size(),
        );
        self.queue.submit([enc.finish()]);
        let bytes = self.map_and_read(&staging)?;
        Ok(bytes.chunks(padded as usize).flat_map(|r| &r[..row as usize]).copied().collect())
    }
}

/// A compute pipeline of `entry` in `module`, labelled `label`.
pub(crate) fn compute_pipeline(
    ctx: &GpuContext,
    label: &str,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    entry: &str,
) -> wgpu::ComputePipeline {
    compute_pipeline_with_constants(ctx, label, layout, module, entry, &[])
}

/// As [`compute_pipeline`], with values for the shader's pipeline-overridable constants.
pub(crate) fn compute_pipeline_with_constants(
    ctx: &GpuContext,
    label: &str,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    entry: &str,
    constants: &[(&str, f64)],
) -> wgpu::ComputePipeline {
    ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
        cache: None,
    })
}

/// A compute-stage binding of a uniform buffer.
pub(crate) fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None },
        count: None,
    }
}

/// A compute-stage binding of a storage buffer, read-only or read-write.
pub(crate) fn storage_buffer_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A compute-stage binding of a 2D float texture read with `textureLoad` (no sampler).
pub(crate) fn texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A compute-stage binding of a 2D unsigned-integer texture read with `textureLoad`.
pub(crate) fn uint_texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Uint,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A compute-stage binding of a write-only 2D storage texture of `format`.
pub(crate) fn storage_texture_entry(binding: u32, format: wgpu::TextureFormat) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::StorageTexture {
            access: wgpu::StorageTextureAccess::WriteOnly,
            format,
            view_dimension: wgpu::TextureViewDimension::D2,
        },
        count: None,
    }
}

/// A single-sample, single-mip 2D texture.
pub(crate) fn texture_2d(
    ctx: &GpuContext,
    label: &str,
    width: u32,
    height: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    ctx.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

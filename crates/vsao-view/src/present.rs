//! What the viewer does with vsao's AO texture each frame: average it over frames while the view
//! is still (temporal accumulation), then draw the average, shaded or as it is, into the texture
//! the window shows.

use vsao::wgpu;

/// What the display pass shows of a pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shown {
    /// A grey surface lit by ambient light times AO and a key light (`vsao render --shaded`).
    Shaded = 0,
    /// Visibility itself, as the AO PNG holds it.
    Ao = 1,
    /// The G-buffer's view-space normals.
    Normals = 2,
    /// The G-buffer's view depth over the bin range.
    Depth = 3,
}

/// The display pass's inputs besides the textures.
#[derive(Clone, Copy, Debug)]
pub struct DisplayParams {
    pub shown: Shown,
    /// Columns left of `split` show side 0, the rest side 1 (`split` ≥ width: side 0 only).
    pub split: u32,
    /// Where the image starts in the guard-banded G-buffer ([`vsao::LastFrame::output_origin`]).
    pub origin: (u32, u32),
    /// The bin range, for the depth view.
    pub near: f32,
    pub far: f32,
}

/// The accumulation's uniforms, `struct Accumulate` of accumulate.wgsl ([`shader_source`]).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct AccumulateUniforms {
    width: u32,
    height: u32,
    /// Frames already averaged into the mean; 0 starts over.
    frames: u32,
    _pad: u32,
}

/// The display's uniforms, `struct Display` of display.wgsl ([`shader_source`]).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct DisplayUniforms {
    width: u32,
    height: u32,
    /// Where the image starts in the guard-banded G-buffer textures.
    origin_x: u32,
    origin_y: u32,
    /// A [`Shown`], as `u32` (`MODE_*` in display.wgsl).
    mode: u32,
    /// Pixels left of this column show side 0, the rest side 1 (width or more: no wipe).
    split: u32,
    near: f32,
    far: f32,
    light: [f32; 3],
    ambient: f32,
    albedo: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

/// The uniforms' structs, each field's WGSL type given once here: the shaders' declarations are
/// generated from them, and a test checks each field's WGSL offset against the Rust struct's.
fn shared_structs() -> [vsao::SharedStruct; 2] {
    [
        vsao::shared_struct!(AccumulateUniforms as Accumulate { width: "u32", height: "u32", frames: "u32", _pad: "u32" }),
        vsao::shared_struct!(DisplayUniforms as Display {
            width: "u32",
            height: "u32",
            origin_x: "u32",
            origin_y: "u32",
            mode: "u32",
            split: "u32",
            near: "f32",
            far: "f32",
            light: "vec3f",
            ambient: "f32",
            albedo: "f32",
            _pad0: "f32",
            _pad1: "f32",
            _pad2: "f32",
        }),
    ]
}

/// A viewer shader's source: the uniforms' structs and the display modes ([`Shown`]) declared from
/// the Rust side, then the file's own WGSL.
fn shader_source(file: &str) -> String {
    let mut out = String::new();
    for s in shared_structs() {
        out.push_str(&s.wgsl());
    }
    for (name, shown) in
        [("MODE_SHADED", Shown::Shaded), ("MODE_AO", Shown::Ao), ("MODE_NORMALS", Shown::Normals), ("MODE_DEPTH", Shown::Depth)]
    {
        out.push_str(&format!("const {name}: u32 = {}u;\n", shown as u32));
    }
    out.push_str(file);
    out
}

/// The format of the shown image: egui samples its textures as gamma-encoded 8-bit RGBA.
pub const SHOWN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// The two passes and the size-dependent buffers (a running mean per side of the wipe).
pub struct Present {
    accumulate: wgpu::ComputePipeline,
    display: wgpu::RenderPipeline,
    accumulate_uniforms: wgpu::Buffer,
    display_uniforms: wgpu::Buffer,
    size: (u32, u32),
    means: Option<[wgpu::Buffer; 2]>,
    target: Option<(wgpu::Texture, wgpu::TextureView)>,
}

fn uniform_buffer(device: &wgpu::Device, label: &str, size: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl Present {
    pub fn new(device: &wgpu::Device) -> Present {
        let accumulate_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("vsao_view_accumulate"),
            source: wgpu::ShaderSource::Wgsl(shader_source(include_str!("accumulate.wgsl")).into()),
        });
        let accumulate = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("vsao_view_accumulate"),
            layout: None,
            module: &accumulate_module,
            entry_point: Some("accumulate"),
            compilation_options: Default::default(),
            cache: None,
        });
        let display_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("vsao_view_display"),
            source: wgpu::ShaderSource::Wgsl(shader_source(include_str!("display.wgsl")).into()),
        });
        let display = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("vsao_view_display"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &display_module,
                entry_point: Some("fullscreen"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &display_module,
                entry_point: Some("show"),
                compilation_options: Default::default(),
                targets: &[Some(SHOWN_FORMAT.into())],
            }),
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            multiview_mask: None,
            cache: None,
        });
        Present {
            accumulate,
            display,
            accumulate_uniforms: uniform_buffer(device, "vsao_view_accumulate", size_of::<AccumulateUniforms>()),
            display_uniforms: uniform_buffer(device, "vsao_view_display", size_of::<DisplayUniforms>()),
            size: (0, 0),
            means: None,
            target: None,
        }
    }

    /// Makes the means and the shown image for `width` × `height` when the size changed; returns
    /// whether it did (the shown texture is then a new one).
    pub fn resize(&mut self, device: &wgpu::Device, width: u32, height: u32) -> bool {
        if self.size == (width, height) && self.target.is_some() {
            return false;
        }
        self.size = (width, height);
        let mean = |label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 4 * width as u64 * height as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        self.means = Some([mean("vsao_view_mean_a"), mean("vsao_view_mean_b")]);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("vsao_view_shown"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: SHOWN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        self.target = Some((texture, view));
        true
    }

    /// The shown image, for egui.
    pub fn shown(&self) -> Option<&wgpu::TextureView> {
        self.target.as_ref().map(|(_, v)| v)
    }

    /// The running mean of `side` (0 or 1): one f32 a pixel, row-major.
    pub fn mean(&self, side: usize) -> Option<&wgpu::Buffer> {
        self.means.as_ref().map(|m| &m[side])
    }

    /// Puts a still image into `side`'s mean (one visibility a pixel, row-major, the image's size),
    /// for the display to show as it shows an average; `false` where the size is not the image's.
    pub fn load(&self, queue: &wgpu::Queue, side: usize, values: &[f32]) -> bool {
        let Some(means) = &self.means else { return false };
        if values.len() != self.size.0 as usize * self.size.1 as usize {
            return false;
        }
        queue.write_buffer(&means[side], 0, bytemuck::cast_slice(values));
        true
    }

    /// Writes the uniforms of the next accumulation: `frames` already averaged (0 starts over).
    /// Queue writes take effect at the next submission, so both sides of one frame share them.
    pub fn set_frames(&self, queue: &wgpu::Queue, frames: u32) {
        let u = AccumulateUniforms { width: self.size.0, height: self.size.1, frames, _pad: 0 };
        queue.write_buffer(&self.accumulate_uniforms, 0, bytemuck::bytes_of(&u));
    }

    /// Records folding `ao` (vsao's output texture, the image's size) into side `side`'s mean.
    pub fn accumulate(&self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder, side: usize, ao: &wgpu::TextureView) {
        let Some(means) = &self.means else { return };
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vsao_view_accumulate"),
            layout: &self.accumulate.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: self.accumulate_uniforms.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(ao) },
                wgpu::BindGroupEntry { binding: 2, resource: means[side].as_entire_binding() },
            ],
        });
        let mut pass =
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("vsao_view_accumulate"), timestamp_writes: None });
        pass.set_pipeline(&self.accumulate);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(self.size.0.div_ceil(8), self.size.1.div_ceil(8), 1);
    }

    /// Records drawing the means into the shown image. `normals` and `depth` are vsao's G-buffer
    /// textures ([`vsao::LastFrame::gbuffer_textures`]).
    pub fn display(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        params: DisplayParams,
        normals: &wgpu::TextureView,
        depth: &wgpu::TextureView,
    ) {
        let (Some(means), Some((_, target))) = (&self.means, &self.target) else { return };
        let light = vsao::debug::shade_light();
        let u = DisplayUniforms {
            width: self.size.0,
            height: self.size.1,
            origin_x: params.origin.0,
            origin_y: params.origin.1,
            mode: params.shown as u32,
            split: params.split,
            near: params.near,
            far: params.far,
            light: light.to_array(),
            ambient: vsao::debug::SHADE_AMBIENT,
            albedo: vsao::debug::SHADE_ALBEDO,
            _pad0: 0.0,
            _pad1: 0.0,
            _pad2: 0.0,
        };
        queue.write_buffer(&self.display_uniforms, 0, bytemuck::bytes_of(&u));
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vsao_view_display"),
            layout: &self.display.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: self.display_uniforms.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: means[0].as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: means[1].as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(normals) },
                wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(depth) },
            ],
        });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("vsao_view_display"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.display);
        pass.set_bind_group(0, &group, &[]);
        pass.draw(0..3, 0..1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vsao::{GpuContext, Method, Renderer, Scene, SceneGeometry, Settings, View};

    /// Every field of the uniforms lies where the shaders read it: offset and size in WGSL (as
    /// naga lays out the generated declarations of both shaders) against the Rust struct's.
    #[test]
    fn uniform_layouts_match_the_shaders() {
        for file in [include_str!("accumulate.wgsl"), include_str!("display.wgsl")] {
            let source = shader_source(file);
            for s in shared_structs() {
                let mismatches = s.layout_mismatches(&source);
                assert!(mismatches.is_empty(), "{}", mismatches.join("\n"));
            }
        }
    }

    /// The GPU's running mean against the plain average of the same frames read back one by one.
    #[test]
    fn accumulation_is_the_average_of_the_frames() {
        let ctx = GpuContext::new_headless().expect("an adapter");
        let mut renderer = Renderer::new(ctx.clone()).unwrap();
        let framed = Scene::load("default").unwrap().framed(false, 48.0 / 32.0);
        let view = View::new(framed.camera, 48, 32);
        let geometry = SceneGeometry::upload(&ctx, &framed.scene.mesh).unwrap();
        let mut present = Present::new(&ctx.device);
        present.resize(&ctx.device, 48, 32);
        let frames = 5;
        let mut sum = vec![0f64; 48 * 32];
        let mut differ = false;
        for n in 0..frames {
            let settings = Settings { radius: framed.default_radius, seed: n, samples: 4, ..Settings::default() };
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            renderer.encode(&mut encoder, &vsao::FrameInput::new(&geometry, &view, &settings, Method::VsaoFull)).unwrap();
            present.set_frames(&ctx.queue, n);
            present.accumulate(&ctx.device, &mut encoder, 0, renderer.ao_output().unwrap().texture_view);
            ctx.queue.submit([encoder.finish()]);
            let ao = renderer.last_frame().read_ao().unwrap();
            for (s, &v) in sum.iter_mut().zip(&ao.value) {
                differ |= n > 0 && (*s / n as f64 - v as f64).abs() > 1e-3;
                *s += v as f64;
            }
        }
        assert!(differ, "the seeds give different frames, so the test averages something");
        let bytes = ctx.read_buffer(present.mean(0).unwrap()).unwrap();
        let mean: &[f32] = bytemuck::cast_slice(&bytes);
        // A running mean in f32 over 5 values in [0, 1]: each step rounds by at most 2^-24 of
        // a value below 1, and the rounding compounds over the steps.
        let tolerance = frames as f64 * 2f64.powi(-23);
        for (i, (&m, &s)) in mean.iter().zip(&sum).enumerate() {
            let expected = s / frames as f64;
            assert!((m as f64 - expected).abs() <= tolerance, "pixel {i}: {m} against {expected}");
        }
    }
}

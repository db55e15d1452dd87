//! G-buffer pass (§8 "Deferred Shading").
//!
//! Reads the scene geometry; writes, per pixel, the view depth (`R32Float`, 0 on background), the
//! view-space shading normal (`Rgba16Float`, w = 1 where covered) and the triangle's own normal in
//! the same format (the occlusion pass's plane of the surface's solid). View-space position is
//! rebuilt from view depth and the pixel's ray, so it is not stored. An engine with its own
//! G-buffer supplies textures in these formats instead of running this pass.

use crate::geometry::{normal_layout, position_layout, SceneGeometry, INSTANCE_LAYOUT};
use crate::gpu::{texture_2d, texture_entry, GpuContext};
use crate::shader::ShaderSource;
use crate::timing::{GpuTimer, Stage};

pub const DEPTH_VS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
pub const NORMAL_VS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The G-buffer textures of one image size, and the views the pass draws into.
pub struct GBuffer {
    pub depth_vs: wgpu::Texture,
    pub normal_vs: wgpu::Texture,
    /// The triangle's own (geometric) normal, turned towards the camera, in view space
    /// (`Rgba16Float`, w = 1 where covered), beside the interpolated shading normal of `normal_vs`.
    pub geometric_normal_vs: wgpu::Texture,
    /// Views of `depth_vs`, `normal_vs`, `geometric_normal_vs` and the depth-test texture.
    attachments: [wgpu::TextureView; 4],
}

impl GBuffer {
    pub fn new(ctx: &GpuContext, width: u32, height: u32) -> GBuffer {
        let make = |label, format, usage| texture_2d(ctx, label, width, height, format, usage);
        let color = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST;
        let depth_vs = make("vsao_gbuffer_depth_vs", DEPTH_VS_FORMAT, color);
        let normal_vs = make("vsao_gbuffer_normal_vs", NORMAL_VS_FORMAT, color);
        let geometric_normal_vs = make("vsao_gbuffer_geometric_normal_vs", NORMAL_VS_FORMAT, color);
        let depth = make("vsao_gbuffer_depth", DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
        let attachments = [&depth_vs, &normal_vs, &geometric_normal_vs, &depth].map(|t| t.create_view(&Default::default()));
        GBuffer { depth_vs, normal_vs, geometric_normal_vs, attachments }
    }
}

/// A pipeline that draws a draw's triangles of these (position, normal) strides with `gbuffer.wgsl`'s
/// vertex stage, both sides, the nearest fragment kept, into `targets` with fragment entry `entry`.
fn depth_tested(
    ctx: &GpuContext,
    module: &wgpu::ShaderModule,
    layout: &wgpu::PipelineLayout,
    label: &str,
    entry: &str,
    (position_stride, normal_stride): (u64, u64),
    targets: &[Option<wgpu::ColorTargetState>],
) -> wgpu::RenderPipeline {
    ctx.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[Some(position_layout(position_stride)), Some(INSTANCE_LAYOUT), Some(normal_layout(normal_stride))],
        },
        primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState { module, entry_point: Some(entry), compilation_options: Default::default(), targets }),
        multiview_mask: None,
        cache: None,
    })
}

pub(crate) struct GBufferPass {
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    /// One pipeline per (position stride, normal stride) of the draws seen so far.
    pipelines: std::collections::HashMap<(u64, u64), wgpu::RenderPipeline>,
    /// The second depth layer's (vbao-2layer): group 1 is the first layer's depth.
    second_layout: wgpu::PipelineLayout,
    pub first_layer_layout: wgpu::BindGroupLayout,
    second: std::collections::HashMap<(u64, u64), wgpu::RenderPipeline>,
}

/// The second depth layer of a frame (vbao-2layer): the nearest surface at least
/// `second_layer_gap` behind the first, as view depth, 0 where there is none.
pub struct SecondLayer {
    pub depth_vs: wgpu::Texture,
    /// Views of `depth_vs` and the depth-test texture.
    attachments: [wgpu::TextureView; 2],
    /// The first layer's depth, which the pass reads, and its bind group.
    pub first: wgpu::Texture,
    first_group: wgpu::BindGroup,
}

impl GBufferPass {
    pub fn new(ctx: &GpuContext, frame_layout: &wgpu::BindGroupLayout) -> GBufferPass {
        let device = &ctx.device;
        let module = ctx.create_shader_module(&shader());
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_gbuffer_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout)],
            immediate_size: 0,
        });
        let first_layer_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vsao_first_layer_layout"),
            entries: &[wgpu::BindGroupLayoutEntry { visibility: wgpu::ShaderStages::FRAGMENT, ..texture_entry(0) }],
        });
        let second_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_second_layer_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&first_layer_layout)],
            immediate_size: 0,
        });
        let mut pass =
            GBufferPass { module, layout, pipelines: Default::default(), second_layout, first_layer_layout, second: Default::default() };
        pass.prepare(ctx, 12, 12);
        pass
    }

    /// Whether the second layer's pipeline for these strides is made.
    pub fn has_second(&self, position_stride: u64, normal_stride: u64) -> bool {
        self.second.contains_key(&(position_stride, normal_stride))
    }

    /// Makes the second layer's pipeline for draws of these strides, once.
    pub fn prepare_second(&mut self, ctx: &GpuContext, position_stride: u64, normal_stride: u64) {
        let (module, layout) = (&self.module, &self.second_layout);
        self.second.entry((position_stride, normal_stride)).or_insert_with(|| {
            let target = Some(wgpu::ColorTargetState { format: DEPTH_VS_FORMAT, blend: None, write_mask: wgpu::ColorWrites::ALL });
            depth_tested(ctx, module, layout, "vsao_second_layer_pipeline", "fs_second_layer", (position_stride, normal_stride), &[target])
        });
    }

    /// The second layer's targets over `first` (the first layer's view depth, `R32Float`).
    pub fn second_layer(&self, ctx: &GpuContext, first: &wgpu::Texture) -> SecondLayer {
        let (w, h) = (first.width(), first.height());
        let depth_vs = texture_2d(
            ctx,
            "vsao_second_layer_depth_vs",
            w,
            h,
            DEPTH_VS_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
        );
        let depth = texture_2d(ctx, "vsao_second_layer_depth", w, h, DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
        let view = first.create_view(&Default::default());
        let first_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vsao_first_layer_group"),
            layout: &self.first_layer_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) }],
        });
        let attachments = [&depth_vs, &depth].map(|t| t.create_view(&Default::default()));
        SecondLayer { depth_vs, attachments, first: first.clone(), first_group }
    }

    /// Records the second depth layer (timed as part of the G-buffer).
    pub fn record_second(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &wgpu::BindGroup,
        geometry: &SceneGeometry,
        layer: &SecondLayer,
        timer: &mut GpuTimer,
    ) {
        let [depth_vs, depth] = &layer.attachments;
        let groups = [frame, &layer.first_group];
        let targets = Attachments { colors: &[depth_vs], depth };
        draw_depth_tested(encoder, "vsao_second_layer_pass", targets, &groups, &self.second, geometry, timer);
    }

    /// Whether the pipeline for these strides is made.
    pub fn has(&self, position_stride: u64, normal_stride: u64) -> bool {
        self.pipelines.contains_key(&(position_stride, normal_stride))
    }

    /// Makes the pipeline for draws of these strides, once.
    pub fn prepare(&mut self, ctx: &GpuContext, position_stride: u64, normal_stride: u64) {
        let (module, layout) = (&self.module, &self.layout);
        self.pipelines.entry((position_stride, normal_stride)).or_insert_with(|| {
            let target = |format| Some(wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL });
            let targets = [target(DEPTH_VS_FORMAT), target(NORMAL_VS_FORMAT), target(NORMAL_VS_FORMAT)];
            depth_tested(ctx, module, layout, "vsao_gbuffer_pipeline", "fs_main", (position_stride, normal_stride), &targets)
        });
    }

    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &wgpu::BindGroup,
        geometry: &SceneGeometry,
        gbuffer: &GBuffer,
        timer: &mut GpuTimer,
    ) {
        let [depth_vs, normal_vs, geometric_normal_vs, depth] = &gbuffer.attachments;
        let targets = Attachments { colors: &[depth_vs, normal_vs, geometric_normal_vs], depth };
        draw_depth_tested(encoder, "vsao_gbuffer_pass", targets, &[frame], &self.pipelines, geometry, timer);
    }
}

/// A depth-tested pass's colour attachments and depth buffer.
#[derive(Clone, Copy)]
struct Attachments<'a> {
    colors: &'a [&'a wgpu::TextureView],
    depth: &'a wgpu::TextureView,
}

/// Records one pass of every draw into `colors` (cleared to 0) and a depth buffer (cleared to
/// the far plane, not kept), each draw with the pipeline of its strides from `pipelines`; timed as
/// part of the G-buffer.
fn draw_depth_tested(
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    targets: Attachments,
    groups: &[&wgpu::BindGroup],
    pipelines: &std::collections::HashMap<(u64, u64), wgpu::RenderPipeline>,
    geometry: &SceneGeometry,
    timer: &mut GpuTimer,
) {
    let Attachments { colors, depth } = targets;
    let attachments: Vec<_> = colors
        .iter()
        .map(|&view| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT), store: wgpu::StoreOp::Store },
            })
        })
        .collect();
    let timestamp_writes = timer.render(encoder, Stage::GBuffer);
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &attachments,
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
            stencil_ops: None,
        }),
        timestamp_writes,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    for (i, g) in groups.iter().enumerate() {
        pass.set_bind_group(i as u32, *g, &[]);
    }
    for (k, d) in geometry.draws.iter().enumerate() {
        pass.set_pipeline(&pipelines[&(d.positions.stride, d.normals.stride)]);
        geometry.draw_instances(&mut pass, k, true);
    }
    drop(pass);
    timer.end(encoder);
}

/// The G-buffer's shader (its raster passes and the second layer's).
pub(crate) fn shader() -> ShaderSource {
    crate::shader_source!("vsao_gbuffer_shader", ["gbuffer.wgsl"])
}

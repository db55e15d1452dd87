//! The denoise stage: `passes` rounds of an edge-aware 3 × 3 filter over the AO
//! (`shaders/denoise.wgsl`), ping-ponging between the visibility texture and a scratch texture of
//! the same size, and ending in the visibility texture.
//!
//! Every method's AO goes through the same filter when [`crate::Settings::denoise`] is above 0, so
//! that VSAO and the screen-space baselines are compared on equal terms.

use crate::gpu::{compute_pipeline, storage_texture_entry, texture_entry, GpuContext};
use crate::occlusion::VISIBILITY_FORMAT;
use crate::timing::{per_pixel_pass, GpuTimer, Stage};

pub struct DenoisePass {
    pub layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

/// The two bind groups of one G-buffer and AO pair: visibility → scratch, scratch → visibility.
#[derive(Clone)]
pub struct DenoiseGroups {
    pub forth: wgpu::BindGroup,
    pub back: wgpu::BindGroup,
    /// The textures the groups filter between: the result ends in `visibility`.
    pub(crate) visibility: wgpu::Texture,
    pub(crate) scratch: wgpu::Texture,
}

impl DenoisePass {
    pub fn new(ctx: &GpuContext, frame_layout: &wgpu::BindGroupLayout) -> DenoisePass {
        let device = &ctx.device;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vsao_denoise_layout"),
            entries: &[texture_entry(0), texture_entry(1), texture_entry(2), storage_texture_entry(3, VISIBILITY_FORMAT)],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("vsao_denoise_shader"),
            source: wgpu::ShaderSource::Wgsl(crate::shader_source!("denoise.wgsl")),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_denoise_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = compute_pipeline(ctx, "vsao_denoise_pipeline", &pipeline_layout, &module, "denoise");
        DenoisePass { layout, pipeline }
    }

    /// Bind groups over a G-buffer, the visibility texture and the scratch texture.
    pub fn groups(
        &self,
        ctx: &GpuContext,
        depth_vs: &wgpu::Texture,
        normal_vs: &wgpu::Texture,
        visibility: &wgpu::Texture,
        scratch: &wgpu::Texture,
    ) -> DenoiseGroups {
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let (d, n, v, s) = (view(depth_vs), view(normal_vs), view(visibility), view(scratch));
        let group = |label, from: &wgpu::TextureView, to: &wgpu::TextureView| {
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&d) },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&n) },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(from) },
                    wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(to) },
                ],
            })
        };
        DenoiseGroups {
            forth: group("vsao_denoise_forth_group", &v, &s),
            back: group("vsao_denoise_back_group", &s, &v),
            visibility: visibility.clone(),
            scratch: scratch.clone(),
        }
    }

    /// Records `passes` rounds, leaving the result in the visibility texture (stage "denoise").
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &wgpu::BindGroup,
        groups: &DenoiseGroups,
        passes: u32,
        timer: &mut GpuTimer,
    ) {
        let (visibility, scratch) = (&groups.visibility, &groups.scratch);
        let size = (visibility.width(), visibility.height());
        for i in 0..passes {
            let group = if i % 2 == 0 { &groups.forth } else { &groups.back };
            per_pixel_pass(encoder, "vsao_denoise_pass", Stage::Denoise, &self.pipeline, &[frame, group], size, timer);
        }
        if passes % 2 == 1 {
            encoder.copy_texture_to_texture(scratch.as_image_copy(), visibility.as_image_copy(), visibility.size());
        }
    }
}

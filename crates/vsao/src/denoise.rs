//! The denoise stage: `passes` rounds of an edge-aware 3 × 3 filter over the AO
//! (`shaders/denoise.wgsl`), ping-ponging between the visibility texture and a scratch texture of
//! the same size, and ending in the visibility texture.
//!
//! Every method's AO goes through the same filter when [`crate::Settings::denoise`] is above 0, so
//! that VSAO and the screen-space baselines are compared on equal terms.
//!
//! **Smooth tiles.** Multiresolution VSAO computes AO per pixel only where refinement marked
//! level 0; elsewhere each pixel holds the upsampling's blend of coarser texels, which varies
//! smoothly over the 2^l pixels of a texel of level l and carries no per-pixel noise for a 3 × 3
//! filter to remove. The finest upsampling pass flags the [`TILE`] × [`TILE`] tiles within the
//! denoiser's reach (its passes, one pixel each) of a texel computed at level 0 and lists them,
//! and with `smooth_tiles` the filter runs, a workgroup a tile, only over that list: a pixel of
//! any other tile keeps its AO. The visibility is first copied into the scratch texture, so that
//! both textures hold it in the tiles no pass writes. The screen-space methods and `vsao-full`
//! compute every pixel and filter them all.

use crate::gpu::{compute_pipeline, storage_buffer_entry, storage_texture_entry, texture_entry, GpuContext};
use crate::shader::{ShaderSource, DISPATCH_BYTES, VISIBILITY_FORMAT};
use crate::timing::{compute_pass, per_pixel_pass, Dispatch, GpuTimer, Stage};

/// Pixels a side of the denoiser's tiles, `DENOISE_TILE` of the shaders ([`crate::shader`]).
pub use crate::shader::DENOISE_TILE as TILE;

/// The tiles of an image, `⌈W/TILE⌉ × ⌈H/TILE⌉`, row-major.
pub fn tile_count(width: u32, height: u32) -> u32 {
    width.div_ceil(TILE) * height.div_ceil(TILE)
}

/// The tiles the filter runs over, for an image: `[count, flags[n], list[n]]` for its `n` tiles
/// (a flag nonzero where it runs, and the `count` flagged tiles' indices), which the finest
/// upsampling writes, and the indirect dispatch `[x, y, z]` of their workgroups, in a buffer of
/// its own.
pub(crate) struct DenoiseTiles {
    pub tiles: wgpu::Buffer,
    pub dispatch: wgpu::Buffer,
}

impl DenoiseTiles {
    pub fn new(ctx: &GpuContext, width: u32, height: u32) -> DenoiseTiles {
        let tiles = ctx.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vsao_denoise_tiles"),
            size: 4 * (1 + 2 * tile_count(width, height)) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let dispatch = ctx.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vsao_denoise_dispatch"),
            size: DISPATCH_BYTES,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::INDIRECT,
            mapped_at_creation: false,
        });
        DenoiseTiles { tiles, dispatch }
    }
}

pub(crate) struct DenoisePass {
    pub layout: wgpu::BindGroupLayout,
    /// Filtering every pixel, and only the listed tiles'.
    pipeline: wgpu::ComputePipeline,
    listed: wgpu::ComputePipeline,
}

/// The two bind groups of one G-buffer and AO pair: visibility → scratch, scratch → visibility.
#[derive(Clone)]
pub struct DenoiseGroups {
    pub forth: wgpu::BindGroup,
    pub back: wgpu::BindGroup,
    /// The textures the groups filter between: the result ends in `visibility`.
    pub(crate) visibility: wgpu::Texture,
    pub(crate) scratch: wgpu::Texture,
    /// The indirect dispatch over the listed tiles ([`DenoiseTiles`]).
    dispatch: wgpu::Buffer,
}

impl DenoisePass {
    pub fn new(ctx: &GpuContext, frame_layout: &wgpu::BindGroupLayout) -> DenoisePass {
        let device = &ctx.device;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vsao_denoise_layout"),
            entries: &[
                texture_entry(0),
                texture_entry(1),
                texture_entry(2),
                storage_texture_entry(3, VISIBILITY_FORMAT),
                storage_buffer_entry(4, true),
            ],
        });
        let module = ctx.create_shader_module(&shader());
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_denoise_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&layout)],
            immediate_size: 0,
        });
        DenoisePass {
            pipeline: compute_pipeline(ctx, "vsao_denoise_pipeline", &pipeline_layout, &module, "denoise"),
            listed: compute_pipeline(ctx, "vsao_denoise_listed_pipeline", &pipeline_layout, &module, "denoise_listed"),
            layout,
        }
    }

    /// Bind groups over a G-buffer, the visibility texture, the scratch texture and the tiles.
    pub fn groups(
        &self,
        ctx: &GpuContext,
        depth_vs: &wgpu::Texture,
        normal_vs: &wgpu::Texture,
        visibility: &wgpu::Texture,
        scratch: &wgpu::Texture,
        tiles: &DenoiseTiles,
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
                    wgpu::BindGroupEntry { binding: 4, resource: tiles.tiles.as_entire_binding() },
                ],
            })
        };
        DenoiseGroups {
            forth: group("vsao_denoise_forth_group", &v, &s),
            back: group("vsao_denoise_back_group", &s, &v),
            visibility: visibility.clone(),
            scratch: scratch.clone(),
            dispatch: tiles.dispatch.clone(),
        }
    }

    /// Records `passes` rounds, leaving the result in the visibility texture (stage "denoise");
    /// with `smooth_tiles`, only over the tiles the frame's upsampling listed.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &wgpu::BindGroup,
        groups: &DenoiseGroups,
        passes: u32,
        smooth_tiles: bool,
        timer: &mut GpuTimer,
    ) {
        let (visibility, scratch) = (&groups.visibility, &groups.scratch);
        let size = (visibility.width(), visibility.height());
        if smooth_tiles && passes > 0 {
            encoder.copy_texture_to_texture(visibility.as_image_copy(), scratch.as_image_copy(), visibility.size());
        }
        for i in 0..passes {
            let group = if i % 2 == 0 { &groups.forth } else { &groups.back };
            if smooth_tiles {
                let args = Dispatch::Indirect(&groups.dispatch, 0);
                compute_pass(encoder, "vsao_denoise_listed_pass", Stage::Denoise, &self.listed, &[frame, group], args, timer);
            } else {
                per_pixel_pass(encoder, "vsao_denoise_pass", Stage::Denoise, &self.pipeline, &[frame, group], size, timer);
            }
        }
        if passes % 2 == 1 {
            encoder.copy_texture_to_texture(scratch.as_image_copy(), visibility.as_image_copy(), visibility.size());
        }
    }
}

/// The filter's shader.
pub(crate) fn shader() -> ShaderSource {
    crate::shader_source!("vsao_denoise_shader", ["denoise.wgsl"])
}

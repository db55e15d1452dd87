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
//! both textures hold it in the tiles no pass writes (after the temporal stage, which copies its
//! blend back, both hold it already). The screen-space methods and `vsao-full`
//! compute every pixel and filter them all.
//!
//! **After the history.** In a sequence the filter runs after the temporal stage, over the AO
//! it blended ([`crate::temporal`]). Every pixel takes the first pass; the others go only to
//! pixels whose history holds fewer than [`crate::temporal::ONE_PASS_DIRECTIONS`] directions,
//! which the `_history` entry points read from the history texels written this frame: past that
//! the history averages enough directions that a second pass blurs more than it takes away
//! (docs/temporal.md, "Denoising after the history").

use crate::gpu::{
    compute_pipeline, storage_buffer_entry, storage_texture_entry, texture_entry, uint_texture_entry, uniform_entry, GpuContext,
};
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
    /// The history texels a sequence's frame wrote and the temporal stage's constants.
    history_layout: wgpu::BindGroupLayout,
    /// The passes after the first after the temporal stage, by pixel and by tile.
    history: wgpu::ComputePipeline,
    history_listed: wgpu::ComputePipeline,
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
        let history_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vsao_denoise_history_layout"),
            entries: &[uint_texture_entry(0), uniform_entry(1)],
        });
        let history_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_denoise_history_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&layout), Some(&history_layout)],
            immediate_size: 0,
        });
        let history = |label, entry| compute_pipeline(ctx, label, &history_pipeline_layout, &module, entry);
        DenoisePass {
            pipeline: compute_pipeline(ctx, "vsao_denoise_pipeline", &pipeline_layout, &module, "denoise"),
            listed: compute_pipeline(ctx, "vsao_denoise_listed_pipeline", &pipeline_layout, &module, "denoise_listed"),
            history: history("vsao_denoise_history_pipeline", "denoise_history"),
            history_listed: history("vsao_denoise_listed_history_pipeline", "denoise_listed_history"),
            history_layout,
            layout,
        }
    }

    /// The bind group of the passes after the first after the temporal stage: the history
    /// texture the frame writes and the stage's constants.
    pub fn history_group(&self, ctx: &GpuContext, history: &wgpu::Texture, uniforms: &wgpu::Buffer) -> wgpu::BindGroup {
        let view = history.create_view(&Default::default());
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vsao_denoise_history_group"),
            layout: &self.history_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) },
                wgpu::BindGroupEntry { binding: 1, resource: uniforms.as_entire_binding() },
            ],
        })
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
    /// with `smooth_tiles`, only over the tiles the frame's upsampling listed; with `history` (a
    /// [`DenoisePass::history_group`]), the rounds after the first only over the pixels whose
    /// history holds few directions.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &wgpu::BindGroup,
        groups: &DenoiseGroups,
        passes: u32,
        smooth_tiles: bool,
        history: Option<&wgpu::BindGroup>,
        timer: &mut GpuTimer,
    ) {
        let (visibility, scratch) = (&groups.visibility, &groups.scratch);
        let size = (visibility.width(), visibility.height());
        // After the temporal stage both textures already hold the blend (it copies it back).
        if smooth_tiles && passes > 0 && history.is_none() {
            encoder.copy_texture_to_texture(visibility.as_image_copy(), scratch.as_image_copy(), visibility.size());
        }
        for i in 0..passes {
            let group = if i % 2 == 0 { &groups.forth } else { &groups.back };
            let (pipelines, bound) = match history.filter(|_| i > 0) {
                Some(h) => ((&self.history, &self.history_listed), vec![frame, group, h]),
                None => ((&self.pipeline, &self.listed), vec![frame, group]),
            };
            if smooth_tiles {
                let args = Dispatch::Indirect(&groups.dispatch, 0);
                compute_pass(encoder, "vsao_denoise_listed_pass", Stage::Denoise, pipelines.1, &bound, args, timer);
            } else {
                per_pixel_pass(encoder, "vsao_denoise_pass", Stage::Denoise, pipelines.0, &bound, size, timer);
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

/// The CPU model of `denoise.wgsl`, which `tests/temporal.rs` holds the filter after the history
/// against.
#[cfg(any(test, feature = "testing"))]
pub mod model {
    use crate::shader::{DENOISE_ACROSS_STEP_WEIGHT, DENOISE_NORMAL_POWER, DENOISE_PLANE_TOLERANCE, DENOISE_STEP_SINE};
    use glam::{IVec2, Vec2, Vec3};

    /// A frame's G-buffer over its whole targets (every pixel active) of `view`, row-major: view
    /// depth (0 on background) and view-space normals.
    pub struct GBuffer<'a> {
        pub view: &'a crate::View,
        pub depth: &'a [f32],
        pub normals: &'a [Vec3],
    }

    impl GBuffer<'_> {
        fn index(&self, q: IVec2) -> Option<usize> {
            let (w, h) = (self.view.width as i32, self.view.height as i32);
            ((0..w).contains(&q.x) && (0..h).contains(&q.y)).then(|| (q.y * w + q.x) as usize)
        }

        /// The view-space point of pixel `q`'s surface, as `surface_point`; `None` off the image
        /// or on background.
        fn point(&self, q: IVec2) -> Option<Vec3> {
            let depth = self.depth[self.index(q)?];
            (depth > 0.0).then(|| self.view.position_vs(q.x as u32, q.y as u32, depth))
        }
    }

    fn rises_above(off: Vec3, n: Vec3) -> bool {
        off.dot(n) > DENOISE_STEP_SINE * off.length()
    }

    /// (offsets of the neighbours that rise above the pixel, of those beyond which one rises
    /// above the neighbour), as `step_rise`.
    fn step_rise(g: &GBuffer, px: IVec2, p: Vec3, n: Vec3) -> (Vec2, Vec2) {
        let (mut at_foot, mut beside) = (Vec2::ZERO, Vec2::ZERO);
        for o in [IVec2::X, IVec2::NEG_X, IVec2::Y, IVec2::NEG_Y] {
            let Some(q) = g.point(px + o) else { continue };
            if rises_above(q - p, n) {
                at_foot += o.as_vec2();
            } else if g.point(px + 2 * o).is_some_and(|r| rises_above(r - q, n)) {
                beside += o.as_vec2();
            }
        }
        (at_foot, beside)
    }

    /// One pass over `ao`: the pixels where `filter` holds are filtered, the others passed on.
    pub fn pass(g: &GBuffer, ao: &[f32], filter: impl Fn(usize) -> bool) -> Vec<f32> {
        (0..ao.len())
            .map(|i| {
                let w = g.view.width as usize;
                let px = IVec2::new((i % w) as i32, (i / w) as i32);
                let Some(p) = g.point(px).filter(|_| filter(i)) else { return ao[i] };
                let n = g.normals[i].normalize();
                let (at_foot, beside) = step_rise(g, px, p, n);
                let across = |o: Vec2| if at_foot != Vec2::ZERO { o.dot(at_foot) < 0.0 } else { o.dot(beside) > 0.0 };
                let (mut sum, mut weight) = (4.0 * ao[i], 4.0);
                for (dx, dy) in (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (dx, dy))).filter(|&o| o != (0, 0)) {
                    let o = IVec2::new(dx, dy);
                    let Some(pq) = g.point(px + o) else { continue };
                    let q = g.index(px + o).expect("a point is on the image");
                    let off = pq - p;
                    let plane = (1.0 - off.dot(n).abs() / (DENOISE_PLANE_TOLERANCE * off.length() + 1e-20)).clamp(0.0, 1.0);
                    let normal = n.dot(g.normals[q].normalize()).clamp(0.0, 1.0).powf(DENOISE_NORMAL_POWER);
                    let step = if across(o.as_vec2()) { DENOISE_ACROSS_STEP_WEIGHT } else { 1.0 };
                    let w = ((2 - dx.abs()) * (2 - dy.abs())) as f32 * plane * normal * step;
                    sum += w * ao[q];
                    weight += w;
                }
                sum / weight
            })
            .collect()
    }
}

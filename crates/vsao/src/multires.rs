//! Multiresolution VSAO (§7): where the surface is flat or convex and far from depth edges, AO is
//! computed on a coarse level and upsampled; it is computed finely only at concave curvature
//! (Kim et al. 2008) and depth discontinuities (Nichols & Wyman 2009).
//!
//! The stages, each its own entry point in `shaders/multires.wgsl`:
//! 1. **curvature**: per pixel, concave curvature and depth discontinuity; then their mip chain,
//!    max-pooled, every level in one buffer (Fig. 4);
//! 2. **refine**: per level, flags for the texels whose AO is defined there (*valid*: smooth
//!    enough at that level) and those where it is computed (*marked*: valid here, not one level
//!    up). The paper uses stencil bits; flags in the buffer serve compute passes the same way;
//! 3. **occlusion**: coarsest to finest, the same per-pixel estimator as `vsao-full`, only at
//!    marked texels (the others exit at once);
//! 4. **upsample**: finest-but-one to finest, valid unmarked texels take the bilinear blend of the
//!    valid texels one level up (Nichols et al. 2010); the finest pass also lists the tiles the
//!    denoiser filters, those near texels computed at level 0 ([`crate::denoise`]);
//! 5. **gather**: level 0 becomes the visibility image (with two levels or more, the finest
//!    upsampling pass writes it, and gather records nothing).

use crate::gpu::{compute_pipeline, storage_buffer_entry, uniform_entry, GpuContext};
use crate::settings::Settings;
/// What the multiresolution shares with its shaders ([`crate::shader`]): the texel flags, the
/// lists' workgroup, the coarse result's default weight, a level's constants, and the rules by
/// which two points are one surface.
pub use crate::shader::{LevelUniforms, COVERED, DEFAULT_COARSE_BLEND, MARKED};
use crate::shader::{ShaderSource, DISPATCH_BYTES, MAX_LEVELS, MAX_SAMPLES};
use crate::timing::{per_pixel_pass, GpuTimer, Stage};

/// Bytes of one multiresolution texel: curvature, discontinuity, AO, flags.
pub const TEXEL_BYTES: u64 = 16;

/// The levels of the multiresolution buffer: level `l` is `⌈W/2^l⌉ × ⌈H/2^l⌉` texels, stored
/// one after the other.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MultiresLayout {
    pub sizes: Vec<(u32, u32)>,
    pub offsets: Vec<u32>,
    pub texels: u32,
}

impl MultiresLayout {
    pub fn new(width: u32, height: u32, levels: u32) -> MultiresLayout {
        let (mut sizes, mut offsets, mut texels) = (Vec::new(), Vec::new(), 0);
        for l in 0..levels {
            let s = (width.div_ceil(1 << l), height.div_ceil(1 << l));
            sizes.push(s);
            offsets.push(texels);
            texels += s.0 * s.1;
        }
        MultiresLayout { sizes, offsets, texels }
    }
    pub fn levels(&self) -> u32 {
        self.sizes.len() as u32
    }
    pub fn index(&self, level: u32, x: u32, y: u32) -> usize {
        (self.offsets[level as usize] + y * self.sizes[level as usize].0 + x) as usize
    }
}

/// Most directions a coarse texel takes, as a multiple of [`Settings::samples`]. A texel of level l
/// stands for up to 4^l pixels and is upsampled over them, so its noise becomes a blotch 2^l pixels
/// wide that no small filter removes; coarse texels are few (measured at 512², the default scene:
/// 2,798 texels at level 3 against 10,661 at level 0), so more directions there cost little.
pub const MAX_COARSE_SAMPLE_GAIN: u32 = 4;

/// Directions per texel at level `l`: `samples · min(2^l, MAX_COARSE_SAMPLE_GAIN)`, within the
/// shader's limit.
pub fn level_samples(samples: u32, l: u32) -> u32 {
    (samples * (1u32 << l.min(8)).min(MAX_COARSE_SAMPLE_GAIN)).min(MAX_SAMPLES)
}

/// The constants of every level, from the layout and the settings.
pub fn level_uniforms(layout: &MultiresLayout, settings: &Settings, max_groups: u32) -> Vec<LevelUniforms> {
    let n = layout.levels() as usize;
    (0..n)
        .map(|l| {
            let parent = (l + 1).min(n - 1);
            let child = l.saturating_sub(1);
            LevelUniforms {
                level: l as u32,
                levels: n as u32,
                size: [layout.sizes[l].0, layout.sizes[l].1],
                offset: layout.offsets[l],
                parent_offset: layout.offsets[parent],
                parent_size: [layout.sizes[parent].0, layout.sizes[parent].1],
                child_size: [layout.sizes[child].0, layout.sizes[child].1],
                child_offset: layout.offsets[child],
                curvature_threshold: settings.curvature_threshold,
                depth_threshold: settings.depth_threshold,
                samples: level_samples(settings.samples, l as u32),
                max_groups,
                surface_aware: settings.surface_aware as u32,
                denoise_reach: settings.denoise,
                occlusion_split: crate::occlusion::level_split(settings.samples),
            }
        })
        .collect()
}

/// Bind group layout of a level's constants, the multiresolution buffer, the lists of marked
/// texels and their lengths; with `dispatch_args`, also the indirect dispatch arguments, which
/// the occlusion pass may not bind (a buffer cannot be both storage and indirect in one dispatch),
/// and the denoiser's tiles, which the finest upsampling flags.
pub(crate) fn level_layout(ctx: &GpuContext, dispatch_args: bool) -> wgpu::BindGroupLayout {
    let mut entries =
        vec![uniform_entry(0), storage_buffer_entry(1, false), storage_buffer_entry(2, false), storage_buffer_entry(3, false)];
    if dispatch_args {
        entries.push(storage_buffer_entry(4, false));
        entries.push(storage_buffer_entry(5, false));
        entries.push(storage_buffer_entry(6, false));
    }
    ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("vsao_multires_level_layout"), entries: &entries })
}

/// The multiresolution buffer of one image size and level count, with a bind group per level.
pub(crate) struct MultiresTargets {
    pub layout: MultiresLayout,
    pub buffer: wgpu::Buffer,
    /// Per level, the number of marked texels.
    counts: wgpu::Buffer,
    /// Per level, `[x, y, z]`: the indirect dispatch of its occlusion pass.
    pub dispatch: wgpu::Buffer,
    /// The denoiser's tiles ([`crate::denoise::DenoiseTiles`]), which the image's other targets
    /// own and the upsampling flags and lists.
    denoise_tiles: wgpu::Buffer,
    uniforms: Vec<wgpu::Buffer>,
    /// Per level, for the multiresolution passes and for the occlusion pass.
    pub groups: Vec<wgpu::BindGroup>,
    pub occlusion_groups: Vec<wgpu::BindGroup>,
}

impl MultiresTargets {
    /// `level_layout` is the multiresolution passes' (with dispatch arguments and the denoiser's
    /// tiles), `occlusion_layout` the occlusion pass's (without).
    pub fn new(
        ctx: &GpuContext,
        level_layout: &wgpu::BindGroupLayout,
        occlusion_layout: &wgpu::BindGroupLayout,
        (width, height): (u32, u32),
        levels: u32,
        denoise_tiles: &crate::denoise::DenoiseTiles,
    ) -> MultiresTargets {
        let layout = MultiresLayout::new(width, height, levels);
        let buffer = ctx.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vsao_multires_buffer"),
            size: layout.texels as u64 * TEXEL_BYTES,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let worklist = ctx.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vsao_multires_worklist"),
            size: layout.texels as u64 * 4,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let small = |label, usage| {
            ctx.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: DISPATCH_BYTES * MAX_LEVELS as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | usage,
                mapped_at_creation: false,
            })
        };
        let counts = small("vsao_multires_counts", wgpu::BufferUsages::COPY_SRC);
        let dispatch = small("vsao_multires_dispatch", wgpu::BufferUsages::INDIRECT);
        let uniforms: Vec<wgpu::Buffer> = (0..levels)
            .map(|l| {
                ctx.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(&format!("vsao_multires_level{l}_uniforms")),
                    size: std::mem::size_of::<LevelUniforms>() as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            })
            .collect();
        let group = |l: usize, u: &wgpu::Buffer, layout: &wgpu::BindGroupLayout, with_args: bool| {
            let mut entries = vec![
                wgpu::BindGroupEntry { binding: 0, resource: u.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: worklist.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: counts.as_entire_binding() },
            ];
            if with_args {
                entries.push(wgpu::BindGroupEntry { binding: 4, resource: dispatch.as_entire_binding() });
                entries.push(wgpu::BindGroupEntry { binding: 5, resource: denoise_tiles.tiles.as_entire_binding() });
                entries.push(wgpu::BindGroupEntry { binding: 6, resource: denoise_tiles.dispatch.as_entire_binding() });
            }
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&format!("vsao_multires_level{l}_group")),
                layout,
                entries: &entries,
            })
        };
        let groups = uniforms.iter().enumerate().map(|(l, u)| group(l, u, level_layout, true)).collect();
        let occlusion_groups = uniforms.iter().enumerate().map(|(l, u)| group(l, u, occlusion_layout, false)).collect();
        MultiresTargets { layout, buffer, counts, dispatch, denoise_tiles: denoise_tiles.tiles.clone(), uniforms, groups, occlusion_groups }
    }

    /// Uploads the level constants for `settings`, with indirect dispatches of at most
    /// `max_groups` workgroups a dimension.
    pub fn write_uniforms(&self, ctx: &GpuContext, settings: &Settings, max_groups: u32) {
        for (u, values) in self.uniforms.iter().zip(level_uniforms(&self.layout, settings, max_groups)) {
            ctx.queue.write_buffer(u, 0, bytemuck::bytes_of(&values));
        }
    }

    /// Reads every texel back: `[curvature, discontinuity, ao, flags]`.
    pub fn read(&self, ctx: &GpuContext) -> crate::Result<Vec<[f32; 4]>> {
        let bytes = ctx.read_buffer(&self.buffer)?;
        Ok(bytemuck::cast_slice::<u8, [f32; 4]>(&bytes).to_vec())
    }
}

/// One compute entry point of multires.wgsl, with its pass label and the stage it is timed as.
#[derive(Clone, Copy)]
struct Kernel<'a> {
    label: &'a str,
    stage: Stage,
    pipeline: &'a wgpu::ComputePipeline,
}

/// The curvature, refine, upsample and gather passes.
pub(crate) struct MultiresPass {
    pub level_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    module: wgpu::ShaderModule,
    metrics: wgpu::ComputePipeline,
    reduce: wgpu::ComputePipeline,
    refine: wgpu::ComputePipeline,
    prepare_dispatch: wgpu::ComputePipeline,
    upsample: wgpu::ComputePipeline,
    pull: wgpu::ComputePipeline,
    prepare_denoise: wgpu::ComputePipeline,
    gather: wgpu::ComputePipeline,
    /// The weight of the coarse result, and whether its weights are bilateral, that the
    /// upsampling pipeline was built with.
    pub coarse_blend: f32,
    pub surface_aware: bool,
}

impl MultiresPass {
    /// `inputs_layout` is the occlusion pass's (G-buffer in, visibility out).
    pub fn new(
        ctx: &GpuContext,
        frame_layout: &wgpu::BindGroupLayout,
        inputs_layout: &wgpu::BindGroupLayout,
        level_layout: wgpu::BindGroupLayout,
    ) -> MultiresPass {
        let device = &ctx.device;
        let module = ctx.create_shader_module(&shader());
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_multires_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(inputs_layout), Some(&level_layout)],
            immediate_size: 0,
        });
        let pipeline = |entry: &str| compute_pipeline(ctx, &format!("vsao_multires_{entry}_pipeline"), &layout, &module, entry);
        MultiresPass {
            metrics: pipeline("metrics"),
            reduce: pipeline("reduce"),
            refine: pipeline("refine"),
            prepare_dispatch: pipeline("prepare_dispatch"),
            upsample: pipeline("upsample"),
            pull: pipeline("pull"),
            prepare_denoise: pipeline("prepare_denoise"),
            gather: pipeline("gather"),
            coarse_blend: DEFAULT_COARSE_BLEND,
            surface_aware: true,
            level_layout,
            layout,
            module,
        }
    }

    /// Rebuilds the upsampling with another weight of the coarse result in marked texels
    /// ([`DEFAULT_COARSE_BLEND`]; 0 keeps their computed AO as it is), with or without bilateral
    /// weights ([`Settings::surface_aware`]): a pipeline constant, since lavapipe runs the
    /// surface tests' code even where a uniform turns them off (docs/performance.md).
    pub fn set_upsampling(&mut self, ctx: &GpuContext, blend: f32, surface_aware: bool) {
        self.upsample = crate::gpu::compute_pipeline_with_constants(
            ctx,
            "vsao_multires_upsample_pipeline",
            &self.layout,
            &self.module,
            "upsample",
            &[("COARSE_BLEND", blend as f64), ("SURFACE_AWARE", surface_aware as u8 as f64)],
        );
        self.coarse_blend = blend;
        self.surface_aware = surface_aware;
    }

    /// Records `kernel` over level `l`, a thread per texel, with that level's bind group after the
    /// frame's and the inputs'.
    fn level_pass(&self, enc: &mut wgpu::CommandEncoder, kernel: Kernel, b: LevelBindings, l: usize, timer: &mut GpuTimer) {
        let groups = [b.frame, b.inputs, &b.targets.groups[l]];
        per_pixel_pass(enc, kernel.label, kernel.stage, kernel.pipeline, &groups, b.targets.layout.sizes[l], timer);
    }

    /// Curvature and discontinuity at level 0, then their mip chain (stage "curvature").
    pub fn record_metrics(&self, enc: &mut wgpu::CommandEncoder, b: LevelBindings, timer: &mut GpuTimer) {
        let metrics = Kernel { label: "vsao_multires_metrics_pass", stage: Stage::Curvature, pipeline: &self.metrics };
        let reduce = Kernel { label: "vsao_multires_reduce_pass", stage: Stage::Curvature, pipeline: &self.reduce };
        self.level_pass(enc, metrics, b, 0, timer);
        for l in 1..b.targets.layout.levels() as usize {
            self.level_pass(enc, reduce, b, l, timer);
        }
    }

    /// Refinement flags and the lists of marked texels at every level, then the lists' dispatch
    /// sizes (stage "refine").
    pub fn record_refine(&self, enc: &mut wgpu::CommandEncoder, b: LevelBindings, timer: &mut GpuTimer) {
        let refine = Kernel { label: "vsao_multires_refine_pass", stage: Stage::Refine, pipeline: &self.refine };
        enc.clear_buffer(&b.targets.counts, 0, None);
        for l in 0..b.targets.layout.levels() as usize {
            self.level_pass(enc, refine, b, l, timer);
        }
        // One workgroup of MAX_LEVELS threads, one per level.
        let groups = [b.frame, b.inputs, &b.targets.groups[0]];
        per_pixel_pass(enc, "vsao_multires_prepare_dispatch_pass", Stage::Refine, &self.prepare_dispatch, &groups, (1, 1), timer);
    }

    /// Upsampling from the finest-but-one level down to 0, which also lists the denoiser's tiles,
    /// then their dispatch (stage "upsample").
    pub fn record_upsample(&self, enc: &mut wgpu::CommandEncoder, b: LevelBindings, timer: &mut GpuTimer) {
        let upsample = Kernel { label: "vsao_multires_upsample_pass", stage: Stage::Upsample, pipeline: &self.upsample };
        let levels = b.targets.layout.levels();
        if levels < 2 {
            return;
        }
        enc.clear_buffer(&b.targets.denoise_tiles, 0, None);
        // The pull belongs to the surface-aware upsampling, which alone reads what it writes.
        if self.surface_aware {
            let pull = Kernel { label: "vsao_multires_pull_pass", stage: Stage::Upsample, pipeline: &self.pull };
            for l in 1..levels as usize {
                self.level_pass(enc, pull, b, l, timer);
            }
        }
        for l in (0..levels as usize - 1).rev() {
            self.level_pass(enc, upsample, b, l, timer);
        }
        let groups = [b.frame, b.inputs, &b.targets.groups[0]];
        per_pixel_pass(enc, "vsao_multires_prepare_denoise_pass", Stage::Upsample, &self.prepare_denoise, &groups, (1, 1), timer);
    }

    /// The gather into the visibility image (stage "gather"), with one level; with more, the
    /// finest upsampling pass writes the image and this records nothing.
    pub fn record_gather(&self, enc: &mut wgpu::CommandEncoder, b: LevelBindings, timer: &mut GpuTimer) {
        if b.targets.layout.levels() == 1 {
            let gather = Kernel { label: "vsao_multires_gather_pass", stage: Stage::Gather, pipeline: &self.gather };
            self.level_pass(enc, gather, b, 0, timer);
        }
    }
}

/// The passes' shader.
pub(crate) fn shader() -> ShaderSource {
    crate::shader_source!("vsao_multires_shader", ["multires.wgsl"])
}

/// What the multiresolution passes bind: the frame's constants, the inputs (G-buffer in,
/// visibility out) and the multiresolution targets.
#[derive(Clone, Copy)]
pub struct LevelBindings<'a> {
    pub frame: &'a wgpu::BindGroup,
    pub inputs: &'a wgpu::BindGroup,
    pub targets: &'a MultiresTargets,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_stacks_levels_in_one_buffer() {
        let l = MultiresLayout::new(10, 6, 3);
        assert_eq!(l.sizes, vec![(10, 6), (5, 3), (3, 2)]);
        assert_eq!(l.offsets, vec![0, 60, 75]);
        assert_eq!(l.texels, 81);
        assert_eq!(l.index(2, 1, 1), 75 + 3 + 1);
        assert_eq!(std::mem::size_of::<LevelUniforms>(), 72);
        assert_eq!([0, 1, 2, 3].map(|l| level_samples(36, l)), [36, 72, 144, 144]);
        assert_eq!(level_samples(1000, 3), MAX_SAMPLES);
    }
}

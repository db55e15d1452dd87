//! The VSAO occlusion pass (§4–§6): cosine-weighted samples at a world-space radius, looked up
//! in the voxel grid, turned into visibility by the area form of the rendering equation (eq. 8)
//! or by binary visibility. The derivation is in `docs/estimator.md`.
//!
//! Reads the G-buffer and the voxel slabs; writes visibility in [0, 1] (`R32Float`, 1 on
//! background).

#[cfg(any(test, feature = "testing"))]
use crate::gpu::storage_buffer_entry;
use crate::gpu::{compute_pipeline_with_constants, storage_texture_entry, texture_2d, texture_entry, GpuContext};
use crate::settings::{Estimator, Traversal};
use crate::shader::{ShaderSource, DISPATCH_BYTES, ESTIMATOR_AREA, ESTIMATOR_VISIBILITY, TRAVERSAL_EXACT, TRAVERSAL_STEPS};
use crate::timing::{compute_pass, per_pixel_pass, Dispatch, GpuTimer, Stage};
use crate::voxelize::{slab_layout, slab_wgsl, GridShape, SlabAccess, SlabExtras};

/// What the pass shares with its shaders ([`crate::shader`]): the visibility's format, the
/// traversal's bound on cells, the words of a point's bit sets of directions, and the margin of
/// the surface's own solid.
pub use crate::shader::VISIBILITY_FORMAT;

/// Layout of the G-buffer inputs and the visibility output that every AO pass binds (group 2 of
/// the occlusion, multiresolution and screen-space passes).
pub fn inputs_layout(ctx: &GpuContext) -> wgpu::BindGroupLayout {
    ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("vsao_occlusion_inputs_layout"),
        entries: &[texture_entry(0), texture_entry(1), storage_texture_entry(2, VISIBILITY_FORMAT), texture_entry(3)],
    })
}

pub(crate) struct OcclusionPass {
    pub slab_layout: wgpu::BindGroupLayout,
    pub level_layout: wgpu::BindGroupLayout,
    pub inputs_layout: wgpu::BindGroupLayout,
    module: wgpu::ShaderModule,
    #[cfg_attr(not(feature = "testing"), allow(dead_code))]
    frame_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    level_pipeline_layout: wgpu::PipelineLayout,
    /// The top-up's: its group 3 is the temporal stage's list, blend and history
    /// ([`crate::temporal::TemporalPass::top_up_layout`]).
    top_up_pipeline_layout: wgpu::PipelineLayout,
    /// Per [`Variant`], its pipelines, made on first use ([`OcclusionPass::prepare`]).
    variants: [std::sync::OnceLock<VariantPipelines>; Variant::COUNT],
    /// The `trace_queries` test entry's layout and pipeline layout, made on first use.
    #[cfg_attr(not(feature = "testing"), allow(dead_code))]
    trace: std::sync::OnceLock<(wgpu::BindGroupLayout, wgpu::PipelineLayout)>,
}

/// What the pass's pipelines are specialised on: how a direction is tested and how a blocked one
/// counts. Both are pipeline constants (`TRAVERSAL`, `ESTIMATOR` in occlusion.wgsl), not uniforms,
/// so that each pipeline holds only its own path: on lavapipe every branch in the traversal loop
/// costs its whole body whether or not it is taken, so the area estimator's code in a branch would
/// slow the visibility estimator that never takes it (docs/performance.md, "What was removed").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Variant {
    pub traversal: Traversal,
    pub estimator: Estimator,
    /// Count the pass's work ([`crate::counters`]); a pipeline without it has none of the code.
    pub counters: bool,
    /// The near field ([`crate::settings::Settings::near_field`]); exact traversal only.
    pub near_field: bool,
    /// Invocations that share a pixel's directions in the every-pixel pipeline, and a texel's in
    /// the levels' ([`direction_split`]).
    pub full_split: u32,
    pub level_split: u32,
}

/// Most directions one invocation of the pass traces. lavapipe ends an invocation's loops after
/// 65,535 iterations in all, silently (occlusion.wgsl, `SPLIT`); a part of 128 keeps the
/// farthest-reaching points measured some 8 times below it (docs/performance.md, "lavapipe's
/// loop limit").
pub const MAX_PART_DIRECTIONS: u32 = 128;

/// Invocations that share a point's `directions` so that each traces at most
/// [`MAX_PART_DIRECTIONS`]: a power of two, at most [`crate::shader::WORKGROUP`] (a pixel's parts
/// share a workgroup row), which [`crate::shader::MAX_SAMPLES`] directions need.
pub fn direction_split(directions: u32) -> u32 {
    directions.div_ceil(MAX_PART_DIRECTIONS).next_power_of_two().min(crate::shader::WORKGROUP)
}

/// The split of the levels' pipeline: of the most directions any level's texel takes, whatever
/// the levels (both the pipeline and the levels' constants take it from here).
pub fn level_split(samples: u32) -> u32 {
    direction_split(crate::multires::level_samples(samples, crate::shader::MAX_LEVELS))
}

impl Variant {
    pub fn of(settings: &crate::settings::Settings) -> Variant {
        Variant {
            traversal: settings.traversal,
            estimator: settings.estimator,
            counters: false,
            near_field: settings.near_field && settings.traversal == Traversal::Exact,
            full_split: direction_split(settings.samples),
            level_split: level_split(settings.samples),
        }
    }
    /// Variants: 16 of the flags, times 4 splits of each pipeline (1, 2, 4, 8).
    const COUNT: usize = 16 * 4 * 4;
    fn index(&self) -> usize {
        let split = |s: u32| s.trailing_zeros() as usize;
        16 * (4 * split(self.full_split) + split(self.level_split))
            + 8 * self.near_field as usize
            + 4 * self.counters as usize
            + 2 * (self.traversal == Traversal::Steps) as usize
            + (self.estimator == Estimator::Area) as usize
    }
    /// The pipeline constants, with `split` the pipeline's `SPLIT`.
    fn constants(&self, split: u32) -> [(&'static str, f64); 5] {
        let traversal = match self.traversal {
            Traversal::Exact => TRAVERSAL_EXACT,
            Traversal::Steps => TRAVERSAL_STEPS,
        };
        let estimator = match self.estimator {
            Estimator::Area => ESTIMATOR_AREA,
            Estimator::Visibility => ESTIMATOR_VISIBILITY,
        };
        [
            ("TRAVERSAL", traversal as f64),
            ("ESTIMATOR", estimator as f64),
            ("COUNTERS", self.counters as u32 as f64),
            ("NEAR_FIELD", self.near_field as u32 as f64),
            ("SPLIT", split as f64),
        ]
    }
}

/// One variant's pipelines: every pixel, the multiresolution lists, the temporal stage's top-up
/// (made on the first frame with a history that takes it), and the test entry.
struct VariantPipelines {
    full: wgpu::ComputePipeline,
    level: wgpu::ComputePipeline,
    top_up: std::sync::OnceLock<wgpu::ComputePipeline>,
    #[cfg_attr(not(feature = "testing"), allow(dead_code))]
    trace: std::sync::OnceLock<wgpu::ComputePipeline>,
}

/// What [`OcclusionPass::trace`] found for one query: the screen voxel `(x, y, bin)` the
/// traversal stopped at, or the world grid's voxel (its bit index, see
/// [`crate::world_grid::WorldGridLayout::index`]); neither: the direction is open. And how many
/// cells and world voxels it visited.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg(any(test, feature = "testing"))]
pub struct TraceResult {
    pub hit: Option<(u32, u32, u32)>,
    pub world_hit: Option<u32>,
    pub cells: u32,
}

#[cfg(any(test, feature = "testing"))]
impl TraceResult {
    /// Whether the direction is blocked, by the screen's voxels or the world grid's.
    #[cfg(any(test, feature = "testing"))]
    pub fn blocked(&self) -> bool {
        self.hit.is_some() || self.world_hit.is_some()
    }
}

/// One query of [`OcclusionPass::trace`]: a shaded point, its normal and a direction, view space.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg(any(test, feature = "testing"))]
pub struct TraceQuery {
    pub p: glam::Vec3,
    pub n: glam::Vec3,
    pub dir: glam::Vec3,
}

impl OcclusionPass {
    /// The pass for grids of `shape`. `level_layout` is the multiresolution pass's (a
    /// level's constants and the buffer); `inputs_layout` is [`inputs_layout`]'s; `top_up_layout`
    /// the temporal stage's top-up group's.
    pub fn new(
        ctx: &GpuContext,
        frame_layout: &wgpu::BindGroupLayout,
        level_layout: wgpu::BindGroupLayout,
        inputs_layout: wgpu::BindGroupLayout,
        top_up_layout: &wgpu::BindGroupLayout,
        shape: GridShape,
    ) -> OcclusionPass {
        let device = &ctx.device;
        let slab_layout = slab_layout(
            ctx,
            shape.slabs,
            true,
            SlabExtras { pyramid: !shape.pyramid_in_grid, world: true, counters: true, masks: false },
            wgpu::ShaderStages::COMPUTE,
            "vsao_occlusion_slab_layout",
        );
        let module = ctx.create_shader_module(&shader(shape));
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_occlusion_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&slab_layout), Some(&inputs_layout)],
            immediate_size: 0,
        });
        let level_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_occlusion_level_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&slab_layout), Some(&inputs_layout), Some(&level_layout)],
            immediate_size: 0,
        });
        let top_up_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_occlusion_top_up_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&slab_layout), Some(&inputs_layout), Some(top_up_layout)],
            immediate_size: 0,
        });
        let pass = OcclusionPass {
            slab_layout,
            level_layout,
            inputs_layout,
            module,
            layout,
            level_pipeline_layout,
            top_up_pipeline_layout,
            variants: std::array::from_fn(|_| std::sync::OnceLock::new()),
            frame_layout: frame_layout.clone(),
            trace: std::sync::OnceLock::new(),
        };
        // The default variant now, so that a renderer's first frame does not wait on it.
        pass.variant_pipelines(ctx, Variant::of(&crate::settings::Settings::default()));
        pass
    }

    fn variant_pipelines(&self, ctx: &GpuContext, v: Variant) -> &VariantPipelines {
        self.variants[v.index()].get_or_init(|| VariantPipelines {
            full: compute_pipeline_with_constants(
                ctx,
                "vsao_occlusion_full_pipeline",
                &self.layout,
                &self.module,
                "occlusion_full",
                &v.constants(v.full_split),
            ),
            level: compute_pipeline_with_constants(
                ctx,
                "vsao_occlusion_level_pipeline",
                &self.level_pipeline_layout,
                &self.module,
                "occlusion_level",
                &v.constants(v.level_split),
            ),
            top_up: std::sync::OnceLock::new(),
            trace: std::sync::OnceLock::new(),
        })
    }

    /// Makes the pipelines of variant `v` if they are not made yet, and its top-up's with
    /// `top_up`; the frame's recording then only records.
    pub fn prepare(&self, ctx: &GpuContext, v: Variant, top_up: bool) -> crate::Result<()> {
        // Every frame asks: only the first for a variant pays for an error scope.
        let made = self.variants[v.index()].get();
        if made.is_some_and(|p| !top_up || p.top_up.get().is_some()) {
            return Ok(());
        }
        ctx.scoped("creating the occlusion pipelines", || {
            let pipelines = self.variant_pipelines(ctx, v);
            if top_up {
                pipelines.top_up.get_or_init(|| {
                    let c = v.constants(1);
                    compute_pipeline_with_constants(
                        ctx,
                        "vsao_occlusion_top_up_pipeline",
                        &self.top_up_pipeline_layout,
                        &self.module,
                        "occlusion_top_up",
                        &c,
                    )
                });
            }
        })
    }

    /// Traverses each query's segment with the frame's settings and returns, per query, the voxel
    /// it stopped at and the cells it visited: the occlusion pass's per-direction decision, read
    /// back for checks against the CPU model. `inputs` is the frame's G-buffer group, whose faces
    /// the traversal reads.
    #[cfg(any(test, feature = "testing"))]
    pub fn trace(
        &self,
        ctx: &GpuContext,
        frame: &wgpu::BindGroup,
        slabs: &wgpu::BindGroup,
        inputs: &wgpu::BindGroup,
        variant: Variant,
        queries: &[TraceQuery],
    ) -> crate::Result<Vec<TraceResult>> {
        if queries.is_empty() {
            return Ok(Vec::new());
        }
        let (layout, pipeline_layout) = self.trace.get_or_init(|| {
            let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("vsao_occlusion_trace_layout"),
                entries: &[storage_buffer_entry(4, true), storage_buffer_entry(5, false)],
            });
            let pipeline_layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("vsao_occlusion_trace_pipeline_layout"),
                bind_group_layouts: &[Some(&self.frame_layout), Some(&self.slab_layout), Some(&self.inputs_layout), Some(&layout)],
                immediate_size: 0,
            });
            (layout, pipeline_layout)
        });
        let pipeline = self.variant_pipelines(ctx, variant).trace.get_or_init(|| {
            let c = variant.constants(1);
            compute_pipeline_with_constants(ctx, "vsao_occlusion_trace_pipeline", pipeline_layout, &self.module, "trace_queries", &c)
        });
        let data: Vec<[f32; 4]> =
            queries.iter().flat_map(|q| [q.p.extend(0.0), q.n.extend(0.0), q.dir.extend(0.0)]).map(|v| v.to_array()).collect();
        let input = ctx.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("vsao_occlusion_trace_queries"),
            contents: bytemuck::cast_slice(&data),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let output = ctx.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vsao_occlusion_trace_results"),
            size: 16 * queries.len() as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vsao_occlusion_trace_group"),
            layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 4, resource: input.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 5, resource: output.as_entire_binding() },
            ],
        });
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass =
                enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("vsao_occlusion_trace_pass"), timestamp_writes: None });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, frame, &[]);
            pass.set_bind_group(1, slabs, &[]);
            pass.set_bind_group(2, inputs, &[]);
            pass.set_bind_group(3, &group, &[]);
            pass.dispatch_workgroups((queries.len() as u32).div_ceil(crate::shader::LIST_WORKGROUP), 1, 1);
        }
        ctx.scoped("tracing test segments", || ctx.queue.submit([enc.finish()]))?;
        let bytes = ctx.read_buffer(&output)?;
        let words: &[[u32; 4]] = bytemuck::cast_slice(&bytes);
        Ok(words
            .iter()
            .map(|r| TraceResult {
                hit: (r[2] as i32 >= 0).then_some((r[0], r[1], r[2])),
                world_hit: (r[2] as i32 == crate::shader::WORLD_HIT).then_some(r[0]),
                cells: r[3],
            })
            .collect())
    }

    /// Bind group of the pass's G-buffer inputs and its output.
    pub fn inputs(
        &self,
        ctx: &GpuContext,
        depth_vs: &wgpu::Texture,
        normal_vs: &wgpu::Texture,
        geometric_normal_vs: &wgpu::Texture,
        visibility: &wgpu::Texture,
    ) -> wgpu::BindGroup {
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let (d, n, g, v) = (view(depth_vs), view(normal_vs), view(geometric_normal_vs), view(visibility));
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vsao_occlusion_inputs_group"),
            layout: &self.inputs_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&d) },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&n) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&v) },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&g) },
            ],
        })
    }

    /// The pipelines of a variant [`OcclusionPass::prepare`] made.
    fn prepared(&self, v: Variant) -> &VariantPipelines {
        self.variants[v.index()].get().expect("OcclusionPass::prepare made the variant's pipelines")
    }

    /// Records occlusion for every pixel (`vsao-full`), with variant `v` (prepared).
    /// `groups` are the frame's, the grid's ([`OcclusionPass::slab_layout`]) and the inputs'.
    pub fn record_full(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        v: Variant,
        groups: [&wgpu::BindGroup; 3],
        size: (u32, u32),
        timer: &mut GpuTimer,
    ) {
        let pipeline = &self.prepared(v).full;
        // A pixel's parts lie side by side along x.
        let size = (size.0 * v.full_split, size.1);
        per_pixel_pass(encoder, "vsao_occlusion_full_pass", Stage::Occlusion, pipeline, &groups, size, timer);
    }

    /// Records occlusion at the marked texels of every level, coarsest first (`vsao`, §7.2).
    /// `groups` as for [`OcclusionPass::record_full`].
    pub fn record_levels(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        v: Variant,
        groups: [&wgpu::BindGroup; 3],
        multires: &crate::multires::MultiresTargets,
        timer: &mut GpuTimer,
    ) {
        let [frame, slabs, inputs] = groups;
        for l in (0..multires.layout.levels() as usize).rev() {
            let groups = [frame, slabs, inputs, &multires.occlusion_groups[l]];
            let args = Dispatch::Indirect(&multires.dispatch, l as u64 * DISPATCH_BYTES);
            compute_pass(encoder, "vsao_occlusion_level_pass", Stage::Occlusion, &self.prepared(v).level, &groups, args, timer);
        }
    }

    /// Records the temporal stage's top-up (stage "top_up") with variant `v` (prepared with its
    /// top-up): `groups` as for [`OcclusionPass::record_full`], then the temporal stage's top-up
    /// group; `dispatch` holds the workgroups the stage counted.
    pub fn record_top_up(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        v: Variant,
        groups: [&wgpu::BindGroup; 4],
        dispatch: &wgpu::Buffer,
        timer: &mut GpuTimer,
    ) {
        let pipeline = self.prepared(v).top_up.get().expect("OcclusionPass::prepare made the top-up's pipeline");
        compute_pass(encoder, "vsao_occlusion_top_up_pass", Stage::TopUp, pipeline, &groups, Dispatch::Indirect(dispatch, 0), timer);
    }
}

/// The pass's shader, for grids of `shape`: the entry points and the per-pixel estimator
/// (occlusion.wgsl), then its parts in `shaders/occlusion/`.
pub(crate) fn shader(shape: GridShape) -> ShaderSource {
    crate::shader_source!(
        "vsao_occlusion_shader",
        [
            "occlusion.wgsl",
            "occlusion/traversal.wgsl",
            "occlusion/world.wgsl",
            "occlusion/steps.wgsl",
            "occlusion/near_field.wgsl",
            "occlusion/directions.wgsl",
        ]
    )
    .with_generated("slab_wgsl", &slab_wgsl(shape, SlabAccess::Read))
}

/// A visibility texture of the given size.
pub fn visibility_texture(ctx: &GpuContext, width: u32, height: u32) -> wgpu::Texture {
    texture_2d(
        ctx,
        "vsao_occlusion_visibility",
        width,
        height,
        VISIBILITY_FORMAT,
        wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shader::{MAX_SAMPLES, WORKGROUP};

    #[test]
    fn a_split_keeps_every_part_within_its_directions() {
        // The defaults are one part: 12 directions a pixel, 48 at the coarsest texels.
        assert_eq!((direction_split(12), level_split(12)), (1, 1));
        assert_eq!([128, 129, 256, 257, 1024].map(direction_split), [1, 2, 2, 4, 8]);
        assert_eq!([32, 33, 256].map(level_split), [1, 2, 8]);
        for n in 1..=MAX_SAMPLES {
            let split = direction_split(n);
            assert!(split.is_power_of_two() && split <= WORKGROUP, "{n} directions: split {split}");
            // occlusion.wgsl's part_of: ceil(n / split) a part.
            assert!(n.div_ceil(split) <= MAX_PART_DIRECTIONS, "{n} directions: parts of {}", n.div_ceil(split));
        }
    }
}

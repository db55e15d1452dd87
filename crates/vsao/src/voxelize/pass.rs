//! The voxelization pass (§3) on the GPU: the grid's buffers ([`VoxelGrid`]), the pipelines
//! ([`VoxelizePass`]), the union scratch that parity layers go through ([`UnionScratch`]), and the
//! recording of one frame's voxelization in the order [`crate::voxelize`] gives.

use glam::Vec2;

use super::layout::{GridShape, VoxelLayout};
use super::wgsl::{slab_layout, slab_wgsl, SlabAccess, SlabExtras, PYRAMID_BINDING, WORD_MASKS_BINDING};
use crate::bounds::{BinRange, Bounds};
use crate::camera::View;
use crate::error::Result;
use crate::geometry::{position_layout, SceneGeometry, INSTANCE_LAYOUT};
use crate::gpu::{compute_pipeline_with_constants, texture_2d, GpuContext};
use crate::settings::Voxelizer;
pub use crate::shader::LayerExtent;
use crate::shader::ShaderSource;
use crate::timing::{per_pixel_pass, GpuTimer, Stage};
use crate::voxel_plan::{Layer, VoxelPlan, MAX_UNION_LAYERS};

/// The voxel grid on the GPU: one storage buffer per slab, and the word masks of the grid and the
/// column pyramid built over it (see [`crate::voxelize`], "Word masks").
pub(crate) struct VoxelGrid {
    pub layout: VoxelLayout,
    pub range: BinRange,
    pub slabs: Vec<wgpu::Buffer>,
    /// The word masks; `None` for the union scratch, which shares the grid's.
    pub masks: Option<wgpu::Buffer>,
}

impl VoxelGrid {
    /// A grid, with `extra_bytes` more after the grid in its first slab (the column pyramid's
    /// place when it shares the grid's buffer, [`crate::pyramid`]), and word masks of
    /// `mask_words` words unless 0.
    pub fn new(ctx: &GpuContext, layout: VoxelLayout, range: BinRange, extra_bytes: u64, mask_words: u64) -> VoxelGrid {
        let slabs = (0..layout.slabs)
            .map(|s| {
                ctx.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(&format!("vsao_voxelize_slab{s}")),
                    size: layout.slab_bytes() + if s == 0 { extra_bytes } else { 0 },
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            })
            .collect();
        let masks = (mask_words > 0).then(|| {
            ctx.create_buffer(&wgpu::BufferDescriptor {
                label: Some("vsao_voxelize_word_masks"),
                size: mask_words * 4,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        VoxelGrid { layout, range, slabs, masks }
    }

    /// Bind group of the slabs for `layout` (one of [`slab_layout`]'s, for this grid's slab
    /// count) and the buffers of `extras` that the layout has (see [`SlabBuffers`]).
    pub(crate) fn bind_group(
        &self,
        ctx: &GpuContext,
        layout: &wgpu::BindGroupLayout,
        extras: SlabBuffers<'_>,
        label: &str,
    ) -> wgpu::BindGroup {
        let mut entries: Vec<_> = self
            .slabs
            .iter()
            .enumerate()
            .map(|(s, b)| wgpu::BindGroupEntry { binding: s as u32, resource: b.as_entire_binding() })
            .collect();
        let SlabBuffers { pyramid, world, counters, masks } = extras;
        let bindings = [
            (PYRAMID_BINDING, pyramid),
            (super::wgsl::WORLD_GRID_BINDING, world),
            (super::wgsl::COUNTERS_BINDING, counters),
            (WORD_MASKS_BINDING, masks),
        ];
        for (binding, buffer) in bindings {
            if let Some(b) = buffer {
                entries.push(wgpu::BindGroupEntry { binding, resource: b.as_entire_binding() });
            }
        }
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout, entries: &entries })
    }

    /// Writes a grid in the raw-dump layout into the slabs (for tests of the passes that read it).
    #[cfg(any(test, feature = "testing"))]
    pub fn write_raw(&self, ctx: &GpuContext, raw: &[u32]) {
        let l = self.layout;
        let mut slabs = vec![vec![0u32; (l.slab_bytes() / 4) as usize]; l.slabs as usize];
        for y in 0..l.height {
            for x in 0..l.width {
                for w in 0..l.words {
                    let (s, i) = l.index(x, y, w);
                    slabs[s][i] = raw[((y * l.width + x) * l.words + w) as usize];
                }
            }
        }
        for (buffer, words) in self.slabs.iter().zip(&slabs) {
            ctx.queue.write_buffer(buffer, 0, bytemuck::cast_slice(words));
        }
        // No flips to resolve, and each column's nonzero words.
        if let Some(masks) = &self.masks {
            let columns = raw.chunks(l.words as usize);
            let occupied = columns.map(|c| c.iter().enumerate().fold(0u32, |m, (w, &x)| m | (u32::from(x != 0) << w)));
            let level0: Vec<u32> = std::iter::repeat_n(0, l.pixels() as usize).chain(occupied).collect();
            ctx.queue.write_buffer(masks, 0, bytemuck::cast_slice(&level0));
        }
    }

    /// Reads the grid back in the raw-dump layout (see [`crate::voxelize`]).
    pub fn read_raw(&self, ctx: &GpuContext) -> Result<Vec<u32>> {
        let l = self.layout;
        let slabs: Vec<Vec<u32>> =
            self.slabs.iter().map(|b| ctx.read_buffer(b).map(|v| bytemuck::cast_slice(&v).to_vec())).collect::<Result<_>>()?;
        let mut out = vec![0u32; (l.width * l.height * l.words) as usize];
        for y in 0..l.height {
            for x in 0..l.width {
                for w in 0..l.words {
                    let (s, i) = l.index(x, y, w);
                    out[((y * l.width + x) * l.words + w) as usize] = slabs[s][i];
                }
            }
        }
        Ok(out)
    }
}

/// The buffers a slab group binds beside the slabs, as [`SlabExtras`] lays them out: the column
/// pyramid's own buffer at [`PYRAMID_BINDING`], the world grid and the work counters at
/// [`super::WORLD_GRID_BINDING`] and [`super::COUNTERS_BINDING`] (the occlusion pass's; the
/// counters also the resolves'), and the word masks at [`WORD_MASKS_BINDING`] (the
/// voxelization's).
#[derive(Clone, Copy, Default)]
pub(crate) struct SlabBuffers<'a> {
    pub pyramid: Option<&'a wgpu::Buffer>,
    pub world: Option<&'a wgpu::Buffer>,
    pub counters: Option<&'a wgpu::Buffer>,
    pub masks: Option<&'a wgpu::Buffer>,
}

/// What one frame's voxelization writes, and through which bindings: the grid, its bind group,
/// the union scratch, and the colour target its raster passes need: one view's, and passed
/// together to [`VoxelizePass::record`].
#[derive(Clone, Copy)]
pub struct VoxelizeTargets<'a> {
    /// The frame's constants.
    pub frame: &'a wgpu::BindGroup,
    /// The grid the frame's voxels go into.
    pub grid: &'a VoxelGrid,
    /// `grid`'s bind group for [`VoxelizePass::slab_layout`].
    pub slabs: &'a wgpu::BindGroup,
    /// The union scratch, its extents written for this frame ([`UnionScratch::write_extents`]);
    /// `None` voxelizes every layer into the grid as one parity layer.
    pub scratch: Option<&'a UnionScratch>,
    /// Any texture view of the grid's size in `R8Unorm` (see [`VoxelizePass::dummy_target`]).
    pub target: &'a wgpu::TextureView,
}

/// The voxelization pass: clear, rasterize, and (parity variant) resolve.
pub(crate) struct VoxelizePass {
    pub slab_layout: wgpu::BindGroupLayout,
    /// The union scratch grid's slabs, as many as the grid's (see [`UnionScratch`]).
    pub scratch_layout: wgpu::BindGroupLayout,
    /// A layer's extent, a uniform at a dynamic offset.
    pub extent_layout: wgpu::BindGroupLayout,
    resolves: Resolves,
    /// The same, counting their words into the work counters (`COUNTERS`), made on the first
    /// frame with counters ([`VoxelizePass::prepare_counts`]).
    counting_resolves: Option<Resolves>,
    resolve_module: wgpu::ShaderModule,
    union_layout: wgpu::PipelineLayout,
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    /// The mask, parity and shell raster pipelines, one set per position stride seen so far.
    rasters: std::collections::HashMap<u64, Rasters>,
    /// The counting pipelines (the same raster state, fragments that only count), made for a
    /// stride on the first frame with counters ([`VoxelizePass::prepare_counts`]).
    count_rasters: std::collections::HashMap<u64, Rasters>,
    count_layout: wgpu::PipelineLayout,
    /// Whether geometry in front of the near plane is rasterized (see [`crate::voxelize`]).
    pub unclipped_near: bool,
}

/// The resolve passes' pipelines: parity, union, union with the tail clipped.
struct Resolves {
    parity: wgpu::ComputePipeline,
    union: wgpu::ComputePipeline,
    union_clip: wgpu::ComputePipeline,
}

impl Resolves {
    /// The pipelines of `module` (voxelize_resolve.wgsl), counting their words with `counting`.
    fn new(
        ctx: &GpuContext,
        module: &wgpu::ShaderModule,
        layout: &wgpu::PipelineLayout,
        union_layout: &wgpu::PipelineLayout,
        counting: bool,
    ) -> Resolves {
        let flag = |on: bool| f64::from(u8::from(on));
        let make = |label: &str, layout, entry, clip: bool| {
            compute_pipeline_with_constants(ctx, label, layout, module, entry, &[("COUNTERS", flag(counting)), ("CLIP_TAIL", flag(clip))])
        };
        Resolves {
            parity: make("vsao_voxelize_resolve_parity_pipeline", layout, "resolve_parity", false),
            union: make("vsao_voxelize_resolve_union_pipeline", union_layout, "resolve_union", false),
            union_clip: make("vsao_voxelize_resolve_union_clip_pipeline", union_layout, "resolve_union", true),
        }
    }
}

/// The raster pipelines for one position stride.
struct Rasters {
    mask: wgpu::RenderPipeline,
    parity: wgpu::RenderPipeline,
    shell: wgpu::RenderPipeline,
}

/// The grid that parity layers are voxelized into before they are united with the main grid,
/// laid out as the grid, in as many slabs (see [`crate::voxelize`]).
pub struct UnionScratch {
    pub grid: VoxelGrid,
    /// `grid` bound as a voxel grid (for rasterizing into it).
    pub as_slabs: wgpu::BindGroup,
    /// `grid` bound as the scratch of `resolve_union`.
    pub as_scratch: wgpu::BindGroup,
    /// Each layer's [`LayerExtent`] in this frame, [`LAYER_STRIDE`] apart, and the same on the
    /// CPU for the dispatch sizes (written by [`UnionScratch::write_extents`]).
    extents: wgpu::Buffer,
    extents_group: wgpu::BindGroup,
    frame_extents: Vec<LayerExtent>,
}

impl UnionScratch {
    /// The scratch of a grid of `layout`, whose word masks are `masks`; `counters` fills the
    /// slab group's counters binding, which nothing that draws into the scratch uses.
    pub fn new(
        ctx: &GpuContext,
        pass: &VoxelizePass,
        layout: VoxelLayout,
        range: BinRange,
        masks: &wgpu::Buffer,
        counters: &wgpu::Buffer,
    ) -> UnionScratch {
        let grid = VoxelGrid::new(ctx, layout, range, 0, 0);
        let buffers = SlabBuffers { masks: Some(masks), counters: Some(counters), ..Default::default() };
        let as_slabs = grid.bind_group(ctx, &pass.slab_layout, buffers, "vsao_voxelize_scratch_slab_group");
        let as_scratch = grid.bind_group(ctx, &pass.scratch_layout, SlabBuffers::default(), "vsao_voxelize_scratch_group");
        let extents = ctx.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vsao_voxelize_layer_extents"),
            size: LAYER_STRIDE * 2 * MAX_UNION_LAYERS as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let extents_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vsao_voxelize_layer_extent_group"),
            layout: &pass.extent_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &extents,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<LayerExtent>() as u64),
                }),
            }],
        });
        UnionScratch { grid, as_slabs, as_scratch, extents, extents_group, frame_extents: Vec::new() }
    }

    /// Writes where each layer that goes through the scratch lies in `view`'s frame, for the next
    /// frame recorded: the union's dispatch covers only its layer's pixels.
    pub fn write_extents(&mut self, ctx: &GpuContext, plan: &VoxelPlan, view: &View) {
        let (_, through_scratch) = split_layers(plan, true);
        self.frame_extents = through_scratch.iter().map(|l| LayerExtent::of(&l.bounds, view)).collect();
        let mut bytes = vec![0u8; (LAYER_STRIDE as usize) * self.frame_extents.len()];
        for (k, e) in self.frame_extents.iter().enumerate() {
            let at = k * LAYER_STRIDE as usize;
            bytes[at..at + std::mem::size_of::<LayerExtent>()].copy_from_slice(bytemuck::bytes_of(e));
        }
        if !bytes.is_empty() {
            ctx.queue.write_buffer(&self.extents, 0, &bytes);
        }
    }
}

/// Which of `plan`'s index range goes straight into the grid, and which layers go through the
/// union scratch. With a scratch, the first layer goes into the grid directly if it needs no
/// clipping, and every other layer through the scratch. Without one (a grid in slabs), all layers
/// are one parity layer in the grid: overlaps cancel and tails are not clipped.
fn split_layers(plan: &VoxelPlan, scratch: bool) -> (std::ops::Range<u32>, &[Layer]) {
    match (scratch, plan.layers.first(), plan.layers.last()) {
        (_, None, _) | (_, _, None) => (0..0, &[]),
        (false, Some(a), Some(b)) => (a.range.start..b.range.end, &[]),
        (true, Some(a), _) if !a.clip => (a.range.clone(), &plan.layers[1..]),
        (true, Some(_), _) => (0..0, &plan.layers[..]),
    }
}

/// Which raster pipeline draws.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Entry {
    Mask,
    Parity,
    Shell,
}

/// The rasterization's shader, for grids of `slabs` slabs.
pub(crate) fn raster_shader(slabs: u32) -> ShaderSource {
    crate::shader_source!("vsao_voxelize_shader", ["voxelize.wgsl"])
        .with_generated("slab_wgsl", &slab_wgsl(GridShape::slabs(slabs), SlabAccess::Atomic))
}

/// The resolve and union passes' shader, for grids of `slabs` slabs.
pub(crate) fn resolve_shader(slabs: u32) -> ShaderSource {
    crate::shader_source!("vsao_voxelize_resolve_shader", ["voxelize_resolve.wgsl"])
        .with_generated("slab_wgsl", &slab_wgsl(GridShape::slabs(slabs), SlabAccess::Resolve))
}

/// A colour target the rasterizer needs but nothing writes: WebGPU has no attachment-less passes.
const DUMMY_TARGET: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;

impl VoxelizePass {
    /// The pass for grids of `slabs` slabs; `counters_layout` is the work counters' group.
    pub fn new(
        ctx: &GpuContext,
        frame_layout: &wgpu::BindGroupLayout,
        counters_layout: &wgpu::BindGroupLayout,
        slabs: u32,
    ) -> VoxelizePass {
        let device = &ctx.device;
        let stages = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let extras = SlabExtras { masks: true, counters: true, ..Default::default() };
        let slab_layout = slab_layout(ctx, slabs, false, extras, stages, "vsao_voxelize_slab_layout");
        let module = ctx.create_shader_module(&raster_shader(slabs));
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_voxelize_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&slab_layout)],
            immediate_size: 0,
        });
        let resolve_module = ctx.create_shader_module(&resolve_shader(slabs));
        let scratch_layout =
            self::slab_layout(ctx, slabs, false, SlabExtras::default(), wgpu::ShaderStages::COMPUTE, "vsao_voxelize_scratch_layout");
        let extent_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vsao_voxelize_layer_extent_layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<LayerExtent>() as u64),
                },
                count: None,
            }],
        });
        let union_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_voxelize_union_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&slab_layout), Some(&scratch_layout), Some(&extent_layout)],
            immediate_size: 0,
        });
        let unclipped_near = ctx.has_depth_clip_control();
        let count_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_voxelize_count_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), None, Some(counters_layout)],
            immediate_size: 0,
        });
        let mut pass = VoxelizePass {
            resolves: Resolves::new(ctx, &resolve_module, &layout, &union_layout, false),
            counting_resolves: None,
            resolve_module,
            union_layout,
            module,
            layout,
            rasters: Default::default(),
            count_rasters: Default::default(),
            count_layout,
            slab_layout,
            scratch_layout,
            extent_layout,
            unclipped_near,
        };
        // Tightly packed positions, what an uploaded mesh draws.
        pass.prepare(ctx, 12);
        pass
    }

    /// Whether the raster pipelines for this position stride are made.
    pub fn has(&self, stride: u64) -> bool {
        self.rasters.contains_key(&stride)
    }

    /// Makes the raster pipelines for draws of this position stride, once.
    pub fn prepare(&mut self, ctx: &GpuContext, stride: u64) {
        let (module, layout, unclipped_near) = (&self.module, &self.layout, self.unclipped_near);
        self.rasters.entry(stride).or_insert_with(|| raster_pipelines(ctx, module, layout, stride, unclipped_near, ""));
    }

    /// Makes the counting pipelines for draws of this position stride, and the counting
    /// resolves, once.
    pub fn prepare_counts(&mut self, ctx: &GpuContext, stride: u64) {
        let (module, layout, unclipped_near) = (&self.module, &self.count_layout, self.unclipped_near);
        self.count_rasters.entry(stride).or_insert_with(|| raster_pipelines(ctx, module, layout, stride, unclipped_near, "count_"));
        if self.counting_resolves.is_none() {
            self.counting_resolves = Some(Resolves::new(ctx, &self.resolve_module, &self.layout, &self.union_layout, true));
        }
    }

    /// Whether the counting pipelines for this position stride are made.
    pub fn has_counts(&self, stride: u64) -> bool {
        self.count_rasters.contains_key(&stride) && self.counting_resolves.is_some()
    }
}

/// A raster pass over the never-written colour target, which WebGPU's passes need.
fn raster_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    target: &wgpu::TextureView,
    timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: target,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT), store: wgpu::StoreOp::Discard },
        })],
        depth_stencil_attachment: None,
        timestamp_writes,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// The mask, parity and shell raster pipelines of one position stride: entry points `fs_mask`,
/// `fs_parity`, `fs_shell`, or with `prefix` "count_" the counting ones.
fn raster_pipelines(
    ctx: &GpuContext,
    module: &wgpu::ShaderModule,
    layout: &wgpu::PipelineLayout,
    stride: u64,
    unclipped_near: bool,
    prefix: &str,
) -> Rasters {
    let raster = |entry: &str| {
        ctx.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(&format!("vsao_voxelize_{entry}_pipeline")),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(position_layout(stride)), Some(INSTANCE_LAYOUT)],
            },
            // All faces, no culling, no depth test: every surface crossing flips the parity.
            primitive: wgpu::PrimitiveState { cull_mode: None, unclipped_depth: unclipped_near, ..Default::default() },
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState { format: DUMMY_TARGET, blend: None, write_mask: wgpu::ColorWrites::empty() })],
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    let entry = |name: &str| format!("fs_{prefix}{name}");
    Rasters { mask: raster(&entry("mask")), parity: raster(&entry("parity")), shell: raster(&entry("shell")) }
}

impl VoxelizePass {
    /// Records the voxelization of `geometry` into `targets.grid`: parity layer 0 with `variant`,
    /// each further layer into the union scratch and united with the grid, then the open
    /// components' shells. Without a scratch (a grid in slabs) every layer goes into the grid by
    /// parity, so overlapping closed meshes cancel there as in the paper. With `counting` the
    /// resolves count their words into the counters bound in `targets.slabs` (their pipelines
    /// made by [`VoxelizePass::prepare_counts`]).
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: VoxelizeTargets<'_>,
        geometry: &SceneGeometry,
        variant: Voxelizer,
        counting: bool,
        timer: &mut GpuTimer,
    ) {
        let resolves = if counting { self.counting_resolves.as_ref().expect("prepared for counting") } else { &self.resolves };
        let VoxelizeTargets { frame, grid, slabs, scratch, target } = targets;
        let size = (grid.layout.width, grid.layout.height);
        let v = &geometry.voxel;
        let plan = &v.plan;
        // Zero the grid before the fragments flip it: a transfer command, which the driver does at
        // memory speed, instead of a compute pass of atomic stores.
        for slab in &grid.slabs {
            encoder.clear_buffer(slab, 0, Some(grid.layout.slab_bytes()));
        }
        // And the grid's flip and occupied-word masks: the resolves and the shells add to them.
        if let Some(masks) = &grid.masks {
            encoder.clear_buffer(masks, 0, Some(2 * grid.layout.pixels() * 4));
        }
        let (direct, through_scratch) = split_layers(plan, scratch.is_some());
        // What a raster pass draws: a range of a mesh's voxel index order, or, for draws, the
        // closed ones (a parity layer) or the sheets (shells).
        #[derive(Clone, Copy, PartialEq)]
        enum Pick {
            Parity,
            Shell,
        }
        let raster = |encoder: &mut wgpu::CommandEncoder,
                      timer: &mut GpuTimer,
                      entry: Entry,
                      group: &wgpu::BindGroup,
                      range: std::ops::Range<u32>| {
            let timestamp_writes = timer.render(encoder, Stage::Voxelize);
            let mut pass = raster_pass(encoder, "vsao_voxelize_raster_pass", target, timestamp_writes);
            pass.set_bind_group(0, frame, &[]);
            pass.set_bind_group(1, group, &[]);
            let pipeline = |stride: u64| {
                let r = &self.rasters[&stride];
                match entry {
                    Entry::Mask => &r.mask,
                    Entry::Parity => &r.parity,
                    Entry::Shell => &r.shell,
                }
            };
            match &v.indices {
                Some(indices) => {
                    // A mesh: its one draw's vertices, the range of its voxel index order.
                    let d = &geometry.draws[0];
                    pass.set_pipeline(pipeline(d.positions.stride));
                    pass.set_vertex_buffer(0, d.positions.buffer.slice(d.positions.offset..));
                    pass.set_vertex_buffer(1, geometry.instances.slice(..));
                    pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(range, 0, 0..1);
                }
                None => {
                    let pick = if entry == Entry::Shell { Pick::Shell } else { Pick::Parity };
                    for (k, d) in geometry.draws.iter().enumerate() {
                        if d.sheet == (pick == Pick::Shell) {
                            pass.set_pipeline(pipeline(d.positions.stride));
                            geometry.draw_instances(&mut pass, k, false);
                        }
                    }
                }
            }
            drop(pass);
            timer.end(encoder);
        };
        let pipeline = match variant {
            Voxelizer::Mask => Entry::Mask,
            Voxelizer::Parity => Entry::Parity,
        };
        if !direct.is_empty() {
            raster(encoder, timer, pipeline, slabs, direct);
            if variant == Voxelizer::Parity {
                per_pixel_pass(encoder, "vsao_voxelize_resolve_pass", Stage::Voxelize, &resolves.parity, &[frame, slabs], size, timer);
            }
        }
        if let (Some(scratch), false) = (scratch, through_scratch.is_empty()) {
            // Each resolve covers only its layer's pixels (and words with flips), and zeroes the scratch words
            // it reads, so that the next layer finds it clear: one clear a frame, for safety.
            for slab in &scratch.grid.slabs {
                encoder.clear_buffer(slab, 0, None);
            }
            debug_assert_eq!(scratch.frame_extents.len(), through_scratch.len(), "write_extents ran for this frame");
            for (k, (layer, extent)) in through_scratch.iter().zip(&scratch.frame_extents).enumerate() {
                if extent.size[0] == 0 || extent.size[1] == 0 {
                    continue;
                }
                raster(encoder, timer, Entry::Parity, &scratch.as_slabs, layer.range.clone());
                let timestamp_writes = timer.compute(encoder, Stage::Voxelize);
                let mut pass =
                    encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("vsao_voxelize_union_pass"), timestamp_writes });
                pass.set_pipeline(if layer.clip { &resolves.union_clip } else { &resolves.union });
                pass.set_bind_group(0, frame, &[]);
                pass.set_bind_group(1, slabs, &[]);
                pass.set_bind_group(2, &scratch.as_scratch, &[]);
                pass.set_bind_group(3, &scratch.extents_group, &[(k as u64 * LAYER_STRIDE) as u32]);
                pass.dispatch_workgroups(extent.size[0].div_ceil(UNION_WORKGROUP), extent.size[1].div_ceil(UNION_WORKGROUP), 1);
                drop(pass);
                timer.end(encoder);
            }
        }
        if !plan.shell.is_empty() {
            raster(encoder, timer, Entry::Shell, slabs, plan.shell.clone());
        }
    }

    /// Records the counting of what [`VoxelizePass::record`] rasterizes (the work counters,
    /// `counters`): the same triangles with the same raster state and the same entry for each
    /// range, into fragment entries that count fragments and the atomics the real entry issues.
    /// The counting pipelines for the draws' strides are made ([`VoxelizePass::prepare_counts`]).
    pub fn record_counts(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &wgpu::BindGroup,
        counters: &wgpu::BindGroup,
        targets: VoxelizeTargets<'_>,
        geometry: &SceneGeometry,
        variant: Voxelizer,
    ) {
        let VoxelizeTargets { scratch, target, .. } = targets;
        let scratch = scratch.is_some();
        let mut pass = raster_pass(encoder, "vsao_voxelize_count_pass", target, None);
        pass.set_bind_group(0, frame, &[]);
        pass.set_bind_group(2, counters, &[]);
        fn closed(r: &Rasters, variant: Voxelizer) -> &wgpu::RenderPipeline {
            if variant == Voxelizer::Mask {
                &r.mask
            } else {
                &r.parity
            }
        }
        let plan = &geometry.voxel.plan;
        match &geometry.voxel.indices {
            Some(indices) => {
                let d = &geometry.draws[0];
                let r = &self.count_rasters[&d.positions.stride];
                pass.set_vertex_buffer(0, d.positions.buffer.slice(d.positions.offset..));
                pass.set_vertex_buffer(1, geometry.instances.slice(..));
                pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
                let (direct, through_scratch) = split_layers(plan, scratch);
                if !direct.is_empty() {
                    pass.set_pipeline(closed(r, variant));
                    pass.draw_indexed(direct, 0, 0..1);
                }
                // The layers through the union scratch are drawn by parity.
                for layer in through_scratch {
                    pass.set_pipeline(&r.parity);
                    pass.draw_indexed(layer.range.clone(), 0, 0..1);
                }
                if !plan.shell.is_empty() {
                    pass.set_pipeline(&r.shell);
                    pass.draw_indexed(plan.shell.clone(), 0, 0..1);
                }
            }
            None => {
                for (k, d) in geometry.draws.iter().enumerate() {
                    let r = &self.count_rasters[&d.positions.stride];
                    pass.set_pipeline(if d.sheet { &r.shell } else { closed(r, variant) });
                    geometry.draw_instances(&mut pass, k, false);
                }
            }
        }
    }

    /// The never-written colour target the raster pass needs, for a grid of `width × height`.
    pub fn dummy_target(ctx: &GpuContext, width: u32, height: u32) -> wgpu::Texture {
        texture_2d(ctx, "vsao_voxelize_dummy_target", width, height, DUMMY_TARGET, wgpu::TextureUsages::RENDER_ATTACHMENT)
    }
}

impl LayerExtent {
    /// The extent of a layer of `bounds` in `view`.
    pub fn of(bounds: &Bounds, view: &View) -> LayerExtent {
        let (w, h) = (view.width, view.height);
        let all = LayerExtent { origin: [0, 0], size: [w, h] };
        if bounds.is_empty() {
            return all;
        }
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for c in bounds.corners() {
            let p = view.view_from_world.transform_point3(c);
            if -p.z <= 1e-6 * view.camera.far {
                return all;
            }
            let clip = view.clip_from_view * p.extend(1.0);
            let px = Vec2::new((clip.x / clip.w + 1.0) * 0.5 * w as f32, (1.0 - clip.y / clip.w) * 0.5 * h as f32);
            lo = lo.min(px);
            hi = hi.max(px);
        }
        let x0 = (lo.x.floor() - 1.0).clamp(0.0, w as f32) as u32;
        let y0 = (lo.y.floor() - 1.0).clamp(0.0, h as f32) as u32;
        let x1 = (hi.x.ceil() + 1.0).clamp(0.0, w as f32) as u32;
        let y1 = (hi.y.ceil() + 1.0).clamp(0.0, h as f32) as u32;
        LayerExtent { origin: [x0, y0], size: [x1 - x0, y1 - y0] }
    }
}

/// Side of `resolve_union`'s workgroups: the shaders' `WORKGROUP`.
const UNION_WORKGROUP: u32 = crate::shader::WORKGROUP;

/// Stride of the per-layer extents in their uniform buffer: WebGPU's default
/// `min_uniform_buffer_offset_alignment`.
pub const LAYER_STRIDE: u64 = 256;

//! The column pyramid: the voxel grid's columns OR-reduced 2 × 2 at a time, level by level, so
//! that the exact traversal of the occlusion pass skips empty space in large cells, as a Hi-Z
//! trace does over a depth pyramid (Uludag 2014).
//!
//! Level `l ≥ 1` has `⌈W/2^l⌉ × ⌈H/2^l⌉` columns of `bins/32` words each; bin `k` of column
//! `(x, y)` is set when bin `k` is occupied in any pixel of `[x·2^l, (x+1)·2^l) × [y·2^l,
//! (y+1)·2^l)`. Level 0 is the grid itself and is not copied. The levels lie one after the other in
//! one buffer, each laid out as the grid is (word-major in 4 × 4 tiles, [`crate::voxelize`]): word
//! `w` of column `(x, y)` of level `l` is element `offset[l] + tiled_index(size_l, x, y, w)`. The
//! whole pyramid is about a third of the grid (Σ 4^−l), 21 MiB beside the grid's 64 MiB at 1024²
//! and 512 bins, and must fit one binding (2458², a 2048² image with a 10% guard band,
//! takes 123 MiB at 512 bins).
//!
//! Every level keeps the grid's depth resolution. Halving it at each level would make the pyramid
//! a seventh of the grid, but at coarse levels a bin would then span so much depth that cells are
//! almost never empty, and the traversal would stop skipping (docs/performance.md, "Tried and not
//! kept").

use crate::gpu::{compute_pipeline, storage_buffer_entry, uniform_entry, GpuContext};
use crate::shader::{PyramidLevelUniform, ShaderSource};
use crate::timing::{per_pixel_pass, GpuTimer, Stage};

/// Most pyramid levels: cells of up to 32 × 32 pixels. A segment of the AO radius seldom spans
/// more on screen, and coarser cells would almost never be empty at the segment's depths.
pub const MAX_PYRAMID_LEVELS: u32 = 5;

/// Where each level of the pyramid lies in its buffer, and each level's occupied-word masks in
/// the word masks ([`crate::voxelize`], "Word masks"); see the module docs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PyramidLayout {
    /// Columns of levels 1, 2, …
    pub sizes: Vec<(u32, u32)>,
    /// Word offset of levels 1, 2, …
    pub offsets: Vec<u32>,
    pub words_per_column: u32,
    pub total_words: u64,
    /// Word offset in the word masks of the occupied-word masks of levels 0 (the grid), 1, 2, …,
    /// one word a column in row-major order, after the grid's flip masks.
    pub mask_offsets: Vec<u32>,
    /// Words of the word masks.
    pub mask_words: u64,
}

impl PyramidLayout {
    pub fn new(width: u32, height: u32, bins: u32) -> PyramidLayout {
        let words_per_column = bins / 32;
        let levels = MAX_PYRAMID_LEVELS.min(width.max(height).max(1).ilog2());
        let (mut sizes, mut offsets, mut total_words) = (Vec::new(), Vec::new(), 0u64);
        let pixels = width as u64 * height as u64;
        let (mut mask_offsets, mut mask_words) = (vec![pixels as u32], 2 * pixels);
        for l in 1..=levels {
            let s = (width.div_ceil(1 << l), height.div_ceil(1 << l));
            sizes.push(s);
            offsets.push(total_words as u32);
            total_words += crate::voxelize::tiled_plane_words(s) * words_per_column as u64;
            mask_offsets.push(mask_words as u32);
            mask_words += s.0 as u64 * s.1 as u64;
        }
        PyramidLayout { sizes, offsets, words_per_column, total_words, mask_offsets, mask_words }
    }
    /// Levels above the grid.
    pub fn levels(&self) -> u32 {
        self.sizes.len() as u32
    }
    /// Index of word `w` of column `(x, y)` of level `l ≥ 1`.
    pub fn index(&self, l: u32, x: u32, y: u32, w: u32) -> usize {
        self.offsets[l as usize - 1] as usize + crate::voxelize::tiled_index(self.sizes[l as usize - 1], x, y, w)
    }
    /// Bytes of the pyramid buffer (at least one word, so that it can always be bound).
    pub fn bytes(&self) -> u64 {
        self.total_words.max(1) * 4
    }
}

/// The pyramid of one image size and bin count, with a bind group per level: in its own buffer,
/// or in the grid's first slab after the grid ([`crate::voxelize::GridShape`]).
pub struct PyramidTargets {
    pub layout: PyramidLayout,
    /// The pyramid's own buffer; `None` when it lies in the grid's.
    pub buffer: Option<wgpu::Buffer>,
    /// Word offset of level 1 in the buffer that holds it.
    pub base: u32,
    /// The buffer that holds the pyramid (its own or the grid's first slab), cleared before the
    /// levels are reduced.
    holder: wgpu::Buffer,
    groups: Vec<wgpu::BindGroup>,
}

/// The pass that builds the pyramid from the voxel grid.
pub(crate) struct PyramidPass {
    pub level_layout: wgpu::BindGroupLayout,
    reduce_grid: wgpu::ComputePipeline,
    reduce_pyramid: wgpu::ComputePipeline,
    pyramid_in_grid: bool,
}

impl PyramidPass {
    /// The pass for grids of `shape`. `slab_layout` is the voxelization's (read-write slabs): the
    /// pass reads the grid through the voxelization's own bind group, and writes the pyramid there
    /// too when it lies in the grid's buffer.
    pub fn new(
        ctx: &GpuContext,
        frame_layout: &wgpu::BindGroupLayout,
        slab_layout: &wgpu::BindGroupLayout,
        shape: crate::voxelize::GridShape,
    ) -> PyramidPass {
        let device = &ctx.device;
        let own_buffer = [storage_buffer_entry(1, false)];
        let entries = [&[uniform_entry(0)][..], if shape.pyramid_in_grid { &[] } else { &own_buffer[..] }].concat();
        let level_layout = device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("vsao_pyramid_level_layout"), entries: &entries });
        let module = ctx.create_shader_module(&shader(shape));
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_pyramid_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(slab_layout), Some(&level_layout)],
            immediate_size: 0,
        });
        let reduce_grid = compute_pipeline(ctx, "vsao_pyramid_reduce_grid_pipeline", &layout, &module, "reduce_grid");
        let reduce_pyramid = compute_pipeline(ctx, "vsao_pyramid_reduce_pyramid_pipeline", &layout, &module, "reduce_pyramid");
        PyramidPass { level_layout, reduce_grid, reduce_pyramid, pyramid_in_grid: shape.pyramid_in_grid }
    }

    /// The per-level bind groups of a pyramid of `layout`, and its own buffer unless it lies in
    /// the grid's, at word `base_in_grid` of the grid's first slab `grid_slab`.
    pub fn targets(&self, ctx: &GpuContext, layout: PyramidLayout, grid_slab: &wgpu::Buffer, base_in_grid: u32) -> PyramidTargets {
        let buffer = (!self.pyramid_in_grid).then(|| {
            ctx.create_buffer(&wgpu::BufferDescriptor {
                label: Some("vsao_pyramid_buffer"),
                size: layout.bytes(),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        let holder = buffer.clone().unwrap_or_else(|| grid_slab.clone());
        let base = if self.pyramid_in_grid { base_in_grid } else { 0 };
        let groups = (1..=layout.levels())
            .map(|level| {
                let uniform = ctx.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(&format!("vsao_pyramid_level{level}_uniform")),
                    contents: bytemuck::bytes_of(&PyramidLevelUniform {
                        level,
                        mask_below: layout.mask_offsets[level as usize - 1],
                        mask_level: layout.mask_offsets[level as usize],
                        _pad: 0,
                    }),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() }];
                if let Some(b) = &buffer {
                    entries.push(wgpu::BindGroupEntry { binding: 1, resource: b.as_entire_binding() });
                }
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(&format!("vsao_pyramid_level{level}_group")),
                    layout: &self.level_layout,
                    entries: &entries,
                })
            })
            .collect();
        PyramidTargets { layout, buffer, base, holder, groups }
    }

    /// Records the reduction of every level, finest first (stage "pyramid"). `slabs` is the
    /// grid's bind group for the voxelization's slab layout, its word masks included. The levels
    /// are cleared first: the reductions write only the words their masks name.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &wgpu::BindGroup,
        slabs: &wgpu::BindGroup,
        targets: &PyramidTargets,
        timer: &mut GpuTimer,
    ) {
        if targets.layout.total_words > 0 {
            encoder.clear_buffer(&targets.holder, targets.base as u64 * 4, Some(targets.layout.total_words * 4));
        }
        for (l, group) in targets.groups.iter().enumerate() {
            let size = targets.layout.sizes[l];
            let pipeline = if l == 0 { &self.reduce_grid } else { &self.reduce_pyramid };
            per_pixel_pass(encoder, "vsao_pyramid_reduce_pass", Stage::Pyramid, pipeline, &[frame, slabs, group], size, timer);
        }
    }
}

/// The reductions' shader, for grids of `shape`: they read the grid through the voxelization's
/// bind group (read-write slabs).
pub(crate) fn shader(shape: crate::voxelize::GridShape) -> ShaderSource {
    crate::shader_source!("vsao_pyramid_shader", ["pyramid.wgsl"])
        .with_generated("slab_wgsl", &crate::voxelize::slab_wgsl(shape, crate::voxelize::SlabAccess::ReadWrite))
}

/// The CPU model of the pyramid: level `l` (1-based) of a raw grid (`vsao voxelize`'s layout:
/// word `(y·W + x)·(bins/32) + w`), in the pyramid buffer's layout.
#[cfg(any(test, feature = "testing"))]
pub fn reduce_cpu(raw: &[u32], width: u32, height: u32, bins: u32) -> Vec<u32> {
    let layout = PyramidLayout::new(width, height, bins);
    let words = layout.words_per_column as usize;
    let mut out = vec![0u32; layout.total_words as usize];
    let (mut below, mut below_size): (Vec<u32>, (u32, u32)) = (raw.to_vec(), (width, height));
    for (l, &(w, h)) in layout.sizes.iter().enumerate() {
        let mut level = vec![0u32; (w * h) as usize * words];
        for y in 0..h {
            for x in 0..w {
                for k in 0..4 {
                    let (cx, cy) = (2 * x + (k & 1), 2 * y + (k >> 1));
                    if cx >= below_size.0 || cy >= below_size.1 {
                        continue;
                    }
                    let (dst, src) = (((y * w + x) as usize) * words, ((cy * below_size.0 + cx) as usize) * words);
                    for i in 0..words {
                        level[dst + i] |= below[src + i];
                    }
                }
            }
        }
        for y in 0..h {
            for x in 0..w {
                for k in 0..words {
                    out[layout.index(l as u32 + 1, x, y, k as u32)] = level[((y * w + x) as usize) * words + k];
                }
            }
        }
        below = level;
        below_size = (w, h);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_stacks_levels_and_caps_them() {
        let l = PyramidLayout::new(200, 100, 384);
        assert_eq!(l.levels(), MAX_PYRAMID_LEVELS);
        assert_eq!(l.sizes[..3], [(100, 50), (50, 25), (25, 13)]);
        assert_eq!(l.offsets[1], 100 * 52 * 12, "level 1's 100 × 50 columns padded to 4 × 4 tiles");
        let tiny = PyramidLayout::new(3, 2, 32);
        assert_eq!((tiny.levels(), tiny.sizes.clone()), (1, vec![(2, 1)]));
        assert_eq!(PyramidLayout::new(1, 1, 32).bytes(), 4, "an empty pyramid still binds one word");
    }

    #[test]
    fn cpu_reduction_ors_each_two_by_two_block() {
        // 3 × 2 pixels, one word each: level 1 is 2 × 1 columns, the second covering one column
        // of pixels (the grid's odd width).
        let raw = [0b0001, 0b0010, 0b0100, 0b1000, 0b1_0000, 0b10_0000];
        let p = reduce_cpu(&raw, 3, 2, 32);
        let l = PyramidLayout::new(3, 2, 32);
        assert_eq!((p[l.index(1, 0, 0, 0)], p[l.index(1, 1, 0, 0)]), (0b1_1011, 0b10_0100));
    }
}

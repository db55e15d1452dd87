//! The world grid: a binary occupancy grid of the whole scene in world space, which the occlusion
//! traversal continues into where the screen's voxels end (docs/world-grid.md).
//!
//! The screen-space voxels (§3–§5) hold only what the guard-banded frustum sees, between the
//! fitted bins. A direction that leaves that region before the radius — sideways out of the
//! frustum, past the far bin, or towards the camera in front of the near bin — would otherwise
//! count as open. The world grid answers for the rest of the segment, with the same binary
//! visibility and the same radius, by a 3D DDA (Amanatides & Woo 1987) in shaders/occlusion/world.wgsl.
//!
//! **What is stored.** A thin surface voxelization: a voxel is set when a triangle meets the
//! octahedron inscribed in it (Schwarz & Seidel 2010's 6-separating voxelization,
//! [`triangle_sets_voxel`]), voxels being half-open. A plane sets one voxel a column along the
//! axis its normal is nearest, and the set is 6-separating: a path of voxels that share faces
//! cannot cross the surface without meeting a set one. The DDA's path is such a path, so no
//! direction slips through a surface; solids need not be filled for binary visibility. A
//! conservative voxelization (every voxel the triangle touches) would also be, and stands up to
//! √3 voxels thick on a tilted surface where this one stands one.
//!
//! **Layout.** One bit a voxel, voxel (x, y, z) at bit `x + nx·(y + ny·z)` of a `u32` array
//! (bit i in word i / 32, bit i % 32): rows along x are runs of bits. Then one bit a block of
//! [`BLOCK`]³ voxels, laid out alike, set when any of its voxels is, and one bit a region of
//! [`BLOCK`]³ blocks: the DDA crosses an empty block, or an empty region, in one step. The grid
//! covers the scene's bounds and one voxel around them. Memory is nx·ny·nz / 8 bytes, 1/64 of
//! that for the blocks and 1/4096 for the regions, at most [`MAX_WORLD_GRID_BYTES`].
//!
//! **Voxel size.** By default ([`WorldGridLayout::for_scene`]) the largest power of two (in scene
//! units) no larger than R / [`VOXELS_PER_RADIUS`], so that a small change of radius keeps the
//! grid, doubled until the grid fits [`MAX_WORLD_GRID_BYTES`] and [`MAX_WORLD_GRID_SIDE`] a side.
//!
//! **Exact arithmetic.** Vertices are snapped to 1/[`SUBVOXELS`] of a voxel, as rasterizers snap
//! to sub-pixels, and the overlap test runs on those integers: the edge functions in `i32`, the
//! plane's value in 64 bits (two `i32` halves on the GPU, which has no 64-bit integers). So the
//! GPU's grid and the CPU model's ([`voxelize_cpu`]) agree bit for bit wherever their snapped
//! vertices do; only the transform to world space is floating point.

use glam::{Mat4, Vec3};

use crate::error::{Error, Param, Result};
use crate::geometry::SceneGeometry;
use crate::gpu::{compute_pipeline, storage_buffer_entry, uniform_entry, GpuContext};
use crate::scene::Bounds;
#[cfg(any(test, feature = "testing"))]
use crate::scene::Mesh;
use crate::shader::ShaderSource;
/// What the build and the traversal share with their shaders ([`crate::shader`]): the snapping
/// steps a voxel, the DDA's bound on voxels, the blocks' side, the build's workgroup and chunk,
/// and the build's constants.
pub use crate::shader::{WorldBuildUniforms, BUILD_WORKGROUP, SUBVOXELS, WORLD_BLOCK as BLOCK};

/// Default voxel size: at most the radius over this (see the module's docs). Measured in
/// docs/world-grid.md ("Voxel size").
pub const VOXELS_PER_RADIUS: f32 = 128.0;
/// Most memory the grid takes: 32 MiB, 2^28 voxels (512³ is 16 MiB).
pub const MAX_WORLD_GRID_BYTES: u64 = 32 << 20;
/// Most voxels along one axis: snapped coordinates then stay within 2^14, which keeps every
/// product of the overlap test inside the integer ranges it is computed in.
pub const MAX_WORLD_GRID_SIDE: u32 = 1024;
/// Smallest voxel a caller may ask for, as a fraction of the radius: the DDA then crosses at most
/// √3·256 + 3 voxels a direction, within `MAX_WORLD_STEPS`.
pub const MIN_VOXEL_FRACTION_OF_RADIUS: f32 = 1.0 / 256.0;

/// Where the grid lies and how fine it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldGridLayout {
    /// World position of voxel (0, 0, 0)'s low corner.
    pub origin: Vec3,
    /// Edge of a voxel, scene units (a power of two unless the caller chose it).
    pub voxel: f32,
    /// Voxels along x, y and z.
    pub dims: [u32; 3],
}

impl WorldGridLayout {
    /// The grid over `bounds` with voxels of `voxel` units: the bounds and one voxel around them,
    /// the origin on a multiple of the voxel. Refused when it would exceed
    /// [`MAX_WORLD_GRID_BYTES`] or [`MAX_WORLD_GRID_SIDE`].
    pub fn with_voxel(bounds: &Bounds, voxel: f32) -> Result<WorldGridLayout> {
        if !(voxel.is_finite() && voxel > 0.0) {
            return Err(Error::invalid(Param::WorldVoxel, format!("{voxel} must be a finite number > 0")));
        }
        let lo = (bounds.min / voxel).floor() - Vec3::ONE;
        let hi = (bounds.max / voxel).floor() + Vec3::ONE;
        let dims_f = hi - lo + Vec3::ONE;
        let too_big = |why: String| Error::invalid(Param::WorldVoxel, format!("{voxel}: {why}; a larger voxel fits"));
        if dims_f.max_element() > MAX_WORLD_GRID_SIDE as f32 {
            return Err(too_big(format!(
                "the scene's bounds need {}×{}×{} voxels, over {MAX_WORLD_GRID_SIDE} a side",
                dims_f.x, dims_f.y, dims_f.z
            )));
        }
        let dims = [dims_f.x as u32, dims_f.y as u32, dims_f.z as u32];
        let layout = WorldGridLayout { origin: lo * voxel, voxel, dims };
        if layout.bytes() > MAX_WORLD_GRID_BYTES {
            return Err(too_big(format!(
                "the scene's bounds need {}×{}×{} voxels, {} MiB, over the {} MiB the world grid may take",
                dims[0],
                dims[1],
                dims[2],
                layout.bytes() >> 20,
                MAX_WORLD_GRID_BYTES >> 20
            )));
        }
        Ok(layout)
    }

    /// The default grid for a scene and radius (see the module's docs), or the caller's voxel.
    pub fn for_scene(bounds: &Bounds, radius: f32, voxel: Option<f32>) -> Result<WorldGridLayout> {
        if let Some(v) = voxel {
            if v < radius * MIN_VOXEL_FRACTION_OF_RADIUS {
                return Err(Error::invalid(
                    Param::WorldVoxel,
                    format!("{v}: finer than 1/256 of the radius {radius}; the traversal would cross more voxels than it visits"),
                ));
            }
            return Self::with_voxel(bounds, v);
        }
        let mut v = 2f32.powi((radius / VOXELS_PER_RADIUS).log2().floor() as i32);
        loop {
            match Self::with_voxel(bounds, v) {
                Ok(l) => return Ok(l),
                Err(_) if v < f32::MAX / 4.0 => v *= 2.0,
                Err(e) => return Err(e),
            }
        }
    }

    pub fn voxels(&self) -> u64 {
        self.dims.iter().map(|&d| d as u64).product()
    }
    /// Words of the voxels' bits.
    pub fn words(&self) -> u64 {
        self.voxels().div_ceil(32)
    }
    /// Blocks of [`BLOCK`]³ voxels along x, y and z.
    pub fn block_dims(&self) -> [u32; 3] {
        self.dims.map(|d| d.div_ceil(BLOCK))
    }
    /// Words of the blocks' bits, which follow the voxels' in the buffer.
    pub fn block_words(&self) -> u64 {
        self.block_dims().iter().map(|&d| d as u64).product::<u64>().div_ceil(32)
    }
    /// Regions of [`BLOCK`]³ blocks along x, y and z.
    pub fn region_dims(&self) -> [u32; 3] {
        self.block_dims().map(|d| d.div_ceil(BLOCK))
    }
    /// The word where the regions' bits start, after the blocks'.
    pub fn region_offset(&self) -> u64 {
        self.words() + self.block_words()
    }
    /// Words of the regions' bits.
    pub fn region_words(&self) -> u64 {
        self.region_dims().iter().map(|&d| d as u64).product::<u64>().div_ceil(32)
    }
    /// Words of the whole buffer: voxels, then blocks, then regions.
    pub fn all_words(&self) -> u64 {
        self.region_offset() + self.region_words()
    }
    /// The whole buffer's bytes.
    pub fn bytes(&self) -> u64 {
        4 * self.all_words()
    }
    /// Bit index of voxel (x, y, z).
    pub fn index(&self, x: u32, y: u32, z: u32) -> u64 {
        x as u64 + self.dims[0] as u64 * (y as u64 + self.dims[1] as u64 * z as u64)
    }
    /// Whether voxel (x, y, z) is set in `words`.
    pub fn get(&self, words: &[u32], x: u32, y: u32, z: u32) -> bool {
        let i = self.index(x, y, z);
        (words[(i / 32) as usize] >> (i % 32)) & 1 != 0
    }
    /// Snapping steps a world unit, as the shader multiplies by it.
    pub fn steps_per_unit(&self) -> f32 {
        SUBVOXELS as f32 / self.voxel
    }
    /// Grid coordinates (voxel units from the origin) from world coordinates.
    pub fn grid_from_world(&self) -> Mat4 {
        Mat4::from_scale(Vec3::splat(1.0 / self.voxel)) * Mat4::from_translation(-self.origin)
    }

    /// A world position snapped to the grid's integer steps, as the build shader snaps it.
    pub fn snap(&self, p: Vec3) -> [i32; 3] {
        let u = (p - self.origin) * self.steps_per_unit();
        let max = [self.dims[0], self.dims[1], self.dims[2]].map(|d| d as i32 * SUBVOXELS);
        [0, 1, 2].map(|i| ((u[i] + 0.5).floor() as i32).clamp(0, max[i]))
    }
}

/// Whether triangle `v` (snapped) sets voxel `b` (in voxels): Schwarz & Seidel 2010's
/// 6-separating test (§3.2), on the integers the shader uses; the CPU model's, in `i64` where the
/// shader splits into two `i32`.
///
/// The triangle must meet the voxel's inscribed octahedron, the points within half a voxel of its
/// centre in the 1-norm: its plane must cross the voxel's axis along the normal's largest
/// component `c` (from one face's centre to the opposite one's), and its projections onto the
/// three axis planes must meet the octahedron's, diamonds about the voxel's centre. A plane then
/// sets one voxel a column along `c`, where the conservative test (the triangle meets the
/// voxel's box) sets up to two, and three across a diagonal: the surface is half as thick on a
/// tilted plane, and an edge reaches as far past the triangle as a voxel's centre may lie. The
/// set is still 6-separating (no path of voxels that share faces crosses the surface without
/// meeting one that is set), and the DDA's path from voxel to voxel is such a path, so no
/// direction slips through a closed surface (tested below).
///
/// Voxels are half-open, `[lo, lo + 1)` along each axis, so that a surface on a voxel boundary
/// sets one layer of voxels, not two. The tests are the closed ones for the voxel moved by an
/// infinitesimal (ε, ε², ε³) towards the origin (a symbolic perturbation): their ties, where a
/// value is exactly zero, are decided by the sign of the first non-zero coefficient of the
/// perturbation.
#[cfg(any(test, feature = "testing"))]
pub fn triangle_sets_voxel(v: &[[i32; 3]; 3], b: [i32; 3]) -> bool {
    let s = SUBVOXELS;
    let h = s / 2;
    let lo = b.map(|c| c * s);
    let e = [sub(v[1], v[0]), sub(v[2], v[1]), sub(v[0], v[2])];
    let n = cross(e[0], e[1]);
    let c = dominant_axis(n);
    // The plane's value n·(x − v0) at the two ends of the voxel's axis along c, the lower one
    // first. Moving the voxel by −(ε, ε², ε³) moves every value by −(n.x ε + n.y ε² + n.z ε³),
    // whose sign is the opposite of the first non-zero component of n.
    let end = |up: bool| -> i64 {
        (0..3)
            .map(|i| {
                let x = if i != c {
                    lo[i] + h
                } else if (n[i] > 0) == up {
                    lo[i] + s
                } else {
                    lo[i]
                };
                n[i] as i64 * (x - v[0][i]) as i64
            })
            .sum()
    };
    let first = n.iter().copied().find(|&c| c != 0).unwrap_or(0);
    let (low, high) = (end(false), end(true));
    if !(low < 0 || (low == 0 && first > 0)) || !(high > 0 || (high == 0 && first < 0)) {
        return false;
    }
    // The three projections: onto xy (the sign of n.z orients the edges), yz (n.x) and zx (n.y).
    // The diamond's extent along an edge's normal ne is h·max(|ne_i|, |ne_j|). An edge function
    // moves by −(ne_i ε_i + ne_j ε_j), led by the lower axis's term.
    for (i, j, k) in [(0, 1, 2), (1, 2, 0), (2, 0, 1)] {
        let sign = if n[k] >= 0 { 1 } else { -1 };
        for (m, em) in e.iter().enumerate() {
            let ne = [-em[j] * sign, em[i] * sign];
            let value = ne[0] * (lo[i] + h - v[m][i]) + ne[1] * (lo[j] + h - v[m][j]) + h * ne[0].abs().max(ne[1].abs());
            let lead = if i < j {
                if ne[0] != 0 {
                    ne[0]
                } else {
                    ne[1]
                }
            } else if ne[1] != 0 {
                ne[1]
            } else {
                ne[0]
            };
            if value < 0 || (value == 0 && lead > 0) {
                return false;
            }
        }
    }
    true
}

/// The axis of the normal's largest component, ties to the later axis as the shader breaks them
/// (`triangle` in shaders/world_grid.wgsl): x only when it is strictly the largest, then y.
#[cfg(any(test, feature = "testing"))]
fn dominant_axis(n: [i32; 3]) -> usize {
    let a = n.map(|c| c.abs());
    if a[0] > a[1] && a[0] > a[2] {
        0
    } else if a[1] > a[2] {
        1
    } else {
        2
    }
}

#[cfg(any(test, feature = "testing"))]
fn sub(a: [i32; 3], b: [i32; 3]) -> [i32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[cfg(any(test, feature = "testing"))]
fn cross(a: [i32; 3], b: [i32; 3]) -> [i32; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The voxels a snapped triangle's box may touch, `[lo, hi]` inclusive, within the grid: the
/// (half-open) voxels that hold its bounding box's corners, and those between.
#[cfg(any(test, feature = "testing"))]
fn voxel_bounds(v: &[[i32; 3]; 3], dims: [u32; 3]) -> ([i32; 3], [i32; 3]) {
    let lo = [0, 1, 2].map(|i| v[0][i].min(v[1][i]).min(v[2][i]) / SUBVOXELS);
    let hi = [0, 1, 2].map(|i| (v[0][i].max(v[1][i]).max(v[2][i]) / SUBVOXELS).min(dims[i] as i32 - 1));
    (lo, hi)
}

/// CPU model of the build: every triangle of `mesh` under each transform of `instances`, snapped
/// as the shader snaps it, every voxel of its bounding box tested. The grid's words.
#[cfg(any(test, feature = "testing"))]
pub fn voxelize_cpu(mesh: &Mesh, instances: &[Mat4], layout: &WorldGridLayout) -> Vec<u32> {
    let mut words = vec![0u32; layout.words() as usize];
    for m in instances {
        for t in 0..mesh.triangle_count() {
            let tri = mesh.triangle(t).map(|p| layout.snap(world_position(m, p)));
            let e = [sub(tri[1], tri[0]), sub(tri[2], tri[1])];
            if cross(e[0], e[1]) == [0; 3] {
                continue; // degenerate: no area, blocks no line
            }
            let (lo, hi) = voxel_bounds(&tri, layout.dims);
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        if triangle_sets_voxel(&tri, [x, y, z]) {
                            let i = layout.index(x as u32, y as u32, z as u32);
                            words[(i / 32) as usize] |= 1 << (i % 32);
                        }
                    }
                }
            }
        }
    }
    words
}

/// The blocks' bits of a grid's voxel words (`words`, the voxels' part), then the regions': a
/// block or a region is set when any of its voxels is.
#[cfg(any(test, feature = "testing"))]
pub fn coarse_bits(layout: &WorldGridLayout, words: &[u32]) -> Vec<u32> {
    let (b, r) = (layout.block_dims(), layout.region_dims());
    let mut blocks = vec![0u32; layout.block_words() as usize];
    let mut regions = vec![0u32; layout.region_words() as usize];
    let region = BLOCK * BLOCK;
    for z in 0..layout.dims[2] {
        for y in 0..layout.dims[1] {
            for x in 0..layout.dims[0] {
                if layout.get(words, x, y, z) {
                    let i = (x / BLOCK + b[0] * (y / BLOCK + b[1] * (z / BLOCK))) as usize;
                    blocks[i / 32] |= 1 << (i % 32);
                    let i = (x / region + r[0] * (y / region + r[1] * (z / region))) as usize;
                    regions[i / 32] |= 1 << (i % 32);
                }
            }
        }
    }
    blocks.extend(regions);
    blocks
}

/// `m · (p, 1)` as the shader computes it (columns times components, summed in order).
#[cfg(any(test, feature = "testing"))]
fn world_position(m: &Mat4, p: Vec3) -> Vec3 {
    (m.x_axis * p.x + m.y_axis * p.y + m.z_axis * p.z + m.w_axis).truncate()
}

/// A built grid: its layout, buffer and what building it took.
pub struct WorldGrid {
    pub layout: WorldGridLayout,
    pub buffer: wgpu::Buffer,
    pub stats: WorldGridStats,
}

/// What a build did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WorldGridStats {
    pub dims: [u32; 3],
    pub voxel: f32,
    pub bytes: u64,
    /// Triangles voxelized, every instance counted.
    pub triangles: u64,
    /// Wall-clock time of the build, from recording to the end of the wait for it.
    pub build_ms: f64,
    /// Draws left out: their buffers are not readable as storage (see [`crate::geometry::Draw`]).
    pub skipped_draws: Vec<usize>,
}

/// The build's pipelines: the count pass and the build.
pub(crate) struct WorldGridPass {
    count_layout: wgpu::BindGroupLayout,
    build_layout: wgpu::BindGroupLayout,
    count: wgpu::ComputePipeline,
    build: wgpu::ComputePipeline,
}

/// The build's shader.
pub(crate) fn shader() -> ShaderSource {
    crate::shader_source!("vsao_world_grid_shader", ["world_grid.wgsl"])
}

/// One dispatch of the build: one instance of one draw.
struct Job {
    draw: usize,
    uniforms: WorldBuildUniforms,
}

impl WorldGridPass {
    pub fn new(ctx: &GpuContext) -> WorldGridPass {
        let inputs = [uniform_entry(0), storage_buffer_entry(1, true), storage_buffer_entry(2, true), storage_buffer_entry(3, true)];
        let layout = |label, more: &[wgpu::BindGroupLayoutEntry]| {
            let entries: Vec<_> = inputs.iter().chain(more).cloned().collect();
            ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries: &entries })
        };
        let count_layout = layout("vsao_world_count_layout", &[storage_buffer_entry(5, false)]);
        let build_layout = layout("vsao_world_build_layout", &[storage_buffer_entry(4, false), storage_buffer_entry(6, true)]);
        let module = ctx.create_shader_module(&shader());
        let pipeline = |label, layout: &wgpu::BindGroupLayout, entry| {
            let pipeline_layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(layout)],
                immediate_size: 0,
            });
            compute_pipeline(ctx, label, &pipeline_layout, &module, entry)
        };
        let count = pipeline("vsao_world_count_pipeline", &count_layout, "count_world_chunks");
        let build = pipeline("vsao_world_build_pipeline", &build_layout, "build_world_grid");
        WorldGridPass { count_layout, build_layout, count, build }
    }

    /// Builds the grid of `layout` over every draw of `geometry` whose buffers can be read as
    /// storage, and waits for it: a pass counts each triangle's chunks of [`BUILD_CHUNK`]
    /// columns, the host lists the chunks past each triangle's first, and the build voxelizes
    /// every chunk.
    pub fn build(&self, ctx: &GpuContext, geometry: &SceneGeometry, layout: WorldGridLayout) -> Result<WorldGrid> {
        let start = std::time::Instant::now();
        let limits = ctx.device.limits();
        let max_groups = limits.max_compute_workgroups_per_dimension;
        let mut stats = WorldGridStats { dims: layout.dims, voxel: layout.voxel, bytes: layout.bytes(), ..Default::default() };
        let mut jobs = Vec::new();
        for (k, d) in geometry.draws.iter().enumerate() {
            if !d.world_grid_readable(limits.max_storage_buffer_binding_size) {
                stats.skipped_draws.push(k);
                continue;
            }
            let triangles = (d.index_range.end - d.index_range.start) / 3;
            if triangles == 0 {
                continue;
            }
            for i in 0..d.instances.len() as u32 {
                let uniforms = WorldBuildUniforms {
                    origin: layout.origin.to_array(),
                    steps_per_unit: layout.steps_per_unit(),
                    dims: layout.dims,
                    triangles,
                    position_offset: (d.positions.offset / 4) as u32,
                    position_stride: (d.positions.stride / 4) as u32,
                    index_u16: (d.index_format == wgpu::IndexFormat::Uint16) as u32,
                    first_index: d.index_range.start,
                    base_vertex: d.base_vertex,
                    first_instance: geometry.first_instance[k] + i,
                    row: 0,
                    entries: 0,
                    block_dims: layout.block_dims(),
                    block_offset: layout.words() as u32,
                    region_dims: layout.region_dims(),
                    region_offset: layout.region_offset() as u32,
                };
                jobs.push(Job { draw: k, uniforms });
                stats.triangles += triangles as u64;
            }
        }
        // Rows of workgroups: `n` invocations as (x, y) workgroups and the invocations a row.
        let rows = |n: u32| {
            let groups = n.div_ceil(BUILD_WORKGROUP).max(1);
            (groups.min(max_groups), groups.div_ceil(max_groups), groups.min(max_groups) * BUILD_WORKGROUP)
        };
        let buffer = |label, size: u64, usage| {
            ctx.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size: size.max(8), usage, mapped_at_creation: false })
        };
        let uniform = |u: &WorldBuildUniforms| {
            ctx.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("vsao_world_build_uniforms"),
                contents: bytemuck::bytes_of(u),
                usage: wgpu::BufferUsages::UNIFORM,
            })
        };
        fn inputs<'a>(geometry: &'a SceneGeometry, job: &Job, u: &'a wgpu::Buffer) -> [(u32, wgpu::BindingResource<'a>); 4] {
            let d = &geometry.draws[job.draw];
            [
                (0, u.as_entire_binding()),
                (1, d.positions.buffer.as_entire_binding()),
                (2, d.indices.as_entire_binding()),
                (3, geometry.instances.as_entire_binding()),
            ]
        }
        let group = |layout: &wgpu::BindGroupLayout, entries: Vec<(u32, wgpu::BindingResource<'_>)>| {
            let entries: Vec<_> = entries.into_iter().map(|(binding, resource)| wgpu::BindGroupEntry { binding, resource }).collect();
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("vsao_world_grid_group"), layout, entries: &entries })
        };

        // The count pass: each triangle's chunks, read back.
        // Each job's counts start on a multiple of 64 words (256 bytes), the widest storage
        // offset alignment a device may ask for.
        let padded = |n: u32| (n as u64).div_ceil(64) * 64;
        let total: u64 = jobs.iter().map(|j| padded(j.uniforms.triangles)).sum();
        let storage = wgpu::BufferUsages::STORAGE;
        let chunks = ctx.scoped("counting the world grid's chunks", || {
            let chunks = buffer("vsao_world_chunks", 4 * total, storage | wgpu::BufferUsages::COPY_SRC);
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            let mut offset = 0u64;
            for job in &mut jobs {
                let (gx, gy, row) = rows(job.uniforms.triangles);
                job.uniforms.row = row;
                let u = uniform(&job.uniforms);
                let size = wgpu::BufferSize::new(4 * job.uniforms.triangles as u64);
                let slice = wgpu::BindingResource::Buffer(wgpu::BufferBinding { buffer: &chunks, offset: 4 * offset, size });
                let g = group(&self.count_layout, inputs(geometry, job, &u).into_iter().chain([(5, slice)]).collect());
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&self.count);
                pass.set_bind_group(0, &g, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
                drop(pass);
                offset += padded(job.uniforms.triangles);
            }
            ctx.queue.submit([enc.finish()]);
            chunks
        })?;
        let counts = ctx.read_buffer(&chunks)?;
        let counts: &[u32] = bytemuck::cast_slice(&counts);

        // The build: every triangle's first chunk, then the listed ones.
        let grid = ctx.scoped("allocating the world grid", || {
            buffer("vsao_world_grid", layout.bytes(), storage | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST)
        })?;
        ctx.scoped("building the world grid", || {
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            enc.clear_buffer(&grid, 0, None);
            let mut offset = 0usize;
            for job in &mut jobs {
                let n = job.uniforms.triangles as usize;
                let list: Vec<[u32; 2]> =
                    counts[offset..offset + n].iter().enumerate().flat_map(|(t, &c)| (1..c).map(move |j| [t as u32, j])).collect();
                offset += padded(job.uniforms.triangles) as usize;
                job.uniforms.entries = list.len() as u32;
                let (gx, gy, row) = rows(job.uniforms.triangles + job.uniforms.entries);
                job.uniforms.row = row;
                let u = uniform(&job.uniforms);
                let entries = ctx.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("vsao_world_build_entries"),
                    contents: if list.is_empty() { &[0; 8] } else { bytemuck::cast_slice(&list) },
                    usage: storage,
                });
                let more = [(4, grid.as_entire_binding()), (6, entries.as_entire_binding())];
                let g = group(&self.build_layout, inputs(geometry, job, &u).into_iter().chain(more).collect());
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&self.build);
                pass.set_bind_group(0, &g, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            ctx.queue.submit([enc.finish()]);
        })?;
        ctx.wait()?;
        stats.build_ms = start.elapsed().as_secs_f64() * 1e3;
        Ok(WorldGrid { layout, buffer: grid, stats })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_bounds() -> Bounds {
        Bounds { min: Vec3::ZERO, max: Vec3::ONE }
    }

    #[test]
    fn default_voxel_is_a_power_of_two_under_the_radius_share() {
        let l = WorldGridLayout::for_scene(&unit_bounds(), 4.0, None).unwrap();
        assert_eq!(l.voxel, 1.0 / 32.0);
        // The bounds and one voxel around them: voxels -1 to 33 (the bounds' far corner, 1, lies
        // in voxel 32, as the voxels are half-open), 35 of them.
        assert_eq!(l.dims, [35, 35, 35]);
        assert_eq!(l.origin, Vec3::splat(-1.0 / 32.0));
        let l = WorldGridLayout::for_scene(&unit_bounds(), 6.0, None).unwrap();
        assert_eq!(l.voxel, 1.0 / 32.0, "6/128 rounds down to 1/32");
    }

    #[test]
    fn default_voxel_doubles_until_the_grid_fits() {
        let huge = Bounds { min: Vec3::ZERO, max: Vec3::splat(100.0) };
        let l = WorldGridLayout::for_scene(&huge, 0.5, None).unwrap();
        assert!(l.bytes() <= MAX_WORLD_GRID_BYTES && l.dims.iter().all(|&d| d <= MAX_WORLD_GRID_SIDE));
        assert!(WorldGridLayout::with_voxel(&huge, l.voxel / 2.0).is_err(), "half the voxel no longer fits");
    }

    #[test]
    fn a_chosen_voxel_too_fine_or_too_many_is_refused() {
        let e = WorldGridLayout::for_scene(&unit_bounds(), 1.0, Some(1e-3)).unwrap_err().to_string();
        assert!(e.contains("1/256 of the radius"), "{e}");
        let e = WorldGridLayout::with_voxel(&Bounds { min: Vec3::ZERO, max: Vec3::splat(10.0) }, 0.005).unwrap_err().to_string();
        assert!(e.contains("a side") && e.contains("a larger voxel fits"), "{e}");
        assert!(WorldGridLayout::with_voxel(&unit_bounds(), f32::NAN).is_err());
    }

    /// The test against its definition: a voxel is set when the triangle meets its inscribed
    /// octahedron (the points within half a voxel of its centre in the 1-norm). Checked against
    /// a dense sampling of the triangle: a voxel with a sample strictly inside its octahedron is
    /// set; one whose box lies farther from every sample than the samples' spacing is not; and a
    /// plane sets one voxel a column along the axis its normal is nearest.
    #[test]
    fn thin_test_matches_the_definition() {
        let s = SUBVOXELS;
        // An axis-aligned triangle on the plane z = 16 (a voxel boundary) lies in the layer of
        // half-open voxels above it only. Its corner (4, 0) lies on the low face of voxel
        // (4, 0), a whole voxel from that voxel's centre in the 1-norm: it is not set, where the
        // conservative test (the triangle meets the box) would set it.
        let flat = [[0, 0, s], [4 * s, 0, s], [0, 4 * s, s]];
        assert!(triangle_sets_voxel(&flat, [0, 0, 1]) && !triangle_sets_voxel(&flat, [0, 0, 0]));
        assert!(!triangle_sets_voxel(&flat, [0, 0, 2]));
        assert!(triangle_sets_voxel(&flat, [3, 0, 1]) && !triangle_sets_voxel(&flat, [4, 0, 1]));
        // The hypotenuse x + y = 4 voxels passes through voxel (1, 2)'s centre (1.5, 2.5): set.
        // Voxel (2, 2) holds only its low corner, a voxel from its centre: not set.
        assert!(triangle_sets_voxel(&flat, [1, 2, 1]) && !triangle_sets_voxel(&flat, [2, 2, 1]));

        let tri = [[3, 5, 7], [150, 40, 90], [60, 170, 20]];
        let to_f = |p: [i32; 3]| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32);
        let [a, b, c] = tri.map(to_f);
        let normal = (b - a).cross(c - a).normalize();
        const N: u32 = 200;
        let samples: Vec<Vec3> = (0..=N)
            .flat_map(|i| (0..=(N - i)).map(move |j| (i, j)))
            .map(|(i, j)| a + (b - a) * (i as f32 / N as f32) + (c - a) * (j as f32 / N as f32))
            .collect();
        // Every point of the triangle lies within this of a sample, along each axis.
        let spacing = ((b - a).abs() + (c - a).abs()).max_element() / N as f32;
        let h = 0.5 * s as f32;
        let (mut set, mut columns) = (0, std::collections::HashMap::new());
        for z in 0..8 {
            for y in 0..12 {
                for x in 0..12 {
                    let centre = (Vec3::new(x as f32, y as f32, z as f32) + 0.5) * s as f32;
                    let one = samples.iter().map(|p| (*p - centre).abs().element_sum()).fold(f32::MAX, f32::min);
                    let inf = samples.iter().map(|p| (*p - centre).abs().max_element()).fold(f32::MAX, f32::min);
                    let hit = triangle_sets_voxel(&tri, [x, y, z]);
                    assert!(hit || one >= h, "({x}, {y}, {z}): a point {one} from the centre, not set");
                    assert!(!hit || inf <= h + spacing, "({x}, {y}, {z}): set, its box {inf} from the triangle");
                    let off_plane = normal.dot(centre - a).abs() > h * normal.abs().max_element() + 1e-3;
                    assert!(!(hit && off_plane), "({x}, {y}, {z}): set, off the plane");
                    set += hit as u32;
                    // The normal is nearest z here: count the set voxels of each (x, y) column.
                    *columns.entry((x, y)).or_insert(0) += hit as u32;
                }
            }
        }
        assert_eq!(dominant_axis(cross(sub(tri[1], tri[0]), sub(tri[2], tri[0]))), 2);
        assert!(columns.values().all(|&n| n <= 1), "a column holds two voxels of one plane");
        assert!(set > 50, "{set}");
    }

    /// The thin voxelization of a closed surface is 6-separating: no path of voxels that share
    /// faces (the DDA's path) leads from outside to inside without meeting a set voxel. A flood
    /// fill from the grid's border over unset voxels, through faces, must not reach any voxel
    /// whose centre lies inside the surface by more than a voxel, for a sphere, a torus and a
    /// turned box, each placed off the grid's lattice.
    #[test]
    fn thin_voxelization_of_closed_surfaces_has_no_gaps() {
        use crate::scene::shapes;
        let turn = Mat4::from_rotation_y(0.37) * Mat4::from_rotation_x(0.61);
        // Each case: its name, its mesh, and its signed distance (negative inside).
        type SignedDistance = Box<dyn Fn(Vec3) -> f32>;
        let cases: [(&str, Mesh, SignedDistance); 3] = [
            (
                "sphere",
                shapes::uv_sphere(Vec3::new(0.013, -0.021, 0.007), 0.8, 40, 20),
                Box::new(|p: Vec3| p.distance(Vec3::new(0.013, -0.021, 0.007)) - 0.8),
            ),
            (
                "torus",
                shapes::torus(Vec3::new(0.011, 0.017, -0.019), 0.6, 0.25, 48, 24),
                Box::new(|p: Vec3| {
                    let q = p - Vec3::new(0.011, 0.017, -0.019);
                    let ring = (Vec3::new(q.x, 0.0, q.z).length() - 0.6).hypot(q.y);
                    ring - 0.25
                }),
            ),
            (
                "turned box",
                shapes::transformed(shapes::cuboid(Vec3::splat(-0.5), Vec3::splat(0.5)), turn),
                Box::new(move |p: Vec3| {
                    // Inside, the largest of the faces' distances; outside, at most the distance.
                    let q = turn.inverse().transform_point3(p).abs() - Vec3::splat(0.5);
                    q.max_element()
                }),
            ),
        ];
        for (name, mesh, inside) in cases {
            let layout = WorldGridLayout::with_voxel(&mesh.bounds(), 1.0 / 40.0).unwrap();
            let words = voxelize_cpu(&mesh, &[Mat4::IDENTITY], &layout);
            let [nx, ny, nz] = layout.dims;
            let at = |x: u32, y: u32, z: u32| layout.index(x, y, z) as usize;
            let mut reached = vec![false; layout.voxels() as usize];
            let mut stack = Vec::new();
            for z in 0..nz {
                for y in 0..ny {
                    for x in 0..nx {
                        let border = x == 0 || y == 0 || z == 0 || x == nx - 1 || y == ny - 1 || z == nz - 1;
                        if border && !layout.get(&words, x, y, z) {
                            reached[at(x, y, z)] = true;
                            stack.push([x, y, z]);
                        }
                    }
                }
            }
            while let Some([x, y, z]) = stack.pop() {
                for (dx, dy, dz) in [(-1, 0, 0), (1, 0, 0), (0, -1, 0), (0, 1, 0), (0, 0, -1), (0, 0, 1)] {
                    let (u, v, w) = (x as i64 + dx, y as i64 + dy, z as i64 + dz);
                    if u < 0 || v < 0 || w < 0 || u >= nx as i64 || v >= ny as i64 || w >= nz as i64 {
                        continue;
                    }
                    let (u, v, w) = (u as u32, v as u32, w as u32);
                    if !reached[at(u, v, w)] && !layout.get(&words, u, v, w) {
                        reached[at(u, v, w)] = true;
                        stack.push([u, v, w]);
                    }
                }
            }
            let (mut deep, mut leaked) = (0, 0);
            for z in 0..nz {
                for y in 0..ny {
                    for x in 0..nx {
                        let centre = layout.origin + (Vec3::new(x as f32, y as f32, z as f32) + 0.5) * layout.voxel;
                        if inside(centre) < -layout.voxel {
                            deep += 1;
                            leaked += reached[at(x, y, z)] as u32;
                        }
                    }
                }
            }
            assert!(deep > 1000, "{name}: {deep} voxels inside");
            assert_eq!(leaked, 0, "{name}: {leaked} of {deep} inner voxels reached from outside");
        }
    }
}

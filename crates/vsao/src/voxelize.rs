//! Screen-space solid voxelization (§3), after Eisemann & Décoret 2008.
//!
//! # The voxel layout
//!
//! Each pixel has a column of `bins` depth bins, uniform in view depth over the bin range
//! `[near, far]`: bin `k` spans `[near + kΔ, near + (k+1)Δ)` with `Δ = (far − near) / bins`. Bin
//! `k` is bit `k % 32` of word `k / 32`. A bit is 1 exactly when the bin's centre, on the ray
//! through the pixel centre, is inside a closed surface — bins sample the solid at their
//! centres as a rasterizer samples triangles at pixel centres.
//!
//! On the GPU the grid is one storage buffer when it fits in [`SINGLE_BINDING_BYTES`] (WebGPU's
//! default binding limit, 128 MiB: 1024² at 1024 bins, 2048² at 256), so that every read and
//! write addresses one buffer. A larger grid is split over the fewest `slabs` (up to 8, and up to
//! the device's storage buffers a stage less 4: 4 on WebGPU's default limits) of
//! `words_per_slab = ⌈(bins/32) / slabs⌉` words a pixel that each fit that limit, as the paper
//! splits 512 bins over 4 × 128-bit targets: 4K at 1024 bins takes 8 slabs of 127 MiB.
//! Word `w` of pixel `(x, y)` is element `(y·W + x)·words_per_slab + w % words_per_slab` of slab
//! `w / words_per_slab`. The passes that bind the grid are built for its shape: their shaders
//! declare exactly its slabs and address them through functions generated for that count
//! (`slab_wgsl`), so a grid in one buffer is read with no choice of slab. When the grid and the
//! column pyramid fit one binding together, the pyramid lies in the grid's buffer after it
//! ([`GridShape`]).
//!
//! The raw dump (`vsao voxelize`, [`VoxelGrid::read_raw`]) interleaves the slabs back into one
//! array of little-endian `u32`: word index `(y·W + x)·(bins/32) + w`, bin 0 nearest the camera,
//! row 0 at the top of the image.
//!
//! # Parity and its limits
//!
//! A fragment at view depth `d` flips every bin whose centre is at or behind `d` (depths snapped
//! to 1/256 of a bin, so ties resolve the same way on any GPU and in the CPU model). A bin thus
//! holds the parity of the surfaces in front of its centre. This is right for closed,
//! non-overlapping surfaces only: where two closed solids overlap, the overlap is inside both,
//! an even count, and reads as empty; a hole in an open mesh lets a ray through and inverts the
//! column behind it (§9).
//!
//! With `DEPTH_CLIP_CONTROL`, geometry in front of the near plane is rasterized instead of
//! clipped, so a solid that crosses the near plane keeps its parity; without it such a solid's
//! column is inverted.
//!
//! # Robust occupancy for real geometry
//!
//! Real files are rarely watertight. [`SceneGeometry::upload`] splits the mesh into connected
//! components (triangles joined through welded vertices, [`crate::scene::Mesh::components`]) and
//! treats each by its kind ([`ComponentKind`]):
//!
//! - **Closed** (every edge shared by two triangles of opposite winding): parity, as above.
//!   Closed components whose bounding boxes are pairwise disjoint share a *parity layer*; those
//!   whose boxes overlap go in different layers ([`MAX_UNION_LAYERS`] at most, by a greedy
//!   colouring). Each layer is voxelized on its own and the layers are united by OR, so solids
//!   that interpenetrate give their union, not their XOR. A scene of closed, apart meshes is one
//!   layer, voxelized exactly as before: the same grid bit for bit.
//! - **Nearly closed** (at most [`NEARLY_CLOSED_FRACTION`] of the edges on a boundary: a scan with
//!   an open base, a model with seams): parity, in layers of their own, with the *tail* clipped. A
//!   column whose flips are odd in number has come in through a hole, and its inversion would run
//!   to the far plane; it is cleared from the last flip on. What remains wrong is confined to the
//!   columns through holes, between the component's surfaces.
//! - **Sheets** (the rest: planes, lidless boxes, open slabs, which bound no volume): a *shell*
//!   behind every fragment, seen from the camera: the bins whose centres lie in `[d, d + T)` are
//!   set by OR, so nothing can invert. `T` is 2 bins, one point step with
//!   [`crate::settings::Traversal::Steps`], or the surface's depth change to the next pixel
//!   (`fwidth`), whichever is most; the last keeps a wall seen at a grazing angle watertight from
//!   column to column. `--thickness` overrides it. A sheet's true thickness is not in the file;
//!   thin is what the reference sees. Measured (256², 25% of the diagonal, 128-spp reference):
//!   thin shells gave MAE 0.013 on `open-box` against 0.021 with `T` = the sheet's smallest
//!   bounding dimension, and 0.035 without the `fwidth` term. Shells behind
//!   the nearly closed meshes as well made the helmet, the bunny and the teapot darker and worse
//!   (helmet 0.039 against 0.035), so those get none.
//!
//! An engine's draws ([`SceneGeometry::from_draws`]) are not classified (their triangles stay on
//! the GPU): the draws that are not marked as sheets are one parity layer, so each must be closed
//! and apart from the others, and the sheets get shells as above.
//!
//! The order in a frame: the grid is cleared; the first closed layer is voxelized into it
//! directly with the chosen [`Voxelizer`]; every other layer is voxelized by parity into a
//! scratch grid, resolved (and clipped) and ORed in; then the sheets' shells are ORed in.
//!
//! **Memory per pixel**, at `bins` bins: the grid's `bins / 8` bytes (64 at 512 bins); the
//! scratch grid another `bins / 8`, allocated only when the scene has more than one layer or a
//! nearly closed component, in as many slabs as the grid. The union pass binds both, so a grid
//! in `s` slabs needs 2·`s` storage buffers in that stage (8 with WebGPU's defaults hold grids of
//! up to 4 slabs, what those defaults allow anyway); where the device has fewer, all layers are
//! voxelized as one parity layer into the grid (overlaps cancel, tails are not clipped), and the
//! stats say `united: false`. Sheets cost no memory. The geometry keeps a
//! second index buffer in layer order.

use glam::{Vec2, Vec3};

use crate::camera::View;
use crate::error::Result;
use crate::frame::BinRange;
use crate::geometry::{position_layout, SceneGeometry, INSTANCE_LAYOUT};
use crate::gpu::{compute_pipeline, compute_pipeline_with_constants, texture_2d, GpuContext};
use crate::scene::{Bounds, Component, ComponentCounts, Mesh};
pub use crate::scene::{ComponentKind, NEARLY_CLOSED_FRACTION};
use crate::settings::{validate_bins, Voxelizer};
use crate::timing::{per_pixel_pass, GpuTimer};

/// The most slabs a shader binds (1024 bins).
pub const MAX_SLABS: u32 = 8;
/// The largest grid kept in one buffer: WebGPU's default `max_storage_buffer_binding_size`. In
/// one buffer every read and write addresses one binding, with no per-word choice of slab that
/// could differ between neighbouring pixels at different depths. (On lavapipe the occlusion stage
/// measured the same either way, within the machine's noise.)
pub const SINGLE_BINDING_BYTES: u64 = 128 << 20;
/// Depth snapping, in steps per bin; the shaders get it as `DEPTH_SUBSTEPS` (`shared_wgsl`).
pub const DEPTH_SUBSTEPS: f32 = 256.0;

/// How the bits of a grid are spread over the slabs; see the module docs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VoxelLayout {
    pub width: u32,
    pub height: u32,
    pub bins: u32,
    pub words: u32,
    pub slabs: u32,
    pub words_per_slab: u32,
}

/// Side of the pixel tiles of the word-major layout; the shaders get it as `TILE` (`shared_wgsl`).
pub const TILE: u32 = 4;

/// Index of word `w` of column `(x, y)` in a tiled, word-major grid of `size` columns: the CPU
/// twin of `tiled_index` in common.wgsl (see the module docs).
pub fn tiled_index(size: (u32, u32), x: u32, y: u32, w: u32) -> usize {
    let tiles = (size.0.div_ceil(TILE), size.1.div_ceil(TILE));
    let tile = (y / TILE) * tiles.0 + x / TILE;
    ((w as usize * tiles.0 as usize * tiles.1 as usize + tile as usize) * (TILE * TILE) as usize) + ((y % TILE) * TILE + x % TILE) as usize
}

/// Words of one word-plane of a tiled grid of `size` columns (its size padded to whole tiles).
pub fn tiled_plane_words(size: (u32, u32)) -> u64 {
    size.0.div_ceil(TILE) as u64 * size.1.div_ceil(TILE) as u64 * (TILE * TILE) as u64
}

impl VoxelLayout {
    /// The layout of a grid: one buffer up to [`SINGLE_BINDING_BYTES`], else the fewest slabs of
    /// at most that size.
    pub fn new(width: u32, height: u32, bins: u32) -> VoxelLayout {
        VoxelLayout::with_single_binding(width, height, bins, SINGLE_BINDING_BYTES, MAX_SLABS)
    }
    /// As [`VoxelLayout::new`], with slabs of at most `single_binding_bytes`: the fewest slabs
    /// (up to `max_slabs`, at most [`MAX_SLABS`]) that fit, else as many as there may be (the size
    /// check then refuses).
    pub fn with_single_binding(width: u32, height: u32, bins: u32, single_binding_bytes: u64, max_slabs: u32) -> VoxelLayout {
        let words = (bins / 32).max(1);
        let plane_bytes = tiled_plane_words((width, height)) * 4;
        let max_slabs = max_slabs.clamp(1, MAX_SLABS).min(words);
        let slabs = (1..=max_slabs).find(|&s| words.div_ceil(s) as u64 * plane_bytes <= single_binding_bytes).unwrap_or(max_slabs);
        VoxelLayout { width, height, bins, words: bins / 32, slabs, words_per_slab: words.div_ceil(slabs) }
    }
    /// Bytes of one slab buffer.
    pub fn slab_bytes(&self) -> u64 {
        tiled_plane_words((self.width, self.height)) * self.words_per_slab as u64 * 4
    }
    /// Bytes of the whole grid on the GPU.
    pub fn total_bytes(&self) -> u64 {
        self.slab_bytes() * self.slabs as u64
    }
    /// The slab and index within it of word `w` of pixel `(x, y)`.
    pub fn index(&self, x: u32, y: u32, w: u32) -> (usize, usize) {
        ((w / self.words_per_slab) as usize, tiled_index((self.width, self.height), x, y, w % self.words_per_slab))
    }
}

/// Most parity layers of closed meshes a frame voxelizes apart and unites (see the module docs),
/// and as many again of nearly closed ones. Components that would need more go in the last
/// layer of their kind, where overlaps cancel as in plain parity; [`VoxelPlan::capped`] says so.
pub const MAX_UNION_LAYERS: usize = 8;

/// One parity layer: components whose bounding boxes are pairwise disjoint, voxelized together.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    /// Its range in [`VoxelDraws::indices`].
    pub range: std::ops::Range<u32>,
    /// Nearly closed components: the column's tail behind its last surface is cleared when the
    /// parity there is odd (a view ray that came in through a hole).
    pub clip: bool,
    /// The box around its components: the pixels and depths its resolve pass covers.
    pub bounds: Bounds,
}

/// Where a layer can have fragments in a view: a pixel rectangle and a view-depth interval, from
/// its bounding box, with a pixel of margin; the whole image when the box reaches behind the
/// camera.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LayerExtent {
    pub origin: [u32; 2],
    pub size: [u32; 2],
    pub depth_lo: f32,
    pub depth_hi: f32,
    pub _pad: [u32; 2],
}

impl LayerExtent {
    pub fn of(bounds: &Bounds, view: &View) -> LayerExtent {
        let (w, h) = (view.width, view.height);
        let all = LayerExtent { origin: [0, 0], size: [w, h], depth_lo: 0.0, depth_hi: f32::MAX, _pad: [0; 2] };
        if bounds.is_empty() {
            return all;
        }
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        let (mut d_lo, mut d_hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for c in bounds.corners() {
            let p = view.view_from_world.transform_point3(c);
            let depth = -p.z;
            d_lo = d_lo.min(depth);
            d_hi = d_hi.max(depth);
            if depth <= 1e-6 * view.camera.far {
                return LayerExtent { depth_lo: d_lo.min(0.0), ..all };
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
        // Depths with a little room for the float error of the fragments' interpolation.
        let pad = 1e-4 * d_hi.abs().max(1.0);
        LayerExtent { origin: [x0, y0], size: [x1 - x0, y1 - y0], depth_lo: d_lo - pad, depth_hi: d_hi + pad, _pad: [0; 2] }
    }
}

/// Side of `resolve_union`'s workgroups: the shaders' `WORKGROUP`.
const UNION_WORKGROUP: u32 = crate::gpu::WORKGROUP;

/// Stride of the per-layer extents in their uniform buffer: WebGPU's default
/// `min_uniform_buffer_offset_alignment`.
pub const LAYER_STRIDE: u64 = 256;

/// How the voxelization treats a mesh, worked out once per mesh: the parity layers (closed
/// components, then nearly closed ones) and the sheets, as ranges of an index order of its own
/// ([`VoxelDraws::indices`]). See the module docs.
#[derive(Clone, Debug, PartialEq)]
pub struct VoxelPlan {
    pub layers: Vec<Layer>,
    /// The sheets' range in the index order: they get shells.
    pub shell: std::ops::Range<u32>,
    pub counts: ComponentCounts,
    /// More layers were needed than [`MAX_UNION_LAYERS`].
    pub capped: bool,
}

impl VoxelPlan {
    /// Whether voxelizing this needs the union scratch grid: more than one layer, or a clipped one.
    pub fn needs_scratch(&self) -> bool {
        self.layers.len() > 1 || self.layers.iter().any(|l| l.clip)
    }
}

/// A [`VoxelPlan`] and the mesh's indices reordered for it: the closed layers, the clipped
/// layers, the sheets.
#[derive(Clone, Debug, PartialEq)]
pub struct VoxelDraws {
    pub indices: Vec<u32>,
    pub plan: VoxelPlan,
}

impl VoxelDraws {
    /// The plan for `mesh` (see [`crate::scene::Mesh::components`]).
    pub fn plan(mesh: &Mesh) -> VoxelDraws {
        let components = mesh.components();
        let of_kind = |k: ComponentKind| components.iter().filter(|c| c.kind() == k).collect::<Vec<&Component>>();
        let mut indices = Vec::with_capacity(mesh.indices.len());
        let push = |indices: &mut Vec<u32>, c: &Component| {
            for &t in &c.triangles {
                indices.extend_from_slice(&mesh.indices[3 * t as usize..3 * t as usize + 3]);
            }
        };
        let mut layers = Vec::new();
        let mut capped = false;
        for (kind, clip) in [(ComponentKind::Closed, false), (ComponentKind::NearlyClosed, true)] {
            let group = of_kind(kind);
            let (layer_of, over) = union_layers(&group.iter().map(|c| c.bounds).collect::<Vec<_>>());
            capped |= over;
            for l in 0..layer_of.iter().map(|&l| l + 1).max().unwrap_or(0) {
                let start = indices.len() as u32;
                let mut bounds = Bounds::EMPTY;
                for (c, _) in group.iter().zip(&layer_of).filter(|(_, &k)| k == l) {
                    push(&mut indices, c);
                    bounds.grow(c.bounds.min);
                    bounds.grow(c.bounds.max);
                }
                layers.push(Layer { range: start..indices.len() as u32, clip, bounds });
            }
        }
        let shell_start = indices.len() as u32;
        for c in of_kind(ComponentKind::Sheet) {
            push(&mut indices, c);
        }
        let plan = VoxelPlan { shell: shell_start..indices.len() as u32, layers, counts: ComponentCounts::of(&components), capped };
        VoxelDraws { indices, plan }
    }

    /// Every triangle in one parity layer, in the given order: plain parity voxelization, for
    /// geometry whose closedness is the caller's to guarantee.
    pub fn parity_only(indices: &[u32]) -> VoxelDraws {
        VoxelDraws { indices: indices.to_vec(), plan: VoxelPlan::parity_only(indices.len() as u32, Bounds::EMPTY) }
    }
}

impl VoxelPlan {
    /// All `index_count` indices in one parity layer (see [`VoxelDraws::parity_only`]).
    pub fn parity_only(index_count: u32, bounds: Bounds) -> VoxelPlan {
        VoxelPlan {
            layers: vec![Layer { range: 0..index_count, clip: false, bounds }],
            shell: index_count..index_count,
            counts: ComponentCounts::default(),
            capped: false,
        }
    }
}

/// Greedy colouring of boxes so that no two boxes of one colour overlap (touching counts as
/// overlapping), by a sweep along x: each box takes the lowest colour not used by an earlier box
/// it overlaps. Returns each box's colour and whether any needed more than
/// [`MAX_UNION_LAYERS`] (those take the last).
fn union_layers(boxes: &[Bounds]) -> (Vec<usize>, bool) {
    let mut order: Vec<usize> = (0..boxes.len()).collect();
    order.sort_by(|&a, &b| boxes[a].min.x.total_cmp(&boxes[b].min.x));
    let mut colour = vec![0usize; boxes.len()];
    let mut active: Vec<usize> = Vec::new();
    let mut capped = false;
    for &i in &order {
        let b = boxes[i];
        active.retain(|&j| boxes[j].max.x >= b.min.x);
        let mut used = [false; MAX_UNION_LAYERS];
        for &j in &active {
            let o = boxes[j];
            if o.min.cmple(b.max).all() && b.min.cmple(o.max).all() {
                used[colour[j]] = true;
            }
        }
        colour[i] = match used.iter().position(|u| !u) {
            Some(c) => c,
            None => {
                capped = true;
                MAX_UNION_LAYERS - 1
            }
        };
        active.push(i);
    }
    (colour, capped)
}

/// The first bin whose centre is at or behind `depth_vs`, in `[0, bins]`; the CPU twin of
/// `first_bin_behind` in common.wgsl.
pub fn first_bin_behind(range: BinRange, bins: u32, depth_vs: f32) -> u32 {
    let bin_size = (range.far - range.near) / bins as f32;
    let t = (depth_vs - range.near) / bin_size - 0.5;
    let snapped = (t.clamp(-1.0, bins as f32) * DEPTH_SUBSTEPS).round() / DEPTH_SUBSTEPS;
    snapped.ceil().max(0.0) as u32
}

/// The voxel grid on the GPU: one storage buffer per slab.
pub struct VoxelGrid {
    pub layout: VoxelLayout,
    pub range: BinRange,
    pub slabs: Vec<wgpu::Buffer>,
}

impl VoxelGrid {
    /// A grid, with `extra_bytes` more after the grid in its first slab (the column pyramid's
    /// place when it shares the grid's buffer, [`crate::pyramid`]).
    pub fn new(ctx: &GpuContext, layout: VoxelLayout, range: BinRange, extra_bytes: u64) -> VoxelGrid {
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
        VoxelGrid { layout, range, slabs }
    }

    /// Bind group of the slabs for `layout` (one of [`slab_layout`]'s, for this grid's slab
    /// count), and the column pyramid at binding [`PYRAMID_BINDING`] when the layout has it (the
    /// occlusion pass's).
    pub(crate) fn bind_group(
        &self,
        ctx: &GpuContext,
        layout: &wgpu::BindGroupLayout,
        pyramid: Option<&wgpu::Buffer>,
        label: &str,
    ) -> wgpu::BindGroup {
        let mut entries: Vec<_> = self
            .slabs
            .iter()
            .enumerate()
            .map(|(s, b)| wgpu::BindGroupEntry { binding: s as u32, resource: b.as_entire_binding() })
            .collect();
        if let Some(p) = pyramid {
            entries.push(wgpu::BindGroupEntry { binding: PYRAMID_BINDING, resource: p.as_entire_binding() });
        }
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout, entries: &entries })
    }

    /// Writes a grid in the raw-dump layout into the slabs (for tests of the passes that read it).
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
    }

    /// Reads the grid back in the raw-dump layout (see the module docs).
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

/// Binding of the column pyramid in the occlusion pass's voxel group, after the most slabs.
pub const PYRAMID_BINDING: u32 = MAX_SLABS;

/// Bind group layout of `slabs` slabs, read-write or read-only, for `visibility`, and with
/// `pyramid` the column pyramid's own buffer at [`PYRAMID_BINDING`] (see [`crate::pyramid`]).
pub(crate) fn slab_layout(
    ctx: &GpuContext,
    slabs: u32,
    read_only: bool,
    pyramid: bool,
    visibility: wgpu::ShaderStages,
    label: &str,
) -> wgpu::BindGroupLayout {
    let bindings = (0..slabs).chain(pyramid.then_some(PYRAMID_BINDING));
    let entries: Vec<_> = bindings
        .map(|s| wgpu::BindGroupLayoutEntry {
            binding: s,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect();
    ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries: &entries })
}

/// How a shader module reaches the voxel grid (see [`slab_wgsl`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SlabAccess {
    /// The voxelization's rasterization: atomic slabs, with `voxel_xor` and `voxel_or`.
    Atomic,
    /// Read-write slabs read plainly (the column pyramid, through the voxelization's bind group),
    /// with `voxel_word`.
    ReadWrite,
    /// Read-write slabs read and written plainly (the voxelization's resolve passes, which nothing
    /// runs beside), with `voxel_load` and `voxel_store`.
    Resolve,
    /// Read-only slabs (the occlusion pass), with `voxel_word`.
    Read,
}

/// The WGSL of a module's voxel slabs (group 1, bindings `0..slabs`) and the functions that
/// address word `word` of pixel `px` in them, for a grid of `slabs` slabs. Modules are built for
/// the grid's slab count, so that a grid in one buffer — the usual case — is read and written with
/// no choice of slab at all. (Through an eight-way `switch` on the slab, as one module for every
/// count needs, lavapipe executes every case for every read: measured 10.9 s against 6.3 s for
/// `vsao-full`'s occlusion, bunny + floor at 1024², 512 bins.)
pub(crate) fn slab_wgsl(shape: GridShape, access: SlabAccess) -> String {
    use std::fmt::Write;
    let slabs = shape.slabs;
    let (qualifier, element) = match access {
        SlabAccess::Atomic => ("read_write", "atomic<u32>"),
        SlabAccess::ReadWrite | SlabAccess::Resolve => ("read_write", "u32"),
        SlabAccess::Read => ("read", "u32"),
    };
    let mut out = format!("// Generated by voxelize.rs (slab_wgsl) for a grid of {slabs} slab(s).\nconst SLABS: u32 = {slabs}u;\n");
    // Word `word` of a pixel lies in slab word / words_per_slab at word % words_per_slab; in one
    // slab, at `word`, with no division.
    if slabs == 1 {
        out.push_str("fn voxel_slab(frame: Frame, word: u32) -> u32 {\n    return 0u;\n}\n");
        out.push_str("fn voxel_index(frame: Frame, px: vec2u, word: u32) -> u32 {\n    return tiled_index(frame.size_px, px, word);\n}\n");
    } else {
        out.push_str("fn voxel_slab(frame: Frame, word: u32) -> u32 {\n    return word / frame.words_per_slab;\n}\n");
        out.push_str(
            "fn voxel_index(frame: Frame, px: vec2u, word: u32) -> u32 {\n    return tiled_index(frame.size_px, px, word % frame.words_per_slab);\n}\n",
        );
    }
    for s in 0..slabs {
        writeln!(out, "@group(1) @binding({s}) var<storage, {qualifier}> slab{s}: array<{element}>;").unwrap();
    }
    // The union scratch (group 2, for the resolve passes), laid out as the grid, in as many slabs.
    if access == SlabAccess::Resolve {
        for s in 0..slabs {
            writeln!(out, "@group(2) @binding({s}) var<storage, read_write> scratch{s}: array<u32>;").unwrap();
        }
    }
    // One function over the slabs named `array`0, `array`1, …: a body per slab, chosen by the
    // word's slab when there are several.
    let mut function = |array: &str, signature: &str, body: &str, fallback: &str| {
        writeln!(out, "fn {signature} {{").unwrap();
        if slabs == 1 {
            writeln!(out, "    let i = tiled_index(frame.size_px, px, word);").unwrap();
            writeln!(out, "    {};", body.replace("SLAB", &format!("{array}0"))).unwrap();
        } else {
            writeln!(out, "    let i = voxel_index(frame, px, word);").unwrap();
            writeln!(out, "    switch voxel_slab(frame, word) {{").unwrap();
            for s in 0..slabs {
                writeln!(out, "        case {s}u: {{ {}; }}", body.replace("SLAB", &format!("{array}{s}"))).unwrap();
            }
            writeln!(out, "        default: {{ {fallback} }}").unwrap();
            writeln!(out, "    }}").unwrap();
        }
        writeln!(out, "}}").unwrap();
    };
    match access {
        SlabAccess::Atomic => {
            function("slab", "voxel_xor(px: vec2u, word: u32, mask: u32)", "atomicXor(&SLAB[i], mask)", "");
            function("slab", "voxel_or(px: vec2u, word: u32, mask: u32)", "atomicOr(&SLAB[i], mask)", "");
        }
        SlabAccess::Resolve => {
            function("slab", "voxel_load(px: vec2u, word: u32) -> u32", "return SLAB[i]", "return 0u;");
            function("slab", "voxel_store(px: vec2u, word: u32, value: u32)", "SLAB[i] = value", "");
            // The scratch, addressed as the grid.
            function("scratch", "scratch_load(px: vec2u, word: u32) -> u32", "return SLAB[i]", "return 0u;");
            function("scratch", "scratch_store(px: vec2u, word: u32, value: u32)", "SLAB[i] = value", "");
        }
        SlabAccess::ReadWrite | SlabAccess::Read => {
            function("slab", "voxel_word(px: vec2u, word: u32) -> u32", "return SLAB[i]", "return 0u;")
        }
    }
    // The column pyramid: word i of its buffer, which is the grid's first slab when it shares it.
    let pyramid = if shape.pyramid_in_grid { "slab0" } else { "pyramid" };
    writeln!(out, "const PYRAMID_IN_GRID: bool = {};", shape.pyramid_in_grid).unwrap();
    match access {
        SlabAccess::Atomic | SlabAccess::Resolve => {}
        SlabAccess::ReadWrite => {
            if !shape.pyramid_in_grid {
                out.push_str("@group(2) @binding(1) var<storage, read_write> pyramid: array<u32>;\n");
            }
            writeln!(out, "fn pyramid_word(i: u32) -> u32 {{\n    return {pyramid}[i];\n}}").unwrap();
            writeln!(out, "fn pyramid_store(i: u32, value: u32) {{\n    {pyramid}[i] = value;\n}}").unwrap();
        }
        SlabAccess::Read => {
            if !shape.pyramid_in_grid {
                writeln!(out, "@group(1) @binding({PYRAMID_BINDING}) var<storage, read> pyramid: array<u32>;").unwrap();
            }
            writeln!(out, "fn pyramid_word(i: u32) -> u32 {{\n    return {pyramid}[i];\n}}").unwrap();
        }
    }
    out
}

/// What the passes that bind the grid are built for: its slab count, and whether the column
/// pyramid lies in the grid's own buffer, after the grid (one binding for both, so that a
/// traversal reads every level of the pyramid, the grid included, through one binding: on lavapipe
/// a read that may go to either of two bindings costs both).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GridShape {
    pub slabs: u32,
    pub pyramid_in_grid: bool,
}

impl GridShape {
    /// `slabs` slabs, with the pyramid in its own buffer.
    pub fn slabs(slabs: u32) -> GridShape {
        GridShape { slabs, pyramid_in_grid: false }
    }
}

/// The voxelization pass: clear, rasterize, and (parity variant) resolve.
pub struct VoxelizePass {
    pub slab_layout: wgpu::BindGroupLayout,
    /// The union scratch grid's slabs, as many as the grid's (see [`UnionScratch`]).
    pub scratch_layout: wgpu::BindGroupLayout,
    /// A layer's extent, a uniform at a dynamic offset.
    pub extent_layout: wgpu::BindGroupLayout,
    resolve: wgpu::ComputePipeline,
    resolve_union: wgpu::ComputePipeline,
    resolve_union_clip: wgpu::ComputePipeline,
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    /// The mask, parity and shell raster pipelines, one set per position stride seen so far.
    rasters: std::collections::HashMap<u64, Rasters>,
    /// Whether geometry in front of the near plane is rasterized (see the module docs).
    pub unclipped_near: bool,
}

/// The raster pipelines for one position stride.
struct Rasters {
    mask: wgpu::RenderPipeline,
    parity: wgpu::RenderPipeline,
    shell: wgpu::RenderPipeline,
}

/// The grid that parity layers are voxelized into before they are united with the main grid,
/// laid out as the grid, in as many slabs (see the module docs).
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
    pub fn new(ctx: &GpuContext, pass: &VoxelizePass, layout: VoxelLayout, range: BinRange) -> UnionScratch {
        let grid = VoxelGrid::new(ctx, layout, range, 0);
        let as_slabs = grid.bind_group(ctx, &pass.slab_layout, None, "vsao_voxelize_scratch_slab_group");
        let as_scratch = grid.bind_group(ctx, &pass.scratch_layout, None, "vsao_voxelize_scratch_group");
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
    /// frame recorded: the union's dispatch covers only its layer's pixels and depths.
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

/// A colour target the rasterizer needs but nothing writes: WebGPU has no attachment-less passes.
const DUMMY_TARGET: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;

impl VoxelizePass {
    /// The pass for grids of `slabs` slabs.
    pub fn new(ctx: &GpuContext, frame_layout: &wgpu::BindGroupLayout, slabs: u32) -> VoxelizePass {
        let device = &ctx.device;
        let stages = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let slab_layout = slab_layout(ctx, slabs, false, false, stages, "vsao_voxelize_slab_layout");
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("vsao_voxelize_shader"),
            source: wgpu::ShaderSource::Wgsl(crate::shader_source!(
                "voxelize.wgsl",
                slab_wgsl(GridShape::slabs(slabs), SlabAccess::Atomic)
            )),
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_voxelize_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&slab_layout)],
            immediate_size: 0,
        });
        let resolve_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("vsao_voxelize_resolve_shader"),
            source: wgpu::ShaderSource::Wgsl(crate::shader_source!(
                "voxelize_resolve.wgsl",
                slab_wgsl(GridShape::slabs(slabs), SlabAccess::Resolve)
            )),
        });
        let scratch_layout = self::slab_layout(ctx, slabs, false, false, wgpu::ShaderStages::COMPUTE, "vsao_voxelize_scratch_layout");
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
        let mut pass = VoxelizePass {
            resolve: compute_pipeline(ctx, "vsao_voxelize_resolve_parity_pipeline", &layout, &resolve_module, "resolve_parity"),
            resolve_union: compute_pipeline(ctx, "vsao_voxelize_resolve_union_pipeline", &union_layout, &resolve_module, "resolve_union"),
            resolve_union_clip: compute_pipeline_with_constants(
                ctx,
                "vsao_voxelize_resolve_union_clip_pipeline",
                &union_layout,
                &resolve_module,
                "resolve_union",
                &[("CLIP_TAIL", 1.0)],
            ),
            module,
            layout,
            rasters: Default::default(),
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
        self.rasters.entry(stride).or_insert_with(|| {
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
                        targets: &[Some(wgpu::ColorTargetState {
                            format: DUMMY_TARGET,
                            blend: None,
                            write_mask: wgpu::ColorWrites::empty(),
                        })],
                    }),
                    multiview_mask: None,
                    cache: None,
                })
            };
            Rasters { mask: raster("fs_mask"), parity: raster("fs_parity"), shell: raster("fs_shell") }
        });
    }

    /// Records the voxelization of `geometry` into `grid`: parity layer 0 with `variant`, each
    /// further layer into `scratch` and united with the grid, then the open components' shells.
    /// Without a scratch (a grid in slabs) every layer goes into the grid by parity, so
    /// overlapping closed meshes cancel there as in the paper. `slabs` is `grid`'s bind group for
    /// [`VoxelizePass::slab_layout`]; `target` is any texture view of the grid's size in
    /// `R8Unorm` (see [`VoxelizePass::dummy_target`]); the scratch's extents are this frame's
    /// ([`UnionScratch::write_extents`]).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &wgpu::BindGroup,
        slabs: &wgpu::BindGroup,
        grid: &VoxelGrid,
        scratch: Option<&UnionScratch>,
        geometry: &SceneGeometry,
        target: &wgpu::TextureView,
        variant: Voxelizer,
        timer: &mut GpuTimer,
    ) {
        let size = (grid.layout.width, grid.layout.height);
        let v = &geometry.voxel;
        let plan = &v.plan;
        // Zero the grid before the fragments flip it: a transfer command, which the driver does at
        // memory speed, instead of a compute pass of atomic stores.
        for slab in &grid.slabs {
            encoder.clear_buffer(slab, 0, Some(grid.layout.slab_bytes()));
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
            let timestamp_writes = timer.render(encoder, "voxelize");
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("vsao_voxelize_raster_pass"),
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
            });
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
                per_pixel_pass(encoder, "vsao_voxelize_resolve_pass", "voxelize", &self.resolve, &[frame, slabs], size, timer);
            }
        }
        if let (Some(scratch), false) = (scratch, through_scratch.is_empty()) {
            // Each resolve covers only its layer's pixels and depths, and zeroes the scratch words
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
                let timestamp_writes = timer.compute(encoder, "voxelize");
                let mut pass =
                    encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("vsao_voxelize_union_pass"), timestamp_writes });
                pass.set_pipeline(if layer.clip { &self.resolve_union_clip } else { &self.resolve_union });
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

    /// The never-written colour target the raster pass needs, for a grid of `width × height`.
    pub fn dummy_target(ctx: &GpuContext, width: u32, height: u32) -> wgpu::Texture {
        texture_2d(ctx, "vsao_voxelize_dummy_target", width, height, DUMMY_TARGET, wgpu::TextureUsages::RENDER_ATTACHMENT)
    }
}

/// The shape of one voxel in view space (§5): the frustum piece between the pixel's four corner
/// rays and the bin's front and back depths.
#[derive(Clone, Copy, Debug)]
pub struct VoxelGeometry {
    /// Corners: `[front: (x0,y0), (x1,y0), (x1,y1), (x0,y1); back: same]`, view space.
    pub corners: [Vec3; 8],
    /// Face centres, outward unit normals and areas, in the order front, back, left, right,
    /// top, bottom (front faces the camera).
    pub face_centers: [Vec3; 6],
    pub face_normals: [Vec3; 6],
    pub face_areas: [f32; 6],
    /// Front and back view depth: the bin's depth extent.
    pub depth_extent: (f32, f32),
}

/// Faces of a voxel as corner indices, wound so that the cross product of the diagonals points
/// outward: front, back, left (−x), right (+x), top (+y in view, image up), bottom.
const VOXEL_FACES: [[usize; 4]; 6] = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 4, 7, 3], [1, 2, 6, 5], [0, 1, 5, 4], [3, 7, 6, 2]];

/// The world-space (equally, view-space: the view is rigid) geometry of voxel `(x, y, bin)`, from
/// the inverse projection of the pixel's corners at the bin's front and back depths (§5).
pub fn voxel_geometry(view: &View, range: BinRange, bins: u32, x: u32, y: u32, bin: u32) -> VoxelGeometry {
    let dz = (range.far - range.near) / bins as f32;
    let (d0, d1) = (range.near + bin as f32 * dz, range.near + (bin + 1) as f32 * dz);
    let (x0, y0, x1, y1) = (x as f32, y as f32, (x + 1) as f32, (y + 1) as f32);
    let quad = [Vec2::new(x0, y0), Vec2::new(x1, y0), Vec2::new(x1, y1), Vec2::new(x0, y1)];
    let mut corners = [Vec3::ZERO; 8];
    for (i, q) in quad.iter().enumerate() {
        corners[i] = view.ray_vs(*q) * d0;
        corners[i + 4] = view.ray_vs(*q) * d1;
    }
    let mut g = VoxelGeometry {
        corners,
        face_centers: [Vec3::ZERO; 6],
        face_normals: [Vec3::ZERO; 6],
        face_areas: [0.0; 6],
        depth_extent: (d0, d1),
    };
    for (f, idx) in VOXEL_FACES.iter().enumerate() {
        let [a, b, c, d] = idx.map(|i| corners[i]);
        // A planar quad's area is half the cross product of its diagonals.
        let n2 = (c - a).cross(d - b);
        g.face_areas[f] = 0.5 * n2.length();
        g.face_normals[f] = n2.normalize();
        g.face_centers[f] = 0.25 * (a + b + c + d);
    }
    g
}

/// Relative error allowed between the GPU's and the CPU's interpolated view depth: a few ulps of
/// the perspective-correct 1/w interpolation in f32.
pub const DEPTH_TOLERANCE: f32 = 4e-5;
/// Distance from a triangle edge, in pixels, within which GPU and CPU may disagree on coverage:
/// twice the 1/256-pixel vertex snapping.
pub const COVERAGE_TOLERANCE_PX: f64 = 2.0 / 256.0;

/// The CPU model's grid, and which columns floating-point differences may legitimately change.
pub struct CpuVoxels {
    /// The grid in the raw-dump layout: every bit the GPU must set.
    pub words: Vec<u32>,
    /// Every bit the GPU may set: `words` and, for shells, the bins up to the farthest end the
    /// GPU's `fwidth` allows. Equal to `words` where there are no shells.
    pub upper: Vec<u32>,
    /// Per pixel: some fragment lay within [`COVERAGE_TOLERANCE_PX`] of a triangle edge, or its
    /// bin decision would change within [`DEPTH_TOLERANCE`] of its depth. Everywhere else the GPU
    /// must match bit for bit.
    pub ambiguous: Vec<bool>,
}

/// CPU model of the voxelization, for tests: rasterizes `mesh` as the GPU does (pixel centres,
/// vertices snapped to 1/256 pixel, the top-left fill rule, perspective-correct depth) and flips
/// parity by the same bin rule, every triangle in one parity layer: plain parity, what
/// [`SceneGeometry::upload_plain`] voxelizes. `unclipped_near` must match the GPU pass's.
pub fn voxelize_cpu(mesh: &Mesh, view: &View, range: BinRange, bins: u32, unclipped_near: bool) -> CpuVoxels {
    voxelize_cpu_plan(mesh, &VoxelDraws::parity_only(&mesh.indices), view, range, bins, unclipped_near, &CpuShell::default())
}

/// The shell rule's inputs that are not in the mesh (see `fs_shell` in voxelize.wgsl).
#[derive(Clone, Copy, Debug, Default)]
pub struct CpuShell {
    /// The frame's `shell_min` (one point step, or 0).
    pub min: f32,
    /// `--thickness`, if given.
    pub thickness: Option<f32>,
}

/// CPU model of the robust voxelization of `draws` (from [`VoxelDraws::plan`]): each parity layer
/// on its own, its tail clipped where the layer says so, united by OR, then the sheets' shells. A
/// shell's far end depends on the GPU's `fwidth`, which the model bounds; columns where the bound
/// leaves the end bin open are ambiguous.
pub fn voxelize_cpu_plan(
    mesh: &Mesh,
    draws: &VoxelDraws,
    view: &View,
    range: BinRange,
    bins: u32,
    unclipped_near: bool,
    shell: &CpuShell,
) -> CpuVoxels {
    validate_bins(bins).expect("valid bins");
    let (w, h) = (view.width, view.height);
    let words = (bins / 32) as usize;
    let mut grid = vec![0u32; (w * h) as usize * words];
    let mut ambiguous = vec![false; (w * h) as usize];
    let triangles = |r: &std::ops::Range<u32>| -> Vec<[Vec3; 3]> {
        draws.indices[r.start as usize..r.end as usize]
            .chunks_exact(3)
            .map(|t| [0, 1, 2].map(|k| view.view_from_world.transform_point3(mesh.positions[t[k] as usize])))
            .collect()
    };
    // Every covered fragment of `tris`, with the ambiguity rule shared by parity and shells.
    // `fwidth` only for shells, whose far end depends on it.
    let fragments = |tris: &[[Vec3; 3]], fwidth: bool, ambiguous: &mut Vec<bool>, f: &mut dyn FnMut(usize, f32, (f32, f32))| {
        for tri_vs in tris {
            for poly in clip_in_front(tri_vs) {
                rasterize(view, &poly, fwidth, |x, y, depth, edge_distance_px, fwidth| {
                    let p = (y * w + x) as usize;
                    if depth.is_nan() {
                        // Just outside the triangle: the GPU may still cover it.
                        ambiguous[p] = true;
                        return;
                    }
                    let tol = DEPTH_TOLERANCE * depth;
                    let near_edge = edge_distance_px < COVERAGE_TOLERANCE_PX;
                    let bin_tie = first_bin_behind(range, bins, depth - tol) != first_bin_behind(range, bins, depth + tol);
                    let near_tie = !unclipped_near && (depth - view.camera.near).abs() < tol;
                    ambiguous[p] |= near_edge || bin_tie || near_tie;
                    if !unclipped_near && depth < view.camera.near {
                        return;
                    }
                    f(p, depth, fwidth);
                });
            }
        }
    };
    for layer in &draws.plan.layers {
        let mut flips = vec![0u32; (w * h) as usize * words];
        fragments(&triangles(&layer.range), false, &mut ambiguous, &mut |p, depth, _| {
            let first = first_bin_behind(range, bins, depth);
            if first < bins {
                flips[p * words + (first / 32) as usize] ^= 1 << (first % 32);
            }
        });
        for (p, column) in flips.chunks_exact(words).enumerate() {
            let total: u32 = column.iter().map(|f| f.count_ones()).sum();
            let last = column.iter().enumerate().rev().find(|(_, &f)| f != 0).map(|(k, f)| k as u32 * 32 + 31 - f.leading_zeros());
            let tail = match last {
                Some(last) if layer.clip && total % 2 == 1 => last,
                _ => bins,
            };
            // Parity to occupancy: a running XOR along depth, cut at the tail.
            let mut parity = false;
            for (k, word) in column.iter().enumerate() {
                let mut out = 0u32;
                for b in 0..32 {
                    parity ^= (word >> b) & 1 == 1;
                    out |= ((parity && (k as u32 * 32 + b) < tail) as u32) << b;
                }
                grid[p * words + k] |= out;
            }
        }
    }
    let bin_size = (range.far - range.near) / bins as f32;
    let rule = shell.thickness.unwrap_or((2.0 * bin_size).max(shell.min));
    let mut upper = grid.clone();
    let mut shell_ambiguous = vec![false; ambiguous.len()];
    fragments(&triangles(&draws.plan.shell), true, &mut ambiguous, &mut |p, depth, (fw_lo, fw_hi)| {
        let first = first_bin_behind(range, bins, depth);
        let end_for = |t: f32| first_bin_behind(range, bins, depth + rule.max(t)).max(first + 1).min(bins);
        // The float error of d + T: bins within it of the end are the GPU's to round either way.
        let tol = DEPTH_TOLERANCE * (depth + rule.max(fw_hi));
        let (end, end_hi) = (end_for(fw_lo - tol), end_for(fw_hi + tol));
        if first_bin_behind(range, bins, depth + rule - tol) != first_bin_behind(range, bins, depth + rule + tol) {
            shell_ambiguous[p] = true;
        }
        for b in first..end {
            grid[p * words + (b / 32) as usize] |= 1 << (b % 32);
        }
        for b in first..end_hi {
            upper[p * words + (b / 32) as usize] |= 1 << (b % 32);
        }
    });
    for (a, s) in ambiguous.iter_mut().zip(shell_ambiguous) {
        *a |= s;
    }
    CpuVoxels { words: grid, upper, ambiguous }
}

/// The smallest and largest `fwidth` the GPU may compute for the depth `at(dx, dy)` at a pixel
/// offset `(dx, dy)` from the pixel (see [`rasterize`]).
fn fwidth_bounds(at: impl Fn(f64, f64) -> f64) -> (f32, f32) {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for oy in [-1.0, 0.0, 1.0] {
        for ox in [-1.0, 0.0, 1.0] {
            let ddx = [(at(ox + 1.0, oy) - at(ox, oy)).abs(), (at(ox, oy) - at(ox - 1.0, oy)).abs()];
            let ddy = [(at(ox, oy + 1.0) - at(ox, oy)).abs(), (at(ox, oy) - at(ox, oy - 1.0)).abs()];
            for a in ddx {
                for b in ddy {
                    lo = lo.min(a + b);
                    hi = hi.max(a + b);
                }
            }
        }
    }
    (lo as f32, hi as f32)
}

/// Clips a view-space triangle to the half-space in front of the camera (depth ≥ ε), as the
/// GPU's clipper does with w > 0; returns it as a fan of triangles.
fn clip_in_front(tri: &[Vec3; 3]) -> Vec<[Vec3; 3]> {
    const MIN_DEPTH: f32 = 1e-5;
    let inside = |p: &Vec3| -p.z >= MIN_DEPTH;
    if tri.iter().all(inside) {
        return vec![*tri];
    }
    let mut poly = Vec::new();
    for i in 0..3 {
        let (a, b) = (tri[i], tri[(i + 1) % 3]);
        if inside(&a) {
            poly.push(a);
        }
        if inside(&a) != inside(&b) {
            let t = ((-a.z - MIN_DEPTH) / (b.z - a.z)).clamp(0.0, 1.0);
            poly.push(a + (b - a) * t);
        }
    }
    (1..poly.len().saturating_sub(1)).map(|j| [poly[0], poly[j], poly[j + 1]]).collect()
}

/// Calls `f(x, y, depth_vs, distance to the nearest edge in pixels, fwidth)` for every pixel whose
/// centre the view-space triangle covers. With `want_fwidth`, `fwidth` bounds the GPU's
/// `fwidth(depth)`: the smallest and largest sum of forward or backward differences in x and y,
/// on the triangle's plane, over the pixel's 3 × 3 neighbourhood (the GPU differences within a
/// 2 × 2 quad, perhaps a neighbour's row or column); else it is (0, 0). Pixels just outside the
/// triangle (within [`COVERAGE_TOLERANCE_PX`]) are reported with a NaN depth, since the GPU may
/// cover them.
fn rasterize(view: &View, tri_vs: &[Vec3; 3], want_fwidth: bool, mut f: impl FnMut(u32, u32, f32, f64, (f32, f32))) {
    let (w, h) = (view.width as f64, view.height as f64);
    // Screen position from the same clip matrix the GPU uses, snapped to 1/256 pixel.
    let snap = |v: f64| (v * 256.0).round() / 256.0;
    let mut s = [[0f64; 2]; 3];
    // Attributes are interpolated from the unsnapped positions, as the GPU's plane equations are.
    let mut exact = [[0f64; 2]; 3];
    let mut inv_w = [0f64; 3];
    for i in 0..3 {
        let clip = view.clip_from_view * tri_vs[i].extend(1.0);
        let ndc = (clip.x / clip.w, clip.y / clip.w);
        exact[i] = [(ndc.0 as f64 + 1.0) * 0.5 * w, (1.0 - ndc.1 as f64) * 0.5 * h];
        s[i] = exact[i].map(snap);
        inv_w[i] = 1.0 / clip.w as f64;
    }
    let edge = |a: [f64; 2], b: [f64; 2], p: [f64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
    let area = edge(s[0], s[1], s[2]);
    if area == 0.0 {
        return;
    }
    // Orient positively so one fill rule serves both windings.
    let order = if area < 0.0 { [0, 2, 1] } else { [0usize, 1, 2] };
    let v = order.map(|i| s[i]);
    let ve = order.map(|i| exact[i]);
    let area_exact = edge(ve[0], ve[1], ve[2]);
    let iw = order.map(|i| inv_w[i]);
    // Top-left rule, framebuffer y down: a sample exactly on an edge belongs to the triangle only
    // if the edge is a top edge (horizontal, interior below) or a left edge (interior to its right).
    let owns_ties = |a: [f64; 2], b: [f64; 2]| (a[1] == b[1] && b[0] > a[0]) || b[1] < a[1];
    let edges = [(v[1], v[2]), (v[2], v[0]), (v[0], v[1])];
    let ties = edges.map(|(a, b)| owns_ties(a, b));
    let lens = edges.map(|(a, b)| ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt());
    let min_x = v.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min).floor().max(0.0) as u32;
    let max_x = v.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max).ceil().min(w) as u32;
    let min_y = v.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min).floor().max(0.0) as u32;
    let max_y = v.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max).ceil().min(h) as u32;
    for y in min_y..max_y {
        for x in min_x..max_x {
            let p = [x as f64 + 0.5, y as f64 + 0.5];
            let e = edges.map(|(a, b)| edge(a, b, p));
            let inside = (0..3).all(|i| e[i] > 0.0 || (e[i] == 0.0 && ties[i]));
            let distance = (0..3).map(|i| e[i].abs() / lens[i]).fold(f64::INFINITY, f64::min);
            // The edge function of edge i is the barycentric weight of the vertex opposite it,
            // times the area.
            let depth_at = |p: [f64; 2]| {
                let l = [edge(ve[1], ve[2], p), edge(ve[2], ve[0], p), edge(ve[0], ve[1], p)].map(|ei| ei / area_exact);
                1.0 / (l[0] * iw[0] + l[1] * iw[1] + l[2] * iw[2])
            };
            let depth = depth_at(p);
            let fwidth = if want_fwidth { fwidth_bounds(|dx, dy| depth_at([p[0] + dx, p[1] + dy])) } else { (0.0, 0.0) };
            if inside {
                f(x, y, depth as f32, distance, fwidth);
            } else if (0..3).all(|i| e[i] / lens[i] > -COVERAGE_TOLERANCE_PX) {
                f(x, y, f32::NAN, distance, fwidth);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;

    #[test]
    fn layout_is_one_buffer_when_it_fits_else_128_bin_slabs() {
        let l = VoxelLayout::new(10, 10, 512);
        assert_eq!((l.words, l.slabs, l.words_per_slab), (16, 1, 16));
        // Nothing fits in 0 bytes: as many slabs as there can be.
        let split = |bins| VoxelLayout::with_single_binding(10, 10, bins, 0, MAX_SLABS);
        assert_eq!([512, 160, 32].map(|b| (split(b).words, split(b).slabs, split(b).words_per_slab)), [(16, 8, 2), (5, 5, 1), (1, 1, 1)]);
        // The fewest slabs that fit: 3072² at 512 bins (36 MiB a word) in 6 slabs of 3 words.
        let wide = VoxelLayout::new(3072, 3072, 512);
        assert_eq!((wide.slabs, wide.words_per_slab), (6, 3));
        // 1024² at 1024 bins is exactly 128 MiB: one buffer; 4K is split, 16 bytes a pixel a slab.
        assert_eq!(VoxelLayout::new(1024, 1024, 1024).slabs, 1);
        let uhd = VoxelLayout::new(3840, 2160, 1024);
        assert_eq!((uhd.slabs, uhd.slab_bytes()), (8, 3840 * 2160 * 16));
    }

    #[test]
    fn tiled_index_is_a_bijection_onto_the_padded_planes() {
        let (w, h, words) = (10u32, 7u32, 3u32);
        let mut seen = vec![false; (tiled_plane_words((w, h)) * words as u64) as usize];
        for y in 0..h {
            for x in 0..w {
                for k in 0..words {
                    let i = tiled_index((w, h), x, y, k);
                    assert!(!seen[i], "{x},{y},{k} collides");
                    seen[i] = true;
                }
            }
        }
        // A 4 × 4 tile of one word is 16 consecutive words: one 64-byte line.
        let tile: Vec<usize> = (0..16).map(|i| tiled_index((w, h), 4 + i % 4, i / 4, 1)).collect();
        assert_eq!(tile.iter().max().unwrap() - tile.iter().min().unwrap(), 15);
    }

    #[test]
    fn first_bin_rule_at_centres_and_edges() {
        let r = BinRange { near: 1.0, far: 129.0 };
        // Bin k spans [1 + k, 2 + k), centre 1.5 + k.
        assert_eq!(first_bin_behind(r, 128, 5.5), 4, "exactly on bin 4's centre flips bin 4");
        assert_eq!(first_bin_behind(r, 128, 5.5 + 1e-4), 4, "within 1/512 bin of the centre is snapped onto it");
        assert_eq!(first_bin_behind(r, 128, 5.5 + 0.01), 5);
        assert_eq!(first_bin_behind(r, 128, 5.0), 4, "on the edge between bins 3 and 4");
        assert_eq!(first_bin_behind(r, 128, 0.2), 0, "in front of near flips everything");
        assert_eq!(first_bin_behind(r, 128, 500.0), 128, "behind far flips nothing");
    }

    #[test]
    fn voxel_geometry_matches_the_pixel_footprint() {
        let cam = Camera { eye: Vec3::ZERO, target: -Vec3::Z, up: Vec3::Y, fov_y_deg: 90.0, near: 1.0, far: 11.0 };
        let view = View::new(cam, 100, 100);
        let g = voxel_geometry(&view, BinRange { near: 1.0, far: 11.0 }, 10, 50, 50, 3);
        // fov 90°: the image plane at depth d is 2d wide, so a pixel is 0.02·d on a side.
        assert_eq!(g.depth_extent, (4.0, 5.0));
        assert!((g.face_areas[0] - (0.08f32).powi(2)).abs() < 1e-6);
        assert!((g.face_areas[1] - (0.10f32).powi(2)).abs() < 1e-6);
        assert!((g.face_normals[0] - Vec3::Z).length() < 1e-3, "front faces the camera: {}", g.face_normals[0]);
        assert!((g.face_normals[1] + Vec3::Z).length() < 1e-3);
        // Side faces: trapezoids of parallel sides 0.08 and 0.10, about 1 deep.
        for f in 2..6 {
            assert!((g.face_areas[f] - 0.09).abs() < 1e-3, "face {f}: {}", g.face_areas[f]);
        }
        assert!(g.face_normals[2].x < -0.99 && g.face_normals[3].x > 0.99);
        assert!(g.face_normals[4].y > 0.99 && g.face_normals[5].y < -0.99, "top is image-up");
    }
}

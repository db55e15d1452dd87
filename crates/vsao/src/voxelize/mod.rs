//! Screen-space solid voxelization (§3), after Eisemann & Décoret 2008.
//!
//! # The voxel layout
//!
//! Each pixel has a column of `bins` depth bins, uniform in view depth over the bin range
//! `[near, far]`: bin `k` spans `[near + kΔ, near + (k+1)Δ)` with `Δ = (far − near) / bins`. Bin
//! `k` is bit `k % 32` of word `k / 32` of its column. A bit is 1 exactly when the bin's centre,
//! on the ray through the pixel centre, is inside a closed surface — bins sample the solid at
//! their centres as a rasterizer samples triangles at pixel centres.
//!
//! On the GPU the grid is one storage buffer when it fits in [`SINGLE_BINDING_BYTES`] (WebGPU's
//! default binding limit, 128 MiB: 1024² at 1024 bins, 2048² at 256), so that every read and
//! write addresses one buffer. A larger grid is split over the fewest `slabs` (up to
//! [`MAX_SLABS`], and up to the device's storage buffers a stage less 6: 2 on WebGPU's default
//! limits) of `words_per_slab = ⌈(bins/32) / slabs⌉` words a column that each fit that limit, as
//! the paper splits 512 bins over 4 × 128-bit targets: 4K at 1024 bins takes 8 slabs of
//! 127 MiB. Word `w` of a column lies in slab `w / words_per_slab`, in its word plane
//! `p = w % words_per_slab` ([`VoxelLayout::index`]).
//!
//! Within a slab the order is word-major and tiled ([`tiled_index`], the twin of `tiled_index` in
//! shaders/common.wgsl). The slab is `words_per_slab` *word planes* one after the other, and a
//! plane holds one word of every column: the image cut into [`TILE`] × [`TILE`] (4 × 4) pixel
//! tiles, padded to whole tiles, the tiles in row-major order, each tile's 16 words consecutive
//! and its pixels in row-major order within it. In a grid of `W × H` pixels, word plane `p` of
//! pixel `(x, y)` is element
//!
//! ```text
//! (p·T + (y / 4)·⌈W/4⌉ + x / 4)·16 + (y % 4)·4 + x % 4,    T = ⌈W/4⌉·⌈H/4⌉ tiles a plane,
//! ```
//!
//! of its slab, so that neighbouring pixels' words at one depth lie together: one word of a tile is
//! one 64-byte line. A slab takes [`tiled_plane_words`] × `words_per_slab` words ([`VoxelLayout::slab_bytes`]).
//! The union scratch is laid out as the grid, in as many slabs, and each level of the column
//! pyramid as a one-slab grid of its size ([`crate::pyramid`]). The passes that bind the grid are built for
//! its shape: their shaders declare exactly its slabs and address them through functions
//! generated for that count (`slab_wgsl`), so a grid in one buffer is read with no choice of slab.
//! When the grid and the column pyramid fit one binding together, the pyramid lies in the grid's
//! first buffer after it ([`GridShape`]).
//!
//! The raw dump (`vsao voxelize`, [`VoxelGrid::read_raw`]) and the CPU model ([`CpuVoxels`]) use
//! another, pixel-interleaved order, one array of little-endian `u32` with no slabs or tiles: word
//! `w` of pixel `(x, y)` at `(y·W + x)·(bins/32) + w`, bin 0 nearest the camera, row 0 at the top
//! of the image. [`VoxelGrid::read_raw`] and [`VoxelGrid::write_raw`] convert between the two.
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
//!   Closed components that cannot share volume share a *parity layer*: their bounding boxes are
//!   disjoint, or one's surface stays clear of the other's box and the other lies outside it (a
//!   sphere resting on a floor that is one solid with the walls whose box holds it). Those that
//!   may overlap, touching included, go in different layers ([`MAX_UNION_LAYERS`] at most, by a
//!   greedy colouring). Each layer is voxelized on its own and the layers are united by OR, so solids
//!   that interpenetrate give their union, not their XOR. A scene of closed, apart meshes is one
//!   layer: the paper's parity voxelization, bit for bit.
//! - **Nearly closed** (at most [`NEARLY_CLOSED_FRACTION`] of the edges on a boundary: a scan with
//!   an open base, a model with seams): parity, in layers of their own, with the *tail* clipped. A
//!   column whose flips are odd in number has come in through a hole, and its inversion would run
//!   to the far plane; it is cleared from the last flip on. What remains wrong is confined to the
//!   columns through holes, between the component's surfaces. A component with a *branching*
//!   edge, used by three triangles or any odd number above, is not nearly closed however few its
//!   holes: a sheet joined to it there (a partition meeting a wall in a T, a building welded into
//!   one mesh) flips every column through it once, and parity would fill what lies behind it.
//! - **Sheets** (the rest: planes, lidless boxes, open slabs, which bound no volume): a *shell*
//!   behind every fragment, seen from the camera: the bins whose centres lie in `[d, d + T)` are
//!   set by OR, so nothing can invert. `T` is 2 bins, one point step with
//!   [`crate::settings::Traversal::Steps`], or the surface's depth change to the next pixel
//!   (`fwidth`), whichever is most; the last keeps a wall seen at a grazing angle watertight from
//!   column to column. `--thickness` overrides it. A sheet's true thickness is not in the file;
//!   thin is what the reference sees; nearly closed meshes get no shell, which measured better
//!   (docs/estimator.md, "Open and overlapping geometry").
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
//! stats say `united: false`. Sheets cost no memory. The geometry keeps a second index buffer
//! in layer order.
//!
//! # Word masks
//!
//! Most of a column's words are zero (a floor is a word or two of solid, the background none), and
//! on a device where each memory access is paid for lane by lane, reading them all to find that
//! out was most of the resolve's and the pyramid's cost. Beside the grid lie *word masks*, one
//! `u32` a column with bit `w` for word `w` (bins ≤ 1024, so at most 32 words), in one buffer
//! ([`VoxelGrid::masks`], at [`WORD_MASKS_BINDING`] of the voxelization's slab group), laid out by
//! [`crate::pyramid::PyramidLayout`]'s `mask_offsets`:
//!
//! - the grid's *flip masks*, one a pixel: which words hold a parity layer's flips. Each parity
//!   fragment ORs its word in beside its flip (two atomics a fragment); the resolve reads only
//!   those words (before the first flip a word stays zero, between flips it is the carry, after
//!   the last the carry runs to the far plane) and zeroes the mask for the next layer;
//! - the grid's *occupied-word masks*, one a pixel: which words may be nonzero. The parity
//!   resolve writes them, the union and the shells OR into them, the mask voxelizer ORs in every
//!   word from a fragment's first on; a word whose bit is clear is zero;
//! - the same for each level of the column pyramid, written by its reduction, which reads and
//!   writes only the words its children's masks name after the pyramid is cleared.
//!
//! The grid and the pyramid are what they would be without the masks, bit for bit
//! (docs/performance.md, "Word masks"). The masks take 4 bytes a pixel twice and a third of that
//! for the pyramid's levels: 9.3 MiB at 1024².
//!
//! # Where things are
//!
//! - `layout.rs`: where each bit lies — [`VoxelLayout`], [`tiled_index`], [`TILE`], the slab
//!   limits ([`MAX_SLABS`], [`SINGLE_BINDING_BYTES`]), the bin rule [`first_bin_behind`] and
//!   [`GridShape`].
//! - `pass.rs`: the pass on the GPU — [`VoxelGrid`], [`VoxelizePass`] and its recording of a
//!   frame, [`VoxelizeTargets`], [`UnionScratch`] and each layer's [`LayerExtent`].
//! - `wgsl.rs`: the grid as the shaders see it — the slabs' bind group layouts and the generated
//!   WGSL that declares and addresses them (`slab_wgsl`, `slab_layout`), [`PYRAMID_BINDING`],
//!   [`WORD_MASKS_BINDING`].
//! - `cpu_model.rs`: the CPU model the tests check the GPU against — [`voxelize_cpu`],
//!   [`voxelize_cpu_plan`], [`CpuVoxels`] and the tolerances [`DEPTH_TOLERANCE`] and
//!   [`COVERAGE_TOLERANCE_PX`].
//! - The plan, made once per mesh when it is uploaded, lives beside this module in
//!   `voxel_plan.rs`, below the scene geometry that keeps it: [`VoxelPlan`], [`VoxelDraws`],
//!   [`Layer`], [`MAX_UNION_LAYERS`], re-exported here. The shaders are shaders/voxelize.wgsl
//!   (the raster passes) and shaders/voxelize_resolve.wgsl (the resolve and union passes).
//!
//! [`SceneGeometry::upload`]: crate::geometry::SceneGeometry::upload
//! [`SceneGeometry::from_draws`]: crate::geometry::SceneGeometry::from_draws
//! [`Voxelizer`]: crate::settings::Voxelizer

#[cfg(any(test, feature = "testing"))]
mod cpu_model;
mod layout;
mod pass;
mod wgsl;

pub use crate::voxel_plan::{VoxelDraws, MAX_UNION_LAYERS};
#[cfg(any(test, feature = "testing"))]
pub use cpu_model::{voxelize_cpu, voxelize_cpu_plan, CpuShell, CpuVoxels};
pub use layout::{tiled_index, tiled_plane_words, GridShape, VoxelLayout, MAX_SLABS, SINGLE_BINDING_BYTES};
pub(crate) use pass::SlabBuffers;
#[cfg(feature = "testing")]
pub(crate) use pass::{raster_shader, resolve_shader};
pub(crate) use pass::{UnionScratch, VoxelGrid, VoxelizePass, VoxelizeTargets};
pub(crate) use wgsl::{slab_layout, slab_wgsl, SlabAccess, SlabExtras};

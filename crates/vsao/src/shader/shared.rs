//! What the host and the shaders share, each defined once, here: the constants every shader module
//! declares under the same names ([`super::shared_wgsl`]) and the `#[repr(C)]` structs the host
//! writes into uniform buffers, whose WGSL declarations are generated from [`shared_structs`].
//!
//! This module imports no other module of the crate: every pass imports its shared constants and
//! structs from here, and the prelude reads them here, so the prelude that every pass's shader
//! starts with makes no import circle through the passes. The passes re-export what their callers
//! know them by (`multires::MARKED`, `frame::FrameUniforms`).

use bytemuck::{Pod, Zeroable};
use glam::Vec2;

// ---- Dispatch sizes and formats ----

/// Compute workgroup edge, pixels, of the passes that run a thread per pixel or texel.
pub const WORKGROUP: u32 = 8;
/// Threads per workgroup of the passes over lists: the multiresolution's lists of marked texels
/// and the occlusion pass's test queries.
pub const LIST_WORKGROUP: u32 = 64;
/// Bytes of one indirect dispatch's arguments, `[x, y, z]`, as the passes that prepare a dispatch
/// write them (`prepare_dispatch` and `prepare_denoise` of multires.wgsl).
pub const DISPATCH_BYTES: u64 = 12;
/// The AO passes' output: visibility in [0, 1], 1 on background. The shaders write it through
/// `VisibilityStorage`, a storage texture of this format that the prelude declares.
pub const VISIBILITY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

// ---- Limits of the settings the shaders size arrays and workgroups by ----

/// Most directions a pixel ([`crate::settings::Settings::samples`]).
pub const MAX_SAMPLES: u32 = 1024;
/// Most multiresolution levels: level 7 is 1/128 of the image a side.
pub const MAX_LEVELS: u32 = 8;

// ---- Voxel grid (crate::voxelize) ----

/// Side of the pixel tiles of the grid's word-major layout ([`crate::voxelize::tiled_index`]).
pub const TILE: u32 = 4;
/// Depth snapping, in steps per bin ([`crate::voxelize::first_bin_behind`]).
pub const DEPTH_SUBSTEPS: f32 = 256.0;

// ---- Depth fit (crate::depth_fit) ----

/// Pixels one thread of the depth fit's reduction covers along each axis.
pub const DEPTH_FIT_BLOCK: u32 = 4;

// ---- Occlusion (crate::occlusion) ----

/// Values of the occlusion pipelines' `ESTIMATOR` constant for each estimator
/// ([`crate::occlusion::Variant`]).
pub const ESTIMATOR_AREA: u32 = 0;
pub const ESTIMATOR_VISIBILITY: u32 = 1;
/// Values of the occlusion pipelines' `TRAVERSAL` constant for each traversal.
pub const TRAVERSAL_EXACT: u32 = 0;
pub const TRAVERSAL_STEPS: u32 = 1;
/// Most cells one traversal visits (occlusion/traversal.wgsl). A segment crosses at most a few
/// hundred pixels at level 0 and coarse cells skip empty space, so this bound is not met in
/// practice; the test entry reports each traversal's cells, and tests/traversal.rs checks that
/// none reached it.
pub const MAX_TRAVERSAL_CELLS: u32 = 512;
/// Only voxel centres farther than this in front of the shaded triangle's plane (in bins, along
/// the column's ray) occlude: one bin, the grid's own resolution in depth. The grid holds a
/// surface only to within a bin, so nearer than that its own solid, a coincident or touching part
/// and a neighbouring facet cannot be told apart (docs/estimator.md, "The margin": measured on the
/// flight helmet, whose base and straps came out streaked dark with a margin of 4/256 of a bin).
pub const SELF_MARGIN_BINS: f32 = 1.0;
/// Width, in pixels, of the voxel's footprint: the square about a pixel's centre within which a
/// segment meets that pixel's voxels (occlusion/traversal.wgsl, trace_step). A column samples the
/// solid on its centre ray; a segment tested over the whole pixel square meets the voxel wherever
/// it clips the square, a corner included, at every depth it has there, so a solid's staircase of
/// columns stands out of the solid and grazing directions meet it: a darkening that scales with
/// the pixel. The staircase of the faces the G-buffer shows is taken off by the face test
/// (traversal.wgsl, `passes_in_front_of_face`); what is left stands out at the columns' sides, at
/// silhouettes. A narrower square meets less of it, and opens gaps between columns that a
/// direction passes through where a solid is only a column or two thin (the thin shells of open
/// sheets). Measured in docs/estimator.md ("The voxel's footprint", "The faces").
pub const VOXEL_FOOTPRINT_PX: f32 = 0.9;
/// Words of a shaded point's bit sets of its directions (`handoff_bits` of occlusion/world.wgsl,
/// `near_bits` of occlusion/near_field.wgsl): one bit for each of up to [`MAX_SAMPLES`] directions.
pub const HANDOFF_WORDS: u32 = MAX_SAMPLES.div_ceil(32);
/// A traversal's bin for a direction that a world voxel blocked (a screen voxel's is its bin,
/// ≥ 0, and nothing's is -1): what the traversal returns, and the test entry's result.
pub const WORLD_HIT: i32 = -2;

// ---- Multiresolution (crate::multires) ----

/// Texel flags of the multiresolution buffer: some pixel of the texel has geometry; the texel is
/// smooth enough at its level for its AO to be defined there; its AO is computed at its level
/// (valid there, not one level up).
pub const COVERED: u32 = 1;
pub const VALID: u32 = 2;
pub const MARKED: u32 = 4;
/// Weight of the coarse level's bilinear result in a marked texel, against 1 for the texel's own
/// computed AO (§7.2's "integrated into the next finer layer"): the pipeline-overridable
/// `COARSE_BLEND` of multires.wgsl (`multires`): the paper's smooth transition between levels;
/// what it costs in error is measured in docs/multires.md ("The coarse blend").
pub const DEFAULT_COARSE_BLEND: f32 = 0.5;
/// Relative depth jump between neighbours beyond which they are not one surface: curvature is not
/// taken across it (the discontinuity metric reports it instead), and with `surface_aware` a
/// parent texel off a texel's tangent plane by more than this share of its depth is another
/// surface to the upsampling.
pub const SAME_SURFACE_RELATIVE: f32 = 0.05;
/// Cosine of the largest angle (about 26°) between the normals of two points on one surface, with
/// `surface_aware`: a smooth sphere turns by less between neighbouring pixels and between parent
/// texels; a box's edge by more.
pub const SAME_SURFACE_COS: f32 = 0.9;
/// With `surface_aware`, the factor of the bilinear weight of a parent texel on another surface:
/// small rather than 0, so that a texel whose parents are all on other surfaces still takes their
/// bilinear blend, as without the bilateral weights.
pub const OTHER_SURFACE_WEIGHT: f32 = 1e-4;

// ---- Denoiser (crate::denoise) ----

/// Pixels a side of the denoiser's tiles.
pub const DENOISE_TILE: u32 = 8;
/// The denoiser counts a neighbour fully when its distance from the centre's tangent plane is 0,
/// and not at all from this fraction of its distance to the centre on: a tilted plane keeps
/// every neighbour, a depth edge (plane distance about the distance itself) keeps none.
pub const DENOISE_PLANE_TOLERANCE: f32 = 0.25;
/// The denoiser's normal weight (n·n_q)^power: neighbours across a crease of 30° weigh 0.3, of
/// 60° 0.004.
pub const DENOISE_NORMAL_POWER: f32 = 8.0;
/// A pixel is at a step's foot when one of its four neighbours stands above its tangent plane by
/// more than this sine of elevation (17°): more than a curved surface's own neighbours rise, or a
/// scanned mesh's facets (docs/estimator.md, "The denoiser at a step's foot").
pub const DENOISE_STEP_SINE: f32 = 0.3;
/// The denoiser's weight of a neighbour across a step's foot (one at the foot and the other not).
pub const DENOISE_ACROSS_STEP_WEIGHT: f32 = 0.25;

// ---- Sample pattern (crate::sampling) ----

/// The golden ratio's fractional part: the second coordinate of the Fibonacci lattice.
pub const GOLDEN: f32 = 0.618_034;
/// (cos, sin)(2π·[`GOLDEN`]): the rotation from one direction's azimuth to the next.
pub const GOLDEN_ROTATION: Vec2 = Vec2::new(-0.737_368_9, -0.675_490_3);
/// Side of the tile over which the GPU's per-pixel pattern repeats (XeGTAO's XE_HILBERT_WIDTH).
pub const HILBERT_WIDTH: u32 = 64;
/// The R2 sequence's increments, 1/φ₂ and 1/φ₂² for the plastic number φ₂ (Roberts 2018, "The
/// Unreasonable Effectiveness of Quasirandom Sequences").
pub const R2: Vec2 = Vec2::new(0.754_877_7, 0.569_840_3);
/// Stride of the R2 sequence between seeds: XeGTAO's 288 between frames, which keeps successive
/// seeds' patterns apart along the sequence.
pub const SEED_STRIDE: u32 = 288;
/// Frames a pixel's sample pattern walks through before it repeats (`frame::pattern_seed`):
/// XeGTAO's 64. A still camera's history averages at most this many frames.
pub const FRAME_CYCLE: u32 = 64;

// ---- Temporal (crate::temporal) ----

/// A history texel lies on a pixel's surface when its point is off the pixel's tangent plane by
/// at most this fraction of its depth (and its normal within [`SAME_SURFACE_COS`] of the pixel's).
pub const TEMPORAL_PLANE_TOLERANCE: f32 = 0.003;
/// A pixel that reprojects to within this many pixels of itself has not moved: it takes its own
/// history texel, unresampled.
pub const TEMPORAL_STILL_PX: f32 = 1e-3;
/// The frames a disoccluded pixel's history counts for when it is taken from the texels around
/// its bilinear four on its surface (temporal.wgsl, `surrounding`): a third over a whole number,
/// so that the debug view can tell a filled pixel's count (in thirds) from one reprojected whole
/// (a blend of mixed counts can land on it too).
pub const TEMPORAL_FILL_FRAMES: f32 = 1.0 + 1.0 / 3.0;
/// Most world-space regions a frame names as changed since the last (geometry that moved,
/// appeared or went away, [`crate::FrameInput::with_changed_regions`]); more are merged into the
/// last one's box.
pub const MAX_CHANGED_REGIONS: u32 = 8;
/// Most frames a history texel counts: 8 bits, in thirds of a frame.
pub const MAX_HISTORY_FRAMES: f32 = 85.0;
/// What the top-up adds to a pixel's pattern seed, so that its directions are none of the frames'
/// (a frame's seed walks through [`FRAME_CYCLE`] values from the settings').
pub const TOP_UP_SEED: u32 = FRAME_CYCLE;
/// The top-up's directions in all, a frame, per pixel of the view: shared among the pixels it
/// lists (`temporal::top_up_directions`), so that a frame whose motion uncovers much of an
/// interior's detail does not trace many times a still frame's directions (docs/temporal.md,
/// "The top-up's budget").
pub const TOP_UP_DIRECTIONS_PER_PIXEL: u32 = 4;

// ---- World grid (crate::world_grid) ----

/// Most voxels one direction's DDA visits (occlusion/world.wgsl).
pub const MAX_WORLD_STEPS: u32 = 448;
/// Snapping steps a voxel: vertices are snapped to 1/16 of a voxel.
pub const SUBVOXELS: i32 = 16;
/// Voxels a side of a block, and blocks a side of a region: the grid also keeps one bit a block
/// of 4³ voxels and one bit a region of 4³ blocks (16³ voxels), each set when any of its voxels
/// is, so that the DDA crosses an empty block, or an empty region, in one step.
pub const WORLD_BLOCK: u32 = 4;
/// Invocations a workgroup of the build.
pub const BUILD_WORKGROUP: u32 = 64;
/// Columns of a triangle's bounding box one build invocation voxelizes: lavapipe ends any
/// invocation's loops after 65,535 iterations in all, and a column costs at most a few.
pub const BUILD_CHUNK: u32 = 256;

// ---- Work counters (crate::counters) ----

/// Slots of the counters buffer before the histogram.
pub const COUNTER_TOTALS: u32 = 16;
/// Buckets of the histogram of voxel words read per AO sample point, [`COUNTER_BUCKET_WORDS`]
/// words each; the last holds everything above.
pub const COUNTER_BUCKETS: u32 = 1024;
pub const COUNTER_BUCKET_WORDS: u32 = 4;
/// Slots of the totals, which the occlusion pass and the voxelization's counting add to.
pub const COUNTER_POINTS: u32 = 0;
pub const COUNTER_DIRECTIONS: u32 = 1;
pub const COUNTER_SCREEN_WORDS: u32 = 2;
pub const COUNTER_SCREEN_CELLS: u32 = 3;
pub const COUNTER_WORLD_VOXELS: u32 = 4;
pub const COUNTER_WORLD_WORDS: u32 = 5;
pub const COUNTER_CUT_SHORT: u32 = 6;
pub const COUNTER_HANDED_OFF: u32 = 7;
pub const VOXEL_FRAGMENTS: u32 = 8;
pub const VOXEL_ATOMICS: u32 = 9;
pub const COUNTER_RESOLVE_READ: u32 = 10;
pub const COUNTER_RESOLVE_WRITTEN: u32 = 11;
pub const COUNTER_NEAR_FIELD_TEXELS: u32 = 12;
pub const COUNTER_NEAR_FIELD_BLOCKED: u32 = 13;

// ---- Screen-space baselines (crate::screen_space) ----

/// GTAO's constants by default (`GtaoConstants::default`): XeGTAO's defaults (XeGTAO.h, "High"
/// preset), which are also the defaults of screen_space.wgsl's `GTAO_*` pipeline constants.
pub const GTAO_DEFAULT_SLICES: u32 = 3;
pub const GTAO_DEFAULT_STEPS: u32 = 3;
pub const GTAO_DEFAULT_RADIUS_MULTIPLIER: f32 = 1.457;
pub const GTAO_DEFAULT_FALLOFF_RANGE: f32 = 0.615;
pub const GTAO_DEFAULT_SAMPLE_DISTRIBUTION_POWER: f32 = 2.0;
pub const GTAO_DEFAULT_THIN_OCCLUDER_COMPENSATION: f32 = 0.0;
pub const GTAO_DEFAULT_FINAL_VALUE_POWER: f32 = 2.2;
/// GTAO's smallest effect radius, pixels (XeGTAO's `pixelTooCloseThreshold`): under it the pixel is
/// unoccluded, and the first step lies this far out.
pub const GTAO_PIXEL_TOO_CLOSE: f32 = 1.3;
/// VBAO's sample counts by default (`VbaoConstants::default`): Bevy's "High" preset, 4 slices × 4
/// samples per side.
pub const VBAO_DEFAULT_SLICES: u32 = 4;
pub const VBAO_DEFAULT_STEPS: u32 = 4;
/// VBAO's thickness of a depth sample when `thickness` is not set, as a fraction of the radius;
/// vbao-2layer's second layer starts as far behind the first.
pub const VBAO_DEFAULT_THICKNESS: f32 = 0.25;

// ---- The structs the host writes into uniforms ----

/// The frame's constants, `struct Frame` of every shader; made by [`crate::frame::frame_uniforms`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct FrameUniforms {
    pub view_from_world: [[f32; 4]; 4],
    pub clip_from_view: [[f32; 4]; 4],
    pub size_px: [u32; 2],
    /// (tan(fov_x/2), tan(fov_y/2)): the image plane's half-extent at view depth 1.
    pub tan_half_fov: [f32; 2],
    /// Depth bins: uniform in view depth from `bin_near` to `bin_far` (§3).
    pub bin_near: f32,
    pub bin_far: f32,
    pub bins: u32,
    pub words_per_slab: u32,
    /// Occlusion settings (§6).
    pub radius: f32,
    pub samples: u32,
    pub steps: u32,
    pub seed: u32,
    /// Sheets' shell depth (voxelize.wgsl): at least this and 2 bins; `shell_override` > 0
    /// replaces the rule (`--thickness`).
    pub shell_min: f32,
    pub shell_override: f32,
    /// vbao-2layer: the second depth layer is the nearest surface at least this far behind the
    /// first (view depth, world units).
    pub second_layer_gap: f32,
    /// Levels of the column pyramid above the grid itself (pyramid.wgsl).
    pub pyramid_levels: u32,
    /// Word offset of pyramid level l ≥ 1 in the pyramid's buffer, at `[(l − 1) / 4][(l − 1) % 4]`.
    pub pyramid_offsets: [[u32; 4]; 2],
    /// The pixels whose AO is computed, `[min, max)`: the requested image and
    /// [`crate::frame::ACTIVE_MARGIN`] pixels around it (the denoiser's reach), within the
    /// guard-banded frame. The guard band's other pixels are rasterized and voxelized, so that
    /// they occlude, but never shaded: nothing shows or reads their AO.
    pub active_min: [u32; 2],
    pub active_max: [u32; 2],
    /// World-grid coordinates (voxels from its origin) from view space, and the grid's voxels a
    /// side; `world_dims[3]` is 1 when the traversal continues in it ([`crate::world_grid`]).
    pub grid_from_view: [[f32; 4]; 4],
    pub world_dims: [u32; 4],
    /// The grid's blocks a side, and the word where their bits start.
    pub world_blocks: [u32; 4],
    /// The grid's regions a side, and the word where their bits start.
    pub world_regions: [u32; 4],
}

/// A level's constants, `struct Level` of the multiresolution and occlusion shaders; made by
/// [`crate::multires::level_uniforms`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct LevelUniforms {
    pub level: u32,
    pub levels: u32,
    pub size: [u32; 2],
    pub offset: u32,
    pub parent_offset: u32,
    pub parent_size: [u32; 2],
    pub child_size: [u32; 2],
    pub child_offset: u32,
    pub curvature_threshold: f32,
    pub depth_threshold: f32,
    /// Directions per texel computed at this level (coarse levels take more:
    /// [`crate::multires::level_samples`]).
    pub samples: u32,
    /// Most workgroups an indirect dispatch takes along one dimension (the device's
    /// `max_compute_workgroups_per_dimension`, 65 535 in WebGPU): a longer list of marked texels
    /// is dispatched as rows of this many.
    pub max_groups: u32,
    /// [`crate::Settings::surface_aware`], 0 or 1.
    pub surface_aware: u32,
    /// [`crate::Settings::denoise`]: how far, in pixels, the denoiser's passes carry a pixel's AO,
    /// so how far around a texel computed at level 0 the finest upsampling marks the denoiser's
    /// tiles.
    pub denoise_reach: u32,
    /// Invocations that share a texel's directions in the occlusion pass, the same at every level
    /// ([`crate::occlusion::level_split`]): its dispatch is this many times the list's length.
    pub occlusion_split: u32,
}

/// The level a reduction of the column pyramid writes, `struct PyramidLevel` of pyramid.wgsl,
/// padded to the 16 bytes of a uniform binding's alignment.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct PyramidLevelUniform {
    pub(crate) level: u32,
    /// Word offsets of the occupied-word masks of the level below and of this level.
    pub(crate) mask_below: u32,
    pub(crate) mask_level: u32,
    pub(crate) _pad: u32,
}

/// Where a layer can have fragments in a view, `struct LayerExtent` of voxelize_resolve.wgsl: a
/// pixel rectangle, from its bounding box, with a pixel of margin; the whole image when the box
/// reaches behind the camera ([`LayerExtent::of`]). (Which of a pixel's words hold fragments, its
/// flip mask says.)
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct LayerExtent {
    pub origin: [u32; 2],
    pub size: [u32; 2],
}

/// The world grid's build constants for one draw, `struct WorldBuild` of world_grid.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct WorldBuildUniforms {
    pub origin: [f32; 3],
    pub steps_per_unit: f32,
    pub dims: [u32; 3],
    pub triangles: u32,
    /// Positions: word offset of the first vertex and words between vertices.
    pub position_offset: u32,
    pub position_stride: u32,
    /// 1 for `u16` indices, 0 for `u32`.
    pub index_u16: u32,
    pub first_index: u32,
    pub base_vertex: i32,
    /// The draw's first instance in the instance buffer, and invocations a dispatch row.
    pub first_instance: u32,
    pub row: u32,
    /// Entries of the list of further chunks (triangle, chunk) the build binds.
    pub entries: u32,
    /// Blocks along x, y and z, and the word where the blocks' bits start.
    pub block_dims: [u32; 3],
    pub block_offset: u32,
    /// Regions along x, y and z, and the word where the regions' bits start.
    pub region_dims: [u32; 3],
    pub region_offset: u32,
}

/// The temporal stage's constants, `struct Temporal` of temporal.wgsl; made by
/// `temporal::temporal_uniforms`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct TemporalUniforms {
    /// The last frame's view space from this frame's (identity for a camera that has not moved).
    pub prev_from_view: [[f32; 4]; 4],
    /// The last frame's (tan(fov_x/2), tan(fov_y/2)).
    pub prev_tan_half_fov: [f32; 2],
    /// Most frames a pixel's history averages where it moved on screen (`Settings::history`),
    /// and where it stayed within a thousandth of a pixel ([`FRAME_CYCLE`]).
    pub moving_frames: f32,
    pub still_frames: f32,
    /// 1: no history is taken (the first frame, a camera cut, a reset).
    pub reset: u32,
    /// 1: the motion-vector texture gives each pixel's last position, not the two views.
    pub motion: u32,
    /// 1: a moved pixel's history is clamped to the range of this frame's AO around it.
    pub clamp: u32,
    /// The frame's weight in the average, in the sequence's frames: its directions over the
    /// settings' (more than 1 on a frame that starts a history, `temporal::frame_samples`).
    pub frame_weight: f32,
    /// This frame's and the last frame's camera far distance: the history's depths are stored
    /// as fractions of it.
    pub far: f32,
    pub prev_far: f32,
    /// How many boxes of `changed` hold.
    pub changed_count: u32,
    /// Frames of history from which a pixel takes one denoise pass, not all of them
    /// (`temporal::one_pass_frames`).
    pub one_pass_frames: f32,
    /// World space from this frame's view space.
    pub world_from_view: [[f32; 4]; 4],
    /// World-space boxes (min, then max, `w` unused), each a changed region widened by the radius:
    /// a pixel within one has an AO the geometry's change may have changed, though its own
    /// surface did not move; its history is dropped, as at a disocclusion.
    pub changed: [[f32; 4]; 2 * MAX_CHANGED_REGIONS as usize],
    /// Directions the top-up traces at a listed pixel (`Settings::top_up`; 0: none is listed),
    /// and at one whose history held fewer frames than `top_up_below` (twice as many, at most
    /// [`crate::settings::MAX_TOP_UP`]). They weigh as many frames as they are times the frame's
    /// own (`Frame.samples`).
    pub top_up_samples: u32,
    pub top_up_few_samples: u32,
    /// A pixel whose reprojected history holds fewer frames than this is listed for the top-up
    /// where it has not moved on screen: the frames of a still image's directions
    /// ([`crate::settings::STILL_SAMPLES`]); where it has, half a frame less than `moving_frames`.
    pub top_up_below: f32,
    /// Most workgroups of the top-up's dispatch along one dimension.
    pub max_groups: u32,
    /// The top-up's directions in all, this frame: the view's pixels times
    /// [`TOP_UP_DIRECTIONS_PER_PIXEL`]. Shared among the listed pixels, at least the frame's own
    /// directions each, at most `top_up_samples` (and `top_up_few_samples`).
    pub top_up_budget: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// The structs the host writes into buffers that the shaders declare (uniforms), each described
/// once, here: the WGSL declarations are generated from these ([`super::shared_wgsl`]), and
/// `tests/layouts.rs` checks every field's offset and size in WGSL against the Rust struct's.
#[doc(hidden)]
pub fn shared_structs() -> Vec<super::SharedStruct> {
    vec![
        crate::shared_struct!(FrameUniforms as Frame {
            view_from_world: "mat4x4f",
            clip_from_view: "mat4x4f",
            size_px: "vec2u",
            tan_half_fov: "vec2f",
            bin_near: "f32",
            bin_far: "f32",
            bins: "u32",
            words_per_slab: "u32",
            radius: "f32",
            samples: "u32",
            steps: "u32",
            seed: "u32",
            shell_min: "f32",
            shell_override: "f32",
            second_layer_gap: "f32",
            pyramid_levels: "u32",
            pyramid_offsets: "array<vec4u, 2>",
            active_min: "vec2u",
            active_max: "vec2u",
            grid_from_view: "mat4x4f",
            world_dims: "vec4u",
            world_blocks: "vec4u",
            world_regions: "vec4u",
        }),
        crate::shared_struct!(LevelUniforms as Level {
            level: "u32",
            levels: "u32",
            size: "vec2u",
            offset: "u32",
            parent_offset: "u32",
            parent_size: "vec2u",
            child_size: "vec2u",
            child_offset: "u32",
            curvature_threshold: "f32",
            depth_threshold: "f32",
            samples: "u32",
            max_groups: "u32",
            surface_aware: "u32",
            denoise_reach: "u32",
            occlusion_split: "u32",
        }),
        crate::shared_struct!(PyramidLevelUniform as PyramidLevel { level: "u32", mask_below: "u32", mask_level: "u32", _pad: "u32" }),
        crate::shared_struct!(LayerExtent as LayerExtent { origin: "vec2u", size: "vec2u" }),
        crate::shared_struct!(TemporalUniforms as Temporal {
            prev_from_view: "mat4x4f",
            prev_tan_half_fov: "vec2f",
            moving_frames: "f32",
            still_frames: "f32",
            reset: "u32",
            motion: "u32",
            clamp: "u32",
            frame_weight: "f32",
            far: "f32",
            prev_far: "f32",
            changed_count: "u32",
            one_pass_frames: "f32",
            world_from_view: "mat4x4f",
            changed: "array<vec4f, 16>",
            top_up_samples: "u32",
            top_up_few_samples: "u32",
            top_up_below: "f32",
            max_groups: "u32",
            top_up_budget: "u32",
            _pad0: "u32",
            _pad1: "u32",
            _pad2: "u32",
        }),
        crate::shared_struct!(WorldBuildUniforms as WorldBuild {
            origin: "vec3f",
            steps_per_unit: "f32",
            dims: "vec3u",
            triangles: "u32",
            position_offset: "u32",
            position_stride: "u32",
            index_u16: "u32",
            first_index: "u32",
            base_vertex: "i32",
            first_instance: "u32",
            row: "u32",
            entries: "u32",
            block_dims: "vec3u",
            block_offset: "u32",
            region_dims: "vec3u",
            region_offset: "u32",
        }),
    ]
}

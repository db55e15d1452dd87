//! # vsao — Voxel-Space Ambient Occlusion on the GPU
//!
//! An implementation of Penmatsa & Wyman, *Voxel-Space Ambient Occlusion* (2012) with wgpu.
//!
//! The pipeline follows the paper, in order; each stage is a module (and a shader of the same
//! name in `shaders/`), and [`timing::Stage`] names them in timings and GPU captures:
//! 1. **G-buffer** (`gbuffer`, `shaders/gbuffer.wgsl`): view depth and view-space normals (§8,
//!    "Deferred Shading"), and the bins fitted to what the view sees (`depth_fit`,
//!    `shaders/depth_fit.wgsl`);
//! 2. **voxelization** (`voxelize`): a screen-space solid voxelization by XOR parity (§3):
//!    the grid's layout (`voxelize/layout.rs`), the passes (`voxelize/pass.rs`, with
//!    `shaders/voxelize.wgsl` and `shaders/voxelize_resolve.wgsl`), the shader code generated for
//!    a grid's shape (`voxelize/wgsl.rs`) and a CPU model the tests check the GPU against
//!    (`voxelize/cpu_model.rs`); how a mesh's components are voxelized is planned once per mesh
//!    (`voxel_plan.rs`). The voxel columns are then OR-reduced into a pyramid (`pyramid`,
//!    `shaders/pyramid.wgsl`) for the exact traversal;
//! 3. **curvature and refinement** (`multires`): concave curvature and depth discontinuities
//!    decide, per level of a mip chain, where AO must be computed finely (§7);
//! 4. **occlusion** (`occlusion`): cosine-weighted hemisphere directions, each traversed
//!    exactly through the voxels to the AO radius (or, as in the paper, looked up at a few
//!    points), a blocked direction counting as occluded (§4–§6); at full resolution
//!    (`vsao-full`) or coarse-to-fine at the marked texels (`vsao`). Its shader is
//!    `shaders/occlusion.wgsl` (bindings, the per-pixel estimator, the entry points) and its parts
//!    in `shaders/occlusion/`: the column pyramid's traversal (`traversal.wgsl`), the world grid's
//!    DDA (`world.wgsl`, `world_grid` builds the grid with `shaders/world_grid.wgsl`), point
//!    stepping and the area estimator (`steps.wgsl`), the near field (`near_field.wgsl`), and the
//!    directions and work counters (`directions.wgsl`);
//! 5. **upsample and gather** (`multires`): coarse AO blended into the finer levels, then the
//!    final image;
//! 6. **temporal** (`temporal`, `shaders/temporal.wgsl`), for frames of a sequence: the view's
//!    history, reprojected into this frame and rejected where it saw another surface, blended
//!    with this frame's AO (docs/temporal.md). Not in the paper;
//! 7. **denoise** (`denoise`): an edge-aware spatial filter over the AO, with fewer passes where
//!    a sequence's history holds many directions.
//!
//! The per-frame constants come from one pure function (`frame.rs`, `frame_uniforms`).
//!
//! Every shader starts with the prelude (`shader`, `shader/`): the constants and structs the
//! host and the shaders share, each defined once in `shader/shared.rs` and declared in WGSL from
//! there, then `shaders/common.wgsl`, then the pass's files. The composed source keeps which lines
//! came from which file, so that a shader error names its file and line.
//!
//! [`Renderer`] (`render/`) is what an engine calls, in three parts as an engine's renderer has
//! them: the pipelines (`render/pipelines.rs`), made once per device and added to only for what
//! no frame has needed (a vertex stride, a traversal variant, a grid shape, a baseline's
//! constants); a view's targets ([`ViewTargets`], `render/targets.rs`), made for its size with
//! the bind groups over them; and the frame (`render/record.rs`), which makes what a frame lacks,
//! writes its constants, and records every pass in the order above, changing neither.
//! [`Renderer::encode`] records a frame ([`FrameInput`]: geometry, view, settings, method, and
//! optionally the caller's own G-buffer, the frame's index in a sequence, the last view and motion
//! vectors) into the caller's encoder; [`Renderer::render`] records,
//! submits and waits. An engine with several views keeps a [`ViewTargets`] a view and records
//! each with [`Renderer::encode_view`]: the views share the pipelines. [`LastFrame`] reads a
//! frame's images and buffers back, [`debug`] turns them into the stages' images.
//!
//! Three screen-space baselines run in the same harness for comparison (`screen_space`): SSAO,
//! GTAO and VBAO, on the same G-buffer, radius and samples, with their constants in
//! [`Settings`]. `vsao render --debug` writes the stages' images and `vsao view` (the `vsao-view`
//! crate) shows them.
//!
//! The library renders headless on any wgpu adapter (Vulkan, Metal, DX12; Mesa's lavapipe on a
//! machine without a GPU), or into a caller's own `wgpu::Device` with the caller's own draws
//! (vertex buffers of any stride, `u16` or `u32` indices, instance transforms); see
//! [`GpuContext::from_device`], [`SceneGeometry::from_draws`] and `examples/embed/`.
//! Errors are typed ([`Error`]); one about a setting names it ([`error::Param`]).
//!
//! The public surface: the engine's API at the root ([`Renderer`], [`FrameInput`], [`ViewTargets`],
//! [`LastFrame`], [`SceneGeometry`], [`GpuContext`]); the settings, with the table that describes
//! each once ([`settings::SETTINGS`]); [`scene`], [`camera`], [`compare`], the reference
//! (`reference`), [`image_io`] and [`error`]; and for tools [`tools`], [`bench`](mod@bench), [`debug`],
//! [`counters`] and [`timing`]. The stages are private; the tests reach their CPU models through
//! the `testing` feature.

pub mod bench;
mod bounds;
pub mod camera;
pub mod compare;
pub mod counters;
pub mod debug;
mod denoise;
mod depth_fit;
pub mod error;
mod frame;
mod gbuffer;
pub mod geometry;
mod gpu;
pub mod image_io;
mod multires;
mod occlusion;
mod pyramid;
#[cfg(feature = "reference")]
pub mod reference;
mod render;
// Its directions and jitter serve the CPU reference and the tests; a build with neither uses its
// constants alone.
#[cfg_attr(not(any(feature = "reference", feature = "testing")), allow(dead_code))]
mod sampling;
pub mod scene;
mod screen_space;
pub mod settings;
mod shader;
mod temporal;
#[cfg(feature = "testing")]
pub mod testing;
pub mod timing;
mod voxel_plan;
mod voxelize;
mod world_grid;

pub use camera::{Camera, View};
pub use error::{Error, Result};
pub use frame::BinRange;
pub use geometry::SceneGeometry;
pub use glam;
pub use gpu::{GpuContext, OPTIONAL_FEATURES};
pub use render::{AoOutput, CallerGBuffer, FrameInput, FrameStats, LastFrame, Renderer, ViewTargets, VoxelStats};
pub use scene::{Mesh, Scene};
pub use settings::{Method, Preset, Settings};
/// The prelude's description of the shared structs, at the root for the tests and the viewer.
#[doc(hidden)]
pub use shader::{field_size, shared_structs, shared_wgsl, SharedField, SharedStruct};
/// The wgpu vsao is built on, for callers that bring their own device (`GpuContext::from_device`).
pub use wgpu;
pub use world_grid::WorldGridStats;

/// What tools (the CLI, the viewer, the benchmarks) use beside the engine's API: the renderer's
/// tool side, and the limits they report or check against.
pub mod tools {
    pub use crate::render::{Tools, MAX_FOV_DEG, REQUIRED_STORAGE_BUFFERS};
    pub use crate::shader::{SAME_SURFACE_COS, TEMPORAL_FILL_FRAMES, TEMPORAL_PLANE_TOLERANCE, TOP_UP_DIRECTIONS_PER_PIXEL};
    pub use crate::voxelize::{VoxelDraws, MAX_UNION_LAYERS};
    pub use crate::world_grid::{MAX_WORLD_GRID_BYTES, MAX_WORLD_GRID_SIDE, MIN_VOXEL_FRACTION_OF_RADIUS, VOXELS_PER_RADIUS};
}

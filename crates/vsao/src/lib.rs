//! # vsao — Voxel-Space Ambient Occlusion on the GPU
//!
//! An implementation of Penmatsa & Wyman, *Voxel-Space Ambient Occlusion* (2012) with wgpu.
//!
//! The pipeline follows the paper, in order, and [`Renderer::render`] records it so:
//! 1. **G-buffer** ([`gbuffer`]): view depth and view-space normals (§8, "Deferred Shading");
//! 2. **voxelization** ([`voxelize`]): a screen-space solid voxelization by XOR parity (§3);
//!    The voxel columns are then OR-reduced into a pyramid ([`pyramid`]) for the exact traversal;
//! 3. **curvature and refinement** ([`multires`]): concave curvature and depth discontinuities
//!    decide, per level of a mip chain, where AO must be computed finely (§7);
//! 4. **occlusion** ([`occlusion`]): cosine-weighted hemisphere directions, each traversed
//!    exactly through the voxels to the AO radius (or, as in the paper, looked up at a few
//!    points), a blocked direction counting as occluded (§4–§6); at full resolution
//!    (`vsao-full`) or coarse-to-fine at the marked texels (`vsao`);
//! 5. **upsample and gather** ([`multires`]): coarse AO blended into the finer levels, then the
//!    final image;
//! 6. **denoise** ([`denoise`]): an edge-aware spatial filter over the AO.
//!
//! Two screen-space baselines run in the same harness for comparison ([`screen_space`]): SSAO
//! and GTAO, on the same G-buffer, radius and samples.
//!
//! The library renders headless on any wgpu adapter (Vulkan, Metal, DX12; Mesa's lavapipe on a
//! machine without a GPU), or into a caller's own `wgpu::Device` with the caller's own vertex and
//! index buffers; see [`GpuContext::from_device`], [`geometry::SceneGeometry`] and
//! `examples/embed.rs`.

pub mod bench;
pub mod camera;
pub mod compare;
pub mod denoise;
pub mod depth_fit;
pub mod error;
pub mod frame;
pub mod gbuffer;
pub mod geometry;
pub mod gpu;
pub mod image_io;
pub mod multires;
pub mod occlusion;
pub mod pyramid;
pub mod reference;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod screen_space;
pub mod settings;
pub mod timing;
pub mod voxelize;

pub use camera::{Camera, View};
pub use error::{Error, Result};
pub use geometry::SceneGeometry;
pub use glam;
pub use gpu::GpuContext;
pub use render::{AoOutput, Method, Renderer};
pub use scene::{Mesh, Scene};
pub use settings::Settings;
/// The wgpu vsao is built on, for callers that bring their own device (`GpuContext::from_device`).
pub use wgpu;

/// A pass's WGSL source: `shaders/common.wgsl` (frame constants, projection, bin math, voxel
/// layout) followed by the pass's own file, joined at compile time.
#[macro_export]
#[doc(hidden)]
macro_rules! shader_source {
    ($file:literal) => {
        std::borrow::Cow::Borrowed(concat!(include_str!("shaders/common.wgsl"), "\n", include_str!(concat!("shaders/", $file))))
    };
    // With the voxel grid's bindings and accessors for a slab count (voxelize::slab_wgsl)
    // appended: WGSL's module-scope declarations may come in any order.
    ($file:literal, $slabs:expr) => {
        std::borrow::Cow::Owned(format!("{}\n{}", $crate::shader_source!($file), $slabs))
    };
}

//! # vsao — Voxel-Space Ambient Occlusion on the GPU
//!
//! An implementation of Penmatsa & Wyman, *Voxel-Space Ambient Occlusion* (2012) with wgpu.
//!
//! The pipeline follows the paper, in order; each stage is a module (and a shader of the same
//! name in `shaders/`), and [`timing::Stage`] names them in timings and GPU captures:
//! 1. **G-buffer** ([`gbuffer`]): view depth and view-space normals (§8, "Deferred Shading"),
//!    and the bins fitted to what the view sees ([`depth_fit`]);
//! 2. **voxelization** ([`voxelize`]): a screen-space solid voxelization by XOR parity (§3):
//!    the grid's layout (`voxelize/layout.rs`), how a mesh's components are voxelized
//!    (`plan.rs`), the passes (`pass.rs`), the shader code generated for a grid's shape
//!    (`wgsl.rs`) and a CPU model the tests check the GPU against (`cpu_model.rs`). The voxel
//!    columns are then OR-reduced into a pyramid ([`pyramid`]) for the exact traversal;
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
//! The per-frame constants come from one pure function ([`frame::frame_uniforms`]).
//!
//! [`Renderer`] (`render/`) is what an engine calls, in three parts as an engine's renderer has
//! them: the pipelines (`render/pipelines.rs`), made once per device and added to only for what
//! no frame has needed (a vertex stride, a traversal variant, a grid shape, a baseline's
//! constants); a view's targets ([`ViewTargets`], `render/targets.rs`), made for its size with
//! the bind groups over them; and the frame (`render/record.rs`), which makes what a frame lacks,
//! writes its constants, and records every pass in the order above, changing neither.
//! [`Renderer::encode`] records a frame ([`FrameInput`]: geometry, view, settings, method, and
//! optionally the caller's own G-buffer) into the caller's encoder; [`Renderer::render`] records,
//! submits and waits. An engine with several views keeps a [`ViewTargets`] a view and records
//! each with [`Renderer::encode_view`]: the views share the pipelines. [`readback`] reads a
//! frame's images and buffers back, [`debug`] turns them into the stages' images.
//!
//! Three screen-space baselines run in the same harness for comparison ([`screen_space`]): SSAO,
//! GTAO and VBAO, on the same G-buffer, radius and samples, with their constants in
//! [`Settings`]. `vsao render --debug` writes the stages' images and `vsao view` (the `vsao-view`
//! crate) shows them.
//!
//! The library renders headless on any wgpu adapter (Vulkan, Metal, DX12; Mesa's lavapipe on a
//! machine without a GPU), or into a caller's own `wgpu::Device` with the caller's own draws
//! (vertex buffers of any stride, `u16` or `u32` indices, instance transforms); see
//! [`GpuContext::from_device`], [`geometry::SceneGeometry::from_draws`] and `examples/embed/`.
//! Errors are typed ([`Error`]); one about a setting names it ([`error::Param`]).

pub mod bench;
mod bounds;
pub mod camera;
pub mod compare;
pub mod debug;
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
pub mod readback;
#[cfg(feature = "reference")]
pub mod reference;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod screen_space;
pub mod settings;
#[cfg(feature = "testing")]
pub mod testing;
pub mod timing;
mod voxel_plan;
pub mod voxelize;

pub use camera::{Camera, View};
pub use error::{Error, Result};
pub use geometry::SceneGeometry;
pub use glam;
pub use gpu::GpuContext;
pub use render::{AoOutput, CallerGBuffer, FrameInput, FrameStats, Method, Renderer, ViewTargets};
pub use scene::{Mesh, Scene};
pub use settings::Settings;
/// The wgpu vsao is built on, for callers that bring their own device (`GpuContext::from_device`).
pub use wgpu;

/// The constants the host and the shaders share, as WGSL declarations: every module starts with
/// them, so each has one definition, on the Rust side.
#[doc(hidden)]
pub fn shared_wgsl() -> String {
    let u32s = [
        ("WORKGROUP", gpu::WORKGROUP),
        ("LIST_WORKGROUP", multires::LIST_WORKGROUP),
        ("MAX_LEVELS", settings::MAX_LEVELS),
        ("COVERED", multires::COVERED),
        ("VALID", multires::VALID),
        ("MARKED", multires::MARKED),
        ("TILE", voxelize::TILE),
        ("TRAVERSAL_EXACT", frame::TRAVERSAL_EXACT),
        ("TRAVERSAL_STEPS", frame::TRAVERSAL_STEPS),
        ("ESTIMATOR_AREA", frame::ESTIMATOR_AREA),
        ("ESTIMATOR_VISIBILITY", frame::ESTIMATOR_VISIBILITY),
        ("DEPTH_FIT_BLOCK", depth_fit::BLOCK),
    ];
    let mut out = String::from("// Shared with the host (lib.rs, shared_wgsl).\n");
    for (name, value) in u32s {
        out.push_str(&format!("const {name}: u32 = {value}u;\n"));
    }
    out.push_str(&format!("const DEPTH_SUBSTEPS: f32 = {:?};\n", voxelize::DEPTH_SUBSTEPS));
    out.push_str(&format!("const VBAO_DEFAULT_THICKNESS: f32 = {:?};\n", screen_space::VBAO_DEFAULT_THICKNESS));
    out
}

/// A pass's WGSL source: the shared constants ([`shared_wgsl`]), `shaders/common.wgsl` (frame
/// constants, projection, bin math, voxel layout) and the pass's own file in `shaders/`, found
/// from the crate's root so that a pass in a submodule (`voxelize/pass.rs`) names it as any other.
#[macro_export]
#[doc(hidden)]
macro_rules! shader_source {
    ($file:literal) => {
        std::borrow::Cow::<'static, str>::Owned(format!(
            "{}\n{}\n{}",
            $crate::shared_wgsl(),
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/src/shaders/common.wgsl")),
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/src/shaders/", $file))
        ))
    };
    // With the voxel grid's bindings and accessors for a slab count (voxelize::slab_wgsl)
    // appended: WGSL's module-scope declarations may come in any order.
    ($file:literal, $slabs:expr) => {
        std::borrow::Cow::Owned(format!("{}\n{}", $crate::shader_source!($file), $slabs))
    };
}

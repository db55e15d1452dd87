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
mod sampling;
pub mod scene;
mod screen_space;
pub mod settings;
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
/// The wgpu vsao is built on, for callers that bring their own device (`GpuContext::from_device`).
pub use wgpu;
pub use world_grid::WorldGridStats;

/// What tools (the CLI, the viewer, the benchmarks) use beside the engine's API: the renderer's
/// tool side, and the limits they report or check against.
pub mod tools {
    pub use crate::render::{Tools, MAX_FOV_DEG, REQUIRED_STORAGE_BUFFERS};
    pub use crate::voxelize::{VoxelDraws, MAX_UNION_LAYERS};
    pub use crate::world_grid::{MAX_WORLD_GRID_BYTES, MAX_WORLD_GRID_SIDE, MIN_VOXEL_FRACTION_OF_RADIUS, VOXELS_PER_RADIUS};
}

/// A `#[repr(C)]` struct that shaders declare, described on the Rust side ([`shared_struct!`]):
/// its WGSL name and its fields in order, each with its WGSL type and its offset and size in the
/// Rust struct.
#[doc(hidden)]
#[derive(Clone, Debug)]
pub struct SharedStruct {
    /// The struct's name in WGSL.
    pub name: &'static str,
    /// The Rust struct's name, for the declaration's comment and for messages.
    pub rust: &'static str,
    /// `size_of` the Rust struct.
    pub size: usize,
    pub fields: Vec<SharedField>,
}

/// One field of a [`SharedStruct`]: the same name in Rust and in WGSL.
#[doc(hidden)]
#[derive(Clone, Debug)]
pub struct SharedField {
    pub name: &'static str,
    pub wgsl_type: &'static str,
    /// `offset_of` and `size_of` the field in the Rust struct.
    pub offset: usize,
    pub size: usize,
}

impl SharedStruct {
    /// The struct's WGSL declaration.
    pub fn wgsl(&self) -> String {
        let mut out = format!("// `{}` on the host (generated: lib.rs, shared_structs).\nstruct {} {{\n", self.rust, self.name);
        for f in &self.fields {
            out.push_str(&format!("    {}: {},\n", f.name, f.wgsl_type));
        }
        out.push_str("}\n");
        out
    }

    /// Where the WGSL layout of `self`, as `module` (WGSL source that declares it) lays it out,
    /// differs from the Rust struct's, one line a difference: each field's name, offset and size,
    /// and the struct's size. The struct is also bound as a uniform, so that WGSL's uniform
    /// layout rules are checked too.
    pub fn layout_mismatches(&self, module: &str) -> Vec<String> {
        use wgpu::naga;
        let source = format!("{module}\n@group(0) @binding(0) var<uniform> layout_check: {};\n", self.name);
        let parsed = match naga::front::wgsl::parse_str(&source) {
            Ok(parsed) => parsed,
            Err(e) => return vec![format!("{}: {}", self.name, e.emit_to_string(&source))],
        };
        let mut out = Vec::new();
        let flags = naga::valid::ValidationFlags::all();
        if let Err(e) = naga::valid::Validator::new(flags, naga::valid::Capabilities::empty()).validate(&parsed) {
            out.push(format!("{}: {}", self.name, e.emit_to_string(&source)));
        }
        let mut layouter = naga::proc::Layouter::default();
        if let Err(e) = layouter.update(parsed.to_ctx()) {
            return vec![format!("{}: {e}", self.name)];
        }
        let Some((_, ty)) = parsed.types.iter().find(|(_, t)| t.name.as_deref() == Some(self.name)) else {
            return vec![format!("{}: no such WGSL struct", self.name)];
        };
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            return vec![format!("{}: not a struct in WGSL", self.name)];
        };
        if members.len() != self.fields.len() {
            out.push(format!("{}: {} fields in WGSL, {} in {}", self.name, members.len(), self.fields.len(), self.rust));
        }
        for (m, f) in members.iter().zip(&self.fields) {
            let wgsl = (m.name.as_deref().unwrap_or(""), m.offset as usize, layouter[m.ty].size as usize);
            if wgsl != (f.name, f.offset, f.size) {
                out.push(format!(
                    "{}.{}: at {} ({} bytes) in WGSL, {}.{} at {} ({} bytes)",
                    self.name, wgsl.0, wgsl.1, wgsl.2, self.rust, f.name, f.offset, f.size
                ));
            }
        }
        if *span as usize != self.size {
            out.push(format!("{}: {span} bytes in WGSL, {} in {}", self.name, self.size, self.rust));
        }
        out
    }
}

/// `size_of` the field that `field` projects to.
#[doc(hidden)]
pub fn field_size<S, F>(_field: fn(&S) -> &F) -> usize {
    std::mem::size_of::<F>()
}

/// A [`SharedStruct`] of a `#[repr(C)]` struct in scope:
/// `shared_struct!(RustStruct as WgslName { field: "wgsl type", … })`, every field of the Rust
/// struct, in order (one left out or misspelt does not compile; one out of order is a layout
/// mismatch).
#[doc(hidden)]
#[macro_export]
macro_rules! shared_struct {
    ($rust:ident as $name:ident { $($field:ident: $ty:literal),* $(,)? }) => {{
        // Names every field of the Rust struct: one left out does not compile.
        let _every_field = |v: $rust| {
            let $rust { $($field: _),* } = v;
        };
        $crate::SharedStruct {
            name: stringify!($name),
            rust: stringify!($rust),
            size: std::mem::size_of::<$rust>(),
            fields: vec![$($crate::SharedField {
                name: stringify!($field),
                wgsl_type: $ty,
                offset: std::mem::offset_of!($rust, $field),
                size: $crate::field_size(|s: &$rust| &s.$field),
            }),*],
        }
    }};
}

/// The constants and structs the host and the shaders share, as WGSL declarations: every module
/// starts with them, so each has one definition, on the Rust side. The structs are those of
/// [`shared_structs`]; the `*_DEFAULT_*` constants are the defaults of pipeline constants
/// (`override`s) that the host sets per pipeline.
#[doc(hidden)]
pub fn shared_wgsl() -> String {
    let gtao = screen_space::GtaoConstants::default();
    let vbao = screen_space::VbaoConstants::default();
    let u32s = [
        ("WORKGROUP", gpu::WORKGROUP),
        ("LIST_WORKGROUP", multires::LIST_WORKGROUP),
        ("MAX_LEVELS", settings::MAX_LEVELS),
        ("COVERED", multires::COVERED),
        ("VALID", multires::VALID),
        ("MARKED", multires::MARKED),
        ("DENOISE_TILE", denoise::TILE),
        ("TILE", voxelize::TILE),
        ("TRAVERSAL_EXACT", frame::TRAVERSAL_EXACT),
        ("TRAVERSAL_STEPS", frame::TRAVERSAL_STEPS),
        ("ESTIMATOR_AREA", frame::ESTIMATOR_AREA),
        ("ESTIMATOR_VISIBILITY", frame::ESTIMATOR_VISIBILITY),
        ("MAX_TRAVERSAL_CELLS", occlusion::MAX_TRAVERSAL_CELLS),
        ("DEPTH_FIT_BLOCK", depth_fit::BLOCK),
        ("HILBERT_WIDTH", sampling::HILBERT_WIDTH),
        ("SEED_STRIDE", sampling::SEED_STRIDE),
        ("MAX_WORLD_STEPS", world_grid::MAX_WORLD_STEPS),
        ("HANDOFF_WORDS", occlusion::HANDOFF_WORDS),
        ("COUNTER_TOTALS", counters::TOTALS),
        ("COUNTER_POINTS", counters::POINTS as u32),
        ("COUNTER_DIRECTIONS", counters::DIRECTIONS as u32),
        ("COUNTER_SCREEN_WORDS", counters::SCREEN_WORDS as u32),
        ("COUNTER_SCREEN_CELLS", counters::SCREEN_CELLS as u32),
        ("COUNTER_WORLD_VOXELS", counters::WORLD_VOXELS as u32),
        ("COUNTER_WORLD_WORDS", counters::WORLD_WORDS as u32),
        ("COUNTER_CUT_SHORT", counters::CUT_SHORT as u32),
        ("COUNTER_HANDED_OFF", counters::HANDED_OFF as u32),
        ("COUNTER_NEAR_FIELD_TEXELS", counters::NEAR_FIELD_TEXELS as u32),
        ("COUNTER_NEAR_FIELD_BLOCKED", counters::NEAR_FIELD_BLOCKED as u32),
        ("COUNTER_RESOLVE_READ", counters::RESOLVE_READ as u32),
        ("COUNTER_RESOLVE_WRITTEN", counters::RESOLVE_WRITTEN as u32),
        ("VOXEL_FRAGMENTS", counters::VOXEL_FRAGMENTS as u32),
        ("VOXEL_ATOMICS", counters::VOXEL_ATOMICS as u32),
        ("COUNTER_BUCKETS", counters::HISTOGRAM_BUCKETS),
        ("COUNTER_BUCKET_WORDS", counters::BUCKET_WORDS),
        ("SUBVOXELS", world_grid::SUBVOXELS as u32),
        ("BUILD_CHUNK", world_grid::BUILD_CHUNK),
        ("WORLD_BLOCK", world_grid::BLOCK),
        ("GTAO_DEFAULT_SLICES", gtao.slices),
        ("GTAO_DEFAULT_STEPS", gtao.steps),
        ("VBAO_DEFAULT_SLICES", vbao.slices),
        ("VBAO_DEFAULT_STEPS", vbao.steps),
    ];
    let f32s = [
        ("DEPTH_SUBSTEPS", voxelize::DEPTH_SUBSTEPS),
        ("VBAO_DEFAULT_THICKNESS", screen_space::VBAO_DEFAULT_THICKNESS),
        ("GOLDEN", sampling::GOLDEN),
        ("DEFAULT_COARSE_BLEND", multires::DEFAULT_COARSE_BLEND),
        ("GTAO_DEFAULT_RADIUS_MULTIPLIER", gtao.radius_multiplier),
        ("GTAO_DEFAULT_FALLOFF_RANGE", gtao.falloff_range),
        ("GTAO_DEFAULT_SAMPLE_DISTRIBUTION_POWER", gtao.sample_distribution_power),
        ("GTAO_DEFAULT_THIN_OCCLUDER_COMPENSATION", gtao.thin_occluder_compensation),
        ("GTAO_DEFAULT_FINAL_VALUE_POWER", gtao.final_value_power),
    ];
    let i32s = [("WORLD_HIT", occlusion::WORLD_HIT)];
    let vec2fs = [("R2", sampling::R2), ("GOLDEN_ROTATION", sampling::GOLDEN_ROTATION)];
    let mut out = String::from("// Shared with the host (lib.rs, shared_wgsl).\n");
    for (name, value) in u32s {
        out.push_str(&format!("const {name}: u32 = {value}u;\n"));
    }
    for (name, value) in i32s {
        out.push_str(&format!("const {name}: i32 = {value}i;\n"));
    }
    for (name, value) in f32s {
        out.push_str(&format!("const {name}: f32 = {};\n", wgsl_f32(value)));
    }
    for (name, value) in vec2fs {
        out.push_str(&format!("const {name}: vec2f = vec2f({}, {});\n", wgsl_f32(value.x), wgsl_f32(value.y)));
    }
    for s in shared_structs() {
        out.push_str(&s.wgsl());
    }
    out
}

/// A WGSL literal of exactly `value`: its f32 value written out in full, so that the shader's
/// conversion of the literal to f32 cannot round it elsewhere.
fn wgsl_f32(value: f32) -> String {
    format!("{:?}", f64::from(value))
}

/// The structs the host writes into buffers that the shaders declare (uniforms), each described
/// once, here: the WGSL declarations are generated from these ([`shared_wgsl`]), and
/// `tests/layouts.rs` checks every field's offset and size in WGSL against the Rust struct's.
#[doc(hidden)]
pub fn shared_structs() -> Vec<SharedStruct> {
    use frame::FrameUniforms;
    use multires::LevelUniforms;
    use pyramid::LevelUniform;
    use voxelize::LayerExtent;
    use world_grid::WorldBuildUniforms;
    vec![
        shared_struct!(FrameUniforms as Frame {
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
        }),
        shared_struct!(LevelUniforms as Level {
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
            _pad: "u32",
        }),
        shared_struct!(LevelUniform as PyramidLevel { level: "u32", mask_below: "u32", mask_level: "u32", _pad: "u32" }),
        shared_struct!(LayerExtent as LayerExtent { origin: "vec2u", size: "vec2u" }),
        shared_struct!(WorldBuildUniforms as WorldBuild {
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
        }),
    ]
}

/// A pass's WGSL source: the shared constants and structs ([`shared_wgsl`]), `shaders/common.wgsl`
/// (projection, bin math, voxel layout, sampling) and the pass's own file in `shaders/`, found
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

//! The renderer: what an engine calls. It records the paper's pipeline into an encoder,
//! G-buffer → voxelize → (curvature → refine) → occlusion → (upsample → gather) → (temporal) →
//! denoise.
//!
//! It has three parts, as an engine's renderer does: the pipelines (`pipelines.rs`), made once
//! per device; a view's targets (`targets.rs`, the public [`ViewTargets`]), its textures and
//! buffers with the bind groups over them, made for its size; and the frame (`record.rs`):
//! `prepare_frame` makes what a frame needs that those two lack and writes its constants, then
//! `record_frame` records every pass from them in the paper's order and changes neither.
//! Reading a frame's images back is `readback.rs`'s ([`readback`]).

mod pipelines;
#[cfg(feature = "testing")]
pub use pipelines::shader_sources;
mod readback;
mod record;
mod targets;
mod tools;

pub use targets::ViewTargets;
pub use tools::Tools;

pub(crate) use record::Shared;
pub use record::MAX_FOV_DEG;
pub(crate) use targets::Targets;

use crate::camera::View;
use crate::depth_fit::DepthFitPass;
use crate::error::{Error, Result};
use crate::frame::BinRange;
use crate::gbuffer::{DEPTH_VS_FORMAT, NORMAL_VS_FORMAT};
use crate::geometry::SceneGeometry;
use crate::gpu::{texture_2d, GpuContext};
use crate::occlusion::VISIBILITY_FORMAT;
use crate::settings::Method;
use crate::settings::{DepthRange, Settings};
use crate::timing::{GpuTimer, Stage, StageTimings};
pub use readback::LastFrame;

use record::{Job, Sequence};

/// The AO texture the frames of [`Renderer::encode`] write (see [`Renderer::ao_output`]).
pub struct AoOutput<'a> {
    pub texture: &'a wgpu::Texture,
    pub texture_view: &'a wgpu::TextureView,
    pub format: wgpu::TextureFormat,
}

/// A G-buffer the caller has drawn, to stand in for vsao's own G-buffer pass: `depth_vs` is
/// `R32Float` view depth (distance along the camera's forward axis, 0 on background) and
/// `normal_vs` is `Rgba16Float` view-space shading normals, both of the view's size with
/// `TEXTURE_BINDING` usage. `geometric_normal_vs`, where the caller has it, is each pixel's
/// triangle normal (turned towards the camera) in the same format: the occlusion pass takes the
/// triangle's plane for the boundary of the surface's solid, and counts the directions of the
/// shading normal's hemisphere that point below it as blocked (docs/estimator.md, "Below the
/// facet"); the traversal also takes each pixel's face from it (docs/estimator.md, "The faces").
/// Without it the shading normal stands in for all three: no direction is below it, where a
/// smooth mesh tilts it against its triangles the surface's own voxels may occlude, and a face
/// the traversal tests is that tilted plane.
/// It covers the view alone, so the frame has no guard band. The voxelization still draws the
/// frame's geometry.
#[derive(Clone, Copy)]
pub struct CallerGBuffer<'a> {
    pub depth_vs: &'a wgpu::Texture,
    pub normal_vs: &'a wgpu::Texture,
    pub geometric_normal_vs: Option<&'a wgpu::Texture>,
}

impl CallerGBuffer<'_> {
    /// Checks the textures' formats, sizes and usage against the view, and that no guard band is
    /// asked for.
    fn check(&self, view: &View, settings: &Settings) -> Result<()> {
        if let Some(g) = settings.guard_band.filter(|&g| g > 0.0) {
            return Err(Error::invalid(
                crate::error::Param::GuardBand,
                format!("{g}: a caller's G-buffer covers the view alone, with no guard band; set it to 0 or leave it to the rule"),
            ));
        }
        let geometric = self.geometric_normal_vs.map(|t| ("geometric_normal_vs", t, NORMAL_VS_FORMAT));
        let textures = [("depth_vs", self.depth_vs, DEPTH_VS_FORMAT), ("normal_vs", self.normal_vs, NORMAL_VS_FORMAT)];
        for (name, tex, format) in textures.into_iter().chain(geometric) {
            if tex.format() != format || (tex.width(), tex.height()) != (view.width, view.height) {
                return Err(Error::Setting(format!(
                    "G-buffer texture {name} is {:?} {}x{}; expected {format:?} {}x{}",
                    tex.format(),
                    tex.width(),
                    tex.height(),
                    view.width,
                    view.height
                )));
            }
            if !tex.usage().contains(wgpu::TextureUsages::TEXTURE_BINDING) {
                return Err(Error::Setting(format!("G-buffer texture {name} lacks TEXTURE_BINDING usage")));
            }
        }
        Ok(())
    }
}

/// What a frame renders: the geometry, from where, with which settings and method, and the
/// caller's G-buffer where it drew one.
#[derive(Clone, Copy)]
pub struct FrameInput<'a> {
    pub geometry: &'a SceneGeometry,
    pub view: &'a View,
    pub settings: &'a Settings,
    pub method: Method,
    pub gbuffer: Option<CallerGBuffer<'a>>,
    /// The frame's index in the caller's sequence of frames: each moves every pixel's sample
    /// pattern on (see [`with_frame_index`](FrameInput::with_frame_index)). 0 by default.
    pub frame_index: u32,
    /// The view of the sequence's last frame, for the history ([`Settings::history`]); `None`
    /// takes the view the history's last frame was rendered with.
    pub previous_view: Option<&'a View>,
    /// Each pixel's motion on screen since the last frame, for objects that move (see
    /// [`with_motion_vectors`](FrameInput::with_motion_vectors)).
    pub motion_vectors: Option<&'a wgpu::Texture>,
    /// The history is dropped before this frame: a camera cut, or a reset on demand.
    pub camera_cut: bool,
    /// World-space boxes where the geometry changed since the last frame (see
    /// [`with_changed_regions`](FrameInput::with_changed_regions)).
    pub changed_regions: &'a [crate::scene::Bounds],
}

impl<'a> FrameInput<'a> {
    /// A frame over vsao's own G-buffer.
    pub fn new(geometry: &'a SceneGeometry, view: &'a View, settings: &'a Settings, method: Method) -> FrameInput<'a> {
        FrameInput {
            geometry,
            view,
            settings,
            method,
            gbuffer: None,
            frame_index: 0,
            previous_view: None,
            motion_vectors: None,
            camera_cut: false,
            changed_regions: &[],
        }
    }

    /// The frame as frame `index` of a sequence: every pixel's directions are those of the
    /// pattern `index` steps along the sample sequence (cycling every 64 frames), so that
    /// successive frames sample other directions and their average converges, as an engine's
    /// temporal filter expects. Frame 0 is the still image; a fixed seed and index give the same
    /// image.
    pub fn with_frame_index(self, index: u32) -> FrameInput<'a> {
        FrameInput { frame_index: index, ..self }
    }

    /// The view the sequence's last frame was rendered from, where the caller keeps it (the
    /// history otherwise keeps its own): with [`Settings::history`] above 0, each pixel finds its
    /// surface in the last frame by this view and the frame's own.
    pub fn with_previous_view(self, previous: &'a View) -> FrameInput<'a> {
        FrameInput { previous_view: Some(previous), ..self }
    }

    /// Motion vectors for objects that move: an `Rg16Float` texture of the view's size with
    /// `TEXTURE_BINDING` usage, each pixel's position on screen minus its position in the last
    /// frame, in UV units (x right, y down), as Bevy's and Unreal's prepasses write them. They
    /// replace the two views' reprojection of the history.
    pub fn with_motion_vectors(self, motion: &'a wgpu::Texture) -> FrameInput<'a> {
        FrameInput { motion_vectors: Some(motion), ..self }
    }

    /// Where the geometry changed since the last frame, in world space: each box encloses a
    /// mesh that moved (where it was and where it is), came or went. A surface within the radius
    /// of one may see its AO change though the surface itself did not move, which no test of the
    /// surface finds: its history is dropped, as at a disocclusion, so that a contact shadow
    /// follows its mesh at once. More than 8 boxes are merged into the eighth's.
    pub fn with_changed_regions(self, changed: &'a [crate::scene::Bounds]) -> FrameInput<'a> {
        FrameInput { changed_regions: changed, ..self }
    }

    /// Drops the view's history before this frame (a camera cut, a teleport, a reset on
    /// demand): the frame is the single-frame image of its index.
    pub fn with_camera_cut(self) -> FrameInput<'a> {
        FrameInput { camera_cut: true, ..self }
    }

    /// The same frame over the caller's G-buffer (see [`CallerGBuffer`]), without geometric normals.
    pub fn with_gbuffer(self, depth_vs: &'a wgpu::Texture, normal_vs: &'a wgpu::Texture) -> FrameInput<'a> {
        FrameInput { gbuffer: Some(CallerGBuffer { depth_vs, normal_vs, geometric_normal_vs: None }), ..self }
    }

    /// The same frame over the caller's G-buffer with its geometric (triangle) normals, as vsao's
    /// own G-buffer pass draws them (see [`CallerGBuffer`]).
    pub fn with_gbuffer_and_geometric_normals(
        self,
        depth_vs: &'a wgpu::Texture,
        normal_vs: &'a wgpu::Texture,
        geometric_normal_vs: &'a wgpu::Texture,
    ) -> FrameInput<'a> {
        FrameInput { gbuffer: Some(CallerGBuffer { depth_vs, normal_vs, geometric_normal_vs: Some(geometric_normal_vs) }), ..self }
    }

    fn job(&self) -> Job<'a> {
        let FrameInput {
            geometry,
            view,
            settings,
            method,
            gbuffer,
            frame_index,
            previous_view,
            motion_vectors,
            camera_cut,
            changed_regions,
        } = *self;
        let sequence = Sequence { frame_index, previous_view, motion_vectors, camera_cut, changed_regions };
        Job { geometry, view, settings, method: Some(method), gbuffer, sequence }
    }
}

/// What one frame measured.
#[derive(Clone, Debug)]
pub struct FrameStats {
    pub range: BinRange,
    pub depth_range: DepthRange,
    /// The guard band the frame took, a fraction of the image on each side (see
    /// [`Renderer::guard_band`]).
    pub guard_band: f32,
    /// Per-stage GPU times from timestamp queries.
    pub timings: StageTimings,
    /// In benchmarks ([`crate::bench`]), where each stage is submitted on its own: each stage's
    /// wall-clock time on the CPU, from recording to the end of the wait for it; stages that did
    /// not run are 0.
    pub stage_wall_ms: Option<std::collections::BTreeMap<Stage, f64>>,
    /// How the geometry was voxelized: closed and open components, parity layers, and whether the
    /// layers were united (see `voxelize`).
    pub voxels: VoxelStats,
    /// The world grid the traversal continued in, and its build (see `world_grid`).
    pub world_grid: Option<crate::world_grid::WorldGridStats>,
}

/// What the voxelization did with the geometry's components.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VoxelStats {
    pub components: crate::scene::ComponentCounts,
    /// Parity layers (pairwise disjoint bounding boxes within a layer).
    pub layers: usize,
    /// The layers were voxelized apart and united; `false` where they were one parity layer (a
    /// grid in more slabs than the device can bind twice in one stage) or there was one layer.
    pub united: bool,
    /// More layers were needed than [`crate::voxelize::MAX_UNION_LAYERS`].
    pub capped: bool,
}

/// Nearest a fitted bin range may start, as a fraction of the far distance: in front of the
/// camera, but not at it, where the view frustum has no width.
const MIN_BIN_NEAR: f32 = 1e-4;

/// Storage buffers the multiresolution occlusion pass binds beside the grid's slabs: the column
/// pyramid (when it has a buffer of its own), the world grid, the work counters, the
/// multiresolution buffer, its lists and their lengths. It binds the most of any stage; a grid of `s` slabs needs `s` + this
/// many.
pub const STORAGE_BUFFERS_BESIDE_SLABS: u32 = 6;
/// Storage buffers a shader stage must allow: one slab and the rest. WebGPU's default
/// (`wgpu::Limits::default()`), 8, holds grids of up to 2 slabs: 2 × 128 MiB.
pub const REQUIRED_STORAGE_BUFFERS: u32 = 1 + STORAGE_BUFFERS_BESIDE_SLABS;

/// Most passes one frame records, for the timer.
const MAX_PASSES: u32 = 96;

/// Renders frames of VSAO and the baselines on one device.
///
/// An engine makes one per device ([`Renderer::new`]), records a frame a view into its own
/// encoder ([`Renderer::encode`], or [`Renderer::encode_view`] for views of its own keeping) and
/// binds [`Renderer::ao_output`] in a pass of its own. Tools render and wait
/// ([`Renderer::render`]) and read the frame back ([`Renderer::last_frame`]).
pub struct Renderer {
    pub(crate) shared: Shared,
    /// The view that [`Renderer::encode`] and [`Renderer::render`] render into.
    pub(crate) own: ViewTargets,
    /// Whether [`Renderer::encode`] times its stages.
    frame_timing: bool,
}

impl Renderer {
    /// A renderer on `ctx`'s device: its pipelines are made now, a view's targets on its first
    /// frame. Refuses a device with fewer than [`REQUIRED_STORAGE_BUFFERS`] storage buffers a
    /// stage, naming the limit.
    pub fn new(ctx: GpuContext) -> Result<Renderer> {
        let storage = ctx.device.limits().max_storage_buffers_per_shader_stage;
        if storage < REQUIRED_STORAGE_BUFFERS {
            return Err(Error::Unsupported {
                adapter: ctx.adapter_label(),
                missing: format!("{REQUIRED_STORAGE_BUFFERS} storage buffers per shader stage (the device allows {storage})"),
            });
        }
        let pipelines = pipelines::Pipelines::new(&ctx)?;
        let timer = GpuTimer::new(&ctx, MAX_PASSES);
        let max_dispatch_groups = ctx.device.limits().max_compute_workgroups_per_dimension;
        let debug_groups = ctx.adapter_info.device_type != wgpu::DeviceType::Cpu;
        let shared = Shared {
            ctx,
            pipelines,
            timer,
            serialize_stages: false,
            single_binding_bytes: crate::voxelize::SINGLE_BINDING_BYTES,
            max_dispatch_groups,
            shade_guard_band: false,
            counters: None,
            debug_groups,
            world_grids: Default::default(),
        };
        Ok(Renderer { shared, own: ViewTargets::default(), frame_timing: false })
    }

    /// The device and queue the renderer records on.
    pub fn context(&self) -> &GpuContext {
        &self.shared.ctx
    }

    /// Records a whole frame into the caller's `encoder`, in the paper's order, and returns:
    /// nothing is submitted and nothing waited for. The AO is then in [`Renderer::ao_output`]
    /// once the caller has submitted the encoder. Resources are made on the first frame and when
    /// the size, bins or levels change, and reused otherwise.
    ///
    /// The frame's constants are written with `Queue::write_buffer`, which takes effect at the
    /// next submission: submit each frame's encoder before recording the next frame. Per-stage
    /// times, with [`Renderer::set_frame_timing`], arrive a few frames later through
    /// [`Renderer::frame_timings`].
    pub fn encode(&mut self, encoder: &mut wgpu::CommandEncoder, frame: &FrameInput) -> Result<()> {
        let timed = self.frame_timing;
        encode_into(&mut self.shared, &mut self.own, encoder, frame, timed)
    }

    /// Records a frame for another view, `targets`, into `encoder`, as [`Renderer::encode`] does
    /// for the renderer's own: the pipelines are shared, the targets and the AO output
    /// (`targets.ao_output()`) are the view's. Frames of other views are not timed:
    /// [`Renderer::frame_timings`] stays the renderer's own view's. Several views may be recorded
    /// into one encoder; each writes its constants into its own targets.
    pub fn encode_view(&mut self, targets: &mut ViewTargets, encoder: &mut wgpu::CommandEncoder, frame: &FrameInput) -> Result<()> {
        // The timer's ring takes a frame as submitted once the next is recorded, which frames of
        // several views in one encoder are not: only the own view's frames are timed.
        encode_into(&mut self.shared, targets, encoder, frame, false)
    }

    /// The AO of the frames [`Renderer::encode`] records, to bind in the caller's own passes:
    /// visibility in [0, 1] (1 on background), one texel per pixel of the requested view, with
    /// `TEXTURE_BINDING` usage. `None` before the first frame.
    pub fn ao_output(&self) -> Option<AoOutput<'_>> {
        self.own.ao_output()
    }

    /// Times the stages of the frames [`Renderer::encode`] records, where the device has
    /// timestamp queries; off by default.
    pub fn set_frame_timing(&mut self, on: bool) {
        self.frame_timing = on;
    }

    /// Per-stage GPU times of the most recent recorded frame whose timestamps have come back,
    /// a few frames behind, without waiting; `None` until one has (or with timing off).
    pub fn frame_timings(&mut self) -> Option<StageTimings> {
        self.shared.timer.latest(&self.shared.ctx).cloned()
    }

    /// Renders one frame, submits it and waits for it: the path of the CLI, the tests and the
    /// benchmarks, which read the frame back through [`Renderer::last_frame`].
    pub fn render(&mut self, frame: &FrameInput) -> Result<FrameStats> {
        self.render_job(&frame.job())
    }

    /// The last frame of the renderer's own view, to read back.
    pub fn last_frame(&self) -> LastFrame<'_> {
        LastFrame::of_view(self, &self.own)
    }

    /// The guard band a frame of `method` takes: `settings.guard_band` where it is set, else none
    /// where the frame continues its traversal in the world grid (vsao and vsao-full with the
    /// exact traversal and [`Settings::world_grid`]), else the rule of
    /// [`crate::settings::auto_guard_band`], narrowed step by step to the widest band whose
    /// widened frame this device can hold (down to none, where the image alone is then checked).
    /// The screen-space baselines keep the rule's band: it is their only view of what lies off
    /// screen.
    pub fn guard_band(&self, view: &View, bounds: &crate::scene::Bounds, settings: &Settings, method: Method) -> f32 {
        self.shared.guard_band(view, bounds, settings, Some(method))
    }

    /// Builds `geometry`'s world grid for `settings` now, even if one of the same layout is built:
    /// for a caller whose geometry's contents changed in the same buffers (an engine's dynamic
    /// objects). Frames otherwise build it on their own when the geometry or the voxel size is new,
    /// and never again per frame. Returns what the build did.
    pub fn update_world_grid(&mut self, geometry: &SceneGeometry, settings: &Settings) -> Result<crate::world_grid::WorldGridStats> {
        settings.validate()?;
        let shared = &mut self.shared;
        shared.world_grids.forget(geometry);
        Ok(shared.world_grids.get(&shared.ctx, &shared.pipelines, geometry, settings)?.stats.clone())
    }

    /// What tools ask of the renderer beyond an engine's frames: a voxelization alone, the work
    /// counters, the size check.
    pub fn tools(&mut self) -> Tools<'_> {
        Tools { renderer: self }
    }

    /// Records `job` into an encoder of its own, submits it and waits for it.
    pub(crate) fn render_job(&mut self, job: &Job) -> Result<FrameStats> {
        render_job_in(&mut self.shared, &mut self.own, job)
    }

    /// As [`Renderer::render`], into the view `targets` (benchmarks: a baseline's frames beside
    /// the renderer's own view's history).
    pub(crate) fn render_view(&mut self, targets: &mut ViewTargets, frame: &FrameInput) -> Result<FrameStats> {
        render_job_in(&mut self.shared, targets, &frame.job())
    }
}

/// Records `job` into `vt` with an encoder of its own, submits it and waits for it.
fn render_job_in(shared: &mut Shared, vt: &mut ViewTargets, job: &Job) -> Result<FrameStats> {
    shared.timer.set_enabled(true);
    let mut encoder = shared.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("vsao_frame") });
    let prepared = shared.prepare_frame(vt, &mut encoder, job)?;
    shared.timer.resolve(&mut encoder);
    let ctx = &shared.ctx;
    ctx.scoped("recording the frame", || ctx.queue.submit([encoder.finish()]))?;
    ctx.wait()?;
    let timings = shared.timer.read(ctx)?;
    let t = vt.sized.as_mut().expect("the frame made its targets");
    let mut range = prepared.range;
    if prepared.fit_view {
        range = DepthFitPass::read(ctx, prepared.caller_fit.as_ref().unwrap_or(&t.depth_fit))?;
        t.grid.range = range;
    }
    let plan = &job.geometry.voxel.plan;
    let voxels = VoxelStats {
        components: plan.counts,
        layers: plan.layers.len(),
        united: plan.needs_scratch() && t.union_scratch.is_some(),
        capped: plan.capped,
    };
    Ok(FrameStats {
        range,
        depth_range: job.settings.depth_range,
        guard_band: prepared.guard_band,
        timings,
        stage_wall_ms: shared.serialize_stages.then_some(prepared.wall),
        voxels,
        world_grid: prepared.world_grid,
    })
}

/// Records `frame` into `vt` and `encoder` and copies its image into `vt`'s AO output.
fn encode_into(
    shared: &mut Shared,
    vt: &mut ViewTargets,
    encoder: &mut wgpu::CommandEncoder,
    frame: &FrameInput,
    timed: bool,
) -> Result<()> {
    shared.timer.set_enabled(timed);
    shared.prepare_frame(vt, encoder, &frame.job())?;
    let crop = vt.crop;
    let ctx = &shared.ctx;
    if vt.output.as_ref().is_none_or(|(t, _)| (t.width(), t.height()) != (crop.width, crop.height)) {
        let texture = ctx.scoped("allocating the AO output", || {
            texture_2d(
                ctx,
                "vsao_ao_output",
                crop.width,
                crop.height,
                VISIBILITY_FORMAT,
                wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
            )
        })?;
        let texture_view = texture.create_view(&Default::default());
        vt.output = Some((texture, texture_view));
    }
    let (output, _) = vt.output.as_ref().expect("just made");
    let t = vt.sized.as_ref().expect("the frame made its targets");
    encoder.copy_texture_to_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &t.visibility,
            mip_level: 0,
            origin: wgpu::Origin3d { x: crop.x, y: crop.y, z: 0 },
            aspect: wgpu::TextureAspect::All,
        },
        output.as_image_copy(),
        wgpu::Extent3d { width: crop.width, height: crop.height, depth_or_array_layers: 1 },
    );
    if timed {
        shared.timer.copy_for_later(ctx, encoder);
    }
    Ok(())
}

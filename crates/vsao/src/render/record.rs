//! A frame, in two steps: [`Shared::prepare_frame`] makes what the frame needs and writes its
//! constants; [`record_frame`] records its passes in the paper's order and changes nothing.

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::camera::View;
use crate::depth_fit::DepthFitTargets;
use crate::error::{Error, Param, Result};
use crate::frame::{frame_uniforms, BinRange};
use crate::geometry::SceneGeometry;
use crate::gpu::GpuContext;
use crate::multires::{LevelBindings, MultiresTargets};
use crate::occlusion::Variant;
use crate::settings::{DepthRange, Settings, Traversal};
use crate::temporal::{frame_samples, temporal_uniforms, History, HistoryGroups, Seen, MOTION_FORMAT};
use crate::timing::{GpuTimer, Stage};
use crate::voxelize::{GridShape, VoxelLayout, VoxelizeTargets};
use crate::world_grid::{WorldGrid, WorldGridLayout, WorldGridPass, WorldGridStats};

use super::pipelines::Pipelines;
use super::targets::{Crop, Targets, ViewTargets};
use super::{CallerGBuffer, Method, MIN_BIN_NEAR, STORAGE_BUFFERS_BESIDE_SLABS};

/// What every view of a renderer shares: the device, the pipelines, the timer, and the knobs
/// that change how (never what) a frame is recorded.
pub(crate) struct Shared {
    pub ctx: GpuContext,
    pub pipelines: Pipelines,
    pub timer: GpuTimer,
    /// Submit each stage on its own and wait for it (benchmarks, [`crate::bench`]): on one
    /// submission a CPU adapter's later stages can run inside an earlier one's timestamps.
    pub serialize_stages: bool,
    /// The largest voxel grid kept in one buffer (see [`crate::voxelize`]).
    pub single_binding_bytes: u64,
    /// Most workgroups of an indirect dispatch along one dimension (the device's limit, unless a
    /// test lowers it).
    pub max_dispatch_groups: u32,
    /// Compute AO in the whole guard band too, not only the image and the denoiser's margin.
    pub shade_guard_band: bool,
    /// The work counters' buffer and the voxelization's counting pass's group over it, while they
    /// are on ([`crate::render::Tools::set_counters`]).
    pub counters: Option<(wgpu::Buffer, wgpu::BindGroup)>,
    /// Record each stage as a debug group named for it, so that a GPU capture (RenderDoc, Xcode)
    /// shows the frame stage by stage: on GPUs. A CPU adapter has no capture tool, and Mesa's
    /// lavapipe (22.3) crashes on debug labels.
    pub debug_groups: bool,
    /// The world grids built last, for the geometries that asked for them, newest last.
    pub world_grids: WorldGrids,
}

/// Geometries whose world grid a renderer keeps (a caller that alternates between a few scenes,
/// as Python's bindings do, builds each grid once).
const KEPT_WORLD_GRIDS: usize = 4;

/// A renderer's world grids, each with the [`SceneGeometry::id`] it was built for, newest last.
#[derive(Default)]
pub(crate) struct WorldGrids(Vec<(u64, Arc<WorldGrid>)>);

impl WorldGrids {
    /// The grid of `geometry` for `settings`: the one built last for it, if its layout is the one
    /// the settings ask for, else a new build (which then replaces it).
    pub fn get(
        &mut self,
        ctx: &GpuContext,
        pipelines: &Pipelines,
        geometry: &SceneGeometry,
        settings: &Settings,
    ) -> Result<Arc<WorldGrid>> {
        let layout = WorldGridLayout::for_scene(&geometry.bounds, settings.radius, settings.world_voxel)?;
        let kept = self.0.iter().position(|(id, _)| *id == geometry.id);
        let grid = match kept.map(|i| self.0.remove(i)) {
            Some((_, grid)) if grid.layout == layout => grid,
            _ => {
                let pass = pipelines.world_grid.get_or_init(|| WorldGridPass::new(ctx));
                Arc::new(pass.build(ctx, geometry, layout)?)
            }
        };
        if self.0.len() == KEPT_WORLD_GRIDS {
            self.0.remove(0);
        }
        self.0.push((geometry.id, grid.clone()));
        Ok(grid)
    }

    /// Forgets `geometry`'s grid, so that the next frame builds it anew.
    pub fn forget(&mut self, geometry: &SceneGeometry) {
        self.0.retain(|(id, _)| *id != geometry.id);
    }
}

/// What one frame is: the geometry, the view, the settings, the method (`None`: the G-buffer
/// and the voxelization only), the caller's G-buffer, if it drew one, and its place in the
/// caller's sequence of frames.
#[derive(Clone, Copy)]
pub(crate) struct Job<'a> {
    pub geometry: &'a SceneGeometry,
    pub view: &'a View,
    pub settings: &'a Settings,
    pub method: Option<Method>,
    pub gbuffer: Option<CallerGBuffer<'a>>,
    pub sequence: Sequence<'a>,
}

/// A frame's place in the caller's sequence (see [`crate::FrameInput`]): its index (its sample
/// pattern, `frame::pattern_seed`) and what the history needs.
#[derive(Clone, Copy, Default)]
pub(crate) struct Sequence<'a> {
    pub frame_index: u32,
    pub previous_view: Option<&'a View>,
    pub motion_vectors: Option<&'a wgpu::Texture>,
    pub camera_cut: bool,
    pub changed_regions: &'a [crate::scene::Bounds],
}

/// What preparing a frame leaves for the caller that submits it.
pub(crate) struct Prepared {
    /// The bin range set on the CPU; with `fit_view`, the GPU replaces it with the view's fit.
    pub range: BinRange,
    pub fit_view: bool,
    /// The fit's targets over a caller's G-buffer.
    pub caller_fit: Option<DepthFitTargets>,
    /// With serialized stages, each stage's wall-clock time.
    pub wall: BTreeMap<Stage, f64>,
    /// The guard band the frame took (see [`crate::Renderer::guard_band`]).
    pub guard_band: f32,
    /// The world grid the frame continued its traversal in.
    pub world_grid: Option<WorldGridStats>,
}

impl Shared {
    /// Most slabs a grid may be split into on this device: a stage binds the slabs and
    /// [`STORAGE_BUFFERS_BESIDE_SLABS`] more.
    fn max_slabs(&self) -> u32 {
        let storage = self.ctx.device.limits().max_storage_buffers_per_shader_stage;
        storage.saturating_sub(STORAGE_BUFFERS_BESIDE_SLABS).clamp(1, crate::voxelize::MAX_SLABS)
    }

    /// The grid's layout for an image size and bin count on this device.
    pub fn voxel_layout(&self, width: u32, height: u32, bins: u32) -> VoxelLayout {
        VoxelLayout::with_single_binding(width, height, bins, self.single_binding_bytes, self.max_slabs())
    }

    /// See [`crate::render::Tools::check_size`].
    pub fn check_size(&self, width: u32, height: u32, bins: u32, levels: u32) -> Result<()> {
        let limits = self.ctx.device.limits();
        if width == 0 || height == 0 {
            return Err(Error::invalid(Param::Size, format!("{width}x{height}: width and height must be at least 1")));
        }
        let max = limits.max_texture_dimension_2d;
        if width > max || height > max {
            return Err(Error::invalid(Param::Size, format!("{width}x{height}: the adapter allows at most {max} pixels a side")));
        }
        let layout = self.voxel_layout(width, height, bins);
        let slab_limit = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        if layout.slab_bytes() > slab_limit {
            return Err(Error::invalid(Param::Size, format!("{width}x{height} with {bins} bins needs voxel slabs of {} MiB (grid {} MiB in {} slabs, the most one stage of this device can bind), over the adapter's {} MiB storage binding limit",
                layout.slab_bytes() >> 20,
                layout.total_bytes() >> 20,
                layout.slabs,
                slab_limit >> 20
            )));
        }
        let multires = crate::multires::MultiresLayout::new(width, height, levels).texels as u64 * crate::multires::TEXEL_BYTES;
        if multires > slab_limit {
            return Err(Error::invalid(Param::Size, format!("{width}x{height} with {levels} levels needs a multiresolution buffer of {} MiB, over the adapter's {} MiB storage binding limit",
                multires >> 20,
                slab_limit >> 20
            )));
        }
        let pyramid_layout = crate::pyramid::PyramidLayout::new(width, height, bins);
        if pyramid_layout.mask_words * 4 > slab_limit {
            return Err(Error::invalid(
                Param::Size,
                format!(
                    "{width}x{height} needs word masks of {} MiB, over the adapter's {} MiB storage binding limit",
                    (pyramid_layout.mask_words * 4) >> 20,
                    slab_limit >> 20
                ),
            ));
        }
        let pyramid = pyramid_layout.bytes();
        if pyramid > slab_limit {
            return Err(Error::invalid(
                Param::Size,
                format!(
                    "{width}x{height} with {bins} bins needs a column pyramid of {} MiB, over the adapter's {} MiB storage binding limit",
                    pyramid >> 20,
                    slab_limit >> 20
                ),
            ));
        }
        Ok(())
    }

    /// See [`crate::Renderer::guard_band`].
    pub fn guard_band(&self, view: &View, bounds: &crate::scene::Bounds, settings: &Settings, method: Option<Method>) -> f32 {
        if let Some(g) = settings.guard_band {
            return g;
        }
        // With the world grid, what lies off screen occludes through it: no band (measured in
        // docs/world-grid.md, "The guard band re-derived"). The G-buffer and voxels alone
        // (`method` None) take the band of the vsao frame they are for.
        if method.unwrap_or(Method::Vsao).uses_world_grid(settings) {
            return 0.0;
        }
        let mut band = crate::settings::auto_guard_band(view, bounds, settings.radius);
        while band > 0.0 {
            let (wide, _) = view.with_guard_band(band);
            if self.check_size(wide.width, wide.height, settings.bins, settings.levels).is_ok() && widest_fov_deg(&wide) <= MAX_FOV_DEG {
                break;
            }
            band = (band - crate::settings::AUTO_GUARD_BAND_STEP).max(0.0);
        }
        band
    }

    /// Makes `vt`'s targets for this size, bins and levels unless its last frame's are.
    fn ensure_targets(&mut self, vt: &mut ViewTargets, (width, height): (u32, u32), settings: &Settings, range: BinRange) -> Result<()> {
        let (bins, levels) = (settings.bins, settings.levels);
        let ctx = &self.ctx;
        let layout = self.voxel_layout(width, height, bins);
        // The pyramid shares the grid's buffer when both fit one binding.
        let pyramid_bytes = crate::pyramid::PyramidLayout::new(width, height, bins).bytes();
        let limits = ctx.device.limits();
        let binding = self.single_binding_bytes.min(limits.max_storage_buffer_binding_size).min(limits.max_buffer_size);
        let shape = GridShape { slabs: layout.slabs, pyramid_in_grid: layout.slabs == 1 && layout.slab_bytes() + pyramid_bytes <= binding };
        if let Some(t) = &mut vt.sized {
            if (t.width, t.height, t.bins, t.shape) == (width, height, bins, shape) {
                // A change of levels remakes only the multiresolution buffer, not the grid.
                if t.multires.layout.levels() != levels {
                    let p = &self.pipelines;
                    t.multires = ctx.scoped("allocating the multiresolution buffer", || {
                        let (level_layout, occlusion_layout) = (&p.multires.level_layout, &p.grid(shape).occlusion.level_layout);
                        MultiresTargets::new(ctx, level_layout, occlusion_layout, (width, height), levels, &t.denoise_tiles)
                    })?;
                }
                return Ok(());
            }
        }
        vt.sized = None;
        self.pipelines.add_grid(ctx, shape)?;
        vt.sized = Some(Targets::new(ctx, &self.pipelines, layout, shape, levels, range)?);
        Ok(())
    }

    /// Makes what the frame needs that `vt` and the pipelines lack, writes its constants with the
    /// queue (they take effect at the submission, ahead of every command recorded after them),
    /// and records its passes into `encoder`. With `serialize_stages`, each stage is submitted
    /// and waited for before the next, and its wall-clock time kept.
    pub fn prepare_frame(&mut self, vt: &mut ViewTargets, encoder: &mut wgpu::CommandEncoder, job: &Job) -> Result<Prepared> {
        let Job { geometry, view, settings, method, gbuffer, sequence } = *job;
        settings.validate()?;
        // Geometry the world grid cannot read takes the guard band instead.
        let without_grid;
        let max_binding = self.ctx.device.limits().max_storage_buffer_binding_size;
        let settings = if settings.world_grid && !geometry.world_grid_readable(max_binding) {
            without_grid = Settings { world_grid: false, ..*settings };
            &without_grid
        } else {
            settings
        };
        view.camera.validate()?;
        if let Some(g) = gbuffer {
            g.check(view, settings)?;
        }
        // The G-buffer and the voxels cover the guard-banded view, AO only the requested one and
        // the denoiser's margin (FrameUniforms::with_active_image); read-backs crop to it.
        let band = if gbuffer.is_some() { 0.0 } else { self.guard_band(view, &geometry.bounds, settings, method) };
        let (wide, (mx, my)) = view.with_guard_band(band);
        let (asked_width, asked_height) = (view.width, view.height);
        let view = &wide;
        self.check_size(view.width, view.height, settings.bins, settings.levels).map_err(|e| match e {
            Error::Invalid { param, message } if (mx, my) != (0, 0) => Error::invalid(
                param,
                format!(
                    "{message} (the {asked_width}x{asked_height} image widened by a guard band of {band}; a smaller band or size fits)"
                ),
            ),
            e => e,
        })?;
        check_fov(job.view, view, band)?;
        let unclipped_near = self.pipelines.unclipped_near();
        // The view fit starts from the scene's, which bounds it (see crate::depth_fit).
        let cpu_mode = if settings.depth_range == DepthRange::FitView { DepthRange::FitScene } else { settings.depth_range };
        let range = bin_range(view, &geometry.bounds, cpu_mode, unclipped_near);
        let voxels = method.is_none_or(|m| m.uses_voxels());
        let fit_view = settings.depth_range == DepthRange::FitView && voxels;

        // What the frame needs and no frame has made: pipelines, targets, bind groups.
        self.ensure_targets(vt, (view.width, view.height), settings, range)?;
        vt.crop = Crop { x: mx, y: my, width: view.width - 2 * mx, height: view.height - 2 * my };
        let ctx = &self.ctx;
        let shape = vt.sized.as_ref().expect("targets were just made").shape;
        let variant = Variant { counters: self.counters.is_some(), ..Variant::of(settings) };
        self.pipelines.prepare(ctx, shape, geometry, method, settings, variant)?;
        if method.is_some_and(|m| m.uses_voxels()) {
            vt.variant = variant;
        }
        vt.caller_depth = gbuffer.map(|g| g.depth_vs.clone());
        let t = vt.sized.as_mut().expect("targets were just made");
        t.prepare(ctx, &self.pipelines, geometry, method, gbuffer)?;

        // The world grid, built when the geometry or the voxel size is new.
        let uses_grid = method.is_some_and(|m| m.uses_world_grid(settings));
        let world = if uses_grid { Some(self.world_grids.get(ctx, &self.pipelines, geometry, settings)?) } else { None };
        let counters = self.counters.as_ref().map_or(&self.pipelines.no_counters, |(b, _)| b);
        t.bind_world_grid(ctx, &self.pipelines, world.as_ref().map_or(&self.pipelines.no_world_grid, |w| &w.buffer), counters);
        if let Some((c, _)) = &self.counters {
            encoder.clear_buffer(c, 0, None);
        }

        // The history, and the directions the frame takes: a frame that starts one (the first,
        // after a cut or a reset) takes at least the still image's (`temporal`).
        let seen = method.filter(|_| settings.history > 0).map(|method| Seen {
            view: *view,
            settings: *settings,
            method,
            caller: gbuffer.is_some(),
        });
        let (temporal, shaded) = match seen {
            Some(seen) => {
                let (group, samples) =
                    prepare_history(ctx, &self.pipelines, t, seen, &sequence, (band, self.max_dispatch_groups), gbuffer)?;
                (Some(group), Settings { samples, ..*settings })
            }
            None => {
                t.history = None;
                (None, *settings)
            }
        };

        t.grid.range = range;
        let (layout, pyramid) = (&t.grid.layout, &t.pyramid.layout);
        let mut uniforms = frame_uniforms(view, range, &shaded, layout, pyramid, t.pyramid.base, sequence.frame_index);
        if let Some(w) = &world {
            uniforms = uniforms.with_world_grid(&w.layout, view);
        }
        if !self.shade_guard_band {
            let c = vt.crop;
            uniforms = uniforms.with_active_image(c.x, c.y, c.width, c.height);
        }
        ctx.queue.write_buffer(&t.frame_buffer, 0, bytemuck::bytes_of(&uniforms));
        t.uniforms = uniforms;
        t.world_layout = world.as_ref().map(|w| w.layout);
        if fit_view {
            let cam = view.camera;
            let nearest = if unclipped_near { MIN_BIN_NEAR * cam.far } else { cam.near };
            t.depth_fit(gbuffer.is_some()).start(ctx, nearest, cam.far);
        }
        if let (true, Some(scratch)) = (voxels, &mut t.union_scratch) {
            scratch.write_extents(ctx, &geometry.voxel.plan, view);
        }
        if method == Some(Method::Vsao) {
            t.multires.write_uniforms(ctx, &shaded, self.max_dispatch_groups);
        }

        self.timer.reset();
        let mut wall: BTreeMap<Stage, f64> = Stage::ALL.iter().map(|&s| (s, 0.0)).collect();
        let mut since = std::time::Instant::now();
        let serialize = self.serialize_stages;
        let mut cut = |encoder: &mut wgpu::CommandEncoder, stage: Stage| -> Result<()> {
            if serialize {
                let done = std::mem::replace(encoder, ctx.device.create_command_encoder(&Default::default()));
                ctx.scoped("recording the frame", || ctx.queue.submit([done.finish()]))?;
                ctx.wait()?;
                let now = std::time::Instant::now();
                *wall.get_mut(&stage).expect("every stage is counted") += (now - since).as_secs_f64() * 1e3;
                since = now;
            }
            Ok(())
        };
        let counters = self.counters.as_ref().map(|(_, g)| g);
        let temporal = temporal.as_ref();
        let frame = Frame { geometry, settings, method, variant, caller: gbuffer.is_some(), fit_view, counters, temporal };
        let mut recorder = Recorder { encoder, debug_groups: self.debug_groups, timer: &mut self.timer, cut: &mut cut };
        record_frame(&self.pipelines, t, &frame, &mut recorder)?;
        if let (Some(history), Some(seen)) = (t.history.as_mut(), seen) {
            history.last = 1 - history.last;
            history.seen = Some(seen);
        }
        let caller_fit = (fit_view && gbuffer.is_some()).then(|| t.depth_fit(true).clone());
        let world_grid = world.map(|w| w.stats.clone());
        Ok(Prepared { range, fit_view, caller_fit, wall, guard_band: band, world_grid })
    }
}

/// Makes `t`'s history unless it has one, writes the temporal stage's constants for a frame seen
/// as `now`, and returns the stage's and the denoiser's bind groups and the directions the frame
/// takes. The caller's previous view takes the frame's guard band `band`; motion vectors must
/// cover the frame, so a frame with them takes none. The top-up's dispatch takes at most
/// `max_groups` workgroups a dimension.
fn prepare_history(
    ctx: &GpuContext,
    pipelines: &Pipelines,
    t: &mut Targets,
    now: Seen,
    sequence: &Sequence,
    (band, max_groups): (f32, u32),
    gbuffer: Option<CallerGBuffer>,
) -> Result<(HistoryGroups, u32)> {
    if let Some(m) = sequence.motion_vectors {
        let (w, h) = (now.view.width, now.view.height);
        if m.format() != MOTION_FORMAT || (m.width(), m.height()) != (w, h) || !m.usage().contains(wgpu::TextureUsages::TEXTURE_BINDING) {
            return Err(Error::Setting(format!(
                "motion vectors are a {:?} {}x{} texture; expected {MOTION_FORMAT:?} {w}x{h} with TEXTURE_BINDING usage, the frame's size (with no guard band: set guard_band to 0)",
                m.format(),
                m.width(),
                m.height()
            )));
        }
    }
    if t.history.is_none() {
        let max_binding = ctx.device.limits().max_storage_buffer_binding_size;
        let passes = (&pipelines.temporal, &pipelines.denoise);
        let scratch = &t.denoise_groups.scratch;
        t.history = Some(ctx.scoped("allocating the history", || History::new(ctx, (t.width, t.height), scratch, passes, max_binding))?);
    }
    let history = t.history.as_mut().expect("just made");
    let seen = if sequence.camera_cut { None } else { history.seen.as_ref() };
    let previous = sequence.previous_view.map(|p| p.with_guard_band(band).0);
    let uniforms =
        temporal_uniforms(&now, seen, previous.as_ref(), sequence.motion_vectors.is_some(), sequence.changed_regions, max_groups);
    ctx.queue.write_buffer(&history.uniforms, 0, bytemuck::bytes_of(&uniforms));
    let g = gbuffer.map_or((&t.gbuffer.depth_vs, &t.gbuffer.normal_vs), |g| (g.depth_vs, g.normal_vs));
    let targets = (&t.visibility, &t.denoise_groups.scratch);
    let samples = frame_samples(&now.settings, now.method, uniforms.reset == 1);
    Ok((history.groups(ctx, &pipelines.temporal, g, targets, sequence.motion_vectors), samples))
}

/// Widest field of view, along either axis, that the voxel traversal is measured to render
/// unbiased at (docs/estimator.md, "Wide fields of view"): beyond it a pixel's footprint and the
/// radius's reach on screen grow so fast towards the edges that the image goes light, and at
/// 170° white.
pub const MAX_FOV_DEG: f32 = 150.0;

/// The view's widest field of view, in degrees, along either axis.
fn widest_fov_deg(view: &View) -> f32 {
    let t = view.tan_half_fov();
    2.0 * t.x.max(t.y).atan().to_degrees()
}

/// Refuses a frame whose (guard-banded) frustum is wider than [`MAX_FOV_DEG`], naming the widest
/// vertical field of view the image's aspect and `band` allow.
fn check_fov(view: &View, wide: &View, band: f32) -> Result<()> {
    let widest = widest_fov_deg(wide);
    if widest <= MAX_FOV_DEG {
        return Ok(());
    }
    // The widened frustum keeps the image's pixel size: its half-extents are tan(fov_y / 2)·W'/H
    // and tan(fov_y / 2)·H'/H for the widened W' × H', the wider within tan(MAX / 2).
    let widened = wide.width.max(wide.height) as f32 / view.height as f32;
    let allowed = 2.0 * ((0.5 * MAX_FOV_DEG.to_radians()).tan() / widened).atan().to_degrees();
    let fov = view.camera.fov_y_deg;
    let with_band = if band > 0.0 { format!(", with the guard band of {band} on each side,") } else { String::new() };
    Err(Error::invalid(
        Param::Fov,
        format!(
            "{fov}: the {}x{} image{with_band} spans {widest:.1}° along its wider axis, over the {MAX_FOV_DEG}° vsao renders; the widest vertical field of view it allows is {allowed:.1}°",
            view.width, view.height
        ),
    ))
}

/// The bin range for a view and settings: the camera's, or fitted to the scene's bounds.
/// When the voxelization rasterizes geometry in front of the near plane (`unclipped_near`),
/// the fitted range reaches in front of it too: a wall just behind the camera's near plane,
/// clipped from the G-buffer, still occludes what lies beyond it.
fn bin_range(view: &View, geometry_bounds: &crate::scene::Bounds, mode: DepthRange, unclipped_near: bool) -> BinRange {
    let cam = view.camera;
    let camera = BinRange { near: cam.near, far: cam.far };
    if mode == DepthRange::Camera {
        return camera;
    }
    let (lo, hi) = cam.depth_extent(geometry_bounds);
    let nearest = if unclipped_near { MIN_BIN_NEAR * cam.far } else { cam.near };
    let (lo, hi) = (lo.max(nearest), hi.min(cam.far));
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return camera;
    }
    // Pad a little so the nearest and farthest surfaces fall inside bins, not on the ends.
    let pad = 1e-3 * (hi - lo);
    BinRange { near: (lo - pad).max(nearest), far: (hi + pad).min(cam.far) }
}

/// What one frame records, settled before recording.
struct Frame<'a> {
    geometry: &'a SceneGeometry,
    settings: &'a Settings,
    /// `None`: the G-buffer and the voxelization only.
    method: Option<Method>,
    variant: Variant,
    /// The caller's G-buffer stands in for vsao's own.
    caller: bool,
    /// The bins are fitted to what the view sees, on the GPU.
    fit_view: bool,
    /// The voxelization's counting pass's group, while the work counters are on.
    counters: Option<&'a wgpu::BindGroup>,
    /// The temporal stage's and the denoiser's groups, with a history.
    temporal: Option<&'a HistoryGroups>,
}

/// Where a frame's passes go: the encoder, the timer, and `cut`, which ends each stage (with
/// serialized stages, it submits the stage and waits for it).
struct Recorder<'a> {
    encoder: &'a mut wgpu::CommandEncoder,
    /// Whether each stage is a debug group (see [`Shared::debug_groups`]).
    debug_groups: bool,
    timer: &'a mut GpuTimer,
    cut: &'a mut dyn FnMut(&mut wgpu::CommandEncoder, Stage) -> Result<()>,
}

impl Recorder<'_> {
    /// Records one stage's passes inside a debug group named for it, then ends the stage.
    fn stage(&mut self, stage: Stage, passes: impl FnOnce(&mut wgpu::CommandEncoder, &mut GpuTimer)) -> Result<()> {
        if self.debug_groups {
            self.encoder.push_debug_group(stage.name());
        }
        passes(self.encoder, self.timer);
        if self.debug_groups {
            self.encoder.pop_debug_group();
        }
        (self.cut)(self.encoder, stage)
    }
}

/// The frame, in the paper's order: G-buffer → (view fit) → voxelize → (pyramid) → occlusion, by
/// the method's passes (for `vsao`: curvature → refine → occlusion → upsample → gather) →
/// (temporal, in a sequence) → denoise. It only records: it reads the pipelines and the view's
/// targets, which were made and written for this frame beforehand, and changes neither.
fn record_frame(p: &Pipelines, t: &Targets, f: &Frame, rec: &mut Recorder) -> Result<()> {
    let frame = &t.frame_group;
    let size = (t.width, t.height);
    let caller = t.caller.as_ref().filter(|_| f.caller);
    let inputs = caller.map_or(&t.occlusion_inputs, |c| &c.inputs);
    if !f.caller {
        rec.stage(Stage::GBuffer, |e, timer| p.gbuffer.record(e, frame, f.geometry, &t.gbuffer, timer))?;
    }
    if f.fit_view {
        rec.stage(Stage::DepthFit, |e, timer| p.depth_fit.record(e, frame, &t.frame_buffer, t.depth_fit(f.caller), size, timer))?;
    }
    let g = p.grid(t.shape);
    if f.method.is_none_or(|m| m.uses_voxels()) {
        let targets =
            VoxelizeTargets { frame, grid: &t.grid, slabs: &t.voxel_group, scratch: t.union_scratch.as_ref(), target: &t.dummy_target.1 };
        let counting = f.counters.is_some() && f.method.is_some();
        rec.stage(Stage::Voxelize, |e, timer| g.voxelize.record(e, targets, f.geometry, f.settings.voxelizer, counting, timer))?;
        if let (Some(counters), Some(_)) = (f.counters, f.method) {
            rec.stage(Stage::Voxelize, |e, _| g.voxelize.record_counts(e, frame, counters, targets, f.geometry, f.settings.voxelizer))?;
        }
        if f.method.is_some() && f.settings.traversal == Traversal::Exact {
            rec.stage(Stage::Pyramid, |e, timer| g.pyramid.record(e, frame, &t.voxel_group, &t.pyramid, timer))?;
        }
    }
    let voxel_groups = [frame, &t.occlusion_voxels, inputs];
    match f.method {
        None => return Ok(()),
        Some(Method::VsaoFull) => {
            rec.stage(Stage::Occlusion, |e, timer| g.occlusion.record_full(e, f.variant, voxel_groups, size, timer))?;
        }
        Some(Method::Ssao) => rec.stage(Stage::Occlusion, |e, timer| p.screen_space.record_ssao(e, [frame, inputs], size, timer))?,
        Some(Method::Gtao) => rec.stage(Stage::Occlusion, |e, timer| p.screen_space.record_gtao(e, [frame, inputs], size, timer))?,
        Some(Method::Vbao) => {
            let layer = &t.one_layer_group.as_ref().expect("prepared for vbao").1;
            rec.stage(Stage::Occlusion, |e, timer| p.screen_space.record_vbao(e, [frame, inputs, layer], false, size, timer))?;
        }
        Some(Method::Vbao2Layer) => {
            let (layer, group) = t.second_layer.as_ref().expect("prepared for vbao-2layer");
            rec.stage(Stage::GBuffer, |e, timer| p.gbuffer.record_second(e, frame, f.geometry, layer, timer))?;
            rec.stage(Stage::Occlusion, |e, timer| p.screen_space.record_vbao(e, [frame, inputs, group], true, size, timer))?;
        }
        Some(Method::Vsao) => {
            let (m, b) = (&t.multires, LevelBindings { frame, inputs, targets: &t.multires });
            rec.stage(Stage::Curvature, |e, timer| p.multires.record_metrics(e, b, timer))?;
            rec.stage(Stage::Refine, |e, timer| p.multires.record_refine(e, b, timer))?;
            rec.stage(Stage::Occlusion, |e, timer| g.occlusion.record_levels(e, f.variant, voxel_groups, m, timer))?;
            rec.stage(Stage::Upsample, |e, timer| p.multires.record_upsample(e, b, timer))?;
            rec.stage(Stage::Gather, |e, timer| p.multires.record_gather(e, b, timer))?;
        }
    }
    // Multiresolution VSAO filters only the tiles near its pixels computed at level 0, which its
    // upsampling flagged (denoise.rs, "Smooth tiles"); with one level there is no upsampling.
    let smooth_tiles = f.method == Some(Method::Vsao) && t.multires.layout.levels() > 1;
    if let Some(groups) = f.temporal {
        let (visibility, scratch) = (&t.visibility, &t.denoise_groups.scratch);
        rec.stage(Stage::Temporal, |e, timer| p.temporal.record(e, frame, groups, (visibility, scratch), timer))?;
        if f.method.is_some_and(|m| crate::temporal::top_up_samples(f.settings, m) > 0) {
            // The top-up writes the AO of the pixels it lists into the visibility texture. A
            // denoiser over listed tiles leaves the others' AO where it is, in either texture, and
            // takes the scratch texture to hold it as the visibility does; one over every pixel
            // writes them all.
            rec.stage(Stage::TopUp, |e, timer| {
                g.occlusion.record_top_up(e, f.variant, [frame, voxel_groups[1], inputs, &groups.top_up], &groups.top_up_dispatch, timer);
                if smooth_tiles && f.settings.denoise > 0 {
                    e.copy_texture_to_texture(visibility.as_image_copy(), scratch.as_image_copy(), visibility.size());
                }
            })?;
        }
    }
    if f.settings.denoise > 0 {
        let groups = caller.map_or(&t.denoise_groups, |c| &c.denoise);
        let history = f.temporal.map(|h| &h.denoise);
        rec.stage(Stage::Denoise, |e, timer| p.denoise.record(e, frame, groups, f.settings.denoise, smooth_tiles, history, timer))?;
    }
    Ok(())
}

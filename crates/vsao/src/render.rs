//! The frame, recorded in the paper's order: G-buffer → voxelize → (curvature → refine) →
//! occlusion → (upsample → gather).

use glam::Vec3;

use crate::camera::View;
use crate::denoise::{DenoiseGroups, DenoisePass};
use crate::depth_fit::{DepthFitPass, DepthFitTargets};
use crate::error::{Error, Result};
use crate::frame::{frame_uniforms, BinRange, FrameUniforms};
use crate::gbuffer::{GBuffer, GBufferPass, SecondLayer, DEPTH_VS_FORMAT, NORMAL_VS_FORMAT};
use crate::geometry::SceneGeometry;
use crate::gpu::texture_2d;
use crate::gpu::GpuContext;
use crate::image_io::AoImage;
use crate::multires::{level_layout, MultiresPass, MultiresTargets};
use crate::occlusion::{inputs_layout, visibility_texture, OcclusionPass, TraceQuery, TraceResult, Variant};
use crate::pyramid::{PyramidPass, PyramidTargets};
use crate::screen_space::ScreenSpacePass;
use crate::settings::{DepthRange, Settings, Traversal};
use crate::timing::{GpuTimer, StageTimings};
use crate::voxelize::{GridShape, UnionScratch, VoxelGrid, VoxelLayout, VoxelizePass, VoxelizeTargets};

/// Which AO technique a frame renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Multiresolution VSAO (§7): occlusion computed coarse-to-fine where refinement marks it.
    Vsao,
    /// VSAO at full resolution: occlusion computed for every pixel.
    VsaoFull,
    /// Screen-space baseline: normal-oriented hemisphere SSAO with a range check, on VSAO's
    /// sample set ([`crate::screen_space`]). No voxelization.
    Ssao,
    /// Screen-space baseline: horizon-based GTAO as XeGTAO computes it ([`crate::screen_space`]).
    /// No voxelization.
    Gtao,
    /// Screen-space peer: visibility-bitmask AO (Therrien et al. 2023), cosine-weighted
    /// ([`crate::screen_space`]). No voxelization.
    Vbao,
    /// VBAO over two depth layers: the G-buffer's and the nearest surface a gap behind it
    /// (Mara et al. 2016's deep G-buffer, from one more depth-only pass). No voxelization.
    Vbao2Layer,
}

impl Method {
    pub fn name(&self) -> &'static str {
        match self {
            Method::Vsao => "vsao",
            Method::VsaoFull => "vsao-full",
            Method::Ssao => "ssao",
            Method::Gtao => "gtao",
            Method::Vbao => "vbao",
            Method::Vbao2Layer => "vbao-2layer",
        }
    }
    pub fn parse(s: &str) -> Result<Method> {
        match s {
            "vsao" => Ok(Method::Vsao),
            "vsao-full" => Ok(Method::VsaoFull),
            "ssao" => Ok(Method::Ssao),
            "gtao" => Ok(Method::Gtao),
            "vbao" => Ok(Method::Vbao),
            "vbao-2layer" => Ok(Method::Vbao2Layer),
            _ => Err(Error::Setting(format!("`method` {s}: expected vsao, vsao-full, ssao, gtao, vbao or vbao-2layer"))),
        }
    }

    /// Whether the method reads the voxel grid (the screen-space baselines do not voxelize).
    pub fn uses_voxels(&self) -> bool {
        matches!(self, Method::Vsao | Method::VsaoFull)
    }
}

/// The AO texture the frames of [`Renderer::encode`] write (see [`Renderer::ao_output`]).
pub struct AoOutput<'a> {
    pub texture: &'a wgpu::Texture,
    pub view: &'a wgpu::TextureView,
    pub format: wgpu::TextureFormat,
}

/// What recording a frame's passes leaves for the caller that submits it.
struct Recorded {
    /// The bin range set on the CPU; with `fit_view`, the GPU replaces it with the view's fit.
    range: BinRange,
    fit_view: bool,
    /// The fit's targets over a caller's G-buffer, made for this frame.
    external_fit: Option<DepthFitTargets>,
    /// With serialized stages, each stage's wall-clock time.
    wall: std::collections::BTreeMap<&'static str, f64>,
    /// The guard band the frame took (see [`Renderer::guard_band`]).
    guard_band: f32,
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
    /// With [`Renderer::set_serialize_stages`]: each stage's wall-clock time on the CPU, from
    /// recording to the end of the wait for it; stages that did not run are 0.
    pub stage_wall_ms: Option<std::collections::BTreeMap<&'static str, f64>>,
    /// How the geometry was voxelized: closed and open components, parity layers, and whether the
    /// layers were united (see [`crate::voxelize`]).
    pub voxels: VoxelStats,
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
/// pyramid (when it has a buffer of its own), the multiresolution buffer, its lists and their
/// lengths. It binds the most of any stage; a grid of `s` slabs needs `s` + this many.
pub const STORAGE_BUFFERS_BESIDE_SLABS: u32 = 4;
/// Storage buffers a shader stage must allow: one slab and the rest. WebGPU's default
/// (`wgpu::Limits::default()`), 8, holds grids of up to 4 slabs: 4 × 128 MiB.
pub const REQUIRED_STORAGE_BUFFERS: u32 = 1 + STORAGE_BUFFERS_BESIDE_SLABS;

/// Most passes one frame records, for the timer.
const MAX_PASSES: u32 = 96;

/// Renders frames: records the paper's pipeline into an encoder, and reads its results back.
///
/// It has three parts, as an engine's renderer does: `Pipelines`, made once per device;
/// `ViewTargets`, one view's textures and buffers with the bind groups over them, made for its
/// size; and `record_frame`, which records every pass from those two in the paper's order and
/// changes neither. What a frame needs that is not there yet is made before it is recorded.
pub struct Renderer {
    pub ctx: GpuContext,
    pipelines: Pipelines,
    /// The view that frames render into, unless [`Renderer::encode_view`] swaps in another.
    view: ViewState,
    timer: GpuTimer,
    /// Submit each stage on its own and wait for it (see [`Renderer::set_serialize_stages`]).
    serialize_stages: bool,
    /// The largest voxel grid kept in one buffer (see [`crate::voxelize`]).
    single_binding_bytes: u64,
    /// Most workgroups of an indirect dispatch along one dimension (the device's limit, unless a
    /// test lowers it).
    max_dispatch_groups: u32,
    /// Whether [`Renderer::encode`] times its stages.
    frame_timing: bool,
    /// Compute AO in the whole guard band too (see [`Renderer::set_shade_guard_band`]).
    shade_guard_band: bool,
}

/// One view's resources: its targets (made for its size), the AO output of its frames, and what its
/// last frame was. A [`Renderer`] holds one, which [`Renderer::encode`] and [`Renderer::render`]
/// render into; an engine with several views (split screen, a reflection, a second camera) keeps
/// one `ViewState` a view and records each with [`Renderer::encode_view`], every view sharing the
/// renderer's pipelines.
pub struct ViewState {
    targets: Option<ViewTargets>,
    /// The image within its guard-banded targets: margins and size, in pixels.
    crop: Crop,
    /// The occlusion pipelines' variant of the last frame that ran them (for `trace_segments`).
    variant: Variant,
    /// The AO output of [`Renderer::encode`], the requested view's size, and its view.
    output: Option<(wgpu::Texture, wgpu::TextureView)>,
    /// The caller's depth texture when the last frame used one (see `render_with_gbuffer`).
    external_gbuffer: Option<wgpu::Texture>,
}

impl Default for ViewState {
    fn default() -> Self {
        ViewState { targets: None, crop: Crop::default(), variant: Variant::of(&Settings::default()), output: None, external_gbuffer: None }
    }
}

impl ViewState {
    /// A view with nothing made yet: its first frame makes its targets.
    pub fn new() -> ViewState {
        ViewState::default()
    }

    /// The AO of this view's frames, as [`Renderer::ao_output`] gives the renderer's own view's.
    pub fn ao_output(&self) -> Option<AoOutput<'_>> {
        self.output.as_ref().map(|(texture, view)| AoOutput { texture, view, format: crate::occlusion::VISIBILITY_FORMAT })
    }
}

/// The passes that bind the voxel grid, built for its shape: their shaders declare exactly the
/// grid's slabs, and the pyramid's own buffer only where it has one (see
/// [`crate::voxelize::slab_wgsl`]). Built for one slab with the pyramid in it with the renderer,
/// and again only when a frame's grid needs another shape.
struct GridPasses {
    shape: GridShape,
    voxelize: VoxelizePass,
    pyramid: PyramidPass,
    occlusion: OcclusionPass,
}

impl GridPasses {
    fn new(
        ctx: &GpuContext,
        frame_layout: &wgpu::BindGroupLayout,
        inputs_layout: &wgpu::BindGroupLayout,
        shape: GridShape,
    ) -> Result<GridPasses> {
        ctx.scoped("creating the pipelines", || {
            let voxelize = VoxelizePass::new(ctx, frame_layout, shape.slabs);
            let pyramid = PyramidPass::new(ctx, frame_layout, &voxelize.slab_layout, shape);
            let occlusion = OcclusionPass::new(ctx, frame_layout, level_layout(ctx, false), inputs_layout.clone(), shape);
            GridPasses { shape, voxelize, pyramid, occlusion }
        })
    }
}

/// Every pass's pipelines and the layouts they share, made once per device. They are added to
/// only when a frame needs what no frame has needed yet: a draw's vertex stride, an occlusion
/// variant, another grid shape; recording a frame only reads them.
struct Pipelines {
    frame_layout: wgpu::BindGroupLayout,
    inputs_layout: wgpu::BindGroupLayout,
    gbuffer: GBufferPass,
    /// The passes that bind the grid, one set per grid shape that a view's targets have had.
    grids: Vec<GridPasses>,
    multires: MultiresPass,
    screen_space: ScreenSpacePass,
    denoise: DenoisePass,
    depth_fit: DepthFitPass,
}

impl Pipelines {
    fn new(ctx: &GpuContext) -> Result<Pipelines> {
        let frame_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vsao_frame_layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None },
                count: None,
            }],
        });
        let inputs_layout = inputs_layout(ctx);
        let (gbuffer, multires, screen_space, denoise, depth_fit) = ctx.scoped("creating the pipelines", || {
            (
                GBufferPass::new(ctx, &frame_layout),
                MultiresPass::new(ctx, &frame_layout, &inputs_layout, level_layout(ctx, true)),
                ScreenSpacePass::new(ctx, &frame_layout, &inputs_layout),
                DenoisePass::new(ctx, &frame_layout),
                DepthFitPass::new(ctx, &frame_layout),
            )
        })?;
        let grids = vec![GridPasses::new(ctx, &frame_layout, &inputs_layout, GridShape { slabs: 1, pyramid_in_grid: true })?];
        Ok(Pipelines { frame_layout, inputs_layout, gbuffer, grids, multires, screen_space, denoise, depth_fit })
    }

    /// Makes the passes that bind a grid of `shape`, unless they are made.
    fn add_grid(&mut self, ctx: &GpuContext, shape: GridShape) -> Result<()> {
        if !self.grids.iter().any(|g| g.shape == shape) {
            self.grids.push(GridPasses::new(ctx, &self.frame_layout, &self.inputs_layout, shape)?);
        }
        Ok(())
    }

    /// The passes that bind a grid of `shape` (made by [`Pipelines::add_grid`]).
    fn grid(&self, shape: GridShape) -> &GridPasses {
        self.grids.iter().find(|g| g.shape == shape).expect("the grid's passes were made with its targets")
    }

    fn grid_mut(&mut self, shape: GridShape) -> &mut GridPasses {
        self.grids.iter_mut().find(|g| g.shape == shape).expect("the grid's passes were made with its targets")
    }

    /// Makes what a frame of `method` over `geometry` draws with that no frame has needed: raster
    /// pipelines for its draws' strides (and the second depth layer's, for vbao-2layer), and the
    /// occlusion pipelines of `variant`.
    fn prepare(
        &mut self,
        ctx: &GpuContext,
        shape: GridShape,
        geometry: &SceneGeometry,
        method: Option<Method>,
        variant: Variant,
    ) -> Result<()> {
        let second_layer = method == Some(Method::Vbao2Layer);
        let grid = self.grids.iter_mut().find(|g| g.shape == shape).expect("the grid's passes were made with its targets");
        let (gbuffer, voxelize) = (&mut self.gbuffer, &mut grid.voxelize);
        let new = geometry.draws.iter().any(|d| {
            let (p, n) = (d.positions.stride, d.normals.stride);
            !gbuffer.has(p, n) || !voxelize.has(p) || (second_layer && !gbuffer.has_second(p, n))
        });
        if new {
            ctx.scoped("creating the pipelines for the draws' strides", || {
                for d in &geometry.draws {
                    gbuffer.prepare(ctx, d.positions.stride, d.normals.stride);
                    voxelize.prepare(ctx, d.positions.stride);
                    if second_layer {
                        gbuffer.prepare_second(ctx, d.positions.stride, d.normals.stride);
                    }
                }
            })?;
        }
        if method.is_some_and(|m| m.uses_voxels()) {
            self.grid_mut(shape).occlusion.prepare(ctx, variant)?;
        }
        Ok(())
    }
}

/// Where the requested image lies in the (guard-banded) targets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Crop {
    x: u32,
    y: u32,
    width: u32,
    height: u32,
}

impl Crop {
    /// The crop's pixels of a row-major image `full_width` wide with `per_pixel` values a pixel.
    fn apply<T: Copy>(&self, data: &[T], full_width: u32, per_pixel: usize) -> Vec<T> {
        let mut out = Vec::with_capacity((self.width * self.height) as usize * per_pixel);
        for y in self.y..self.y + self.height {
            let start = ((y * full_width + self.x) as usize) * per_pixel;
            out.extend_from_slice(&data[start..start + self.width as usize * per_pixel]);
        }
        out
    }
}

/// One view's targets at one size, bin count and level count, and the bind groups over them.
/// Made on the view's first frame and again when its size or bins change (a change of levels
/// remakes only the multiresolution buffer); what only some frames bind is made on the first
/// frame that binds it ([`ViewTargets::prepare`]).
struct ViewTargets {
    width: u32,
    height: u32,
    bins: u32,
    /// The grid's shape, which picks the passes that bind it.
    shape: GridShape,
    frame_buffer: wgpu::Buffer,
    frame_group: wgpu::BindGroup,
    gbuffer: GBuffer,
    grid: VoxelGrid,
    voxel_group: wgpu::BindGroup,
    pyramid: PyramidTargets,
    /// The colour target the voxelization's raster passes need and never write, and its view.
    dummy_target: (wgpu::Texture, wgpu::TextureView),
    visibility: wgpu::Texture,
    /// The denoiser's second texture, and its bind groups over vsao's own G-buffer.
    denoise_scratch: wgpu::Texture,
    denoise_groups: DenoiseGroups,
    occlusion_voxels: wgpu::BindGroup,
    occlusion_inputs: wgpu::BindGroup,
    multires: MultiresTargets,
    /// Made on the first frame whose geometry has more than one parity layer.
    union_scratch: Option<UnionScratch>,
    /// The view fit over vsao's own G-buffer.
    depth_fit: DepthFitTargets,
    /// The bind groups over the last caller's G-buffer (`render_with_gbuffer`).
    external: Option<ExternalGroups>,
    /// vbao-2layer's second depth layer and VBAO's group over it, made on its first frame (and
    /// again for another first layer); VBAO's group over the first layer, for one layer.
    second_layer: Option<(SecondLayer, wgpu::BindGroup)>,
    one_layer_group: Option<(wgpu::Texture, wgpu::BindGroup)>,
}

impl ViewTargets {
    /// The targets of a `layout` grid (its size and bins) of `shape`, with `levels`
    /// multiresolution levels, over `pipelines`' layouts.
    fn new(
        ctx: &GpuContext,
        pipelines: &Pipelines,
        layout: VoxelLayout,
        shape: GridShape,
        levels: u32,
        range: BinRange,
    ) -> Result<ViewTargets> {
        let (width, height, bins) = (layout.width, layout.height, layout.bins);
        let passes = pipelines.grid(shape);
        let pyramid_bytes = crate::pyramid::PyramidLayout::new(width, height, bins).bytes();
        ctx.scoped("allocating the frame's targets", || {
            let frame_buffer = ctx.create_buffer(&wgpu::BufferDescriptor {
                label: Some("vsao_frame_uniforms"),
                size: std::mem::size_of::<FrameUniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let frame_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("vsao_frame_group"),
                layout: &pipelines.frame_layout,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: frame_buffer.as_entire_binding() }],
            });
            let grid = VoxelGrid::new(ctx, layout, range, if shape.pyramid_in_grid { pyramid_bytes } else { 0 });
            let pyramid = passes.pyramid.targets(ctx, width, height, bins, (layout.slab_bytes() / 4) as u32);
            let voxel_group = grid.bind_group(ctx, &passes.voxelize.slab_layout, None, "vsao_voxelize_slab_group");
            let occlusion_voxels =
                grid.bind_group(ctx, &passes.occlusion.slab_layout, pyramid.buffer.as_ref(), "vsao_occlusion_slab_group");
            let gbuffer = GBuffer::new(ctx, width, height);
            let depth_fit = pipelines.depth_fit.targets(ctx, &gbuffer.depth_vs);
            let visibility = visibility_texture(ctx, width, height);
            let occlusion_inputs = passes.occlusion.inputs(ctx, &gbuffer.depth_vs, &gbuffer.normal_vs, &visibility);
            let denoise_scratch = visibility_texture(ctx, width, height);
            let denoise_groups = pipelines.denoise.groups(ctx, &gbuffer.depth_vs, &gbuffer.normal_vs, &visibility, &denoise_scratch);
            let dummy = VoxelizePass::dummy_target(ctx, width, height);
            let dummy_view = dummy.create_view(&Default::default());
            let multires =
                MultiresTargets::new(ctx, &pipelines.multires.level_layout, &passes.occlusion.level_layout, width, height, levels);
            ViewTargets {
                width,
                height,
                bins,
                shape,
                frame_buffer,
                frame_group,
                gbuffer,
                grid,
                voxel_group,
                pyramid,
                dummy_target: (dummy, dummy_view),
                visibility,
                denoise_scratch,
                denoise_groups,
                occlusion_voxels,
                occlusion_inputs,
                multires,
                union_scratch: None,
                depth_fit,
                external: None,
                second_layer: None,
                one_layer_group: None,
            }
        })
    }

    /// Makes what a frame of `method` over `geometry` binds and no earlier frame made: the
    /// groups over a caller's G-buffer (`external`: its depth and normals), the union scratch
    /// grid, VBAO's group over the first depth layer, and vbao-2layer's second layer.
    fn prepare(
        &mut self,
        ctx: &GpuContext,
        pipelines: &Pipelines,
        geometry: &SceneGeometry,
        method: Option<Method>,
        external: Option<(&wgpu::Texture, &wgpu::Texture)>,
    ) -> Result<()> {
        if let Some((depth_vs, normal_vs)) = external {
            // Made for a caller's textures once, and again only when they change.
            if !self.external.as_ref().is_some_and(|e| &e.depth == depth_vs && &e.normal == normal_vs) {
                self.external = Some(ExternalGroups {
                    depth: depth_vs.clone(),
                    normal: normal_vs.clone(),
                    inputs: pipelines.grid(self.shape).occlusion.inputs(ctx, depth_vs, normal_vs, &self.visibility),
                    denoise: pipelines.denoise.groups(ctx, depth_vs, normal_vs, &self.visibility, &self.denoise_scratch),
                    fit: pipelines.depth_fit.targets(ctx, depth_vs),
                });
            }
        }
        let voxels = method.is_none_or(|m| m.uses_voxels());
        // The union pass binds the grid's slabs and as many of the scratch's.
        let bindable = 2 * self.grid.layout.slabs <= ctx.device.limits().max_storage_buffers_per_shader_stage;
        if voxels && geometry.voxel.plan.needs_scratch() && bindable && self.union_scratch.is_none() {
            let (pass, layout, range) = (&pipelines.grid(self.shape).voxelize, self.grid.layout, self.grid.range);
            self.union_scratch = Some(ctx.scoped("allocating the union scratch grid", || UnionScratch::new(ctx, pass, layout, range))?);
        }
        let first = external.map_or(&self.gbuffer.depth_vs, |(d, _)| d);
        match method {
            Some(Method::Vbao) if self.one_layer_group.as_ref().is_none_or(|(d, _)| d != first) => {
                self.one_layer_group = Some((first.clone(), pipelines.screen_space.layer_group(ctx, first)));
            }
            Some(Method::Vbao2Layer) if self.second_layer.as_ref().is_none_or(|(l, _)| &l.first != first) => {
                let layer = ctx.scoped("allocating the second depth layer", || pipelines.gbuffer.second_layer(ctx, first))?;
                let group = pipelines.screen_space.layer_group(ctx, &layer.depth_vs);
                self.second_layer = Some((layer, group));
            }
            _ => {}
        }
        Ok(())
    }

    /// The depth fit's targets of a frame over vsao's own G-buffer, or over the caller's.
    fn depth_fit(&self, external: bool) -> &DepthFitTargets {
        if external {
            &self.external.as_ref().expect("prepared for the caller's G-buffer").fit
        } else {
            &self.depth_fit
        }
    }
}

/// Bind groups over a caller's G-buffer textures, kept while the same textures come back.
#[derive(Clone)]
struct ExternalGroups {
    depth: wgpu::Texture,
    normal: wgpu::Texture,
    inputs: wgpu::BindGroup,
    denoise: DenoiseGroups,
    fit: DepthFitTargets,
}

impl Renderer {
    pub fn new(ctx: GpuContext) -> Result<Renderer> {
        // The multiresolution occlusion pass binds the grid, the pyramid, the multiresolution
        // buffer, the marked-texel lists and their lengths. Refuse up front rather than fail
        // inside wgpu.
        let storage = ctx.device.limits().max_storage_buffers_per_shader_stage;
        let limits_max_groups = ctx.device.limits().max_compute_workgroups_per_dimension;
        if storage < REQUIRED_STORAGE_BUFFERS {
            return Err(Error::Unsupported {
                adapter: ctx.adapter_label(),
                missing: format!("{REQUIRED_STORAGE_BUFFERS} storage buffers per shader stage (the device allows {storage})"),
            });
        }
        let pipelines = Pipelines::new(&ctx)?;
        let timer = GpuTimer::new(&ctx, MAX_PASSES);
        Ok(Renderer {
            ctx,
            pipelines,
            view: ViewState::default(),
            timer,
            serialize_stages: false,
            single_binding_bytes: crate::voxelize::SINGLE_BINDING_BYTES,
            max_dispatch_groups: limits_max_groups,
            frame_timing: false,
            shade_guard_band: false,
        })
    }

    /// GTAO's constants (XeGTAO's defaults unless set).
    pub fn gtao_constants(&self) -> crate::screen_space::GtaoConstants {
        self.pipelines.screen_space.gtao_constants
    }

    /// Sets the constants method `gtao` renders with (see [`crate::screen_space::GtaoConstants`]).
    pub fn set_gtao_constants(&mut self, constants: crate::screen_space::GtaoConstants) -> Result<()> {
        self.pipelines.screen_space.set_gtao_constants(&self.ctx, constants)
    }

    /// Sets VBAO's sample counts (see [`crate::screen_space::VbaoConstants`]).
    pub fn set_vbao_constants(&mut self, constants: crate::screen_space::VbaoConstants) -> Result<()> {
        self.pipelines.screen_space.set_vbao_constants(&self.ctx, constants)
    }

    /// Sets the weight of the coarse result blended into marked texels of the finer level (method
    /// `vsao`, §7.2); see [`crate::multires::DEFAULT_COARSE_BLEND`].
    pub fn set_coarse_blend(&mut self, blend: f32) -> Result<()> {
        if !(0.0..=1.0).contains(&blend) {
            return Err(Error::Setting(format!("coarse blend {blend} is outside [0, 1]")));
        }
        let ctx = &self.ctx;
        let pass = &mut self.pipelines.multires;
        ctx.scoped("rebuilding the upsampling pipeline", || pass.set_coarse_blend(ctx, blend))
    }

    /// With `true`, each stage of a frame is submitted on its own and waited for before the next
    /// is recorded, so that no stage's timestamps can overlap another's work. Benchmarks use it:
    /// on lavapipe, in one submission, the later multiresolution stages' time lands inside the
    /// voxelization's timestamps (measured: voxelize 581 ms and curvature 0.3 ms, against 322 and
    /// 69 ms serialized, bunny at 1024², 512 bins), while the frame's total stays right. The image
    /// is the same either way; frames cost a few submissions more.
    pub fn set_serialize_stages(&mut self, on: bool) {
        self.serialize_stages = on;
    }

    /// Splits voxel grids larger than `bytes` into the fewest slabs of at most `bytes` each
    /// (default [`crate::voxelize::SINGLE_BINDING_BYTES`]); `0` splits as far as it goes, which
    /// lets small tests run the path that large grids take. The image is the same either way.
    pub fn set_single_binding_bytes(&mut self, bytes: u64) {
        if bytes != self.single_binding_bytes {
            self.single_binding_bytes = bytes;
            self.view.targets = None;
        }
    }

    /// Most slabs a grid may be split into on this device: a stage binds the slabs and
    /// [`STORAGE_BUFFERS_BESIDE_SLABS`] more.
    fn max_slabs(&self) -> u32 {
        let storage = self.ctx.device.limits().max_storage_buffers_per_shader_stage;
        storage.saturating_sub(STORAGE_BUFFERS_BESIDE_SLABS).clamp(1, crate::voxelize::MAX_SLABS)
    }

    /// Caps indirect dispatches at `groups` workgroups a dimension, below the device's limit: lets
    /// small tests run the rows-of-workgroups path that only very long lists of texels take.
    pub fn set_max_dispatch_groups(&mut self, groups: u32) {
        self.max_dispatch_groups = groups.clamp(1, self.ctx.device.limits().max_compute_workgroups_per_dimension);
    }

    /// Whether geometry in front of the near plane is voxelized (see [`crate::voxelize`]).
    pub fn unclipped_near(&self) -> bool {
        self.pipelines.grids[0].voxelize.unclipped_near
    }

    /// Checks an image size, bin count and multiresolution level count against the device's
    /// limits, naming what is exceeded.
    pub fn check_size(&self, width: u32, height: u32, bins: u32, levels: u32) -> Result<()> {
        let limits = self.ctx.device.limits();
        if width == 0 || height == 0 {
            return Err(Error::Setting(format!("`size` {width}x{height}: width and height must be at least 1")));
        }
        let max = limits.max_texture_dimension_2d;
        if width > max || height > max {
            return Err(Error::Setting(format!("`size` {width}x{height}: the adapter allows at most {max} pixels a side")));
        }
        let layout = VoxelLayout::with_single_binding(width, height, bins, self.single_binding_bytes, self.max_slabs());
        let slab_limit = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        if layout.slab_bytes() > slab_limit {
            return Err(Error::Setting(format!(
                "`size` {width}x{height} with {bins} bins needs voxel slabs of {} MiB (grid {} MiB in {} slabs, the most one stage of this device can bind), over the adapter's {} MiB storage binding limit",
                layout.slab_bytes() >> 20,
                layout.total_bytes() >> 20,
                layout.slabs,
                slab_limit >> 20
            )));
        }
        let multires = crate::multires::MultiresLayout::new(width, height, levels).texels as u64 * crate::multires::TEXEL_BYTES;
        if multires > slab_limit {
            return Err(Error::Setting(format!(
                "`size` {width}x{height} with {levels} levels needs a multiresolution buffer of {} MiB, over the adapter's {} MiB storage binding limit",
                multires >> 20,
                slab_limit >> 20
            )));
        }
        let pyramid = crate::pyramid::PyramidLayout::new(width, height, bins).bytes();
        if pyramid > slab_limit {
            return Err(Error::Setting(format!(
                "`size` {width}x{height} with {bins} bins needs a column pyramid of {} MiB, over the adapter's {} MiB storage binding limit",
                pyramid >> 20,
                slab_limit >> 20
            )));
        }
        Ok(())
    }

    /// The guard band a frame of `view` takes: `settings.guard_band` where it is set, else the rule
    /// of [`crate::settings::auto_guard_band`], narrowed step by step to the widest band whose
    /// widened frame this device can hold (down to none, where the image alone is then checked).
    pub fn guard_band(&self, view: &View, bounds: &crate::scene::Bounds, settings: &Settings) -> f32 {
        if let Some(g) = settings.guard_band {
            return g;
        }
        let mut band = crate::settings::auto_guard_band(view, bounds, settings.radius);
        while band > 0.0 {
            let (wide, _) = view.with_guard_band(band);
            if self.check_size(wide.width, wide.height, settings.bins, settings.levels).is_ok() {
                break;
            }
            band = (band - crate::settings::AUTO_GUARD_BAND_STEP).max(0.0);
        }
        band
    }

    /// The bin range for a view and settings: the camera's, or fitted to the scene's bounds.
    /// When the voxelization rasterizes geometry in front of the near plane (`unclipped_near`),
    /// the fitted range reaches in front of it too: a wall just behind the camera's near plane,
    /// clipped from the G-buffer, still occludes what lies beyond it.
    pub fn bin_range(view: &View, geometry_bounds: &crate::scene::Bounds, mode: DepthRange, unclipped_near: bool) -> BinRange {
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

    /// Makes the view's targets for this size, bins and levels unless the last frame's are.
    fn ensure_targets(&mut self, width: u32, height: u32, bins: u32, levels: u32, range: BinRange) -> Result<()> {
        let ctx = &self.ctx;
        let layout = VoxelLayout::with_single_binding(width, height, bins, self.single_binding_bytes, self.max_slabs());
        // The pyramid shares the grid's buffer when both fit one binding.
        let pyramid_bytes = crate::pyramid::PyramidLayout::new(width, height, bins).bytes();
        let limits = ctx.device.limits();
        let binding = self.single_binding_bytes.min(limits.max_storage_buffer_binding_size).min(limits.max_buffer_size);
        let shape = GridShape { slabs: layout.slabs, pyramid_in_grid: layout.slabs == 1 && layout.slab_bytes() + pyramid_bytes <= binding };
        if let Some(t) = &mut self.view.targets {
            if (t.width, t.height, t.bins, t.shape) == (width, height, bins, shape) {
                // A change of levels remakes only the multiresolution buffer, not the grid.
                if t.multires.layout.levels() != levels {
                    let p = &self.pipelines;
                    t.multires = ctx.scoped("allocating the multiresolution buffer", || {
                        MultiresTargets::new(ctx, &p.multires.level_layout, &p.grid(shape).occlusion.level_layout, width, height, levels)
                    })?;
                }
                return Ok(());
            }
        }
        self.view.targets = None;
        self.pipelines.add_grid(ctx, shape)?;
        self.view.targets = Some(ViewTargets::new(ctx, &self.pipelines, layout, shape, levels, range)?);
        Ok(())
    }

    /// Records a whole frame of `method` into the caller's `encoder`, in the paper's order, and
    /// returns: nothing is submitted and nothing waited for. The AO is then in
    /// [`Renderer::ao_output`] once the caller has submitted the encoder. Resources are made on
    /// the first frame and when the size, bins or levels change, and reused otherwise.
    ///
    /// The frame's constants are written with `Queue::write_buffer`, which takes effect at the
    /// next submission: submit each frame's encoder before recording the next frame. Per-stage
    /// times, with [`Renderer::set_frame_timing`], arrive a few frames later through
    /// [`Renderer::frame_timings`].
    pub fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        geometry: &SceneGeometry,
        view: &View,
        settings: &Settings,
        method: Method,
    ) -> Result<()> {
        self.view.external_gbuffer = None;
        self.timer.set_enabled(self.frame_timing);
        self.record_passes(encoder, geometry, view, settings, Some(method), None, false)?;
        let crop = self.view.crop;
        let ctx = &self.ctx;
        if self.view.output.as_ref().is_none_or(|(t, _)| (t.width(), t.height()) != (crop.width, crop.height)) {
            let texture = ctx.scoped("allocating the AO output", || {
                texture_2d(
                    ctx,
                    "vsao_ao_output",
                    crop.width,
                    crop.height,
                    crate::occlusion::VISIBILITY_FORMAT,
                    wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
                )
            })?;
            let view = texture.create_view(&Default::default());
            self.view.output = Some((texture, view));
        }
        let (output, _) = self.view.output.as_ref().expect("just made");
        let t = self.view.targets.as_ref().expect("the frame made its targets");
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
        if self.frame_timing {
            self.timer.copy_for_later(&self.ctx, encoder);
        }
        Ok(())
    }

    /// The AO of the frames [`Renderer::encode`] records, to bind in the caller's own passes:
    /// visibility in [0, 1] (1 on background), one texel per pixel of the requested view, with
    /// `TEXTURE_BINDING` usage. `None` before the first frame.
    pub fn ao_output(&self) -> Option<AoOutput<'_>> {
        self.view.ao_output()
    }

    /// Records a frame of `method` for another view, `state`, into `encoder`, as
    /// [`Renderer::encode`] does for the renderer's own: the pipelines are shared, the targets and
    /// the AO output (`state.ao_output()`) are the view's. Frames of other views are not timed:
    /// [`Renderer::frame_timings`] stays the renderer's own view's. Several views may be recorded
    /// into one encoder; each writes its constants into its own targets.
    pub fn encode_view(
        &mut self,
        state: &mut ViewState,
        encoder: &mut wgpu::CommandEncoder,
        geometry: &SceneGeometry,
        view: &View,
        settings: &Settings,
        method: Method,
    ) -> Result<()> {
        // The timer's ring takes a frame as submitted once the next is recorded, which frames of
        // several views in one encoder are not: only the own view's frames are timed.
        let timing = std::mem::replace(&mut self.frame_timing, false);
        std::mem::swap(&mut self.view, state);
        let recorded = self.encode(encoder, geometry, view, settings, method);
        std::mem::swap(&mut self.view, state);
        self.frame_timing = timing;
        recorded
    }

    /// Computes AO over the whole guard-banded frame instead of only the image and the margin the
    /// denoiser reads (off by default). The image is the same either way; a check of that, and
    /// of what the band's shading would cost.
    #[doc(hidden)]
    pub fn set_shade_guard_band(&mut self, on: bool) {
        self.shade_guard_band = on;
    }

    /// Times the stages of the frames [`Renderer::encode`] records, where the device has
    /// timestamp queries; off by default.
    pub fn set_frame_timing(&mut self, on: bool) {
        self.frame_timing = on;
    }

    /// Per-stage GPU times of the most recent recorded frame whose timestamps have come back,
    /// a few frames behind, without waiting; `None` until one has (or with timing off).
    pub fn frame_timings(&mut self) -> Option<StageTimings> {
        self.timer.latest(&self.ctx).cloned()
    }

    /// Renders one frame of `method` and waits for it.
    pub fn render(&mut self, geometry: &SceneGeometry, view: &View, settings: &Settings, method: Method) -> Result<FrameStats> {
        self.record_frame(geometry, view, settings, Some(method))
    }

    /// Runs the G-buffer and voxelization stages only (for `vsao voxelize` and voxel checks).
    pub fn voxelize(&mut self, geometry: &SceneGeometry, view: &View, settings: &Settings) -> Result<FrameStats> {
        self.record_frame(geometry, view, settings, None)
    }

    /// Records the frame in the paper's order, up to occlusion when `method` is given.
    fn record_frame(&mut self, geometry: &SceneGeometry, view: &View, settings: &Settings, method: Option<Method>) -> Result<FrameStats> {
        self.view.external_gbuffer = None;
        self.record(geometry, view, settings, method, None)
    }

    /// Renders `method` over a G-buffer the caller has already drawn, instead of vsao's own
    /// G-buffer pass: `depth_vs` is `R32Float` view depth (distance along the camera's forward
    /// axis, 0 on background) and `normal_vs` is `Rgba16Float` view-space normals, both of the
    /// view's size with `TEXTURE_BINDING` usage. The voxelization still draws `geometry`.
    pub fn render_with_gbuffer(
        &mut self,
        geometry: &SceneGeometry,
        view: &View,
        settings: &Settings,
        method: Method,
        depth_vs: &wgpu::Texture,
        normal_vs: &wgpu::Texture,
    ) -> Result<FrameStats> {
        if let Some(g) = settings.guard_band.filter(|&g| g > 0.0) {
            return Err(Error::Setting(format!(
                "`guard_band` {g}: a caller's G-buffer covers the view alone, with no guard band; set it to 0 or leave it to the rule"
            )));
        }
        for (name, tex, format) in [("depth_vs", depth_vs, DEPTH_VS_FORMAT), ("normal_vs", normal_vs, NORMAL_VS_FORMAT)] {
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
        self.view.external_gbuffer = Some(depth_vs.clone());
        self.record(geometry, view, settings, Some(method), Some((depth_vs, normal_vs)))
    }

    /// Records the frame into an encoder of its own, submits it and waits for it: the blocking
    /// path of the CLI, the tests and the benchmarks, which read back every result.
    fn record(
        &mut self,
        geometry: &SceneGeometry,
        view: &View,
        settings: &Settings,
        method: Option<Method>,
        external: Option<(&wgpu::Texture, &wgpu::Texture)>,
    ) -> Result<FrameStats> {
        self.timer.set_enabled(true);
        let mut encoder = self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("vsao_frame") });
        let serialize = self.serialize_stages;
        let recorded = self.record_passes(&mut encoder, geometry, view, settings, method, external, serialize)?;
        self.timer.resolve(&mut encoder);
        self.ctx.scoped("recording the frame", || self.ctx.queue.submit([encoder.finish()]))?;
        self.ctx.wait()?;
        let timings = self.timer.read(&self.ctx)?;
        let t = self.view.targets.as_mut().expect("the frame made its targets");
        let mut range = recorded.range;
        if recorded.fit_view {
            range = DepthFitPass::read(&self.ctx, recorded.external_fit.as_ref().unwrap_or(&t.depth_fit))?;
            t.grid.range = range;
        }
        let plan = &geometry.voxel.plan;
        let voxels = VoxelStats {
            components: plan.counts,
            layers: plan.layers.len(),
            united: plan.needs_scratch() && t.union_scratch.is_some(),
            capped: plan.capped,
        };
        Ok(FrameStats {
            range,
            depth_range: settings.depth_range,
            guard_band: recorded.guard_band,
            timings,
            stage_wall_ms: serialize.then_some(recorded.wall),
            voxels,
        })
    }

    /// Records the frame's passes, in the paper's order, into `encoder`. With `serialize`, each
    /// stage is submitted and waited for before the next (benchmarks; see
    /// [`Renderer::set_serialize_stages`]), and its wall-clock time kept.
    #[allow(clippy::too_many_arguments)]
    fn record_passes(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        geometry: &SceneGeometry,
        view: &View,
        settings: &Settings,
        method: Option<Method>,
        external: Option<(&wgpu::Texture, &wgpu::Texture)>,
        serialize: bool,
    ) -> Result<Recorded> {
        settings.validate()?;
        view.camera.validate()?;
        // The G-buffer and the voxels cover the guard-banded view, AO only the requested one and
        // the denoiser's margin (FrameUniforms::with_active_image); read-backs crop to it.
        let band = if external.is_some() { 0.0 } else { self.guard_band(view, &geometry.bounds, settings) };
        let (wide, (mx, my)) = view.with_guard_band(band);
        let (asked_width, asked_height) = (view.width, view.height);
        let view = &wide;
        self.check_size(view.width, view.height, settings.bins, settings.levels).map_err(|e| match e {
            Error::Setting(m) if (mx, my) != (0, 0) => Error::Setting(format!(
                "{m} (the {asked_width}x{asked_height} image widened by `guard_band` {band}; a smaller band or size fits)"
            )),
            e => e,
        })?;
        let unclipped_near = self.unclipped_near();
        // The view fit starts from the scene's, which bounds it (see crate::depth_fit).
        let cpu_mode = if settings.depth_range == DepthRange::FitView { DepthRange::FitScene } else { settings.depth_range };
        let range = Renderer::bin_range(view, &geometry.bounds, cpu_mode, unclipped_near);
        let voxels = method.is_none_or(|m| m.uses_voxels());
        let fit_view = settings.depth_range == DepthRange::FitView && voxels;

        // What the frame needs and no frame has made: pipelines, targets, bind groups.
        self.ensure_targets(view.width, view.height, settings.bins, settings.levels, range)?;
        self.view.crop = Crop { x: mx, y: my, width: view.width - 2 * mx, height: view.height - 2 * my };
        let variant = Variant::of(settings);
        let ctx = &self.ctx;
        let shape = self.view.targets.as_ref().expect("targets were just made").shape;
        self.pipelines.prepare(ctx, shape, geometry, method, variant)?;
        if method.is_some_and(|m| m.uses_voxels()) {
            self.view.variant = variant;
        }
        let t = self.view.targets.as_mut().expect("targets were just made");
        t.prepare(ctx, &self.pipelines, geometry, method, external)?;

        // The frame's constants, written with the queue: they take effect at the submission,
        // ahead of every command recorded below.
        t.grid.range = range;
        let mut uniforms = frame_uniforms(view, range, settings, &t.grid.layout, &t.pyramid.layout, t.pyramid.base);
        if !self.shade_guard_band {
            let c = self.view.crop;
            uniforms = uniforms.with_active_image(c.x, c.y, c.width, c.height);
        }
        ctx.queue.write_buffer(&t.frame_buffer, 0, bytemuck::bytes_of(&uniforms));
        if fit_view {
            let cam = view.camera;
            let nearest = if unclipped_near { MIN_BIN_NEAR * cam.far } else { cam.near };
            t.depth_fit(external.is_some()).start(ctx, nearest, cam.far);
        }
        if let (true, Some(scratch)) = (voxels, &mut t.union_scratch) {
            scratch.write_extents(ctx, &geometry.voxel.plan, view);
        }
        if method == Some(Method::Vsao) {
            t.multires.write_uniforms(ctx, settings, self.max_dispatch_groups);
        }

        self.timer.reset();
        let mut wall: std::collections::BTreeMap<&'static str, f64> = crate::timing::STAGES.iter().map(|&s| (s, 0.0)).collect();
        let mut since = std::time::Instant::now();
        // With `serialize_stages`, each stage is submitted and waited for before the next, and
        // its wall-clock time kept.
        let mut cut = |encoder: &mut wgpu::CommandEncoder, stage: &'static str| -> Result<()> {
            if serialize {
                let done = std::mem::replace(encoder, ctx.device.create_command_encoder(&Default::default()));
                ctx.scoped("recording the frame", || ctx.queue.submit([done.finish()]))?;
                ctx.wait()?;
                let now = std::time::Instant::now();
                *wall.get_mut(stage).expect("known stage") += (now - since).as_secs_f64() * 1e3;
                since = now;
            }
            Ok(())
        };
        let frame = Frame { geometry, settings, method, variant, external: external.is_some(), fit_view };
        record_frame(&self.pipelines, t, &frame, encoder, &mut self.timer, &mut cut)?;
        let external_fit = (fit_view && external.is_some()).then(|| t.depth_fit(true).clone());
        Ok(Recorded { range, fit_view, external_fit, wall, guard_band: band })
    }

    /// Replaces the last frame's voxel grid with `raw` (the raw-dump layout of
    /// [`Renderer::read_voxels`]) and rebuilds the column pyramid over it: for checking the
    /// occlusion pass's traversal on grids of the caller's making, with [`Renderer::trace_segments`].
    pub fn load_voxels(&mut self, raw: &[u32]) -> Result<()> {
        let t = self.view.targets.as_ref().ok_or_else(|| Error::Gpu("no frame has been rendered yet".into()))?;
        let l = t.grid.layout;
        let expected = (l.width * l.height * l.words) as usize;
        if self.view.crop.x != 0 || self.view.crop.y != 0 {
            return Err(Error::Setting("loading a voxel grid needs a frame rendered without a guard band".into()));
        }
        if raw.len() != expected {
            return Err(Error::Setting(format!("a voxel grid of {} words; expected {expected}", raw.len())));
        }
        t.grid.write_raw(&self.ctx, raw);
        let mut encoder = self.ctx.device.create_command_encoder(&Default::default());
        self.timer.reset();
        self.pipelines.grid(t.shape).pyramid.record(&mut encoder, &t.frame_group, &t.voxel_group, &t.pyramid, &mut self.timer);
        self.ctx.scoped("rebuilding the column pyramid", || self.ctx.queue.submit([encoder.finish()]))?;
        self.ctx.wait()
    }

    /// Traverses each query's segment through the current voxel grid with the last frame's
    /// settings (radius, traversal, bins) and returns where the occlusion pass would stop and how
    /// many cells it visited. A debugging and testing facility.
    pub fn trace_segments(&self, queries: &[TraceQuery]) -> Result<Vec<TraceResult>> {
        let t = self.targets()?;
        self.pipelines.grid(t.shape).occlusion.trace(&self.ctx, &t.frame_group, &t.occlusion_voxels, self.view.variant, queries)
    }

    /// How the last frame's voxel grid and column pyramid were laid out in buffers.
    pub fn grid_shape(&self) -> Result<GridShape> {
        Ok(self.targets()?.shape)
    }

    /// The last frame's column pyramid, in [`crate::pyramid`]'s layout.
    pub fn read_pyramid(&self) -> Result<Vec<u32>> {
        let t = self.targets()?;
        let bytes = self.ctx.read_buffer(t.pyramid.buffer.as_ref().unwrap_or(&t.grid.slabs[0]))?;
        let base = t.pyramid.base as usize;
        Ok(bytemuck::cast_slice::<u8, u32>(&bytes)[base..base + t.pyramid.layout.total_words as usize].to_vec())
    }

    fn targets(&self) -> Result<&ViewTargets> {
        self.view.targets.as_ref().ok_or_else(|| Error::Gpu("no frame has been rendered yet".into()))
    }

    /// The depths the last frame's bins span (after the view's fit, once a frame has been waited
    /// for; [`Renderer::encode`]'s frames keep the range set on the CPU).
    pub fn last_bin_range(&self) -> Result<BinRange> {
        Ok(self.targets()?.grid.range)
    }

    /// Where the requested image starts in the last frame's guard-banded targets (the G-buffer
    /// textures of [`Renderer::gbuffer_textures`], the multiresolution buffer), in pixels; (0, 0)
    /// without a guard band.
    pub fn output_origin(&self) -> (u32, u32) {
        (self.view.crop.x, self.view.crop.y)
    }

    /// The last frame's multiresolution buffer (method `vsao`): its layout and every texel as
    /// `[concave curvature, depth discontinuity, AO, flags]`, over the guard-banded frame.
    pub fn read_multires(&self) -> Result<(crate::multires::MultiresLayout, Vec<[f32; 4]>)> {
        let t = self.targets()?;
        Ok((t.multires.layout.clone(), t.multires.read(&self.ctx)?))
    }

    /// vsao's own G-buffer textures (view depth, view-space normals) of the last frame, over the
    /// guard-banded frame.
    pub fn gbuffer_textures(&self) -> Result<(&wgpu::Texture, &wgpu::Texture)> {
        let t = self.targets()?;
        Ok((&t.gbuffer.depth_vs, &t.gbuffer.normal_vs))
    }

    /// The last frame's view depth (0 on background): vsao's G-buffer, or the caller's; cropped to
    /// the requested image when a guard band widened the frame.
    pub fn read_depth(&self) -> Result<AoImage> {
        let t = self.targets()?;
        let bytes = self.ctx.read_texture(self.view.external_gbuffer.as_ref().unwrap_or(&t.gbuffer.depth_vs))?;
        let value = self.view.crop.apply(bytemuck::cast_slice::<u8, f32>(&bytes), t.width, 1);
        let covered = value.iter().map(|&d| d > 0.0).collect();
        Ok(AoImage { width: self.view.crop.width, height: self.view.crop.height, value, covered })
    }

    /// The last frame's AO: visibility in [0, 1], covered where the G-buffer has geometry.
    pub fn read_ao(&self) -> Result<AoImage> {
        let t = self.targets()?;
        let bytes = self.ctx.read_texture(&t.visibility)?;
        let value = self.view.crop.apply(bytemuck::cast_slice::<u8, f32>(&bytes), t.width, 1);
        let covered = self.read_depth()?.covered;
        Ok(AoImage { width: self.view.crop.width, height: self.view.crop.height, value, covered })
    }

    /// The last frame's view-space normals (zero on background).
    pub fn read_normals(&self) -> Result<Vec<Vec3>> {
        let t = self.targets()?;
        let bytes = self.ctx.read_texture(&t.gbuffer.normal_vs)?;
        let halves = self.view.crop.apply(bytemuck::cast_slice::<u8, u16>(&bytes), t.width, 4);
        Ok(halves.chunks_exact(4).map(|h| Vec3::new(f16(h[0]), f16(h[1]), f16(h[2]))).collect())
    }

    /// The last frame's voxel grid in the raw-dump layout, cropped to the requested image, with
    /// its bin range.
    pub fn read_voxels(&self) -> Result<(Vec<u32>, BinRange)> {
        let t = self.targets()?;
        let raw = t.grid.read_raw(&self.ctx)?;
        Ok((self.view.crop.apply(&raw, t.width, t.grid.layout.words as usize), t.grid.range))
    }
}

/// What one frame records, settled before recording.
struct Frame<'a> {
    geometry: &'a SceneGeometry,
    settings: &'a Settings,
    /// `None`: the G-buffer and the voxelization only.
    method: Option<Method>,
    variant: Variant,
    /// The caller's G-buffer stands in for vsao's own (`render_with_gbuffer`).
    external: bool,
    /// The bins are fitted to what the view sees, on the GPU.
    fit_view: bool,
}

/// The frame, in the paper's order: G-buffer → (view fit) → voxelize → (pyramid) → occlusion, by
/// the method's passes (for `vsao`: curvature → refine → occlusion → upsample → gather) →
/// denoise. It only records: it reads the pipelines and the view's targets, which were made and
/// written for this frame beforehand, and changes neither. `cut` ends each stage (with
/// serialized stages, it submits it and waits).
fn record_frame(
    p: &Pipelines,
    t: &ViewTargets,
    f: &Frame,
    encoder: &mut wgpu::CommandEncoder,
    timer: &mut GpuTimer,
    cut: &mut dyn FnMut(&mut wgpu::CommandEncoder, &'static str) -> Result<()>,
) -> Result<()> {
    let frame = &t.frame_group;
    let size = (t.width, t.height);
    let external = t.external.as_ref().filter(|_| f.external);
    let inputs = external.map_or(&t.occlusion_inputs, |e| &e.inputs);
    if !f.external {
        p.gbuffer.record(encoder, frame, f.geometry, &t.gbuffer, timer);
        cut(encoder, "gbuffer")?;
    }
    if f.fit_view {
        p.depth_fit.record(encoder, frame, &t.frame_buffer, t.depth_fit(f.external), size, timer);
        cut(encoder, "gbuffer")?;
    }
    let g = p.grid(t.shape);
    if f.method.is_none_or(|m| m.uses_voxels()) {
        let targets =
            VoxelizeTargets { grid: &t.grid, slabs: &t.voxel_group, scratch: t.union_scratch.as_ref(), target: &t.dummy_target.1 };
        g.voxelize.record(encoder, frame, targets, f.geometry, f.settings.voxelizer, timer);
        cut(encoder, "voxelize")?;
        if f.method.is_some() && f.settings.traversal == Traversal::Exact {
            g.pyramid.record(encoder, frame, &t.voxel_group, &t.pyramid, timer);
            cut(encoder, "pyramid")?;
        }
    }
    match f.method {
        None => return Ok(()),
        Some(Method::VsaoFull) => {
            g.occlusion.record_full(encoder, f.variant, frame, &t.occlusion_voxels, inputs, size, timer);
            cut(encoder, "occlusion")?;
        }
        Some(Method::Ssao) => {
            p.screen_space.record_ssao(encoder, [frame, inputs], size, timer);
            cut(encoder, "occlusion")?;
        }
        Some(Method::Gtao) => {
            p.screen_space.record_gtao(encoder, [frame, inputs], size, timer);
            cut(encoder, "occlusion")?;
        }
        Some(Method::Vbao) => {
            let layer = &t.one_layer_group.as_ref().expect("prepared for vbao").1;
            p.screen_space.record_vbao(encoder, [frame, inputs, layer], false, size, timer);
            cut(encoder, "occlusion")?;
        }
        Some(Method::Vbao2Layer) => {
            let (layer, group) = t.second_layer.as_ref().expect("prepared for vbao-2layer");
            p.gbuffer.record_second(encoder, frame, f.geometry, layer, timer);
            cut(encoder, "gbuffer")?;
            p.screen_space.record_vbao(encoder, [frame, inputs, group], true, size, timer);
            cut(encoder, "occlusion")?;
        }
        Some(Method::Vsao) => {
            let m = &t.multires;
            p.multires.record_metrics(encoder, frame, inputs, m, timer);
            cut(encoder, "curvature")?;
            p.multires.record_refine(encoder, frame, inputs, m, timer);
            cut(encoder, "refine")?;
            g.occlusion.record_levels(encoder, f.variant, frame, &t.occlusion_voxels, inputs, m, timer);
            cut(encoder, "occlusion")?;
            p.multires.record_upsample(encoder, frame, inputs, m, timer);
            cut(encoder, "upsample")?;
            p.multires.record_gather(encoder, frame, inputs, m, timer);
            cut(encoder, "gather")?;
        }
    }
    if f.settings.denoise > 0 {
        let groups = external.map_or(&t.denoise_groups, |e| &e.denoise);
        p.denoise.record(encoder, frame, groups, &t.visibility, &t.denoise_scratch, f.settings.denoise, timer);
        cut(encoder, "denoise")?;
    }
    Ok(())
}

/// IEEE half to f32.
fn f16(bits: u16) -> f32 {
    half::f16::from_bits(bits).to_f32()
}

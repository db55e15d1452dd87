//! Every pass's pipelines, made once per device and added to only for what no frame has needed.

use crate::denoise::DenoisePass;
use crate::depth_fit::DepthFitPass;
use crate::error::Result;
use crate::gbuffer::GBufferPass;
use crate::geometry::SceneGeometry;
use crate::gpu::GpuContext;
use crate::multires::{level_layout, MultiresPass};
use crate::occlusion::{inputs_layout, OcclusionPass, Variant};
use crate::pyramid::PyramidPass;
use crate::screen_space::ScreenSpacePass;
use crate::settings::Settings;
#[cfg(feature = "testing")]
use crate::shader::ShaderSource;
use crate::temporal::TemporalPass;
use crate::voxelize::{GridShape, VoxelizePass};
use crate::world_grid::WorldGridPass;
#[cfg(feature = "testing")]
use crate::{denoise, depth_fit, gbuffer, multires, occlusion, pyramid, screen_space, temporal, voxelize, world_grid};

use super::Method;

/// Every shader module the pipelines are made from, those of the passes that bind the grid for
/// grids of `shape`: the sources exactly as the passes make their modules from them, which
/// `tests/layouts.rs` validates with naga.
#[cfg(feature = "testing")]
pub fn shader_sources(shape: GridShape) -> Vec<ShaderSource> {
    vec![
        gbuffer::shader(),
        voxelize::raster_shader(shape.slabs),
        voxelize::resolve_shader(shape.slabs),
        pyramid::shader(shape),
        occlusion::shader(shape),
        multires::shader(),
        screen_space::shader(),
        denoise::shader(),
        depth_fit::shader(),
        world_grid::shader(),
        temporal::shader(),
    ]
}

/// The passes that bind the voxel grid, built for its shape: their shaders declare exactly the
/// grid's slabs, and the pyramid's own buffer only where it has one (see
/// [`crate::voxelize::slab_wgsl`]). Built for one slab with the pyramid in it with the renderer,
/// and again only when a frame's grid needs another shape.
pub(crate) struct GridPasses {
    pub shape: GridShape,
    pub voxelize: VoxelizePass,
    pub pyramid: PyramidPass,
    pub occlusion: OcclusionPass,
}

impl GridPasses {
    fn new(
        ctx: &GpuContext,
        frame_layout: &wgpu::BindGroupLayout,
        inputs_layout: &wgpu::BindGroupLayout,
        counters_layout: &wgpu::BindGroupLayout,
        top_up_layout: &wgpu::BindGroupLayout,
        shape: GridShape,
    ) -> Result<GridPasses> {
        ctx.scoped("creating the pipelines", || {
            let voxelize = VoxelizePass::new(ctx, frame_layout, counters_layout, shape.slabs);
            let pyramid = PyramidPass::new(ctx, frame_layout, &voxelize.slab_layout, shape);
            let occlusion = OcclusionPass::new(ctx, frame_layout, level_layout(ctx, false), inputs_layout.clone(), top_up_layout, shape);
            GridPasses { shape, voxelize, pyramid, occlusion }
        })
    }
}

/// Every pass's pipelines and the layouts they share, made once per device. They are added to
/// only when a frame needs what no frame has needed yet: a draw's vertex stride, an occlusion
/// variant, another grid shape, other constants of a baseline; recording a frame only reads them.
pub(crate) struct Pipelines {
    pub frame_layout: wgpu::BindGroupLayout,
    pub inputs_layout: wgpu::BindGroupLayout,
    /// The work counters' group of the voxelization's counting pass ([`crate::counters`]).
    pub counters_layout: wgpu::BindGroupLayout,
    pub gbuffer: GBufferPass,
    /// The passes that bind the grid, one set per grid shape that a view's targets have had.
    pub grids: Vec<GridPasses>,
    pub multires: MultiresPass,
    pub screen_space: ScreenSpacePass,
    pub denoise: DenoisePass,
    pub depth_fit: DepthFitPass,
    pub temporal: TemporalPass,
    /// The world grid's build, made on the first frame that needs a world grid.
    pub world_grid: std::sync::OnceLock<WorldGridPass>,
    /// What the occlusion pass binds as the world grid when the frame has none, and as the work
    /// counters when they are off.
    pub no_world_grid: wgpu::Buffer,
    pub no_counters: wgpu::Buffer,
}

impl Pipelines {
    pub fn new(ctx: &GpuContext) -> Result<Pipelines> {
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
        let counters_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vsao_counters_layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: false },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let (gbuffer, multires, screen_space, denoise, depth_fit, temporal) = ctx.scoped("creating the pipelines", || {
            (
                GBufferPass::new(ctx, &frame_layout),
                MultiresPass::new(ctx, &frame_layout, &inputs_layout, level_layout(ctx, true)),
                ScreenSpacePass::new(ctx, &frame_layout, &inputs_layout),
                DenoisePass::new(ctx, &frame_layout),
                DepthFitPass::new(ctx, &frame_layout),
                TemporalPass::new(ctx, &frame_layout),
            )
        })?;
        let shape = GridShape { slabs: 1, pyramid_in_grid: true };
        let grids = vec![GridPasses::new(ctx, &frame_layout, &inputs_layout, &counters_layout, &temporal.top_up_layout, shape)?];
        let small = |label| {
            ctx.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 16,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            })
        };
        let (no_world_grid, no_counters) = (small("vsao_no_world_grid"), small("vsao_no_counters"));
        Ok(Pipelines {
            frame_layout,
            inputs_layout,
            counters_layout,
            gbuffer,
            grids,
            multires,
            screen_space,
            denoise,
            depth_fit,
            temporal,
            world_grid: std::sync::OnceLock::new(),
            no_world_grid,
            no_counters,
        })
    }

    /// Makes the passes that bind a grid of `shape`, unless they are made.
    pub fn add_grid(&mut self, ctx: &GpuContext, shape: GridShape) -> Result<()> {
        if !self.grids.iter().any(|g| g.shape == shape) {
            let (frame, inputs, counters) = (&self.frame_layout, &self.inputs_layout, &self.counters_layout);
            self.grids.push(GridPasses::new(ctx, frame, inputs, counters, &self.temporal.top_up_layout, shape)?);
        }
        Ok(())
    }

    /// The passes that bind a grid of `shape` (made by [`Pipelines::add_grid`]).
    pub fn grid(&self, shape: GridShape) -> &GridPasses {
        self.grids.iter().find(|g| g.shape == shape).expect("the grid's passes were made with its targets")
    }

    /// Whether geometry in front of the near plane is voxelized (see [`crate::voxelize`]).
    pub fn unclipped_near(&self) -> bool {
        self.grids[0].voxelize.unclipped_near
    }

    /// Makes what a frame of `method` over `geometry` with `settings` draws with that no frame
    /// has needed: raster pipelines for its draws' strides (and the second depth layer's, for
    /// vbao-2layer), the occlusion pipelines of its variant, and the baselines' and the
    /// upsampling's pipelines for other constants than the last frame's.
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        shape: GridShape,
        geometry: &SceneGeometry,
        method: Option<Method>,
        settings: &Settings,
        variant: Variant,
    ) -> Result<()> {
        let second_layer = method == Some(Method::Vbao2Layer);
        let grid = self.grids.iter_mut().find(|g| g.shape == shape).expect("the grid's passes were made with its targets");
        let (gbuffer, voxelize) = (&mut self.gbuffer, &mut grid.voxelize);
        let counting = variant.counters && method.is_some_and(|m| m.uses_voxels());
        let new = geometry.draws.iter().any(|d| {
            let (p, n) = (d.positions.stride, d.normals.stride);
            !gbuffer.has(p, n) || !voxelize.has(p) || (second_layer && !gbuffer.has_second(p, n)) || (counting && !voxelize.has_counts(p))
        });
        if new {
            ctx.scoped("creating the pipelines for the draws' strides", || {
                for d in &geometry.draws {
                    gbuffer.prepare(ctx, d.positions.stride, d.normals.stride);
                    voxelize.prepare(ctx, d.positions.stride);
                    if counting {
                        voxelize.prepare_counts(ctx, d.positions.stride);
                    }
                    if second_layer {
                        gbuffer.prepare_second(ctx, d.positions.stride, d.normals.stride);
                    }
                }
            })?;
        }
        match method {
            Some(Method::Vsao | Method::VsaoFull) => grid.occlusion.prepare(ctx, variant, settings.history > 0 && settings.top_up > 0)?,
            Some(Method::Gtao) if self.screen_space.gtao_constants != settings.gtao => {
                self.screen_space.set_gtao_constants(ctx, settings.gtao)?
            }
            Some(Method::Vbao | Method::Vbao2Layer) if self.screen_space.vbao_constants != settings.vbao => {
                self.screen_space.set_vbao_constants(ctx, settings.vbao)?
            }
            _ => {}
        }
        let upsampling = (self.multires.coarse_blend, self.multires.surface_aware);
        if method == Some(Method::Vsao) && upsampling != (settings.coarse_blend, settings.surface_aware) {
            let pass = &mut self.multires;
            ctx.scoped("rebuilding the upsampling pipeline", || pass.set_upsampling(ctx, settings.coarse_blend, settings.surface_aware))?;
        }
        Ok(())
    }
}

//! One view's GPU state: its targets, made for its size, with the bind groups over them, and the
//! AO output of its frames.

use crate::denoise::{DenoiseGroups, DenoiseTiles};
use crate::depth_fit::DepthFitTargets;
use crate::error::Result;
use crate::frame::{BinRange, FrameUniforms};
use crate::gbuffer::{GBuffer, SecondLayer};
use crate::geometry::SceneGeometry;
use crate::gpu::GpuContext;
use crate::multires::MultiresTargets;
use crate::occlusion::{visibility_texture, Variant, VISIBILITY_FORMAT};
use crate::pyramid::PyramidTargets;
use crate::settings::Settings;
use crate::voxelize::{GridShape, SlabBuffers, UnionScratch, VoxelGrid, VoxelLayout, VoxelizePass};
use bytemuck::Zeroable;

use super::pipelines::Pipelines;
use super::{AoOutput, CallerGBuffer, Method};

/// One view's GPU state: its targets (made for its size on its first frame), the AO output of
/// its frames, and what its last frame was. A [`crate::Renderer`] holds one for the frames of
/// [`crate::Renderer::encode`] and [`crate::Renderer::render`]; an engine with several views
/// (split screen, a reflection, a second camera) keeps one `ViewTargets` a view and records each
/// with [`crate::Renderer::encode_view`], every view sharing the renderer's pipelines.
pub struct ViewTargets {
    pub(crate) sized: Option<Targets>,
    /// The image within its guard-banded targets: margins and size, in pixels.
    pub(crate) crop: Crop,
    /// The occlusion pipelines' variant of the last frame that ran them.
    pub(crate) variant: Variant,
    /// The AO output of [`crate::Renderer::encode`], the requested image's size, and its texture view.
    pub(crate) output: Option<(wgpu::Texture, wgpu::TextureView)>,
    /// The caller's depth texture when the last frame used one (see [`CallerGBuffer`]).
    pub(crate) caller_depth: Option<wgpu::Texture>,
}

impl Default for ViewTargets {
    fn default() -> Self {
        ViewTargets { sized: None, crop: Crop::default(), variant: Variant::of(&Settings::default()), output: None, caller_depth: None }
    }
}

impl ViewTargets {
    /// A view with nothing made yet: its first frame makes its targets.
    pub fn new() -> ViewTargets {
        ViewTargets::default()
    }

    /// The bytes of GPU memory the view's history takes (`Settings::history`): 16 a pixel of its
    /// targets while its frames keep one, else 0.
    pub fn history_bytes(&self) -> u64 {
        self.sized
            .as_ref()
            .filter(|t| t.history.is_some())
            .map_or(0, |t| u64::from(t.width) * u64::from(t.height) * crate::temporal::HISTORY_BYTES_PER_PIXEL)
    }

    /// Drops the view's history (`Settings::history`): its next frame takes none, as after
    /// [`crate::FrameInput::with_camera_cut`].
    pub fn reset_history(&mut self) {
        if let Some(h) = self.sized.as_mut().and_then(|t| t.history.as_mut()) {
            h.seen = None;
        }
    }

    /// The AO of this view's frames, as [`crate::Renderer::ao_output`] gives the renderer's own.
    pub fn ao_output(&self) -> Option<AoOutput<'_>> {
        self.output.as_ref().map(|(texture, texture_view)| AoOutput { texture, texture_view, format: VISIBILITY_FORMAT })
    }
}

/// Where the requested image lies in the (guard-banded) targets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Crop {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl Crop {
    /// The crop's pixels of a row-major image `full_width` wide with `per_pixel` values a pixel.
    pub fn apply<T: Copy>(&self, data: &[T], full_width: u32, per_pixel: usize) -> Vec<T> {
        let mut out = Vec::with_capacity((self.width * self.height) as usize * per_pixel);
        for y in self.y..self.y + self.height {
            let start = ((y * full_width + self.x) as usize) * per_pixel;
            out.extend_from_slice(&data[start..start + self.width as usize * per_pixel]);
        }
        out
    }
}

/// A view's targets at one size, bin count and level count, and the bind groups over them.
/// Made on the view's first frame and again when its size or bins change (a change of levels
/// remakes only the multiresolution buffer); what only some frames bind is made on the first
/// frame that binds it ([`Targets::prepare`]).
pub(crate) struct Targets {
    pub width: u32,
    pub height: u32,
    pub bins: u32,
    /// The grid's shape, which picks the passes that bind it.
    pub shape: GridShape,
    pub frame_buffer: wgpu::Buffer,
    pub frame_group: wgpu::BindGroup,
    pub gbuffer: GBuffer,
    pub grid: VoxelGrid,
    pub voxel_group: wgpu::BindGroup,
    pub pyramid: PyramidTargets,
    /// The colour target the voxelization's raster passes need and never write, and its view.
    pub dummy_target: (wgpu::Texture, wgpu::TextureView),
    pub visibility: wgpu::Texture,
    /// The denoiser's bind groups over vsao's own G-buffer (and its second texture).
    pub denoise_groups: DenoiseGroups,
    /// The denoiser's tiles and their dispatch, which the multiresolution upsampling writes.
    pub denoise_tiles: DenoiseTiles,
    pub occlusion_voxels: wgpu::BindGroup,
    /// The world grid and the work counters `occlusion_voxels` binds (the pipelines' empty ones
    /// when there are none).
    pub world_grid: wgpu::Buffer,
    pub counters: wgpu::Buffer,
    /// The last frame's world grid and constants, for reading the grid back.
    pub world_layout: Option<crate::world_grid::WorldGridLayout>,
    pub uniforms: FrameUniforms,
    pub occlusion_inputs: wgpu::BindGroup,
    pub multires: MultiresTargets,
    /// Made on the first frame whose geometry has more than one parity layer.
    pub union_scratch: Option<UnionScratch>,
    /// The view fit over vsao's own G-buffer.
    pub depth_fit: DepthFitTargets,
    /// The bind groups over the last caller's G-buffer.
    pub caller: Option<CallerGroups>,
    /// vbao-2layer's second depth layer and VBAO's group over it, made on its first frame (and
    /// again for another first layer); VBAO's group over the first layer, for one layer.
    pub second_layer: Option<(SecondLayer, wgpu::BindGroup)>,
    pub one_layer_group: Option<(wgpu::Texture, wgpu::BindGroup)>,
    /// The view's history, while its frames keep one (`temporal`).
    pub history: Option<crate::temporal::History>,
}

/// Bind groups over a caller's G-buffer textures, kept while the same textures come back.
#[derive(Clone)]
pub(crate) struct CallerGroups {
    depth: wgpu::Texture,
    normal: wgpu::Texture,
    geometric: wgpu::Texture,
    pub inputs: wgpu::BindGroup,
    pub denoise: DenoiseGroups,
    pub fit: DepthFitTargets,
}

impl Targets {
    /// The targets of a `layout` grid (its size and bins) of `shape`, with `levels`
    /// multiresolution levels, over `pipelines`' layouts.
    pub fn new(
        ctx: &GpuContext,
        pipelines: &Pipelines,
        layout: VoxelLayout,
        shape: GridShape,
        levels: u32,
        range: BinRange,
    ) -> Result<Targets> {
        let (width, height, bins) = (layout.width, layout.height, layout.bins);
        let passes = pipelines.grid(shape);
        let pyramid_layout = crate::pyramid::PyramidLayout::new(width, height, bins);
        let pyramid_bytes = if shape.pyramid_in_grid { pyramid_layout.bytes() } else { 0 };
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
            let grid = VoxelGrid::new(ctx, layout, range, pyramid_bytes, pyramid_layout.mask_words);
            let pyramid = passes.pyramid.targets(ctx, pyramid_layout, &grid.slabs[0], (layout.slab_bytes() / 4) as u32);
            let (world_grid, counters) = (pipelines.no_world_grid.clone(), pipelines.no_counters.clone());
            let voxel_group =
                grid.bind_group(ctx, &passes.voxelize.slab_layout, voxelize_buffers(&grid, &counters), "vsao_voxelize_slab_group");
            let occlusion_voxels = grid.bind_group(
                ctx,
                &passes.occlusion.slab_layout,
                occlusion_buffers(&pyramid, &world_grid, &counters),
                "vsao_occlusion_slab_group",
            );
            let gbuffer = GBuffer::new(ctx, width, height);
            let depth_fit = pipelines.depth_fit.targets(ctx, &gbuffer.depth_vs);
            let visibility = visibility_texture(ctx, width, height);
            let occlusion_inputs =
                passes.occlusion.inputs(ctx, &gbuffer.depth_vs, &gbuffer.normal_vs, &gbuffer.geometric_normal_vs, &visibility);
            let denoise_scratch = visibility_texture(ctx, width, height);
            let denoise_tiles = DenoiseTiles::new(ctx, width, height);
            let denoise_groups =
                pipelines.denoise.groups(ctx, &gbuffer.depth_vs, &gbuffer.normal_vs, &visibility, &denoise_scratch, &denoise_tiles);
            let dummy = VoxelizePass::dummy_target(ctx, width, height);
            let dummy_view = dummy.create_view(&Default::default());
            let (level_layout, occlusion_layout) = (&pipelines.multires.level_layout, &passes.occlusion.level_layout);
            let multires = MultiresTargets::new(ctx, level_layout, occlusion_layout, (width, height), levels, &denoise_tiles);
            Targets {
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
                denoise_groups,
                denoise_tiles,
                occlusion_voxels,
                world_grid,
                counters,
                world_layout: None,
                uniforms: FrameUniforms::zeroed(),
                occlusion_inputs,
                multires,
                union_scratch: None,
                depth_fit,
                caller: None,
                second_layer: None,
                one_layer_group: None,
                history: None,
            }
        })
    }

    /// Makes what a frame of `method` over `geometry` binds and no earlier frame made: the
    /// groups over a caller's G-buffer, the union scratch grid, VBAO's group over the first depth
    /// layer, and vbao-2layer's second layer.
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        pipelines: &Pipelines,
        geometry: &SceneGeometry,
        method: Option<Method>,
        caller: Option<CallerGBuffer>,
    ) -> Result<()> {
        if let Some(CallerGBuffer { depth_vs, normal_vs, geometric_normal_vs }) = caller {
            // Without geometric normals the shading normals stand in: no direction of their
            // hemisphere points below them.
            let geometric = geometric_normal_vs.unwrap_or(normal_vs);
            // Made for a caller's textures once, and again only when they change.
            if self.caller.as_ref().is_none_or(|e| (&e.depth, &e.normal, &e.geometric) != (depth_vs, normal_vs, geometric)) {
                let scratch = &self.denoise_groups.scratch;
                self.caller = Some(CallerGroups {
                    depth: depth_vs.clone(),
                    normal: normal_vs.clone(),
                    geometric: geometric.clone(),
                    inputs: pipelines.grid(self.shape).occlusion.inputs(ctx, depth_vs, normal_vs, geometric, &self.visibility),
                    denoise: pipelines.denoise.groups(ctx, depth_vs, normal_vs, &self.visibility, scratch, &self.denoise_tiles),
                    fit: pipelines.depth_fit.targets(ctx, depth_vs),
                });
            }
        }
        let voxels = method.is_none_or(|m| m.uses_voxels());
        // The union pass binds the grid's slabs and as many of the scratch's.
        let bindable = 2 * self.grid.layout.slabs <= ctx.device.limits().max_storage_buffers_per_shader_stage;
        if voxels && geometry.voxel.plan.needs_scratch() && bindable && self.union_scratch.is_none() {
            let (pass, layout, range) = (&pipelines.grid(self.shape).voxelize, self.grid.layout, self.grid.range);
            let masks = self.grid.masks.as_ref().expect("the frame's grid has word masks");
            let counters = &pipelines.no_counters;
            self.union_scratch =
                Some(ctx.scoped("allocating the union scratch grid", || UnionScratch::new(ctx, pass, layout, range, masks, counters))?);
        }
        let first = caller.map_or(&self.gbuffer.depth_vs, |c| c.depth_vs);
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

    /// Binds `world` and `counters` as the occlusion pass's world grid and work counters, and
    /// `counters` as the voxelization's, unless they are bound.
    pub fn bind_world_grid(&mut self, ctx: &GpuContext, pipelines: &Pipelines, world: &wgpu::Buffer, counters: &wgpu::Buffer) {
        if &self.world_grid == world && &self.counters == counters {
            return;
        }
        let passes = pipelines.grid(self.shape);
        let buffers = occlusion_buffers(&self.pyramid, world, counters);
        self.occlusion_voxels = self.grid.bind_group(ctx, &passes.occlusion.slab_layout, buffers, "vsao_occlusion_slab_group");
        if &self.counters != counters {
            let buffers = voxelize_buffers(&self.grid, counters);
            self.voxel_group = self.grid.bind_group(ctx, &passes.voxelize.slab_layout, buffers, "vsao_voxelize_slab_group");
        }
        self.world_grid = world.clone();
        self.counters = counters.clone();
    }

    /// The depth fit's targets of a frame over vsao's own G-buffer, or over the caller's.
    pub fn depth_fit(&self, caller: bool) -> &DepthFitTargets {
        if caller {
            &self.caller.as_ref().expect("prepared for the caller's G-buffer").fit
        } else {
            &self.depth_fit
        }
    }
}

/// What the voxelization's slab group binds beside the slabs: the grid's word masks and the work
/// counters (the resolves').
fn voxelize_buffers<'a>(grid: &'a VoxelGrid, counters: &'a wgpu::Buffer) -> SlabBuffers<'a> {
    SlabBuffers { masks: grid.masks.as_ref(), counters: Some(counters), ..Default::default() }
}

/// What the occlusion pass's slab group binds beside the slabs: the pyramid's own buffer, the
/// world grid and the work counters.
fn occlusion_buffers<'a>(pyramid: &'a PyramidTargets, world: &'a wgpu::Buffer, counters: &'a wgpu::Buffer) -> SlabBuffers<'a> {
    SlabBuffers { pyramid: pyramid.buffer.as_ref(), world: Some(world), counters: Some(counters), masks: None }
}

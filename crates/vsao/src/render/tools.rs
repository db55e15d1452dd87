//! What tools (the CLI, the benchmarks, the tests) ask of a renderer beyond an engine's frames.

use super::record::Job;
use super::{FrameStats, Renderer};
use crate::camera::View;
use crate::error::Result;
use crate::geometry::SceneGeometry;
use crate::settings::Settings;

/// A renderer's tool side ([`Renderer::tools`]): a voxelization alone, the occlusion's work
/// counters, and the device's size limits.
pub struct Tools<'a> {
    pub(super) renderer: &'a mut Renderer,
}

impl Tools<'_> {
    /// Runs the G-buffer and voxelization stages only and waits for them (for `vsao voxelize` and
    /// voxel checks).
    pub fn voxelize(&mut self, geometry: &SceneGeometry, view: &View, settings: &Settings) -> Result<FrameStats> {
        self.renderer.render_job(&Job { geometry, view, settings, method: None, gbuffer: None, sequence: Default::default() })
    }

    /// Counts the occlusion pass's work in the frames that follow (`on`), or stops (see
    /// [`crate::counters`]): frames without counters run none of their code. Each frame starts
    /// the counts afresh; [`Tools::read_counters`] reads the last frame's.
    pub fn set_counters(&mut self, on: bool) -> Result<()> {
        let ctx = &self.renderer.shared.ctx;
        let layout = &self.renderer.shared.pipelines.counters_layout;
        self.renderer.shared.counters = if on {
            Some(ctx.scoped("allocating the work counters", || {
                let buffer = ctx.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("vsao_counters"),
                    size: 4 * crate::counters::COUNTER_WORDS as u64,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("vsao_counters_group"),
                    layout,
                    entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
                });
                (buffer, group)
            })?)
        } else {
            None
        };
        Ok(())
    }

    /// The last frame's work counters, while they are on (`None` when they are off), with the
    /// column pyramid's when the last frame of a voxel method built one (the exact traversal).
    pub fn read_counters(&self) -> Result<Option<crate::counters::OcclusionCounters>> {
        let Some((buffer, _)) = &self.renderer.shared.counters else { return Ok(None) };
        let bytes = self.renderer.shared.ctx.read_buffer(buffer)?;
        let mut counters = crate::counters::OcclusionCounters::from_words(bytemuck::cast_slice(&bytes));
        let pyramid_built = self.renderer.own.variant.traversal == crate::settings::Traversal::Exact;
        if let Some(t) = self.renderer.own.sized.as_ref().filter(|_| pyramid_built) {
            if let Some(masks) = &t.grid.masks {
                let words = self.renderer.shared.ctx.read_buffer(masks)?;
                counters.add_pyramid(&t.pyramid.layout, bytemuck::cast_slice(&words));
            }
        }
        Ok(Some(counters))
    }

    /// Checks an image size, bin count and multiresolution level count against the device's
    /// limits, naming what is exceeded.
    pub fn check_size(&self, width: u32, height: u32, bins: u32, levels: u32) -> Result<()> {
        self.renderer.shared.check_size(width, height, bins, levels)
    }
}

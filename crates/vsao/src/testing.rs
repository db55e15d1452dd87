//! Knobs that let small tests run the paths only large frames take, and direct access to the
//! traversal (feature `testing`). None changes an image.

/// The CPU models, layouts and constants that the tests check each GPU stage against, by the
/// stage's module.
pub mod denoise {
    pub use crate::denoise::model::*;
    pub use crate::shader::DENOISE_TILE as TILE;
}
pub mod frame {
    pub use crate::frame::{pattern_seed, ACTIVE_MARGIN, FRAME_CYCLE};
}
pub mod gbuffer {
    pub use crate::gbuffer::GBuffer;
}
pub mod multires {
    pub use crate::multires::{level_samples, MultiresLayout};
    pub use crate::shader::{COVERED, MARKED, OTHER_SURFACE_WEIGHT, SAME_SURFACE_COS, SAME_SURFACE_RELATIVE, VALID};
}
pub mod occlusion {
    pub use crate::occlusion::TraceQuery;
    pub use crate::shader::{MAX_TRAVERSAL_CELLS, SELF_MARGIN_BINS, VOXEL_FOOTPRINT_PX};
}
pub mod pyramid {
    pub use crate::pyramid::{reduce_cpu, PyramidLayout};
}
pub mod sampling {
    pub use crate::sampling::{cosine_direction, gpu_pixel_jitter, tangent_frame};
    pub use crate::shader::GOLDEN;
}
pub mod shaders {
    pub use crate::render::shader_sources;
    pub use crate::shader::{ShaderSource, WgslFile};
    pub use crate::voxelize::GridShape;
}
pub mod screen_space {
    pub use crate::shader::GTAO_PIXEL_TOO_CLOSE;
}
pub mod temporal {
    pub use crate::shader::TemporalUniforms;
    pub use crate::temporal::model::*;
    pub use crate::temporal::{top_up_directions, ONE_PASS_DIRECTIONS};

    pub use crate::shader::{LIST_WORKGROUP, TOP_UP_SEED};

    /// The constants the temporal stage takes for a moving camera from `prev` to `now` with
    /// `settings` (`vsao-full`) and no reset, with or without motion vectors
    /// (`temporal::temporal_uniforms`).
    pub fn uniforms(prev: &crate::View, now: &crate::View, settings: &crate::Settings, motion: bool) -> TemporalUniforms {
        let settings = *settings;
        let seen = |view: &crate::View| crate::temporal::Seen { view: *view, settings, method: crate::Method::VsaoFull, caller: false };
        crate::temporal::temporal_uniforms(&seen(now), Some(&seen(prev)), None, motion, &[], u16::MAX as u32)
    }

    /// The renderer's own view's history texels as its last frame wrote them, over its whole
    /// targets, unpacked ([`unpack`]); `None` without a history.
    pub fn read_history(r: &crate::Renderer) -> crate::Result<Option<Vec<[f32; 4]>>> {
        let Some(h) = r.own.sized.as_ref().and_then(|t| t.history.as_ref()) else { return Ok(None) };
        let far = h.seen.as_ref().map_or(1.0, |s| s.view.camera.far);
        let bytes = r.context().read_texture(&h.textures[h.last])?;
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes);
        Ok(Some(words.chunks_exact(2).map(|w| unpack([w[0], w[1]], far)).collect()))
    }
}
pub mod voxelize {
    pub use crate::voxelize::{voxelize_cpu, voxelize_cpu_plan, CpuShell, CpuVoxels, VoxelLayout, MAX_SLABS, SINGLE_BINDING_BYTES};
}
pub mod world_grid {
    pub use crate::world_grid::{coarse_bits, voxelize_cpu, WorldGridLayout};
}

use crate::error::{Error, Result};
use crate::occlusion::{TraceQuery, TraceResult};
use crate::render::Renderer;

/// Splits voxel grids larger than `bytes` into the fewest slabs of at most `bytes` each
/// (default [`crate::voxelize::SINGLE_BINDING_BYTES`]); `0` splits as far as it goes, which lets
/// small tests run the path that large grids take. The image is the same either way.
pub fn set_single_binding_bytes(r: &mut Renderer, bytes: u64) {
    if bytes != r.shared.single_binding_bytes {
        r.shared.single_binding_bytes = bytes;
        r.own.sized = None;
    }
}

/// Caps indirect dispatches at `groups` workgroups a dimension, below the device's limit: lets
/// small tests run the rows-of-workgroups path that only very long lists of texels take.
pub fn set_max_dispatch_groups(r: &mut Renderer, groups: u32) {
    let limit = r.shared.ctx.device.limits().max_compute_workgroups_per_dimension;
    r.shared.max_dispatch_groups = groups.clamp(1, limit);
}

/// Computes AO over the whole guard-banded frame instead of only the image and the margin the
/// denoiser reads (off by default): the image is the same either way.
pub fn set_shade_guard_band(r: &mut Renderer, on: bool) {
    r.shared.shade_guard_band = on;
}

/// Replaces the last frame's voxel grid with `raw` (the raw-dump layout of
/// [`crate::readback::LastFrame::read_voxels`]) and rebuilds the column pyramid over it: for
/// checking the occlusion pass's traversal on grids of the caller's making, with
/// [`trace_segments`].
pub fn load_voxels(r: &mut Renderer, raw: &[u32]) -> Result<()> {
    let t = r.own.sized.as_ref().ok_or(Error::NoFrame)?;
    let l = t.grid.layout;
    let expected = (l.width * l.height * l.words) as usize;
    if r.own.crop.x != 0 || r.own.crop.y != 0 {
        return Err(Error::Setting("loading a voxel grid needs a frame rendered without a guard band".into()));
    }
    if raw.len() != expected {
        return Err(Error::Setting(format!("a voxel grid of {} words; expected {expected}", raw.len())));
    }
    let shared = &mut r.shared;
    t.grid.write_raw(&shared.ctx, raw);
    let mut encoder = shared.ctx.device.create_command_encoder(&Default::default());
    shared.timer.reset();
    shared.pipelines.grid(t.shape).pyramid.record(&mut encoder, &t.frame_group, &t.voxel_group, &t.pyramid, &mut shared.timer);
    shared.ctx.scoped("rebuilding the column pyramid", || shared.ctx.queue.submit([encoder.finish()]))?;
    shared.ctx.wait()
}

/// Traverses each query's segment through the current voxel grid with the last frame's
/// settings (radius, traversal, bins) and returns where the occlusion pass would stop and how
/// many cells it visited.
pub fn trace_segments(r: &Renderer, queries: &[TraceQuery]) -> Result<Vec<TraceResult>> {
    let t = r.own.sized.as_ref().ok_or(Error::NoFrame)?;
    let occlusion = &r.shared.pipelines.grid(t.shape).occlusion;
    occlusion.trace(&r.shared.ctx, &t.frame_group, &t.occlusion_voxels, &t.occlusion_inputs, r.own.variant, queries)
}

/// Builds `geometry`'s world grid for `settings` ([`Renderer::update_world_grid`]) and reads it
/// back: its layout and its buffer's words (the voxels', then the blocks'), for checking against
/// [`crate::world_grid::voxelize_cpu`] and [`crate::world_grid::coarse_bits`].
pub fn read_world_grid(
    r: &mut Renderer,
    geometry: &crate::SceneGeometry,
    settings: &crate::Settings,
) -> Result<(crate::world_grid::WorldGridLayout, Vec<u32>)> {
    r.update_world_grid(geometry, settings)?;
    let shared = &mut r.shared;
    let grid = shared.world_grids.get(&shared.ctx, &shared.pipelines, geometry, settings)?;
    let bytes = r.shared.ctx.read_buffer(&grid.buffer)?;
    let words: &[u32] = bytemuck::cast_slice(&bytes);
    Ok((grid.layout, words[..grid.layout.all_words() as usize].to_vec()))
}

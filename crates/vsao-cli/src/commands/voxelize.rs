//! `vsao voxelize`: the voxel grid of a view, as little-endian words, and its depth range.

use serde_json::json;
use vsao::image_io;
use vsao::settings::{DepthRange, Voxelizer};
use vsao::{Result, SceneGeometry, Settings};

use super::shared::{check_outputs, load, renderer, scene_input, write_json};
use crate::args::VoxelizeArgs;

pub(super) fn run(a: VoxelizeArgs) -> Result<()> {
    check_outputs(&[Some(a.output.as_path()), a.meta.as_deref()], &scene_input(&a.scene))?;
    let loaded = load(&a.scene)?;
    let defaults = Settings::default();
    let settings = Settings {
        bins: a.bins,
        depth_range: a.depth_range.as_deref().map_or(Ok(defaults.depth_range), DepthRange::parse)?,
        voxelizer: a.voxelizer.as_deref().map_or(Ok(defaults.voxelizer), Voxelizer::parse)?,
        ..Settings::paper()
    };
    vsao::settings::validate_bins(a.bins)?;
    let mut r = renderer()?;
    let geometry = SceneGeometry::upload(r.context(), &loaded.scene.mesh)?;
    let stats = r.tools().voxelize(&geometry, &loaded.view, &settings)?;
    let (grid, range) = r.last_frame().read_voxels()?;
    image_io::write_atomic(&a.output, |w| w.write_all(le_bytes(&grid).as_slice()))?;
    if let Some(m) = &a.meta {
        let j = json!({"width": loaded.view.width, "height": loaded.view.height, "bins": a.bins, "near": range.near, "far": range.far,
                       "voxelizer": settings.voxelizer.name(), "timings_ms": stats.timings.to_json()});
        write_json(m, &j)?;
    }
    let occupied: u64 = grid.iter().map(|w| w.count_ones() as u64).sum();
    eprintln!("vsao: {} occupied voxels of {} -> {}", occupied, grid.len() as u64 * 32, a.output.display());
    Ok(())
}

/// Little-endian bytes of the grid, whatever the host's byte order.
fn le_bytes(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

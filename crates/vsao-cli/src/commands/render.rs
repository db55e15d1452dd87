//! `vsao render`: one frame of AO to PNG, with the EXR, depth, shaded image, stats and the
//! stages' debug images on request.

use std::path::Path;

use serde_json::json;
use vsao::camera::View;
use vsao::debug::{debug_images, shade, DebugImage};
use vsao::error::Param;
use vsao::image_io;
use vsao::settings::MAX_SEQUENCE_FRAMES;
use vsao::{Error, FrameStats, Method, Renderer, Result, SceneGeometry, Settings};

use super::shared::{check_outputs, load, renderer, scene_input, settings, write_json, Loaded};
use crate::args::RenderArgs;

pub(super) fn run(a: RenderArgs) -> Result<()> {
    check_outputs(
        &[Some(a.output.as_path()), a.exr.as_deref(), a.depth_out.as_deref(), a.stats.as_deref(), a.shaded.as_deref()],
        &scene_input(&a.scene),
    )?;
    if let Some(d) = &a.debug {
        if !d.is_dir() {
            return Err(Error::Io { path: d.clone(), reason: "the --debug folder does not exist".into() });
        }
    }
    if let Some(d) = &a.sequence {
        if !d.is_dir() {
            return Err(Error::Io { path: d.clone(), reason: "the --sequence folder does not exist".into() });
        }
    }
    let frames = match a.temporal {
        Some(n) if !(1..=MAX_SEQUENCE_FRAMES).contains(&n) => {
            return Err(Error::invalid(Param::Temporal, format!("{n} is outside [1, {MAX_SEQUENCE_FRAMES}]")))
        }
        Some(n) => n,
        None => 1,
    };
    let orbit = a.orbit.unwrap_or(0.0);
    if !orbit.is_finite() {
        return Err(Error::invalid(Param::Orbit, format!("{orbit} must be a finite number of degrees")));
    }
    let method = a.ao.method;
    let loaded = load(&a.scene)?;
    let mut ao_args = a.ao.clone();
    if a.temporal.is_some() && !ao_args.preset_given {
        ao_args.preset = vsao::Preset::Temporal;
    }
    let settings = settings(&ao_args, loaded.default_radius)?;
    // Refused before anything is rendered or written.
    let slice = a.debug_slice.unwrap_or(settings.bins / 2);
    if slice >= settings.bins {
        return Err(Error::invalid(Param::DebugSlice, format!("{slice} is outside [0, {})", settings.bins)));
    }
    let mut r = renderer()?;
    let geometry = SceneGeometry::upload(r.context(), &loaded.scene.mesh)?;
    // Frame i of a sequence from its own camera along the orbit; a still image is frame 0.
    let mut stats = None;
    for i in 0..frames {
        let view = View::new(loaded.view.camera.orbit_frame(orbit, i, frames), loaded.view.width, loaded.view.height);
        stats = Some(r.render(&vsao::FrameInput::new(&geometry, &view, &settings, method).with_frame_index(i))?);
        if let Some(dir) = &a.sequence {
            image_io::write_ao_png(&dir.join(format!("frame_{i:03}.png")), &r.last_frame().read_ao()?)?;
        }
    }
    let stats = stats.expect("at least one frame");
    let ao = r.last_frame().read_ao()?;
    image_io::write_ao_png(&a.output, &ao)?;
    if let Some(p) = &a.exr {
        image_io::write_exr(p, &ao)?;
    }
    if let Some(p) = &a.depth_out {
        image_io::write_exr(p, &r.last_frame().read_depth()?)?;
    }
    if let Some(p) = &a.shaded {
        let shaded = shade(&ao, &r.last_frame().read_normals()?);
        image_io::write_rgb_png(p, shaded.width, shaded.height, &shaded.rgb)?;
    }
    if let Some(p) = &a.stats {
        let mut j = stats_json(&r, &loaded, &settings, method, &stats);
        j["history"] = json!(settings.history);
        if let Some(n) = a.temporal {
            j["temporal"] = json!({ "frames": n, "orbit_deg": orbit });
        }
        write_json(p, &j)?;
    }
    if let Some(dir) = &a.debug {
        write_debug(&r, dir, slice, method)?;
    }
    let sequence = match a.temporal {
        Some(n) => format!(", frame {} of {n} (history {}, orbit {orbit}°)", n - 1, settings.history),
        None => String::new(),
    };
    eprintln!(
        "vsao: {} {}x{} {} bins, {} samples, {}, radius {:.4}, guard band {:.0}%{}{sequence}: mean visibility {:.4} -> {}",
        method.name(),
        loaded.view.width,
        loaded.view.height,
        settings.bins,
        settings.samples,
        settings.traversal_label(),
        settings.radius,
        stats.guard_band * 100.0,
        stats.world_grid.as_ref().map_or(String::new(), |w| format!(
            ", world grid {}×{}×{} of {} ({:.1} MiB, built in {:.0} ms)",
            w.dims[0],
            w.dims[1],
            w.dims[2],
            w.voxel,
            w.bytes as f64 / (1 << 20) as f64,
            w.build_ms
        )),
        ao.mean_covered().unwrap_or(f64::NAN),
        a.output.display()
    );
    Ok(())
}

fn stats_json(r: &Renderer, loaded: &Loaded, s: &Settings, method: Method, stats: &FrameStats) -> serde_json::Value {
    let mut j = json!({
        "method": method.name(),
        "scene": loaded.scene.name,
        "triangles": loaded.scene.mesh.triangle_count(),
        "boundary_edges": loaded.scene.boundary_edges,
        "bins": s.bins,
        "samples": s.samples,
        "traversal": s.traversal.name(),
        "steps": s.steps,
        "denoise": s.denoise,
        "guard_band": stats.guard_band,
        "thickness": s.thickness,
        "components": {
            "closed": stats.voxels.components.closed,
            "open": stats.voxels.components.open,
            "nearly_closed": stats.voxels.components.nearly_closed,
            "parity_layers": stats.voxels.layers,
            "united": stats.voxels.united,
            "capped": stats.voxels.capped,
        },
        "radius": s.radius,
        "estimator": s.estimator.name(),
        "voxelizer": s.voxelizer.name(),
        "seed": s.seed,
        "levels": s.levels,
        "curvature_threshold": s.curvature_threshold,
        "depth_threshold": s.depth_threshold,
        "surface_aware": s.surface_aware,
        "world_grid": stats.world_grid.as_ref().map(|w| json!({
            "dims": w.dims,
            "voxel": w.voxel,
            "bytes": w.bytes,
            "triangles": w.triangles,
            "build_ms": w.build_ms,
            "skipped_draws": w.skipped_draws,
        })),
        "depth_range": {
            "mode": stats.depth_range.name(),
            "near": stats.range.near,
            "far": stats.range.far,
        },
        "width": loaded.view.width,
        "height": loaded.view.height,
        "adapter": r.context().adapter_label(),
        "timings_ms": stats.timings.to_json(),
    });
    if method == Method::Gtao {
        j["gtao"] = s.gtao.to_json();
    }
    j
}

/// The stages' images (see [`vsao::debug`]): normals and depth; with `voxels`, the voxel count
/// and a slice; for method vsao, curvature, discontinuity and the level each pixel's AO was
/// computed at; with the world grid, whether it holds what each pixel shows; with a history, the
/// frames each pixel averages.
fn write_debug(r: &Renderer, dir: &Path, slice: u32, method: Method) -> Result<()> {
    let mut images = vec![DebugImage::Normals, DebugImage::Depth];
    if method.uses_voxels() {
        images.extend([DebugImage::VoxelCount, DebugImage::VoxelSlice(slice)]);
    }
    if method == Method::Vsao {
        images.extend([DebugImage::Curvature, DebugImage::Discontinuity, DebugImage::Refinement]);
    }
    if r.last_frame().has_world_grid() {
        images.push(DebugImage::WorldGrid);
    }
    if r.last_frame().read_history_frames()?.is_some() {
        images.push(DebugImage::History);
    }
    for (which, image) in images.iter().zip(debug_images(r, &images)?) {
        image_io::write_rgb_png(&dir.join(which.file_name()), image.width, image.height, &image.rgb)?;
    }
    Ok(())
}

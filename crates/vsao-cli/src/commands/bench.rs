//! `vsao bench`: each stage's GPU and wall-clock time over a list of bin counts, beside GTAO's
//! and the reference's, with the occlusion's work counters on request.

use std::fmt::Write as _;

use serde_json::json;
use vsao::camera::View;
use vsao::compare::compare;
use vsao::error::Param;
use vsao::image_io;
use vsao::timing::Stage;
use vsao::{Error, Method, Result, SceneGeometry, Settings};

use super::shared::{check_outputs, load, renderer, scene_input, settings, write_json};
use crate::args::BenchArgs;

/// Warm-up frames `bench` renders before timing.
const WARMUP_FRAMES: u32 = 2;
/// How far the camera turns a frame with `--temporal`, about the target: every pixel moves.
const TEMPORAL_ORBIT_DEG_PER_FRAME: f32 = 0.5;

pub(super) fn run(a: BenchArgs) -> Result<()> {
    check_outputs(&[a.json.as_deref()], &scene_input(&a.scene))?;
    if a.frames == 0 {
        return Err(Error::invalid(Param::Frames, "must be at least 1"));
    }
    let bins_entry = vsao::settings::setting("bins").expect("in the table");
    let bins_list = match a.ao.values("bins") {
        None => vec![512, 384, 256, 128],
        Some(values) => values
            .iter()
            .map(|v| match bins_entry.parse(v)? {
                vsao::settings::Value::Integer(b) => vsao::settings::validate_bins(b).map(|()| b),
                _ => unreachable!("bins are integers"),
            })
            .collect::<Result<Vec<u32>>>()?,
    };
    if let Some(n) = a.temporal {
        if !(1..=vsao::settings::MAX_HISTORY).contains(&n) {
            let max = vsao::settings::MAX_HISTORY;
            return Err(Error::invalid(Param::Temporal, format!("{n} is outside [1, {max}]")));
        }
    }
    let loaded = load(&a.scene)?;
    let mut first = a.ao.clone();
    if a.temporal.is_some() && !first.preset_given {
        first.preset = vsao::Preset::Temporal;
    }
    first.given.retain(|(entry, _)| entry.name() != "bins");
    first.given.push((bins_entry, vec![bins_list[0].to_string()]));
    let base = settings(&first, loaded.default_radius)?;
    let method = a.ao.method;
    let mut r = renderer()?;
    if !r.context().has_timestamps() {
        return Err(Error::Unsupported { adapter: r.context().adapter_label(), missing: "timestamp queries, which bench needs".into() });
    }
    let geometry = SceneGeometry::upload(r.context(), &loaded.scene.mesh)?;
    let view = &loaded.view;
    let reference = if a.reference {
        eprintln!("vsao: timing the reference ({} spp, {}x{})...", base.samples, view.width, view.height);
        Some(vsao::bench::time_reference(&loaded.scene.mesh, view, base.samples, base.radius, base.seed)?)
    } else {
        None
    };
    let frames = vsao::bench::Frames { warmup: a.temporal.unwrap_or(WARMUP_FRAMES), frames: a.frames };
    // The world grid's build, timed on its own (frames reuse it).
    let world_grid = if method.uses_world_grid(&base) { Some(r.update_world_grid(&geometry, &base)?) } else { None };
    let mut report = BenchReport {
        adapter: r.context().adapter_label(),
        scene: loaded.scene.name.clone(),
        triangles: loaded.scene.mesh.triangle_count(),
        method,
        base,
        band: r.guard_band(view, &geometry.bounds, &base, method),
        frames: a.frames,
        runs: Vec::new(),
        gtao: Vec::new(),
        reference,
        world_grid,
        counters: Vec::new(),
        temporal: a.temporal,
    };
    for &bins in &bins_list {
        let s = Settings { bins, ..base };
        let frame = vsao::FrameInput::new(&geometry, view, &s, method);
        // With the voxels, GTAO on the same G-buffer, radius, guard band and denoiser, its frames
        // interleaved with vsao's: the ratio survives a noisy machine where absolute times do not.
        let run = if method.uses_voxels() {
            let camera = view.camera;
            let view_at = |i: u32| match a.temporal {
                Some(_) => View::new(camera.orbited(TEMPORAL_ORBIT_DEG_PER_FRAME * i as f32), view.width, view.height),
                None => *view,
            };
            let (run, g, ratio) = vsao::bench::time_sequence_against(&mut r, &frame, Method::Gtao, frames, &view_at)?;
            report.gtao.push((g, ratio));
            run
        } else {
            vsao::bench::time_frames(&mut r, &frame, frames)?
        };
        let mae = match &report.reference {
            Some(rt) => Some(compare(&r.last_frame().read_ao()?, &rt.image, None)?.mae),
            None => None,
        };
        report.runs.push((run, mae));
        if a.counters && matches!(method, Method::Vsao | Method::VsaoFull) {
            r.tools().set_counters(true)?;
            r.render(&frame)?;
            let mut counters = r.tools().read_counters()?.expect("counters are on");
            if s.denoise > 0 {
                let (tiles, _) = r.last_frame().read_denoise_tiles()?;
                // vsao-full filters every pixel; vsao the tiles its upsampling flagged.
                counters.add_denoise_tiles(&if method == Method::Vsao { tiles } else { vec![1; tiles.len()] });
            }
            report.counters.push(counters);
            r.tools().set_counters(false)?;
        }
    }
    // The table goes to standard output, or to stderr when the JSON does (`--json -`).
    let table = report.table(view);
    if a.json.as_deref().is_some_and(image_io::is_stdout) {
        eprint!("{table}");
    } else {
        print!("{table}");
    }
    if let Some(p) = &a.json {
        write_json(p, &report.json(view))?;
    }
    Ok(())
}

/// What `bench` measured: a run a bin count, GTAO's interleaved runs beside the voxel methods'
/// with the frame pairs' ratios, and the reference's cost.
struct BenchReport {
    adapter: String,
    scene: String,
    triangles: usize,
    method: Method,
    base: Settings,
    band: f32,
    frames: u32,
    runs: Vec<(vsao::bench::BenchRun, Option<f64>)>,
    gtao: Vec<(vsao::bench::BenchRun, vsao::bench::Spread)>,
    reference: Option<vsao::bench::ReferenceTiming>,
    world_grid: Option<vsao::WorldGridStats>,
    /// With `--counters`, a run's occlusion counters.
    counters: Vec<vsao::counters::OcclusionCounters>,
    /// With `--temporal`, the frames that warmed the history.
    temporal: Option<u32>,
}

/// Memory bandwidth the counters' estimate divides by: an NVIDIA H100 SXM's HBM3, 3.35 TB/s.
const ESTIMATE_BANDWIDTH: f64 = 3.35e12;

impl BenchReport {
    /// One row of the table: `label`, then a cell a run.
    fn row(t: &mut String, label: &str, cells: impl Iterator<Item = String>) {
        let _ = write!(t, "{label:<10}");
        for c in cells {
            let _ = write!(t, "{c:>26}");
        }
        let _ = writeln!(t);
    }

    /// The table: each stage's GPU time and wall-clock time a bin count, the frame's ratio to
    /// GTAO's, and the error against the reference.
    fn table(&self, view: &View) -> String {
        let (base, runs) = (&self.base, &self.runs);
        let mut t = String::new();
        let _ = writeln!(t, "adapter: {}", self.adapter);
        let _ = writeln!(t,
            "method: {}; scene: {} ({} triangles), {}x{}, {} samples, {}, denoise {}, radius {:.4}, guard band {:.0}%, {} voxelizer, {} estimator; {} frames, median [min-max] ms",
            self.method.name(), self.scene, self.triangles, view.width, view.height, base.samples, base.traversal_label(), base.denoise,
            base.radius, self.band * 100.0, base.voxelizer.name(), base.estimator.name(), self.frames
        );
        if let Some(n) = self.temporal {
            let _ = writeln!(
                t,
                "temporal: history {} frames, {n} frames warm before timing, the camera turning {TEMPORAL_ORBIT_DEG_PER_FRAME}° a frame",
                base.history
            );
        }
        if let Some(w) = &self.world_grid {
            let _ = writeln!(
                t,
                "world grid: {}x{}x{} voxels of {}, {:.2} MiB, built in {:.1} ms ({} triangles; once, not per frame)",
                w.dims[0],
                w.dims[1],
                w.dims[2],
                w.voxel,
                w.bytes as f64 / (1 << 20) as f64,
                w.build_ms,
                w.triangles
            );
        }
        let cell = |s: vsao::bench::Spread| format!("{:.2} [{:.2}-{:.2}]", s.median, s.min, s.max);
        Self::row(&mut t, "stage", runs.iter().map(|(run, _)| format!("{} bins", run.settings.bins)));
        for st in Stage::ALL {
            Self::row(&mut t, st.name(), runs.iter().map(|(run, _)| cell(run.stage(st))));
        }
        Self::row(&mut t, "total", runs.iter().map(|(run, _)| cell(run.total)));
        // The CPU's view of the same frames: what a frame costs the caller end to end, and each
        // stage's share (stages are submitted one by one while timed).
        Self::row(&mut t, "wall", runs.iter().map(|(run, _)| cell(run.wall)));
        if !self.gtao.is_empty() {
            Self::row(&mut t, "/ gtao", self.gtao.iter().map(|(_, r)| format!("{:.2}x [{:.2}-{:.2}]", r.median, r.min, r.max)));
            Self::row(&mut t, "gtao wall", self.gtao.iter().map(|(g, _)| cell(g.wall)));
            let _ = writeln!(t, "(gtao's frames interleaved with vsao's; / gtao: the median of the frame pairs' ratios)");
        }
        let _ = writeln!(t, "wall-clock per stage on the CPU, ms (submitted and waited for one by one):");
        for st in Stage::ALL {
            Self::row(&mut t, st.name(), runs.iter().map(|(run, _)| cell(run.stage_wall(st))));
        }
        if !self.counters.is_empty() {
            let _ = writeln!(t, "work counters of the occlusion pass and the voxelization (one frame each, the same on any adapter):");
            let c = &self.counters;
            let per = |n: u64, d: u64| n as f64 / d.max(1) as f64;
            Self::row(&mut t, "points", c.iter().map(|c| c.points.to_string()));
            Self::row(
                &mut t,
                "words/pt",
                c.iter().map(|c| format!("{:.1} (p99 {})", c.words_per_point(), c.words_per_point_quantile(0.99))),
            );
            Self::row(&mut t, "cells/dir", c.iter().map(|c| format!("{:.2}", per(c.screen_cells, c.directions))));
            Self::row(
                &mut t,
                "world/dir",
                c.iter()
                    .map(|c| format!("{:.2} ({:.0}% handed)", per(c.world_voxels, c.directions), 100.0 * per(c.handed_off, c.directions))),
            );
            Self::row(
                &mut t,
                "near/dir",
                c.iter().map(|c| {
                    format!(
                        "{:.2} texels ({:.1}% blocked)",
                        per(c.near_field_texels, c.directions),
                        100.0 * per(c.near_field_blocked, c.directions)
                    )
                }),
            );
            Self::row(&mut t, "cut short", c.iter().map(|c| c.cut_short.to_string()));
            Self::row(&mut t, "MiB read", c.iter().map(|c| format!("{:.1}", c.bytes_read() as f64 / (1 << 20) as f64)));
            Self::row(&mut t, "vox frags", c.iter().map(|c| format!("{} ({} atomics)", c.voxel_fragments, c.voxel_atomics)));
            Self::row(&mut t, "est. µs", c.iter().map(|c| format!("{:.1}", c.bytes_read() as f64 / ESTIMATE_BANDWIDTH * 1e6)));
            let mib = |words: u64| 4.0 * words as f64 / (1 << 20) as f64;
            Self::row(
                &mut t,
                "resolve MiB",
                c.iter().map(|c| format!("{:.1} read, {:.1} written", mib(c.resolve_words_read), mib(c.resolve_words_written))),
            );
            Self::row(
                &mut t,
                "pyr. MiB",
                c.iter().map(|c| format!("{:.1} read, {:.1} written", mib(c.pyramid_words_read), mib(c.pyramid_words_written))),
            );
            Self::row(&mut t, "pyr. clear", c.iter().map(|c| format!("{:.1} MiB", mib(c.pyramid_words_cleared))));
            Self::row(
                &mut t,
                "denoised",
                c.iter().map(|c| {
                    format!(
                        "{} of {} tiles ({:.0}%)",
                        c.denoise_tiles_filtered,
                        c.denoise_tiles,
                        100.0 * per(c.denoise_tiles_filtered, c.denoise_tiles)
                    )
                }),
            );
            let g = base.gtao;
            let taps = 2 * g.slices * g.steps;
            let pixels = (view.width * view.height) as f64;
            let _ = writeln!(
                t,
                "(est. µs: the voxel words read at {:.2} TB/s, an H100's memory bandwidth, an estimate that ignores caches; gtao reads {taps} depth taps a pixel (2 × {} slices × {} steps, from its constants), {:.1} MiB of 4-byte depths, est. {:.1} µs)",
                ESTIMATE_BANDWIDTH / 1e12,
                g.slices,
                g.steps,
                4.0 * taps as f64 * pixels / (1 << 20) as f64,
                4.0 * taps as f64 * pixels / ESTIMATE_BANDWIDTH * 1e6
            );
        }
        if let Some(rt) = &self.reference {
            Self::row(&mut t, "mae", runs.iter().map(|(_, mae)| format!("{:.4}", mae.unwrap_or(f64::NAN))));
            let speedups: Vec<String> =
                runs.iter().map(|(run, _)| format!("{:.1}x at {} bins", rt.total_ms() / run.total.median, run.settings.bins)).collect();
            let _ = writeln!(
                t,
                "reference: {:.1} ms on the CPU ({:.1} BVH + {:.1} trace, {:.2} Mrays/s, {} threads); speedup over it: {}",
                rt.total_ms(),
                rt.build_ms,
                rt.trace_ms,
                rt.mrays_per_s(),
                rayon::current_num_threads(),
                speedups.join(", ")
            );
        }
        t
    }

    /// The same as JSON.
    fn json(&self, view: &View) -> serde_json::Value {
        let base = &self.base;
        let by_stage = |v: &[(Stage, vsao::bench::Spread)], f: &dyn Fn(&vsao::bench::Spread) -> serde_json::Value| {
            v.iter().map(|(n, s)| (n.name().to_string(), f(s))).collect::<serde_json::Map<String, serde_json::Value>>()
        };
        let mut runs: Vec<_> = self
            .runs
            .iter()
            .map(|(run, mae)| {
                let mut j = json!({"bins": run.settings.bins, "stages_ms": by_stage(&run.stages, &|s| json!(s.median)),
                                   "stages_min_max_ms": by_stage(&run.stages, &|s| json!([s.min, s.max])), "total_ms": run.total.median,
                                   "wall_ms": run.wall.median, "stages_wall_ms": by_stage(&run.stages_wall, &|s| json!(s.median))});
                if let Some(m) = mae {
                    j["mae_vs_reference"] = json!(m);
                }
                j
            })
            .collect();
        for (run, (g, ratio)) in runs.iter_mut().zip(&self.gtao) {
            run["gtao_wall_ms"] = json!(g.wall.median);
            run["wall_ratio_to_gtao"] = json!(ratio.median);
            run["wall_ratio_to_gtao_min_max"] = json!([ratio.min, ratio.max]);
        }
        let mut j = json!({"adapter": self.adapter, "method": self.method.name(), "scene": self.scene, "width": view.width, "height": view.height,
                           "samples": base.samples, "traversal": base.traversal.name(), "steps": base.steps, "denoise": base.denoise,
                           "guard_band": self.band, "radius": base.radius, "voxelizer": base.voxelizer.name(),
                           "frames": self.frames, "history": base.history, "runs": runs});
        if let Some(n) = self.temporal {
            j["temporal"] = json!({"warm_frames": n, "orbit_deg_per_frame": TEMPORAL_ORBIT_DEG_PER_FRAME});
        }
        if !self.counters.is_empty() {
            let g = base.gtao;
            j["counters"] = json!(self
                .counters
                .iter()
                .zip(&self.runs)
                .map(|(c, (run, _))| json!({
                    "bins": run.settings.bins,
                    "points": c.points,
                    "directions": c.directions,
                    "screen_words": c.screen_words,
                    "screen_cells": c.screen_cells,
                    "world_voxels": c.world_voxels,
                    "world_words": c.world_words,
                    "cut_short": c.cut_short,
                    "handed_off": c.handed_off,
                    "near_field_texels": c.near_field_texels,
                    "near_field_blocked": c.near_field_blocked,
                    "words_per_point_mean": c.words_per_point(),
                    "words_per_point_p99": c.words_per_point_quantile(0.99),
                    "bytes_read": c.bytes_read(),
                    "voxel_fragments": c.voxel_fragments,
                    "voxel_atomics": c.voxel_atomics,
                    "resolve_words_read": c.resolve_words_read,
                    "resolve_words_written": c.resolve_words_written,
                    "estimate_us_at_3_35_tb_s": c.bytes_read() as f64 / ESTIMATE_BANDWIDTH * 1e6,
                    "pyramid_words_read": c.pyramid_words_read,
                    "pyramid_words_written": c.pyramid_words_written,
                    "pyramid_words_cleared": c.pyramid_words_cleared,
                    "denoise_tiles": c.denoise_tiles,
                    "denoise_tiles_filtered": c.denoise_tiles_filtered,
                }))
                .collect::<Vec<_>>());
            j["gtao_depth_taps_per_pixel"] = json!(2 * g.slices * g.steps);
        }
        if let Some(w) = &self.world_grid {
            j["world_grid"] = json!({"dims": w.dims, "voxel": w.voxel, "bytes": w.bytes, "triangles": w.triangles, "build_ms": w.build_ms});
        }
        if let Some(rt) = &self.reference {
            j["reference_ms"] = json!(rt.total_ms());
            j["reference_spp"] = json!(base.samples);
            j["reference_threads"] = json!(rayon::current_num_threads());
        }
        j
    }
}

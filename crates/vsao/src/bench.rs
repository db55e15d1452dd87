//! Timing frames for benchmarks: warm-up frames, then timed frames, each stage's median, min and
//! max over the timed frames from timestamp queries, with the stages submitted one by one
//! ([`Renderer::set_serialize_stages`]). `vsao bench` and the results generator share
//! this, so every published number is measured the same way.

use std::time::Instant;

use crate::camera::View;
use crate::error::{Error, Result};
use crate::geometry::SceneGeometry;
use crate::image_io::AoImage;
use crate::reference::RayScene;
use crate::render::{Method, Renderer};
use crate::scene::Mesh;
use crate::settings::Settings;
use crate::timing::{StageTimings, STAGES};

/// Median, min and max of one quantity over the timed frames, in milliseconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    /// Of a non-empty sample. The median of an even count is the upper middle value, one that was
    /// measured, not an average of two.
    pub fn of(values: &[f64]) -> Spread {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        Spread { median: v[v.len() / 2], min: v[0], max: v[v.len() - 1] }
    }
}

/// One timed configuration.
#[derive(Clone, Debug)]
pub struct BenchRun {
    pub settings: Settings,
    pub method: Method,
    pub width: u32,
    pub height: u32,
    /// Every stage of [`STAGES`], in order; 0 for the stages the method does not run.
    pub stages: Vec<(&'static str, Spread)>,
    /// Sum of the stages' GPU times.
    pub total: Spread,
    /// Wall-clock time of a whole frame on the CPU, from recording to the readback of its
    /// timestamps: a cross-check of the GPU times, and an upper bound on them.
    pub wall: Spread,
    /// Each stage's wall-clock time, stage by stage (the stages are submitted one by one): on a
    /// CPU adapter such as lavapipe, where the work runs on the CPU, the more reliable figure.
    pub stages_wall: Vec<(&'static str, Spread)>,
    /// Whether the per-stage wall-clock times, not the timestamps, stand for the stage costs: on
    /// a CPU adapter (lavapipe). There the work runs on the CPU, so its wall-clock time is its
    /// cost, while the timestamps were measured to miss the tail of a render pass's deferred
    /// rasterization (voxelize 322 ms by timestamps, 502 ms by the clock, bunny 1024², 512 bins)
    /// and, in some runs, to put a stage's time into another's.
    pub wall_is_headline: bool,
}

impl BenchRun {
    pub fn stage(&self, name: &str) -> Spread {
        find(&self.stages, name)
    }
    pub fn stage_wall(&self, name: &str) -> Spread {
        find(&self.stages_wall, name)
    }
    /// The stage's cost: its wall-clock time on a CPU adapter, else its GPU time.
    pub fn headline(&self, name: &str) -> Spread {
        if self.wall_is_headline {
            self.stage_wall(name)
        } else {
            self.stage(name)
        }
    }
    /// The frame's cost, as the sum of [`BenchRun::headline`] medians.
    pub fn headline_total(&self) -> f64 {
        STAGES.iter().map(|s| self.headline(s).median).sum()
    }
}

fn find(stages: &[(&'static str, Spread)], name: &str) -> Spread {
    stages.iter().find(|(n, _)| *n == name).map(|(_, s)| *s).unwrap_or(Spread { median: 0.0, min: 0.0, max: 0.0 })
}

/// Renders `warmup` untimed frames, then `frames` timed ones. Needs timestamp queries.
pub fn time_frames(
    r: &mut Renderer,
    geometry: &SceneGeometry,
    view: &View,
    settings: &Settings,
    method: Method,
    warmup: u32,
    frames: u32,
) -> Result<BenchRun> {
    if !r.ctx.has_timestamps() {
        return Err(Error::Unsupported { adapter: r.ctx.adapter_label(), missing: "timestamp queries, which benchmarks need".into() });
    }
    if frames == 0 {
        return Err(Error::Setting("--frames must be at least 1".into()));
    }
    // Stages submitted one by one, so that each stage's timestamps hold its own work only.
    r.set_serialize_stages(true);
    let result = (|| {
        for _ in 0..warmup {
            r.render(geometry, view, settings, method)?;
        }
        let mut timings: Vec<StageTimings> = Vec::new();
        let mut wall = Vec::new();
        let mut stage_wall = Vec::new();
        for _ in 0..frames {
            let t0 = Instant::now();
            let stats = r.render(geometry, view, settings, method)?;
            wall.push(t0.elapsed().as_secs_f64() * 1e3);
            timings.push(stats.timings);
            stage_wall.push(stats.stage_wall_ms.unwrap_or_default());
        }
        Ok((timings, wall, stage_wall))
    })();
    r.set_serialize_stages(false);
    let (timings, wall, stage_wall) = result?;
    let spread = |f: &dyn Fn(&StageTimings) -> f64| Spread::of(&timings.iter().map(f).collect::<Vec<_>>());
    let stages = STAGES.iter().map(|&st| (st, spread(&|t| t.stage_ms(st).unwrap_or(0.0)))).collect();
    let total = spread(&|t| t.total_ms().unwrap_or(0.0));
    let stages_wall = STAGES
        .iter()
        .map(|&st| (st, Spread::of(&stage_wall.iter().map(|w| w.get(st).copied().unwrap_or(0.0)).collect::<Vec<_>>())))
        .collect();
    let wall_is_headline = r.ctx.adapter_info.device_type == wgpu::DeviceType::Cpu;
    Ok(BenchRun {
        settings: *settings,
        method,
        width: view.width,
        height: view.height,
        stages,
        total,
        wall: Spread::of(&wall),
        stages_wall,
        wall_is_headline,
    })
}

/// The reference's cost for a view: BVH build plus tracing, wall-clock on the CPU.
pub struct ReferenceTiming {
    pub build_ms: f64,
    pub trace_ms: f64,
    pub rays: u64,
    pub image: AoImage,
}

impl ReferenceTiming {
    pub fn total_ms(&self) -> f64 {
        self.build_ms + self.trace_ms
    }
    pub fn mrays_per_s(&self) -> f64 {
        self.rays as f64 / (self.trace_ms * 1e3)
    }
}

/// Builds the reference's BVH and traces `spp` rays per pixel, timing both.
pub fn time_reference(mesh: &Mesh, view: &View, spp: u32, radius: f32, seed: u32) -> Result<ReferenceTiming> {
    let t0 = Instant::now();
    let scene = RayScene::new(mesh)?;
    let build_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let img = scene.render(view, spp, radius, seed, &|_| {})?;
    let trace_ms = t1.elapsed().as_secs_f64() * 1e3;
    Ok(ReferenceTiming { build_ms, trace_ms, rays: img.rays, image: img.ao })
}

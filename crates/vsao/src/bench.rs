//! Timing frames for benchmarks: warm-up frames, then timed frames, each stage's median, min and
//! max over the timed frames from timestamp queries, with the stages submitted one by one
//! (on one submission a CPU adapter's later stages can run inside an earlier one's timestamps).
//! `vsao bench` and the results generator share this, so every published number is measured the same way.

use std::time::Instant;

use crate::camera::View;
use crate::error::{Error, Param, Result};
#[cfg(feature = "reference")]
use crate::image_io::AoImage;
#[cfg(feature = "reference")]
use crate::reference::RayScene;
use crate::render::{FrameInput, Renderer, ViewTargets};
#[cfg(feature = "reference")]
use crate::scene::Mesh;
use crate::settings::Method;
use crate::settings::Settings;
use crate::timing::{Stage, StageTimings};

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
    /// Every stage of [`Stage::ALL`], in order; 0 for the stages the method does not run.
    pub stages: Vec<(Stage, Spread)>,
    /// Sum of the stages' GPU times.
    pub total: Spread,
    /// Wall-clock time of a whole frame on the CPU, from recording to the readback of its
    /// timestamps: a cross-check of the GPU times, and an upper bound on them.
    pub wall: Spread,
    /// Each stage's wall-clock time, stage by stage (the stages are submitted one by one): on a
    /// CPU adapter such as lavapipe, where the work runs on the CPU, the more reliable figure.
    pub stages_wall: Vec<(Stage, Spread)>,
    /// Whether the per-stage wall-clock times, not the timestamps, stand for the stage costs: on
    /// a CPU adapter (lavapipe). There the work runs on the CPU, so its wall-clock time is its
    /// cost, while the timestamps miss the tail of a render pass's deferred rasterization and, in
    /// some runs, put a stage's time into another's (docs/performance.md, "Timestamps on
    /// lavapipe").
    pub wall_is_headline: bool,
}

impl BenchRun {
    pub fn stage(&self, stage: Stage) -> Spread {
        find(&self.stages, stage)
    }
    pub fn stage_wall(&self, stage: Stage) -> Spread {
        find(&self.stages_wall, stage)
    }
    /// The stage's cost: its wall-clock time on a CPU adapter, else its GPU time.
    pub fn headline(&self, stage: Stage) -> Spread {
        if self.wall_is_headline {
            self.stage_wall(stage)
        } else {
            self.stage(stage)
        }
    }
    /// The frame's cost, as the sum of [`BenchRun::headline`] medians.
    pub fn headline_total(&self) -> f64 {
        Stage::ALL.iter().map(|&s| self.headline(s).median).sum()
    }
}

fn find(stages: &[(Stage, Spread)], stage: Stage) -> Spread {
    stages.iter().find(|(s, _)| *s == stage).map(|(_, s)| *s).unwrap_or(Spread { median: 0.0, min: 0.0, max: 0.0 })
}

/// One timed frame: its timestamps, its wall-clock time and each stage's.
struct Sample {
    timings: StageTimings,
    wall: f64,
    stage_wall: std::collections::BTreeMap<Stage, f64>,
}

fn sample(r: &mut Renderer, frame: &FrameInput) -> Result<Sample> {
    sample_in(r, None, frame)
}

/// One timed frame into the renderer's own view, or into `view`.
fn sample_in(r: &mut Renderer, view: Option<&mut ViewTargets>, frame: &FrameInput) -> Result<Sample> {
    let t0 = Instant::now();
    let stats = match view {
        Some(v) => r.render_view(v, frame)?,
        None => r.render(frame)?,
    };
    Ok(Sample { timings: stats.timings, wall: t0.elapsed().as_secs_f64() * 1e3, stage_wall: stats.stage_wall_ms.unwrap_or_default() })
}

/// How many frames a benchmark renders: `warmup` untimed frames, then `frames` timed ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frames {
    pub warmup: u32,
    pub frames: u32,
}

/// Runs `f` with the stages submitted one by one, so that each stage's timestamps hold its own
/// work only, after checking what benchmarks need.
fn serialized<T>(r: &mut Renderer, frames: u32, f: impl FnOnce(&mut Renderer) -> Result<T>) -> Result<T> {
    let ctx = r.context();
    if !ctx.has_timestamps() {
        return Err(Error::Unsupported { adapter: ctx.adapter_label(), missing: "timestamp queries, which benchmarks need".into() });
    }
    if frames == 0 {
        return Err(Error::invalid(Param::Frames, "must be at least 1"));
    }
    r.shared.serialize_stages = true;
    let result = f(r);
    r.shared.serialize_stages = false;
    result
}

fn summarize(r: &Renderer, frame: &FrameInput, samples: &[Sample]) -> BenchRun {
    let spread = |f: &dyn Fn(&StageTimings) -> f64| Spread::of(&samples.iter().map(|s| f(&s.timings)).collect::<Vec<_>>());
    let stages = Stage::ALL.iter().map(|&st| (st, spread(&|t| t.stage_ms(st).unwrap_or(0.0)))).collect();
    let total = spread(&|t| t.total_ms().unwrap_or(0.0));
    let stages_wall = Stage::ALL
        .iter()
        .map(|&st| (st, Spread::of(&samples.iter().map(|s| s.stage_wall.get(&st).copied().unwrap_or(0.0)).collect::<Vec<_>>())))
        .collect();
    BenchRun {
        settings: *frame.settings,
        method: frame.method,
        width: frame.view.width,
        height: frame.view.height,
        stages,
        total,
        wall: Spread::of(&samples.iter().map(|s| s.wall).collect::<Vec<_>>()),
        stages_wall,
        wall_is_headline: r.context().adapter_info.device_type == wgpu::DeviceType::Cpu,
    }
}

/// Renders `n.warmup` untimed frames, then `n.frames` timed ones. Needs timestamp queries.
pub fn time_frames(r: &mut Renderer, frame: &FrameInput, n: Frames) -> Result<BenchRun> {
    let samples = serialized(r, n.frames, |r| {
        for _ in 0..n.warmup {
            r.render(frame)?;
        }
        (0..n.frames).map(|_| sample(r, frame)).collect::<Result<Vec<_>>>()
    })?;
    Ok(summarize(r, frame, &samples))
}

/// `frame`'s method against `baseline` on the same view and settings, their frames interleaved
/// (one of each in turn, after `n.warmup` of each), so that both meet the same machine: on a CPU
/// adapter a machine's load drifts over seconds. The baseline takes the guard band `frame`
/// takes, so that both draw the same G-buffer (a baseline's own rule may give it a wider band
/// than a frame with the world grid). Returns both runs and the median of the frame pairs'
/// wall-clock ratios, method over baseline.
///
/// The baseline renders into a view of its own, so that the renderer's own view ends with the
/// method's last frame ([`Renderer::last_frame`]).
pub fn time_against(r: &mut Renderer, frame: &FrameInput, baseline: Method, n: Frames) -> Result<(BenchRun, BenchRun, Spread)> {
    time_sequence_against(r, frame, baseline, n, &|_| *frame.view)
}

/// As [`time_against`], for frames of a sequence ([`crate::Settings::history`]): the method's
/// frames carry their index, frame i's view is `view_at(i)`, and the history is warm: the
/// `n.warmup` untimed frames are the sequence's first. The baseline renders each frame's camera
/// without a history, as a still image: the cost an engine compares against.
pub fn time_sequence_against(
    r: &mut Renderer,
    frame: &FrameInput,
    baseline: Method,
    n: Frames,
    view_at: &dyn Fn(u32) -> View,
) -> Result<(BenchRun, BenchRun, Spread)> {
    let band = r.guard_band(frame.view, &frame.geometry.bounds, frame.settings, frame.method);
    let settings = crate::Settings { guard_band: Some(band), history: 0, ..*frame.settings };
    let mut base_view = ViewTargets::new();
    let pairs = serialized(r, n.frames, |r| {
        let mut pair = |r: &mut Renderer, i: u32| -> Result<(Sample, Sample)> {
            let view = view_at(i);
            let this = FrameInput { view: &view, ..*frame }.with_frame_index(i);
            let base = FrameInput { method: baseline, settings: &settings, ..this };
            Ok((sample(r, &this)?, sample_in(r, Some(&mut base_view), &base)?))
        };
        for i in 0..n.warmup {
            pair(r, i)?;
        }
        (n.warmup..n.warmup + n.frames).map(|i| pair(r, i)).collect::<Result<Vec<_>>>()
    })?;
    let ratio = Spread::of(&pairs.iter().map(|(m, b)| m.wall / b.wall).collect::<Vec<_>>());
    let (ms, bs): (Vec<Sample>, Vec<Sample>) = pairs.into_iter().unzip();
    let base = FrameInput { method: baseline, settings: &settings, ..*frame };
    Ok((summarize(r, frame, &ms), summarize(r, &base, &bs), ratio))
}

/// The reference's cost for a view: BVH build plus tracing, wall-clock on the CPU.
#[cfg(feature = "reference")]
pub struct ReferenceTiming {
    pub build_ms: f64,
    pub trace_ms: f64,
    pub rays: u64,
    pub image: AoImage,
}

#[cfg(feature = "reference")]
impl ReferenceTiming {
    pub fn total_ms(&self) -> f64 {
        self.build_ms + self.trace_ms
    }
    pub fn mrays_per_s(&self) -> f64 {
        self.rays as f64 / (self.trace_ms * 1e3)
    }
}

/// Builds the reference's BVH and traces `spp` rays per pixel, timing both.
#[cfg(feature = "reference")]
pub fn time_reference(mesh: &Mesh, view: &View, spp: u32, radius: f32, seed: u32) -> Result<ReferenceTiming> {
    let t0 = Instant::now();
    let scene = RayScene::new(mesh)?;
    let build_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let img = scene.render(view, spp, radius, seed, &|_| {})?;
    let trace_ms = t1.elapsed().as_secs_f64() * 1e3;
    Ok(ReferenceTiming { build_ms, trace_ms, rays: img.rays, image: img.ao })
}

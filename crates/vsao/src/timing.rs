//! One recorder times every pass: timestamp queries at the start and end of each pass, summed
//! per stage. Where the adapter has no timestamp queries, timings are `None`, never guessed.

use std::collections::BTreeMap;

use crate::error::Result;
use crate::gpu::GpuContext;
use crate::shader::WORKGROUP;

/// A stage of the frame, in pipeline order: the paper's (§8 table), with the view's depth fit
/// after the G-buffer, the column pyramid of the exact traversal after the voxelization and the
/// denoiser at the end. The timer sums each pass's time into its stage; stats, benchmarks, the
/// viewer's HUD and GPU captures (a debug group a stage) name them so.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    GBuffer,
    /// The bins fitted to what the view sees (`depth_fit`).
    DepthFit,
    Voxelize,
    Pyramid,
    Curvature,
    Refine,
    Occlusion,
    Upsample,
    Gather,
    /// The history blended in (`temporal`).
    Temporal,
    /// More directions where the history holds few (`temporal`, [`crate::Settings::top_up`]).
    TopUp,
    Denoise,
}

impl Stage {
    /// Every stage, in pipeline order.
    pub const ALL: [Stage; 12] = [
        Stage::GBuffer,
        Stage::DepthFit,
        Stage::Voxelize,
        Stage::Pyramid,
        Stage::Curvature,
        Stage::Refine,
        Stage::Occlusion,
        Stage::Upsample,
        Stage::Gather,
        Stage::Temporal,
        Stage::TopUp,
        Stage::Denoise,
    ];

    /// The stage's name in stats, JSON and debug groups.
    pub fn name(self) -> &'static str {
        match self {
            Stage::GBuffer => "gbuffer",
            Stage::DepthFit => "depth_fit",
            Stage::Voxelize => "voxelize",
            Stage::Pyramid => "pyramid",
            Stage::Curvature => "curvature",
            Stage::Refine => "refine",
            Stage::Occlusion => "occlusion",
            Stage::Upsample => "upsample",
            Stage::Gather => "gather",
            Stage::Denoise => "denoise",
            Stage::Temporal => "temporal",
            Stage::TopUp => "top_up",
        }
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Per-stage GPU times in milliseconds, or `None` when the adapter has no timestamp queries.
/// Stages that did not run are 0.
#[derive(Clone, Debug, PartialEq)]
pub struct StageTimings {
    pub ms: Option<BTreeMap<Stage, f64>>,
}

impl StageTimings {
    pub fn total_ms(&self) -> Option<f64> {
        self.ms.as_ref().map(|m| m.values().sum())
    }
    pub fn stage_ms(&self, stage: Stage) -> Option<f64> {
        self.ms.as_ref().map(|m| m.get(&stage).copied().unwrap_or(0.0))
    }
    /// `{"gbuffer": ms, …, "total": ms}`, with `null`s when timings are unavailable.
    pub fn to_json(&self) -> serde_json::Value {
        let mut obj = serde_json::Map::new();
        for s in Stage::ALL {
            obj.insert(s.name().into(), self.stage_ms(s).map_or(serde_json::Value::Null, Into::into));
        }
        obj.insert("total".into(), self.total_ms().map_or(serde_json::Value::Null, Into::into));
        serde_json::Value::Object(obj)
    }
}

/// Hands out timestamp-query slots to passes and reads them back per stage.
pub struct GpuTimer {
    queries: Option<(wgpu::QuerySet, wgpu::Buffer)>,
    stages: Vec<Stage>,
    capacity: u32,
    /// Timestamps written on the encoder around each pass (`TIMESTAMP_QUERY_INSIDE_ENCODERS`)
    /// rather than by the pass itself: see [`GpuTimer::compute`].
    in_encoder: bool,
    /// The end slot of the pass being recorded, when timed on the encoder.
    open: Option<u32>,
    /// Whether passes are timed at all (see [`GpuTimer::set_enabled`]).
    enabled: bool,
    /// Buffers the resolved timestamps of recorded frames are copied into, read when mapped
    /// (see [`GpuTimer::copy_for_later`]).
    ring: Vec<RingSlot>,
    /// Frames recorded through [`GpuTimer::copy_for_later`], to tell which were submitted.
    frame: u64,
    latest: Option<StageTimings>,
}

/// Timestamps that travel N frames behind: one readback buffer, the stages of the frame it
/// holds, and how far its mapping has got.
struct RingSlot {
    buffer: wgpu::Buffer,
    stages: Vec<Stage>,
    state: SlotState,
}

#[derive(Clone)]
enum SlotState {
    Free,
    /// Copied into by the frame of this number, not yet mapped.
    Copied(u64),
    /// Mapping requested; the flag is set when it is done.
    Mapping(std::sync::Arc<std::sync::atomic::AtomicBool>),
}

/// Resolved timestamps (a start and an end per pass, in `stages`' order) summed per stage.
fn per_stage(ctx: &GpuContext, stages: &[Stage], resolved: &[u8]) -> StageTimings {
    let mut ms: BTreeMap<Stage, f64> = Stage::ALL.iter().map(|&s| (s, 0.0)).collect();
    let ticks: &[u64] = bytemuck::cast_slice(&resolved[..16 * stages.len()]);
    let period_ns = ctx.queue.get_timestamp_period() as f64;
    for (k, stage) in stages.iter().enumerate() {
        let dt = ticks[2 * k + 1].saturating_sub(ticks[2 * k]);
        *ms.get_mut(stage).expect("known stage") += dt as f64 * period_ns * 1e-6;
    }
    StageTimings { ms: Some(ms) }
}

/// Readback buffers of the timestamp ring: a frame's timings are read up to this many frames later.
const RING_SLOTS: usize = 3;

impl GpuTimer {
    /// A recorder for up to `max_passes` passes in one frame.
    pub fn new(ctx: &GpuContext, max_passes: u32) -> GpuTimer {
        let queries = ctx.has_timestamps().then(|| {
            let set = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("vsao_timer_queries"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * max_passes,
            });
            let resolve = ctx.create_buffer(&wgpu::BufferDescriptor {
                label: Some("vsao_timer_resolve"),
                size: 16 * max_passes as u64,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            (set, resolve)
        });
        let in_encoder = ctx.device.features().contains(wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS);
        let ring = if queries.is_some() {
            (0..RING_SLOTS)
                .map(|k| RingSlot {
                    buffer: ctx.create_buffer(&wgpu::BufferDescriptor {
                        label: Some(&format!("vsao_timer_ring{k}")),
                        size: 16 * max_passes as u64,
                        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    }),
                    stages: Vec::new(),
                    state: SlotState::Free,
                })
                .collect()
        } else {
            Vec::new()
        };
        GpuTimer { queries, stages: Vec::new(), capacity: max_passes, in_encoder, open: None, enabled: true, ring, frame: 0, latest: None }
    }

    /// With `false`, passes are not timed: no timestamp is written.
    pub fn set_enabled(&mut self, on: bool) {
        self.enabled = on;
    }

    /// Resolves this frame's timestamps and copies them into a free readback buffer of the ring,
    /// to be read once the frame has been submitted and has run (`latest`). Never waits; when
    /// no buffer is free (the GPU is more than the ring behind), this frame's timings are dropped.
    pub fn copy_for_later(&mut self, ctx: &GpuContext, encoder: &mut wgpu::CommandEncoder) {
        self.collect_through(ctx, self.frame);
        self.frame += 1;
        let Some((set, resolve)) = &self.queries else { return };
        if self.stages.is_empty() {
            return;
        }
        let Some(slot) = self.ring.iter_mut().find(|s| matches!(s.state, SlotState::Free)) else { return };
        let n = 2 * self.stages.len() as u32;
        encoder.resolve_query_set(set, 0..n, resolve, 0);
        encoder.copy_buffer_to_buffer(resolve, 0, &slot.buffer, 0, 8 * n as u64);
        slot.stages = self.stages.clone();
        slot.state = SlotState::Copied(self.frame);
    }

    /// Maps the ring's buffers of frames up to `submitted` (frame numbers of
    /// [`GpuTimer::copy_for_later`]; a frame is taken to be submitted once the next one is being
    /// recorded) and reads those whose mapping is done. Never waits.
    pub fn collect_through(&mut self, ctx: &GpuContext, submitted: u64) {
        for slot in &mut self.ring {
            if let SlotState::Copied(f) = slot.state {
                if f <= submitted {
                    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
                    let flag = done.clone();
                    slot.buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                        if r.is_ok() {
                            flag.store(true, std::sync::atomic::Ordering::Release);
                        }
                    });
                    slot.state = SlotState::Mapping(done);
                }
            }
        }
        let _ = ctx.device.poll(wgpu::PollType::Poll);
        for slot in &mut self.ring {
            if let SlotState::Mapping(done) = &slot.state {
                if done.load(std::sync::atomic::Ordering::Acquire) {
                    let read = slot.buffer.slice(..).get_mapped_range().ok().map(|bytes| per_stage(ctx, &slot.stages, &bytes));
                    slot.buffer.unmap();
                    slot.state = SlotState::Free;
                    if read.is_some() {
                        self.latest = read;
                    }
                }
            }
        }
    }

    /// The timings of the most recent frame whose timestamps have been read, if any: reads what
    /// has arrived of the frames before the last recorded one, without waiting.
    pub fn latest(&mut self, ctx: &GpuContext) -> Option<&StageTimings> {
        self.collect_through(ctx, self.frame.saturating_sub(1));
        self.latest.as_ref()
    }

    /// Forgets the passes of the previous frame.
    pub fn reset(&mut self) {
        self.stages.clear();
    }

    fn slot(&mut self, stage: Stage) -> Option<u32> {
        if !self.enabled || self.stages.len() as u32 >= self.capacity {
            return None;
        }
        self.queries.as_ref()?;
        self.stages.push(stage);
        Some(2 * (self.stages.len() as u32 - 1))
    }

    /// Starts timing a compute pass of `stage`: the pass's own timestamp writes, or `None` after
    /// writing the start timestamp on the encoder, where the device allows that. Call
    /// [`GpuTimer::end`] once the pass is over. The encoder's timestamps are preferred because a
    /// pass's start timestamp is a top-of-pipe write, which lavapipe takes whenever it next flushes
    /// (often after the pass's work), while an encoder timestamp waits for the work before it.
    pub fn compute(&mut self, encoder: &mut wgpu::CommandEncoder, stage: Stage) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let (query_set, i) = self.start(encoder, stage)?;
        Some(wgpu::ComputePassTimestampWrites { query_set, beginning_of_pass_write_index: Some(i), end_of_pass_write_index: Some(i + 1) })
    }

    /// As [`GpuTimer::compute`], for a render pass.
    pub fn render(&mut self, encoder: &mut wgpu::CommandEncoder, stage: Stage) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        let (query_set, i) = self.start(encoder, stage)?;
        Some(wgpu::RenderPassTimestampWrites { query_set, beginning_of_pass_write_index: Some(i), end_of_pass_write_index: Some(i + 1) })
    }

    /// The slot for the pass's own writes, or `None` when the start went on the encoder.
    fn start(&mut self, encoder: &mut wgpu::CommandEncoder, stage: Stage) -> Option<(&wgpu::QuerySet, u32)> {
        let i = self.slot(stage)?;
        let (set, _) = self.queries.as_ref()?;
        if self.in_encoder {
            encoder.write_timestamp(set, i);
            self.open = Some(i + 1);
            return None;
        }
        Some((set, i))
    }

    /// Ends the pass started by [`GpuTimer::compute`] or [`GpuTimer::render`].
    pub fn end(&mut self, encoder: &mut wgpu::CommandEncoder) {
        if let (Some(i), Some((set, _))) = (self.open.take(), &self.queries) {
            encoder.write_timestamp(set, i);
        }
    }

    /// Records the query resolve; call once after the frame's last pass.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        if let Some((set, buf)) = &self.queries {
            if !self.stages.is_empty() {
                encoder.resolve_query_set(set, 0..2 * self.stages.len() as u32, buf, 0);
            }
        }
    }

    /// Reads the resolved timestamps (after the frame was submitted) and sums them per stage.
    pub fn read(&self, ctx: &GpuContext) -> Result<StageTimings> {
        let Some((_, buf)) = &self.queries else {
            return Ok(StageTimings { ms: None });
        };
        if self.stages.is_empty() {
            return Ok(per_stage(ctx, &[], &[]));
        }
        let bytes = ctx.read_buffer(buf)?;
        Ok(per_stage(ctx, &self.stages, &bytes))
    }
}

/// How a compute pass is dispatched: a thread per pixel of a `(width, height)` image, or from an
/// indirect dispatch `[x, y, z]` a shader wrote, at a byte offset into its buffer.
pub(crate) enum Dispatch<'a> {
    PerPixel((u32, u32)),
    Indirect(&'a wgpu::Buffer, u64),
}

/// Records one timed compute pass of `pipeline`, bind groups set in the order of their `@group`
/// indices.
pub(crate) fn compute_pass(
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    stage: Stage,
    pipeline: &wgpu::ComputePipeline,
    groups: &[&wgpu::BindGroup],
    dispatch: Dispatch,
    timer: &mut GpuTimer,
) {
    let timestamp_writes = timer.compute(encoder, stage);
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes });
    pass.set_pipeline(pipeline);
    for (i, g) in groups.iter().enumerate() {
        pass.set_bind_group(i as u32, *g, &[]);
    }
    match dispatch {
        Dispatch::PerPixel(size) => pass.dispatch_workgroups(size.0.div_ceil(WORKGROUP), size.1.div_ceil(WORKGROUP), 1),
        Dispatch::Indirect(args, offset) => pass.dispatch_workgroups_indirect(args, offset),
    }
    drop(pass);
    timer.end(encoder);
}

/// [`compute_pass`] with a thread per pixel of a `size` image.
pub(crate) fn per_pixel_pass(
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    stage: Stage,
    pipeline: &wgpu::ComputePipeline,
    groups: &[&wgpu::BindGroup],
    size: (u32, u32),
    timer: &mut GpuTimer,
) {
    compute_pass(encoder, label, stage, pipeline, groups, Dispatch::PerPixel(size), timer);
}

//! The temporal stage: a view's AO over a sequence of frames (`shaders/temporal.wgsl`).
//!
//! Each frame of a sequence samples other directions ([`crate::frame::pattern_seed`]); this
//! stage brings them together. It keeps, per view, a *history*: per pixel the AO so far, how many
//! frames it averages, and the depth and normal of the surface it saw. Each frame reprojects its
//! pixels into the last frame (by the two views, or by the caller's motion vectors), takes the
//! history where it saw the same surface, and blends this frame's AO into it: a running
//! mean of up to [`crate::shader::FRAME_CYCLE`] frames where the pixel has not moved on screen,
//! and of up to [`crate::Settings::history`] frames where it has (clamped to this frame's range
//! around the pixel when the caller gives motion vectors). Where no history saw the surface (a
//! disocclusion) the pixel is this frame's AO alone; after a camera cut and on the first frame it
//! is the still image of the frame's index ([`frame_samples`]).
//!
//! The *top-up*: a pixel whose history lost frames (a disocclusion, or bilinear taps off its
//! surface at a thin part's edge) would hold few directions; the stage lists it, and a pass of
//! the occlusion after the stage traces [`crate::Settings::top_up`] more directions there this
//! frame (twice as many where it held fewer frames than a still image, [`top_up_few_samples`])
//! and averages them in by their count (occlusion.wgsl, `occlusion_top_up`). A frame's top-up
//! traces at most [`crate::shader::TOP_UP_DIRECTIONS_PER_PIXEL`] directions a pixel of the view
//! in all: where it lists more pixels than that covers, each takes its share
//! ([`top_up_directions`]).
//!
//! The stage runs before the denoiser, on the AO as the occlusion gathered it: the history
//! averages raw directions, and the denoiser filters the blend, with fewer passes where the
//! history holds many directions ([`ONE_PASS_DIRECTIONS`]); a first frame is filtered as a still
//! image is.
//!
//! The history is two textures of [`HISTORY_FORMAT`] (read one, write the other) and the
//! top-up's list, [`HISTORY_BYTES_PER_PIXEL`] bytes a pixel of the (guard-banded) targets, made
//! on the first frame that keeps one. The blended AO goes to the denoiser's scratch texture and is
//! copied back into the visibility texture, where the denoiser reads it; the top-up writes the
//! visibility texture. Derivations and measurements are in docs/temporal.md.

use crate::camera::View;
use crate::denoise::DenoisePass;
use crate::gpu::{
    compute_pipeline, storage_buffer_entry, storage_texture_entry, texture_2d, texture_entry, uint_texture_entry, uniform_entry, GpuContext,
};
use crate::scene::Bounds;
use crate::settings::{Method, Settings};
use crate::shader::{ShaderSource, TemporalUniforms, FRAME_CYCLE, MAX_CHANGED_REGIONS, MAX_HISTORY_FRAMES, VISIBILITY_FORMAT};
use crate::timing::{per_pixel_pass, GpuTimer, Stage};

/// A history texel: the AO (16-bit unorm) and the view depth (a half float, over the camera's far
/// distance) in one word, the normal (24 bits, octahedral) and the frames averaged (8 bits, in
/// thirds) in the other ([`model::pack`]); 0 frames where none.
pub const HISTORY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;
/// The caller's motion vectors: this position minus the last, in UV units (x right, y down).
pub const MOTION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg16Float;
/// Bytes of history a pixel of the view's targets: its two textures, and the top-up's list.
pub const HISTORY_BYTES_PER_PIXEL: u64 = 2 * 8 + TOP_UP_ENTRY_BYTES;
/// An entry of the top-up's list: a pixel and its frames.
const TOP_UP_ENTRY_BYTES: u64 = 8;
/// Directions of history from which a pixel takes the denoiser's first pass only: with 32 or
/// more the second pass raises the error against the reference on every scene measured, and with
/// fewer it lowers it (docs/temporal.md, "Denoising after the history").
pub const ONE_PASS_DIRECTIONS: u32 = 32;

pub(crate) struct TemporalPass {
    pub layout: wgpu::BindGroupLayout,
    /// Group 3 of the occlusion pass's top-up (occlusion.wgsl, `occlusion_top_up`): the list, the
    /// blend, the history texture the frame writes and the constants.
    pub top_up_layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    /// Bound where the caller gives no motion vectors.
    no_motion: wgpu::TextureView,
}

/// What a history's last frame was, to tell whether this frame may take it.
#[derive(Clone, Copy)]
pub(crate) struct Seen {
    pub view: View,
    pub settings: Settings,
    pub method: Method,
    pub caller: bool,
}

/// One view's history: two textures, the one the last frame wrote, and what that frame was.
pub(crate) struct History {
    pub textures: [wgpu::Texture; 2],
    /// The texture the last frame wrote.
    pub last: usize,
    /// `None` before the first frame and after a reset.
    pub seen: Option<Seen>,
    pub uniforms: wgpu::Buffer,
    /// The pixels the top-up traces again, after a word of their count (`TopUpList` of
    /// temporal.wgsl), and its indirect dispatch: the stage writes both.
    top_up_list: wgpu::Buffer,
    top_up_dispatch: wgpu::Buffer,
    /// The denoiser's bind groups over each texture as the one a frame writes
    /// ([`crate::denoise::DenoisePass::history_group`]), and the top-up's.
    denoise: [wgpu::BindGroup; 2],
    top_up: [wgpu::BindGroup; 2],
    /// The stage's bind groups for the G-buffer and motion vectors they were made over, one for
    /// each texture the last frame may have written (`last`), kept while those inputs come back.
    groups: Option<(GroupInputs, [wgpu::BindGroup; 2])>,
}

/// The textures a frame's bind group takes beside the view's own: the G-buffer's depth and
/// normals, and the motion vectors.
#[derive(PartialEq)]
struct GroupInputs {
    depth_vs: wgpu::Texture,
    normal_vs: wgpu::Texture,
    motion: Option<wgpu::Texture>,
}

/// A frame's bind groups with a history: the temporal stage's, and the denoiser's and the
/// top-up's over the history texture the frame writes; and the top-up's list and dispatch.
pub(crate) struct HistoryGroups {
    pub resolve: wgpu::BindGroup,
    pub denoise: wgpu::BindGroup,
    pub top_up: wgpu::BindGroup,
    pub top_up_list: wgpu::Buffer,
    pub top_up_dispatch: wgpu::Buffer,
}

impl History {
    /// How many pixels the last frame listed for the top-up: the list's count, read back.
    pub fn listed(&self, ctx: &GpuContext) -> crate::Result<u32> {
        let bytes = ctx.read_buffer_start(&self.top_up_list, 4)?;
        Ok(u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]))
    }

    /// A history for targets of `width` × `height` whose blend goes to `scratch` (the denoiser's
    /// scratch texture). The top-up's list holds every pixel, up to a binding's `max_binding`
    /// bytes.
    pub fn new(
        ctx: &GpuContext,
        (width, height): (u32, u32),
        scratch: &wgpu::Texture,
        passes: (&TemporalPass, &DenoisePass),
        max_binding: u64,
    ) -> History {
        let usage = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC;
        let texture = |label| texture_2d(ctx, label, width, height, HISTORY_FORMAT, usage);
        let buffer =
            |label, size, usage| ctx.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false });
        let uniforms = buffer(
            "vsao_temporal_uniforms",
            std::mem::size_of::<TemporalUniforms>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let list_bytes =
            (TOP_UP_ENTRY_BYTES * (1 + width as u64 * height as u64)).min(max_binding / TOP_UP_ENTRY_BYTES * TOP_UP_ENTRY_BYTES);
        let top_up_list = buffer(
            "vsao_top_up_list",
            list_bytes,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
        );
        let indirect = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_DST;
        let top_up_dispatch = buffer("vsao_top_up_dispatch", 16, indirect);
        let textures = [texture("vsao_history_a"), texture("vsao_history_b")];
        let (temporal, denoise) = passes;
        let denoise = [0, 1].map(|k| denoise.history_group(ctx, &textures[k], &uniforms));
        let scratch = scratch.create_view(&Default::default());
        let top_up = [0, 1].map(|k| {
            let written = textures[k].create_view(&Default::default());
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("vsao_top_up_group"),
                layout: &temporal.top_up_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 6, resource: top_up_list.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 7, resource: wgpu::BindingResource::TextureView(&scratch) },
                    wgpu::BindGroupEntry { binding: 8, resource: wgpu::BindingResource::TextureView(&written) },
                    wgpu::BindGroupEntry { binding: 9, resource: uniforms.as_entire_binding() },
                ],
            })
        });
        History { textures, last: 0, seen: None, uniforms, top_up_list, top_up_dispatch, denoise, top_up, groups: None }
    }

    /// The frame's bind groups: the stage's over the G-buffer `gbuffer`, the view's AO and its
    /// scratch texture (`targets`, the same every frame of a view's targets) and the motion
    /// vectors, made on the first frame and again only when the G-buffer or the motion vectors
    /// are other textures; and the denoiser's over the history texture the frame writes.
    pub fn groups(
        &mut self,
        ctx: &GpuContext,
        pass: &TemporalPass,
        gbuffer: (&wgpu::Texture, &wgpu::Texture),
        targets: (&wgpu::Texture, &wgpu::Texture),
        motion: Option<&wgpu::Texture>,
    ) -> HistoryGroups {
        let inputs = GroupInputs { depth_vs: gbuffer.0.clone(), normal_vs: gbuffer.1.clone(), motion: motion.cloned() };
        if self.groups.as_ref().is_none_or(|(kept, _)| *kept != inputs) {
            let groups = [0, 1].map(|last| pass.group(ctx, gbuffer, targets, self, last, motion));
            self.groups = Some((inputs, groups));
        }
        let resolve = self.groups.as_ref().expect("just made").1[self.last].clone();
        let written = 1 - self.last;
        HistoryGroups {
            resolve,
            denoise: self.denoise[written].clone(),
            top_up: self.top_up[written].clone(),
            top_up_list: self.top_up_list.clone(),
            top_up_dispatch: self.top_up_dispatch.clone(),
        }
    }
}

/// The temporal stage's constants for a frame seen as `now` after the history's `seen`: `None`
/// (or another method, settings but the seed, or G-buffer) takes no history. `previous`, where
/// the caller gives it, replaces the history's own last view. The top-up's dispatch takes at most
/// `max_groups` workgroups a dimension.
pub(crate) fn temporal_uniforms(
    now: &Seen,
    seen: Option<&Seen>,
    previous: Option<&View>,
    motion: bool,
    changed: &[Bounds],
    max_groups: u32,
) -> TemporalUniforms {
    let same_kind =
        |s: &&Seen| s.method == now.method && s.caller == now.caller && Settings { seed: now.settings.seed, ..s.settings } == now.settings;
    let seen = seen.filter(same_kind);
    let prev = previous.or(seen.map(|s| &s.view)).unwrap_or(&now.view);
    let prev_from_view = if prev.view_from_world == now.view.view_from_world {
        glam::Mat4::IDENTITY
    } else {
        prev.view_from_world * now.view.view_from_world.inverse()
    };
    let reset = seen.is_none();
    TemporalUniforms {
        prev_from_view: prev_from_view.to_cols_array_2d(),
        prev_tan_half_fov: prev.tan_half_fov().to_array(),
        moving_frames: now.settings.history as f32,
        still_frames: FRAME_CYCLE as f32,
        reset: reset as u32,
        motion: motion as u32,
        // Where only the camera moves, a surface's AO is the same from frame to frame, and the
        // rejection finds where the history saw another surface: clamping it to this frame's
        // noisy neighbourhood only adds noise back (docs/temporal.md, "The clamp"). Objects that
        // move change the AO of what they leave, which no test of the surface sees: with motion
        // vectors, the history is clamped.
        clamp: motion as u32,
        frame_weight: frame_samples(&now.settings, now.method, reset) as f32 / now.settings.samples as f32,
        far: now.view.camera.far,
        prev_far: prev.camera.far,
        changed_count: changed.len().min(MAX_CHANGED_REGIONS as usize) as u32,
        one_pass_frames: one_pass_frames(&now.settings, now.method),
        world_from_view: now.view.view_from_world.inverse().to_cols_array_2d(),
        changed: changed_boxes(changed, now.settings.radius),
        top_up_samples: top_up_samples(&now.settings, now.method),
        top_up_few_samples: top_up_few_samples(&now.settings, now.method),
        top_up_below: crate::settings::STILL_SAMPLES as f32 / now.settings.samples as f32,
        max_groups,
        top_up_budget: top_up_budget(&now.view),
        _pad0: 0,
        _pad1: 0,
        _pad2: 0,
    }
}

/// The top-up's directions in all, a frame of `view`.
fn top_up_budget(view: &View) -> u32 {
    let pixels = u64::from(view.width) * u64::from(view.height);
    (pixels * u64::from(crate::shader::TOP_UP_DIRECTIONS_PER_PIXEL)).min(u64::from(u32::MAX)) as u32
}

/// The directions the top-up traces at each of the `listed` pixels of a frame, and at those
/// whose history held fewer frames than a still image's: `budget` shared among them, in whole
/// frames of the frame's own `samples` (so that the history's frames, kept in thirds, hold them
/// exactly), at least one frame's each, at most `most` and `most_few` (`top_up_samples`,
/// [`top_up_few_samples`]). As `occlusion_top_up` of occlusion.wgsl computes it, from the list's
/// length the temporal stage counted.
pub fn top_up_share(budget: u32, listed: u32, samples: u32, (most, most_few): (u32, u32)) -> (u32, u32) {
    let samples = samples.max(1);
    let n = (budget / listed.max(1) / samples * samples).max(samples).min(most);
    (n, (2 * n).min(most_few))
}

/// [`top_up_share`] for a frame of `view` with `settings`.
pub fn top_up_directions(settings: &Settings, method: Method, view: &View, listed: u32) -> (u32, u32) {
    let most = (top_up_samples(settings, method), top_up_few_samples(settings, method));
    top_up_share(top_up_budget(view), listed, settings.samples, most)
}

/// The frames a pixel holds after a frame of `view` that rejected its history (or filled it,
/// plus [`crate::shader::TEMPORAL_FILL_FRAMES`]) and listed `listed` pixels for the top-up: the
/// frame's one and the top-up's directions over the frame's.
pub fn restarted_frames(settings: &Settings, method: Method, view: &View, listed: u32) -> f32 {
    let few = top_up_directions(settings, method, view, listed).1;
    (1.0 + few as f32 / settings.samples as f32).min(MAX_HISTORY_FRAMES)
}

/// The directions the top-up traces at a pixel whose history held fewer frames than a still
/// image's (rejected, filled from the texels around, or nearly all its taps off its surface):
/// twice [`top_up_samples`], at most [`crate::settings::MAX_TOP_UP`]. Such a pixel has little or
/// no history to average them with (docs/temporal.md, "The top-up").
pub(crate) fn top_up_few_samples(settings: &Settings, method: Method) -> u32 {
    (2 * top_up_samples(settings, method)).min(crate::settings::MAX_TOP_UP)
}

/// The directions the top-up traces at a pixel whose history lost frames
/// ([`crate::Settings::top_up`]): the voxel methods' occlusion only, whose pass it is.
pub(crate) fn top_up_samples(settings: &Settings, method: Method) -> u32 {
    if method.uses_voxels() {
        settings.top_up
    } else {
        0
    }
}

/// The changed regions as the stage reads them: each box widened by the radius (what lies
/// further from a change than the radius cannot see it), those past [`MAX_CHANGED_REGIONS`]
/// merged into the last box.
fn changed_boxes(changed: &[Bounds], radius: f32) -> [[f32; 4]; 2 * MAX_CHANGED_REGIONS as usize] {
    let mut boxes = [[0.0; 4]; 2 * MAX_CHANGED_REGIONS as usize];
    let last = MAX_CHANGED_REGIONS as usize - 1;
    let mut merged = Bounds::EMPTY;
    for (i, b) in changed.iter().enumerate() {
        let slot = if i < last || changed.len() == MAX_CHANGED_REGIONS as usize {
            *b
        } else {
            merged.grow(b.min);
            merged.grow(b.max);
            merged
        };
        let k = i.min(last);
        boxes[2 * k] = (slot.min - radius).extend(0.0).to_array();
        boxes[2 * k + 1] = (slot.max + radius).extend(0.0).to_array();
    }
    boxes
}

/// Whether world-space point `p` lies in one of the frame's changed regions (as `in_changed` of
/// temporal.wgsl).
#[cfg(any(test, feature = "testing"))]
fn in_changed_region(u: &TemporalUniforms, p: glam::Vec3) -> bool {
    (0..u.changed_count as usize).any(|k| {
        let (lo, hi) = (glam::Vec4::from_array(u.changed[2 * k]).truncate(), glam::Vec4::from_array(u.changed[2 * k + 1]).truncate());
        p.cmpge(lo).all() && p.cmple(hi).all()
    })
}

/// The directions a frame of a sequence takes: the settings', and at least the still image's
/// ([`crate::settings::STILL_SAMPLES`]) on a frame that starts a history (`reset`), so that the
/// first frame, and the one after a cut, is no worse than a still image; the blend weighs it
/// by its directions. GTAO and VBAO sample by constants of their own, not the directions: their
/// frames all weigh the same.
pub(crate) fn frame_samples(settings: &Settings, method: Method, reset: bool) -> u32 {
    if reset && by_directions(method) {
        settings.samples.max(crate::settings::STILL_SAMPLES)
    } else {
        settings.samples
    }
}

/// Whether `method` samples by the settings' directions (VSAO and SSAO), not by constants of its
/// own (GTAO, VBAO).
fn by_directions(method: Method) -> bool {
    matches!(method, Method::Vsao | Method::VsaoFull | Method::Ssao)
}

/// The frames of history from which a pixel takes the denoiser's first pass only: those that
/// hold [`ONE_PASS_DIRECTIONS`] of the frame's directions. GTAO and VBAO take no directions of
/// the settings' (their frames all weigh the same, [`frame_samples`]) and no such measurement:
/// every pixel of theirs takes every pass, as in a still image.
pub(crate) fn one_pass_frames(settings: &Settings, method: Method) -> f32 {
    if by_directions(method) {
        ONE_PASS_DIRECTIONS as f32 / settings.samples as f32
    } else {
        f32::MAX
    }
}

/// (AO, frames, view depth, normal code) of a history texel's words, as `unpack_history`.
pub fn unpack(w: [u32; 2], far: f32) -> [f32; 4] {
    let depth = half::f16::from_bits((w[0] >> 16) as u16).to_f32() * far;
    [(w[0] & 0xffff) as f32 / 65535.0, (w[1] >> 24) as f32 / 3.0, depth, (w[1] & 0xff_ffff) as f32]
}

impl TemporalPass {
    pub fn new(ctx: &GpuContext, frame_layout: &wgpu::BindGroupLayout) -> TemporalPass {
        let device = &ctx.device;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vsao_temporal_layout"),
            entries: &[
                texture_entry(0),
                texture_entry(1),
                texture_entry(2),
                uint_texture_entry(3),
                storage_texture_entry(4, HISTORY_FORMAT),
                storage_texture_entry(5, VISIBILITY_FORMAT),
                texture_entry(6),
                uniform_entry(7),
                storage_buffer_entry(8, false),
                storage_buffer_entry(9, false),
            ],
        });
        let top_up_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vsao_top_up_layout"),
            entries: &[storage_buffer_entry(6, true), texture_entry(7), storage_texture_entry(8, HISTORY_FORMAT), uniform_entry(9)],
        });
        let module = ctx.create_shader_module(&shader());
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_temporal_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&layout)],
            immediate_size: 0,
        });
        let no_motion = texture_2d(ctx, "vsao_no_motion", 1, 1, MOTION_FORMAT, wgpu::TextureUsages::TEXTURE_BINDING);
        TemporalPass {
            pipeline: compute_pipeline(ctx, "vsao_temporal_pipeline", &pipeline_layout, &module, "temporal_resolve"),
            layout,
            top_up_layout,
            no_motion: no_motion.create_view(&Default::default()),
        }
    }

    /// The bind group of a frame whose last frame wrote history texture `last`: its G-buffer and
    /// AO (`visibility`), that texture and the one this frame writes, the blended AO's target
    /// (`scratch`), the motion vectors, and the constants.
    fn group(
        &self,
        ctx: &GpuContext,
        (depth_vs, normal_vs): (&wgpu::Texture, &wgpu::Texture),
        (visibility, scratch): (&wgpu::Texture, &wgpu::Texture),
        history: &History,
        last: usize,
        motion: Option<&wgpu::Texture>,
    ) -> wgpu::BindGroup {
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let motion = motion.map(view);
        let views = [
            view(depth_vs),
            view(normal_vs),
            view(visibility),
            view(&history.textures[last]),
            view(&history.textures[1 - last]),
            view(scratch),
        ];
        let mut entries: Vec<wgpu::BindGroupEntry> = views
            .iter()
            .enumerate()
            .map(|(i, v)| wgpu::BindGroupEntry { binding: i as u32, resource: wgpu::BindingResource::TextureView(v) })
            .collect();
        entries.push(wgpu::BindGroupEntry {
            binding: 6,
            resource: wgpu::BindingResource::TextureView(motion.as_ref().unwrap_or(&self.no_motion)),
        });
        entries.push(wgpu::BindGroupEntry { binding: 7, resource: history.uniforms.as_entire_binding() });
        entries.push(wgpu::BindGroupEntry { binding: 8, resource: history.top_up_list.as_entire_binding() });
        entries.push(wgpu::BindGroupEntry { binding: 9, resource: history.top_up_dispatch.as_entire_binding() });
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vsao_temporal_group"),
            layout: &self.layout,
            entries: &entries,
        })
    }

    /// Records the blend of a `size` frame (stage "temporal"), with the top-up's list emptied
    /// before it, and copies the blended AO from `scratch` into `visibility`.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &wgpu::BindGroup,
        groups: &HistoryGroups,
        (visibility, scratch): (&wgpu::Texture, &wgpu::Texture),
        timer: &mut GpuTimer,
    ) {
        encoder.clear_buffer(&groups.top_up_list, 0, Some(TOP_UP_ENTRY_BYTES));
        encoder.clear_buffer(&groups.top_up_dispatch, 0, None);
        let size = (visibility.width(), visibility.height());
        per_pixel_pass(encoder, "vsao_temporal_pass", Stage::Temporal, &self.pipeline, &[frame, &groups.resolve], size, timer);
        encoder.copy_texture_to_texture(scratch.as_image_copy(), visibility.as_image_copy(), visibility.size());
    }
}

/// The stage's shader.
pub(crate) fn shader() -> ShaderSource {
    crate::shader_source!("vsao_temporal_shader", ["temporal.wgsl"])
}

/// The CPU model of `temporal.wgsl`, which `tests/temporal.rs` holds the GPU stage against.
#[cfg(any(test, feature = "testing"))]
pub mod model;

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The top-up's budget binds only where the list is long: a short one takes 64 and 128
    /// directions a pixel, a long one its share in whole frames of 4, a list of every pixel one
    /// frame's 4 and 8 (over the budget: a frame's own directions are the least worth tracing).
    #[test]
    fn the_top_up_shares_its_budget_in_whole_frames() {
        let most = (64, 128);
        let budget = 2 * 64 * 64;
        assert_eq!(top_up_share(budget, 0, 4, most), (64, 128));
        assert_eq!(top_up_share(budget, 100, 4, most), (64, 128));
        assert_eq!(top_up_share(budget, 373, 4, most), (20, 40), "8192 / 373 = 21.96, in frames of 4");
        assert_eq!(top_up_share(budget, 4096, 4, most), (4, 8));
        assert_eq!(top_up_share(budget, 373, 4, (12, 24)), (12, 24));
        assert_eq!(top_up_share(budget, 373, 4, (64, 100)), (20, 40));
        assert_eq!(top_up_share(budget, 100, 4, (64, 100)), (64, 100));
        assert_eq!(top_up_share(budget, 373, 4, (0, 0)), (0, 0), "no top-up");
    }

    /// A wall seen by a camera that moved a quarter of a pixel sideways; before, an object in front
    /// covered the 2 × 2 texels around one pixel's last place. That pixel takes the mean of the
    /// ring of texels around them, which saw the wall, counted as TEMPORAL_FILL_FRAMES; a pixel
    /// away from the object blends its bilinear history; one beside it, some of whose taps saw
    /// the object, takes the others' with their share of the frames; one whose ring saw the
    /// object too starts again.
    #[test]
    fn a_disocclusion_takes_the_mean_of_the_ring_around_that_saw_its_surface() {
        use crate::shader::TEMPORAL_FILL_FRAMES;
        use glam::{Mat4, Vec2};
        let (w, h, far) = (12u32, 12u32, 10.0);
        let code = model::encode_normal(Vec3::Z);
        // The wall at view depth 2; the history's AO changes by column, so that the ring's mean
        // is not any one texel's. The object (depth 1) covered texels (4..=5, 4..=5) and the
        // 4 × 4 block (7..=10, 7..=10).
        let object = |x: u32, y: u32| ((4..=5).contains(&x) && (4..=5).contains(&y)) || ((7..=10).contains(&x) && (7..=10).contains(&y));
        let column_ao = |x: u32| 0.1 + 0.05 * x as f32;
        let history: Vec<[f32; 4]> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                [column_ao(x), 6.0, if object(x, y) { 1.0 } else { 2.0 }, code]
            })
            .collect();
        // A quarter of a pixel: 12 px span 2·tan·depth = 4 units at the wall, so 1/12 of a unit.
        let uniforms = TemporalUniforms {
            prev_from_view: Mat4::from_translation(Vec3::new(1.0 / 12.0, 0.0, 0.0)).to_cols_array_2d(),
            prev_tan_half_fov: [1.0, 1.0],
            moving_frames: 8.0,
            still_frames: 64.0,
            frame_weight: 1.0,
            far,
            prev_far: far,
            world_from_view: Mat4::IDENTITY.to_cols_array_2d(),
            ..bytemuck::Zeroable::zeroed()
        };
        let n = (w * h) as usize;
        let (ao, depth, normals) = (vec![0.6; n], vec![2.0; n], vec![Vec3::Z; n]);
        let out = model::resolve(&model::Inputs {
            size: (w, h),
            tan_half_fov: Vec2::ONE,
            ao: &ao,
            depth: &depth,
            normals: &normals,
            history: &history,
            motion: None,
            uniforms,
        });
        let at = |x: u32, y: u32| out[(y * w + x) as usize];
        // Pixel (4, 4) reprojects to (4.75, 4.5): its bilinear four are (4..=5, 4..=5).
        let ring: Vec<f32> =
            (3..=6u32).flat_map(|y| (3..=6u32).map(move |x| (x, y))).filter(|&(x, y)| !object(x, y)).map(|(x, _)| column_ao(x)).collect();
        assert_eq!(ring.len(), 12);
        let mean = ring.iter().sum::<f32>() / 12.0;
        let frames = TEMPORAL_FILL_FRAMES + 1.0;
        let expected = mean + (0.6 - mean) / frames;
        let filled = at(4, 4);
        assert!(
            (filled[0] - expected).abs() <= 1.0 / 65535.0 && (filled[1] - frames).abs() < 1e-6,
            "filled: {filled:?}, expected {expected}"
        );
        // Pixel (1, 1) blends the bilinear history of columns 1 and 2, weighted 3:1 at x + 0.25:
        // 7 frames in all.
        let kept = at(1, 1);
        let h1 = 0.75 * column_ao(1) + 0.25 * column_ao(2);
        assert!((kept[0] - (h1 + (0.6 - h1) / 7.0)).abs() <= 1.0 / 65535.0 && kept[1] == 7.0, "kept: {kept:?}");
        // Pixel (3, 4) reprojects to (3.75, 4.5): of its taps (3, 4) at 3/4 and (4, 4) at 1/4,
        // the second saw the object. Its history is the first's AO, counted as 3/4 of its 6
        // frames, and this frame's one: 5.5 (the texel keeps it to a third).
        let partial = at(3, 4);
        let h3 = column_ao(3);
        assert!((partial[0] - (h3 + (0.6 - h3) / 5.5)).abs() <= 1.0 / 65535.0, "partial: {partial:?}");
        assert!((partial[1] - 5.5).abs() <= 0.5 / 3.0 + 1e-6, "partial: {partial:?}, 5.5 frames");
        // Pixel (8, 8): its bilinear four and its whole ring lie in the object's block.
        assert_eq!(at(8, 8)[1], 1.0, "no texel around saw the wall: the pixel starts again");
    }

    #[test]
    fn changed_regions_widen_by_the_radius_and_past_eight_merge_into_the_last() {
        let unit = |x: f32| Bounds { min: Vec3::new(x, 0.0, 0.0), max: Vec3::new(x + 1.0, 1.0, 1.0) };
        let ten: Vec<Bounds> = (0..10).map(|i| unit(2.0 * i as f32)).collect();
        let boxes = changed_boxes(&ten, 0.25);
        assert_eq!(boxes[0], [-0.25, -0.25, -0.25, 0.0]);
        assert_eq!(boxes[1], [1.25, 1.25, 1.25, 0.0]);
        // Boxes 7, 8 and 9 (x from 14 to 19) are the eighth slot's.
        assert_eq!(boxes[14], [13.75, -0.25, -0.25, 0.0]);
        assert_eq!(boxes[15], [19.25, 1.25, 1.25, 0.0]);
        let eight = changed_boxes(&ten[..8], 0.0);
        assert_eq!((eight[14], eight[15]), ([14.0, 0.0, 0.0, 0.0], [15.0, 1.0, 1.0, 0.0]), "eight boxes fill the slots as they are");
    }
}

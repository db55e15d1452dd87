//! Depth bins fitted to the view ([`crate::settings::DepthRange::FitView`]), on the GPU.
//!
//! A reduction over the G-buffer's view depth finds the nearest and farthest visible surface; the
//! bins then span `[nearest − R, farthest + R]`, within the scene's own fit. Every sample segment
//! starts at a visible point and ends within R of it, so no traversal leaves that range, and parity
//! is unaffected: a surface in front of the range flips every bin, one behind it none. The result
//! is copied into the frame's uniforms before the voxelization, with no read-back in between; the
//! host reads it after the frame for its stats.

use crate::frame::BinRange;
use crate::gpu::{compute_pipeline, storage_buffer_entry, texture_entry, GpuContext};
use crate::shader::{FrameUniforms, ShaderSource};
use crate::timing::{per_pixel_pass, GpuTimer, Stage};

/// Bytes of the fit buffer: min and max depth bits, then the fitted near and far.
const FIT_BYTES: u64 = 16;
/// Pixels one thread of the reduction covers along each axis, `DEPTH_FIT_BLOCK` of the shaders
/// ([`crate::shader`]).
pub use crate::shader::DEPTH_FIT_BLOCK as BLOCK;

pub(crate) struct DepthFitPass {
    pub layout: wgpu::BindGroupLayout,
    reduce: wgpu::ComputePipeline,
    finish: wgpu::ComputePipeline,
}

/// The fit's buffer and its bind group over one depth texture.
#[derive(Clone)]
pub struct DepthFitTargets {
    pub buffer: wgpu::Buffer,
    pub group: wgpu::BindGroup,
}

impl DepthFitTargets {
    /// Starts the next frame's fit: nothing seen yet, bounded by `nearest` and `far` as the camera
    /// bounds it. Written with the queue, so it takes effect at the frame's submission.
    pub fn start(&self, ctx: &GpuContext, nearest: f32, far: f32) {
        let init = [0x7f80_0000u32, 0, nearest.to_bits(), far.to_bits()];
        ctx.queue.write_buffer(&self.buffer, 0, bytemuck::cast_slice(&init));
    }
}

impl DepthFitPass {
    pub fn new(ctx: &GpuContext, frame_layout: &wgpu::BindGroupLayout) -> DepthFitPass {
        let device = &ctx.device;
        let module = ctx.create_shader_module(&shader());
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vsao_depth_fit_layout"),
            entries: &[texture_entry(0), storage_buffer_entry(1, false)],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_depth_fit_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |entry: &str| compute_pipeline(ctx, &format!("vsao_depth_fit_{entry}_pipeline"), &pipeline_layout, &module, entry);
        DepthFitPass { reduce: pipeline("reduce"), finish: pipeline("finish"), layout }
    }

    /// The fit's buffer and bind group over `depth_vs`.
    pub fn targets(&self, ctx: &GpuContext, depth_vs: &wgpu::Texture) -> DepthFitTargets {
        let buffer = ctx.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vsao_depth_fit"),
            size: FIT_BYTES,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let view = depth_vs.create_view(&Default::default());
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vsao_depth_fit_group"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) },
                wgpu::BindGroupEntry { binding: 1, resource: buffer.as_entire_binding() },
            ],
        });
        DepthFitTargets { buffer, group }
    }

    /// Records the fit over a `size` G-buffer and its copy into `frame_buffer`'s bin range. The
    /// frame's uniforms must hold the scene's fit, which bounds this one and stands in for it
    /// when nothing is visible; `targets` must have been started for this frame
    /// ([`DepthFitTargets::start`]).
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &wgpu::BindGroup,
        frame_buffer: &wgpu::Buffer,
        targets: &DepthFitTargets,
        size: (u32, u32),
        timer: &mut GpuTimer,
    ) {
        let blocks = (size.0.div_ceil(BLOCK), size.1.div_ceil(BLOCK));
        per_pixel_pass(encoder, "vsao_depth_fit_reduce_pass", Stage::DepthFit, &self.reduce, &[frame, &targets.group], blocks, timer);
        {
            let timestamp_writes = timer.compute(encoder, Stage::DepthFit);
            let mut pass =
                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("vsao_depth_fit_finish_pass"), timestamp_writes });
            pass.set_pipeline(&self.finish);
            pass.set_bind_group(0, frame, &[]);
            pass.set_bind_group(1, &targets.group, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        timer.end(encoder);
        let offset = std::mem::offset_of!(FrameUniforms, bin_near) as u64;
        debug_assert_eq!(std::mem::offset_of!(FrameUniforms, bin_far) as u64, offset + 4);
        encoder.copy_buffer_to_buffer(&targets.buffer, 8, frame_buffer, offset, 8);
    }

    /// The range the last recorded fit chose (after the frame has finished).
    pub fn read(ctx: &GpuContext, targets: &DepthFitTargets) -> crate::error::Result<BinRange> {
        let bytes = ctx.read_buffer(&targets.buffer)?;
        let words: &[u32] = bytemuck::cast_slice(&bytes);
        Ok(BinRange { near: f32::from_bits(words[2]), far: f32::from_bits(words[3]) })
    }
}

/// The fit's shader.
pub(crate) fn shader() -> ShaderSource {
    crate::shader_source!("vsao_depth_fit_shader", ["depth_fit.wgsl"])
}

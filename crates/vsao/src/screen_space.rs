//! The screen-space baselines, in the same harness as VSAO: the same G-buffer, radius, sample
//! set, output format and timing, so that a comparison measures the techniques and nothing else.
//!
//! - **SSAO** ([`Method::Ssao`](crate::Method::Ssao)): normal-oriented hemisphere SSAO with a range
//!   check. It walks exactly VSAO's cosine-weighted directions and steps; a step point is occluded
//!   when the depth buffer's surface at its pixel lies in front of it and within R in depth.
//! - **GTAO** ([`Method::Gtao`](crate::Method::Gtao)): horizon-based AO after Jimenez et al. 2016,
//!   computed as Intel's XeGTAO does, with XeGTAO's default constants: 3 slices × 3 steps per side,
//!   radius multiplier 1.457, falloff range 0.615, sample distribution power 2, thin-occluder
//!   compensation 0, final value power 2.2. XeGTAO's depth mip chain (a bandwidth saving) and its
//!   spatial denoiser are left out: every tap reads the full-resolution depth, and no method here
//!   is denoised.
//!
//! - **VBAO** ([`Method::Vbao`](crate::Method::Vbao)): the visibility bitmask of Therrien, Levesque
//!   & Gilet 2023 in its ground-truth form: per slice (4 slices × 4 samples per side, Bevy's
//!   "High"), 32 sectors of the slice's hemisphere; each depth sample, extruded `thickness` behind
//!   along the view ray (default R/4, `--thickness`) and clipped to the AO sphere, occludes the
//!   sectors it spans; the unoccluded ones are integrated cosine-weighted in closed form, with no
//!   radius multiplier, falloff or power. Bevy counts sectors unweighted; this departs from it
//!   there, as EEVEE-Next does.
//!
//! SSAO and GTAO see only the first surface: what lies behind it is either solid to infinity (SSAO, cut by
//! the range check) or does not exist (GTAO's horizons). `docs/baselines.md` measures the difference.

use crate::error::{Error, Result};
use crate::gpu::{compute_pipeline, compute_pipeline_with_constants, texture_entry, GpuContext};
use crate::shader::{
    ShaderSource, GTAO_DEFAULT_FALLOFF_RANGE, GTAO_DEFAULT_FINAL_VALUE_POWER, GTAO_DEFAULT_RADIUS_MULTIPLIER,
    GTAO_DEFAULT_SAMPLE_DISTRIBUTION_POWER, GTAO_DEFAULT_SLICES, GTAO_DEFAULT_STEPS, GTAO_DEFAULT_THIN_OCCLUDER_COMPENSATION,
    VBAO_DEFAULT_SLICES, VBAO_DEFAULT_STEPS,
};
use crate::timing::{per_pixel_pass, GpuTimer, Stage};

/// The SSAO, GTAO and VBAO pipelines. They bind the frame constants and the occlusion pass's inputs.
pub(crate) struct ScreenSpacePass {
    layout: wgpu::PipelineLayout,
    module: wgpu::ShaderModule,
    ssao: wgpu::ComputePipeline,
    gtao: wgpu::ComputePipeline,
    /// VBAO's pipelines bind the second depth layer too (group 2): one layer and two.
    vbao_layout: wgpu::PipelineLayout,
    vbao: wgpu::ComputePipeline,
    vbao_2layer: wgpu::ComputePipeline,
    /// Group 2 of the VBAO pipelines: the second layer's depth.
    pub layer_layout: wgpu::BindGroupLayout,
    pub gtao_constants: GtaoConstants,
    pub vbao_constants: VbaoConstants,
}

impl ScreenSpacePass {
    /// `inputs_layout` is the occlusion pass's: depth, normals, visibility output.
    pub fn new(ctx: &GpuContext, frame_layout: &wgpu::BindGroupLayout, inputs_layout: &wgpu::BindGroupLayout) -> ScreenSpacePass {
        let device = &ctx.device;
        let module = ctx.create_shader_module(&shader());
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_screen_space_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(inputs_layout)],
            immediate_size: 0,
        });
        let constants = GtaoConstants::default();
        let layer_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vsao_second_layer_layout"),
            entries: &[texture_entry(0)],
        });
        let vbao_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vsao_vbao_pipeline_layout"),
            bind_group_layouts: &[Some(frame_layout), Some(inputs_layout), Some(&layer_layout)],
            immediate_size: 0,
        });
        let (vbao, vbao_2layer) = vbao_pipelines(ctx, &vbao_layout, &module, VbaoConstants::default());
        ScreenSpacePass {
            ssao: compute_pipeline(ctx, "vsao_ssao_pipeline", &layout, &module, "ssao"),
            gtao: compute_pipeline_with_constants(ctx, "vsao_gtao_pipeline", &layout, &module, "gtao", &constants.overrides()),
            vbao,
            vbao_2layer,
            vbao_layout,
            layer_layout,
            vbao_constants: VbaoConstants::default(),
            layout,
            module,
            gtao_constants: constants,
        }
    }

    /// Rebuilds the GTAO pipeline with other constants.
    pub fn set_gtao_constants(&mut self, ctx: &GpuContext, constants: GtaoConstants) -> Result<()> {
        constants.validate()?;
        self.gtao = ctx.scoped("creating the GTAO pipeline", || {
            compute_pipeline_with_constants(ctx, "vsao_gtao_pipeline", &self.layout, &self.module, "gtao", &constants.overrides())
        })?;
        self.gtao_constants = constants;
        Ok(())
    }

    /// Records SSAO for every pixel; timed as the occlusion stage.
    pub fn record_ssao(&self, encoder: &mut wgpu::CommandEncoder, groups: [&wgpu::BindGroup; 2], size: (u32, u32), timer: &mut GpuTimer) {
        per_pixel_pass(encoder, "vsao_ssao_pass", Stage::Occlusion, &self.ssao, &groups, size, timer);
    }

    /// Rebuilds the VBAO pipeline with other sample counts.
    pub fn set_vbao_constants(&mut self, ctx: &GpuContext, constants: VbaoConstants) -> Result<()> {
        constants.validate()?;
        (self.vbao, self.vbao_2layer) =
            ctx.scoped("creating the VBAO pipelines", || vbao_pipelines(ctx, &self.vbao_layout, &self.module, constants))?;
        self.vbao_constants = constants;
        Ok(())
    }

    /// Records VBAO for every pixel; timed as the occlusion stage.
    /// VBAO over one depth layer, or with `two_layers` over the second as well; `groups` end with
    /// the second layer's (any `R32Float` texture of the frame's size with one layer).
    pub fn record_vbao(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        groups: [&wgpu::BindGroup; 3],
        two_layers: bool,
        size: (u32, u32),
        timer: &mut GpuTimer,
    ) {
        let pipeline = if two_layers { &self.vbao_2layer } else { &self.vbao };
        per_pixel_pass(encoder, "vsao_vbao_pass", Stage::Occlusion, pipeline, &groups, size, timer);
    }

    /// Group 2 of the VBAO pipelines over `depth` (`R32Float`).
    pub fn layer_group(&self, ctx: &GpuContext, depth: &wgpu::Texture) -> wgpu::BindGroup {
        let view = depth.create_view(&Default::default());
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vsao_second_layer_group"),
            layout: &self.layer_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) }],
        })
    }

    /// Records GTAO for every pixel; timed as the occlusion stage.
    pub fn record_gtao(&self, encoder: &mut wgpu::CommandEncoder, groups: [&wgpu::BindGroup; 2], size: (u32, u32), timer: &mut GpuTimer) {
        per_pixel_pass(encoder, "vsao_gtao_pass", Stage::Occlusion, &self.gtao, &groups, size, timer);
    }
}

/// The baselines' shader.
pub(crate) fn shader() -> ShaderSource {
    crate::shader_source!("vsao_screen_space_shader", ["screen_space.wgsl"])
}

/// VBAO's pipelines for one layer and for two.
fn vbao_pipelines(
    ctx: &GpuContext,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    constants: VbaoConstants,
) -> (wgpu::ComputePipeline, wgpu::ComputePipeline) {
    let mut overrides = constants.overrides();
    let one = compute_pipeline_with_constants(ctx, "vsao_vbao_pipeline", layout, module, "vbao", &overrides);
    overrides.push(("VBAO_LAYERS", 2.0));
    let two = compute_pipeline_with_constants(ctx, "vsao_vbao_2layer_pipeline", layout, module, "vbao", &overrides);
    (one, two)
}

/// VBAO's sample counts. `Default` is Bevy's "High" preset: 4 slices × 4 samples per side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VbaoConstants {
    pub slices: u32,
    /// Depth samples on each side of a slice.
    pub steps: u32,
}

impl Default for VbaoConstants {
    fn default() -> Self {
        VbaoConstants { slices: VBAO_DEFAULT_SLICES, steps: VBAO_DEFAULT_STEPS }
    }
}

impl VbaoConstants {
    pub fn validate(&self) -> Result<()> {
        if !(1..=64).contains(&self.slices) || !(1..=64).contains(&self.steps) {
            return Err(Error::Setting(format!("VBAO slices {} and steps {} must be in [1, 64]", self.slices, self.steps)));
        }
        Ok(())
    }

    fn overrides(&self) -> Vec<(&'static str, f64)> {
        vec![("VBAO_SLICES", self.slices as f64), ("VBAO_STEPS", self.steps as f64)]
    }
}

/// GTAO's constants. `Default` is XeGTAO's defaults (XeGTAO.h, "High" preset), which `gtao`
/// renders with; [`GtaoConstants::exact`] drops its heuristics, for checks against closed forms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GtaoConstants {
    pub slices: u32,
    /// Steps per side of each slice.
    pub steps: u32,
    /// Effect radius over vsao's radius R.
    pub radius_multiplier: f32,
    /// Share of the effect radius over which a sample's weight falls to 0; 0 = a hard cut.
    pub falloff_range: f32,
    pub sample_distribution_power: f32,
    pub thin_occluder_compensation: f32,
    /// Power applied to the final visibility.
    pub final_value_power: f32,
}

impl Default for GtaoConstants {
    fn default() -> Self {
        GtaoConstants {
            slices: GTAO_DEFAULT_SLICES,
            steps: GTAO_DEFAULT_STEPS,
            radius_multiplier: GTAO_DEFAULT_RADIUS_MULTIPLIER,
            falloff_range: GTAO_DEFAULT_FALLOFF_RANGE,
            sample_distribution_power: GTAO_DEFAULT_SAMPLE_DISTRIBUTION_POWER,
            thin_occluder_compensation: GTAO_DEFAULT_THIN_OCCLUDER_COMPENSATION,
            final_value_power: GTAO_DEFAULT_FINAL_VALUE_POWER,
        }
    }
}

impl GtaoConstants {
    /// The horizon integral itself: radius R with a hard cut, no final power, and `slices` ×
    /// `steps` samples, evenly spaced along each side.
    pub fn exact(slices: u32, steps: u32) -> GtaoConstants {
        GtaoConstants {
            slices,
            steps,
            radius_multiplier: 1.0,
            falloff_range: 0.0,
            sample_distribution_power: 1.0,
            thin_occluder_compensation: 0.0,
            final_value_power: 1.0,
        }
    }

    pub fn validate(&self) -> Result<()> {
        let positive = [self.radius_multiplier, self.sample_distribution_power, self.final_value_power];
        if !(1..=64).contains(&self.slices) || !(1..=64).contains(&self.steps) {
            return Err(Error::Setting(format!("GTAO slices {} and steps {} must be in [1, 64]", self.slices, self.steps)));
        }
        if positive.iter().any(|v| !(v.is_finite() && *v > 0.0)) || !(0.0..=1.0).contains(&self.falloff_range) {
            return Err(Error::Setting(format!("GTAO constants out of range: {self:?}")));
        }
        if !(0.0..=1.0).contains(&self.thin_occluder_compensation) {
            return Err(Error::Setting(format!("GTAO thin-occluder compensation {} is outside [0, 1]", self.thin_occluder_compensation)));
        }
        Ok(())
    }

    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "slices": self.slices,
            "steps_per_side": self.steps,
            "radius_multiplier": self.radius_multiplier,
            "falloff_range": self.falloff_range,
            "sample_distribution_power": self.sample_distribution_power,
            "thin_occluder_compensation": self.thin_occluder_compensation,
            "final_value_power": self.final_value_power,
        })
    }

    fn overrides(&self) -> [(&'static str, f64); 7] {
        [
            ("GTAO_SLICES", self.slices as f64),
            ("GTAO_STEPS", self.steps as f64),
            ("GTAO_RADIUS_MULTIPLIER", self.radius_multiplier as f64),
            ("GTAO_FALLOFF_RANGE", self.falloff_range as f64),
            ("GTAO_SAMPLE_DISTRIBUTION_POWER", self.sample_distribution_power as f64),
            ("GTAO_THIN_OCCLUDER_COMPENSATION", self.thin_occluder_compensation as f64),
            ("GTAO_FINAL_VALUE_POWER", self.final_value_power as f64),
        ]
    }
}

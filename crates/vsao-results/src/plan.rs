//! What a run measures, at which sizes: the full plan of docs/results.md, or `--quick`'s toy one.

use std::path::PathBuf;

use vsao::bench::Frames;

/// What to measure, at which sizes.
pub struct Plan {
    pub quick: bool,
    pub models: PathBuf,
    /// The model of the paper's table, in `models` (the paper used the Stanford bunny).
    pub main_model: String,
    pub frames: u32,
    pub warmup: u32,
    pub table_size: u32,
    pub table_bins: Vec<u32>,
    /// Samples per pixel of the reference the table times (the paper's 36).
    pub table_reference_spp: u32,
    pub scale_sizes: Vec<u32>,
    pub scale_size: u32,
    pub scale_bins: Vec<u32>,
    pub scale_samples: Vec<u32>,
    pub quality_size: u32,
    pub quality_bins: Vec<u32>,
    pub quality_samples: Vec<u32>,
    /// Samples per pixel of the references that errors are measured against.
    pub reference_spp: u32,
    /// Models of the Fig. 5 grid, those of them found in `models`.
    pub figure5_models: Vec<String>,
    /// Also check the reference against Blender Cycles (`--cycles`; needs Blender).
    pub cycles: bool,
}

impl Plan {
    /// The warm-up and timed frames of each benchmark.
    pub fn frames(&self) -> Frames {
        Frames { warmup: self.warmup, frames: self.frames }
    }

    /// docs/results.md's sizes, with `frames` timed frames a benchmark.
    pub fn full(models: PathBuf, frames: u32) -> Plan {
        Plan {
            quick: false,
            models,
            main_model: "stanford-bunny.obj".into(),
            frames,
            warmup: 2,
            table_size: 1024,
            table_bins: vec![512, 384, 256, 128],
            table_reference_spp: 36,
            scale_sizes: vec![256, 512, 1024, 2048],
            scale_size: 1024,
            scale_bins: vec![64, 128, 256, 512, 768, 1024],
            scale_samples: vec![8, 16, 36, 64, 128],
            quality_size: 512,
            quality_bins: vec![32, 64, 128, 256, 512, 1024],
            quality_samples: vec![4, 8, 16, 36, 64, 128, 256],
            reference_spp: 256,
            figure5_models: ["stanford-bunny.obj", "igea.ply", "rocker-arm.obj", "fandisk.obj"].map(String::from).to_vec(),
            cycles: false,
        }
    }

    /// Toy sizes: every code path, in seconds.
    pub fn quick(models: PathBuf, main_model: String) -> Plan {
        Plan {
            quick: true,
            models,
            figure5_models: vec![main_model.clone()],
            main_model,
            frames: 1,
            warmup: 0,
            table_size: 64,
            table_bins: vec![128, 64],
            table_reference_spp: 8,
            scale_sizes: vec![32, 64],
            scale_size: 48,
            scale_bins: vec![64, 128],
            scale_samples: vec![4, 8],
            quality_size: 48,
            quality_bins: vec![64, 128],
            quality_samples: vec![4, 8],
            reference_spp: 16,
            cycles: false,
        }
    }
}

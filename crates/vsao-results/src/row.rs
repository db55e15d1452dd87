//! [`Row`]: the methods and their variants that the quality tables compare.

use vsao::{Method, Settings};

/// GTAO's constants: its exact horizon integral at XeGTAO's sample counts (`GtaoConstants::exact`:
/// no radius multiplier, falloff or power), or XeGTAO's tuned defaults.
fn gtao_constants(exact: bool) -> vsao::settings::GtaoConstants {
    let d = vsao::settings::GtaoConstants::default();
    if exact {
        vsao::settings::GtaoConstants::exact(d.slices, d.steps)
    } else {
        d
    }
}

/// A row of the quality tables: a method and how its settings or voxelization differ from the
/// defaults. The tables find rows by it and print its label.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Row {
    Vsao,
    VsaoFull,
    /// The defaults without the denoiser.
    VsaoNoDenoise,
    /// The paper's settings.
    VsaoPaper,
    /// The defaults with the paper's multiresolution: no refinement at normal edges, bilinear
    /// upsampling (`surface_aware` off).
    VsaoBilinear,
    /// The defaults without the world grid, with the guard band's rule instead.
    VsaoNoWorldGrid,
    /// The defaults on the paper's parity voxelization of every triangle.
    VsaoPlainParity,
    Ssao,
    Gtao,
    /// GTAO's horizon integral without XeGTAO's heuristics ([`gtao_constants`]).
    GtaoExact,
    Vbao,
    Vbao2Layer,
}

impl Row {
    pub fn label(self) -> &'static str {
        match self {
            Row::Vsao => "vsao",
            Row::VsaoFull => "vsao-full",
            Row::VsaoNoDenoise => "vsao, --denoise 0",
            Row::VsaoPaper => "vsao, --preset paper",
            Row::VsaoBilinear => "vsao, --surface-aware false",
            Row::VsaoNoWorldGrid => "vsao, --world-grid off",
            Row::VsaoPlainParity => "vsao, plain parity",
            Row::Ssao => "ssao",
            Row::Gtao => "gtao",
            Row::GtaoExact => "gtao, exact",
            Row::Vbao => "vbao",
            Row::Vbao2Layer => "vbao-2layer",
        }
    }

    pub fn method(self) -> Method {
        match self {
            Row::Vsao | Row::VsaoNoDenoise | Row::VsaoPaper | Row::VsaoBilinear | Row::VsaoNoWorldGrid | Row::VsaoPlainParity => {
                Method::Vsao
            }
            Row::VsaoFull => Method::VsaoFull,
            Row::Ssao => Method::Ssao,
            Row::Gtao | Row::GtaoExact => Method::Gtao,
            Row::Vbao => Method::Vbao,
            Row::Vbao2Layer => Method::Vbao2Layer,
        }
    }

    /// The row's settings, from the defaults `base` (at the radius of the row).
    pub fn settings(self, base: Settings) -> Settings {
        match self {
            Row::VsaoNoDenoise => Settings { denoise: 0, ..base },
            Row::VsaoBilinear => Settings { surface_aware: false, ..base },
            Row::VsaoNoWorldGrid => Settings { world_grid: false, ..base },
            Row::VsaoPaper => Settings { radius: base.radius, ..Settings::paper() },
            Row::GtaoExact => Settings { gtao: gtao_constants(true), ..base },
            _ => base,
        }
    }
}

//! `vsao view`: the interactive viewer.

use vsao_view::ViewError;

use super::shared::{check_outputs, load, scene_input, settings};
use crate::args::ViewArgs;

/// Most frames `view` averages.
const MAX_ACCUMULATE: u32 = 256;

pub(super) fn run(a: ViewArgs) -> Result<(), ViewError> {
    check_outputs(&[a.screenshot.as_deref()], &scene_input(&a.scene))?;
    if !(1..=MAX_ACCUMULATE).contains(&a.accumulate) {
        return Err(ViewError::Invalid { flag: "--accumulate", message: format!("{} is outside [1, {MAX_ACCUMULATE}]", a.accumulate) });
    }
    let method = a.ao.method;
    let loaded = load(&a.scene)?;
    // The viewer renders a sequence: the temporal preset unless another is given.
    let mut ao = a.ao.clone();
    if !ao.preset_given {
        ao.preset = vsao::Preset::Temporal;
    }
    let settings = settings(&ao, loaded.default_radius)?;
    let wipe = a.wipe.as_deref().map(vsao_view::Wipe::parse).transpose()?;
    if let Some(spp) = a.reference_spp {
        if !(1..=vsao::reference::MAX_SPP).contains(&spp) {
            return Err(ViewError::Invalid {
                flag: "--reference-spp",
                message: format!("{spp} is outside [1, {}]", vsao::reference::MAX_SPP),
            });
        }
    }
    let showing = vsao_view::Showing::parse(&a.show, settings.bins)?;
    vsao_view::run(vsao_view::Options {
        scene: loaded.scene,
        camera: loaded.view.camera,
        size: a.scene.size,
        settings,
        preset: ao.preset,
        method,
        default_radius: loaded.default_radius,
        floor: a.scene.floor,
        accumulate: a.accumulate,
        wipe,
        reference_spp: a.reference_spp,
        showing,
        screenshot: a.screenshot,
        exit_after_screenshot: a.exit_after_screenshot,
        widget_map: a.widget_map,
    })
}

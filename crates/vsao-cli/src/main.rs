//! `vsao`: render Voxel-Space Ambient Occlusion, its ray-traced reference, and compare them.
//!
//! A thin layer over the `vsao` library: it parses flags, loads the scene, calls the library and
//! writes files. Every error is one line on stderr and a non-zero exit; no partial file is left.

mod args;
mod commands;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // The Vulkan loader's window-system probe connects to Wayland, whose library prints
    // "error: XDG_RUNTIME_DIR is invalid or not set" on every run without a session. vsao opens
    // no window: a runtime directory with no display socket makes the probe fail quietly, and
    // stderr then carries only vsao's own lines. Set before any thread starts.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("error,wgpu_hal=off")).format_timestamp(None).init();
    // A panic is a bug, but the user still gets one line, not a backtrace dump.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        eprintln!("vsao: internal error (a bug): {msg} at {}", info.location().map(|l| l.to_string()).unwrap_or_default());
    }));
    let cli = args::Cli::parse();
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line, whatever a parser's message holds, naming the flag that sets a setting.
            let (line, code) = e.line_and_code(flag);
            eprintln!("vsao: error: {}", line.split_whitespace().collect::<Vec<_>>().join(" "));
            ExitCode::from(code)
        }
    }
}

/// The flag that sets a library setting or a camera value: `--` and its name with `-` for `_`
/// (the settings' flags are made so from [`vsao::settings::SETTINGS`]), but the field of view's.
fn flag(param: vsao::error::Param) -> String {
    match param {
        vsao::error::Param::Fov => "--fov".to_string(),
        p => format!("--{}", p.name().replace('_', "-")),
    }
}

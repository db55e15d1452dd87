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
            // One line, whatever a parser's message holds, naming flags where the library names
            // its parameters.
            let line = as_flags(&e.to_string().split_whitespace().collect::<Vec<_>>().join(" "));
            eprintln!("vsao: error: {line}");
            ExitCode::from(match e {
                vsao::Error::Setting(_) => 2,
                _ => 1,
            })
        }
    }
}

/// The library's parameters, as its messages name them (`samples`), and the flags that set them.
const FLAGS: [(&str, &str); 28] = [
    ("samples", "--samples"),
    ("steps", "--steps"),
    ("radius", "--radius"),
    ("levels", "--levels"),
    ("guard_band", "--guard-band"),
    ("thickness", "--thickness"),
    ("denoise", "--denoise"),
    ("curvature_threshold", "--curvature-threshold"),
    ("depth_threshold", "--depth-threshold"),
    ("bins", "--bins"),
    ("preset", "--preset"),
    ("traversal", "--traversal"),
    ("depth_range", "--depth-range"),
    ("method", "--method"),
    ("estimator", "--estimator"),
    ("voxelizer", "--voxelizer"),
    ("size", "--size"),
    ("eye", "--eye"),
    ("target", "--target"),
    ("up", "--up"),
    ("fov_y_deg", "--fov"),
    ("near", "--near"),
    ("far", "--far"),
    ("spp", "--spp"),
    ("depth", "--depth"),
    ("frames", "--frames"),
    ("wipe", "--wipe"),
    ("show", "--show"),
];

/// A library message with its parameter names (`` `guard_band` ``) turned into the flags a user
/// of the command line types (`--guard-band`).
fn as_flags(message: &str) -> String {
    let mut out = message.to_string();
    for (name, flag) in FLAGS {
        out = out.replace(&format!("`{name}`"), flag);
    }
    out
}

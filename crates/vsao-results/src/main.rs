//! `vsao-results`: runs the measurements behind `docs/results.md` on this machine and writes it,
//! with its plots and image grids, from those runs alone.
//!
//! ```text
//! cargo run --release -p vsao-results -- [--out docs] [--models ../shared/models] [--frames 5] [--cycles]
//! ```
//!
//! `--cycles` adds the reference against Blender Cycles (scripts/cycles-reference.sh; needs Blender).
//!
//! Sections, one module of [`experiments`] each: the paper's §8 table (stages × bin counts),
//! scaling with resolution, triangles, bins and samples, error against bins and samples (Fig. 1),
//! reference against VSAO per model (Fig. 5), the screen-space baselines (SSAO, GTAO) on the halo
//! metric, every method at two radii (8% and 25% of the diagonal) with the paper's point stepping
//! beside the exact traversal and the frame's cost against GTAO's, and real and open geometry.
//! `--quick` runs the same code at toy sizes, for the test suite.

mod experiments;
mod machine;
mod plan;
mod plot;
mod report;
mod row;
mod run;

use std::path::PathBuf;

use vsao::{Error, GpuContext, Renderer, Result};

use experiments::{baselines, cycles, figure5, open_geometry, quality, scaling, stage_table, two_radii, HELMET};
use plan::Plan;
use run::{Run, Staged};

fn main() {
    // As vsao's CLI: without a session, the Vulkan loader's Wayland probe would print an error
    // line on every run; a runtime directory with no display socket keeps it quiet.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    if let Err(e) = run_cli() {
        eprintln!("vsao-results: error: {e}");
        std::process::exit(if matches!(e, Error::Setting(_)) { 2 } else { 1 });
    }
}

/// The output folder and the plan from the command line; `None` after `--help`.
fn parse_flags() -> Result<Option<(PathBuf, Plan)>> {
    let mut out = PathBuf::from("docs");
    let mut models = PathBuf::from("../shared/models");
    let mut frames = 5;
    let mut quick = false;
    let mut main_model = None;
    let mut cycles = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |name: &str| args.next().ok_or_else(|| Error::Setting(format!("{name} needs a value")));
        match a.as_str() {
            "--out" => out = value("--out")?.into(),
            "--models" => models = value("--models")?.into(),
            "--frames" => {
                let v = value("--frames")?;
                frames =
                    v.parse().ok().filter(|&f| f >= 1).ok_or_else(|| Error::Setting(format!("--frames {v}: expected an integer >= 1")))?;
            }
            "--main-model" => main_model = Some(value("--main-model")?),
            "--quick" => quick = true,
            "--cycles" => cycles = true,
            "-h" | "--help" => {
                println!("vsao-results [--out DIR] [--models DIR] [--frames N] [--main-model FILE] [--quick] [--cycles]");
                return Ok(None);
            }
            other => return Err(Error::Setting(format!("unknown argument {other}"))),
        }
    }
    let mut plan = if quick {
        Plan::quick(models, main_model.unwrap_or_else(|| "stanford-bunny.obj".into()))
    } else {
        let mut p = Plan::full(models, frames);
        if let Some(m) = main_model {
            p.main_model = m;
        }
        p
    };
    plan.cycles = cycles;
    Ok(Some((out, plan)))
}

/// Checks what the run needs before anything is written, then runs it.
fn run_cli() -> Result<()> {
    let Some((out, plan)) = parse_flags()? else { return Ok(()) };
    if !out.is_dir() {
        return Err(Error::Io { path: out, reason: "the output folder does not exist".into() });
    }
    if plan.cycles && !std::process::Command::new("blender").arg("--version").output().is_ok_and(|o| o.status.success()) {
        return Err(Error::Setting("--cycles needs Blender (the Debian package `blender`) on the PATH".into()));
    }
    if !plan.models.join(&plan.main_model).is_file() {
        return Err(Error::Io { path: plan.models.join(&plan.main_model), reason: "the table's model is missing (see --models)".into() });
    }
    plot::register_font()?;
    let images = out.join("results");
    std::fs::create_dir_all(&images).map_err(|e| Error::Io { path: images.clone(), reason: e.to_string() })?;
    let r = Renderer::new(GpuContext::new_headless()?)?;
    if !r.context().has_timestamps() {
        return Err(Error::Unsupported {
            adapter: r.context().adapter_label(),
            missing: "timestamp queries, which the timings need".into(),
        });
    }
    // Read before anything is written: a missing or unreadable file only leaves the comparison out.
    let previous = std::fs::read_to_string(out.join("results.json")).ok().and_then(|t| serde_json::from_str(&t).ok());
    let mut run = Run { r, plan, out, images, data: Default::default(), previous, md: String::new() };
    run_all(&mut run)
}

/// Every section in results.md's order, the scenes they share staged as they are first needed;
/// then the files.
fn run_all(run: &mut Run) -> Result<()> {
    let main = run.stage_model(&run.plan.main_model.clone(), true)?;
    let default = run.stage_builtin("default")?;
    machine::header(run);
    eprintln!("vsao-results: the paper's table");
    stage_table::measure(run, &main)?;
    eprintln!("vsao-results: scaling");
    scaling::measure(run, &main)?;
    eprintln!("vsao-results: quality");
    quality::measure(run, &[&default, &main])?;
    eprintln!("vsao-results: figure 5");
    figure5::measure(run)?;
    eprintln!("vsao-results: baselines");
    baselines::measure(run, &[&default, &main])?;
    eprintln!("vsao-results: two radii");
    let helmet = if run.plan.models.join(HELMET).is_file() { Some(run.stage_model(HELMET, false)?) } else { None };
    let fins = run.stage_builtin("fins")?;
    let mut scenes = vec![&default, &main];
    scenes.extend(helmet.as_ref());
    scenes.push(&fins);
    two_radii::measure(run, &scenes, &main)?;
    eprintln!("vsao-results: real and open geometry");
    let mut open: Vec<Staged> = Vec::new();
    for name in ["room", "cellar", "open-box", "overlap", "flipped-floor"] {
        open.push(run.stage_builtin(name)?);
    }
    let mut open_scenes: Vec<&Staged> = open.iter().collect();
    open_scenes.extend(helmet.as_ref());
    open_scenes.push(&main);
    open_geometry::measure(run, &open_scenes, &main, helmet.as_ref())?;
    if run.plan.cycles {
        eprintln!("vsao-results: the reference against Cycles");
        cycles::measure(run, helmet.is_some())?;
    }
    machine::footer(run);
    run.write()
}

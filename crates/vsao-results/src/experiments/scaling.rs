//! Scaling: vsao's cost per stage against resolution, triangle count (every model), bin count and
//! sample count, each swept alone from the defaults; plots and the growth exponents.

use std::fmt::Write;

use serde_json::json;
use vsao::bench::BenchRun;
use vsao::timing::Stage;
use vsao::{Method, Result, Settings};

use crate::plot::{line_plot, Series};
use crate::report::{rel, run_json};
use crate::run::{Run, Staged};

/// Each sweep's runs against its x (pixels, bins, samples); the triangle sweep's with its model.
struct Sweeps {
    by_size: Vec<(f64, BenchRun)>,
    by_triangles: Vec<(String, f64, BenchRun)>,
    by_bins: Vec<(f64, BenchRun)>,
    by_samples: Vec<(f64, BenchRun)>,
}

/// Runs the four sweeps, plots them and writes the section.
pub fn measure(run: &mut Run, main: &Staged) -> Result<()> {
    let sweeps = sweep(run, main)?;
    plot(run, main, &sweeps)?;
    report(run, main, &sweeps);
    Ok(())
}

fn sweep(run: &mut Run, main: &Staged) -> Result<Sweeps> {
    let base = run.settings(main);
    let mut by_size = Vec::new();
    for &size in &run.plan.scale_sizes.clone() {
        by_size.push((size as f64 * size as f64, run.time(main, size, &base, Method::Vsao)?));
    }
    let mut by_triangles = Vec::new();
    for file in run.model_files()? {
        let s = run.stage_model(&file, true)?;
        let settings = run.settings(&s);
        let bench = run.time(&s, run.plan.scale_size, &settings, Method::Vsao)?;
        by_triangles.push((s.name.clone(), s.scene.mesh.triangle_count() as f64, bench));
    }
    by_triangles.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut by_bins = Vec::new();
    for &bins in &run.plan.scale_bins.clone() {
        by_bins.push((bins as f64, run.time(main, run.plan.scale_size, &Settings { bins, ..base }, Method::Vsao)?));
    }
    let mut by_samples = Vec::new();
    for &samples in &run.plan.scale_samples.clone() {
        by_samples.push((samples as f64, run.time(main, run.plan.scale_size, &Settings { samples, ..base }, Method::Vsao)?));
    }
    Ok(Sweeps { by_size, by_triangles, by_bins, by_samples })
}

/// One plot a sweep, its stage groups as lines.
fn plot(run: &Run, main: &Staged, sweeps: &Sweeps) -> Result<()> {
    let Sweeps { by_size, by_triangles, by_bins, by_samples } = sweeps;
    let tri: Vec<(f64, BenchRun)> = by_triangles.iter().map(|(_, t, r)| (*t, r.clone())).collect();
    let plots = [
        ("scaling_resolution.png", "Cost against resolution", "pixels", by_size),
        ("scaling_triangles.png", "Cost against triangle count (every model + floor)", "triangles", &tri),
        ("scaling_bins.png", "Cost against bin count", "bins per pixel", by_bins),
        ("scaling_samples.png", "Cost against sample count", "directions per pixel (exact traversal)", by_samples),
    ];
    for (file, title, x, runs) in plots {
        // The triangle sweep runs every model; the others run the main one.
        let title = if file == "scaling_triangles.png" { title.to_string() } else { format!("{title}, {}", main.name) };
        line_plot(&run.image_path(file), &title, x, &format!("{}, ms (median)", headline_name(runs)), &stage_series(runs), true)?;
    }
    Ok(())
}

/// One series per stage group against x: the two per-pixel stages, the multiresolution stages
/// together, and the total.
fn stage_series(runs: &[(f64, BenchRun)]) -> Vec<Series> {
    let groups: [(&str, &[Stage]); 5] = [
        ("gbuffer", &[Stage::GBuffer, Stage::DepthFit]),
        ("voxelize", &[Stage::Voxelize]),
        ("occlusion", &[Stage::Occlusion]),
        ("curvature+refine+upsample+gather", &[Stage::Curvature, Stage::Refine, Stage::Upsample, Stage::Gather]),
        ("total", &[]),
    ];
    groups
        .iter()
        .map(|(name, stages)| Series {
            name: name.to_string(),
            points: runs
                .iter()
                .map(|(x, r)| (*x, if stages.is_empty() { r.headline_total() } else { stages.iter().map(|&s| r.headline(s).median).sum() }))
                .collect(),
        })
        .collect()
}

/// What the headline figures of these runs are.
fn headline_name(runs: &[(f64, BenchRun)]) -> &'static str {
    if runs.first().is_some_and(|(_, r)| r.wall_is_headline) {
        "wall-clock per stage"
    } else {
        "GPU time"
    }
}

/// The sweeps' table, growth exponents and plots.
fn report(run: &mut Run, main: &Staged, sweeps: &Sweeps) {
    let Sweeps { by_size, by_triangles, by_bins, by_samples } = sweeps;
    let img = |f: &str| rel(&run.images.join(f), &run.out);
    let (p_res, p_tri, p_bins, p_samp) =
        (img("scaling_resolution.png"), img("scaling_triangles.png"), img("scaling_bins.png"), img("scaling_samples.png"));
    let md = &mut run.md;
    let _ = writeln!(md, "## Scaling (method vsao)\n");
    let _ = writeln!(
        md,
        "{}, the defaults (512 bins, 12 directions traversed exactly, 2 denoise passes, a 25% guard band) unless varied, at {}² but for the resolution sweep. The triangle sweep renders every \
         model with a floor, each framed to fill the view, so coverage and depth complexity change with the model too.\n",
        main.name, run.plan.scale_size
    );
    // Growth exponents between the ends of each sweep: time ∝ x^k.
    // `None`: the whole frame.
    let slope = |runs: &[(f64, BenchRun)], stage: Option<Stage>| {
        let (a, b) = (&runs[0], &runs[runs.len() - 1]);
        let t = |r: &BenchRun| stage.map_or_else(|| r.headline_total(), |st| r.headline(st).median);
        (t(&b.1) / t(&a.1)).ln() / (b.0 / a.0).ln()
    };
    let _ = writeln!(md, "| sweep | x | total ms | voxelize ms | occlusion ms |\n|---|---|---|---|---|");
    let mut row = |sweep: &str, x: f64, r: &BenchRun| {
        let (total, vox, occ) = (r.headline_total(), r.headline(Stage::Voxelize).median, r.headline(Stage::Occlusion).median);
        let _ = writeln!(md, "| {sweep} | {x} | {total:.1} | {vox:.1} | {occ:.1} |");
    };
    for (name, runs) in [("pixels", by_size), ("bins", by_bins), ("samples", by_samples)] {
        for (x, r) in runs {
            row(name, *x, r);
        }
    }
    for (name, tri, r) in by_triangles {
        row(&format!("triangles ({name})"), *tri, r);
    }
    let tri: Vec<(f64, BenchRun)> = by_triangles.iter().map(|(_, t, r)| (*t, r.clone())).collect();
    let _ = writeln!(
        md,
        "\nGrowth exponents k (time ∝ x^k between the ends of each sweep): total against pixels {:.2}, voxelize against bins \
         {:.2}, occlusion against samples {:.2}, voxelize against triangles {:.2}, total against triangles {:.2}.\n",
        slope(by_size, None),
        slope(by_bins, Some(Stage::Voxelize)),
        slope(by_samples, Some(Stage::Occlusion)),
        slope(&tri, Some(Stage::Voxelize)),
        slope(&tri, None)
    );
    let _ = writeln!(md, "![resolution]({p_res})\n![triangles]({p_tri})\n![bins]({p_bins})\n![samples]({p_samp})\n");
    let js = |runs: &[(f64, BenchRun)]| runs.iter().map(|(x, r)| json!({"x": x, "run": run_json(r)})).collect::<Vec<_>>();
    run.data.insert(
        "scaling".into(),
        json!({"scene": main.name, "resolution": js(by_size), "bins": js(by_bins), "samples": js(by_samples),
               "triangles": by_triangles.iter().map(|(n, t, r)| json!({"model": n, "triangles": t, "run": run_json(r)})).collect::<Vec<_>>()}),
    );
}

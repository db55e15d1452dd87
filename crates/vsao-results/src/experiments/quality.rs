//! Error against bins and samples (Fig. 1): vsao's and vsao-full's MAE against a high-spp
//! reference as each is varied from the defaults, the references' own noise floor, and the
//! paper's Fig. 1 grid of the last scene at rising bin counts.

use std::fmt::Write;

use serde_json::json;
use vsao::compare::compare;
use vsao::{Method, Result, Settings};

use crate::plot::{ao_rgb, grid, line_plot, Rgb, Series};
use crate::report::rel;
use crate::run::{Run, Staged};

/// The sweeps' errors: one series a method and scene against bins and against samples; each
/// scene's noise floor; and Fig. 1's panels.
struct Errors {
    bins: Vec<Series>,
    samples: Vec<Series>,
    floors: Vec<(String, f64)>,
    figure1: Vec<Rgb>,
}

/// Sweeps bins and samples on each scene, plots the errors and writes the section.
pub fn measure(run: &mut Run, scenes: &[&Staged]) -> Result<()> {
    let errors = sweep(run, scenes)?;
    plot(run, &errors)?;
    report(run, &errors);
    Ok(())
}

fn sweep(run: &mut Run, scenes: &[&Staged]) -> Result<Errors> {
    let size = run.plan.quality_size;
    let spp = run.plan.reference_spp;
    let mut bins_series = Vec::new();
    let mut samples_series = Vec::new();
    let mut floors = Vec::new();
    // Fig. 1: the last scene's reference, then vsao at each bin count up to 512.
    let mut figure1 = Vec::new();
    for (k, s) in scenes.iter().enumerate() {
        let in_figure1 = k + 1 == scenes.len();
        let (reference, _) = run.reference(s, size, spp, 0)?;
        // Two independent references differ by their own noise: the floor under any error here.
        let (other, _) = run.reference(s, size, spp, 1)?;
        floors.push((s.name.clone(), compare(&other, &reference, None)?.mae));
        let base = run.settings(s);
        if in_figure1 {
            figure1.push(ao_rgb(&reference));
        }
        for method in [Method::Vsao, Method::VsaoFull] {
            let mut pts = Vec::new();
            for &bins in &run.plan.quality_bins.clone() {
                let ao = run.render(s, size, &Settings { bins, ..base }, method)?;
                pts.push((bins as f64, compare(&ao, &reference, None)?.mae));
                if in_figure1 && method == Method::Vsao && bins <= 512 {
                    figure1.push(ao_rgb(&ao));
                }
            }
            bins_series.push(Series { name: format!("{}, {}", method.name(), s.name), points: pts });
            let mut pts = Vec::new();
            for &samples in &run.plan.quality_samples.clone() {
                let ao = run.render(s, size, &Settings { samples, ..base }, method)?;
                pts.push((samples as f64, compare(&ao, &reference, None)?.mae));
            }
            samples_series.push(Series { name: format!("{}, {}", method.name(), s.name), points: pts });
        }
    }
    Ok(Errors { bins: bins_series, samples: samples_series, floors, figure1 })
}

/// The two error plots and the Fig. 1 grid.
fn plot(run: &Run, errors: &Errors) -> Result<()> {
    let (size, spp) = (run.plan.quality_size, run.plan.reference_spp);
    let caption = format!("{size}x{size}, against a {spp}-spp reference");
    line_plot(
        &run.image_path("error_bins.png"),
        &format!("MAE against bin count ({caption})"),
        "bins per pixel",
        "MAE",
        &errors.bins,
        false,
    )?;
    line_plot(
        &run.image_path("error_samples.png"),
        &format!("MAE against sample count ({caption})"),
        "samples per pixel",
        "MAE",
        &errors.samples,
        false,
    )?;
    grid(&run.image_path("figure1_bins.png"), std::slice::from_ref(&errors.figure1))
}

/// The error tables, the noise floor and the figures.
fn report(run: &mut Run, errors: &Errors) {
    let Errors { bins, samples, floors, .. } = errors;
    let img = |f: &str| rel(&run.images.join(f), &run.out);
    let (p_bins, p_samp, p_fig1) = (img("error_bins.png"), img("error_samples.png"), img("figure1_bins.png"));
    let size = run.plan.quality_size;
    let spp = run.plan.reference_spp;
    let md = &mut run.md;
    let _ = writeln!(md, "## Quality against bins and samples (Fig. 1)\n");
    let _ = writeln!(md, "{size}×{size}, default settings but the one varied, MAE against a {spp}-spp reference.\n");
    for (title, series, unit) in [("bins", bins, "bins"), ("samples", samples, "samples")] {
        let xs: Vec<f64> = series[0].points.iter().map(|p| p.0).collect();
        let _ = write!(md, "| MAE | ");
        for x in &xs {
            let _ = write!(md, "{x} {unit} | ");
        }
        let _ = write!(md, "\n|---|");
        for _ in &xs {
            let _ = write!(md, "---|");
        }
        let _ = writeln!(md);
        for s in series {
            let _ = write!(md, "| {} |", s.name);
            for p in &s.points {
                let _ = write!(md, " {:.4} |", p.1);
            }
            let _ = writeln!(md);
        }
        let _ = writeln!(md, "\n![error against {title}]({})\n", if title == "bins" { &p_bins } else { &p_samp });
    }
    let _ = write!(md, "Noise floor: two independent {spp}-spp references differ by MAE ");
    let _ = writeln!(md, "{}.\n", floors.iter().map(|(n, m)| format!("{m:.4} ({n})")).collect::<Vec<_>>().join(", "));
    let _ = writeln!(
        md,
        "Fig. 1 after the paper, the last scene above: the reference, then vsao at {} bins.\n\n![bins]({p_fig1})\n",
        run.plan.quality_bins.iter().filter(|&&b| b <= 512).map(|b| b.to_string()).collect::<Vec<_>>().join(", ")
    );
    let js = |v: &[Series]| v.iter().map(|s| json!({"name": s.name, "points": s.points})).collect::<Vec<_>>();
    run.data.insert(
        "quality".into(),
        json!({"size": size, "reference_spp": spp, "bins": js(bins), "samples": js(samples),
               "noise_floor": floors.iter().map(|(n, m)| json!({"scene": n, "mae": m})).collect::<Vec<_>>()}),
    );
}

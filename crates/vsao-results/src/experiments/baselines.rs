//! The screen-space baselines on the halo metric: vsao, vsao-full, ssao, gtao, vbao and
//! vbao-2layer on the same G-buffer, radius and samples, against the reference, with the error in
//! the band where a screen-space method's halo lies.

use std::fmt::Write;

use serde_json::json;
use vsao::bench::BenchRun;
use vsao::compare::{compare, HaloBand, Metrics};
use vsao::timing::Stage;
use vsao::Result;

use super::error_panel;
use crate::plot::{ao_rgb, grid, Rgb};
use crate::report::{artefact_cells, metrics_json, rel, run_json, table_head, ARTEFACT_HEADER};
use crate::row::Row;
use crate::run::{Run, Staged};

/// A scene's name, and each method's row: its timing and metrics.
type BaselineScene = (String, Vec<(Row, BenchRun, Metrics)>);

/// Times and compares every method on each scene, grids them and writes the section.
pub fn measure(run: &mut Run, scenes: &[&Staged]) -> Result<()> {
    let size = run.plan.quality_size;
    let spp = run.plan.reference_spp;
    let rows = [Row::Vsao, Row::VsaoFull, Row::Ssao, Row::Gtao, Row::GtaoExact, Row::Vbao, Row::Vbao2Layer];
    let mut results = Vec::new();
    for (k, s) in scenes.iter().enumerate() {
        let (reference, depth) = run.reference(s, size, spp, 0)?;
        let mut row = vec![ao_rgb(&reference)];
        let mut heat = vec![Rgb { width: size, height: size, data: vec![255; (size * size * 3) as usize] }];
        let mut per_method = Vec::new();
        for row_kind in rows {
            let (method, settings) = (row_kind.method(), row_kind.settings(run.settings(s)));
            let bench = run.time(s, size, &settings, method)?;
            let ao = run.r.last_frame().read_ao()?;
            let halo = HaloBand::new(&depth, settings.radius, s.view(size).camera.fov_y_deg);
            let m = compare(&ao, &reference, Some(halo))?;
            if !matches!(row_kind, Row::VsaoFull | Row::GtaoExact) {
                row.push(ao_rgb(&ao));
                heat.push(error_panel(&ao, &reference, size));
            }
            per_method.push((row_kind, bench, m));
        }
        grid(&run.image_path(&format!("baselines_{k}.png")), &[row, heat])?;
        results.push((s.name.clone(), per_method));
    }
    report(run, size, spp, &results);
    Ok(())
}

/// The settings, then a table, a verdict on the halo and the grid a scene.
fn report(run: &mut Run, size: u32, spp: u32, results: &[BaselineScene]) {
    let images: Vec<String> = (0..results.len()).map(|k| rel(&run.images.join(format!("baselines_{k}.png")), &run.out)).collect();
    let md = &mut run.md;
    let _ = writeln!(md, "## Screen-space baselines: SSAO, GTAO, VBAO and two-layer VBAO on the halo metric\n");
    let _ = writeln!(
        md,
        "{size}×{size}; every method on the same G-buffer with the same radius, and vsao, vsao-full and ssao with the same \
         12 directions (vsao exactly traversed), and the same 2 denoise passes and 25% guard band for all; gtao at XeGTAO's defaults (3 slices × 3 steps per side, thin-occluder compensation 0; see \
         [baselines.md](baselines.md)) and `gtao, exact` its horizon integral without the radius multiplier, falloff \
         and power; vbao and vbao-2layer at 4 × 4 taps, thickness R/4. Metrics against a {spp}-spp reference; the halo band is `compare --depth`'s: the \
         far side of every depth edge, out to the AO radius projected at its depth, where a screen-space method's halo \
         lies (halo bias < 0: darker than the reference there).\n"
    );
    let mut data = Vec::new();
    for ((scene, per_method), image) in results.iter().zip(&images) {
        data.push(scene_section(md, scene, per_method, image));
    }
    run.data.insert("baselines".into(), json!({"size": size, "reference_spp": spp, "scenes": data}));
}

/// One scene's table, halo verdict and grid; its results.json entry.
fn scene_section(md: &mut String, scene: &str, per_method: &[(Row, BenchRun, Metrics)], image: &str) -> serde_json::Value {
    let _ = writeln!(md, "### {scene}\n");
    let _ = writeln!(
        md,
        "{}",
        table_head(&format!("method | MAE | RMSE | SSIM | bias | {ARTEFACT_HEADER} | halo MAE | halo bias | occlusion ms | total ms"))
    );
    for (row, r, m) in per_method {
        let _ = writeln!(
            md,
            "| {} | {:.4} | {:.4} | {:.3} | {:+.4} | {} | {} | {} | {:.1} | {:.1} |",
            row.label(),
            m.mae,
            m.rmse,
            m.ssim,
            m.bias,
            artefact_cells(m),
            m.halo_mae.map_or("–".into(), |h| format!("{h:.4}")),
            m.halo_bias.map_or("–".into(), |h| format!("{h:+.4}")),
            r.headline(Stage::Occlusion).median,
            r.headline_total()
        );
    }
    let get = |want: Row| per_method.iter().find(|(n, ..)| *n == want).map(|(.., m)| m.clone());
    if let (Some(v), Some(s), Some(g)) = (get(Row::Vsao), get(Row::Ssao), get(Row::Gtao)) {
        let (vh, sh, gh) = (v.halo_mae.unwrap_or(f64::NAN), s.halo_mae.unwrap_or(f64::NAN), g.halo_mae.unwrap_or(f64::NAN));
        let halo = if vh <= 0.5 * sh { "at most half" } else { "more than half" };
        let mae = if v.mae < s.mae { "lower than" } else { "not lower than" };
        let _ = writeln!(
            md,
            "\nvsao's halo MAE is {vh:.4}, {halo} of SSAO's {sh:.4} (ratio {:.2}); its MAE {:.4} is {mae} SSAO's {:.4}. GTAO: \
             halo MAE {gh:.4}, MAE {:.4}.\n",
            vh / sh,
            v.mae,
            s.mae,
            g.mae
        );
    }
    let _ = writeln!(
        md,
        "Top row: reference, vsao, ssao, gtao, vbao, vbao-2layer; bottom row: |method − reference| (0 to 0.25).\n\n![{scene}]({image})\n"
    );
    json!({"scene": scene, "methods": per_method.iter().map(|(n, r, x)| json!({"method": n.label(), "run": run_json(r), "metrics": metrics_json(x)})).collect::<Vec<_>>()})
}

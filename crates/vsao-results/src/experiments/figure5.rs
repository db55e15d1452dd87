//! Reference against vsao per model (Fig. 5): each model of the plan's list on its floor, at the
//! defaults, with its error heatmap and the halo band's error.

use std::fmt::Write;

use serde_json::json;
use vsao::compare::{compare, HaloBand, Metrics};
use vsao::{Method, Result};

use super::error_panel;
use crate::plot::{ao_rgb, grid};
use crate::report::{artefact_cells, metrics_json, rel, table_head, ARTEFACT_HEADER};
use crate::run::Run;

/// A model's name, triangle and boundary-edge counts, and its metrics.
type ModelRow = (String, usize, usize, Metrics);

/// Renders each model found against its reference, grids them and writes the section.
pub fn measure(run: &mut Run) -> Result<()> {
    let size = run.plan.quality_size;
    let spp = run.plan.reference_spp;
    let mut rows = Vec::new();
    let mut metrics = Vec::new();
    for file in run.plan.figure5_models.clone() {
        if !run.plan.models.join(&file).is_file() {
            continue;
        }
        let s = run.stage_model(&file, true)?;
        let (reference, depth) = run.reference(&s, size, spp, 0)?;
        let settings = run.settings(&s);
        let ao = run.render(&s, size, &settings, Method::Vsao)?;
        let halo = HaloBand::new(&depth, settings.radius, s.view(size).camera.fov_y_deg);
        let m = compare(&ao, &reference, Some(halo))?;
        rows.push(vec![ao_rgb(&reference), ao_rgb(&ao), error_panel(&ao, &reference, size)]);
        metrics.push((s.name.clone(), s.scene.mesh.triangle_count(), s.scene.boundary_edges, m));
    }
    grid(&run.image_path("figure5_models.png"), &rows)?;
    report(run, &metrics);
    Ok(())
}

/// The models' metrics and the grid.
fn report(run: &mut Run, metrics: &[ModelRow]) {
    let p = rel(&run.images.join("figure5_models.png"), &run.out);
    let size = run.plan.quality_size;
    let md = &mut run.md;
    let _ = writeln!(md, "## Reference against VSAO per model (Fig. 5)\n");
    let _ = writeln!(
        md,
        "{size}×{size}, method vsao at the defaults, reference at {} spp. Rows: the models below, in order; columns: \
         reference, vsao, |vsao − reference| (0 to 0.25, inferno ramp).\n",
        run.plan.reference_spp
    );
    let _ = writeln!(
        md,
        "{}",
        table_head(&format!("model | triangles | boundary edges | MAE | RMSE | SSIM | bias | {ARTEFACT_HEADER} | halo MAE"))
    );
    for (name, tris, edges, m) in metrics {
        let _ = writeln!(
            md,
            "| {name} | {tris} | {edges} | {:.4} | {:.4} | {:.3} | {:+.4} | {} | {} |",
            m.mae,
            m.rmse,
            m.ssim,
            m.bias,
            artefact_cells(m),
            m.halo_mae.map_or("–".into(), |h| format!("{h:.4}"))
        );
    }
    let _ = writeln!(md, "\n![models]({p})\n");
    run.data.insert(
        "figure5".into(),
        json!(metrics
            .iter()
            .map(|(n, t, e, m)| json!({"model": n, "triangles": t, "boundary_edges": e, "metrics": metrics_json(m)}))
            .collect::<Vec<_>>()),
    );
}

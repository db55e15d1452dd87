//! AO at two radii, 8% and 25% of each scene's diagonal: every method and vsao's variants
//! against the reference (MAE, bias, SSIM); the paper's point stepping beside the exact traversal
//! in a figure; the frame's cost against GTAO's, timed in the same run; and the world grid each
//! scene and radius builds.

use std::fmt::Write;

use serde_json::json;
use vsao::bench::{time_against, BenchRun, Spread};
use vsao::compare::{compare, Metrics};
use vsao::image_io::AoImage;
use vsao::timing::Stage;
use vsao::WorldGridStats;
use vsao::{FrameInput, Method, Result, Settings};

use super::{error_panel, DEFAULT_RADIUS_FRACTION, RADII};
use crate::plot::{ao_rgb, grid};
use crate::report::{artefact_cells, metrics_json, rel, run_json, table_head, ARTEFACT_HEADER};
use crate::row::Row;
use crate::run::{Run, Staged};

/// The rows of the table, in its order.
const VARIANTS: [Row; 11] = [
    Row::Vsao,
    Row::VsaoFull,
    Row::VsaoBilinear,
    Row::VsaoNoWorldGrid,
    Row::VsaoNoDenoise,
    Row::VsaoPaper,
    Row::Ssao,
    Row::Gtao,
    Row::GtaoExact,
    Row::Vbao,
    Row::Vbao2Layer,
];

/// One scene at one radius: each variant's metrics.
type RadiusRow = (String, f32, Vec<(Row, Metrics)>);

/// A frame's cost: its name, its run, and (beside GTAO's) the median and range of the ratios of
/// interleaved frame pairs.
type CostRow = (String, BenchRun, Option<Spread>);

/// The world grid of one scene at one radius.
type GridRow = (String, f32, WorldGridStats);

/// A panel of the figure: a variant's AO, or the reference's (`None`).
type Panel = (Option<Row>, AoImage);

/// What the comparison at both radii yields.
struct Compared {
    rows: Vec<RadiusRow>,
    grids: Vec<GridRow>,
    figure: Vec<Panel>,
}

/// Compares every variant on each scene at both radii, times the frame against GTAO's on `main`,
/// and writes the section and the world grid's.
pub fn measure(run: &mut Run, scenes: &[&Staged], main: &Staged) -> Result<()> {
    let compared = compare_variants(run, scenes)?;
    figure(run, &compared.figure)?;
    let cost = cost_against_gtao(run, main)?;
    report(run, &compared.rows, main, &cost);
    world_grids(run, &compared.grids);
    Ok(())
}

fn compare_variants(run: &mut Run, scenes: &[&Staged]) -> Result<Compared> {
    let size = run.plan.quality_size;
    let spp = run.plan.reference_spp;
    let mut rows = Vec::new();
    let mut grids = Vec::new();
    let mut figure = Vec::new();
    for (k, s) in scenes.iter().enumerate() {
        for fraction in RADII {
            let radius = s.radius * fraction / DEFAULT_RADIUS_FRACTION;
            let (reference, _) = run.reference_at(s, size, spp, 0, radius)?;
            let base = Settings { radius, ..Settings::default() };
            let mut per = Vec::new();
            for row in VARIANTS {
                let ao = run.render(s, size, &row.settings(base), row.method())?;
                let m = compare(&ao, &reference, None)?;
                // The figure: the default scene at the larger radius.
                if k == 0 && fraction == RADII[1] && matches!(row, Row::Vsao | Row::VsaoNoDenoise | Row::VsaoPaper) {
                    figure.push((Some(row), ao.clone()));
                }
                per.push((row, m));
            }
            if k == 0 && fraction == RADII[1] {
                figure.insert(0, (None, reference.clone()));
            }
            // The world grid the defaults use here, built anew to time its build.
            grids.push((s.name.clone(), fraction, run.r.update_world_grid(&s.geometry, &base)?));
            rows.push((s.name.clone(), fraction, per));
        }
    }
    Ok(Compared { rows, grids, figure })
}

/// The default scene at the larger radius: reference, point stepping, exact, exact + denoise;
/// |error| below.
fn figure(run: &Run, figure: &[Panel]) -> Result<()> {
    let size = run.plan.quality_size;
    let order = [None, Some(Row::VsaoPaper), Some(Row::VsaoNoDenoise), Some(Row::Vsao)];
    let reference = figure.iter().find(|(n, _)| n.is_none()).map(|(_, a)| a.clone()).expect("the reference is in the figure");
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    for want in order {
        let (_, ao) = figure.iter().find(|(n, _)| *n == want).expect("every panel was rendered");
        top.push(ao_rgb(ao));
        bottom.push(error_panel(ao, &reference, size));
    }
    grid(&run.image_path("two_radii.png"), &[top, bottom])
}

/// The frame's cost at the paper's table size against GTAO's, their frames interleaved so that
/// both meet the same load on a machine whose speed drifts (as `vsao bench`).
fn cost_against_gtao(run: &mut Run, main: &Staged) -> Result<Vec<CostRow>> {
    let table_size = run.plan.table_size;
    let base = Settings { radius: main.radius, ..Settings::default() };
    let mut cost = Vec::new();
    let view = main.view(table_size);
    for row in [Row::Vsao, Row::VsaoPaper] {
        let (name, settings) = (row.label(), row.settings(base));
        let frame = FrameInput::new(&main.geometry, &view, &settings, Method::Vsao);
        let (bench, gtao, ratio) = time_against(&mut run.r, &frame, Method::Gtao, run.plan.frames())?;
        cost.push((format!("gtao (beside {name})"), gtao, None));
        cost.push((name.to_string(), bench, Some(ratio)));
    }
    Ok(cost)
}

/// The settings, the table with a verdict a scene and radius, the figure, and the cost table.
fn report(run: &mut Run, rows: &[RadiusRow], main: &Staged, cost: &[CostRow]) {
    let (size, spp, table_size) = (run.plan.quality_size, run.plan.reference_spp, run.plan.table_size);
    let image = rel(&run.images.join("two_radii.png"), &run.out);
    let md = &mut run.md;
    let _ = writeln!(md, "## AO at two radii: 8% and 25% of the scene's diagonal\n");
    let _ = writeln!(
        md,
        "{size}×{size}, against a {spp}-spp reference. At 8% AO is faint and most pixels are nearly white; at 25% it is \
         strong, and errors that the small radius hides show. `vsao` and `vsao-full` at the defaults (exact traversal, \
         12 directions, binary visibility, 2 denoise passes, the world grid and no guard band); `--surface-aware \
         false` the same with the paper's multiresolution (no refinement at normal edges, bilinear upsampling); \
         `--world-grid off` the same without the world grid, with the guard band's rule (10–35%) instead; \
         `--denoise 0` the same without the denoiser; `--preset paper` the paper's 36 × 2 point steps with the area \
         estimator and no guard band; ssao, gtao (XeGTAO's tuned defaults; `gtao, exact` its horizon integral with no \
         radius multiplier, falloff or power, at the same 3 × 3 samples), vbao (4 × 4, thickness R/4) and vbao-2layer \
         (the same over a second depth layer, the nearest surface R/4 behind the first) at the same radius and \
         denoiser, with the guard band's rule. Bias is mean(method − reference): positive is too light.\n"
    );
    let _ = writeln!(md, "{}", table_head(&format!("scene | radius | method | MAE | bias | SSIM | {ARTEFACT_HEADER}")));
    let data = quality_table(md, rows);
    let _ = writeln!(
        md,
        "\nThe default scene at 25%: reference, the paper's point stepping, the exact traversal without and with the \
         denoiser; below each, |method − reference| (0 to 0.25).\n\n![two radii]({image})\n"
    );
    let cost_json = cost_table(md, main, table_size, cost);
    run.data.insert("two_radii".into(), json!({"size": size, "reference_spp": spp, "rows": data, "cost": cost_json}));
}

/// A row a variant, scene and radius, and a verdict under each scene and radius; their
/// results.json entries.
fn quality_table(md: &mut String, rows: &[RadiusRow]) -> Vec<serde_json::Value> {
    let mut data = Vec::new();
    for (scene, fraction, per) in rows {
        for (row, m) in per {
            let _ = writeln!(
                md,
                "| {scene} | {:.0}% | {} | {:.4} | {:+.4} | {:.3} | {} |",
                fraction * 100.0,
                row.label(),
                m.mae,
                m.bias,
                m.ssim,
                artefact_cells(m)
            );
        }
        let get = |want: Row| per.iter().find(|(n, _)| *n == want).map(|(_, m)| m.clone());
        data.push(json!({"scene": scene, "radius_fraction": fraction,
                         "methods": per.iter().map(|(n, m)| json!({"method": n.label(), "metrics": metrics_json(m)})).collect::<Vec<_>>()}));
        if let (Some(v), Some(g), Some(b), Some(b2), Some(p)) =
            (get(Row::Vsao), get(Row::Gtao), get(Row::Vbao), get(Row::Vbao2Layer), get(Row::VsaoPaper))
        {
            let standing = |o: &Metrics| if v.mae < o.mae { "below" } else { "not below" };
            let _ = writeln!(
                md,
                "| | | *{scene}, {:.0}%: vsao's MAE {:.4} is {} GTAO's {:.4}, {} VBAO's {:.4} and {} two-layer VBAO's {:.4}; the paper's point stepping {:.4}* | | | | | | |",
                fraction * 100.0,
                v.mae,
                standing(&g),
                g.mae,
                standing(&b),
                b.mae,
                standing(&b2),
                b2.mae,
                p.mae
            );
        }
    }
    data
}

/// The frames' costs against GTAO's; their results.json entries.
fn cost_table(md: &mut String, main: &Staged, table_size: u32, cost: &[CostRow]) -> Vec<serde_json::Value> {
    let _ = writeln!(md, "### The frame's cost against GTAO's\n");
    let _ = writeln!(
        md,
        "{}, {table_size}×{table_size}, radius 8% of the diagonal, the defaults; medians over the timed frames. Each vsao \
         frame is timed beside a GTAO frame, interleaved, so that both meet the same load on a machine whose speed \
         drifts; × gtao is the median of the pairs' wall-clock ratios, with their range (a ratio survives a noisy \
         machine, a time does not). Both compute AO only for the image, not for the guard band.\n",
        main.name
    );
    let _ = writeln!(md, "| method | occlusion ms | denoise ms | frame ms | × gtao |\n|---|---|---|---|---|");
    let mut cost_json = Vec::new();
    for (name, r, ratio) in cost {
        let total = r.headline_total();
        let shown = ratio.as_ref().map_or("–".into(), |s| format!("{:.2} [{:.2}–{:.2}]", s.median, s.min, s.max));
        let _ = writeln!(
            md,
            "| {name} | {:.1} | {:.1} | {total:.1} | {shown} |",
            r.headline(Stage::Occlusion).median,
            r.headline(Stage::Denoise).median
        );
        cost_json.push(json!({"method": name, "run": run_json(r), "wall_ratio_to_gtao": ratio.as_ref().map(|s| json!({"median": s.median, "min": s.min, "max": s.max}))}));
    }
    let _ = writeln!(md);
    cost_json
}

/// The world grids of the two-radii section's scenes: size, memory and build time.
fn world_grids(run: &mut Run, grids: &[GridRow]) {
    let md = &mut run.md;
    let _ = writeln!(md, "### The world grid\n");
    let _ = writeln!(
        md,
        "The grid the defaults build for each scene and radius (docs/world-grid.md): one bit a voxel, the voxel the \
         power of two at most R/128 within 32 MiB; built once per geometry and voxel size, not per frame. Build time \
         from recording to the end of the wait, on this machine.\n"
    );
    let _ = writeln!(md, "| scene | radius | voxels | voxel | MiB | triangles | build ms |\n|---|---|---|---|---|---|---|");
    let mut data = Vec::new();
    for (scene, fraction, w) in grids {
        let _ = writeln!(
            md,
            "| {scene} | {:.0}% | {}×{}×{} | {} | {:.2} | {} | {:.1} |",
            fraction * 100.0,
            w.dims[0],
            w.dims[1],
            w.dims[2],
            w.voxel,
            w.bytes as f64 / (1 << 20) as f64,
            w.triangles,
            w.build_ms
        );
        data.push(json!({"scene": scene, "radius_fraction": fraction, "dims": w.dims, "voxel": w.voxel, "bytes": w.bytes,
                         "triangles": w.triangles, "build_ms": w.build_ms}));
    }
    let _ = writeln!(md);
    run.data.insert("world_grids".into(), json!(data));
}

//! Real and open geometry: the built-in open scenes, the flight helmet and the main model at both
//! radii, each method against the reference with the frame's time, vsao's robust voxelization
//! beside the paper's plain parity; a figure at 25%; what the guard band and the robust
//! voxelization cost; and the depth bins fitted to the view against the scene's on the interior.

use std::fmt::Write;

use serde_json::json;
use vsao::bench::{time_frames, BenchRun};
use vsao::compare::{compare, Metrics};
use vsao::image_io::AoImage;
use vsao::settings::DepthRange;
use vsao::timing::Stage;
use vsao::BinRange;
use vsao::{FrameInput, Method, Result, Settings};

use super::{error_panel, DEFAULT_RADIUS_FRACTION, RADII};
use crate::plot::{ao_rgb, grid};
use crate::report::{artefact_cells, metrics_json, rel, run_json, table_head, ARTEFACT_HEADER};
use crate::row::Row;
use crate::run::{Run, Staged};

/// The rows of the table, in its order.
const METHODS: [Row; 7] = [Row::Vsao, Row::VsaoPlainParity, Row::Ssao, Row::Gtao, Row::GtaoExact, Row::Vbao, Row::Vbao2Layer];

/// One scene at one radius: per method, its metrics and frame ms.
type OpenRow = (String, f32, Vec<(Row, Metrics, f64)>);

/// A panel pair of the figure: the scene, the method, its AO and the reference.
type Panel = (String, Row, AoImage, AoImage);

/// The interior at one bin count and depth fit: the bins' span and the metrics.
type BinsRow = (u32, DepthRange, BinRange, Metrics);

/// What the section reports.
struct OpenGeometry {
    rows: Vec<OpenRow>,
    cost: Vec<(String, BenchRun)>,
    bins_rows: Vec<BinsRow>,
}

/// Compares and times each method on `scenes` at both radii, grids them, times the guard band
/// and the robust voxelization on `main` and `helmet`, sweeps the interior's depth bins, and
/// writes the section.
pub fn measure(run: &mut Run, scenes: &[&Staged], main: &Staged, helmet: Option<&Staged>) -> Result<()> {
    let (rows, panels) = compare_methods(run, scenes)?;
    figure(run, scenes, &panels)?;
    let cost = costs(run, main, helmet)?;
    let bins_rows = depth_bins(run, scenes)?;
    report(run, &OpenGeometry { rows, cost, bins_rows });
    Ok(())
}

fn compare_methods(run: &mut Run, scenes: &[&Staged]) -> Result<(Vec<OpenRow>, Vec<Panel>)> {
    let size = run.plan.quality_size;
    let spp = run.plan.reference_spp;
    let mut rows = Vec::new();
    let mut figure = Vec::new();
    for s in scenes {
        let plain = run.plain_parity(s)?;
        for fraction in RADII {
            let radius = s.radius * fraction / DEFAULT_RADIUS_FRACTION;
            let (reference, _) = run.reference_at(s, size, spp, 0, radius)?;
            let base = Settings { radius, ..Settings::default() };
            let mut per = Vec::new();
            for row in METHODS {
                let geometry = if row == Row::VsaoPlainParity { &plain } else { &s.geometry };
                let view = s.view(size);
                let settings = row.settings(base);
                let bench = time_frames(&mut run.r, &FrameInput::new(geometry, &view, &settings, row.method()), run.plan.frames())?;
                let ao = run.r.last_frame().read_ao()?;
                let m = compare(&ao, &reference, None)?;
                if fraction == RADII[1] && matches!(row, Row::Vsao | Row::Gtao) {
                    figure.push((s.name.clone(), row, ao.clone(), reference.clone()));
                }
                per.push((row, m, bench.headline_total()));
            }
            rows.push((s.name.clone(), fraction, per));
        }
    }
    Ok((rows, figure))
}

/// One row a scene: reference, vsao, gtao at 25%, and vsao's |error|.
fn figure(run: &Run, scenes: &[&Staged], figure: &[Panel]) -> Result<()> {
    let size = run.plan.quality_size;
    let mut grid_rows = Vec::new();
    for s in scenes {
        let panels: Vec<_> = figure.iter().filter(|(n, ..)| *n == s.name).collect();
        let (Some(v), Some(g)) = (panels.iter().find(|p| p.1 == Row::Vsao), panels.iter().find(|p| p.1 == Row::Gtao)) else { continue };
        grid_rows.push(vec![ao_rgb(&v.3), ao_rgb(&v.2), ao_rgb(&g.2), error_panel(&v.2, &v.3, size)]);
    }
    grid(&run.image_path("open_geometry.png"), &grid_rows)
}

/// The frame's cost at the table's size: GTAO's; vsao's without the guard band and with its
/// rule; plain parity against the robust voxelization.
fn costs(run: &mut Run, main: &Staged, helmet: Option<&Staged>) -> Result<Vec<(String, BenchRun)>> {
    let table_size = run.plan.table_size;
    let mut cost = Vec::new();
    let base = Settings { radius: main.radius, ..Settings::default() };
    cost.push((format!("{}, gtao", main.name), run.time(main, table_size, &base, Method::Gtao)?));
    cost.push((
        format!("{}, vsao, no guard band", main.name),
        run.time(main, table_size, &Settings { guard_band: Some(0.0), ..base }, Method::Vsao)?,
    ));
    cost.push((format!("{}, vsao (the guard band's rule)", main.name), run.time(main, table_size, &base, Method::Vsao)?));
    for s in [Some(main), helmet].into_iter().flatten() {
        let plain = run.plain_parity(s)?;
        let settings = Settings { radius: s.radius, ..Settings::default() };
        let view = s.view(table_size);
        let p = time_frames(&mut run.r, &FrameInput::new(&plain, &view, &settings, Method::Vsao), run.plan.frames())?;
        cost.push((format!("{}, vsao, plain parity", s.name), p));
        if !std::ptr::eq(s, main) {
            cost.push((format!("{}, vsao (robust)", s.name), run.time(s, table_size, &settings, Method::Vsao)?));
        }
    }
    Ok(cost)
}

/// Depth bins on the interior: fitted to the view against the scene's bounds.
fn depth_bins(run: &mut Run, scenes: &[&Staged]) -> Result<Vec<BinsRow>> {
    let size = run.plan.quality_size;
    let spp = run.plan.reference_spp;
    let room = scenes.iter().find(|s| s.name.starts_with("room")).copied();
    let mut bins_rows = Vec::new();
    if let Some(room) = room {
        let (reference, _) = run.reference_at(room, size, spp, 0, room.radius)?;
        for bins in [128, 256, 512] {
            for depth_range in [DepthRange::FitView, DepthRange::FitScene] {
                let settings = Settings { radius: room.radius, bins, depth_range, ..Settings::default() };
                let stats = run.r.render(&FrameInput::new(&room.geometry, &room.view(size), &settings, Method::Vsao))?;
                let ao = run.r.last_frame().read_ao()?;
                bins_rows.push((bins, depth_range, stats.range, compare(&ao, &reference, None)?));
            }
        }
    }
    Ok(bins_rows)
}

/// The settings, the table with a verdict a scene and radius, the figure, the costs and the
/// interior's bins.
fn report(run: &mut Run, section: &OpenGeometry) {
    let (size, spp, table_size) = (run.plan.quality_size, run.plan.reference_spp, run.plan.table_size);
    let image = rel(&run.images.join("open_geometry.png"), &run.out);
    let md = &mut run.md;
    let _ = writeln!(md, "## Real and open geometry\n");
    let _ = writeln!(
        md,
        "The built-in open scenes (`room`: an interior of single-sided planes, 26 long, with tables and chairs of open \
         slabs, seen across; `cellar`: a closed room of single-sided planes under a low ceiling, seen from near one \
         wall; `open-box`: a lidless single-sided box on a single-sided floor; `overlap`: two \
         interpenetrating closed boxes; `flipped-floor`: a floor wound and normalled upside down), the flight helmet \
         and the bunny on its floor. {size}×{size}, the defaults but for the radius, against a {spp}-spp reference. \
         `vsao` voxelizes each component by its kind (closed: parity, united across overlaps; nearly closed: parity \
         with the tail behind holes clipped; sheets: thin shells; see `vsao::voxelize`); `vsao, plain parity` is the \
         same frame on the paper's parity voxelization of every triangle; `gtao, exact` is GTAO's horizon integral \
         without XeGTAO's heuristics. ms is the frame's wall-clock median at this size.\n"
    );
    let _ = writeln!(md, "{}", table_head(&format!("scene | radius | method | MAE | bias | SSIM | {ARTEFACT_HEADER} | ms")));
    let data = quality_table(md, &section.rows);
    let _ = writeln!(
        md,
        "\nAt 25%, one row a scene: reference, vsao, gtao, and |vsao − reference| (0 to 0.25).\n\n![open geometry]({image})\n"
    );
    let cost_json = cost_table(md, table_size, &section.cost);
    let bins_rows = &section.bins_rows;
    if !bins_rows.is_empty() {
        bins_table(md, size, bins_rows);
    }
    let _ = writeln!(md);
    let bins_json: Vec<_> = bins_rows
        .iter()
        .map(|(b, mode, r, m)| json!({"bins": b, "depth_range": mode.name(), "near": r.near, "far": r.far, "metrics": metrics_json(m)}))
        .collect();
    run.data
        .insert("open_geometry".into(), json!({"size": size, "reference_spp": spp, "rows": data, "cost": cost_json, "bins": bins_json}));
}

/// A row a method, scene and radius, and a verdict under each scene and radius; their
/// results.json entries.
fn quality_table(md: &mut String, rows: &[OpenRow]) -> Vec<serde_json::Value> {
    let mut data = Vec::new();
    for (scene, fraction, per) in rows {
        for (row, m, ms) in per {
            let (name, pct) = (row.label(), fraction * 100.0);
            let _ = writeln!(
                md,
                "| {scene} | {pct:.0}% | {name} | {:.4} | {:+.4} | {:.3} | {} | {ms:.1} |",
                m.mae,
                m.bias,
                m.ssim,
                artefact_cells(m)
            );
        }
        let get = |want: Row| per.iter().find(|(n, ..)| *n == want).map(|(_, m, _)| m.clone());
        if let (Some(v), Some(g), Some(b), Some(b2)) = (get(Row::Vsao), get(Row::Gtao), get(Row::Vbao), get(Row::Vbao2Layer)) {
            let standing = |o: &Metrics| if v.mae < o.mae { "below" } else { "not below" };
            let _ = writeln!(
                md,
                "| | | *{scene}, {:.0}%: vsao's MAE {:.4} is {} GTAO's {:.4}, {} VBAO's {:.4} and {} two-layer VBAO's {:.4}* | | | | | | | |",
                fraction * 100.0,
                v.mae,
                standing(&g),
                g.mae,
                standing(&b),
                b.mae,
                standing(&b2),
                b2.mae
            );
        }
        data.push(json!({"scene": scene, "radius_fraction": fraction,
                         "methods": per.iter().map(|(n, m, ms)| json!({"method": n.label(), "metrics": metrics_json(m), "frame_ms": ms})).collect::<Vec<_>>()}));
    }
    data
}

/// The guard band's and the robust voxelization's costs; their results.json entries.
fn cost_table(md: &mut String, table_size: u32, cost: &[(String, BenchRun)]) -> Vec<serde_json::Value> {
    let _ = writeln!(md, "### What the guard band and the robust voxelization cost\n");
    let _ = writeln!(
        md,
        "{table_size}×{table_size}, radius 8% of the diagonal, the defaults; medians over the timed frames, in one run. \
         The guard band widens the G-buffer and the voxelization (AO is computed for the image only); the robust \
         voxelization adds a pass per extra parity layer and the shells.\n"
    );
    let _ = writeln!(md, "| frame | voxelize ms | frame ms |\n|---|---|---|");
    let mut cost_json = Vec::new();
    for (name, r) in cost {
        let _ = writeln!(md, "| {name} | {:.1} | {:.1} |", r.headline(Stage::Voxelize).median, r.headline_total());
        cost_json.push(json!({"frame": name, "run": run_json(r)}));
    }
    cost_json
}

/// The interior's bins at each count and depth fit.
fn bins_table(md: &mut String, size: u32, bins_rows: &[BinsRow]) {
    let _ = writeln!(md, "\n### Depth bins on the interior\n");
    let _ = writeln!(
        md,
        "`room` at 8% of its diagonal, {size}×{size}: the bins fitted to the depths the view sees, widened by R \
         (`--depth-range view`, the default), against the scene's bounds (`scene`).\n"
    );
    let _ = writeln!(md, "| bins | depth range | bins span | MAE | bias |\n|---|---|---|---|---|");
    for (bins, mode, range, m) in bins_rows {
        let _ = writeln!(md, "| {bins} | {} | {:.2}–{:.2} | {:.4} | {:+.4} |", mode.name(), range.near, range.far, m.mae, m.bias);
    }
}

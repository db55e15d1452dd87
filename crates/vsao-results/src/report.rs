//! The markdown of results.md and the raw numbers of results.json, section by section. Every
//! sentence that states a finding is computed from the numbers it states.

use std::fmt::Write;

use serde_json::json;
use vsao::bench::{BenchRun, ReferenceTiming};
use vsao::compare::Metrics;
use vsao::timing::Stage;
use vsao::Method;

use crate::plot::Series;
use crate::{metrics_json, rel, Row, Run, Staged};

fn run_json(r: &BenchRun) -> serde_json::Value {
    let spread = |v: &[(Stage, vsao::bench::Spread)]| -> serde_json::Map<String, serde_json::Value> {
        v.iter().map(|(n, s)| (n.to_string(), json!({"median": s.median, "min": s.min, "max": s.max}))).collect()
    };
    json!({"method": r.method.name(), "width": r.width, "height": r.height, "bins": r.settings.bins, "samples": r.settings.samples,
           "steps": r.settings.steps, "radius": r.settings.radius, "stages_ms": spread(&r.stages), "total_ms": r.total.median,
           "stages_wall_ms": spread(&r.stages_wall), "wall_ms": r.wall.median,
           "headline": if r.wall_is_headline { "stages_wall_ms" } else { "stages_ms" }, "headline_total_ms": r.headline_total()})
}

/// The columns that see what a mean hides: the share of pixels off by more than
/// [`vsao::compare::OUTLIER_ERROR`], the 99th percentile of |error|, and FLIP's mean.
const ARTEFACT_HEADER: &str = "outliers | p99 | FLIP";

fn artefact_cells(m: &Metrics) -> String {
    format!("{:.2}% | {:.3} | {}", 100.0 * m.outliers, m.p99, m.flip.map_or("–".into(), |f| format!("{f:.4}")))
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split_once(':')).map(|(_, v)| v.trim().to_string()))
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

fn os_name() -> String {
    std::fs::read_to_string("/etc/os-release")
        .ok()
        .and_then(|s| s.lines().find_map(|l| l.strip_prefix("PRETTY_NAME=").map(|v| v.trim_matches('"').to_string())))
        .unwrap_or_else(|| std::env::consts::OS.to_string())
}

/// Today's UTC date, from the system clock (days since 1970 to a civil date, after Hinnant).
fn utc_date() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

fn git_commit() -> Option<String> {
    let out = std::process::Command::new("git").args(["rev-parse", "--short", "HEAD"]).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

pub fn header(run: &mut Run) {
    let adapter = run.r.context().adapter_label();
    let threads = rayon::current_num_threads();
    let cpu = cpu_model();
    let os = os_name();
    let date = utc_date();
    let commit = git_commit();
    run.data.insert(
        "machine".into(),
        json!({"adapter": adapter, "cpu": cpu, "threads": threads, "os": os, "date": date, "commit": commit, "quick": run.plan.quick}),
    );
    let md = &mut run.md;
    let _ = writeln!(md, "# Results\n");
    let _ = writeln!(
        md,
        "Written by `cargo run --release -p vsao-results` from one run on one machine; every number and plot below comes \
         from that run. Raw numbers: [results.json](results.json).\n"
    );
    if run.plan.quick {
        let _ = writeln!(md, "**This is a `--quick` run at toy sizes: a check that the generator works, not a measurement.**\n");
    }
    let _ = writeln!(md, "| | |\n|---|---|");
    let _ = writeln!(md, "| GPU adapter | {adapter} |");
    let _ = writeln!(md, "| CPU | {cpu}, {threads} threads (the reference's ray tracer) |");
    let _ = writeln!(md, "| OS | {os} |");
    let _ = writeln!(md, "| date | {date} |");
    if let Some(c) = commit {
        let _ = writeln!(md, "| commit | {c} |");
    }
    let _ = writeln!(
        md,
        "| timing | median of {} frames after {} warm-up frames; per stage, GPU timestamp queries and wall-clock (stages submitted one by one) |\n",
        run.plan.frames, run.plan.warmup
    );
    if adapter.contains("llvmpipe") {
        let _ = writeln!(
            md,
            "The adapter is Mesa's lavapipe, Vulkan on the CPU: the absolute times are a CPU's, many times a GPU's, and their \
             ratios differ from a GPU's (rasterization, atomics and memory traffic cost differently). Each stage is submitted \
             on its own and waited for before the next (`vsao::bench`), and its wall-clock time is \
             kept beside its timestamps. On this CPU adapter the wall-clock times are the headline figures (every table and \
             plot below but the timestamp tables): lavapipe's timestamps miss the tail of a render pass's deferred \
             rasterization, so the mask voxelizer (a render pass alone) times short while the parity voxelizer (whose resolve \
             pass waits for the rasterization) does not, and in some runs they put one stage's time into another's. On a GPU \
             the timestamps are the headline.\n"
        );
    }
}

/// Stages × bin counts of one kind of figure: `wall` per-stage wall-clock, else GPU timestamps.
fn stage_table(md: &mut String, runs: &[(BenchRun, f64)], wall: bool) {
    let pick = |r: &BenchRun, st: Stage| if wall { r.stage_wall(st) } else { r.stage(st) };
    let _ = write!(md, "| {}, ms |", if wall { "wall-clock per stage" } else { "GPU timestamps" });
    for (r, _) in runs {
        let _ = write!(md, " {} bins |", r.settings.bins);
    }
    let _ = write!(md, "\n|---|");
    for _ in runs {
        let _ = write!(md, "---|");
    }
    let _ = writeln!(md);
    for st in Stage::ALL {
        let _ = write!(md, "| {st} |");
        for (r, _) in runs {
            let s = pick(r, st);
            let _ = write!(md, " {:.1} [{:.1}–{:.1}] |", s.median, s.min, s.max);
        }
        let _ = writeln!(md);
    }
    let _ = write!(md, "| **total** |");
    for (r, _) in runs {
        let total: f64 = Stage::ALL.iter().map(|&st| pick(r, st).median).sum();
        let _ = write!(md, " **{total:.1}** |");
    }
    if wall {
        let _ = write!(md, "\n| frame, end to end |");
        for (r, _) in runs {
            let _ = write!(md, " {:.1} |", r.wall.median);
        }
        let _ = write!(md, "\n| MAE vs reference |");
        for (_, mae) in runs {
            let _ = write!(md, " {mae:.4} |");
        }
    }
    let _ = writeln!(md, "\n");
}

/// The first run of the stage table beside the same run of the results this run replaces (its
/// results.json, read before it was overwritten): what a change of the code did to each stage. Left
/// out when there is no previous file, or its first run had other settings or another adapter.
fn against_previous(run: &mut Run, main: &Staged, now: &BenchRun) {
    let Some(prev) = &run.previous else { return };
    let machine = &prev["machine"];
    let Some(old) = prev["table"]["methods"].get(0).and_then(|m| m["runs"].get(0)).map(|r| &r["run"]) else { return };
    let same = prev["table"]["scene"] == json!(main.name)
        && machine["adapter"] == json!(run.r.context().adapter_label())
        && old["method"] == json!(now.method.name())
        && old["bins"] == json!(now.settings.bins)
        && old["samples"] == json!(now.settings.samples)
        && old["width"] == json!(now.width);
    let headline = old["headline"].as_str().unwrap_or("stages_wall_ms");
    if !same || (headline == "stages_wall_ms") != now.wall_is_headline {
        return;
    }
    let md = &mut run.md;
    let _ = writeln!(
        md,
        "Against the results this run replaced (commit {}, {}), the same configuration ({} bins, {} samples), {}, ms:\n",
        machine["commit"].as_str().unwrap_or("?"),
        machine["date"].as_str().unwrap_or("?"),
        now.settings.bins,
        now.settings.samples,
        if now.wall_is_headline { "wall-clock per stage" } else { "GPU timestamps" }
    );
    let _ = writeln!(md, "| stage | before | now | now / before |\n|---|---|---|---|");
    let mut totals = (0.0, 0.0);
    for st in Stage::ALL {
        let before = old[headline][st.name()]["median"].as_f64().unwrap_or(f64::NAN);
        let now_ms = now.headline(st).median;
        totals.0 += before;
        totals.1 += now_ms;
        let ratio = if before > 0.0 { format!("{:.2}", now_ms / before) } else { "–".into() };
        let _ = writeln!(md, "| {st} | {before:.1} | {now_ms:.1} | {ratio} |");
    }
    let _ = writeln!(md, "| **total** | **{:.1}** | **{:.1}** | **{:.2}** |", totals.0, totals.1, totals.1 / totals.0);
    let frame_before = old["wall_ms"].as_f64().unwrap_or(f64::NAN);
    let _ = writeln!(md, "| frame, end to end | {frame_before:.1} | {:.1} | {:.2} |\n", now.wall.median, now.wall.median / frame_before);
}

pub fn table(run: &mut Run, main: &Staged, size: u32, tables: &[(Method, Vec<(BenchRun, f64)>)], rt: &ReferenceTiming) {
    let s0 = &tables[0].1[0].0.settings;
    let md = &mut run.md;
    let _ = writeln!(md, "## The paper's table (§8): stages against bin count\n");
    let _ = writeln!(
        md,
        "{}, {size}×{size}, {} samples, {}, {} denoise passes, {}, radius {:.4} (8% of the model's \
         diagonal), {:?} voxelizer, {:?} estimator. Median [min–max] over the timed frames; the headline table first, \
         then the other. MAE against the reference below, at its own {} spp.\n",
        main.name,
        s0.samples,
        s0.traversal_label(),
        s0.denoise,
        guard_band_label(s0.guard_band),
        s0.radius,
        s0.voxelizer,
        s0.estimator,
        run.plan.table_reference_spp
    );
    let mut data = Vec::new();
    for (method, runs) in tables {
        let _ = writeln!(md, "### {}\n", method.name());
        let wall_first = runs[0].0.wall_is_headline;
        stage_table(md, runs, wall_first);
        stage_table(md, runs, !wall_first);
        let first = &runs[0].0;
        let last = &runs[runs.len() - 1].0;
        let vox = first.headline(Stage::Voxelize).median / last.headline(Stage::Voxelize).median;
        let occ = first.headline(Stage::Occlusion).median / last.headline(Stage::Occlusion).median;
        let (hi, lo) = (first.settings.bins, last.settings.bins);
        let vox_grows = vox > 1.2;
        let occ_flat = (0.85..=1.18).contains(&occ);
        let verdict = match (vox_grows, occ_flat) {
            (true, true) => format!(
                "As in the paper, voxelization grows with the bin count (×{vox:.2} from {lo} to {hi} bins) while occlusion \
                 stays nearly flat (×{occ:.2})."
            ),
            (true, false) => format!(
                "Voxelization grows with the bin count (×{vox:.2} from {lo} to {hi} bins), as in the paper, but occlusion \
                 does not stay flat here (×{occ:.2}): a voxel lookup reads one word whatever the bin count, so what changes \
                 is where samples land in bins and when a direction stops at its first occupied voxel."
            ),
            (false, _) => format!(
                "Unlike the paper, voxelization does not grow clearly with the bin count here (×{vox:.2} from {lo} to {hi} \
                 bins; occlusion ×{occ:.2}). {}",
                match first.settings.voxelizer {
                    vsao::settings::Voxelizer::Mask =>
                        "The mask voxelizer writes one atomic per 32 bins from a fragment's bin \
                        to the far end, so its cost follows the fragments more than the bins when few bins lie behind each surface.",
                    vsao::settings::Voxelizer::Parity =>
                        "The parity voxelizer issues two atomics per fragment (the flip and its word's bit in the \
                        flip mask) whatever the bin count, and its resolve reads only the words that hold flips and writes \
                        the solid spans between them: neither grows with the bins where a solid is a word or two deep.",
                }
            ),
        };
        let _ = writeln!(md, "{verdict}\n");
        data.push(json!({"method": method.name(), "runs": runs.iter().map(|(r, mae)| json!({"run": run_json(r), "mae_vs_reference": mae})).collect::<Vec<_>>(),
                         "voxelize_ratio": vox, "occlusion_ratio": occ}));
    }
    against_previous(run, main, &tables[0].1[0].0);
    let md = &mut run.md;
    let best = tables.iter().flat_map(|(_, runs)| runs.iter()).map(|(r, _)| r.headline_total()).fold(f64::INFINITY, f64::min);
    let full_512 = tables.iter().find(|(m, _)| *m == Method::VsaoFull).map(|(_, runs)| runs[0].0.headline_total()).unwrap_or(f64::NAN);
    let _ = writeln!(
        md,
        "Reference (CPU ray tracer, {} spp, {} threads): BVH {:.1} ms + trace {:.1} ms = **{:.1} ms**, {:.2} Mrays/s. \
         It takes {:.1}× the time of vsao's fastest frame above and {:.1}× that of vsao-full at {} bins.\n",
        run.plan.table_reference_spp,
        rayon::current_num_threads(),
        rt.build_ms,
        rt.trace_ms,
        rt.total_ms(),
        rt.mrays_per_s(),
        rt.total_ms() / best,
        rt.total_ms() / full_512,
        run.plan.table_bins[0]
    );
    run.data.insert(
        "table".into(),
        json!({"scene": main.name, "size": size, "methods": data,
               "reference": {"spp": run.plan.table_reference_spp, "build_ms": rt.build_ms, "trace_ms": rt.trace_ms, "total_ms": rt.total_ms(), "mrays_per_s": rt.mrays_per_s()}}),
    );
}

pub fn scaling(
    run: &mut Run,
    main: &Staged,
    by_size: &[(f64, BenchRun)],
    by_triangles: &[(String, f64, BenchRun)],
    by_bins: &[(f64, BenchRun)],
    by_samples: &[(f64, BenchRun)],
) {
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

pub fn quality(run: &mut Run, bins: &[Series], samples: &[Series], floors: &[(String, f64)]) {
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

pub fn figure5(run: &mut Run, metrics: &[(String, usize, usize, Metrics)]) {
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
    let _ = writeln!(md, "| model | triangles | boundary edges | MAE | RMSE | SSIM | bias | {ARTEFACT_HEADER} | halo MAE |\n|---|---|---|---|---|---|---|---|---|---|---|");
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

/// One scene's baselines: its name and, per method, its timing and its metrics.
/// A scene's name, and each method's row: its name, method, timing and metrics.
pub type BaselineScene = (String, Vec<(Row, BenchRun, Metrics)>);

pub fn baselines(run: &mut Run, size: u32, spp: u32, results: &[BaselineScene]) {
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
        let _ = writeln!(md, "### {scene}\n");
        let _ = writeln!(
            md,
            "| method | MAE | RMSE | SSIM | bias | {ARTEFACT_HEADER} | halo MAE | halo bias | occlusion ms | total ms |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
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
        data.push(json!({"scene": scene, "methods": per_method.iter().map(|(n, r, x)| json!({"method": n.label(), "run": run_json(r), "metrics": metrics_json(x)})).collect::<Vec<_>>()}));
    }
    run.data.insert("baselines".into(), json!({"size": size, "reference_spp": spp, "scenes": data}));
}

/// One scene at one radius: each variant's name and metrics.
pub type RadiusRow = (String, f32, Vec<(Row, Metrics)>);

/// A frame's cost: its name, its run, and (beside GTAO's) the median and range of the ratios of
/// interleaved frame pairs.
pub type CostRow = (String, BenchRun, Option<vsao::bench::Spread>);

pub fn two_radii(run: &mut Run, size: u32, spp: u32, rows: &[RadiusRow], main: &Staged, table_size: u32, cost: &[CostRow]) {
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
    let _ = writeln!(md, "| scene | radius | method | MAE | bias | SSIM | {ARTEFACT_HEADER} |\n|---|---|---|---|---|---|---|---|---|");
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
    let _ = writeln!(
        md,
        "\nThe default scene at 25%: reference, the paper's point stepping, the exact traversal without and with the \
         denoiser; below each, |method − reference| (0 to 0.25).\n\n![two radii]({image})\n"
    );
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
    run.data.insert("two_radii".into(), json!({"size": size, "reference_spp": spp, "rows": data, "cost": cost_json}));
}

/// The world grids of the two-radii section's scenes: size, memory and build time.
pub fn world_grids(run: &mut Run, grids: &[(String, f32, vsao::world_grid::WorldGridStats)]) {
    let md = &mut run.md;
    let _ = writeln!(
        md,
        "### The world grid
"
    );
    let _ = writeln!(
        md,
        "The grid the defaults build for each scene and radius (docs/world-grid.md): one bit a voxel, the voxel the \
         power of two at most R/64 within 32 MiB; built once per geometry and voxel size, not per frame. Build time \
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

/// One scene at one radius of the open-geometry section: per method, its metrics and frame ms.
pub type OpenRow = (String, f32, Vec<(Row, Metrics, f64)>);

pub fn open_geometry(
    run: &mut Run,
    size: u32,
    spp: u32,
    rows: &[OpenRow],
    table_size: u32,
    cost: &[(String, BenchRun)],
    bins_rows: &[(u32, vsao::settings::DepthRange, vsao::frame::BinRange, Metrics)],
) {
    let image = rel(&run.images.join("open_geometry.png"), &run.out);
    let md = &mut run.md;
    let _ = writeln!(
        md,
        "## Real and open geometry
"
    );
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
    let _ =
        writeln!(md, "| scene | radius | method | MAE | bias | SSIM | {ARTEFACT_HEADER} | ms |\n|---|---|---|---|---|---|---|---|---|---|");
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
    let _ = writeln!(
        md,
        "\nAt 25%, one row a scene: reference, vsao, gtao, and |vsao − reference| (0 to 0.25).\n\n![open geometry]({image})\n"
    );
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
    if !bins_rows.is_empty() {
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
    let _ = writeln!(md);
    let bins_json: Vec<_> = bins_rows
        .iter()
        .map(|(b, mode, r, m)| json!({"bins": b, "depth_range": mode.name(), "near": r.near, "far": r.far, "metrics": metrics_json(m)}))
        .collect();
    run.data
        .insert("open_geometry".into(), json!({"size": size, "reference_spp": spp, "rows": data, "cost": cost_json, "bins": bins_json}));
}

/// The reference against Cycles: one row per scene and radius, `vsao compare`'s metrics of vsao's
/// reference against Cycles' AO pass of the same view.
pub fn cycles(run: &mut Run, size: u32, spp: u32, rows: &[(String, f32, serde_json::Value)]) {
    let md = &mut run.md;
    let _ = writeln!(md, "## The reference against Blender Cycles\n");
    let _ = writeln!(
        md,
        "Every figure above is judged against vsao's own reference. Here that reference is checked against an \
         independent renderer: Blender Cycles' ambient-occlusion pass of the same scene (exported by `vsao export` as \
         `vsao render` sees it), camera and radius, {size}×{size}, {spp} samples a pixel in both, Cycles' \
         shadow-terminator offset off (`sh scripts/cycles-reference.sh SCENE {size}x{size} {spp} FRACTION`; \
         docs/reference.md). Bias: vsao's reference − Cycles.\n"
    );
    let _ = writeln!(md, "| scene | radius | MAE | bias | {ARTEFACT_HEADER} |\n|---|---|---|---|---|---|---|");
    let number = |m: &serde_json::Value, k: &str| m.get(k).and_then(|v| v.as_f64());
    let mut data = Vec::new();
    for (scene, fraction, m) in rows {
        let (mae, bias, outliers, p99) = (
            number(m, "mae").unwrap_or(f64::NAN),
            number(m, "bias").unwrap_or(f64::NAN),
            number(m, "outliers").unwrap_or(f64::NAN),
            number(m, "p99").unwrap_or(f64::NAN),
        );
        let flip = number(m, "flip").map_or("–".into(), |f| format!("{f:.4}"));
        let _ =
            writeln!(md, "| {scene} | {:.0}% | {mae:.4} | {bias:+.4} | {:.2}% | {p99:.3} | {flip} |", fraction * 100.0, 100.0 * outliers);
        data.push(json!({"scene": scene, "radius_fraction": fraction, "metrics": m}));
    }
    let _ = writeln!(md);
    run.data.insert("cycles".into(), json!({"size": size, "spp": spp, "rows": data}));
}

pub fn footer(run: &mut Run) {
    if run.r.context().adapter_info.device_type != vsao::wgpu::DeviceType::Cpu {
        return;
    }
    let _ = writeln!(
        run.md,
        "## Not measured here\n\nGPU hardware: this run had no GPU, only lavapipe. A run of `cargo run --release -p \
         vsao-results` on a machine with a GPU (Vulkan, Metal or DX12) writes the same file with its numbers.\n"
    );
}

/// How a table's settings widen the frame: a fixed guard band, or the rule's.
fn guard_band_label(band: Option<f32>) -> String {
    match band {
        Some(g) => format!("a {:.0}% guard band", g * 100.0),
        None => format!(
            "the guard band of the radius's rule ({:.0}–{:.0}%, `vsao::settings::auto_guard_band`)",
            vsao::settings::AUTO_GUARD_BAND_MIN * 100.0,
            vsao::settings::AUTO_GUARD_BAND_MAX * 100.0
        ),
    }
}

//! The paper's §8 table: each stage's cost against the bin count, for vsao and vsao-full, with
//! their MAE against the reference and the reference's own cost; and the first run beside the
//! same run of the results.json this run replaces.

use std::fmt::Write;

use serde_json::json;
use vsao::bench::{time_reference, BenchRun, ReferenceTiming};
use vsao::compare::compare;
use vsao::timing::Stage;
use vsao::{Method, Result, Settings};

use crate::report::run_json;
use crate::run::{Run, Staged};

/// One method's runs at the plan's bin counts, each with its MAE against the reference.
type MethodRuns = (Method, Vec<(BenchRun, f64)>);

/// Times both methods at each bin count and the reference, and writes the section.
pub fn measure(run: &mut Run, main: &Staged) -> Result<()> {
    let size = run.plan.table_size;
    let base = run.settings(main);
    let spp = run.plan.table_reference_spp;
    let rt = time_reference(&main.scene.mesh, &main.view(size), spp, main.radius, base.seed)?;
    let mut tables = Vec::new();
    for method in [Method::Vsao, Method::VsaoFull] {
        let mut runs = Vec::new();
        for &bins in &run.plan.table_bins.clone() {
            let s = Settings { bins, ..base };
            let bench = run.time(main, size, &s, method)?;
            let mae = compare(&run.r.last_frame().read_ao()?, &rt.image, None)?.mae;
            runs.push((bench, mae));
        }
        tables.push((method, runs));
    }
    report(run, main, size, &tables, &rt);
    Ok(())
}

/// The section: the settings, each method's tables, the first run against the previous results,
/// and the reference's cost.
fn report(run: &mut Run, main: &Staged, size: u32, tables: &[MethodRuns], rt: &ReferenceTiming) {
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
        data.push(method_section(md, *method, runs));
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

/// One method's stage tables, headline first, and what they show of the bin count's effect; its
/// results.json entry.
fn method_section(md: &mut String, method: Method, runs: &[(BenchRun, f64)]) -> serde_json::Value {
    let _ = writeln!(md, "### {}\n", method.name());
    let wall_first = runs[0].0.wall_is_headline;
    stage_table(md, runs, wall_first);
    stage_table(md, runs, !wall_first);
    let first = &runs[0].0;
    let last = &runs[runs.len() - 1].0;
    let vox = first.headline(Stage::Voxelize).median / last.headline(Stage::Voxelize).median;
    let occ = first.headline(Stage::Occlusion).median / last.headline(Stage::Occlusion).median;
    let _ = writeln!(md, "{}\n", verdict(first, last, vox, occ));
    json!({"method": method.name(), "runs": runs.iter().map(|(r, mae)| json!({"run": run_json(r), "mae_vs_reference": mae})).collect::<Vec<_>>(),
           "voxelize_ratio": vox, "occlusion_ratio": occ})
}

/// Whether voxelization grows with the bin count (the cost ratio `vox` from the fewest bins, in
/// `last`, to the most, in `first`) while occlusion (`occ`) stays flat, as in the paper.
fn verdict(first: &BenchRun, last: &BenchRun, vox: f64, occ: f64) -> String {
    let (hi, lo) = (first.settings.bins, last.settings.bins);
    let vox_grows = vox > 1.2;
    let occ_flat = (0.85..=1.18).contains(&occ);
    match (vox_grows, occ_flat) {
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

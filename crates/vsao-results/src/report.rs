//! What the sections share in writing results.md and results.json: a run's and a comparison's
//! numbers as JSON, the artefact columns, and links to the images.

use std::path::Path;

use serde_json::json;
use vsao::bench::BenchRun;
use vsao::compare::Metrics;
use vsao::timing::Stage;

/// A benchmark run's settings and per-stage spreads, as results.json holds them.
pub fn run_json(r: &BenchRun) -> serde_json::Value {
    let spread = |v: &[(Stage, vsao::bench::Spread)]| -> serde_json::Map<String, serde_json::Value> {
        v.iter().map(|(n, s)| (n.to_string(), json!({"median": s.median, "min": s.min, "max": s.max}))).collect()
    };
    json!({"method": r.method.name(), "width": r.width, "height": r.height, "bins": r.settings.bins, "samples": r.settings.samples,
           "steps": r.settings.steps, "radius": r.settings.radius, "stages_ms": spread(&r.stages), "total_ms": r.total.median,
           "stages_wall_ms": spread(&r.stages_wall), "wall_ms": r.wall.median,
           "headline": if r.wall_is_headline { "stages_wall_ms" } else { "stages_ms" }, "headline_total_ms": r.headline_total()})
}

/// The columns that see what a mean hides: the share of pixels off by more than
/// [`vsao::compare::OUTLIER_ERROR`], the 99th percentile of |error|, FLIP's mean, and the
/// low-frequency error (`lowfreq`: the blotches and the darkening, the grain blurred away).
pub const ARTEFACT_HEADER: &str = "outliers | p99 | FLIP | lowfreq";

/// A Markdown table's header row for `columns` ("a | b | c") and the rule under it, one `---` a
/// column, so that a table whose columns include [`ARTEFACT_HEADER`] follows it.
pub fn table_head(columns: &str) -> String {
    format!("| {columns} |\n|{}", "---|".repeat(columns.split('|').count()))
}

/// One comparison's cells under [`ARTEFACT_HEADER`].
pub fn artefact_cells(m: &Metrics) -> String {
    format!("{:.2}% | {:.3} | {} | {:.4}", 100.0 * m.outliers, m.p99, m.flip.map_or("–".into(), |f| format!("{f:.4}")), m.lowfreq)
}

/// `path` relative to `base`: an image's link from results.md.
pub fn rel(path: &Path, base: &Path) -> String {
    path.strip_prefix(base).unwrap_or(path).display().to_string()
}

/// A comparison's metrics, as results.json holds them.
pub fn metrics_json(m: &Metrics) -> serde_json::Value {
    serde_json::json!({"mae": m.mae, "rmse": m.rmse, "ssim": m.ssim, "bias": m.bias, "outliers": m.outliers, "p99": m.p99, "flip": m.flip,
                       "lowfreq": m.lowfreq, "halo_mae": m.halo_mae, "halo_bias": m.halo_bias, "halo_pixels": m.halo_pixels})
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_head_has_a_rule_cell_a_column() {
        assert_eq!(table_head("a | b"), "| a | b |\n|---|---|");
        let head = table_head(&format!("scene | {ARTEFACT_HEADER}"));
        assert!(head.ends_with(&"---|".repeat(5)) && !head.ends_with(&"---|".repeat(6)), "{head}");
    }
}

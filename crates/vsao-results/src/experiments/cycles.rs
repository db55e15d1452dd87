//! The reference against Blender Cycles (`--cycles`): vsao's reference against Cycles' AO pass
//! of the same view (scripts/cycles-reference.sh, which exports the scene as `vsao render` sees
//! it), on the scenes of the quality sections at both radii.

use std::fmt::Write;
use std::path::Path;

use serde_json::json;
use vsao::{Error, Result};

use super::{HELMET, RADII};
use crate::report::{table_head, ARTEFACT_HEADER};
use crate::run::Run;

/// Image size of the Cycles check (Cycles renders on the CPU; 256² keeps the whole table in minutes).
const CYCLES_SIZE: u32 = 256;
/// Samples a pixel of both renderers in the check against Cycles: at 256 their noise alone makes
/// an MAE of about 0.006 between them on the room at 25% of the diagonal, the table's target, so it
/// would hide what it is there to find.
const CYCLES_SPP: u32 = 1024;

/// A scene as the script takes it: its label in the table, a built-in name or a model's path, and
/// the script's flags for it.
struct CyclesScene {
    label: String,
    scene: String,
    flags: Vec<&'static str>,
}

impl CyclesScene {
    fn new(label: String, scene: String, flags: Vec<&'static str>) -> CyclesScene {
        CyclesScene { label, scene, flags }
    }
}

/// Runs the script on each scene at both radii, [`CYCLES_SIZE`]², [`CYCLES_SPP`] samples a pixel
/// in both, and writes the section. `helmet`: the flight helmet is in the models folder.
pub fn measure(run: &mut Run, helmet: bool) -> Result<()> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/cycles-reference.sh");
    let mut rows = Vec::new();
    for scene in &scenes(run, helmet)? {
        for fraction in RADII {
            rows.push((scene.label.clone(), fraction, compare_with_cycles(&script, scene, fraction)?));
        }
    }
    report(run, CYCLES_SIZE, CYCLES_SPP, &rows);
    Ok(())
}

/// The default scene, the main model on its floor, the helmet if present, and the open scenes.
fn scenes(run: &Run, helmet: bool) -> Result<Vec<CyclesScene>> {
    let models = run.plan.models.canonicalize().map_err(|e| Error::Io { path: run.plan.models.clone(), reason: e.to_string() })?;
    let bunny = models.join(&run.plan.main_model).display().to_string();
    let main_stem = run.plan.main_model.rsplit_once('.').map_or(run.plan.main_model.as_str(), |(s, _)| s);
    let mut scenes = vec![
        CyclesScene::new("default (built-in)".into(), "default".into(), vec![]),
        CyclesScene::new(format!("{main_stem} + floor"), bunny, vec!["--floor"]),
    ];
    if helmet {
        scenes.push(CyclesScene::new("FlightHelmet".into(), models.join(HELMET).display().to_string(), vec![]));
    }
    for name in ["fins", "room", "open-box", "overlap", "flipped-floor"] {
        scenes.push(CyclesScene::new(format!("{name} (built-in)"), name.into(), vec![]));
    }
    Ok(scenes)
}

/// The script's metrics (`vsao compare`'s) of vsao's reference against Cycles' for one scene at
/// one radius.
fn compare_with_cycles(script: &Path, scene: &CyclesScene, fraction: f32) -> Result<serde_json::Value> {
    let (size, spp) = (CYCLES_SIZE, CYCLES_SPP);
    let dir = std::env::temp_dir().join(format!("vsao-results-cycles-{}", std::process::id()));
    let out = std::process::Command::new("sh")
        .arg(script)
        .args([scene.scene.as_str(), &format!("{size}x{size}"), &spp.to_string(), &fraction.to_string()])
        .arg(&dir)
        .arg("--")
        .args(&scene.flags)
        .output()
        .map_err(|e| Error::Io { path: script.to_path_buf(), reason: e.to_string() })?;
    let metrics = std::fs::read_to_string(dir.join("metrics.json")).ok().and_then(|t| serde_json::from_str(&t).ok());
    let _ = std::fs::remove_dir_all(&dir);
    metrics.filter(|_| out.status.success()).ok_or_else(|| {
        let why = String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or("no metrics").to_string();
        Error::Io { path: script.to_path_buf(), reason: format!("{} at {fraction}: {why}", scene.label) }
    })
}

/// The reference against Cycles: one row per scene and radius, `vsao compare`'s metrics of vsao's
/// reference against Cycles' AO pass of the same view.
fn report(run: &mut Run, size: u32, spp: u32, rows: &[(String, f32, serde_json::Value)]) {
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
    let _ = writeln!(md, "{}", table_head(&format!("scene | radius | MAE | bias | {ARTEFACT_HEADER}")));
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
        let lowfreq = number(m, "lowfreq").map_or("–".into(), |f| format!("{f:.4}"));
        let _ = writeln!(
            md,
            "| {scene} | {:.0}% | {mae:.4} | {bias:+.4} | {:.2}% | {p99:.3} | {flip} | {lowfreq} |",
            fraction * 100.0,
            100.0 * outliers
        );
        data.push(json!({"scene": scene, "radius_fraction": fraction, "metrics": m}));
    }
    let _ = writeln!(md);
    run.data.insert("cycles".into(), json!({"size": size, "spp": spp, "rows": data}));
}

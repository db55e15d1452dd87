//! The results generator end to end at toy sizes (`--quick`): every section, plot and grid is
//! written, and the JSON holds the numbers the markdown states.

use std::path::Path;
use std::process::Command;

/// A closed box, as OBJ text.
fn box_obj(min: [f32; 3], max: [f32; 3]) -> String {
    let mut s = String::new();
    for i in 0..8 {
        let c = |axis: usize| if i >> axis & 1 == 1 { max[axis] } else { min[axis] };
        s += &format!("v {} {} {}\n", c(0), c(1), c(2));
    }
    // Outward-wound quads over the corner numbering above (bit 0 = x, 1 = y, 2 = z).
    for f in ["1 3 4 2", "5 6 8 7", "1 2 6 5", "3 7 8 4", "1 5 7 3", "2 4 8 6"] {
        s += &format!("f {f}\n");
    }
    s
}

fn is_png(path: &Path) -> bool {
    std::fs::read(path).map(|b| b.starts_with(b"\x89PNG\r\n\x1a\n") && b.len() > 100).unwrap_or(false)
}

#[test]
fn quick_run_writes_every_section() {
    let models = tempfile::tempdir().unwrap();
    std::fs::write(models.path().join("cube.obj"), box_obj([-1.0; 3], [1.0; 3])).unwrap();
    std::fs::write(models.path().join("slab.obj"), box_obj([-2.0, -0.2, -1.0], [2.0, 0.2, 1.0])).unwrap();
    let out = tempfile::tempdir().unwrap();
    let status = Command::new(env!("CARGO_BIN_EXE_vsao-results"))
        .args(["--quick", "--main-model", "cube.obj", "--models"])
        .arg(models.path())
        .arg("--out")
        .arg(out.path())
        .status()
        .unwrap();
    assert!(status.success(), "vsao-results --quick failed: {status}");
    let md = std::fs::read_to_string(out.path().join("results.md")).unwrap();
    for heading in [
        "## The paper's table",
        "## Scaling",
        "## Quality against bins",
        "## Reference against VSAO",
        "## Screen-space baselines",
        "## AO at two radii",
        "### The world grid",
        "## Real and open geometry",
        "### What the guard band and the robust voxelization cost",
        "### Depth bins on the interior",
    ] {
        assert!(md.contains(heading), "results.md lacks {heading}");
    }
    assert!(md.contains("`--quick` run"), "a quick run must say so");
    for img in [
        "scaling_resolution.png",
        "scaling_triangles.png",
        "scaling_bins.png",
        "scaling_samples.png",
        "error_bins.png",
        "error_samples.png",
        "figure1_bins.png",
        "figure5_models.png",
        "baselines_0.png",
        "baselines_1.png",
        "two_radii.png",
        "open_geometry.png",
    ] {
        let p = out.path().join("results").join(img);
        assert!(is_png(&p), "{} is missing or not a PNG", p.display());
        assert!(md.contains(&format!("results/{img}")), "results.md does not show {img}");
    }
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.path().join("results.json")).unwrap()).unwrap();
    // The table's figures in the JSON are the ones the markdown prints.
    let vsao = &json["table"]["methods"][0];
    assert_eq!(vsao["method"], "vsao");
    for key in ["total_ms", "headline_total_ms"] {
        let total = vsao["runs"][0]["run"][key].as_f64().unwrap();
        assert!(total > 0.0);
        assert!(md.contains(&format!("**{total:.1}**")), "the table's {key} {total:.1} is not in results.md");
    }
    assert_eq!(json["scaling"]["triangles"].as_array().unwrap().len(), 2, "both models are in the triangle sweep");
    assert_eq!(json["baselines"]["scenes"][0]["methods"].as_array().unwrap().len(), 7);
    // The open scenes (five built-in, the main model) at two radii, seven methods each; the
    // interior's bins at three counts and two fits.
    let open = &json["open_geometry"];
    assert_eq!(open["rows"].as_array().unwrap().len(), 12);
    assert!(open["rows"].as_array().unwrap().iter().all(|r| r["methods"].as_array().unwrap().len() == 7));
    assert_eq!(open["bins"].as_array().unwrap().len(), 6);
    // A world grid for each scene of the two radii at each radius, with its memory and build.
    let grids = json["world_grids"].as_array().unwrap();
    assert_eq!(grids.len(), json["two_radii"]["rows"].as_array().unwrap().len());
    assert!(grids.iter().all(|g| g["bytes"].as_u64().unwrap() > 0 && g["build_ms"].as_f64().unwrap() > 0.0));
}

#[test]
fn bad_arguments_fail_without_output() {
    let out = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_vsao-results");
    let o = Command::new(bin).arg("--frobnicate").output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown argument --frobnicate"));
    let o = Command::new(bin).args(["--frames", "0"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let o = Command::new(bin).arg("--out").arg(out.path().join("missing")).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("does not exist"));
    let o = Command::new(bin).arg("--out").arg(out.path()).args(["--models", "/nonexistent-models"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("model is missing"));
    assert_eq!(std::fs::read_dir(out.path()).unwrap().count(), 0, "nothing may be written after an error");
}

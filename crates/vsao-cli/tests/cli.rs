//! The commands end to end on small images: the files they promise, in the formats they promise.

use std::process::Command;

fn vsao(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_vsao")).args(args).output().unwrap();
    assert!(out.status.success(), "vsao {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    out
}

#[test]
fn render_voxelize_reference_compare() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    vsao(&[
        "render",
        "default",
        "--size",
        "48x32",
        "--samples",
        "4",
        "-o",
        &p("ao.png"),
        "--exr",
        &p("ao.exr"),
        "--stats",
        &p("s.json"),
        "--depth-out",
        &p("d.exr"),
        "--shaded",
        &p("shaded.png"),
        "--debug",
        dir.path().to_str().unwrap(),
    ]);
    let ao = vsao::image_io::read_png(std::path::Path::new(&p("ao.png"))).unwrap();
    assert_eq!((ao.width, ao.height), (48, 32));
    let exr = vsao::image_io::read_exr(std::path::Path::new(&p("ao.exr"))).unwrap();
    for i in 0..ao.value.len() {
        assert_eq!(ao.covered[i], exr.covered[i]);
        if ao.covered[i] {
            assert!((ao.value[i] - exr.value[i]).abs() <= 0.5 / 65535.0 + 1e-6, "PNG and EXR hold the same values");
        }
    }
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p("s.json")).unwrap()).unwrap();
    for key in ["method", "bins", "samples", "steps", "radius", "width", "height", "adapter", "timings_ms"] {
        assert!(stats.get(key).is_some(), "stats lack {key}");
    }
    assert_eq!(stats["method"], "vsao", "the best method is the default");
    for stage in ["gbuffer", "voxelize", "curvature", "refine", "occlusion", "upsample", "gather", "total"] {
        assert!(stats["timings_ms"].get(stage).is_some(), "timings lack {stage}");
    }
    for f in [
        "normals.png",
        "depth.png",
        "voxel_count.png",
        "voxel_slice_256.png",
        "curvature.png",
        "discontinuity.png",
        "refinement.png",
        "shaded.png",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
    vsao(&["voxelize", "sphere", "--size", "40x24", "--bins", "128", "-o", &p("v.bin"), "--meta", &p("v.json")]);
    assert_eq!(std::fs::metadata(p("v.bin")).unwrap().len(), 40 * 24 * 128 / 8);
    let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p("v.json")).unwrap()).unwrap();
    assert_eq!((meta["width"].as_u64(), meta["height"].as_u64(), meta["bins"].as_u64()), (Some(40), Some(24), Some(128)));
    let (near, far) = (meta["near"].as_f64().expect("meta has near"), meta["far"].as_f64().expect("meta has far"));
    assert!(near > 0.0 && far > near, "depth range {near} to {far}");
    vsao(&["reference", "default", "--size", "48x32", "--spp", "4", "-o", &p("gt.png")]);
    // The default scene's camera (fov 50°) and radius (8% of its diagonal).
    let radius = format!("{}", vsao::scene::builtin("default").unwrap().default_radius());
    let out = vsao(&[
        "compare",
        &p("ao.png"),
        &p("gt.png"),
        "--depth",
        &p("d.exr"),
        "--radius",
        &radius,
        "--fov",
        "50",
        "--json",
        &p("m.json"),
        "--heatmap",
        &p("h.png"),
        "--signed-map",
        &p("s.png"),
        "--breakdown",
        &p("b.md"),
    ]);
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(m["halo_pixels"].as_u64().unwrap() > 0, "the default scene has far sides of depth edges");
    // The breakdown's classes share out the image's pixels, error and bias on every axis, and
    // its table has a row a class.
    let axes = m["breakdown"].as_array().expect("compare --breakdown puts it in the JSON");
    let mut rows = 0;
    for axis in axes {
        let classes = axis["classes"].as_array().unwrap();
        rows += classes.len();
        let sum = |key: &str| classes.iter().map(|c| c[key].as_f64().unwrap()).sum::<f64>();
        assert_eq!(sum("pixels") as u64, m["pixels"].as_u64().unwrap(), "{}", axis["name"]);
        assert!((sum("error_share") - 1.0).abs() < 1e-9 && (sum("bias_share") - m["bias"].as_f64().unwrap()).abs() < 1e-9, "{axis}");
    }
    let table = std::fs::read_to_string(p("b.md")).unwrap();
    assert_eq!((axes.len(), table.lines().count()), (4, rows + 2), "{table}");
    for key in ["pixels", "mae", "rmse", "psnr", "ssim", "bias", "outliers", "p99", "flip", "lowfreq", "halo_mae", "halo_bias"] {
        assert!(m.get(key).is_some(), "compare lacks {key}");
    }
    // Both images are estimates from 4 directions a pixel. Where the reference reads v, each has
    // a standard deviation of at most sqrt(v(1 − v)/4) (binary directions; vsao's denoiser only
    // lowers its own), so their difference has E|d| ≤ sqrt(2/π)·sqrt(2·v(1 − v)/4). The bound adds
    // 0.03 for vsao's own error, three times its MAE against a converged reference at this radius
    // (docs/results.md).
    let gt = vsao::image_io::read_png(std::path::Path::new(&p("gt.png"))).unwrap();
    let (sum, n) = gt.value.iter().zip(&gt.covered).filter(|(_, &c)| c).fold((0.0, 0usize), |(s, n), (&v, _)| {
        let v = v as f64;
        (s + (2.0 / std::f64::consts::PI).sqrt() * (2.0 * v * (1.0 - v) / 4.0).sqrt(), n + 1)
    });
    let bound = sum / n as f64 + 0.03;
    let mae = m["mae"].as_f64().unwrap();
    assert!(m["pixels"].as_u64().unwrap() > 500, "{m}");
    assert!(mae < bound, "MAE {mae:.4} against the 4-spp reference, over the noise bound {bound:.4}");
    eprintln!("MAE {mae:.4}, noise bound {bound:.4}");
    assert!(dir.path().join("h.png").is_file() && dir.path().join("s.png").is_file());
}

/// `vsao export` writes the scene as render sees it: the OBJ loads back with the same triangles
/// and bounds, floor included, and the camera JSON is the camera render frames it with.
#[test]
fn export_writes_the_scene_and_its_camera() {
    let dir = tempfile::tempdir().unwrap();
    let p = |f: &str| dir.path().join(f).to_str().unwrap().to_string();
    vsao(&["export", "torus", "--floor", "--size", "64x48", "-o", &p("s.obj"), "--camera", &p("c.json")]);
    let framed = vsao::Scene::load("torus").unwrap().framed(true, 64.0 / 48.0);
    let back = vsao::Scene::load(&p("s.obj")).unwrap();
    assert_eq!(back.mesh.triangle_count(), framed.scene.mesh.triangle_count());
    let (a, b) = (back.mesh.bounds(), framed.scene.mesh.bounds());
    assert!((a.min - b.min).abs().max_element() < 1e-5 && (a.max - b.max).abs().max_element() < 1e-5, "{a:?} against {b:?}");
    let c: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p("c.json")).unwrap()).unwrap();
    assert_eq!(c["fov_y_deg"].as_f64().unwrap() as f32, framed.camera.fov_y_deg);
    assert_eq!((c["width"].as_u64(), c["height"].as_u64()), (Some(64), Some(48)));
    assert!((c["default_radius"].as_f64().unwrap() as f32 - framed.default_radius).abs() < 1e-6);
}

/// Without a desktop session (no XDG_RUNTIME_DIR, as in CI), stderr carries only vsao's own
/// lines: the Vulkan loader's Wayland probe stays quiet.
#[test]
fn stderr_carries_only_vsaos_lines() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_vsao"))
        .env_remove("XDG_RUNTIME_DIR")
        .args(["render", "default", "--size", "32x24", "-o"])
        .arg(dir.path().join("ao.png"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Not vacuous: render's own summary line is there.
    assert!(stderr.contains("vsao: vsao 32x24"), "render's summary line is missing: {stderr}");
    assert!(stderr.lines().all(|l| l.starts_with("vsao:")), "{stderr}");
}

/// `vsao bench --counters` puts the occlusion's and the pyramid's work in its JSON. The pyramid's
/// words, by hand: a 64² frame (no guard band with the world grid) at 128 bins has 4 words a
/// column and levels 1–5 of 32², 16², 8², 4² and 2² columns (1364), laid out in 4 × 4 tiles of 16
/// columns: 64 + 16 + 4 + 1 + 1 = 86 tiles, 1376 columns, 5504 words, all cleared. Each column
/// writes its occupied-word mask and the words it names, each from four children's.
#[test]
fn bench_counters_are_in_the_json() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("b.json");
    vsao(&["bench", "sphere", "--size", "64x64", "--frames", "1", "--bins", "128", "--counters", "--json", json.to_str().unwrap()]);
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let c = &j["counters"][0];
    assert_eq!(c["bins"], 128);
    assert_eq!(c["pyramid_words_cleared"], 5504);
    let (read, written) = (c["pyramid_words_read"].as_u64().unwrap(), c["pyramid_words_written"].as_u64().unwrap());
    assert_eq!(read, 4 * written);
    assert!(written > 1364 && written <= 5 * 1364, "{written} words written: the 1364 masks and up to 4 words each");
    let (points, directions) = (c["points"].as_u64().unwrap(), c["directions"].as_u64().unwrap());
    assert!(points > 0 && directions >= 12 * points, "{points} points, {directions} directions");
    assert!(c["screen_words"].as_u64().unwrap() > 0);
    assert!(c["voxel_fragments"].as_u64().unwrap() > 0);
    // The sphere is one parity layer, resolved over every pixel: a flip mask read and an
    // occupied-word mask written each, and more where the sphere is.
    assert!(c["resolve_words_read"].as_u64().unwrap() > 64 * 64 && c["resolve_words_written"].as_u64().unwrap() > 64 * 64);
    // 8 × 8 tiles of 8 × 8 pixels; the denoiser filters those near pixels computed at level 0
    // (the sphere's silhouette), not the background's corners.
    let (tiles, filtered) = (c["denoise_tiles"].as_u64().unwrap(), c["denoise_tiles_filtered"].as_u64().unwrap());
    assert_eq!(tiles, 64);
    assert!(filtered > 0 && filtered < tiles, "{filtered} of {tiles} tiles filtered");
}

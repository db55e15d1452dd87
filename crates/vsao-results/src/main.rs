//! `vsao-results`: runs the measurements behind `docs/results.md` on this machine and writes it,
//! with its plots and image grids, from those runs alone.
//!
//! ```text
//! cargo run --release -p vsao-results -- [--out docs] [--models ../shared/models] [--frames 5] [--cycles]
//! ```
//!
//! `--cycles` adds the reference against Blender Cycles (scripts/cycles-reference.sh; needs Blender).
//!
//! Sections: the paper's §8 table (stages × bin counts), scaling with resolution, triangles, bins
//! and samples, error against bins and samples (Fig. 1), reference against VSAO per model
//! (Fig. 5), the screen-space baselines (SSAO, GTAO) on the halo metric, and every method at two
//! radii (8% and 25% of the diagonal) with the paper's point stepping beside the exact traversal
//! and the frame's cost against GTAO's. `--quick` runs the same code at toy sizes, for the test
//! suite.

mod plot;
mod report;

use std::path::{Path, PathBuf};

use vsao::bench::{time_against, time_frames, time_reference, BenchRun, Frames};
use vsao::compare::{compare, heatmap, HaloBand, Metrics};
use vsao::image_io::AoImage;
use vsao::reference::RayScene;
use vsao::timing::Stage;
use vsao::{Error, FrameInput, GpuContext, Method, Renderer, Result, Scene, SceneGeometry, Settings, View};

use plot::{ao_rgb, grid, line_plot, Rgb, Series};

/// What to measure, at which sizes.
pub struct Plan {
    pub quick: bool,
    pub models: PathBuf,
    /// The model of the paper's table, in `models` (the paper used the Stanford bunny).
    pub main_model: String,
    pub frames: u32,
    pub warmup: u32,
    pub table_size: u32,
    pub table_bins: Vec<u32>,
    /// Samples per pixel of the reference the table times (the paper's 36).
    pub table_reference_spp: u32,
    pub scale_sizes: Vec<u32>,
    pub scale_size: u32,
    pub scale_bins: Vec<u32>,
    pub scale_samples: Vec<u32>,
    pub quality_size: u32,
    pub quality_bins: Vec<u32>,
    pub quality_samples: Vec<u32>,
    /// Samples per pixel of the references that errors are measured against.
    pub reference_spp: u32,
    /// Models of the Fig. 5 grid, those of them found in `models`.
    pub figure5_models: Vec<String>,
    /// Also check the reference against Blender Cycles (`--cycles`; needs Blender).
    pub cycles: bool,
}

impl Plan {
    /// The warm-up and timed frames of each benchmark.
    fn frames(&self) -> Frames {
        Frames { warmup: self.warmup, frames: self.frames }
    }

    fn full(models: PathBuf, frames: u32) -> Plan {
        Plan {
            quick: false,
            models,
            main_model: "stanford-bunny.obj".into(),
            frames,
            warmup: 2,
            table_size: 1024,
            table_bins: vec![512, 384, 256, 128],
            table_reference_spp: 36,
            scale_sizes: vec![256, 512, 1024, 2048],
            scale_size: 1024,
            scale_bins: vec![64, 128, 256, 512, 768, 1024],
            scale_samples: vec![8, 16, 36, 64, 128],
            quality_size: 512,
            quality_bins: vec![32, 64, 128, 256, 512, 1024],
            quality_samples: vec![4, 8, 16, 36, 64, 128, 256],
            reference_spp: 256,
            figure5_models: ["stanford-bunny.obj", "igea.ply", "rocker-arm.obj", "fandisk.obj"].map(String::from).to_vec(),
            cycles: false,
        }
    }

    /// Toy sizes: every code path, in seconds.
    fn quick(models: PathBuf, main_model: String) -> Plan {
        Plan {
            quick: true,
            models,
            figure5_models: vec![main_model.clone()],
            main_model,
            frames: 1,
            warmup: 0,
            table_size: 64,
            table_bins: vec![128, 64],
            table_reference_spp: 8,
            scale_sizes: vec![32, 64],
            scale_size: 48,
            scale_bins: vec![64, 128],
            scale_samples: vec![4, 8],
            quality_size: 48,
            quality_bins: vec![64, 128],
            quality_samples: vec![4, 8],
            reference_spp: 16,
            cycles: false,
        }
    }
}

/// A scene ready to render: geometry on the GPU, the default view and radius.
struct Staged {
    name: String,
    scene: Scene,
    geometry: SceneGeometry,
    camera: vsao::Camera,
    radius: f32,
}

impl Staged {
    fn view(&self, size: u32) -> View {
        View::new(self.camera, size, size)
    }
}

pub struct Run {
    r: Renderer,
    plan: Plan,
    /// Folder of results.md.
    out: PathBuf,
    /// Its images, `out/results/`.
    images: PathBuf,
    /// Everything measured, written beside results.md as results.json.
    data: serde_json::Map<String, serde_json::Value>,
    /// The results.json this run replaces, if any: the stage table shows its costs beside this
    /// run's.
    previous: Option<serde_json::Value>,
    md: String,
}

fn main() {
    // As vsao's CLI: without a session, the Vulkan loader's Wayland probe would print an error
    // line on every run; a runtime directory with no display socket keeps it quiet.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    if let Err(e) = run_cli() {
        eprintln!("vsao-results: error: {e}");
        std::process::exit(if matches!(e, Error::Setting(_)) { 2 } else { 1 });
    }
}

fn run_cli() -> Result<()> {
    let mut out = PathBuf::from("docs");
    let mut models = PathBuf::from("../shared/models");
    let mut frames = 5;
    let mut quick = false;
    let mut main_model = None;
    let mut cycles = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |name: &str| args.next().ok_or_else(|| Error::Setting(format!("{name} needs a value")));
        match a.as_str() {
            "--out" => out = value("--out")?.into(),
            "--models" => models = value("--models")?.into(),
            "--frames" => {
                let v = value("--frames")?;
                frames =
                    v.parse().ok().filter(|&f| f >= 1).ok_or_else(|| Error::Setting(format!("--frames {v}: expected an integer >= 1")))?;
            }
            "--main-model" => main_model = Some(value("--main-model")?),
            "--quick" => quick = true,
            "--cycles" => cycles = true,
            "-h" | "--help" => {
                println!("vsao-results [--out DIR] [--models DIR] [--frames N] [--main-model FILE] [--quick] [--cycles]");
                return Ok(());
            }
            other => return Err(Error::Setting(format!("unknown argument {other}"))),
        }
    }
    if !out.is_dir() {
        return Err(Error::Io { path: out, reason: "the output folder does not exist".into() });
    }
    let mut plan = if quick {
        Plan::quick(models, main_model.unwrap_or_else(|| "stanford-bunny.obj".into()))
    } else {
        let mut p = Plan::full(models, frames);
        if let Some(m) = main_model {
            p.main_model = m;
        }
        p
    };
    plan.cycles = cycles;
    if cycles && !std::process::Command::new("blender").arg("--version").output().is_ok_and(|o| o.status.success()) {
        return Err(Error::Setting("--cycles needs Blender (the Debian package `blender`) on the PATH".into()));
    }
    if !plan.models.join(&plan.main_model).is_file() {
        return Err(Error::Io { path: plan.models.join(&plan.main_model), reason: "the table's model is missing (see --models)".into() });
    }
    plot::register_font()?;
    let images = out.join("results");
    std::fs::create_dir_all(&images).map_err(|e| Error::Io { path: images.clone(), reason: e.to_string() })?;
    let r = Renderer::new(GpuContext::new_headless()?)?;
    if !r.context().has_timestamps() {
        return Err(Error::Unsupported {
            adapter: r.context().adapter_label(),
            missing: "timestamp queries, which the timings need".into(),
        });
    }
    // Read before anything is written: a missing or unreadable file only leaves the comparison out.
    let previous = std::fs::read_to_string(out.join("results.json")).ok().and_then(|t| serde_json::from_str(&t).ok());
    let mut run = Run { r, plan, out, images, data: Default::default(), previous, md: String::new() };
    run.all()
}

impl Run {
    fn all(&mut self) -> Result<()> {
        let main = self.stage_model(&self.plan.main_model.clone(), true)?;
        let default = self.stage_builtin("default")?;
        report::header(self);
        eprintln!("vsao-results: the paper's table");
        self.table(&main)?;
        eprintln!("vsao-results: scaling");
        self.scaling(&main)?;
        eprintln!("vsao-results: quality");
        self.quality(&[&default, &main])?;
        eprintln!("vsao-results: figure 5");
        self.figure5()?;
        eprintln!("vsao-results: baselines");
        self.baselines(&[&default, &main])?;
        eprintln!("vsao-results: two radii");
        let helmet = if self.plan.models.join(HELMET).is_file() { Some(self.stage_model(HELMET, false)?) } else { None };
        let fins = self.stage_builtin("fins")?;
        let mut scenes = vec![&default, &main];
        scenes.extend(helmet.as_ref());
        scenes.push(&fins);
        self.two_radii(&scenes, &main)?;
        eprintln!("vsao-results: real and open geometry");
        let mut open: Vec<Staged> = Vec::new();
        for name in ["room", "cellar", "open-box", "overlap", "flipped-floor"] {
            open.push(self.stage_builtin(name)?);
        }
        let mut open_scenes: Vec<&Staged> = open.iter().collect();
        open_scenes.extend(helmet.as_ref());
        open_scenes.push(&main);
        self.open_geometry(&open_scenes, &main, helmet.as_ref())?;
        if self.plan.cycles {
            eprintln!("vsao-results: the reference against Cycles");
            self.cycles(helmet.is_some())?;
        }
        report::footer(self);
        let md_path = self.out.join("results.md");
        let md = std::mem::take(&mut self.md);
        vsao::image_io::write_atomic(&md_path, |w| w.write_all(md.as_bytes()))?;
        let json = serde_json::to_string_pretty(&serde_json::Value::Object(std::mem::take(&mut self.data))).expect("JSON values serialize");
        vsao::image_io::write_atomic(&self.out.join("results.json"), |w| writeln!(w, "{json}"))?;
        eprintln!("vsao-results: wrote {}", md_path.display());
        Ok(())
    }

    fn stage(&self, name: String, scene: Scene, floor: bool) -> Result<Staged> {
        let framed = scene.framed(floor, 1.0);
        let geometry = SceneGeometry::upload(self.r.context(), &framed.scene.mesh)?;
        Ok(Staged { name, scene: framed.scene, geometry, camera: framed.camera, radius: framed.default_radius })
    }

    fn stage_model(&self, file: &str, floor: bool) -> Result<Staged> {
        let scene = Scene::load_file(&self.plan.models.join(file))?;
        let name = file.rsplit_once('.').map_or(file, |(stem, _)| stem);
        self.stage(if floor { format!("{name} + floor") } else { name.to_string() }, scene, floor)
    }

    fn stage_builtin(&self, name: &str) -> Result<Staged> {
        let scene = Scene::load(name)?;
        self.stage(format!("{name} (built-in)"), scene, false)
    }

    /// The defaults at the scene's default radius (8% of its diagonal).
    fn settings(&self, s: &Staged) -> Settings {
        Settings { radius: s.radius, ..Settings::default() }
    }

    fn time(&mut self, s: &Staged, size: u32, settings: &Settings, method: Method) -> Result<BenchRun> {
        let view = s.view(size);
        time_frames(&mut self.r, &FrameInput::new(&s.geometry, &view, settings, method), self.plan.frames())
    }

    fn render(&mut self, s: &Staged, size: u32, settings: &Settings, method: Method) -> Result<AoImage> {
        self.r.render(&FrameInput::new(&s.geometry, &s.view(size), settings, method))?;
        self.r.last_frame().read_ao()
    }

    /// A reference image and its depth (for the halo band), with the given seed.
    fn reference(&self, s: &Staged, size: u32, spp: u32, seed: u32) -> Result<(AoImage, AoImage)> {
        self.reference_at(s, size, spp, seed, s.radius)
    }

    /// As [`Run::reference`], at another radius.
    fn reference_at(&self, s: &Staged, size: u32, spp: u32, seed: u32, radius: f32) -> Result<(AoImage, AoImage)> {
        let img = RayScene::new(&s.scene.mesh)?.render(&s.view(size), spp, radius, seed, &|_| {})?;
        Ok((img.ao, img.depth))
    }

    fn image_path(&self, name: &str) -> PathBuf {
        self.images.join(name)
    }

    /// vsao's reference against Blender Cycles' AO pass of the same view (scripts/cycles-reference.sh,
    /// which exports the scene as `vsao render` sees it), at both radii: 256², 1024 samples a pixel
    /// in both.
    fn cycles(&mut self, helmet: bool) -> Result<()> {
        let models = self.plan.models.canonicalize().map_err(|e| Error::Io { path: self.plan.models.clone(), reason: e.to_string() })?;
        let bunny = models.join(&self.plan.main_model).display().to_string();
        let mut scenes: Vec<(String, String, Vec<&str>)> = vec![
            ("default (built-in)".into(), "default".into(), vec![]),
            (
                format!("{} + floor", self.plan.main_model.rsplit_once('.').map_or(self.plan.main_model.as_str(), |(s, _)| s)),
                bunny,
                vec!["--floor"],
            ),
        ];
        if helmet {
            scenes.push(("FlightHelmet".into(), models.join(HELMET).display().to_string(), vec![]));
        }
        for name in ["fins", "room", "open-box", "overlap", "flipped-floor"] {
            scenes.push((format!("{name} (built-in)"), name.into(), vec![]));
        }
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/cycles-reference.sh");
        let (size, spp) = (CYCLES_SIZE, CYCLES_SPP);
        let mut rows = Vec::new();
        for (label, scene, flags) in &scenes {
            for fraction in RADII {
                let dir = std::env::temp_dir().join(format!("vsao-results-cycles-{}", std::process::id()));
                let out = std::process::Command::new("sh")
                    .arg(&script)
                    .args([scene.as_str(), &format!("{size}x{size}"), &spp.to_string(), &fraction.to_string()])
                    .arg(&dir)
                    .arg("--")
                    .args(flags)
                    .output()
                    .map_err(|e| Error::Io { path: script.clone(), reason: e.to_string() })?;
                let metrics = std::fs::read_to_string(dir.join("metrics.json")).ok().and_then(|t| serde_json::from_str(&t).ok());
                let _ = std::fs::remove_dir_all(&dir);
                let Some(metrics) = metrics.filter(|_| out.status.success()) else {
                    let why = String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or("no metrics").to_string();
                    return Err(Error::Io { path: script.clone(), reason: format!("{label} at {fraction}: {why}") });
                };
                rows.push((label.clone(), fraction, metrics));
            }
        }
        report::cycles(self, size, spp, &rows);
        Ok(())
    }

    /// The paper's §8 table: stages × bin counts, for vsao and vsao-full, and the reference's cost.
    fn table(&mut self, main: &Staged) -> Result<()> {
        let size = self.plan.table_size;
        let base = self.settings(main);
        let spp = self.plan.table_reference_spp;
        let rt = time_reference(&main.scene.mesh, &main.view(size), spp, main.radius, base.seed)?;
        let mut tables = Vec::new();
        for method in [Method::Vsao, Method::VsaoFull] {
            let mut runs = Vec::new();
            for &bins in &self.plan.table_bins.clone() {
                let s = Settings { bins, ..base };
                let run = self.time(main, size, &s, method)?;
                let mae = compare(&self.r.last_frame().read_ao()?, &rt.image, None)?.mae;
                runs.push((run, mae));
            }
            tables.push((method, runs));
        }
        report::table(self, main, size, &tables, &rt);
        Ok(())
    }

    fn scaling(&mut self, main: &Staged) -> Result<()> {
        let base = self.settings(main);
        let mut by_size = Vec::new();
        for &size in &self.plan.scale_sizes.clone() {
            by_size.push((size as f64 * size as f64, self.time(main, size, &base, Method::Vsao)?));
        }
        let mut by_triangles = Vec::new();
        for file in self.model_files()? {
            let s = self.stage_model(&file, true)?;
            let settings = self.settings(&s);
            let run = self.time(&s, self.plan.scale_size, &settings, Method::Vsao)?;
            by_triangles.push((s.name.clone(), s.scene.mesh.triangle_count() as f64, run));
        }
        by_triangles.sort_by(|a, b| a.1.total_cmp(&b.1));
        let mut by_bins = Vec::new();
        for &bins in &self.plan.scale_bins.clone() {
            by_bins.push((bins as f64, self.time(main, self.plan.scale_size, &Settings { bins, ..base }, Method::Vsao)?));
        }
        let mut by_samples = Vec::new();
        for &samples in &self.plan.scale_samples.clone() {
            by_samples.push((samples as f64, self.time(main, self.plan.scale_size, &Settings { samples, ..base }, Method::Vsao)?));
        }
        let tri: Vec<(f64, BenchRun)> = by_triangles.iter().map(|(_, t, r)| (*t, r.clone())).collect();
        let plots = [
            ("scaling_resolution.png", "Cost against resolution", "pixels", &by_size),
            ("scaling_triangles.png", "Cost against triangle count (every model + floor)", "triangles", &tri),
            ("scaling_bins.png", "Cost against bin count", "bins per pixel", &by_bins),
            ("scaling_samples.png", "Cost against sample count", "directions per pixel (exact traversal)", &by_samples),
        ];
        for (file, title, x, runs) in plots {
            // The triangle sweep runs every model; the others run the main one.
            let title = if file == "scaling_triangles.png" { title.to_string() } else { format!("{title}, {}", main.name) };
            line_plot(&self.image_path(file), &title, x, &format!("{}, ms (median)", headline_name(runs)), &stage_series(runs), true)?;
        }
        report::scaling(self, main, &by_size, &by_triangles, &by_bins, &by_samples);
        Ok(())
    }

    /// Error against bins and samples, against a high-spp reference, and the Fig. 1 grid.
    fn quality(&mut self, scenes: &[&Staged]) -> Result<()> {
        let size = self.plan.quality_size;
        let spp = self.plan.reference_spp;
        let mut bins_series = Vec::new();
        let mut samples_series = Vec::new();
        let mut floors = Vec::new();
        // Fig. 1: the last scene's reference, then vsao at each bin count up to 512.
        let mut figure1 = Vec::new();
        for (k, s) in scenes.iter().enumerate() {
            let in_figure1 = k + 1 == scenes.len();
            let (reference, _) = self.reference(s, size, spp, 0)?;
            // Two independent references differ by their own noise: the floor under any error here.
            let (other, _) = self.reference(s, size, spp, 1)?;
            floors.push((s.name.clone(), compare(&other, &reference, None)?.mae));
            let base = self.settings(s);
            if in_figure1 {
                figure1.push(ao_rgb(&reference));
            }
            for method in [Method::Vsao, Method::VsaoFull] {
                let mut pts = Vec::new();
                for &bins in &self.plan.quality_bins.clone() {
                    let ao = self.render(s, size, &Settings { bins, ..base }, method)?;
                    pts.push((bins as f64, compare(&ao, &reference, None)?.mae));
                    if in_figure1 && method == Method::Vsao && bins <= 512 {
                        figure1.push(ao_rgb(&ao));
                    }
                }
                bins_series.push(Series { name: format!("{}, {}", method.name(), s.name), points: pts });
                let mut pts = Vec::new();
                for &samples in &self.plan.quality_samples.clone() {
                    let ao = self.render(s, size, &Settings { samples, ..base }, method)?;
                    pts.push((samples as f64, compare(&ao, &reference, None)?.mae));
                }
                samples_series.push(Series { name: format!("{}, {}", method.name(), s.name), points: pts });
            }
        }
        let caption = format!("{size}x{size}, against a {spp}-spp reference");
        line_plot(
            &self.image_path("error_bins.png"),
            &format!("MAE against bin count ({caption})"),
            "bins per pixel",
            "MAE",
            &bins_series,
            false,
        )?;
        line_plot(
            &self.image_path("error_samples.png"),
            &format!("MAE against sample count ({caption})"),
            "samples per pixel",
            "MAE",
            &samples_series,
            false,
        )?;
        grid(&self.image_path("figure1_bins.png"), &[figure1])?;
        report::quality(self, &bins_series, &samples_series, &floors);
        Ok(())
    }

    /// Reference against VSAO per model, with the error heatmap (Fig. 5).
    fn figure5(&mut self) -> Result<()> {
        let size = self.plan.quality_size;
        let spp = self.plan.reference_spp;
        let mut rows = Vec::new();
        let mut metrics = Vec::new();
        for file in self.plan.figure5_models.clone() {
            if !self.plan.models.join(&file).is_file() {
                continue;
            }
            let s = self.stage_model(&file, true)?;
            let (reference, depth) = self.reference(&s, size, spp, 0)?;
            let settings = self.settings(&s);
            let ao = self.render(&s, size, &settings, Method::Vsao)?;
            let halo = HaloBand::new(&depth, settings.radius, s.view(size).camera.fov_y_deg);
            let m = compare(&ao, &reference, Some(halo))?;
            let (hm, hm_h) = heatmap(&ao, &reference, HEATMAP_SCALE);
            rows.push(vec![ao_rgb(&reference), ao_rgb(&ao), Rgb { width: size, height: hm_h, data: hm }]);
            metrics.push((s.name.clone(), s.scene.mesh.triangle_count(), s.scene.boundary_edges, m));
        }
        grid(&self.image_path("figure5_models.png"), &rows)?;
        report::figure5(self, &metrics);
        Ok(())
    }

    /// vsao, vsao-full, ssao, gtao, vbao and vbao-2layer on the same G-buffer, radius and samples, against the reference.
    fn baselines(&mut self, scenes: &[&Staged]) -> Result<()> {
        let size = self.plan.quality_size;
        let spp = self.plan.reference_spp;
        let rows = [Row::Vsao, Row::VsaoFull, Row::Ssao, Row::Gtao, Row::GtaoExact, Row::Vbao, Row::Vbao2Layer];
        let mut results = Vec::new();
        for (k, s) in scenes.iter().enumerate() {
            let (reference, depth) = self.reference(s, size, spp, 0)?;
            let mut row = vec![ao_rgb(&reference)];
            let mut heat = vec![Rgb { width: size, height: size, data: vec![255; (size * size * 3) as usize] }];
            let mut per_method = Vec::new();
            for row_kind in rows {
                let (method, settings) = (row_kind.method(), row_kind.settings(self.settings(s)));
                let run = self.time(s, size, &settings, method)?;
                let ao = self.r.last_frame().read_ao()?;
                let halo = HaloBand::new(&depth, settings.radius, s.view(size).camera.fov_y_deg);
                let m = compare(&ao, &reference, Some(halo))?;
                if !matches!(row_kind, Row::VsaoFull | Row::GtaoExact) {
                    row.push(ao_rgb(&ao));
                    let (hm, hm_h) = heatmap(&ao, &reference, HEATMAP_SCALE);
                    heat.push(Rgb { width: size, height: hm_h, data: hm });
                }
                per_method.push((row_kind, run, m));
            }
            grid(&self.image_path(&format!("baselines_{k}.png")), &[row, heat])?;
            results.push((s.name.clone(), per_method));
        }
        report::baselines(self, size, spp, &results);
        Ok(())
    }

    /// Every method at 8% and 25% of each scene's diagonal (MAE, bias, SSIM), the paper's point
    /// stepping beside the exact traversal in a figure, and the frame's cost against GTAO's in the
    /// same run.
    fn two_radii(&mut self, scenes: &[&Staged], main: &Staged) -> Result<()> {
        let size = self.plan.quality_size;
        let spp = self.plan.reference_spp;
        let mut rows = Vec::new();
        let mut grids = Vec::new();
        let mut figure = Vec::new();
        for (k, s) in scenes.iter().enumerate() {
            for fraction in RADII {
                let radius = s.radius * fraction / DEFAULT_RADIUS_FRACTION;
                let (reference, _) = self.reference_at(s, size, spp, 0, radius)?;
                let base = Settings { radius, ..Settings::default() };
                let variants = [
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
                let mut per = Vec::new();
                for row in variants {
                    let ao = self.render(s, size, &row.settings(base), row.method())?;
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
                grids.push((s.name.clone(), fraction, self.r.update_world_grid(&s.geometry, &base)?));
                rows.push((s.name.clone(), fraction, per));
            }
        }
        // Reference (`None`), point stepping, exact, exact + denoise; |error| below.
        let order = [None, Some(Row::VsaoPaper), Some(Row::VsaoNoDenoise), Some(Row::Vsao)];
        let reference = figure.iter().find(|(n, _)| n.is_none()).map(|(_, a)| a.clone()).expect("the reference is in the figure");
        let mut top = Vec::new();
        let mut bottom = Vec::new();
        for want in order {
            let (_, ao) = figure.iter().find(|(n, _)| *n == want).expect("every panel was rendered");
            top.push(ao_rgb(ao));
            let (hm, hm_h) = heatmap(ao, &reference, HEATMAP_SCALE);
            bottom.push(Rgb { width: size, height: hm_h, data: hm });
        }
        grid(&self.image_path("two_radii.png"), &[top, bottom])?;
        // The frame's cost at the paper's table size against GTAO's, their frames interleaved
        // so that both meet the same load on a machine whose speed drifts (as `vsao bench`).
        let table_size = self.plan.table_size;
        let base = Settings { radius: main.radius, ..Settings::default() };
        let mut cost = Vec::new();
        let view = main.view(table_size);
        for row in [Row::Vsao, Row::VsaoPaper] {
            let (name, settings) = (row.label(), row.settings(base));
            let frame = FrameInput::new(&main.geometry, &view, &settings, Method::Vsao);
            let (run, gtao, ratio) = time_against(&mut self.r, &frame, Method::Gtao, self.plan.frames())?;
            cost.push((format!("gtao (beside {name})"), gtao, None));
            cost.push((name.to_string(), run, Some(ratio)));
        }
        report::two_radii(self, size, spp, &rows, main, table_size, &cost);
        report::world_grids(self, &grids);
        Ok(())
    }

    /// The open-geometry scenes and the helmet at both radii: vsao (robust voxelization), vsao on
    /// plain parity (what it was before), ssao and gtao, with the frame's time; a figure at 25%;
    /// then the costs: the guard band, the robust voxelization, and the depth bins fitted to the
    /// view against the scene's on the interior.
    fn open_geometry(&mut self, scenes: &[&Staged], main: &Staged, helmet: Option<&Staged>) -> Result<()> {
        let size = self.plan.quality_size;
        let spp = self.plan.reference_spp;
        let mut rows = Vec::new();
        let mut figure = Vec::new();
        for s in scenes {
            let plain = self.plain_parity(s)?;
            for fraction in RADII {
                let radius = s.radius * fraction / DEFAULT_RADIUS_FRACTION;
                let (reference, _) = self.reference_at(s, size, spp, 0, radius)?;
                let base = Settings { radius, ..Settings::default() };
                let mut per = Vec::new();
                for row in [Row::Vsao, Row::VsaoPlainParity, Row::Ssao, Row::Gtao, Row::GtaoExact, Row::Vbao, Row::Vbao2Layer] {
                    let geometry = if row == Row::VsaoPlainParity { &plain } else { &s.geometry };
                    let view = s.view(size);
                    let settings = row.settings(base);
                    let run = time_frames(&mut self.r, &FrameInput::new(geometry, &view, &settings, row.method()), self.plan.frames())?;
                    let ao = self.r.last_frame().read_ao()?;
                    let m = compare(&ao, &reference, None)?;
                    if fraction == RADII[1] && matches!(row, Row::Vsao | Row::Gtao) {
                        figure.push((s.name.clone(), row, ao.clone(), reference.clone()));
                    }
                    per.push((row, m, run.headline_total()));
                }
                rows.push((s.name.clone(), fraction, per));
            }
        }
        // One row a scene: reference, vsao, gtao at 25%, and vsao's |error|.
        let mut grid_rows = Vec::new();
        for s in scenes {
            let panels: Vec<_> = figure.iter().filter(|(n, ..)| *n == s.name).collect();
            let (Some(v), Some(g)) = (panels.iter().find(|p| p.1 == Row::Vsao), panels.iter().find(|p| p.1 == Row::Gtao)) else { continue };
            let (hm, hm_h) = heatmap(&v.2, &v.3, HEATMAP_SCALE);
            grid_rows.push(vec![ao_rgb(&v.3), ao_rgb(&v.2), ao_rgb(&g.2), Rgb { width: size, height: hm_h, data: hm }]);
        }
        grid(&self.image_path("open_geometry.png"), &grid_rows)?;
        // Costs at the table's size.
        let table_size = self.plan.table_size;
        let mut cost = Vec::new();
        let base = Settings { radius: main.radius, ..Settings::default() };
        cost.push((format!("{}, gtao", main.name), self.time(main, table_size, &base, Method::Gtao)?));
        cost.push((
            format!("{}, vsao, no guard band", main.name),
            self.time(main, table_size, &Settings { guard_band: Some(0.0), ..base }, Method::Vsao)?,
        ));
        cost.push((format!("{}, vsao (the guard band's rule)", main.name), self.time(main, table_size, &base, Method::Vsao)?));
        for s in [Some(main), helmet].into_iter().flatten() {
            let plain = self.plain_parity(s)?;
            let settings = Settings { radius: s.radius, ..Settings::default() };
            let view = s.view(table_size);
            let p = time_frames(&mut self.r, &FrameInput::new(&plain, &view, &settings, Method::Vsao), self.plan.frames())?;
            cost.push((format!("{}, vsao, plain parity", s.name), p));
            if !std::ptr::eq(s, main) {
                cost.push((format!("{}, vsao (robust)", s.name), self.time(s, table_size, &settings, Method::Vsao)?));
            }
        }
        // Depth bins on the interior: fitted to the view against the scene's bounds.
        let room = scenes.iter().find(|s| s.name.starts_with("room")).copied();
        let mut bins_rows = Vec::new();
        if let Some(room) = room {
            let (reference, _) = self.reference_at(room, size, spp, 0, room.radius)?;
            for bins in [128, 256, 512] {
                for depth_range in [vsao::settings::DepthRange::FitView, vsao::settings::DepthRange::FitScene] {
                    let settings = Settings { radius: room.radius, bins, depth_range, ..Settings::default() };
                    let stats = self.r.render(&FrameInput::new(&room.geometry, &room.view(size), &settings, Method::Vsao))?;
                    let ao = self.r.last_frame().read_ao()?;
                    bins_rows.push((bins, depth_range, stats.range, compare(&ao, &reference, None)?));
                }
            }
        }
        report::open_geometry(self, size, spp, &rows, table_size, &cost, &bins_rows);
        Ok(())
    }

    /// `s`'s geometry voxelized by plain parity, as before the robust voxelization.
    fn plain_parity(&self, s: &Staged) -> Result<SceneGeometry> {
        SceneGeometry::upload_plain(self.r.context(), &s.scene.mesh)
    }

    /// Every mesh file in the models folder, by name.
    fn model_files(&self) -> Result<Vec<String>> {
        let dir = &self.plan.models;
        let entries = std::fs::read_dir(dir).map_err(|e| Error::Io { path: dir.clone(), reason: e.to_string() })?;
        let mut files: Vec<String> = entries
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| [".obj", ".ply", ".gltf", ".glb"].iter().any(|ext| n.to_lowercase().ends_with(ext)))
            .collect();
        files.sort();
        Ok(files)
    }
}

/// The helmet of `../shared/models/` (a real asset with open meshes), when present.
const HELMET: &str = "flight-helmet/FlightHelmet.gltf";
/// AO radii as fractions of the scene's bounding-box diagonal: where AO is faint and where it is
/// strong. Every quality figure is given at both.
const RADII: [f32; 2] = [0.08, 0.25];
/// The fraction of the diagonal that `Scene::framed`'s default radius is.
const DEFAULT_RADIUS_FRACTION: f32 = 0.08;

/// GTAO's constants: its exact horizon integral at XeGTAO's sample counts (`GtaoConstants::exact`:
/// no radius multiplier, falloff or power), or XeGTAO's tuned defaults.
fn gtao_constants(exact: bool) -> vsao::screen_space::GtaoConstants {
    let d = vsao::screen_space::GtaoConstants::default();
    if exact {
        vsao::screen_space::GtaoConstants::exact(d.slices, d.steps)
    } else {
        d
    }
}

/// A row of the quality tables: a method and how its settings or voxelization differ from the
/// defaults. The tables find rows by it and print its label.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Row {
    Vsao,
    VsaoFull,
    /// The defaults without the denoiser.
    VsaoNoDenoise,
    /// The paper's settings.
    VsaoPaper,
    /// The defaults with the paper's multiresolution: no refinement at normal edges, bilinear
    /// upsampling (`surface_aware` off).
    VsaoBilinear,
    /// The defaults without the world grid, with the guard band's rule instead.
    VsaoNoWorldGrid,
    /// The defaults on the paper's parity voxelization of every triangle.
    VsaoPlainParity,
    Ssao,
    Gtao,
    /// GTAO's horizon integral without XeGTAO's heuristics ([`gtao_constants`]).
    GtaoExact,
    Vbao,
    Vbao2Layer,
}

impl Row {
    pub(crate) fn label(self) -> &'static str {
        match self {
            Row::Vsao => "vsao",
            Row::VsaoFull => "vsao-full",
            Row::VsaoNoDenoise => "vsao, --denoise 0",
            Row::VsaoPaper => "vsao, --preset paper",
            Row::VsaoBilinear => "vsao, --surface-aware false",
            Row::VsaoNoWorldGrid => "vsao, --world-grid off",
            Row::VsaoPlainParity => "vsao, plain parity",
            Row::Ssao => "ssao",
            Row::Gtao => "gtao",
            Row::GtaoExact => "gtao, exact",
            Row::Vbao => "vbao",
            Row::Vbao2Layer => "vbao-2layer",
        }
    }

    fn method(self) -> Method {
        match self {
            Row::Vsao | Row::VsaoNoDenoise | Row::VsaoPaper | Row::VsaoBilinear | Row::VsaoNoWorldGrid | Row::VsaoPlainParity => {
                Method::Vsao
            }
            Row::VsaoFull => Method::VsaoFull,
            Row::Ssao => Method::Ssao,
            Row::Gtao | Row::GtaoExact => Method::Gtao,
            Row::Vbao => Method::Vbao,
            Row::Vbao2Layer => Method::Vbao2Layer,
        }
    }

    /// The row's settings, from the defaults `base` (at the radius of the row).
    fn settings(self, base: Settings) -> Settings {
        match self {
            Row::VsaoNoDenoise => Settings { denoise: 0, ..base },
            Row::VsaoBilinear => Settings { surface_aware: false, ..base },
            Row::VsaoNoWorldGrid => Settings { world_grid: false, ..base },
            Row::VsaoPaper => Settings { radius: base.radius, ..Settings::paper() },
            Row::GtaoExact => Settings { gtao: gtao_constants(true), ..base },
            _ => base,
        }
    }
}

/// Image size of the Cycles check (Cycles renders on the CPU; 256² keeps the whole table in minutes).
const CYCLES_SIZE: u32 = 256;
/// Samples a pixel of both renderers in the check against Cycles: at 256 their noise alone makes
/// an MAE of about 0.006 between them on the room at 25% of the diagonal, the table's target, so it
/// would hide what it is there to find.
const CYCLES_SPP: u32 = 1024;

/// Heatmap scale: |A − B| = 0.25 is the brightest colour.
const HEATMAP_SCALE: f32 = 0.25;

/// One series per stage group against x: the two per-pixel stages, the multiresolution stages
/// together, and the total.
fn stage_series(runs: &[(f64, BenchRun)]) -> Vec<Series> {
    let groups: [(&str, &[Stage]); 5] = [
        ("gbuffer", &[Stage::GBuffer, Stage::DepthFit]),
        ("voxelize", &[Stage::Voxelize]),
        ("occlusion", &[Stage::Occlusion]),
        ("curvature+refine+upsample+gather", &[Stage::Curvature, Stage::Refine, Stage::Upsample, Stage::Gather]),
        ("total", &[]),
    ];
    groups
        .iter()
        .map(|(name, stages)| Series {
            name: name.to_string(),
            points: runs
                .iter()
                .map(|(x, r)| (*x, if stages.is_empty() { r.headline_total() } else { stages.iter().map(|&s| r.headline(s).median).sum() }))
                .collect(),
        })
        .collect()
}

/// What the headline figures of these runs are.
pub(crate) fn headline_name(runs: &[(f64, BenchRun)]) -> &'static str {
    if runs.first().is_some_and(|(_, r)| r.wall_is_headline) {
        "wall-clock per stage"
    } else {
        "GPU time"
    }
}

pub(crate) fn rel(path: &Path, base: &Path) -> String {
    path.strip_prefix(base).unwrap_or(path).display().to_string()
}

pub(crate) fn metrics_json(m: &Metrics) -> serde_json::Value {
    serde_json::json!({"mae": m.mae, "rmse": m.rmse, "ssim": m.ssim, "bias": m.bias, "outliers": m.outliers, "p99": m.p99, "flip": m.flip,
                       "halo_mae": m.halo_mae, "halo_bias": m.halo_bias, "halo_pixels": m.halo_pixels})
}

//! The context every experiment runs in: the renderer, the plan, and results.md and results.json
//! as they are written; the scenes the experiments render, staged on the GPU; and the renders,
//! timings and references they take of them.

use std::path::PathBuf;

use vsao::bench::{time_frames, BenchRun};
use vsao::image_io::AoImage;
use vsao::reference::RayScene;
use vsao::{Error, FrameInput, Method, Renderer, Result, Scene, SceneGeometry, Settings, View};

use crate::plan::Plan;

/// A scene ready to render: geometry on the GPU, the default view and radius.
pub struct Staged {
    pub name: String,
    pub scene: Scene,
    pub geometry: SceneGeometry,
    pub camera: vsao::Camera,
    pub radius: f32,
}

impl Staged {
    /// The scene's view at `size`².
    pub fn view(&self, size: u32) -> View {
        View::new(self.camera, size, size)
    }
}

/// One run of the generator: what it renders with, what it measures, and what it has written.
pub struct Run {
    pub r: Renderer,
    pub plan: Plan,
    /// Folder of results.md.
    pub out: PathBuf,
    /// Its images, `out/results/`.
    pub images: PathBuf,
    /// Everything measured, written beside results.md as results.json.
    pub data: serde_json::Map<String, serde_json::Value>,
    /// The results.json this run replaces, if any: the stage table shows its costs beside this
    /// run's.
    pub previous: Option<serde_json::Value>,
    /// results.md, section by section.
    pub md: String,
}

impl Run {
    /// `scene` framed (on a floor, if `floor`), uploaded, and named `name`.
    fn stage(&self, name: String, scene: Scene, floor: bool) -> Result<Staged> {
        let framed = scene.framed(floor, 1.0);
        let geometry = SceneGeometry::upload(self.r.context(), &framed.scene.mesh)?;
        Ok(Staged { name, scene: framed.scene, geometry, camera: framed.camera, radius: framed.default_radius })
    }

    /// A mesh file of the models folder, named by its stem.
    pub fn stage_model(&self, file: &str, floor: bool) -> Result<Staged> {
        let scene = Scene::load_file(&self.plan.models.join(file))?;
        let name = file.rsplit_once('.').map_or(file, |(stem, _)| stem);
        self.stage(if floor { format!("{name} + floor") } else { name.to_string() }, scene, floor)
    }

    /// One of vsao's built-in scenes.
    pub fn stage_builtin(&self, name: &str) -> Result<Staged> {
        let scene = Scene::load(name)?;
        self.stage(format!("{name} (built-in)"), scene, false)
    }

    /// The defaults at the scene's default radius (8% of its diagonal).
    pub fn settings(&self, s: &Staged) -> Settings {
        Settings { radius: s.radius, ..Settings::default() }
    }

    /// The benchmark of one frame configuration (the plan's warm-up and timed frames).
    pub fn time(&mut self, s: &Staged, size: u32, settings: &Settings, method: Method) -> Result<BenchRun> {
        let view = s.view(size);
        time_frames(&mut self.r, &FrameInput::new(&s.geometry, &view, settings, method), self.plan.frames())
    }

    /// One frame's AO, read back.
    pub fn render(&mut self, s: &Staged, size: u32, settings: &Settings, method: Method) -> Result<AoImage> {
        self.r.render(&FrameInput::new(&s.geometry, &s.view(size), settings, method))?;
        self.r.last_frame().read_ao()
    }

    /// A reference image and its depth (for the halo band), with the given seed.
    pub fn reference(&self, s: &Staged, size: u32, spp: u32, seed: u32) -> Result<(AoImage, AoImage)> {
        self.reference_at(s, size, spp, seed, s.radius)
    }

    /// As [`Run::reference`], at another radius.
    pub fn reference_at(&self, s: &Staged, size: u32, spp: u32, seed: u32, radius: f32) -> Result<(AoImage, AoImage)> {
        let img = RayScene::new(&s.scene.mesh)?.render(&s.view(size), spp, radius, seed, &|_| {})?;
        Ok((img.ao, img.depth))
    }

    /// Where an image of results.md goes.
    pub fn image_path(&self, name: &str) -> PathBuf {
        self.images.join(name)
    }

    /// `s`'s geometry voxelized by the paper's parity of every triangle, without the robust
    /// voxelization.
    pub fn plain_parity(&self, s: &Staged) -> Result<SceneGeometry> {
        SceneGeometry::upload_plain(self.r.context(), &s.scene.mesh)
    }

    /// Every mesh file in the models folder, by name.
    pub fn model_files(&self) -> Result<Vec<String>> {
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

    /// Writes results.md and results.json, each whole or not at all.
    pub fn write(&mut self) -> Result<()> {
        let md_path = self.out.join("results.md");
        let md = std::mem::take(&mut self.md);
        vsao::image_io::write_atomic(&md_path, |w| w.write_all(md.as_bytes()))?;
        let json = serde_json::to_string_pretty(&serde_json::Value::Object(std::mem::take(&mut self.data))).expect("JSON values serialize");
        vsao::image_io::write_atomic(&self.out.join("results.json"), |w| writeln!(w, "{json}"))?;
        eprintln!("vsao-results: wrote {}", md_path.display());
        Ok(())
    }
}

//! What several commands share: loading a scene and its camera, the AO settings from the flags,
//! checking outputs before any work, and writing JSON.

use std::path::{Path, PathBuf};

use vsao::camera::View;
use vsao::error::Param;
use vsao::image_io;
use vsao::{Error, GpuContext, Renderer, Result, Scene, Settings};

use crate::args::{AoArgs, SceneArgs};

/// A loaded scene, its camera and its default radius.
pub(super) struct Loaded {
    pub(super) scene: Scene,
    pub(super) view: View,
    pub(super) default_radius: f32,
}

pub(super) fn load(args: &SceneArgs) -> Result<Loaded> {
    let (w, h) = args.size;
    if w == 0 || h == 0 {
        return Err(Error::invalid(Param::Size, format!("{w}x{h}: width and height must be at least 1")));
    }
    let scene = Scene::load(&args.scene)?;
    for w in &scene.warnings {
        eprintln!("vsao: warning: {}: {w}", scene.name);
    }
    if let Some(warning) = scene.watertight_warning() {
        eprintln!("vsao: {warning}");
    }
    // Framed on the object itself, not on the wide floor added under it.
    let vsao::scene::Framed { scene, camera: mut cam, default_radius } = scene.framed(args.floor, w as f32 / h as f32);
    let moved = args.eye.is_some() || args.target.is_some();
    if let Some(e) = args.eye {
        cam.eye = e.into();
    }
    if let Some(t) = args.target {
        cam.target = t.into();
    }
    if let Some(u) = args.up {
        cam.up = u.into();
    }
    if let Some(f) = args.fov {
        cam.fov_y_deg = f;
    }
    if moved {
        // A camera without a direction has no depths to fit; say so before fitting.
        cam.validate()?;
        cam.fit_near_far(&scene.mesh.bounds());
    }
    if let Some(n) = args.near {
        cam.near = n;
    }
    if let Some(f) = args.far {
        cam.far = f;
    }
    cam.validate()?;
    Ok(Loaded { view: View::new(cam, w, h), scene, default_radius })
}

pub(super) fn settings(args: &AoArgs, default_radius: f32) -> Result<Settings> {
    let mut s = args.preset.settings();
    s.radius = default_radius;
    for (entry, values) in &args.given {
        let [value] = &values[..] else {
            return Err(Error::Setting(format!("--{} takes one value here (bench takes a list of bin counts)", entry.flag())));
        };
        entry.set(&mut s, entry.parse(value)?)?;
    }
    match s.validate() {
        Err(Error::Invalid { param: Param::Radius, message }) if args.values("radius").is_none() => {
            Err(Error::Scene(format!("the scene's default radius (8% of its diagonal) {message}")))
        }
        result => result.map(|()| s),
    }
}

/// Checks a command's outputs before any work, with one clear line for the first problem: each
/// output's folder exists and the output is not a folder; `-` (standard output) is given once at
/// most; no two outputs are the same file; and no output is one of the command's `inputs` (the same
/// file after resolving links: the same device and inode).
pub(super) fn check_outputs(outputs: &[Option<&Path>], inputs: &[&Path]) -> Result<()> {
    let outputs: Vec<&Path> = outputs.iter().flatten().copied().collect();
    if outputs.iter().filter(|p| image_io::is_stdout(p)).count() > 1 {
        return Err(Error::Setting("- (standard output) is given for more than one output; at most one can go there".into()));
    }
    let files: Vec<&Path> = outputs.into_iter().filter(|p| !image_io::is_stdout(p)).collect();
    let mut seen: Vec<(PathBuf, &Path)> = Vec::new();
    for &path in &files {
        let target = image_io::resolve_output(path)?;
        let parent = folder_of(&target);
        if !parent.is_dir() {
            return Err(Error::Io { path: path.into(), reason: format!("the folder {} does not exist", parent.display()) });
        }
        if target.is_dir() {
            return Err(Error::Io { path: path.into(), reason: "is a folder, not a file".into() });
        }
        let id = file_identity(&target);
        if let Some((_, first)) = seen.iter().find(|(other, _)| *other == id) {
            return Err(Error::Setting(format!(
                "{} and {} are the same file: each output needs its own path",
                first.display(),
                path.display()
            )));
        }
        seen.push((id, path));
        for &input in inputs {
            if same_file(input, &target) {
                return Err(Error::Setting(format!(
                    "{} is an input of this command ({}); refusing to write over it",
                    path.display(),
                    input.display()
                )));
            }
        }
    }
    Ok(())
}

/// The folder a path's file lies in (`.` for a bare file name).
fn folder_of(path: &Path) -> &Path {
    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// A path that names the same file as every other path to it: the canonical path where the file
/// exists, else the canonical folder and the file's name.
fn file_identity(target: &Path) -> PathBuf {
    if let Ok(p) = std::fs::canonicalize(target) {
        return p;
    }
    match (std::fs::canonicalize(folder_of(target)), target.file_name()) {
        (Ok(dir), Some(name)) => dir.join(name),
        _ => target.to_path_buf(),
    }
}

/// Whether two existing paths are one file: the same device and inode (Unix), else the same
/// canonical path.
fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else { return false };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        ma.dev() == mb.dev() && ma.ino() == mb.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (ma, mb);
        std::fs::canonicalize(a).ok() == std::fs::canonicalize(b).ok()
    }
}

/// The scene's file, when the scene is a file and not a built-in name.
pub(super) fn scene_input(args: &SceneArgs) -> Vec<&Path> {
    let p = Path::new(&args.scene);
    if p.is_file() {
        vec![p]
    } else {
        Vec::new()
    }
}

pub(super) fn renderer() -> Result<Renderer> {
    Renderer::new(GpuContext::new_headless()?)
}

pub(super) fn write_json(path: &Path, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value).expect("JSON values serialize");
    image_io::write_atomic(path, |w| writeln!(w, "{text}"))
}

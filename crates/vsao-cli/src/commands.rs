//! The subcommands: load, call the library, write files.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::json;
use vsao::camera::View;
use vsao::compare::{compare, heatmap, HaloBand};
use vsao::debug::{debug_images, shade, DebugImage};
use vsao::error::Param;
use vsao::image_io::{self, AoImage};
use vsao::reference::RayScene;
use vsao::settings::{DepthRange, Voxelizer};
use vsao::timing::Stage;
use vsao::FrameStats;
use vsao::{Error, GpuContext, Method, Renderer, Result, Scene, SceneGeometry, Settings};

use crate::args::{AoArgs, BenchArgs, Cli, Command, CompareArgs, ExportArgs, ReferenceArgs, RenderArgs, SceneArgs, VoxelizeArgs};

/// Warm-up frames `bench` renders before timing.
const WARMUP_FRAMES: u32 = 2;

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Info { scene } => match scene {
            Some(scene) => scene_info(&scene),
            None => info(),
        },
        Command::Render(a) => render(a),
        Command::Voxelize(a) => voxelize(a),
        Command::Export(a) => export(a),
        Command::Reference(a) => reference(a),
        Command::Compare(a) => compare_cmd(a),
        Command::Bench(a) => bench(a),
        #[cfg(feature = "viewer")]
        Command::View(a) => view(a),
    }
}

/// Most frames `view` averages.
#[cfg(feature = "viewer")]
const MAX_ACCUMULATE: u32 = 256;

#[cfg(feature = "viewer")]
fn view(a: crate::args::ViewArgs) -> Result<()> {
    check_outputs(&[a.screenshot.as_deref()], &scene_input(&a.scene))?;
    if !(1..=MAX_ACCUMULATE).contains(&a.accumulate) {
        return Err(Error::Setting(format!("--accumulate {} is outside [1, {MAX_ACCUMULATE}]", a.accumulate)));
    }
    let method = a.ao.method;
    let loaded = load(&a.scene)?;
    let settings = settings(&a.ao, loaded.default_radius)?;
    let wipe = a.wipe.as_deref().map(vsao_view::Wipe::parse).transpose()?;
    if let Some(spp) = a.reference_spp {
        if !(1..=vsao::reference::MAX_SPP).contains(&spp) {
            return Err(Error::Setting(format!("--reference-spp {spp} is outside [1, {}]", vsao::reference::MAX_SPP)));
        }
    }
    let showing = vsao_view::Showing::parse(&a.show, settings.bins)?;
    vsao_view::run(vsao_view::Options {
        scene: loaded.scene,
        camera: loaded.view.camera,
        size: a.scene.size,
        settings,
        preset: a.ao.preset,
        method,
        default_radius: loaded.default_radius,
        floor: a.scene.floor,
        accumulate: a.accumulate,
        wipe,
        reference_spp: a.reference_spp,
        showing,
        screenshot: a.screenshot,
        exit_after_screenshot: a.exit_after_screenshot,
        widget_map: a.widget_map,
    })
}

/// A loaded scene, its camera and its default radius.
struct Loaded {
    scene: Scene,
    view: View,
    default_radius: f32,
}

fn load(args: &SceneArgs) -> Result<Loaded> {
    let (w, h) = args.size;
    if w == 0 || h == 0 {
        return Err(Error::Setting(format!("--size {w}x{h}: width and height must be at least 1")));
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

/// The settings the flags give: the preset's, the radius the scene's unless `--radius` is given,
/// then each setting's flag, checked as a whole. A value that only a derived default makes bad
/// is named by where it came from.
fn settings(args: &AoArgs, default_radius: f32) -> Result<Settings> {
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
fn check_outputs(outputs: &[Option<&Path>], inputs: &[&Path]) -> Result<()> {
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
fn scene_input(args: &SceneArgs) -> Vec<&Path> {
    let p = Path::new(&args.scene);
    if p.is_file() {
        vec![p]
    } else {
        Vec::new()
    }
}

fn renderer() -> Result<Renderer> {
    Renderer::new(GpuContext::new_headless()?)
}

/// What a scene holds and how the voxelization will treat it; needs no adapter.
fn scene_info(spec: &str) -> Result<()> {
    let scene = Scene::load(spec)?;
    let mesh = &scene.mesh;
    let b = mesh.bounds();
    let draws = vsao::tools::VoxelDraws::plan(mesh);
    let c = draws.plan.counts;
    println!("scene:      {}", scene.name);
    println!("triangles:  {}", mesh.triangle_count());
    println!("vertices:   {}", mesh.positions.len());
    println!("bounds:     {:?} to {:?} (diagonal {:.4})", b.min.to_array(), b.max.to_array(), b.extent().length());
    println!("boundary edges: {}", scene.boundary_edges);
    println!(
        "components: {} closed (voxelized solid, by parity), {} open: {} nearly closed (parity with the tail clipped), {} sheets (thin shells)",
        c.closed,
        c.open,
        c.nearly_closed,
        c.sheets()
    );
    println!(
        "parity layers: {}{} (components that may overlap go in different layers, united; nearly closed ones in layers of their own)",
        draws.plan.layers.len(),
        if draws.plan.capped { format!(", capped at {}", vsao::tools::MAX_UNION_LAYERS) } else { String::new() }
    );
    println!("camera:     {}", if scene.camera.is_some() { "from the file" } else { "none (framed on the bounds)" });
    for w in &scene.warnings {
        println!("warning:    {w}");
    }
    Ok(())
}

fn export(a: ExportArgs) -> Result<()> {
    check_outputs(&[Some(a.output.as_path()), a.camera.as_deref()], &scene_input(&a.scene))?;
    let loaded = load(&a.scene)?;
    let mesh = &loaded.scene.mesh;
    image_io::write_atomic(&a.output, |w| {
        writeln!(w, "# {} as vsao renders it: {} triangles", loaded.scene.name, mesh.triangle_count())?;
        for p in &mesh.positions {
            writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
        }
        for n in &mesh.normals {
            writeln!(w, "vn {} {} {}", n.x, n.y, n.z)?;
        }
        let normals = !mesh.normals.is_empty();
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [t[0] + 1, t[1] + 1, t[2] + 1];
            if normals {
                writeln!(w, "f {a}//{a} {b}//{b} {c}//{c}")?;
            } else {
                writeln!(w, "f {a} {b} {c}")?;
            }
        }
        Ok(())
    })?;
    if let Some(p) = &a.camera {
        let (c, v) = (loaded.view.camera, &loaded.view);
        let j = json!({"eye": c.eye.to_array(), "target": c.target.to_array(), "up": c.up.to_array(), "fov_y_deg": c.fov_y_deg,
                       "near": c.near, "far": c.far, "width": v.width, "height": v.height,
                       "default_radius": loaded.default_radius, "diagonal": loaded.default_radius / vsao::scene::DEFAULT_RADIUS_FRACTION});
        write_json(p, &j)?;
    }
    eprintln!("vsao: {} ({} triangles) -> {}", loaded.scene.name, mesh.triangle_count(), a.output.display());
    Ok(())
}

fn info() -> Result<()> {
    let r = renderer()?;
    let ctx = r.context();
    let l = ctx.device.limits();
    let i = &ctx.adapter_info;
    println!("adapter:   {}", i.name);
    println!("backend:   {:?}", i.backend);
    println!("driver:    {} {}", i.driver, i.driver_info);
    println!("type:      {:?}", i.device_type);
    println!("timestamp queries:   {}", if ctx.has_timestamps() { "yes (per-stage GPU timings)" } else { "no (timings unavailable)" });
    println!(
        "depth clip control:  {}",
        if ctx.has_depth_clip_control() { "yes (geometry before the near plane is voxelized)" } else { "no" }
    );
    println!("max texture size:    {}", l.max_texture_dimension_2d);
    println!("max storage binding: {} MiB", l.max_storage_buffer_binding_size >> 20);
    println!("max buffer size:     {} MiB", l.max_buffer_size >> 20);
    println!(
        "storage buffers per stage: {} (vsao needs {}: the voxel grid, the column pyramid, the world grid, the work counters and 3 multiresolution buffers; a grid split into slabs takes one more a slab)",
        l.max_storage_buffers_per_shader_stage,
        vsao::tools::REQUIRED_STORAGE_BUFFERS
    );
    println!(
        "world grid:          up to {} MiB, {} voxels a side; by default a voxel of the power of two at most R/{} (a scene's grid, its memory and build time: `vsao render --stats`)",
        vsao::tools::MAX_WORLD_GRID_BYTES >> 20,
        vsao::tools::MAX_WORLD_GRID_SIDE,
        vsao::tools::VOXELS_PER_RADIUS
    );
    Ok(())
}

fn render(a: RenderArgs) -> Result<()> {
    check_outputs(
        &[Some(a.output.as_path()), a.exr.as_deref(), a.depth_out.as_deref(), a.stats.as_deref(), a.shaded.as_deref()],
        &scene_input(&a.scene),
    )?;
    if let Some(d) = &a.debug {
        if !d.is_dir() {
            return Err(Error::Io { path: d.clone(), reason: "the --debug folder does not exist".into() });
        }
    }
    let method = a.ao.method;
    let loaded = load(&a.scene)?;
    let settings = settings(&a.ao, loaded.default_radius)?;
    // Refused before anything is rendered or written.
    let slice = a.debug_slice.unwrap_or(settings.bins / 2);
    if slice >= settings.bins {
        return Err(Error::Setting(format!("--debug-slice {slice} is outside [0, {})", settings.bins)));
    }
    let mut r = renderer()?;
    let geometry = SceneGeometry::upload(r.context(), &loaded.scene.mesh)?;
    let stats = r.render(&vsao::FrameInput::new(&geometry, &loaded.view, &settings, method))?;
    let ao = r.last_frame().read_ao()?;
    image_io::write_ao_png(&a.output, &ao)?;
    if let Some(p) = &a.exr {
        image_io::write_exr(p, &ao)?;
    }
    if let Some(p) = &a.depth_out {
        image_io::write_exr(p, &r.last_frame().read_depth()?)?;
    }
    if let Some(p) = &a.shaded {
        let shaded = shade(&ao, &r.last_frame().read_normals()?);
        image_io::write_rgb_png(p, shaded.width, shaded.height, &shaded.rgb)?;
    }
    if let Some(p) = &a.stats {
        let j = stats_json(&r, &loaded, &settings, method, &stats);
        write_json(p, &j)?;
    }
    if let Some(dir) = &a.debug {
        write_debug(&r, dir, slice, method)?;
    }
    eprintln!(
        "vsao: {} {}x{} {} bins, {} samples, {}, radius {:.4}, guard band {:.0}%{}: mean visibility {:.4} -> {}",
        method.name(),
        loaded.view.width,
        loaded.view.height,
        settings.bins,
        settings.samples,
        settings.traversal_label(),
        settings.radius,
        stats.guard_band * 100.0,
        stats.world_grid.as_ref().map_or(String::new(), |w| format!(
            ", world grid {}×{}×{} of {} ({:.1} MiB, built in {:.0} ms)",
            w.dims[0],
            w.dims[1],
            w.dims[2],
            w.voxel,
            w.bytes as f64 / (1 << 20) as f64,
            w.build_ms
        )),
        ao.mean_covered().unwrap_or(f64::NAN),
        a.output.display()
    );
    Ok(())
}

fn stats_json(r: &Renderer, loaded: &Loaded, s: &Settings, method: Method, stats: &FrameStats) -> serde_json::Value {
    let mut j = json!({
        "method": method.name(),
        "scene": loaded.scene.name,
        "triangles": loaded.scene.mesh.triangle_count(),
        "boundary_edges": loaded.scene.boundary_edges,
        "bins": s.bins,
        "samples": s.samples,
        "traversal": s.traversal.name(),
        "steps": s.steps,
        "denoise": s.denoise,
        "guard_band": stats.guard_band,
        "thickness": s.thickness,
        "components": {
            "closed": stats.voxels.components.closed,
            "open": stats.voxels.components.open,
            "nearly_closed": stats.voxels.components.nearly_closed,
            "parity_layers": stats.voxels.layers,
            "united": stats.voxels.united,
            "capped": stats.voxels.capped,
        },
        "radius": s.radius,
        "estimator": s.estimator.name(),
        "voxelizer": s.voxelizer.name(),
        "seed": s.seed,
        "levels": s.levels,
        "curvature_threshold": s.curvature_threshold,
        "depth_threshold": s.depth_threshold,
        "surface_aware": s.surface_aware,
        "world_grid": stats.world_grid.as_ref().map(|w| json!({
            "dims": w.dims,
            "voxel": w.voxel,
            "bytes": w.bytes,
            "triangles": w.triangles,
            "build_ms": w.build_ms,
            "skipped_draws": w.skipped_draws,
        })),
        "depth_range": {
            "mode": stats.depth_range.name(),
            "near": stats.range.near,
            "far": stats.range.far,
        },
        "width": loaded.view.width,
        "height": loaded.view.height,
        "adapter": r.context().adapter_label(),
        "timings_ms": stats.timings.to_json(),
    });
    if method == Method::Gtao {
        j["gtao"] = s.gtao.to_json();
    }
    j
}

fn write_json(path: &Path, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value).expect("JSON values serialize");
    image_io::write_atomic(path, |w| writeln!(w, "{text}"))
}

/// The stages' images (see [`vsao::debug`]): normals and depth; with `voxels`, the voxel count
/// and a slice; for method vsao, curvature, discontinuity and the level each pixel's AO was
/// computed at; with the world grid, whether it holds what each pixel shows.
fn write_debug(r: &Renderer, dir: &Path, slice: u32, method: Method) -> Result<()> {
    let mut images = vec![DebugImage::Normals, DebugImage::Depth];
    if method.uses_voxels() {
        images.extend([DebugImage::VoxelCount, DebugImage::VoxelSlice(slice)]);
    }
    if method == Method::Vsao {
        images.extend([DebugImage::Curvature, DebugImage::Discontinuity, DebugImage::Refinement]);
    }
    if r.last_frame().has_world_grid() {
        images.push(DebugImage::WorldGrid);
    }
    for (which, image) in images.iter().zip(debug_images(r, &images)?) {
        image_io::write_rgb_png(&dir.join(which.file_name()), image.width, image.height, &image.rgb)?;
    }
    Ok(())
}

fn voxelize(a: VoxelizeArgs) -> Result<()> {
    check_outputs(&[Some(a.output.as_path()), a.meta.as_deref()], &scene_input(&a.scene))?;
    let loaded = load(&a.scene)?;
    let defaults = Settings::default();
    let settings = Settings {
        bins: a.bins,
        depth_range: a.depth_range.as_deref().map_or(Ok(defaults.depth_range), DepthRange::parse)?,
        voxelizer: a.voxelizer.as_deref().map_or(Ok(defaults.voxelizer), Voxelizer::parse)?,
        ..Settings::paper()
    };
    vsao::settings::validate_bins(a.bins)?;
    let mut r = renderer()?;
    let geometry = SceneGeometry::upload(r.context(), &loaded.scene.mesh)?;
    let stats = r.tools().voxelize(&geometry, &loaded.view, &settings)?;
    let (grid, range) = r.last_frame().read_voxels()?;
    image_io::write_atomic(&a.output, |w| w.write_all(le_bytes(&grid).as_slice()))?;
    if let Some(m) = &a.meta {
        let j = json!({"width": loaded.view.width, "height": loaded.view.height, "bins": a.bins, "near": range.near, "far": range.far,
                       "voxelizer": settings.voxelizer.name(), "timings_ms": stats.timings.to_json()});
        write_json(m, &j)?;
    }
    let occupied: u64 = grid.iter().map(|w| w.count_ones() as u64).sum();
    eprintln!("vsao: {} occupied voxels of {} -> {}", occupied, grid.len() as u64 * 32, a.output.display());
    Ok(())
}

/// Little-endian bytes of the grid, whatever the host's byte order.
fn le_bytes(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

fn reference(a: ReferenceArgs) -> Result<()> {
    check_outputs(&[Some(a.output.as_path()), a.exr.as_deref(), a.depth_out.as_deref()], &scene_input(&a.scene))?;
    let loaded = load(&a.scene)?;
    let radius = a.radius.unwrap_or(loaded.default_radius);
    let start = Instant::now();
    let rs = RayScene::new(&loaded.scene.mesh)?;
    let build = start.elapsed();
    let bar = indicatif::ProgressBar::new(loaded.view.height as u64);
    bar.set_style(indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} rows {eta}").expect("valid template"));
    let start = Instant::now();
    let out = rs.render(&loaded.view, a.spp, radius, a.seed, &|rows| bar.set_position(rows as u64))?;
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    image_io::write_ao_png(&a.output, &out.ao)?;
    if let Some(p) = &a.exr {
        image_io::write_exr(p, &out.ao)?;
    }
    if let Some(p) = &a.depth_out {
        image_io::write_exr(p, &out.depth)?;
    }
    eprintln!(
        "vsao: reference {}x{} {} spp radius {:.4}: BVH {:.2} s, trace {:.2} s, {:.2} Mrays/s on {} threads -> {}",
        loaded.view.width,
        loaded.view.height,
        a.spp,
        radius,
        build.as_secs_f64(),
        secs,
        out.rays as f64 / secs / 1e6,
        rayon::current_num_threads(),
        a.output.display()
    );
    Ok(())
}

fn read_image(path: &Path) -> Result<AoImage> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("exr") => image_io::read_exr(path),
        Some("png") => image_io::read_png(path),
        _ => Err(Error::Io { path: path.into(), reason: "expected a .png or .exr image".into() }),
    }
}

fn compare_cmd(a: CompareArgs) -> Result<()> {
    let mut inputs = vec![a.a.as_path(), a.b.as_path()];
    inputs.extend(a.depth.as_deref());
    check_outputs(&[a.json.as_deref(), a.heatmap.as_deref(), a.flip_map.as_deref()], &inputs)?;
    if !(a.heatmap_scale.is_finite() && a.heatmap_scale > 0.0) {
        return Err(Error::Setting(format!("--heatmap-scale {} must be > 0", a.heatmap_scale)));
    }
    let (ia, ib) = (read_image(&a.a)?, read_image(&a.b)?);
    let depth = a.depth.as_deref().map(image_io::read_exr).transpose()?;
    let (radius, fov) = (a.radius.unwrap_or(f32::NAN), a.fov.unwrap_or(f32::NAN));
    if depth.is_some() && !(radius.is_finite() && radius > 0.0) {
        return Err(Error::Setting(format!("--radius {radius} must be > 0")));
    }
    if depth.is_some() && !(fov.is_finite() && fov > 0.0 && fov < 180.0) {
        return Err(Error::Setting(format!("--fov {fov} is outside (0, 180)")));
    }
    let m = compare(&ia, &ib, depth.as_ref().map(|d| HaloBand::new(d, radius, fov)))?;
    let j = json!({"pixels": m.pixels, "mae": m.mae, "rmse": m.rmse, "psnr": if m.psnr.is_finite() { json!(m.psnr) } else { json!(null) },
                   "ssim": m.ssim, "bias": m.bias, "outliers": m.outliers, "p99": m.p99, "flip": m.flip,
                   "halo_mae": m.halo_mae, "halo_bias": m.halo_bias, "halo_pixels": m.halo_pixels});
    // The metrics line goes to standard output, unless an output file does (`-`).
    if [a.json.as_deref(), a.heatmap.as_deref(), a.flip_map.as_deref()].into_iter().flatten().any(image_io::is_stdout) {
        eprintln!("{j}");
    } else {
        println!("{j}");
    }
    if let Some(p) = &a.json {
        write_json(p, &j)?;
    }
    if let Some(p) = &a.heatmap {
        let (rgb, h) = heatmap(&ia, &ib, a.heatmap_scale);
        image_io::write_rgb_png(p, ia.width, h, &rgb)?;
    }
    if let Some(p) = &a.flip_map {
        let rgb: Vec<u8> = vsao::compare::flip_map(&ia, &ib).iter().flat_map(|&e| [(e.clamp(0.0, 1.0) * 255.0).round() as u8; 3]).collect();
        image_io::write_rgb_png(p, ia.width, ia.height, &rgb)?;
    }
    Ok(())
}

fn bench(a: BenchArgs) -> Result<()> {
    check_outputs(&[a.json.as_deref()], &scene_input(&a.scene))?;
    if a.frames == 0 {
        return Err(Error::Setting("--frames must be at least 1".into()));
    }
    let bins_entry = vsao::settings::setting("bins").expect("in the table");
    let bins_list = match a.ao.values("bins") {
        None => vec![512, 384, 256, 128],
        Some(values) => values
            .iter()
            .map(|v| match bins_entry.parse(v)? {
                vsao::settings::Value::Integer(b) => vsao::settings::validate_bins(b).map(|()| b),
                _ => unreachable!("bins are integers"),
            })
            .collect::<Result<Vec<u32>>>()?,
    };
    let loaded = load(&a.scene)?;
    let mut first = a.ao.clone();
    first.given.retain(|(entry, _)| entry.name != "bins");
    first.given.push((bins_entry, vec![bins_list[0].to_string()]));
    let base = settings(&first, loaded.default_radius)?;
    let method = a.ao.method;
    let mut r = renderer()?;
    if !r.context().has_timestamps() {
        return Err(Error::Unsupported { adapter: r.context().adapter_label(), missing: "timestamp queries, which bench needs".into() });
    }
    let geometry = SceneGeometry::upload(r.context(), &loaded.scene.mesh)?;
    let view = &loaded.view;
    let reference = if a.reference {
        eprintln!("vsao: timing the reference ({} spp, {}x{})...", base.samples, view.width, view.height);
        Some(vsao::bench::time_reference(&loaded.scene.mesh, view, base.samples, base.radius, base.seed)?)
    } else {
        None
    };
    let frames = vsao::bench::Frames { warmup: WARMUP_FRAMES, frames: a.frames };
    // The world grid's build, timed on its own (frames reuse it).
    let world_grid = if method.uses_world_grid(&base) { Some(r.update_world_grid(&geometry, &base)?) } else { None };
    let mut report = BenchReport {
        adapter: r.context().adapter_label(),
        scene: loaded.scene.name.clone(),
        triangles: loaded.scene.mesh.triangle_count(),
        method,
        base,
        band: r.guard_band(view, &geometry.bounds, &base, method),
        frames: a.frames,
        runs: Vec::new(),
        gtao: Vec::new(),
        reference,
        world_grid,
        counters: Vec::new(),
    };
    for &bins in &bins_list {
        let s = Settings { bins, ..base };
        let frame = vsao::FrameInput::new(&geometry, view, &s, method);
        // With the voxels, GTAO on the same G-buffer, radius, guard band and denoiser, its frames
        // interleaved with vsao's: the ratio survives a noisy machine where absolute times do not.
        let run = if method.uses_voxels() {
            let (run, g, ratio) = vsao::bench::time_against(&mut r, &frame, Method::Gtao, frames)?;
            report.gtao.push((g, ratio));
            run
        } else {
            vsao::bench::time_frames(&mut r, &frame, frames)?
        };
        let mae = match &report.reference {
            Some(rt) => Some(compare(&r.last_frame().read_ao()?, &rt.image, None)?.mae),
            None => None,
        };
        report.runs.push((run, mae));
        if a.counters && matches!(method, Method::Vsao | Method::VsaoFull) {
            r.tools().set_counters(true)?;
            r.render(&frame)?;
            let mut counters = r.tools().read_counters()?.expect("counters are on");
            if s.denoise > 0 {
                let (tiles, _) = r.last_frame().read_denoise_tiles()?;
                // vsao-full filters every pixel; vsao the tiles its upsampling flagged.
                counters.add_denoise_tiles(&if method == Method::Vsao { tiles } else { vec![1; tiles.len()] });
            }
            report.counters.push(counters);
            r.tools().set_counters(false)?;
        }
    }
    // The table goes to standard output, or to stderr when the JSON does (`--json -`).
    let table = report.table(view);
    if a.json.as_deref().is_some_and(image_io::is_stdout) {
        eprint!("{table}");
    } else {
        print!("{table}");
    }
    if let Some(p) = &a.json {
        write_json(p, &report.json(view))?;
    }
    Ok(())
}

/// What `bench` measured: a run a bin count, GTAO's interleaved runs beside the voxel methods'
/// with the frame pairs' ratios, and the reference's cost.
struct BenchReport {
    adapter: String,
    scene: String,
    triangles: usize,
    method: Method,
    base: Settings,
    band: f32,
    frames: u32,
    runs: Vec<(vsao::bench::BenchRun, Option<f64>)>,
    gtao: Vec<(vsao::bench::BenchRun, vsao::bench::Spread)>,
    reference: Option<vsao::bench::ReferenceTiming>,
    world_grid: Option<vsao::WorldGridStats>,
    /// With `--counters`, a run's occlusion counters.
    counters: Vec<vsao::counters::OcclusionCounters>,
}

/// Memory bandwidth the counters' estimate divides by: an NVIDIA H100 SXM's HBM3, 3.35 TB/s.
const ESTIMATE_BANDWIDTH: f64 = 3.35e12;

impl BenchReport {
    /// One row of the table: `label`, then a cell a run.
    fn row(t: &mut String, label: &str, cells: impl Iterator<Item = String>) {
        let _ = write!(t, "{label:<10}");
        for c in cells {
            let _ = write!(t, "{c:>26}");
        }
        let _ = writeln!(t);
    }

    /// The table: each stage's GPU time and wall-clock time a bin count, the frame's ratio to
    /// GTAO's, and the error against the reference.
    fn table(&self, view: &View) -> String {
        let (base, runs) = (&self.base, &self.runs);
        let mut t = String::new();
        let _ = writeln!(t, "adapter: {}", self.adapter);
        let _ = writeln!(t,
            "method: {}; scene: {} ({} triangles), {}x{}, {} samples, {}, denoise {}, radius {:.4}, guard band {:.0}%, {} voxelizer, {} estimator; {} frames, median [min-max] ms",
            self.method.name(), self.scene, self.triangles, view.width, view.height, base.samples, base.traversal_label(), base.denoise,
            base.radius, self.band * 100.0, base.voxelizer.name(), base.estimator.name(), self.frames
        );
        if let Some(w) = &self.world_grid {
            let _ = writeln!(
                t,
                "world grid: {}x{}x{} voxels of {}, {:.2} MiB, built in {:.1} ms ({} triangles; once, not per frame)",
                w.dims[0],
                w.dims[1],
                w.dims[2],
                w.voxel,
                w.bytes as f64 / (1 << 20) as f64,
                w.build_ms,
                w.triangles
            );
        }
        let cell = |s: vsao::bench::Spread| format!("{:.2} [{:.2}-{:.2}]", s.median, s.min, s.max);
        Self::row(&mut t, "stage", runs.iter().map(|(run, _)| format!("{} bins", run.settings.bins)));
        for st in Stage::ALL {
            Self::row(&mut t, st.name(), runs.iter().map(|(run, _)| cell(run.stage(st))));
        }
        Self::row(&mut t, "total", runs.iter().map(|(run, _)| cell(run.total)));
        // The CPU's view of the same frames: what a frame costs the caller end to end, and each
        // stage's share (stages are submitted one by one while timed).
        Self::row(&mut t, "wall", runs.iter().map(|(run, _)| cell(run.wall)));
        if !self.gtao.is_empty() {
            Self::row(&mut t, "/ gtao", self.gtao.iter().map(|(_, r)| format!("{:.2}x [{:.2}-{:.2}]", r.median, r.min, r.max)));
            Self::row(&mut t, "gtao wall", self.gtao.iter().map(|(g, _)| cell(g.wall)));
            let _ = writeln!(t, "(gtao's frames interleaved with vsao's; / gtao: the median of the frame pairs' ratios)");
        }
        let _ = writeln!(t, "wall-clock per stage on the CPU, ms (submitted and waited for one by one):");
        for st in Stage::ALL {
            Self::row(&mut t, st.name(), runs.iter().map(|(run, _)| cell(run.stage_wall(st))));
        }
        if !self.counters.is_empty() {
            let _ = writeln!(t, "work counters of the occlusion pass and the voxelization (one frame each, the same on any adapter):");
            let c = &self.counters;
            let per = |n: u64, d: u64| n as f64 / d.max(1) as f64;
            Self::row(&mut t, "points", c.iter().map(|c| c.points.to_string()));
            Self::row(
                &mut t,
                "words/pt",
                c.iter().map(|c| format!("{:.1} (p99 {})", c.words_per_point(), c.words_per_point_quantile(0.99))),
            );
            Self::row(&mut t, "cells/dir", c.iter().map(|c| format!("{:.2}", per(c.screen_cells, c.directions))));
            Self::row(
                &mut t,
                "world/dir",
                c.iter()
                    .map(|c| format!("{:.2} ({:.0}% handed)", per(c.world_voxels, c.directions), 100.0 * per(c.handed_off, c.directions))),
            );
            Self::row(
                &mut t,
                "near/dir",
                c.iter().map(|c| {
                    format!(
                        "{:.2} texels ({:.1}% blocked)",
                        per(c.near_field_texels, c.directions),
                        100.0 * per(c.near_field_blocked, c.directions)
                    )
                }),
            );
            Self::row(&mut t, "cut short", c.iter().map(|c| c.cut_short.to_string()));
            Self::row(&mut t, "MiB read", c.iter().map(|c| format!("{:.1}", c.bytes_read() as f64 / (1 << 20) as f64)));
            Self::row(&mut t, "vox frags", c.iter().map(|c| format!("{} ({} atomics)", c.voxel_fragments, c.voxel_atomics)));
            Self::row(&mut t, "est. µs", c.iter().map(|c| format!("{:.1}", c.bytes_read() as f64 / ESTIMATE_BANDWIDTH * 1e6)));
            let mib = |words: u64| 4.0 * words as f64 / (1 << 20) as f64;
            Self::row(
                &mut t,
                "resolve MiB",
                c.iter().map(|c| format!("{:.1} read, {:.1} written", mib(c.resolve_words_read), mib(c.resolve_words_written))),
            );
            Self::row(
                &mut t,
                "pyr. MiB",
                c.iter().map(|c| format!("{:.1} read, {:.1} written", mib(c.pyramid_words_read), mib(c.pyramid_words_written))),
            );
            Self::row(&mut t, "pyr. clear", c.iter().map(|c| format!("{:.1} MiB", mib(c.pyramid_words_cleared))));
            Self::row(
                &mut t,
                "denoised",
                c.iter().map(|c| {
                    format!(
                        "{} of {} tiles ({:.0}%)",
                        c.denoise_tiles_filtered,
                        c.denoise_tiles,
                        100.0 * per(c.denoise_tiles_filtered, c.denoise_tiles)
                    )
                }),
            );
            let g = base.gtao;
            let taps = 2 * g.slices * g.steps;
            let pixels = (view.width * view.height) as f64;
            let _ = writeln!(
                t,
                "(est. µs: the voxel words read at {:.2} TB/s, an H100's memory bandwidth, an estimate that ignores caches; gtao reads {taps} depth taps a pixel (2 × {} slices × {} steps, from its constants), {:.1} MiB of 4-byte depths, est. {:.1} µs)",
                ESTIMATE_BANDWIDTH / 1e12,
                g.slices,
                g.steps,
                4.0 * taps as f64 * pixels / (1 << 20) as f64,
                4.0 * taps as f64 * pixels / ESTIMATE_BANDWIDTH * 1e6
            );
        }
        if let Some(rt) = &self.reference {
            Self::row(&mut t, "mae", runs.iter().map(|(_, mae)| format!("{:.4}", mae.unwrap_or(f64::NAN))));
            let speedups: Vec<String> =
                runs.iter().map(|(run, _)| format!("{:.1}x at {} bins", rt.total_ms() / run.total.median, run.settings.bins)).collect();
            let _ = writeln!(
                t,
                "reference: {:.1} ms on the CPU ({:.1} BVH + {:.1} trace, {:.2} Mrays/s, {} threads); speedup over it: {}",
                rt.total_ms(),
                rt.build_ms,
                rt.trace_ms,
                rt.mrays_per_s(),
                rayon::current_num_threads(),
                speedups.join(", ")
            );
        }
        t
    }

    /// The same as JSON.
    fn json(&self, view: &View) -> serde_json::Value {
        let base = &self.base;
        let by_stage = |v: &[(Stage, vsao::bench::Spread)], f: &dyn Fn(&vsao::bench::Spread) -> serde_json::Value| {
            v.iter().map(|(n, s)| (n.name().to_string(), f(s))).collect::<serde_json::Map<String, serde_json::Value>>()
        };
        let mut runs: Vec<_> = self
            .runs
            .iter()
            .map(|(run, mae)| {
                let mut j = json!({"bins": run.settings.bins, "stages_ms": by_stage(&run.stages, &|s| json!(s.median)),
                                   "stages_min_max_ms": by_stage(&run.stages, &|s| json!([s.min, s.max])), "total_ms": run.total.median,
                                   "wall_ms": run.wall.median, "stages_wall_ms": by_stage(&run.stages_wall, &|s| json!(s.median))});
                if let Some(m) = mae {
                    j["mae_vs_reference"] = json!(m);
                }
                j
            })
            .collect();
        for (run, (g, ratio)) in runs.iter_mut().zip(&self.gtao) {
            run["gtao_wall_ms"] = json!(g.wall.median);
            run["wall_ratio_to_gtao"] = json!(ratio.median);
            run["wall_ratio_to_gtao_min_max"] = json!([ratio.min, ratio.max]);
        }
        let mut j = json!({"adapter": self.adapter, "method": self.method.name(), "scene": self.scene, "width": view.width, "height": view.height,
                           "samples": base.samples, "traversal": base.traversal.name(), "steps": base.steps, "denoise": base.denoise,
                           "guard_band": self.band, "radius": base.radius, "voxelizer": base.voxelizer.name(),
                           "frames": self.frames, "runs": runs});
        if !self.counters.is_empty() {
            let g = base.gtao;
            j["counters"] = json!(self
                .counters
                .iter()
                .zip(&self.runs)
                .map(|(c, (run, _))| json!({
                    "bins": run.settings.bins,
                    "points": c.points,
                    "directions": c.directions,
                    "screen_words": c.screen_words,
                    "screen_cells": c.screen_cells,
                    "world_voxels": c.world_voxels,
                    "world_words": c.world_words,
                    "cut_short": c.cut_short,
                    "handed_off": c.handed_off,
                    "near_field_texels": c.near_field_texels,
                    "near_field_blocked": c.near_field_blocked,
                    "words_per_point_mean": c.words_per_point(),
                    "words_per_point_p99": c.words_per_point_quantile(0.99),
                    "bytes_read": c.bytes_read(),
                    "voxel_fragments": c.voxel_fragments,
                    "voxel_atomics": c.voxel_atomics,
                    "resolve_words_read": c.resolve_words_read,
                    "resolve_words_written": c.resolve_words_written,
                    "estimate_us_at_3_35_tb_s": c.bytes_read() as f64 / ESTIMATE_BANDWIDTH * 1e6,
                    "pyramid_words_read": c.pyramid_words_read,
                    "pyramid_words_written": c.pyramid_words_written,
                    "pyramid_words_cleared": c.pyramid_words_cleared,
                    "denoise_tiles": c.denoise_tiles,
                    "denoise_tiles_filtered": c.denoise_tiles_filtered,
                }))
                .collect::<Vec<_>>());
            j["gtao_depth_taps_per_pixel"] = json!(2 * g.slices * g.steps);
        }
        if let Some(w) = &self.world_grid {
            j["world_grid"] = json!({"dims": w.dims, "voxel": w.voxel, "bytes": w.bytes, "triangles": w.triangles, "build_ms": w.build_ms});
        }
        if let Some(rt) = &self.reference {
            j["reference_ms"] = json!(rt.total_ms());
            j["reference_spp"] = json!(base.samples);
            j["reference_threads"] = json!(rayon::current_num_threads());
        }
        j
    }
}

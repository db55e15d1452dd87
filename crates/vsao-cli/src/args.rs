//! Command-line flags. The names are part of the interface: scripts rely on them.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use vsao::settings::{DepthRange, Estimator, Preset, Traversal, Voxelizer};
use vsao::Method;

#[derive(Parser)]
#[command(name = "vsao", version, about = "Voxel-Space Ambient Occlusion (Penmatsa & Wyman 2012) on the GPU")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Print the adapter, its backend, and the features and limits vsao uses; with a scene, what
    /// the scene holds and how it will be voxelized (closed and open components).
    Info {
        /// A built-in scene or a .obj, .ply, .gltf or .glb file.
        scene: Option<String>,
    },
    /// Render AO of a scene to a 16-bit grey+alpha PNG.
    Render(RenderArgs),
    /// Write the raw voxel grid of a scene.
    Voxelize(VoxelizeArgs),
    /// Write the scene as `render` sees it (its floor and instances included) to an OBJ, with the
    /// camera and the default radius as JSON: for other renderers (scripts/cycles-reference.sh).
    Export(ExportArgs),
    /// Ray-trace reference AO on the CPU, aligned pixel for pixel with `render`.
    Reference(ReferenceArgs),
    /// Compare two AO images: mae, rmse, psnr, ssim, bias, outliers (share off by > 0.25), p99 and
    /// FLIP; with --depth, halo_mae and halo_bias.
    Compare(CompareArgs),
    /// Time the stages on the GPU over several frames and bin counts.
    Bench(BenchArgs),
    /// Open a window on the scene: move the camera, turn the knobs, compare methods side by side.
    #[cfg(feature = "viewer")]
    View(ViewArgs),
}

/// What to look at and from where.
#[derive(Args, Clone)]
pub struct SceneArgs {
    /// A .obj/.ply/.gltf/.glb file or a built-in scene (default, sphere, box, torus, wall, plane,
    /// fins, and the open-geometry scenes room, open-box, overlap, flipped-floor).
    #[arg(default_value = "default")]
    pub scene: String,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1024x1024", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Add a closed floor slab just under the scene.
    #[arg(long)]
    pub floor: bool,
    /// Camera position, x,y,z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub eye: Option<[f32; 3]>,
    /// Point the camera looks at, x,y,z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub target: Option<[f32; 3]>,
    /// Camera up vector, x,y,z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub up: Option<[f32; 3]>,
    /// Vertical field of view, degrees.
    #[arg(long, allow_hyphen_values = true)]
    pub fov: Option<f32>,
    /// Near and far clip distances (default: the scene file's camera, else fitted to the scene).
    #[arg(long)]
    pub near: Option<f32>,
    #[arg(long)]
    pub far: Option<f32>,
}

/// The AO settings shared by render and bench.
#[derive(Args, Clone)]
pub struct AoArgs {
    /// Start from a preset: low, medium, high (the default: 512 bins, 12 directions traversed
    /// exactly, binary visibility, 2 denoise passes), ultra, or paper (the paper's 512 bins,
    /// 36 × 2 point steps, area estimator, no denoiser).
    #[arg(long, value_enum, default_value_t = Preset::High)]
    pub preset: Preset,
    /// Depth bins per pixel: a multiple of 32 in [32, 1024] (bench: a comma-separated list,
    /// default 512,384,256,128).
    #[arg(long, value_delimiter = ',')]
    pub bins: Vec<u32>,
    /// Hemisphere directions per pixel.
    #[arg(long)]
    pub samples: Option<u32>,
    /// How a direction is tested: exact (the whole segment to the radius, through every voxel
    /// column it crosses; the default) or steps (the paper's point stepping: --steps points).
    #[arg(long, value_enum)]
    pub traversal: Option<Traversal>,
    /// Points along each direction with --traversal steps (the exact traversal does not step).
    #[arg(long)]
    pub steps: Option<u32>,
    /// AO radius in world units (default: 8% of the scene's bounding-box diagonal).
    #[arg(long, allow_hyphen_values = true)]
    pub radius: Option<f32>,
    /// How a blocked direction counts: visibility (1, the default) or area (eq. 8's face
    /// weights, the paper's).
    #[arg(long, value_enum)]
    pub estimator: Option<Estimator>,
    /// Where the bins go: view (the depths the view sees, widened by the radius; the default
    /// except in --preset paper), scene (the scene's depth range; "fit" is the same) or camera
    /// (near to far).
    #[arg(long, value_enum)]
    pub depth_range: Option<DepthRange>,
    /// Voxelization variant: parity (the default: one flip per fragment, then a resolve pass) or mask (each fragment flips every bin behind it); the same grid either way
    #[arg(long, value_enum)]
    pub voxelizer: Option<Voxelizer>,
    /// Seed of the per-pixel sample pattern.
    #[arg(long)]
    pub seed: Option<u32>,
    /// Multiresolution levels for method vsao, [1, 8].
    #[arg(long)]
    pub levels: Option<u32>,
    /// Concave curvature (times the radius) above which vsao refines, [0, 1].
    #[arg(long, allow_hyphen_values = true)]
    pub curvature_threshold: Option<f32>,
    /// Relative depth jump above which vsao refines, [0, 1].
    #[arg(long, allow_hyphen_values = true)]
    pub depth_threshold: Option<f32>,
    /// For method vsao: also refine at normal edges and upsample only within a surface (true,
    /// the default but in --preset paper), or as the paper (false).
    #[arg(long)]
    pub surface_aware: Option<bool>,
    /// Passes of the edge-aware denoiser over the AO of any method, [0, 4]; 0 is off.
    #[arg(long)]
    pub denoise: Option<u32>,
    /// Guard band: the G-buffer and the voxelization cover a frustum wider than the image by this
    /// fraction of its size on each side, [0, 0.5], so that geometry just off screen still
    /// occludes. The image keeps its size; AO is computed only for it (and the pixels around it
    /// that the denoiser reads). `auto` (the default but in --preset paper): the band that holds
    /// the radius's reach from the nearest geometry, 10% to 35%, narrowed to what the adapter holds.
    #[arg(long)]
    pub guard_band: Option<String>,
    /// For vsao with the exact traversal: continue each direction that leaves the screen's voxels
    /// (out of the frustum, past the far bin, towards the camera) in a world-space occupancy grid
    /// of the whole scene, so that occluders out of view occlude (on, the default but in --preset
    /// paper), or count it open (off).
    #[arg(long, value_parser = parse_on_off)]
    pub world_grid: Option<bool>,
    /// For vsao with the exact traversal: first test each direction against the G-buffer's depths
    /// over its first pixels on screen, so that surfaces nearer the shaded one than the grid
    /// resolves (a step lower than a bin, a rim) occlude (on, the default but in --preset paper),
    /// or leave them to the voxels (off).
    #[arg(long, value_parser = parse_on_off)]
    pub near_field: Option<bool>,
    /// The world grid's voxel edge in scene units, or `auto` (the default): a power of two near
    /// R/64, within 32 MiB.
    #[arg(long)]
    pub world_voxel: Option<String>,
    /// How thick a surface is taken to be, in scene units along the view axis (> 0). vsao: the
    /// solid shell voxelized behind each surface of a sheet (an open mesh that bounds no volume: a
    /// plane, a lidless box). vbao: how far behind each depth sample occludes (default R/4).
    /// vsao's default: 2 bins, one point step or the surface's depth change to the next pixel,
    /// whichever is most; closed meshes, and open ones with few holes, are solid whatever this is.
    #[arg(long)]
    pub thickness: Option<f32>,
    /// AO method: vsao (multiresolution, the default), vsao-full (every pixel), or the screen-space
    /// baselines ssao, gtao, vbao (visibility bitmask) and vbao-2layer (the bitmask over a second
    /// depth layer, the nearest surface --thickness behind the first); same G-buffer and radius;
    /// no voxels.
    #[arg(long, value_enum, default_value_t = Method::Vsao)]
    pub method: Method,
}

#[derive(Args)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub ao: AoArgs,
    /// Output PNG (16-bit grey = visibility, alpha = coverage).
    #[arg(short, long, default_value = "ao.png")]
    pub output: PathBuf,
    /// Also write the AO as float EXR (channels Y, A).
    #[arg(long)]
    pub exr: Option<PathBuf>,
    /// Also write the view depth as float EXR, for `compare --depth`.
    #[arg(long)]
    pub depth_out: Option<PathBuf>,
    /// Also write a shaded image with the AO applied (8-bit RGB): a grey Lambertian surface lit by
    /// an ambient term times AO and a light from the upper left of the camera.
    #[arg(long)]
    pub shaded: Option<PathBuf>,
    /// Write settings, adapter and per-stage GPU timings as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Write debug images (normals, depth, voxel count and slice; for vsao curvature,
    /// discontinuity and the level each pixel's AO was computed at) into this folder.
    #[arg(long)]
    pub debug: Option<PathBuf>,
    /// Bin shown by the debug voxel slice (default: the middle bin).
    #[arg(long)]
    pub debug_slice: Option<u32>,
}

#[derive(Args)]
pub struct ViewArgs {
    /// The scene and the camera, as `render` frames them; --size is the size the AO is rendered
    /// at (the window shows it scaled).
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub ao: AoArgs,
    /// Frames averaged while the view is still, each with new sample offsets, [1, 256].
    #[arg(long, default_value_t = 16)]
    pub accumulate: u32,
    /// Start with a split view against this method (left: --method, right: this); a voxel
    /// method takes `:steps` for the paper's point stepping (vsao:steps). `reference`: the
    /// ray-traced reference of the view, traced on the CPU with a progress bar, a still.
    #[arg(long)]
    pub wipe: Option<String>,
    /// Rays a pixel of the viewer's reference, [1, 65536] (default 128).
    #[arg(long)]
    pub reference_spp: Option<u32>,
    /// What the image shows: shaded (with the AO), ao, normals, depth, voxel-count, voxel-slice,
    /// curvature, discontinuity, refinement or world-grid.
    #[arg(long, default_value = "shaded")]
    pub show: String,
    /// Where Ctrl+S (and the save button) writes the AO image, as `render` writes it (default:
    /// vsao-view-N.png in the working folder).
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// With --screenshot: write it as soon as the first view's frames are averaged, then close.
    #[arg(long, requires = "screenshot")]
    pub exit_after_screenshot: bool,
    /// Each frame, write the window rectangles of named widgets and the viewer's state to this
    /// file (for scripts that drive the window).
    #[arg(long, hide = true)]
    pub widget_map: Option<PathBuf>,
}

#[derive(Args)]
pub struct VoxelizeArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Depth bins per pixel: a multiple of 32 in [32, 1024].
    #[arg(long, default_value_t = 512)]
    pub bins: u32,
    /// Where the bins go: view (the default), scene (or fit) or camera.
    #[arg(long, value_enum)]
    pub depth_range: Option<DepthRange>,
    /// Voxelization variant: parity (the default) or mask; the same grid either way.
    #[arg(long, value_enum)]
    pub voxelizer: Option<Voxelizer>,
    /// Raw grid: little-endian u32, word (y·W + x)·(bins/32) + w, bit b of word w = bin 32w + b.
    #[arg(short, long)]
    pub output: PathBuf,
    /// JSON with width, height, bins, near, far.
    #[arg(long)]
    pub meta: Option<PathBuf>,
}

#[derive(Args)]
pub struct ExportArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// The OBJ: positions, normals and triangles, in the scene's own coordinates.
    #[arg(short, long)]
    pub output: PathBuf,
    /// The view as JSON: eye, target, up, fov_y_deg, near, far, width, height, and the default
    /// radius and the bounds' diagonal.
    #[arg(long)]
    pub camera: Option<PathBuf>,
}

#[derive(Args)]
pub struct ReferenceArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Rays per pixel.
    #[arg(long, default_value_t = 36)]
    pub spp: u32,
    /// AO radius in world units (default: as `render`).
    #[arg(long, allow_hyphen_values = true)]
    pub radius: Option<f32>,
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    #[arg(short, long, default_value = "reference.png")]
    pub output: PathBuf,
    #[arg(long)]
    pub exr: Option<PathBuf>,
    #[arg(long)]
    pub depth_out: Option<PathBuf>,
}

#[derive(Args)]
pub struct CompareArgs {
    pub a: PathBuf,
    /// The reference.
    pub b: PathBuf,
    /// Also write the metrics as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write a colour-mapped |A − B| image with a legend.
    #[arg(long)]
    pub heatmap: Option<PathBuf>,
    /// |A − B| at the top of the heatmap's colour scale.
    #[arg(long, default_value_t = 0.25)]
    pub heatmap_scale: f32,
    /// Write FLIP's error map (grey: 0 black to 1 white) as an 8-bit PNG.
    #[arg(long)]
    pub flip_map: Option<PathBuf>,
    /// View depth (EXR from `--depth-out`), for halo_mae and halo_bias: the far side of each depth
    /// edge out to the AO radius projected at its depth; needs --radius and --fov.
    #[arg(long, requires_all = ["radius", "fov"])]
    pub depth: Option<PathBuf>,
    /// With --depth: the AO radius the images were rendered with (world units).
    #[arg(long, requires = "depth", allow_hyphen_values = true)]
    pub radius: Option<f32>,
    /// With --depth: the camera's vertical field of view, degrees.
    #[arg(long, requires = "depth", allow_hyphen_values = true)]
    pub fov: Option<f32>,
}

#[derive(Args)]
pub struct BenchArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub ao: AoArgs,
    /// Timed frames per bin count, after 2 warm-up frames.
    #[arg(long, default_value_t = 10)]
    pub frames: u32,
    /// Also time the CPU reference at the same samples per pixel, report the speedup and each
    /// bin count's MAE against it.
    #[arg(long)]
    pub reference: bool,
    /// Also count the occlusion pass's work in one more frame a bin count (voxel words read,
    /// cells and world voxels visited: the same on any adapter) and estimate the frame's
    /// occlusion at a GPU's memory bandwidth.
    #[arg(long)]
    pub counters: bool,
    /// Write the results as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("'{s}' is not WIDTHxHEIGHT"))?;
    let p = |v: &str| v.trim().parse::<u32>().map_err(|_| format!("'{s}' is not WIDTHxHEIGHT"));
    Ok((p(w)?, p(h)?))
}

fn parse_vec3(s: &str) -> Result<[f32; 3], String> {
    let v: Vec<f32> = s.split(',').map(|c| c.trim().parse::<f32>()).collect::<Result<_, _>>().map_err(|_| format!("'{s}' is not x,y,z"))?;
    let v: [f32; 3] = v.try_into().map_err(|_| format!("'{s}' is not x,y,z"))?;
    if v.iter().any(|c| !c.is_finite()) {
        return Err(format!("'{s}' has a non-finite component"));
    }
    Ok(v)
}

/// `on` or `off` (also `true` or `false`).
fn parse_on_off(s: &str) -> Result<bool, String> {
    match s {
        "on" | "true" => Ok(true),
        "off" | "false" => Ok(false),
        _ => Err(format!("{s}: expected on or off")),
    }
}

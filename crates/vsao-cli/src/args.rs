//! Command-line flags. The names are part of the interface: scripts rely on them.

use std::path::PathBuf;

use clap::builder::{PossibleValue, PossibleValuesParser};
use clap::error::ErrorKind;
use clap::{Arg, ArgMatches, Args, FromArgMatches, Parser, Subcommand};
use vsao::settings::{DepthRange, Kind, Preset, Setting, Voxelizer, SETTINGS};
use vsao::{Method, Settings};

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
    /// Compare two AO images: mae, rmse, psnr, ssim, bias, outliers (share off by > 0.25), p99,
    /// FLIP and lowfreq (mean |A − B| blurred, σ = height/64); with --depth, halo_mae and halo_bias,
    /// and the error's breakdown by where it lies (--breakdown).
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
    /// Near and far clip distances (default: the scene file's camera's, narrowed to the depths the
    /// scene spans where they reach past them; else fitted to the scene).
    #[arg(long)]
    pub near: Option<f32>,
    #[arg(long)]
    pub far: Option<f32>,
}

/// The AO settings shared by render, view and bench: the method, the preset, and a flag for each
/// setting of [`vsao::settings::SETTINGS`], made from the table.
#[derive(Clone)]
pub struct AoArgs {
    pub method: Method,
    pub preset: Preset,
    /// Whether `--preset` was given (else `preset` is the command's default).
    pub preset_given: bool,
    /// Each setting given, with its values as written (a list only for bench's `--bins`), in the
    /// table's order.
    pub given: Vec<(&'static Setting, Vec<String>)>,
}

impl AoArgs {
    /// The values given for `name`, if its flag was given.
    pub fn values(&self, name: &str) -> Option<&[String]> {
        self.given.iter().find(|(s, _)| s.name() == name).map(|(_, v)| &v[..])
    }
}

/// A flag's help: the table's line, what it accepts, its default and the methods it applies to.
fn setting_help(entry: &Setting) -> String {
    let default = match entry.name() {
        // The radius's default is the scene's: its line says so.
        "radius" => String::new(),
        _ => format!("; default {} (--preset high)", entry.get(&Settings::default())),
    };
    let expected = entry.expected();
    let (first, rest) = expected.split_at(1);
    format!("{}. {}{rest}{default}; for {}", entry.help, first.to_uppercase(), entry.applies.label())
}

/// A parser for one of `names`, listing them in the help as clap lists an enum's.
fn choice_parser(names: &'static [&'static str], aliases: &'static [(&'static str, &'static str)]) -> PossibleValuesParser {
    PossibleValuesParser::new(names.iter().map(|n| {
        let aliases = aliases.iter().filter(|(_, to)| to == n).map(|(a, _)| *a);
        PossibleValue::new(*n).aliases(aliases)
    }))
}

impl Args for AoArgs {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        let cmd = cmd
            .arg(
                Arg::new("method")
                    .long("method")
                    .value_name("METHOD")
                    .default_value("vsao")
                    .value_parser(choice_parser(Method::NAMES, Method::ALIASES))
                    .help(
                        "AO method: vsao (multiresolution, the default), vsao-full (every pixel), or the screen-space \
                         baselines ssao, gtao, vbao (visibility bitmask) and vbao-2layer (the bitmask over a second depth \
                         layer, the nearest surface --thickness behind the first); same G-buffer and radius; no voxels",
                    ),
            )
            .arg(
                Arg::new("preset")
                    .long("preset")
                    .value_name("PRESET")
                    .default_value("high")
                    .value_parser(choice_parser(Preset::NAMES, Preset::ALIASES))
                    .help(
                        "Start from a preset: low, medium, high (the default: 512 bins, 12 directions traversed exactly, \
                         binary visibility, 2 denoise passes), ultra, paper (the paper's 512 bins, 36 × 2 point steps, \
                         area estimator, no denoiser), or temporal (high with 4 directions a frame and a history of 8 \
                         frames, for frames of a sequence: the default with --temporal)",
                    ),
            );
        SETTINGS.iter().fold(cmd, |cmd, entry| {
            let arg = Arg::new(entry.name())
                .long(entry.flag())
                .value_name(entry.name().to_uppercase())
                .help(setting_help(entry))
                .allow_hyphen_values(true);
            let arg = match entry.kind {
                Kind::Choice { names, aliases } => arg.value_parser(choice_parser(names, aliases)),
                _ => arg.value_parser(move |text: &str| {
                    entry.parse(text).map(|_| text.to_string()).map_err(|_| format!("expected {}", entry.expected()))
                }),
            };
            // Bench times a list of bin counts.
            let arg = if entry.name() == "bins" { arg.value_delimiter(',') } else { arg };
            cmd.arg(arg)
        })
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

impl FromArgMatches for AoArgs {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let choice = |id: &str| m.get_one::<String>(id).cloned().unwrap_or_default();
        let method = Method::parse(&choice("method")).map_err(|e| clap::Error::raw(ErrorKind::InvalidValue, e))?;
        let preset = Preset::parse(&choice("preset")).map_err(|e| clap::Error::raw(ErrorKind::InvalidValue, e))?;
        let given = SETTINGS.iter().filter_map(|entry| m.get_many::<String>(entry.name()).map(|v| (entry, v.cloned().collect()))).collect();
        let preset_given = m.value_source("preset") == Some(clap::parser::ValueSource::CommandLine);
        Ok(AoArgs { method, preset, preset_given, given })
    }

    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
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
    /// Render frames 0 … N−1 of a sequence, each blended into the history of the frames before
    /// it, and write the last (with the temporal preset unless --preset is given).
    #[arg(long, value_name = "N")]
    pub temporal: Option<u32>,
    /// With --temporal: turn the camera DEG degrees in all about the up axis through the target,
    /// frame i by DEG·i/(N−1), counter-clockwise seen from +up; 0 keeps it still.
    #[arg(long, value_name = "DEG", requires = "temporal", allow_hyphen_values = true)]
    pub orbit: Option<f32>,
    /// With --temporal: also write each frame as DIR/frame_000.png, DIR/frame_001.png, ….
    #[arg(long, value_name = "DIR", requires = "temporal")]
    pub sequence: Option<PathBuf>,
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
    #[arg(long, value_parser = choice_parser(DepthRange::NAMES, DepthRange::ALIASES))]
    pub depth_range: Option<String>,
    /// Voxelization variant: parity (the default) or mask; the same grid either way.
    #[arg(long, value_parser = choice_parser(Voxelizer::NAMES, Voxelizer::ALIASES))]
    pub voxelizer: Option<String>,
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
    /// |A − B| at the top of the heatmap's colour scale, and at the ends of the signed map's.
    #[arg(long, default_value_t = 0.25)]
    pub heatmap_scale: f32,
    /// Write the signed error A − B: red where A is darker, blue where lighter, white where they
    /// agree, with a legend from −scale to +scale.
    #[arg(long)]
    pub signed_map: Option<PathBuf>,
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
    /// With --depth: write the MAE and bias split by distance to a depth edge, the edge's side,
    /// the width of thin parts and gaps, the reference's AO and the view depth, as a Markdown
    /// table (- for standard output); the JSON carries it as `breakdown`.
    #[arg(long, requires = "depth")]
    pub breakdown: Option<PathBuf>,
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
    /// Time frames of a sequence with the history on (the temporal preset unless --preset is
    /// given): the first N frames warm the history untimed, and the camera turns 0.5° a frame
    /// about the target, so that every pixel is reprojected; GTAO's frames, interleaved, are still
    /// images of the same cameras.
    #[arg(long, value_name = "N")]
    pub temporal: Option<u32>,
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

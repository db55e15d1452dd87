//! Images of a rendered frame's intermediate stages, as `vsao render --debug` writes them and
//! `vsao view` shows them, and the shaded view with the AO applied. Each is read back from the
//! last frame's GPU targets and cropped to the requested image (the guard band left out).

use glam::Vec3;

use crate::error::{Error, Param, Result};
use crate::image_io::AoImage;
use crate::multires::{COVERED, MARKED};
use crate::render::Renderer;

/// An 8-bit RGB image, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbImage {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

/// Which stage's image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DebugImage {
    /// View-space normals, `0.5 · n + 0.5` as RGB; black on background.
    Normals,
    /// View depth over the frame's bin range, nearer brighter; black on background.
    Depth,
    /// Occupied bins of each column, 4 × count / bins as grey (a quarter of the bins is white).
    VoxelCount,
    /// One bin of every column: white where occupied.
    VoxelSlice(u32),
    /// Concave curvature (times the radius) at the finest level (method `vsao`).
    Curvature,
    /// Relative depth discontinuity, × 10 (method `vsao`).
    Discontinuity,
    /// The level each pixel's AO was computed at: level 0 white, each coarser level darker, red
    /// where none was (a bug), dark blue on background (method `vsao`).
    Refinement,
    /// Whether the world grid holds what each pixel shows: white where a voxel holding the pixel's
    /// surface point (on its box or in it) is set, grey where only a neighbouring voxel is (the
    /// point lies within a voxel of the grid's surface), red where neither is (the grid lacks that
    /// surface: a draw left out of it); black on background (a frame with the world grid).
    WorldGrid,
    /// The frames each pixel's AO averages (a frame with a history, `Settings::history`): red
    /// where the frame took no history and counts as one frame and the top-up's (a disocclusion),
    /// orange where it took the history of the texels around (a disocclusion on a surface they
    /// saw), grey from dark (2 frames) to white (the history's longest, 64), where a frame that
    /// starts a history counts its directions over a frame's (3 for 12 of 4); black on
    /// background.
    History,
}

impl DebugImage {
    /// The file name `vsao render --debug` gives the image.
    pub fn file_name(&self) -> String {
        match self {
            DebugImage::Normals => "normals.png".into(),
            DebugImage::Depth => "depth.png".into(),
            DebugImage::VoxelCount => "voxel_count.png".into(),
            DebugImage::VoxelSlice(k) => format!("voxel_slice_{k}.png"),
            DebugImage::Curvature => "curvature.png".into(),
            DebugImage::Discontinuity => "discontinuity.png".into(),
            DebugImage::Refinement => "refinement.png".into(),
            DebugImage::WorldGrid => "world_grid.png".into(),
            DebugImage::History => "history.png".into(),
        }
    }

    /// Whether the image reads the voxel grid (methods `vsao` and `vsao-full`).
    pub fn needs_voxels(&self) -> bool {
        matches!(self, DebugImage::VoxelCount | DebugImage::VoxelSlice(_))
    }

    /// Whether the image reads the multiresolution buffer (method `vsao`).
    pub fn needs_multires(&self) -> bool {
        matches!(self, DebugImage::Curvature | DebugImage::Discontinuity | DebugImage::Refinement)
    }
}

fn grey(v: f32) -> [u8; 3] {
    [(v.clamp(0.0, 1.0) * 255.0).round() as u8; 3]
}

/// The last frame's image of `which`. Voxel images need a frame of a voxel method, multiresolution
/// images one of method `vsao`; a bin outside the grid is refused by name.
pub fn debug_image(r: &Renderer, which: DebugImage) -> Result<RgbImage> {
    Ok(debug_images(r, &[which])?.remove(0))
}

/// The last frame's images of each of `which`, in order, each read-back done once for all of
/// them (the voxel grid is the largest: `bins / 8` bytes a pixel).
pub fn debug_images(r: &Renderer, which: &[DebugImage]) -> Result<Vec<RgbImage>> {
    let last = r.last_frame();
    let depth = last.read_depth()?;
    let (w, h) = (depth.width, depth.height);
    let pixels = (w * h) as usize;
    let normals = if which.contains(&DebugImage::Normals) { Some(last.read_normals()?) } else { None };
    let grid = if which.iter().any(DebugImage::needs_voxels) { Some(last.read_voxels()?.0) } else { None };
    let multires = if which.iter().any(DebugImage::needs_multires) { Some(last.read_multires()?) } else { None };
    let world = if which.contains(&DebugImage::WorldGrid) {
        Some(last.read_world_grid()?.ok_or_else(|| {
            Error::Setting("the world grid's image needs a frame that used the world grid (vsao or vsao-full, --world-grid on)".into())
        })?)
    } else {
        None
    };
    let history = if which.contains(&DebugImage::History) {
        Some(
            last.read_history_frames()?
                .ok_or_else(|| Error::Setting("the history's image needs a frame with a history (--history above 0)".into()))?,
        )
    } else {
        None
    };
    let mut images = Vec::with_capacity(which.len());
    for &one in which {
        let mut rgb = Vec::with_capacity(pixels * 3);
        match one {
            DebugImage::Normals => {
                for (n, &c) in normals.as_ref().expect("read above").iter().zip(&depth.covered) {
                    rgb.extend(if c { [n.x, n.y, n.z].map(|c| ((c * 0.5 + 0.5) * 255.0).round() as u8) } else { [0; 3] });
                }
            }
            DebugImage::Depth => {
                let range = last.bin_range()?;
                for (&d, &c) in depth.value.iter().zip(&depth.covered) {
                    rgb.extend(if c { grey(1.0 - (d - range.near) / (range.far - range.near)) } else { [0; 3] });
                }
            }
            DebugImage::VoxelCount | DebugImage::VoxelSlice(_) => {
                let grid = grid.as_ref().expect("read above");
                let words = grid.len() / pixels.max(1);
                let bins = (words * 32) as u32;
                if let DebugImage::VoxelSlice(k) = one {
                    if k >= bins {
                        return Err(Error::invalid(Param::DebugSlice, format!("{k} is outside [0, {bins})")));
                    }
                }
                for column in grid.chunks_exact(words) {
                    rgb.extend(match one {
                        DebugImage::VoxelSlice(k) => grey((column[(k / 32) as usize] >> (k % 32) & 1) as f32),
                        _ => grey(column.iter().map(|w| w.count_ones()).sum::<u32>() as f32 / bins as f32 * 4.0),
                    });
                }
            }
            DebugImage::WorldGrid => {
                let (layout, grid_from_view, words) = world.as_ref().expect("read above");
                for y in 0..h {
                    for x in 0..w {
                        let i = (y * w + x) as usize;
                        if !depth.covered[i] {
                            rgb.extend([0; 3]);
                            continue;
                        }
                        let g = grid_from_view.transform_point3(last.position_vs(x, y, depth.value[i])?);
                        let set = |v: Vec3, dx: i32, dy: i32, dz: i32| {
                            let v = [v.x.floor() as i32 + dx, v.y.floor() as i32 + dy, v.z.floor() as i32 + dz];
                            v.iter().zip(layout.dims).all(|(&c, d)| c >= 0 && c < d as i32)
                                && layout.get(words, v[0] as u32, v[1] as u32, v[2] as u32)
                        };
                        // The voxels within 1/20 of a voxel of the point: a surface on a voxel
                        // boundary lies in the voxel on one side, and its points reconstructed
                        // from depth on either, by their rounding.
                        let corners =
                            (0..8).map(|k| g + (Vec3::new((k & 1) as f32, (k >> 1 & 1) as f32, (k >> 2) as f32) * 2.0 - 1.0) * 0.05);
                        let held = corners.clone().any(|c| set(c, 0, 0, 0));
                        let near = (-1..=1).any(|dz| (-1..=1).any(|dy| (-1..=1).any(|dx| set(g, dx, dy, dz))));
                        rgb.extend(if held {
                            [255; 3]
                        } else if near {
                            [128; 3]
                        } else {
                            [255, 0, 0]
                        });
                    }
                }
            }
            DebugImage::History => {
                let longest = crate::shader::FRAME_CYCLE as f32;
                let restarted = last.restarted_frames()?.expect("a history, read above");
                for (&n, &c) in history.as_ref().expect("read above").iter().zip(&depth.covered) {
                    rgb.extend(match n {
                        _ if !c => [0; 3],
                        n if n <= 1.0 || (n - restarted).abs() < 0.01 => [255, 0, 0],
                        // Filled from the texels around its bilinear four (temporal.wgsl,
                        // `surrounding`) on this frame: the fill's frames and the restarted
                        // count (which a bilinear blend of mixed counts can also give).
                        n if (n - crate::shader::TEMPORAL_FILL_FRAMES - restarted).abs() < 0.01 => [255, 160, 0],
                        n => grey(0.25 + 0.75 * (n - 2.0) / (longest - 2.0)),
                    });
                }
            }
            DebugImage::Curvature | DebugImage::Discontinuity | DebugImage::Refinement => {
                let (layout, texels) = multires.as_ref().expect("read above");
                let levels = layout.levels();
                let (ox, oy) = last.output_origin();
                for y in oy..oy + h {
                    for x in ox..ox + w {
                        let t = texels[layout.index(0, x, y)];
                        rgb.extend(match one {
                            DebugImage::Curvature => grey(t[0]),
                            DebugImage::Discontinuity => grey(t[1] * 10.0),
                            _ => {
                                let computed_at = (0..levels).find(|&l| texels[layout.index(l, x >> l, y >> l)][3] as u32 & MARKED != 0);
                                match computed_at {
                                    _ if t[3] as u32 & COVERED == 0 => [0, 0, 64],
                                    Some(l) => grey(1.0 - l as f32 / levels as f32),
                                    None => [255, 0, 0],
                                }
                            }
                        });
                    }
                }
            }
        }
        images.push(RgbImage { width: w, height: h, rgb });
    }
    Ok(images)
}

/// Ambient share of the shaded view's lighting; the rest is the key light.
pub const SHADE_AMBIENT: f32 = 0.45;
/// Grey albedo of the shaded view.
pub const SHADE_ALBEDO: f32 = 0.85;
/// The shaded view's key light, in view space: from the upper left of the camera (normalized by
/// [`shade_light`]).
const SHADE_LIGHT: Vec3 = Vec3::new(-0.4, 0.7, 0.6);

/// The shaded view's light direction, unit length, in view space.
pub fn shade_light() -> Vec3 {
    SHADE_LIGHT.normalize()
}

/// The shaded view: albedo × (ambient × AO + key light × max(0, n·l)), as sRGB. Background is black.
pub fn shade(ao: &AoImage, normals: &[Vec3]) -> RgbImage {
    let light = shade_light();
    let mut rgb = Vec::with_capacity(ao.value.len() * 3);
    for (i, n) in normals.iter().enumerate() {
        let v =
            if ao.covered[i] { SHADE_ALBEDO * (SHADE_AMBIENT * ao.value[i] + (1.0 - SHADE_AMBIENT) * n.dot(light).max(0.0)) } else { 0.0 };
        rgb.extend([(srgb_from_linear(v) * 255.0).round() as u8; 3]);
    }
    RgbImage { width: ao.width, height: ao.height, rgb }
}

/// Linear to sRGB, so that an 8-bit image shows what the light does.
pub fn srgb_from_linear(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

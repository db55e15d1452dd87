//! One module a section of results.md, in the order they run: each measures, writes its plots
//! and image grids, and writes its section of results.md and its entry of results.json.

pub mod baselines;
pub mod cycles;
pub mod figure5;
pub mod open_geometry;
pub mod quality;
pub mod scaling;
pub mod stage_table;
pub mod two_radii;

use vsao::compare::heatmap;
use vsao::image_io::AoImage;

use crate::plot::Rgb;

/// The helmet of `../shared/models/` (a real asset with open meshes), when present.
pub const HELMET: &str = "flight-helmet/FlightHelmet.gltf";
/// AO radii as fractions of the scene's bounding-box diagonal: where AO is faint and where it is
/// strong. Every quality figure is given at both.
pub const RADII: [f32; 2] = [0.08, 0.25];
/// The fraction of the diagonal that `Scene::framed`'s default radius is.
pub const DEFAULT_RADIUS_FRACTION: f32 = 0.08;

/// Heatmap scale: |A − B| = 0.25 is the brightest colour.
const HEATMAP_SCALE: f32 = 0.25;

/// A grid panel of |ao − reference|, `width` pixels wide, on [`HEATMAP_SCALE`].
fn error_panel(ao: &AoImage, reference: &AoImage, width: u32) -> Rgb {
    let (data, height) = heatmap(ao, reference, HEATMAP_SCALE);
    Rgb { width, height, data }
}

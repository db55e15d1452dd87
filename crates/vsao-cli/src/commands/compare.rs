//! `vsao compare`: the error metrics of one AO image against another, a heat map and a FLIP map.

use std::path::Path;

use serde_json::json;
use vsao::compare::breakdown::{self, breakdown};
use vsao::compare::{compare, heatmap, signed_map, HaloBand};
use vsao::error::Param;
use vsao::image_io::{self, AoImage};
use vsao::{Error, Result};

use super::shared::{check_outputs, write_json};
use crate::args::CompareArgs;

fn read_image(path: &Path) -> Result<AoImage> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("exr") => image_io::read_exr(path),
        Some("png") => image_io::read_png(path),
        _ => Err(Error::Io { path: path.into(), reason: "expected a .png or .exr image".into() }),
    }
}

pub(super) fn run(a: CompareArgs) -> Result<()> {
    let mut inputs = vec![a.a.as_path(), a.b.as_path()];
    inputs.extend(a.depth.as_deref());
    let outputs = [a.json.as_deref(), a.heatmap.as_deref(), a.flip_map.as_deref(), a.signed_map.as_deref(), a.breakdown.as_deref()];
    check_outputs(&outputs, &inputs)?;
    if !(a.heatmap_scale.is_finite() && a.heatmap_scale > 0.0) {
        return Err(Error::Setting(format!("--heatmap-scale {} must be > 0", a.heatmap_scale)));
    }
    let (ia, ib) = (read_image(&a.a)?, read_image(&a.b)?);
    let depth = a.depth.as_deref().map(image_io::read_exr).transpose()?;
    let (radius, fov) = (a.radius.unwrap_or(f32::NAN), a.fov.unwrap_or(f32::NAN));
    if depth.is_some() && !(radius.is_finite() && radius > 0.0) {
        return Err(Error::invalid(Param::Radius, format!("{radius} must be > 0")));
    }
    if depth.is_some() && !(fov.is_finite() && fov > 0.0 && fov < 180.0) {
        return Err(Error::invalid(Param::Fov, format!("{fov} is outside (0, 180)")));
    }
    let m = compare(&ia, &ib, depth.as_ref().map(|d| HaloBand::new(d, radius, fov)))?;
    let axes = match (&a.breakdown, &depth) {
        (Some(_), Some(d)) => Some(breakdown(&ia, &ib, d, fov)?),
        _ => None,
    };
    let mut j = json!({"pixels": m.pixels, "mae": m.mae, "rmse": m.rmse, "psnr": if m.psnr.is_finite() { json!(m.psnr) } else { json!(null) },
                   "ssim": m.ssim, "bias": m.bias, "outliers": m.outliers, "p99": m.p99, "flip": m.flip,
                   "lowfreq": m.lowfreq, "halo_mae": m.halo_mae, "halo_bias": m.halo_bias, "halo_pixels": m.halo_pixels});
    if let Some(axes) = &axes {
        j["breakdown"] = json!(axes);
    }
    // The metrics line goes to standard output, unless an output file does (`-`).
    if outputs.into_iter().flatten().any(image_io::is_stdout) {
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
    if let Some(p) = &a.signed_map {
        let (rgb, h) = signed_map(&ia, &ib, a.heatmap_scale);
        image_io::write_rgb_png(p, ia.width, h, &rgb)?;
    }
    if let (Some(p), Some(axes)) = (&a.breakdown, &axes) {
        let table = breakdown::table(axes);
        image_io::write_atomic(p, |w| w.write_all(table.as_bytes()))?;
    }
    if let Some(p) = &a.flip_map {
        let rgb: Vec<u8> = vsao::compare::flip_map(&ia, &ib).iter().flat_map(|&e| [(e.clamp(0.0, 1.0) * 255.0).round() as u8; 3]).collect();
        image_io::write_rgb_png(p, ia.width, ia.height, &rgb)?;
    }
    Ok(())
}

//! Error metrics between two AO images, over the pixels both cover.
//!
//! - `mae`, `rmse`, `bias` = mean(A − B), `psnr` = 10·log10(1 / mse) (values in [0, 1]);
//! - `ssim`: Wang et al. 2004 with an 11 × 11 Gaussian window (σ = 1.5), C1 = (0.01)², C2 = (0.03)²,
//!   local statistics taken over the covered pixels of each window, averaged over covered pixels;
//! - `halo_mae`: the MAE in the *halo band*, where screen-space AO draws halos. A pixel is a depth
//!   discontinuity when a 4-neighbour is background or its view depth differs by more than
//!   [`DISCONTINUITY_RELATIVE`] of the nearer depth; the band is every pixel within
//!   [`HALO_BAND_PX`] pixels (Chebyshev distance) of one.

use crate::error::{Error, Result};
use crate::image_io::AoImage;

/// Relative depth jump between neighbours that counts as a discontinuity.
pub const DISCONTINUITY_RELATIVE: f32 = 0.05;
/// Half-width of the halo band around discontinuities, pixels.
pub const HALO_BAND_PX: i32 = 4;

/// The metrics `vsao compare` prints.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Metrics {
    pub pixels: usize,
    pub mae: f64,
    pub rmse: f64,
    pub psnr: f64,
    pub ssim: f64,
    pub bias: f64,
    pub halo_mae: Option<f64>,
    pub halo_pixels: Option<usize>,
}

/// Compares `a` with `b` (the reference, by convention); `depth` enables `halo_mae`.
pub fn compare(a: &AoImage, b: &AoImage, depth: Option<&AoImage>) -> Result<Metrics> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Setting(format!("images differ in size: {}x{} and {}x{}", a.width, a.height, b.width, b.height)));
    }
    if let Some(d) = depth {
        if (d.width, d.height) != (a.width, a.height) {
            return Err(Error::Setting(format!("`depth` is {}x{}, the images {}x{}", d.width, d.height, a.width, a.height)));
        }
    }
    let both: Vec<bool> = a.covered.iter().zip(&b.covered).map(|(&x, &y)| x && y).collect();
    let n = both.iter().filter(|&&c| c).count();
    if n == 0 {
        return Err(Error::Setting("the images share no covered pixel".into()));
    }
    let diffs = || (0..both.len()).filter(|&i| both[i]).map(|i| a.value[i] as f64 - b.value[i] as f64);
    let mae = diffs().map(f64::abs).sum::<f64>() / n as f64;
    let mse = diffs().map(|d| d * d).sum::<f64>() / n as f64;
    let bias = diffs().sum::<f64>() / n as f64;
    let psnr = if mse > 0.0 { 10.0 * (1.0 / mse).log10() } else { f64::INFINITY };
    let (halo_mae, halo_pixels) = match depth {
        Some(d) => {
            let band = halo_band(d);
            let idx: Vec<usize> = (0..both.len()).filter(|&i| both[i] && band[i]).collect();
            let m = (!idx.is_empty())
                .then(|| idx.iter().map(|&i| (a.value[i] as f64 - b.value[i] as f64).abs()).sum::<f64>() / idx.len() as f64);
            (m, Some(idx.len()))
        }
        None => (None, None),
    };
    Ok(Metrics { pixels: n, mae, rmse: mse.sqrt(), psnr, ssim: ssim(a, b, &both), bias, halo_mae, halo_pixels })
}

/// The halo band of a view-depth image (see the module docs).
pub fn halo_band(depth: &AoImage) -> Vec<bool> {
    let (w, h) = (depth.width as i32, depth.height as i32);
    let at = |x: i32, y: i32| (y * w + x) as usize;
    let mut edge = vec![false; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let i = at(x, y);
            for (dx, dy) in [(1, 0), (0, 1)] {
                let (nx, ny) = (x + dx, y + dy);
                if nx >= w || ny >= h {
                    continue;
                }
                let j = at(nx, ny);
                let jump = match (depth.covered[i], depth.covered[j]) {
                    (true, true) => {
                        let (d0, d1) = (depth.value[i], depth.value[j]);
                        (d0 - d1).abs() > DISCONTINUITY_RELATIVE * d0.min(d1)
                    }
                    (false, false) => false,
                    _ => true,
                };
                if jump {
                    edge[i] = true;
                    edge[j] = true;
                }
            }
        }
    }
    let mut band = vec![false; edge.len()];
    for y in 0..h {
        for x in 0..w {
            if !edge[at(x, y)] {
                continue;
            }
            for by in (y - HALO_BAND_PX).max(0)..=(y + HALO_BAND_PX).min(h - 1) {
                for bx in (x - HALO_BAND_PX).max(0)..=(x + HALO_BAND_PX).min(w - 1) {
                    band[at(bx, by)] = true;
                }
            }
        }
    }
    band
}

/// Mean SSIM over the covered pixels, with masked Gaussian-window statistics.
fn ssim(a: &AoImage, b: &AoImage, mask: &[bool]) -> f64 {
    const RADIUS: i32 = 5;
    const SIGMA: f64 = 1.5;
    const C1: f64 = 0.01 * 0.01;
    const C2: f64 = 0.03 * 0.03;
    let (w, h) = (a.width as i32, a.height as i32);
    let kernel: Vec<f64> = (-RADIUS..=RADIUS).map(|k| (-(k * k) as f64 / (2.0 * SIGMA * SIGMA)).exp()).collect();
    let (mut sum, mut count) = (0.0, 0usize);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if !mask[i] {
                continue;
            }
            let (mut sw, mut ma, mut mb, mut aa, mut bb, mut ab) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
            for dy in -RADIUS..=RADIUS {
                for dx in -RADIUS..=RADIUS {
                    let (sx, sy) = (x + dx, y + dy);
                    if sx < 0 || sy < 0 || sx >= w || sy >= h {
                        continue;
                    }
                    let j = (sy * w + sx) as usize;
                    if !mask[j] {
                        continue;
                    }
                    let k = kernel[(dx + RADIUS) as usize] * kernel[(dy + RADIUS) as usize];
                    let (va, vb) = (a.value[j] as f64, b.value[j] as f64);
                    sw += k;
                    ma += k * va;
                    mb += k * vb;
                    aa += k * va * va;
                    bb += k * vb * vb;
                    ab += k * va * vb;
                }
            }
            let (ma, mb) = (ma / sw, mb / sw);
            let (va, vb, cov) = (aa / sw - ma * ma, bb / sw - mb * mb, ab / sw - ma * mb);
            sum += ((2.0 * ma * mb + C1) * (2.0 * cov + C2)) / ((ma * ma + mb * mb + C1) * (va + vb + C2));
            count += 1;
        }
    }
    sum / count as f64
}

/// A colour-mapped |A − B| image (RGB8), with a legend bar along the bottom: black for pixels
/// not covered in both, the colour ramp from 0 to `scale`. Returns the image and its height.
pub fn heatmap(a: &AoImage, b: &AoImage, scale: f32) -> (Vec<u8>, u32) {
    let (w, h) = (a.width, a.height);
    let legend = LEGEND_HEIGHT.min(h.max(8));
    let total_h = h + legend;
    let mut rgb = vec![0u8; (w * total_h * 3) as usize];
    for i in 0..(w * h) as usize {
        if a.covered[i] && b.covered[i] {
            let c = ramp((a.value[i] - b.value[i]).abs() / scale);
            rgb[3 * i..3 * i + 3].copy_from_slice(&c);
        }
    }
    // Legend: the ramp left to right, with ticks at 0, ¼, ½, ¾ and 1 of the scale.
    for y in h..total_h {
        for x in 0..w {
            let t = x as f32 / (w - 1).max(1) as f32;
            let tick =
                (0..=4).any(|k| (x as i64 - (k as f32 * 0.25 * (w - 1) as f32).round() as i64).abs() == 0) && y >= total_h - legend / 3;
            let c = if tick { [255, 255, 255] } else { ramp(t) };
            let i = ((y * w + x) * 3) as usize;
            rgb[i..i + 3].copy_from_slice(&c);
        }
    }
    (rgb, total_h)
}

/// Legend height, pixels.
const LEGEND_HEIGHT: u32 = 12;

/// A perceptually ordered dark-to-bright ramp (black → purple → orange → yellow, after "inferno").
fn ramp(t: f32) -> [u8; 3] {
    const STOPS: [[f32; 3]; 5] = [[0.0, 0.0, 0.02], [0.34, 0.06, 0.43], [0.73, 0.21, 0.33], [0.98, 0.55, 0.04], [0.99, 1.0, 0.64]];
    let t = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
    let k = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - k as f32;
    let c = [0, 1, 2].map(|j| STOPS[k][j] + (STOPS[k + 1][j] - STOPS[k][j]) * f);
    c.map(|v| (v * 255.0).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(w: u32, h: u32, f: impl Fn(u32, u32) -> f32) -> AoImage {
        let mut img = AoImage::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                img.value[i] = f(x, y);
                img.covered[i] = true;
            }
        }
        img
    }

    #[test]
    fn identical_images_are_perfect() {
        let a = image(16, 16, |x, y| ((x * 7 + y * 3) % 11) as f32 / 10.0);
        let m = compare(&a, &a, None).unwrap();
        assert_eq!((m.pixels, m.mae, m.rmse, m.bias), (256, 0.0, 0.0, 0.0));
        assert!(m.psnr.is_infinite() && (m.ssim - 1.0).abs() < 1e-12);
        assert_eq!(m.halo_mae, None);
    }

    #[test]
    fn constant_offset_gives_known_values() {
        let a = image(20, 10, |x, _| x as f32 / 40.0 + 0.25);
        let b = image(20, 10, |x, _| x as f32 / 40.0);
        let m = compare(&a, &b, None).unwrap();
        assert!((m.mae - 0.25).abs() < 1e-6 && (m.rmse - 0.25).abs() < 1e-6 && (m.bias - 0.25).abs() < 1e-6);
        assert!((m.psnr - 10.0 * (1.0f64 / 0.0625).log10()).abs() < 1e-4);
        // SSIM of a shifted copy: luminance term (2μaμb + C1)/(μa² + μb² + C1) < 1, structure 1.
        assert!(m.ssim < 0.95 && m.ssim > 0.3, "ssim {}", m.ssim);
        let neg = compare(&b, &a, None).unwrap();
        assert!((neg.bias + 0.25).abs() < 1e-6, "bias is signed");
    }

    #[test]
    fn only_pixels_covered_in_both_count() {
        let mut a = image(4, 1, |_, _| 1.0);
        let b = image(4, 1, |x, _| if x == 0 { 0.0 } else { 1.0 });
        a.covered[0] = false;
        let m = compare(&a, &b, None).unwrap();
        assert_eq!((m.pixels, m.mae), (3, 0.0));
        a.covered = vec![false; 4];
        assert!(compare(&a, &b, None).is_err());
    }

    #[test]
    fn halo_band_surrounds_depth_edges() {
        // Left half at depth 2, right half at depth 5: one vertical edge at x = 15|16.
        let depth = image(32, 8, |x, _| if x < 16 { 2.0 } else { 5.0 });
        let band = halo_band(&depth);
        for x in 0..32i32 {
            let inside = (x - 15).abs() <= HALO_BAND_PX || (x - 16).abs() <= HALO_BAND_PX;
            assert_eq!(band[x as usize], inside, "x = {x}");
        }
        // Errors only far from the edge leave halo_mae at 0; errors on it show.
        let b = image(32, 8, |_, _| 0.5);
        let far = image(32, 8, |x, _| if x < 4 { 0.9 } else { 0.5 });
        let near = image(32, 8, |x, _| if (14..18).contains(&x) { 0.9 } else { 0.5 });
        assert_eq!(compare(&far, &b, Some(&depth)).unwrap().halo_mae, Some(0.0));
        let m = compare(&near, &b, Some(&depth)).unwrap();
        let band_px = (2 + 2 * HALO_BAND_PX as usize) * 8;
        assert_eq!(m.halo_pixels, Some(band_px));
        assert!((m.halo_mae.unwrap() - 0.4 * 32.0 / band_px as f64).abs() < 1e-6);
    }

    #[test]
    fn smooth_depth_has_no_band() {
        let depth = image(16, 16, |x, y| 3.0 + 0.01 * (x + y) as f32);
        assert!(halo_band(&depth).iter().all(|&b| !b));
    }
}

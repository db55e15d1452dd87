//! Error metrics between two AO images, over the pixels both cover.
//!
//! - `mae`, `rmse`, `bias` = mean(A − B), `psnr` = 10·log10(1 / mse) (values in [0, 1]);
//! - `outliers`: the share of pixels with |A − B| > [`OUTLIER_ERROR`], and `p99`: the 99th
//!   percentile of |A − B| (the smallest error that at least 99% of the pixels are at or under),
//!   which see the few pixels a mean hides (a dark crease, a black silhouette pixel);
//! - `flip` (feature `images`): the mean of FLIP's error map (Andersson et al. 2020, through
//!   `nv-flip`) over the covered pixels, the images shown as sRGB greys with the background
//!   white, at [`nv_flip::DEFAULT_PIXELS_PER_DEGREE`]: a perceptual measure of what the picture
//!   shows, noise and blotches included;
//! - `lowfreq`: mean |G_σ ∗ (A − B)| over the covered pixels, σ = [`LOWFREQ_SIGMA_OF_HEIGHT`] of
//!   the image's height: the error that is left once the grain is blurred away, the blotches and
//!   the darkening a mean of many frames or seeds keeps. The blur is a normalized convolution over
//!   the covered pixels (∑ g·m·d / ∑ g·m, m the coverage), so the background does not dilute it;
//!   a constant offset c scores |c|, a checkerboard of ±e almost nothing;
//! - `ssim`: Wang et al. 2004 with an 11 × 11 Gaussian window (σ = 1.5), C1 = (0.01)², C2 = (0.03)²,
//!   local statistics taken over the covered pixels of each window, averaged over covered pixels;
//! - `halo_mae` and `halo_bias`: the MAE and mean(A − B) in the *halo band*, where screen-space AO
//!   draws its halos: on the far side of each depth edge, out to the projected AO radius. Two
//!   covered 4-neighbours form a depth edge when their view depths differ by more than
//!   [`DISCONTINUITY_RELATIVE`] of the nearer. From the far pixel `f` of each edge, the band holds
//!   every pixel within `r_px(f)` of it (Euclidean, pixel centres) that lies farther than the edge's
//!   near depth by that same relative jump: the surface behind the silhouette, whose points see the
//!   near object within a screen distance it covers. `r_px(d) = R · H / (2 · d · tan(fov_y / 2))`
//!   is the AO radius R projected at view depth `d` in an image `H` pixels high; it is capped at
//!   [`HALO_MAX_PX`]. An SSAO halo (the far surface darkened by the near object in front of it,
//!   beyond R in depth) lies there; the near side and background edges (nothing behind) do not.
//!
//! [`breakdown`] splits the MAE and bias by where the pixel lies: its distance to a depth edge and
//! the edge's side, its part's or gap's width on screen, the reference's AO and the view depth.

use crate::error::{Error, Result};
use crate::image_io::AoImage;

pub mod breakdown;

/// Relative depth jump between neighbours that counts as a discontinuity.
pub const DISCONTINUITY_RELATIVE: f32 = 0.05;
/// |A − B| beyond which a pixel is an outlier.
pub const OUTLIER_ERROR: f64 = 0.25;
/// σ of `lowfreq`'s Gaussian, as a share of the image's height (8 pixels at 512 high).
pub const LOWFREQ_SIGMA_OF_HEIGHT: f64 = 1.0 / 64.0;
/// Widest the halo band reaches from an edge, pixels (a radius projected near the camera is huge).
pub const HALO_MAX_PX: f32 = 128.0;

/// What the halo band needs: the view depth of the images (0 on background) and the AO radius in
/// pixels at view depth 1 ([`HaloBand::radius_px_at_unit_depth`]).
#[derive(Clone, Copy, Debug)]
pub struct HaloBand<'a> {
    pub depth: &'a AoImage,
    pub radius_px_at_unit_depth: f32,
}

impl<'a> HaloBand<'a> {
    /// For AO of `radius` rendered with a vertical field of view of `fov_y_deg` degrees.
    pub fn new(depth: &'a AoImage, radius: f32, fov_y_deg: f32) -> HaloBand<'a> {
        HaloBand { depth, radius_px_at_unit_depth: radius * depth.height as f32 / (2.0 * (0.5 * fov_y_deg.to_radians()).tan()) }
    }
}

/// The metrics `vsao compare` prints.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Metrics {
    pub pixels: usize,
    pub mae: f64,
    pub rmse: f64,
    pub psnr: f64,
    pub ssim: f64,
    pub bias: f64,
    /// Share of the pixels off by more than [`OUTLIER_ERROR`].
    pub outliers: f64,
    /// The 99th percentile of |A − B|.
    pub p99: f64,
    /// FLIP's mean error; `None` without the feature `images`.
    pub flip: Option<f64>,
    /// The mean of the Gaussian-blurred |A − B| (see the module docs).
    pub lowfreq: f64,
    pub halo_mae: Option<f64>,
    pub halo_bias: Option<f64>,
    pub halo_pixels: Option<usize>,
}

/// Compares `a` with `b` (the reference, by convention); `halo` enables `halo_mae` and `halo_bias`.
pub fn compare(a: &AoImage, b: &AoImage, halo: Option<HaloBand>) -> Result<Metrics> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Setting(format!("images differ in size: {}x{} and {}x{}", a.width, a.height, b.width, b.height)));
    }
    if let Some(h) = halo {
        let d = h.depth;
        if (d.width, d.height) != (a.width, a.height) {
            return Err(Error::Setting(format!("`depth` is {}x{}, the images {}x{}", d.width, d.height, a.width, a.height)));
        }
        if !(h.radius_px_at_unit_depth.is_finite() && h.radius_px_at_unit_depth > 0.0) {
            return Err(Error::Setting(format!("the halo band's radius {} must be > 0", h.radius_px_at_unit_depth)));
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
    let mut errors: Vec<f64> = diffs().map(f64::abs).collect();
    errors.sort_by(f64::total_cmp);
    let outliers = errors.iter().filter(|&&e| e > OUTLIER_ERROR).count() as f64 / n as f64;
    let p99 = errors[((0.99 * n as f64).ceil() as usize).clamp(1, n) - 1];
    let (halo_mae, halo_bias, halo_pixels) = match halo {
        Some(h) => {
            let band = halo_band(h);
            let idx: Vec<usize> = (0..both.len()).filter(|&i| both[i] && band[i]).collect();
            let mean = |f: &dyn Fn(f64) -> f64| {
                (!idx.is_empty()).then(|| idx.iter().map(|&i| f(a.value[i] as f64 - b.value[i] as f64)).sum::<f64>() / idx.len() as f64)
            };
            (mean(&f64::abs), mean(&|d| d), Some(idx.len()))
        }
        None => (None, None, None),
    };
    #[cfg(feature = "images")]
    let flip = Some(flip_mean(a, b, &both));
    #[cfg(not(feature = "images"))]
    let flip = None;
    let ssim = ssim(a, b, &both);
    let lowfreq = lowfreq(a, b, &both);
    Ok(Metrics { pixels: n, mae, rmse: mse.sqrt(), psnr, ssim, bias, outliers, p99, flip, lowfreq, halo_mae, halo_bias, halo_pixels })
}

/// The low-frequency error: the mean over the pixels of `both` of |G_σ ∗ (A − B)|, the blur
/// normalized by the coverage it reaches.
fn lowfreq(a: &AoImage, b: &AoImage, both: &[bool]) -> f64 {
    let (w, h) = (a.width as usize, a.height as usize);
    let sigma = LOWFREQ_SIGMA_OF_HEIGHT * h as f64;
    let diff: Vec<f64> = (0..both.len()).map(|i| if both[i] { a.value[i] as f64 - b.value[i] as f64 } else { 0.0 }).collect();
    let mask: Vec<f64> = both.iter().map(|&c| c as u8 as f64).collect();
    let (num, den) = (gaussian_blur(&diff, w, h, sigma), gaussian_blur(&mask, w, h, sigma));
    let n = both.iter().filter(|&&c| c).count();
    (0..both.len()).filter(|&i| both[i]).map(|i| (num[i] / den[i]).abs()).sum::<f64>() / n as f64
}

/// `v` (w × h) convolved with a Gaussian of `sigma` pixels, cut at 3σ, rows then columns; zero
/// outside the image.
fn gaussian_blur(v: &[f64], w: usize, h: usize, sigma: f64) -> Vec<f64> {
    let reach = (3.0 * sigma).ceil().max(1.0) as isize;
    let kernel: Vec<f64> = (-reach..=reach).map(|k| (-((k * k) as f64) / (2.0 * sigma * sigma)).exp()).collect();
    let pass = |src: &[f64], along_x: bool| -> Vec<f64> {
        let mut out = vec![0.0; src.len()];
        for y in 0..h {
            for x in 0..w {
                let (pos, len) = if along_x { (x as isize, w as isize) } else { (y as isize, h as isize) };
                let mut sum = 0.0;
                for (k, g) in kernel.iter().enumerate() {
                    let t = pos + k as isize - reach;
                    if (0..len).contains(&t) {
                        let j = if along_x { y * w + t as usize } else { t as usize * w + x };
                        sum += g * src[j];
                    }
                }
                out[y * w + x] = sum;
            }
        }
        out
    };
    pass(&pass(v, true), false)
}

/// An AO image as FLIP sees it: sRGB greys, white where `both` is false.
#[cfg(feature = "images")]
fn flip_image(img: &AoImage, both: &[bool]) -> nv_flip::FlipImageRgb8 {
    let grey = |i: usize| if both[i] { (crate::debug::srgb_from_linear(img.value[i].clamp(0.0, 1.0)) * 255.0).round() as u8 } else { 255 };
    let rgb: Vec<u8> = (0..both.len()).flat_map(|i| [grey(i); 3]).collect();
    nv_flip::FlipImageRgb8::with_data(img.width, img.height, &rgb)
}

/// FLIP's error map of `a` against the reference `b`, a value in [0, 1] a pixel.
#[cfg(feature = "images")]
pub fn flip_map(a: &AoImage, b: &AoImage) -> Vec<f32> {
    let both: Vec<bool> = a.covered.iter().zip(&b.covered).map(|(&x, &y)| x && y).collect();
    flip_errors(a, b, &both)
}

/// FLIP's error map, the pixels outside `both` white in both images.
#[cfg(feature = "images")]
fn flip_errors(a: &AoImage, b: &AoImage, both: &[bool]) -> Vec<f32> {
    nv_flip::flip(flip_image(b, both), flip_image(a, both), nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec()
}

/// The mean of FLIP's error map over the pixels both images cover.
#[cfg(feature = "images")]
fn flip_mean(a: &AoImage, b: &AoImage, both: &[bool]) -> f64 {
    let map = flip_errors(a, b, both);
    let covered: Vec<f64> = map.iter().zip(both).filter(|(_, &c)| c).map(|(&e, _)| e as f64).collect();
    covered.iter().sum::<f64>() / covered.len() as f64
}

/// The halo band (see the module docs): the far side of each depth edge, out to the projected
/// AO radius.
pub fn halo_band(halo: HaloBand) -> Vec<bool> {
    let depth = halo.depth;
    let (w, h) = (depth.width as i32, depth.height as i32);
    let at = |x: i32, y: i32| (y * w + x) as usize;
    let mut band = vec![false; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            for (dx, dy) in [(1, 0), (0, 1)] {
                let (nx, ny) = (x + dx, y + dy);
                let (i, j) = (at(x, y), at(nx.min(w - 1), ny.min(h - 1)));
                if nx >= w || ny >= h || !depth.covered[i] || !depth.covered[j] {
                    continue;
                }
                let (d0, d1) = (depth.value[i], depth.value[j]);
                let near = d0.min(d1);
                if (d0 - d1).abs() <= DISCONTINUITY_RELATIVE * near {
                    continue;
                }
                // The far pixel, and every pixel within the radius projected at its depth that
                // lies behind the edge's near side.
                let (fx, fy, fd) = if d0 > d1 { (x, y, d0) } else { (nx, ny, d1) };
                let behind = near * (1.0 + DISCONTINUITY_RELATIVE);
                let r = (halo.radius_px_at_unit_depth / fd).min(HALO_MAX_PX);
                let reach = r.floor() as i32;
                for by in (fy - reach).max(0)..=(fy + reach).min(h - 1) {
                    for bx in (fx - reach).max(0)..=(fx + reach).min(w - 1) {
                        let k = at(bx, by);
                        let (ex, ey) = ((bx - fx) as f32, (by - fy) as f32);
                        if !band[k] && depth.covered[k] && depth.value[k] > behind && ex * ex + ey * ey <= r * r {
                            band[k] = true;
                        }
                    }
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
    // Legend: the ramp left to right, with white ticks at 0, ¼, ½, ¾ and 1 of the scale.
    error_map(a, b, |d| ramp(d.abs() / scale), ramp, [255, 255, 255])
}

/// The signed error A − B (RGB8), with a legend bar along the bottom from −`scale` to +`scale`:
/// white where they agree, red where A is darker (deeper red to −`scale`), blue where A is
/// lighter, black for pixels not covered in both. Returns the image and its height.
pub fn signed_map(a: &AoImage, b: &AoImage, scale: f32) -> (Vec<u8>, u32) {
    // Legend: −scale at the left, 0 in the middle, +scale at the right, black ticks at each half.
    error_map(a, b, |d| diverging(d / scale), |t| diverging(2.0 * t - 1.0), [0, 0, 0])
}

/// An RGB8 image of `colour(A − B)` over the pixels covered in both (black elsewhere), with a
/// legend bar along the bottom: `legend(t)` for t from 0 at the left to 1 at the right, with
/// ticks of `tick` at every quarter. Returns the image and its height.
fn error_map(a: &AoImage, b: &AoImage, colour: impl Fn(f32) -> [u8; 3], legend: impl Fn(f32) -> [u8; 3], tick: [u8; 3]) -> (Vec<u8>, u32) {
    let (w, h) = (a.width, a.height);
    let legend_h = LEGEND_HEIGHT.min(h.max(8));
    let total_h = h + legend_h;
    let mut rgb = vec![0u8; (w * total_h * 3) as usize];
    for i in 0..(w * h) as usize {
        if a.covered[i] && b.covered[i] {
            rgb[3 * i..3 * i + 3].copy_from_slice(&colour(a.value[i] - b.value[i]));
        }
    }
    for y in h..total_h {
        for x in 0..w {
            let t = x as f32 / (w - 1).max(1) as f32;
            let is_tick =
                (0..=4).any(|k| (x as i64 - (k as f32 * 0.25 * (w - 1) as f32).round() as i64).abs() == 0) && y >= total_h - legend_h / 3;
            let i = ((y * w + x) * 3) as usize;
            rgb[i..i + 3].copy_from_slice(&if is_tick { tick } else { legend(t) });
        }
    }
    (rgb, total_h)
}

/// White at 0, to red at −1 and blue at +1 (clamped).
fn diverging(t: f32) -> [u8; 3] {
    let t = t.clamp(-1.0, 1.0);
    let fade = ((1.0 - t.abs()) * 255.0).round() as u8;
    if t < 0.0 {
        [255, fade, fade]
    } else {
        [fade, fade, 255]
    }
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
        assert_eq!((m.outliers, m.p99), (0.0, 0.0));
        #[cfg(feature = "images")]
        assert_eq!(m.flip, Some(0.0));
        assert_eq!(m.halo_mae, None);
    }

    /// Of 200 pixels, 3 are off by 0.5 (outliers) and 10 by 0.1: 1.5% outliers, and the 99th
    /// percentile is the 198th smallest error, one of the 0.5s; with 1 off by 0.5, 0.1.
    #[test]
    fn outliers_and_the_99th_percentile_count_the_few_bad_pixels() {
        let b = image(20, 10, |_, _| 0.5);
        let a = image(20, 10, |x, y| match (x, y) {
            (0..=2, 0) => 1.0,
            (_, 9) if x < 10 => 0.6,
            _ => 0.5,
        });
        let m = compare(&a, &b, None).unwrap();
        assert!((m.outliers - 0.015).abs() < 1e-12, "{}", m.outliers);
        assert!((m.p99 - 0.5).abs() < 1e-6, "{}", m.p99);
        let one = image(20, 10, |x, y| {
            if (x, y) == (0, 0) {
                1.0
            } else if y == 9 && x < 10 {
                0.6
            } else {
                0.5
            }
        });
        let m = compare(&one, &b, None).unwrap();
        assert!((m.outliers - 0.005).abs() < 1e-12 && (m.p99 - 0.1).abs() < 1e-6, "{m:?}");
    }

    /// FLIP sees a dark blotch more than faint noise of the same mean error: its mean grows with
    /// the visibility of the difference, which MAE does not tell apart.
    #[cfg(feature = "images")]
    #[test]
    fn flip_weighs_what_shows() {
        let b = image(32, 32, |_, _| 0.6);
        // An 8 × 8 blotch 0.4 darker (MAE 64 · 0.4 / 1024 = 0.025), and ±0.025 checkerboard noise.
        let blotch = image(32, 32, |x, y| if (12..20).contains(&x) && (12..20).contains(&y) { 0.2 } else { 0.6 });
        let noise = image(32, 32, |x, y| if (x + y) % 2 == 0 { 0.625 } else { 0.575 });
        let (mb, mn) = (compare(&blotch, &b, None).unwrap(), compare(&noise, &b, None).unwrap());
        assert!((mb.mae - mn.mae).abs() < 1e-6);
        let (fb, fnoise) = (mb.flip.unwrap(), mn.flip.unwrap());
        assert!(fb > 0.0 && fnoise > 0.0);
        assert!(fb > fnoise, "FLIP: blotch {fb}, noise {fnoise}");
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

    /// A constant offset is all low frequency, whatever the coverage; a checkerboard of ±e is all
    /// high frequency: its blur at σ = 2 pixels (128 high) is exp(−σ²π²) ≈ 7e-18 of e inside, and
    /// only the pixels within 3σ of the image's border, where the cut kernel is lopsided, keep a
    /// part (at most about a sixth of e at the border itself); a blotch keeps most of its MAE.
    #[test]
    fn lowfreq_keeps_offsets_and_blotches_and_blurs_grain_away() {
        let b = image(128, 128, |x, y| 0.3 + 0.002 * (x + y) as f32);
        let mut a = image(128, 128, |x, y| b.value[(y * 128 + x) as usize] - 0.04);
        for i in 0..128 * 40 {
            a.covered[i] = false;
        }
        let m = compare(&a, &b, None).unwrap();
        assert!((m.lowfreq - 0.04).abs() < 1e-6, "constant offset: {}", m.lowfreq);
        let e = 0.05;
        let grain = image(128, 128, |x, y| b.value[(y * 128 + x) as usize] + if (x + y) % 2 == 0 { e } else { -e });
        let g = compare(&grain, &b, None).unwrap();
        assert!((g.mae - e as f64).abs() < 1e-6);
        assert!(g.lowfreq < 0.02 * e as f64, "grain: lowfreq {} of MAE {}", g.lowfreq, g.mae);
        // A 32 × 32 blotch 0.2 darker: MAE 0.2/16 = 0.0125, and its blur spreads it, so the mean
        // of |blur| stays near it (exactly it for a blur that keeps the sign and the sum).
        let blotch = image(128, 128, |x, y| {
            b.value[(y * 128 + x) as usize] - if (48..80).contains(&x) && (48..80).contains(&y) { 0.2 } else { 0.0 }
        });
        let bl = compare(&blotch, &b, None).unwrap();
        assert!((bl.mae - 0.0125).abs() < 1e-6);
        assert!((bl.lowfreq - bl.mae).abs() < 0.02 * bl.mae, "blotch: lowfreq {} of MAE {}", bl.lowfreq, bl.mae);
    }

    #[test]
    fn the_signed_map_is_red_where_darker_and_blue_where_lighter() {
        let b = image(4, 1, |_, _| 0.5);
        let mut a = image(4, 1, |x, _| [0.375, 0.5, 0.5625, 0.9][x as usize]);
        a.covered[3] = false;
        let (rgb, h) = signed_map(&a, &b, 0.125);
        assert_eq!(h, 1 + LEGEND_HEIGHT.min(8));
        assert_eq!(&rgb[0..3], &[255, 0, 0], "0.125 darker at scale 0.125: full red");
        assert_eq!(&rgb[3..6], &[255, 255, 255], "equal: white");
        assert_eq!(&rgb[6..9], &[128, 128, 255], "half the scale lighter: half blue");
        assert_eq!(&rgb[9..12], &[0, 0, 0], "not covered: black");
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
    fn the_halo_band_is_the_far_side_out_to_the_projected_radius() {
        // Left at depth 2 (the near object), right at depth 5 (the surface behind it): one
        // vertical edge at x = 15|16. R projected at depth 5 is 6 pixels.
        let depth = image(48, 8, |x, _| if x < 16 { 2.0 } else { 5.0 });
        let halo = HaloBand { depth: &depth, radius_px_at_unit_depth: 30.0 };
        let band = halo_band(halo);
        for x in 0..48i32 {
            let inside = (16..=16 + 6).contains(&x);
            assert_eq!(band[x as usize + 48 * 4], inside, "x = {x}: only the far side, out to 6 pixels");
        }
        // Errors on the near side or beyond the radius leave halo_mae at 0; a dark halo on the far
        // side shows in both the MAE and the (negative) bias.
        let b = image(48, 8, |_, _| 0.5);
        let near_side = image(48, 8, |x, _| if (10..16).contains(&x) { 0.9 } else { 0.5 });
        let beyond = image(48, 8, |x, _| if x > 24 { 0.9 } else { 0.5 });
        for a in [&near_side, &beyond] {
            let m = compare(a, &b, Some(halo)).unwrap();
            assert_eq!((m.halo_mae, m.halo_bias), (Some(0.0), Some(0.0)));
        }
        let dark = image(48, 8, |x, _| if (16..20).contains(&x) { 0.2 } else { 0.5 });
        let m = compare(&dark, &b, Some(halo)).unwrap();
        assert_eq!(m.halo_pixels, Some(7 * 8));
        assert!((m.halo_mae.unwrap() - 0.3 * 4.0 / 7.0).abs() < 1e-6);
        assert!((m.halo_bias.unwrap() + 0.3 * 4.0 / 7.0).abs() < 1e-6);
        // The radius from the camera: 30 px at depth 1 is R = 1 at 48 px high with fov_y = 2·atan(0.8).
        let fov = 2.0 * 0.8f32.atan().to_degrees();
        assert!((HaloBand::new(&depth, 1.0, fov).radius_px_at_unit_depth - 8.0 / (2.0 * 0.8)).abs() < 1e-4);
    }

    #[test]
    fn smooth_depth_and_background_edges_have_no_band() {
        let depth = image(16, 16, |x, y| 3.0 + 0.01 * (x + y) as f32);
        assert!(halo_band(HaloBand { depth: &depth, radius_px_at_unit_depth: 50.0 }).iter().all(|&b| !b));
        // A silhouette against the background has nothing behind it.
        let mut sil = image(16, 16, |_, _| 3.0);
        for i in 0..16 * 8 {
            sil.covered[i] = false;
        }
        assert!(halo_band(HaloBand { depth: &sil, radius_px_at_unit_depth: 50.0 }).iter().all(|&b| !b));
    }
}

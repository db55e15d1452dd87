//! The sample pattern, the CPU twin of the sampling helpers in shaders/common.wgsl: the reference
//! and the GPU passes draw their directions from the same family of point sets, whose constants
//! the shaders share ([`crate::shader`], which declares them for every module).

use glam::{Mat3, Vec2, Vec3};

/// The pattern's constants: the golden ratio's fraction and its rotation, the Hilbert tile, the R2
/// sequence and its stride between seeds.
pub use crate::shader::GOLDEN;
#[cfg(test)]
use crate::shader::GOLDEN_ROTATION;

/// PCG hash (Jarzynski & Olano 2020).
pub fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}

/// Two uniform numbers in [0, 1) for pixel `(x, y)`: the shift and rotation of its sample set.
pub fn pixel_jitter(x: u32, y: u32, seed: u32) -> Vec2 {
    let h0 = pcg_hash(x ^ pcg_hash(y ^ pcg_hash(seed)));
    let h1 = pcg_hash(h0);
    Vec2::new((h0 >> 8) as f32, (h1 >> 8) as f32) / 16_777_216.0
}

/// The GPU passes' per-pixel rotation and shift of the sample set (`pixel_jitter` in
/// shaders/common.wgsl): the pixel's index along a Hilbert curve over [`HILBERT_WIDTH`]² tiles
/// (XeGTAO's HilbertIndex), stepped along the [`R2`] sequence, [`SEED_STRIDE`] points a seed.
#[cfg(any(test, feature = "testing"))]
pub fn gpu_pixel_jitter(x: u32, y: u32, seed: u32) -> Vec2 {
    let (mut x, mut y) = (x % crate::shader::HILBERT_WIDTH, y % crate::shader::HILBERT_WIDTH);
    let mut index = 0u32;
    let mut level = crate::shader::HILBERT_WIDTH / 2;
    while level > 0 {
        let rx = ((x & level) > 0) as u32;
        let ry = ((y & level) > 0) as u32;
        index += level * level * ((3 * rx) ^ ry);
        if ry == 0 {
            if rx == 1 {
                x = crate::shader::HILBERT_WIDTH - 1 - x;
                y = crate::shader::HILBERT_WIDTH - 1 - y;
            }
            std::mem::swap(&mut x, &mut y);
        }
        level /= 2;
    }
    let i = (index + crate::shader::SEED_STRIDE * seed) as f32;
    Vec2::new((0.5 + i * crate::shader::R2.x).fract(), (0.5 + i * crate::shader::R2.y).fract())
}

/// Direction `i` of `n` in the local frame (z = normal), density cos θ / π (Malley's method on
/// a shifted Fibonacci lattice).
pub fn cosine_direction(i: u32, n: u32, jitter: Vec2) -> Vec3 {
    let u = ((i as f32 + 0.5) / n as f32 + jitter.x).fract();
    let phi = std::f32::consts::TAU * (i as f32 * GOLDEN + jitter.y).fract();
    let r = u.sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u).max(0.0).sqrt())
}

/// `cosine_direction(i, n, jitter)` for i = 0..n as the occlusion pass computes them: the
/// azimuth's cosine and sine carried from one direction to the next by a rotation of 2π·GOLDEN
/// instead of evaluated anew (occlusion/directions.wgsl, `directions_next`).
#[cfg(test)]
fn cosine_directions_rotated(n: u32, jitter: Vec2) -> Vec<Vec3> {
    let phi = std::f32::consts::TAU * jitter.y;
    let mut a = Vec2::new(phi.cos(), phi.sin());
    (0..n)
        .map(|i| {
            let u = ((i as f32 + 0.5) / n as f32 + jitter.x).fract();
            let d = Vec3::new(u.sqrt() * a.x, u.sqrt() * a.y, (1.0 - u).max(0.0).sqrt());
            a = Vec2::new(a.x * GOLDEN_ROTATION.x - a.y * GOLDEN_ROTATION.y, a.x * GOLDEN_ROTATION.y + a.y * GOLDEN_ROTATION.x);
            d
        })
        .collect()
}

/// An orthonormal basis whose third column is the unit vector `n` (Duff et al. 2017).
pub fn tangent_frame(n: Vec3) -> Mat3 {
    let s = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    Mat3::from_cols(Vec3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x), Vec3::new(b, s + n.y * n.y * a, -n.y), n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rotated sequence stays within its rounding of the evaluated one. Per index the two
    /// drift apart by at most the rotation's rounding (≈ 2 ulp of 1, 2.4e-7) and the evaluated
    /// angle's own (the ulp of i·GOLDEN, times 2π: ≤ 2.3e-7 per index), so by 4.7e-7 · n over
    /// n directions.
    #[test]
    fn rotated_directions_follow_the_evaluated_ones() {
        for n in [12, 48, 144, crate::settings::MAX_SAMPLES] {
            let mut worst = 0.0f32;
            for k in 0..64 {
                let j = pixel_jitter(k, 3 * k + 1, 7);
                for (i, d) in cosine_directions_rotated(n, j).into_iter().enumerate() {
                    worst = worst.max((d - cosine_direction(i as u32, n, j)).abs().max_element());
                }
            }
            let bound = 4.7e-7 * n as f32;
            assert!(worst <= bound, "{n} directions: drift {worst:e} over the bound {bound:e}");
            eprintln!("{n} directions: drift {worst:e} (bound {bound:e})");
        }
    }

    /// The cosine sampler's density round-trips: the histogram of cos θ over many pixels' sets
    /// matches the density 2 cos θ sin θ of θ, i.e. cos²θ is uniform on [0, 1], and the azimuth
    /// is uniform.
    #[test]
    fn cosine_sampler_density_round_trips() {
        const BINS: usize = 10;
        let (mut hist_u, mut hist_phi) = ([0usize; BINS], [0usize; BINS]);
        let n = 37;
        let mut total = 0;
        for p in 0..2000u32 {
            let j = pixel_jitter(p % 50, p / 50, 3);
            for i in 0..n {
                let d = cosine_direction(i, n, j);
                assert!((d.length() - 1.0).abs() < 1e-5 && d.z >= 0.0);
                // cos²θ = 1 − u is uniform for density cos θ / π.
                hist_u[((d.z * d.z * BINS as f32) as usize).min(BINS - 1)] += 1;
                let phi = d.y.atan2(d.x).rem_euclid(std::f32::consts::TAU);
                hist_phi[((phi / std::f32::consts::TAU * BINS as f32) as usize).min(BINS - 1)] += 1;
                total += 1;
            }
        }
        // Chi-square against uniform, 9 degrees of freedom: 27.9 is the 0.1% critical value.
        for hist in [hist_u, hist_phi] {
            let e = total as f64 / BINS as f64;
            let chi2: f64 = hist.iter().map(|&o| (o as f64 - e).powi(2) / e).sum();
            assert!(chi2 < 27.9, "chi² {chi2} for {hist:?}");
        }
    }

    /// Mean of cos θ under density cos θ / π is 2/3: a Monte Carlo check of the normalisation.
    #[test]
    fn cosine_sampler_mean_cosine_is_two_thirds() {
        let mut sum = 0.0f64;
        let mut count = 0;
        for p in 0..4000u32 {
            let j = pixel_jitter(p, 7, 11);
            for i in 0..16 {
                sum += cosine_direction(i, 16, j).z as f64;
                count += 1;
            }
        }
        let mean = sum / count as f64;
        assert!((mean - 2.0 / 3.0).abs() < 2e-3, "mean cos θ {mean}");
    }

    #[test]
    fn tangent_frame_is_orthonormal() {
        for n in [Vec3::Z, -Vec3::Z, Vec3::new(0.3, -0.8, 0.1).normalize(), Vec3::new(0.0, 0.0, -0.9999).normalize()] {
            let m = tangent_frame(n);
            assert!((m.x_axis.dot(m.y_axis)).abs() < 1e-5 && (m.x_axis.dot(n)).abs() < 1e-5 && (m.y_axis.dot(n)).abs() < 1e-5);
            assert!((m.x_axis.length() - 1.0).abs() < 1e-5 && (m.y_axis.length() - 1.0).abs() < 1e-5);
            assert!((m.z_axis - n).length() < 1e-6);
        }
    }
}

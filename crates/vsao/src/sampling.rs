//! The sample pattern, the CPU twin of the sampling helpers in shaders/common.wgsl: the reference
//! and the GPU passes draw their directions from the same family of point sets.

use glam::{Mat3, Vec2, Vec3};

/// The golden ratio's fractional part: the second coordinate of the Fibonacci lattice.
const GOLDEN: f32 = 0.618_034;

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

/// Direction `i` of `n` in the local frame (z = normal), density cos θ / π (Malley's method on
/// a shifted Fibonacci lattice).
pub fn cosine_direction(i: u32, n: u32, jitter: Vec2) -> Vec3 {
    let u = ((i as f32 + 0.5) / n as f32 + jitter.x).fract();
    let phi = std::f32::consts::TAU * (i as f32 * GOLDEN + jitter.y).fract();
    let r = u.sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u).max(0.0).sqrt())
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

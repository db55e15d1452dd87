//! Ray-traced reference AO on the CPU (the paper's OptiX ground truth, §8).
//!
//! Same camera, same pixel centres and the same primary surfaces as the rasterized G-buffer:
//! a primary ray through each pixel centre finds the nearest triangle between the camera's near
//! and far planes, as the G-buffer clips; the triangle's geometric normal is turned towards the
//! camera, and its interpolated vertex normal, put in that normal's hemisphere and turned towards
//! it as far as Cycles turns shading normals ([`facing_normals`], [`valid_reflection_normal`]), as
//! the G-buffer pass does, is the shading normal. From the hit, `spp` cosine-weighted rays of
//! length R test visibility; AO = unoccluded fraction. The rays start off the surface as pbrt-v4 starts them
//! (`OffsetRayOrigin`): the hit is rebuilt from its barycentrics, whose floating-point error is at
//! most γ₇·(|b₀p₀| + |b₁p₁| + |b₂p₂|) per axis, and the origin is pushed along the geometric normal
//! by that error's projection onto it, then rounded away from the surface; the hit triangle
//! itself, which cannot occlude its own hemisphere, is skipped. So the offset scales with the
//! hit's coordinates, not with the scene's extent. Traversal uses the
//! `obvhs` binary BVH (PLOC build, Meister & Bittner 2018); its compressed wide BVH was
//! measured to miss hits for ray origins within ~1e-4 of a flat node (a ray leaving a box corner) and rows run in parallel on rayon.
//!
//! The directions are the same Cranley–Patterson-shifted, rotated Fibonacci lattice as the GPU
//! passes use: each direction is uniformly cosine-distributed, so the estimator is unbiased,
//! and it is stratified, so its variance is below that of independent samples. The per-pixel
//! shifts come from an independent stream, so the reference's noise is not correlated with
//! VSAO's.

use std::sync::atomic::{AtomicUsize, Ordering};

use glam::Vec3;
use obvhs::bvh2::Bvh2;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use rayon::prelude::*;

use crate::camera::View;
use crate::error::{Error, Param, Result};
use crate::image_io::AoImage;
use crate::sampling::{cosine_direction, pixel_jitter, tangent_frame};
use crate::scene::Mesh;

/// The next f32 above `v` (`f32::next_up`, which needs Rust 1.86).
fn next_up(v: f32) -> f32 {
    if v.is_nan() || v == f32::INFINITY {
        return v;
    }
    if v == 0.0 {
        return f32::from_bits(1);
    }
    let bits = v.to_bits();
    f32::from_bits(if v > 0.0 { bits + 1 } else { bits - 1 })
}

/// pbrt's γ(n) = nε / (1 − nε), ε half the f32 machine epsilon: the relative error bound of n
/// rounded operations.
fn gamma(n: u32) -> f32 {
    let e = f32::EPSILON * 0.5 * n as f32;
    e / (1.0 - e)
}
/// Mixed into the reference's seed so that its per-pixel sample sets are independent of the GPU
/// passes' for the same seed: with equal sets the two images' noise would be correlated and
/// their difference would look smaller than it is.
const REFERENCE_STREAM: u32 = 0x9e37_79b9;
/// Most rays per pixel the reference accepts.
pub const MAX_SPP: u32 = 65536;

/// A mesh prepared for ray queries.
pub struct RayScene {
    bvh: Bvh2,
    tris: Vec<Triangle>,
    mesh: Mesh,
}

/// The reference render: visibility and view depth per pixel, and how many rays it took.
pub struct ReferenceImage {
    pub ao: AoImage,
    pub depth: AoImage,
    pub rays: u64,
}

impl RayScene {
    pub fn new(mesh: &Mesh) -> Result<RayScene> {
        mesh.validate()?;
        let tris: Vec<Triangle> = (0..mesh.triangle_count())
            .map(|t| {
                let [a, b, c] = mesh.triangle(t);
                Triangle { v0: a.into(), v1: b.into(), v2: c.into() }
            })
            .collect();
        let bvh =
            obvhs::bvh2::builder::build_bvh2_from_tris(&tris, obvhs::BvhBuildParams::medium_build(), &mut std::time::Duration::default());
        Ok(RayScene { bvh, tris, mesh: mesh.clone() })
    }

    /// The nearest hit along a ray: (t, triangle index).
    pub fn closest_hit(&self, origin: Vec3, dir: Vec3, tmax: f32) -> Option<(f32, usize)> {
        self.closest_hit_between(origin, dir, 0.0, tmax)
    }

    /// The nearest hit along a ray with t in `[tmin, tmax]`.
    pub fn closest_hit_between(&self, origin: Vec3, dir: Vec3, tmin: f32, tmax: f32) -> Option<(f32, usize)> {
        let ray = Ray::new(origin.into(), dir.into(), tmin, tmax);
        let mut hit = RayHit::none();
        self.bvh
            .ray_traverse(ray, &mut hit, |r, id| self.tris[self.bvh.primitive_indices[id] as usize].intersect(r))
            .then(|| (hit.t, self.bvh.primitive_indices[hit.primitive_id as usize] as usize))
    }

    /// Whether anything but triangle `skip` lies along the ray within `(0, tmax]`.
    pub fn occluded(&self, origin: Vec3, dir: Vec3, tmax: f32, skip: Option<usize>) -> bool {
        let ray = Ray::new(origin.into(), dir.into(), 0.0, tmax);
        !self.bvh.ray_traverse_miss(ray, |r, id| {
            let t = self.bvh.primitive_indices[id] as usize;
            if Some(t) == skip {
                f32::INFINITY
            } else {
                self.tris[t].intersect(r)
            }
        })
    }

    /// pbrt-v4's ray origin off triangle `t` at `p` on the side of `n` (unit): the point rebuilt
    /// from its barycentrics, pushed along `n` by its error bound, rounded away from the surface.
    fn offset_origin(&self, t: usize, p: Vec3, n: Vec3) -> Vec3 {
        let [a, b, c] = self.mesh.triangle(t);
        let e = (b - a).cross(c - a);
        let area2 = e.length_squared().max(f32::MIN_POSITIVE);
        let wa = ((c - b).cross(p - b).dot(e) / area2).clamp(0.0, 1.0);
        let wb = ((a - c).cross(p - c).dot(e) / area2).clamp(0.0, 1.0 - wa);
        let wc = 1.0 - wa - wb;
        let q = wa * a + wb * b + wc * c;
        let error = gamma(7) * ((wa * a).abs() + (wb * b).abs() + (wc * c).abs());
        let d = n.abs().dot(error);
        let o = q + n * d;
        // Round each coordinate away from the surface: the push itself is rounded.
        let away = |v: f32, s: f32| {
            if s > 0.0 {
                next_up(v)
            } else if s < 0.0 {
                -next_up(-v)
            } else {
                v
            }
        };
        Vec3::new(away(o.x, n.x), away(o.y, n.y), away(o.z, n.z))
    }

    /// Geometric normal (by winding) and interpolated vertex normal of triangle `t` at `p`.
    fn normals_at(&self, t: usize, p: Vec3) -> (Vec3, Vec3) {
        let [a, b, c] = self.mesh.triangle(t);
        let idx = &self.mesh.indices[3 * t..3 * t + 3];
        let n = (b - a).cross(c - a);
        let area2 = n.length_squared().max(f32::MIN_POSITIVE);
        // Barycentrics from sub-triangle areas.
        let wa = (c - b).cross(p - b).dot(n) / area2;
        let wb = (a - c).cross(p - c).dot(n) / area2;
        let wc = 1.0 - wa - wb;
        let [na, nb, nc] = [0, 1, 2].map(|k| self.mesh.normals[idx[k] as usize]);
        let shading = (wa * na + wb * nb + wc * nc).normalize_or(n.normalize());
        (n.normalize(), shading)
    }

    /// Renders reference AO for `view` with `spp` rays of length `radius` per pixel. `progress`
    /// is called with the number of rows finished.
    pub fn render(&self, view: &View, spp: u32, radius: f32, seed: u32, progress: &(dyn Fn(usize) + Sync)) -> Result<ReferenceImage> {
        if !(1..=MAX_SPP).contains(&spp) {
            return Err(Error::invalid(Param::Spp, format!("{spp} is outside [1, {MAX_SPP}]")));
        }
        if !(radius.is_finite() && radius > 0.0) {
            return Err(Error::invalid(Param::Radius, format!("{radius} must be a finite number > 0")));
        }
        let (w, h) = (view.width, view.height);
        let world_from_view = view.view_from_world.inverse();
        let eye = view.camera.eye;
        let done = AtomicUsize::new(0);
        let rows: Vec<Vec<(f32, f32, u64)>> = (0..h)
            .into_par_iter()
            .map(|y| {
                let row = (0..w)
                    .map(|x| {
                        let dir_vs = view.ray_vs(glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
                        let dir = world_from_view.transform_vector3(dir_vs).normalize();
                        // The G-buffer's surfaces: the nearest hit between the near and far planes.
                        let along = dir.dot(world_from_view.transform_vector3(-Vec3::Z)).max(1e-6);
                        let (t_near, t_far) = (view.camera.near / along, view.camera.far / along);
                        let Some((t, tri)) = self.closest_hit_between(eye, dir, t_near, t_far) else {
                            return (f32::NAN, 0.0, 1);
                        };
                        let p = eye + dir * t;
                        let depth = t * dir.dot(world_from_view.transform_vector3(-Vec3::Z));
                        let (geo, shading) = self.normals_at(tri, p);
                        let (geo, shading) = facing_normals(geo, shading, dir);
                        let origin = self.offset_origin(tri, p, geo);
                        let basis = tangent_frame(shading);
                        let jitter = pixel_jitter(x, y, seed ^ REFERENCE_STREAM);
                        let open = (0..spp)
                            .filter(|&i| !self.occluded(origin, basis * cosine_direction(i, spp, jitter), radius, Some(tri)))
                            .count();
                        (open as f32 / spp as f32, depth, 1 + spp as u64)
                    })
                    .collect();
                progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                row
            })
            .collect();
        let mut ao = AoImage::new(w, h);
        let mut depth = AoImage::new(w, h);
        let mut rays = 0;
        for (y, row) in rows.into_iter().enumerate() {
            for (x, (v, d, n)) in row.into_iter().enumerate() {
                let i = y * w as usize + x;
                rays += n;
                if !v.is_nan() {
                    ao.value[i] = v;
                    ao.covered[i] = true;
                    depth.value[i] = d;
                    depth.covered[i] = true;
                }
            }
        }
        Ok(ReferenceImage { ao, depth, rays })
    }
}

/// The normals of a two-sided surface seen along `dir`, as the G-buffer pass orients them and as
/// pbrt-v4 and Cycles do: the geometric normal turned towards the viewer, and the shading normal
/// put in its hemisphere (pbrt's `FaceForward`), then turned towards it where the viewer's mirror
/// direction would dip below the surface ([`valid_reflection_normal`]). So the side is decided
/// by the triangle, not by its interpolated normal, which at a silhouette may face away from the
/// viewer though the triangle does not; a file's normals that disagree with its winding are
/// turned to agree.
pub fn facing_normals(geo: Vec3, shading: Vec3, dir: Vec3) -> (Vec3, Vec3) {
    let geo = if geo.dot(dir) > 0.0 { -geo } else { geo };
    let shading = if shading.dot(geo) < 0.0 { -shading } else { shading };
    (geo, valid_reflection_normal(geo, -dir, shading))
}

/// The shading normal `n`, turned towards the geometric normal `ng` just far enough that the
/// viewer's direction `i` (unit, from the surface towards the eye) mirrors about it to a
/// direction at least `t = min(0.9 i·ng, 0.01)` above the surface: Cycles' rule for shading
/// normals (`ensure_valid_reflection`), which its AO pass samples around. At grazing views of a
/// smoothly shaded edge the interpolated normal leans away from the viewer, and a hemisphere
/// around it reaches below the surface, where every direction is occluded.
///
/// With n' = sin θ x + cos θ ng (x the unit part of n across ng), the mirror of i has height
/// r'·ng = 2 (n'·i)(n'·ng) − i·ng = i_x sin 2θ + i_z cos 2θ = √(i_x² + i_z²) cos(2θ − α), with
/// α = atan2(i_x, i_z). It is i_z > t at θ = 0 and below t at n's own angle θ₀, so it crosses
/// t where 2θ = α ± acos(t/√(i_x² + i_z²)); the largest such θ below θ₀ is the smallest turn.
pub fn valid_reflection_normal(ng: Vec3, i: Vec3, n: Vec3) -> Vec3 {
    let iz = i.dot(ng);
    let t = (0.9 * iz).min(0.01);
    if (2.0 * n.dot(i) * n - i).dot(ng) >= t {
        return n;
    }
    let across = n - n.dot(ng) * ng;
    if across.length_squared() < 1e-12 {
        return n;
    }
    let x = across.normalize();
    let ix = i.dot(x);
    let len = (ix * ix + iz * iz).sqrt();
    let theta0 = n.dot(x).atan2(n.dot(ng));
    let (alpha, beta) = (ix.atan2(iz), (t / len).clamp(-1.0, 1.0).acos());
    let tau = std::f32::consts::TAU;
    let best = [alpha - beta, alpha + beta, alpha - beta + tau, alpha + beta - tau]
        .into_iter()
        .map(|phi| 0.5 * phi)
        .filter(|&theta| (0.0..=theta0).contains(&theta))
        .fold(None, |best: Option<f32>, theta| Some(best.map_or(theta, |b| b.max(theta))));
    match best {
        Some(theta) => (theta.sin() * x + theta.cos() * ng).normalize(),
        None => ng,
    }
}

#[cfg(test)]
mod offset_tests {
    use super::*;

    /// A shading normal whose mirror of the view direction would dip below the surface is turned
    /// towards the geometric normal, within their plane, until the mirror is t above it: no
    /// less (the rule) and not much more (the smallest turn); a valid one is kept as it is.
    #[test]
    fn shading_normals_turn_just_enough_to_mirror_above_the_surface() {
        let ng = Vec3::Z;
        let mut turned = 0;
        for k in 0..400 {
            let a = k as f32 * 0.37;
            let i = Vec3::new(a.cos() * (0.2 + 0.7 * (k % 7) as f32 / 7.0), a.sin() * 0.5, 0.02 + 0.9 * (k % 11) as f32 / 11.0).normalize();
            let n = Vec3::new((a * 1.7).cos(), (a * 2.3).sin(), 0.05 + (k % 5) as f32 * 0.2).normalize();
            let t = (0.9 * i.dot(ng)).min(0.01);
            let m = valid_reflection_normal(ng, i, n);
            let mirror = |n: Vec3| (2.0 * n.dot(i) * n - i).dot(ng);
            if mirror(n) >= t {
                assert_eq!(m, n);
                continue;
            }
            turned += 1;
            assert!((m.length() - 1.0).abs() < 1e-5 && m.dot(ng) > 0.0, "{m}");
            assert!(m.dot(n.cross(ng)).abs() < 1e-4, "left the plane of n and ng: {m}");
            assert!((mirror(m) - t).abs() < 2e-4, "mirror height {} for t {t}", mirror(m));
            // A little further back towards n, the mirror dips below t again.
            assert!(mirror((m + 0.02 * (n - m)).normalize()) < t, "a smaller turn would do");
        }
        assert!(turned > 50, "only {turned} normals needed turning");
    }

    #[test]
    fn next_up_is_the_next_float() {
        for v in [0.0f32, 1.0, -1.0, 1e-30, -1e-30, 123.456, -7.5e6] {
            let u = next_up(v);
            assert!(u > v, "{v}");
            // No float lies between the two: their midpoint rounds to one of them.
            let mid = v + (u - v) * 0.5;
            assert!(mid == v || mid == u, "{v}");
        }
    }
}

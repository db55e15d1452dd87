//! Ray-traced reference AO on the CPU (the paper's OptiX ground truth, §8).
//!
//! Same camera, same pixel centres and the same primary surfaces as the rasterized G-buffer:
//! a primary ray through each pixel centre finds the nearest triangle between the camera's near
//! and far planes, as the G-buffer clips; seen from behind its winding, the triangle's normal and
//! its interpolated vertex normal are turned over together, and the vertex normal, bent above the
//! surface where it points below and turned towards the triangle's as far as Cycles turns shading
//! normals ([`facing_normals`], [`valid_reflection_normal`]), as the G-buffer pass does, is the
//! shading normal. From the hit, `spp` cosine-weighted rays of
//! length R test visibility; AO = unoccluded fraction. The rays start off the surface as pbrt-v4 starts them
//! (`OffsetRayOrigin`): the hit is rebuilt from its barycentrics, whose floating-point error is at
//! most γ₇·(|b₀p₀| + |b₁p₁| + |b₂p₂|) per axis, and the origin is pushed along the geometric normal
//! by that error's projection onto it, then rounded away from the surface; the hit triangle
//! itself, which cannot occlude its own hemisphere, is skipped. So the offset scales with the
//! hit's coordinates, not with the scene's extent. Traversal uses the
//! `obvhs` binary BVH (PLOC build, Meister & Bittner 2018), its boxes padded so that it is
//! conservative, and pbrt-v4's watertight triangle test ([`intersect_watertight`]), so no ray
//! passes between two triangles that share an edge; its compressed wide BVH was measured to miss
//! hits for ray origins within ~1e-4 of a flat node (a ray leaving a box corner). Rows run in
//! parallel on rayon.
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
        let mut bvh =
            obvhs::bvh2::builder::build_bvh2_from_tris(&tris, obvhs::BvhBuildParams::medium_build(), &mut std::time::Duration::default());
        // The boxes' slab test rounds its distances, so a ray through the face two sibling boxes
        // share can miss both, though the triangle test is watertight. Padding every box by far
        // more than that rounding (about 2ε of the distance, for rays from within a few scene
        // sizes) makes the traversal conservative, as pbrt-v4 makes its box test.
        let bounds = mesh.bounds();
        let pad = 1e-5 * (bounds.min.abs().max(bounds.max.abs()).max_element() + bounds.extent().length());
        for node in &mut bvh.nodes {
            let b = *node.aabb();
            node.set_aabb(obvhs::aabb::Aabb { min: b.min - pad, max: b.max + pad });
        }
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
            .ray_traverse(ray, &mut hit, |r, id| intersect_watertight(&self.tris[self.bvh.primitive_indices[id] as usize], r))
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
                intersect_watertight(&self.tris[t], r)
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

/// The normals of a two-sided surface seen along `dir`, from its triangle's normal by winding
/// `geo` and its interpolated vertex normal `shading`, as the G-buffer pass orients them and as
/// Cycles does: seen from behind its winding, both are turned over, so the side is decided by the
/// triangle, not by the interpolated normal, which at a silhouette may face away from the viewer
/// though the triangle does not. A shading normal that still points below the surface (a file's
/// normals that swing across a triangle) is bent into its tangent plane, keeping the direction it
/// leans, and then turned towards the geometric normal as far as the viewer's mirror direction
/// needs to clear the surface ([`valid_reflection_normal`]). [`crate::scene::Scene`] turns over
/// the triangles whose vertex normals disagree with their winding, so a file wound inside out is
/// shaded as its normals say.
pub fn facing_normals(geo: Vec3, shading: Vec3, dir: Vec3) -> (Vec3, Vec3) {
    let (geo, shading) = if geo.dot(dir) > 0.0 { (-geo, -shading) } else { (geo, shading) };
    (geo, valid_reflection_normal(geo, -dir, above_surface(geo, shading)))
}

/// The shading normal `n` where it points at or above the plane of `ng`, else bent into that
/// plane (`ng` where it has no direction across it). Cycles' rule for normals below the surface
/// ends the same way: its turn towards `ng` depends only on the direction `n` leans across it.
pub fn above_surface(ng: Vec3, n: Vec3) -> Vec3 {
    let up = n.dot(ng);
    if up >= 0.0 {
        return n;
    }
    (n - up * ng).try_normalize().unwrap_or(ng)
}

/// The distance along `ray` to triangle `v` within `[tmin, tmax]`, `f32::INFINITY` for none: the
/// watertight test of pbrt-v4 (Woop, Benthin and Wald 2013), in f64. The vertices are moved to
/// the ray's origin and sheared so the ray runs down +z; each edge's function is then computed
/// from its two vertices alone, the same numbers for both triangles that share it, so a ray
/// through an edge hits one of them. (Möller–Trumbore's barycentrics, in f32, carry an error of
/// about ε·distance/edge length: 1e-5 for a millimetre triangle a metre away, and a ray through
/// a shared edge can miss both.)
pub fn intersect_watertight(v: &Triangle, ray: &Ray) -> f32 {
    let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
    let a = d.abs();
    let kz = if a.x > a.y && a.x > a.z {
        0
    } else if a.y > a.z {
        1
    } else {
        2
    };
    let (kx, ky) = ((kz + 1) % 3, (kz + 2) % 3);
    let (sx, sy, sz) = (-d[kx] / d[kz], -d[ky] / d[kz], 1.0 / d[kz]);
    let [p0, p1, p2] = [v.v0, v.v1, v.v2].map(|p| {
        let q = p.as_dvec3() - o;
        glam::DVec3::new(q[kx] + sx * q[kz], q[ky] + sy * q[kz], q[kz] * sz)
    });
    let e0 = p1.x * p2.y - p1.y * p2.x;
    let e1 = p2.x * p0.y - p2.y * p0.x;
    let e2 = p0.x * p1.y - p0.y * p1.x;
    if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
        return f32::INFINITY;
    }
    let det = e0 + e1 + e2;
    if det == 0.0 {
        return f32::INFINITY;
    }
    let t = ((e0 * p0.z + e1 * p1.z + e2 * p2.z) / det) as f32;
    if t >= ray.tmin && t <= ray.tmax {
        t
    } else {
        f32::INFINITY
    }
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

    /// Cycles' `ensure_valid_reflection` (closure/bsdf_util.h, Blender 3.4), line for line: the
    /// rule the reference follows, solved there in closed form for the turned normal's height.
    fn cycles_valid_reflection(ng: Vec3, i: Vec3, n: Vec3) -> Vec3 {
        let r = 2.0 * n.dot(i) * n - i;
        let threshold = (0.9 * ng.dot(i)).min(0.01);
        if ng.dot(r) >= threshold {
            return n;
        }
        let x = (n - n.dot(ng) * ng).normalize();
        let (ix, iz) = (i.dot(x), i.dot(ng));
        let (ix2, iz2) = (ix * ix, iz * iz);
        let a = ix2 + iz2;
        let b = (ix2 * (a - threshold * threshold)).max(0.0).sqrt();
        let c = iz * threshold + a;
        let fac = 0.5 / a;
        let (n1_z2, n2_z2) = (fac * (b + c), fac * (-b + c));
        let mut valid1 = n1_z2 > 1e-5 && n1_z2 <= 1.0 + 1e-5;
        let mut valid2 = n2_z2 > 1e-5 && n2_z2 <= 1.0 + 1e-5;
        let new = if valid1 && valid2 {
            let n1 = ((1.0 - n1_z2).max(0.0).sqrt(), n1_z2.max(0.0).sqrt());
            let n2 = ((1.0 - n2_z2).max(0.0).sqrt(), n2_z2.max(0.0).sqrt());
            let r1 = 2.0 * (n1.0 * ix + n1.1 * iz) * n1.1 - iz;
            let r2 = 2.0 * (n2.0 * ix + n2.1 * iz) * n2.1 - iz;
            valid1 = r1 >= 1e-5;
            valid2 = r2 >= 1e-5;
            if valid1 && valid2 {
                if r1 < r2 {
                    n1
                } else {
                    n2
                }
            } else if r1 > r2 {
                n1
            } else {
                n2
            }
        } else if valid1 || valid2 {
            let z2 = if valid1 { n1_z2 } else { n2_z2 };
            ((1.0 - z2).max(0.0).sqrt(), z2.max(0.0).sqrt())
        } else {
            return ng;
        };
        new.0 * x + new.1 * ng
    }

    /// The side and the shading normal agree with Cycles': seen from behind its winding, a
    /// triangle's normals are turned over together; a shading normal that points below the
    /// surface (normals swinging across a triangle) comes out above it, leaning the way it leaned,
    /// where Cycles' rule puts it wherever that rule turns it; and every other one is Cycles'
    /// within float rounding.
    #[test]
    fn surfaces_face_the_viewer_by_their_winding_as_in_cycles() {
        let ng = Vec3::Z;
        let (mut below, mut checked) = (0, 0);
        for k in 0..2000 {
            let a = k as f32 * 0.61;
            // Views from either side of the triangle, and shading normals all round the sphere
            // but for the ones almost straight through the surface, whose lean is undefined.
            let side = if k % 2 == 0 { 1.0 } else { -1.0 };
            let i = Vec3::new(a.cos() * 0.8, (a * 1.3).sin() * 0.6, side * (0.03 + 0.9 * (k % 13) as f32 / 13.0)).normalize();
            let up = -0.95 + 1.9 * (k % 17) as f32 / 16.0;
            let lean = (1.0 - up * up).sqrt();
            let n = Vec3::new((a * 2.9).cos() * lean, (a * 2.9).sin() * lean, up);
            let (geo, shading) = facing_normals(ng, n, -i);
            assert_eq!(geo, ng * side, "the side is the winding's");
            let seen = n * side;
            assert!(shading.dot(geo) > 0.0, "{shading} is below {geo}");
            let across = |v: Vec3| (v - v.dot(geo) * geo).normalize();
            assert!(across(shading).dot(across(seen)) > 0.9999, "{shading} leans elsewhere than {seen}");
            let cycles = cycles_valid_reflection(geo, i, seen);
            if seen.dot(geo) < 0.0 && cycles.dot(geo) < 0.0 {
                // Cycles keeps a normal below the surface whose mirror of the view clears it, and
                // samples a hemisphere that reaches into the surface; here it is bent up.
                continue;
            }
            below += usize::from(seen.dot(geo) < 0.0);
            assert!(shading.dot(cycles) > 0.9999, "view {i}, normal {seen}: {shading} where Cycles has {cycles}");
            checked += 1;
        }
        assert!(below > 300 && checked > 1200, "{below} normals below the surface of {checked} compared");
    }

    /// A ray through the shared edge or corner of two triangles hits one of them. The patch is a
    /// millimetre's triangles a metre from the rays' origin (the flight helmet's scale), where
    /// Möller–Trumbore in f32 lets rays through edges pass between both.
    #[test]
    fn rays_through_shared_edges_and_corners_hit() {
        let (n, cell) = (24, 1e-3f32);
        let origin = Vec3::new(0.013, -0.21, 1.07);
        let corner = Vec3::new(-0.011, -0.177, 0.126);
        let (u, v) = (Vec3::new(0.93, 0.11, -0.35).normalize(), Vec3::new(-0.2, 0.98, 0.05).normalize());
        let (u, v) = (u * cell, (v - v.dot(u.normalize()) * u.normalize()).normalize() * cell * 0.7);
        let mut mesh = Mesh::default();
        for j in 0..=n {
            for i in 0..=n {
                mesh.positions.push(corner + i as f32 * u + j as f32 * v);
                mesh.normals.push(u.cross(v).normalize());
            }
        }
        for j in 0..n {
            for i in 0..n {
                let k = (j * (n + 1) + i) as u32;
                let w = (n + 1) as u32;
                mesh.indices.extend([k, k + 1, k + w + 1, k, k + w + 1, k + w]);
            }
        }
        let scene = RayScene::new(&mesh).unwrap();
        let (mut rays, mut missed, mut missed_mt) = (0, 0, 0);
        for j in 1..n {
            for i in 1..n {
                let p = corner + i as f32 * u + j as f32 * v;
                // The corner, and points along the three edges that leave it.
                for target in [p, p + 0.37 * u, p + 0.61 * v, p + 0.43 * (u + v)] {
                    let dir = (target - origin).normalize();
                    rays += 1;
                    missed += usize::from(scene.closest_hit(origin, dir, 10.0).is_none());
                    let ray = Ray::new(origin.into(), dir.into(), 0.0, 10.0);
                    missed_mt += usize::from(scene.tris.iter().all(|t| t.intersect(&ray) == f32::INFINITY));
                }
            }
        }
        eprintln!("{rays} rays through edges and corners: {missed} missed (Möller–Trumbore in f32: {missed_mt})");
        assert_eq!(missed, 0, "{missed} of {rays} rays passed between triangles");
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

//! The CPU model of the voxelization, for tests: the GPU's rasterization rules (pixel centres,
//! vertex snapping, the top-left fill rule, perspective-correct depth) and the same bin rule
//! ([`first_bin_behind`]), with the tolerances within which the GPU may differ
//! ([`DEPTH_TOLERANCE`], [`COVERAGE_TOLERANCE_PX`]) and the columns they make ambiguous.

use glam::Vec3;

use super::layout::first_bin_behind;
use crate::bounds::BinRange;
use crate::camera::View;
use crate::scene::Mesh;
use crate::settings::validate_bins;
use crate::voxel_plan::VoxelDraws;

/// Relative error allowed between the GPU's and the CPU's interpolated view depth: a few ulps of
/// the perspective-correct 1/w interpolation in f32.
pub const DEPTH_TOLERANCE: f32 = 4e-5;
/// Distance from a triangle edge, in pixels, within which GPU and CPU may disagree on coverage:
/// twice the 1/256-pixel vertex snapping.
pub const COVERAGE_TOLERANCE_PX: f64 = 2.0 / 256.0;

/// The CPU model's grid, and which columns floating-point differences may legitimately change.
pub struct CpuVoxels {
    /// The grid in the raw-dump layout: every bit the GPU must set.
    pub words: Vec<u32>,
    /// Every bit the GPU may set: `words` and, for shells, the bins up to the farthest end the
    /// GPU's `fwidth` allows. Equal to `words` where there are no shells.
    pub upper: Vec<u32>,
    /// Per pixel: some fragment lay within [`COVERAGE_TOLERANCE_PX`] of a triangle edge, or its
    /// bin decision would change within [`DEPTH_TOLERANCE`] of its depth. Everywhere else the GPU
    /// must match bit for bit.
    pub ambiguous: Vec<bool>,
}

/// CPU model of the voxelization, for tests: rasterizes `mesh` as the GPU does (pixel centres,
/// vertices snapped to 1/256 pixel, the top-left fill rule, perspective-correct depth) and flips
/// parity by the same bin rule, every triangle in one parity layer: plain parity, what
/// [`crate::geometry::SceneGeometry::upload_plain`] voxelizes. `unclipped_near` must match the GPU pass's.
pub fn voxelize_cpu(mesh: &Mesh, view: &View, range: BinRange, bins: u32, unclipped_near: bool) -> CpuVoxels {
    voxelize_cpu_plan(mesh, &VoxelDraws::parity_only(&mesh.indices), view, range, bins, unclipped_near, &CpuShell::default())
}

/// The shell rule's inputs that are not in the mesh (see `fs_shell` in voxelize.wgsl).
#[derive(Clone, Copy, Debug, Default)]
pub struct CpuShell {
    /// The frame's `shell_min` (one point step, or 0).
    pub min: f32,
    /// `--thickness`, if given.
    pub thickness: Option<f32>,
}

/// CPU model of the robust voxelization of `draws` (from [`VoxelDraws::plan`]): each parity layer
/// on its own, its tail clipped where the layer says so, united by OR, then the sheets' shells. A
/// shell's far end depends on the GPU's `fwidth`, which the model bounds; columns where the bound
/// leaves the end bin open are ambiguous.
pub fn voxelize_cpu_plan(
    mesh: &Mesh,
    draws: &VoxelDraws,
    view: &View,
    range: BinRange,
    bins: u32,
    unclipped_near: bool,
    shell: &CpuShell,
) -> CpuVoxels {
    validate_bins(bins).expect("valid bins");
    let (w, h) = (view.width, view.height);
    let words = (bins / 32) as usize;
    let mut grid = vec![0u32; (w * h) as usize * words];
    let mut ambiguous = vec![false; (w * h) as usize];
    let triangles = |r: &std::ops::Range<u32>| -> Vec<[Vec3; 3]> {
        draws.indices[r.start as usize..r.end as usize]
            .chunks_exact(3)
            .map(|t| [0, 1, 2].map(|k| view.view_from_world.transform_point3(mesh.positions[t[k] as usize])))
            .collect()
    };
    // Every covered fragment of `tris`, with the ambiguity rule shared by parity and shells.
    // `fwidth` only for shells, whose far end depends on it.
    let fragments = |tris: &[[Vec3; 3]], fwidth: bool, ambiguous: &mut Vec<bool>, f: &mut dyn FnMut(usize, f32, (f32, f32))| {
        for tri_vs in tris {
            for poly in clip_in_front(tri_vs) {
                rasterize(view, &poly, fwidth, |x, y, depth, edge_distance_px, fwidth| {
                    let p = (y * w + x) as usize;
                    if depth.is_nan() {
                        // Just outside the triangle: the GPU may still cover it.
                        ambiguous[p] = true;
                        return;
                    }
                    let tol = DEPTH_TOLERANCE * depth;
                    let near_edge = edge_distance_px < COVERAGE_TOLERANCE_PX;
                    let bin_tie = first_bin_behind(range, bins, depth - tol) != first_bin_behind(range, bins, depth + tol);
                    let near_tie = !unclipped_near && (depth - view.camera.near).abs() < tol;
                    ambiguous[p] |= near_edge || bin_tie || near_tie;
                    if !unclipped_near && depth < view.camera.near {
                        return;
                    }
                    f(p, depth, fwidth);
                });
            }
        }
    };
    for layer in &draws.plan.layers {
        let mut flips = vec![0u32; (w * h) as usize * words];
        fragments(&triangles(&layer.range), false, &mut ambiguous, &mut |p, depth, _| {
            let first = first_bin_behind(range, bins, depth);
            if first < bins {
                flips[p * words + (first / 32) as usize] ^= 1 << (first % 32);
            }
        });
        for (p, column) in flips.chunks_exact(words).enumerate() {
            let total: u32 = column.iter().map(|f| f.count_ones()).sum();
            let last = column.iter().enumerate().rev().find(|(_, &f)| f != 0).map(|(k, f)| k as u32 * 32 + 31 - f.leading_zeros());
            let tail = match last {
                Some(last) if layer.clip && total % 2 == 1 => last,
                _ => bins,
            };
            // Parity to occupancy: a running XOR along depth, cut at the tail.
            let mut parity = false;
            for (k, word) in column.iter().enumerate() {
                let mut out = 0u32;
                for b in 0..32 {
                    parity ^= (word >> b) & 1 == 1;
                    out |= ((parity && (k as u32 * 32 + b) < tail) as u32) << b;
                }
                grid[p * words + k] |= out;
            }
        }
    }
    let bin_size = (range.far - range.near) / bins as f32;
    let rule = shell.thickness.unwrap_or((2.0 * bin_size).max(shell.min));
    let mut upper = grid.clone();
    let mut shell_ambiguous = vec![false; ambiguous.len()];
    fragments(&triangles(&draws.plan.shell), true, &mut ambiguous, &mut |p, depth, (fw_lo, fw_hi)| {
        let first = first_bin_behind(range, bins, depth);
        let end_for = |t: f32| first_bin_behind(range, bins, depth + rule.max(t)).max(first + 1).min(bins);
        // The float error of d + T: bins within it of the end are the GPU's to round either way.
        let tol = DEPTH_TOLERANCE * (depth + rule.max(fw_hi));
        let (end, end_hi) = (end_for(fw_lo - tol), end_for(fw_hi + tol));
        if first_bin_behind(range, bins, depth + rule - tol) != first_bin_behind(range, bins, depth + rule + tol) {
            shell_ambiguous[p] = true;
        }
        for b in first..end {
            grid[p * words + (b / 32) as usize] |= 1 << (b % 32);
        }
        for b in first..end_hi {
            upper[p * words + (b / 32) as usize] |= 1 << (b % 32);
        }
    });
    for (a, s) in ambiguous.iter_mut().zip(shell_ambiguous) {
        *a |= s;
    }
    CpuVoxels { words: grid, upper, ambiguous }
}

/// The smallest and largest `fwidth` the GPU may compute for the depth `at(dx, dy)` at a pixel
/// offset `(dx, dy)` from the pixel (see [`rasterize`]).
fn fwidth_bounds(at: impl Fn(f64, f64) -> f64) -> (f32, f32) {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for oy in [-1.0, 0.0, 1.0] {
        for ox in [-1.0, 0.0, 1.0] {
            let ddx = [(at(ox + 1.0, oy) - at(ox, oy)).abs(), (at(ox, oy) - at(ox - 1.0, oy)).abs()];
            let ddy = [(at(ox, oy + 1.0) - at(ox, oy)).abs(), (at(ox, oy) - at(ox, oy - 1.0)).abs()];
            for a in ddx {
                for b in ddy {
                    lo = lo.min(a + b);
                    hi = hi.max(a + b);
                }
            }
        }
    }
    (lo as f32, hi as f32)
}

/// Clips a view-space triangle to the half-space in front of the camera (depth ≥ ε), as the
/// GPU's clipper does with w > 0; returns it as a fan of triangles.
fn clip_in_front(tri: &[Vec3; 3]) -> Vec<[Vec3; 3]> {
    const MIN_DEPTH: f32 = 1e-5;
    let inside = |p: &Vec3| -p.z >= MIN_DEPTH;
    if tri.iter().all(inside) {
        return vec![*tri];
    }
    let mut poly = Vec::new();
    for i in 0..3 {
        let (a, b) = (tri[i], tri[(i + 1) % 3]);
        if inside(&a) {
            poly.push(a);
        }
        if inside(&a) != inside(&b) {
            let t = ((-a.z - MIN_DEPTH) / (b.z - a.z)).clamp(0.0, 1.0);
            poly.push(a + (b - a) * t);
        }
    }
    (1..poly.len().saturating_sub(1)).map(|j| [poly[0], poly[j], poly[j + 1]]).collect()
}

/// Calls `f(x, y, depth_vs, distance to the nearest edge in pixels, fwidth)` for every pixel whose
/// centre the view-space triangle covers. With `want_fwidth`, `fwidth` bounds the GPU's
/// `fwidth(depth)`: the smallest and largest sum of forward or backward differences in x and y,
/// on the triangle's plane, over the pixel's 3 × 3 neighbourhood (the GPU differences within a
/// 2 × 2 quad, perhaps a neighbour's row or column); else it is (0, 0). Pixels just outside the
/// triangle (within [`COVERAGE_TOLERANCE_PX`]) are reported with a NaN depth, since the GPU may
/// cover them.
fn rasterize(view: &View, tri_vs: &[Vec3; 3], want_fwidth: bool, mut f: impl FnMut(u32, u32, f32, f64, (f32, f32))) {
    let (w, h) = (view.width as f64, view.height as f64);
    // Screen position from the same clip matrix the GPU uses, snapped to 1/256 pixel.
    let snap = |v: f64| (v * 256.0).round() / 256.0;
    let mut s = [[0f64; 2]; 3];
    // Attributes are interpolated from the unsnapped positions, as the GPU's plane equations are.
    let mut exact = [[0f64; 2]; 3];
    let mut inv_w = [0f64; 3];
    for i in 0..3 {
        let clip = view.clip_from_view * tri_vs[i].extend(1.0);
        let ndc = (clip.x / clip.w, clip.y / clip.w);
        exact[i] = [(ndc.0 as f64 + 1.0) * 0.5 * w, (1.0 - ndc.1 as f64) * 0.5 * h];
        s[i] = exact[i].map(snap);
        inv_w[i] = 1.0 / clip.w as f64;
    }
    let edge = |a: [f64; 2], b: [f64; 2], p: [f64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
    let area = edge(s[0], s[1], s[2]);
    if area == 0.0 {
        return;
    }
    // Orient positively so one fill rule serves both windings.
    let order = if area < 0.0 { [0, 2, 1] } else { [0usize, 1, 2] };
    let v = order.map(|i| s[i]);
    let ve = order.map(|i| exact[i]);
    let area_exact = edge(ve[0], ve[1], ve[2]);
    let iw = order.map(|i| inv_w[i]);
    // Top-left rule, framebuffer y down: a sample exactly on an edge belongs to the triangle only
    // if the edge is a top edge (horizontal, interior below) or a left edge (interior to its right).
    let owns_ties = |a: [f64; 2], b: [f64; 2]| (a[1] == b[1] && b[0] > a[0]) || b[1] < a[1];
    let edges = [(v[1], v[2]), (v[2], v[0]), (v[0], v[1])];
    let ties = edges.map(|(a, b)| owns_ties(a, b));
    let lens = edges.map(|(a, b)| ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt());
    let min_x = v.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min).floor().max(0.0) as u32;
    let max_x = v.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max).ceil().min(w) as u32;
    let min_y = v.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min).floor().max(0.0) as u32;
    let max_y = v.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max).ceil().min(h) as u32;
    for y in min_y..max_y {
        for x in min_x..max_x {
            let p = [x as f64 + 0.5, y as f64 + 0.5];
            let e = edges.map(|(a, b)| edge(a, b, p));
            let inside = (0..3).all(|i| e[i] > 0.0 || (e[i] == 0.0 && ties[i]));
            let distance = (0..3).map(|i| e[i].abs() / lens[i]).fold(f64::INFINITY, f64::min);
            // The edge function of edge i is the barycentric weight of the vertex opposite it,
            // times the area.
            let depth_at = |p: [f64; 2]| {
                let l = [edge(ve[1], ve[2], p), edge(ve[2], ve[0], p), edge(ve[0], ve[1], p)].map(|ei| ei / area_exact);
                1.0 / (l[0] * iw[0] + l[1] * iw[1] + l[2] * iw[2])
            };
            let depth = depth_at(p);
            let fwidth = if want_fwidth { fwidth_bounds(|dx, dy| depth_at([p[0] + dx, p[1] + dy])) } else { (0.0, 0.0) };
            if inside {
                f(x, y, depth as f32, distance, fwidth);
            } else if (0..3).all(|i| e[i] / lens[i] > -COVERAGE_TOLERANCE_PX) {
                f(x, y, f32::NAN, distance, fwidth);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec2;

    use super::*;
    use crate::camera::Camera;

    /// The shape of one voxel in view space (§5): the frustum piece between the pixel's four corner
    /// rays and the bin's front and back depths.
    #[derive(Clone, Copy, Debug)]
    struct VoxelGeometry {
        /// Corners: `[front: (x0,y0), (x1,y0), (x1,y1), (x0,y1); back: same]`, view space.
        corners: [Vec3; 8],
        /// Face centres, outward unit normals and areas, in the order front, back, left, right,
        /// top, bottom (front faces the camera).
        face_centers: [Vec3; 6],
        face_normals: [Vec3; 6],
        face_areas: [f32; 6],
        /// Front and back view depth: the bin's depth extent.
        depth_extent: (f32, f32),
    }

    /// Faces of a voxel as corner indices, wound so that the cross product of the diagonals points
    /// outward: front, back, left (−x), right (+x), top (+y in view, image up), bottom.
    const VOXEL_FACES: [[usize; 4]; 6] = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 4, 7, 3], [1, 2, 6, 5], [0, 1, 5, 4], [3, 7, 6, 2]];

    /// The world-space (equally, view-space: the view is rigid) geometry of voxel `(x, y, bin)`, from
    /// the inverse projection of the pixel's corners at the bin's front and back depths (§5).
    fn voxel_geometry(view: &View, range: BinRange, bins: u32, x: u32, y: u32, bin: u32) -> VoxelGeometry {
        let dz = (range.far - range.near) / bins as f32;
        let (d0, d1) = (range.near + bin as f32 * dz, range.near + (bin + 1) as f32 * dz);
        let (x0, y0, x1, y1) = (x as f32, y as f32, (x + 1) as f32, (y + 1) as f32);
        let quad = [Vec2::new(x0, y0), Vec2::new(x1, y0), Vec2::new(x1, y1), Vec2::new(x0, y1)];
        let mut corners = [Vec3::ZERO; 8];
        for (i, q) in quad.iter().enumerate() {
            corners[i] = view.ray_vs(*q) * d0;
            corners[i + 4] = view.ray_vs(*q) * d1;
        }
        let mut g = VoxelGeometry {
            corners,
            face_centers: [Vec3::ZERO; 6],
            face_normals: [Vec3::ZERO; 6],
            face_areas: [0.0; 6],
            depth_extent: (d0, d1),
        };
        for (f, idx) in VOXEL_FACES.iter().enumerate() {
            let [a, b, c, d] = idx.map(|i| corners[i]);
            // A planar quad's area is half the cross product of its diagonals.
            let n2 = (c - a).cross(d - b);
            g.face_areas[f] = 0.5 * n2.length();
            g.face_normals[f] = n2.normalize();
            g.face_centers[f] = 0.25 * (a + b + c + d);
        }
        g
    }

    #[test]
    fn voxel_geometry_matches_the_pixel_footprint() {
        let cam = Camera { eye: Vec3::ZERO, target: -Vec3::Z, up: Vec3::Y, fov_y_deg: 90.0, near: 1.0, far: 11.0 };
        let view = View::new(cam, 100, 100);
        let g = voxel_geometry(&view, BinRange { near: 1.0, far: 11.0 }, 10, 50, 50, 3);
        // fov 90°: the image plane at depth d is 2d wide, so a pixel is 0.02·d on a side.
        assert_eq!(g.depth_extent, (4.0, 5.0));
        assert!((g.face_areas[0] - (0.08f32).powi(2)).abs() < 1e-6);
        assert!((g.face_areas[1] - (0.10f32).powi(2)).abs() < 1e-6);
        assert!((g.face_normals[0] - Vec3::Z).length() < 1e-3, "front faces the camera: {}", g.face_normals[0]);
        assert!((g.face_normals[1] + Vec3::Z).length() < 1e-3);
        // Side faces: trapezoids of parallel sides 0.08 and 0.10, about 1 deep.
        for f in 2..6 {
            assert!((g.face_areas[f] - 0.09).abs() < 1e-3, "face {f}: {}", g.face_areas[f]);
        }
        assert!(g.face_normals[2].x < -0.99 && g.face_normals[3].x > 0.99);
        assert!(g.face_normals[4].y > 0.99 && g.face_normals[5].y < -0.99, "top is image-up");
        // The front corners lie on the pixel's corner rays at the bin's front depth; the front
        // face's centre on the ray through the pixel's centre.
        assert!((g.corners[0] - view.ray_vs(Vec2::new(50.0, 50.0)) * 4.0).length() < 1e-6);
        assert!((g.face_centers[0] - view.ray_vs(Vec2::new(50.5, 50.5)) * 4.0).length() < 1e-6);
    }
}

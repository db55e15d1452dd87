//! The occlusion pass's exact traversal against a CPU model on random voxel grids, and the column
//! pyramid against its CPU reduction.
//!
//! The CPU model is brute force and shares nothing with the shader's Hi-Z loop: it visits every
//! pixel whose voxel footprint (a square VOXEL_FOOTPRINT_PX wide about its centre) the projected
//! segment crosses (Liang–Barsky clipping per pixel), takes the segment's depth interval inside
//! that square, and looks at every bin of that interval whose centre lies above the tangent plane.
//! Where the first such occupied bin is one of the first two bins of the face the pixel shows (the
//! G-buffer's depth), the segment passes when it lies in front of that face's plane (the G-buffer's
//! geometric normal) at both ends of its part in the square. It runs twice, with every boundary
//! test loosened and tightened by a small margin; a query on which the two disagree lies on a tie
//! (a footprint's corner, a bin boundary, a voxel centre on the tangent plane, a face's plane) and
//! is left out. Every other query must agree with the GPU
//! in hit or miss, and in the voxel hit first.

mod common;

use glam::{Vec2, Vec3};
use vsao::settings::{Estimator, Traversal};
use vsao::testing::occlusion::{TraceQuery, SELF_MARGIN_BINS, VOXEL_FOOTPRINT_PX};
use vsao::BinRange;
use vsao::{Method, SceneGeometry, Settings, View};

/// xorshift64*: a fixed, dependency-free random stream for the grids and queries.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn sphere(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.unit(), self.unit(), self.unit()) * 2.0 - 1.0;
            if (0.01..1.0).contains(&v.length_squared()) {
                return v.normalize();
            }
        }
    }
}

/// The grid the CPU model reads: the raw-dump layout, the view and the bin range, and the faces
/// the G-buffer holds: each pixel's view depth (0 on background) and geometric normal.
struct Grid<'a> {
    raw: &'a [u32],
    view: &'a View,
    range: BinRange,
    bins: u32,
    depth: &'a [f32],
    geometric_normals: &'a [Vec3],
}

impl Grid<'_> {
    fn occupied(&self, x: u32, y: u32, bin: u32) -> bool {
        let words = self.bins / 32;
        (self.raw[((y * self.view.width + x) * words + bin / 32) as usize] >> (bin % 32)) & 1 == 1
    }
}

/// What the CPU model found: the first voxel the segment passes through, and whether another hit
/// pixel is entered within the margin of it (which one is first is then a tie).
#[derive(Clone, Copy, Debug, PartialEq)]
struct CpuHit {
    first: Option<(u32, u32, u32)>,
    ambiguous: bool,
    /// Whether the face test let the segment pass a pixel whose voxels it met.
    cleared: bool,
}

/// The first voxel the segment p → p + R·dir passes through, above the tangent plane of (p, n),
/// as the CPU model sees it with every boundary moved by `margin` (> 0 loosens, < 0 tightens).
fn cpu_trace(g: &Grid, p: Vec3, n: Vec3, dir: Vec3, radius: f32, margin: f64) -> CpuHit {
    let (p, n, dir) = (p.as_dvec3(), n.as_dvec3(), dir.as_dvec3());
    let near = g.range.near as f64;
    let dz = (g.range.far as f64 - near) / g.bins as f64;
    let mut q = p + dir * radius as f64;
    let z0 = -p.z;
    let mut z1 = -q.z;
    if z1 < near {
        if z0 <= near {
            return CpuHit { first: None, ambiguous: false, cleared: false };
        }
        q = p + dir * (radius as f64 * (z0 - near) / (z0 - z1));
        z1 = near;
    }
    let t = g.view.tan_half_fov().as_dvec2();
    let (w, h) = (g.view.width as f64, g.view.height as f64);
    let project = |v: glam::DVec3| {
        let d = -v.z;
        glam::DVec2::new((v.x / (d * t.x) + 1.0) * 0.5 * w, (1.0 - v.y / (d * t.y)) * 0.5 * h)
    };
    let (s0, s1) = (project(p), project(q));
    let d = s1 - s0;
    let (k0, k1) = (1.0 / z0, 1.0 / z1);
    let depth_at = |sigma: f64| 1.0 / (k0 + (k1 - k0) * sigma);
    let lo = s0.min(s1).floor().max(glam::DVec2::ZERO);
    let hi = s0.max(s1).floor().min(glam::DVec2::new(w - 1.0, h - 1.0));
    // Pixel-margin and bin-margin of the loosened/tightened model, and the face test's margin
    // relative to the face's depth.
    let (m_px, m_bin, m_plane, m_face) = (margin * 4e-3, margin * 2e-3, margin * 2e-3, margin * 1e-4);
    let mut candidates: Vec<(f64, (u32, u32, u32))> = Vec::new();
    let mut cleared = false;
    for y in lo.y as u32..=hi.y as u32 {
        for x in lo.x as u32..=hi.x as u32 {
            // Liang–Barsky: the σ interval of the segment inside the footprint (grown by m_px).
            let (mut a, mut b) = (0.0f64, 1.0f64);
            let mut inside = true;
            let half = 0.5 * VOXEL_FOOTPRINT_PX as f64;
            for (s, dd, c) in [(s0.x, d.x, x as f64 + 0.5), (s0.y, d.y, y as f64 + 0.5)] {
                let (min, max) = (c - half - m_px, c + half + m_px);
                if dd.abs() < 1e-12 {
                    inside &= s >= min && s <= max;
                    continue;
                }
                let (t0, t1) = ((min - s) / dd, (max - s) / dd);
                a = a.max(t0.min(t1));
                b = b.min(t0.max(t1));
            }
            // Off the screen the traversal stops: nothing beyond the screen's edge is looked at.
            let exit_screen = screen_exit(s0, d, w, h);
            b = b.min(exit_screen + margin * 1e-4);
            if !inside || a > b || (margin < 0.0 && b - a < 1e-9) {
                continue;
            }
            let (za, zb) = (depth_at(a), depth_at(b));
            let (zlo, zhi) = (za.min(zb), za.max(zb));
            let b0 = ((zlo - near) / dz - m_bin).floor().max(0.0) as i64;
            let b1 = (((zhi - near) / dz + m_bin).floor() as i64).min(g.bins as i64 - 1);
            // The tangent plane meets the column's centre ray at depth h/g; a bin may occlude when
            // its centre is in front of that (seen from the plane's upper side) by more than the
            // shader's SELF_MARGIN_BINS.
            let ray = g.view.ray_vs(Vec2::new(x as f32 + 0.5, y as f32 + 0.5)).as_dvec3();
            let (gr, hp) = (ray.dot(n), p.dot(n));
            let bins: Box<dyn Iterator<Item = i64>> = if z1 > z0 { Box::new(b0..=b1) } else { Box::new((b0..=b1).rev()) };
            for bin in bins {
                let zc = near + (bin as f64 + 0.5) * dz;
                let above = if gr == 0.0 { hp < 0.0 } else { (hp / gr - zc) * -gr.signum() / dz > SELF_MARGIN_BINS as f64 - m_plane };
                if above && g.occupied(x, y, bin as u32) {
                    if passes_in_front_of_face(g, (x, y, bin), [s0 + d * a, s0 + d * b], [za, zb], m_bin, m_face) {
                        cleared = true;
                    } else {
                        candidates.push((a, (x, y, bin as u32)));
                    }
                    break;
                }
            }
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Two hit pixels entered within the pixel margin of each other (in σ): which is first is a tie.
    let sigma_margin = 4e-3 / d.length().max(1e-12);
    let ambiguous = candidates.len() > 1 && candidates[1].0 - candidates[0].0 < sigma_margin;
    CpuHit { first: candidates.first().map(|c| c.1), ambiguous, cleared }
}

/// Whether a segment whose part in pixel (x, y)'s footprint runs from screen point `ends[0]` at
/// view depth `depths[0]` to `ends[1]` at `depths[1]`, and meets `bin` there, misses the face the
/// pixel shows: the bin is one of the face's first two (the bin of its depth and the next) and both
/// ends lie in front of its plane. The margins loosen (> 0: fewer segments pass) or tighten.
fn passes_in_front_of_face(
    g: &Grid,
    (x, y, bin): (u32, u32, i64),
    ends: [glam::DVec2; 2],
    depths: [f64; 2],
    m_bin: f64,
    m_face: f64,
) -> bool {
    let i = (y * g.view.width + x) as usize;
    let depth = g.depth[i] as f64;
    if depth <= 0.0 {
        return false;
    }
    let near = g.range.near as f64;
    let dz = (g.range.far as f64 - near) / g.bins as f64;
    let f = (depth - near) / dz;
    if (bin as f64) < (f + m_bin).floor() || (bin as f64) > (f - m_bin).floor() + 1.0 {
        return false;
    }
    let n = g.geometric_normals[i].as_dvec3();
    let face = g.view.ray_vs(Vec2::new(x as f32 + 0.5, y as f32 + 0.5)).as_dvec3() * depth;
    let at = |k: usize| g.view.ray_vs(ends[k].as_vec2()).as_dvec3() * depths[k];
    (0..2).all(|k| (at(k) - face).dot(n) > m_face * depth)
}

/// The σ at which the screen-space segment s0 + σ·d leaves the image (1 if it does not).
fn screen_exit(s0: glam::DVec2, d: glam::DVec2, w: f64, h: f64) -> f64 {
    let mut exit = 1.0f64;
    for (s, dd, max) in [(s0.x, d.x, w), (s0.y, d.y, h)] {
        if dd > 0.0 {
            exit = exit.min((max - s) / dd);
        } else if dd < 0.0 {
            exit = exit.min(-s / dd);
        }
    }
    exit
}

/// A random grid: sparse single voxels plus a few solid blocks, so that segments both cross empty
/// space in large cells and stop at small occluders.
fn random_grid(rng: &mut Rng, w: u32, h: u32, bins: u32) -> Vec<u32> {
    let words = bins / 32;
    let mut raw = vec![0u32; (w * h * words) as usize];
    let mut set = |x: u32, y: u32, b: u32| raw[((y * w + x) * words + b / 32) as usize] |= 1 << (b % 32);
    for _ in 0..(w * h * bins / 150) {
        set(rng.next() as u32 % w, rng.next() as u32 % h, rng.next() as u32 % bins);
    }
    for _ in 0..40 {
        let (x0, y0, b0) = (rng.next() as u32 % w, rng.next() as u32 % h, rng.next() as u32 % bins);
        let (sx, sy, sb) = (1 + rng.next() as u32 % 8, 1 + rng.next() as u32 % 8, 1 + rng.next() as u32 % 24);
        for y in y0..(y0 + sy).min(h) {
            for x in x0..(x0 + sx).min(w) {
                for b in b0..(b0 + sb).min(bins) {
                    set(x, y, b);
                }
            }
        }
    }
    raw
}

#[test]
fn exact_traversal_matches_the_cpu_model_on_random_grids() {
    let mut r = common::renderer();
    let (w, h) = (96, 64);
    let cam = common::camera(Vec3::new(0.0, 3.5, 4.5), Vec3::ZERO, 50.0, 1.0, 12.0);
    let view = View::new(cam, w, h);
    // A curved solid: its pixels' faces turn from one to the next, so that a segment leaving one
    // meets its neighbours' faces above its own tangent plane.
    let mesh = vsao::scene::shapes::torus(Vec3::ZERO, 1.6, 0.7, 64, 32);
    let geometry = SceneGeometry::upload(r.context(), &mesh).unwrap();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut checked, mut ties, mut hits, mut cleared) = (0usize, 0usize, 0usize, 0usize);
    for (bins, radius) in [(128u32, 1.5f32), (256, 0.6), (64, 3.0)] {
        let s = Settings {
            bins,
            radius,
            traversal: Traversal::Exact,
            estimator: Estimator::Visibility,
            samples: 1,
            guard_band: Some(0.0),
            // The depth range is the scene's, whatever the view sees, and holds the random voxels.
            depth_range: vsao::settings::DepthRange::FitScene,
            ..Settings::default()
        };
        r.render(&vsao::FrameInput::new(&geometry, &view, &s, Method::VsaoFull)).unwrap();
        // The torus's own voxels and random ones: segments meet the faces the G-buffer holds (the
        // face test) as well as voxels no face explains.
        let (solid, range) = r.last_frame().read_voxels().unwrap();
        let raw: Vec<u32> = random_grid(&mut rng, w, h, bins).iter().zip(&solid).map(|(a, b)| a | b).collect();
        vsao::testing::load_voxels(&mut r, &raw).unwrap();
        assert_eq!(
            r.last_frame().read_pyramid().unwrap(),
            vsao::testing::pyramid::reduce_cpu(&raw, w, h, bins),
            "{bins} bins: the pyramid"
        );
        let (depth, geometric_normals) = (r.last_frame().read_depth().unwrap().value, r.last_frame().read_geometric_normals().unwrap());
        let grid = Grid { raw: &raw, view: &view, range, bins, depth: &depth, geometric_normals: &geometric_normals };
        // Half the segments start on the torus's faces, as the occlusion pass's do; half anywhere.
        let surface: Vec<u32> = (0..w * h).filter(|&i| depth[i as usize] > 0.0).collect();
        let on_face = |rng: &mut Rng| {
            let i = surface[rng.next() as usize % surface.len()];
            let (p, n) = (view.position_vs(i % w, i / w, depth[i as usize]), geometric_normals[i as usize].normalize());
            let dir = rng.sphere();
            TraceQuery { p, n, dir: if dir.dot(n) < 0.0 { -dir } else { dir } }
        };
        let queries: Vec<TraceQuery> = (0..4000)
            .map(|k| {
                if k % 2 == 0 {
                    return on_face(&mut rng);
                }
                let px = Vec2::new(rng.unit() * w as f32, rng.unit() * h as f32);
                let depth = range.near + (0.05 + 0.9 * rng.unit()) * (range.far - range.near);
                let p = view.ray_vs(px) * depth;
                let n = rng.sphere();
                let n = if n.dot(-p) < 0.0 { -n } else { n };
                let dir = rng.sphere();
                let dir = if dir.dot(n) < 0.0 { -dir } else { dir };
                TraceQuery { p, n, dir }
            })
            .collect();
        let gpu = vsao::testing::trace_segments(&r, &queries).unwrap();
        // No traversal may end at the shader's MAX_TRAVERSAL_CELLS cap, which would cut it short.
        let most = gpu.iter().map(|g| g.cells).max().unwrap();
        let cap = vsao::testing::occlusion::MAX_TRAVERSAL_CELLS;
        assert!(most < cap, "{bins} bins, R = {radius}: a traversal visited {most} cells, the cap of {cap}");
        for (q, got) in queries.iter().zip(&gpu) {
            let loose = cpu_trace(&grid, q.p, q.n, q.dir, radius, 1.0);
            let tight = cpu_trace(&grid, q.p, q.n, q.dir, radius, -1.0);
            if (loose.first, loose.ambiguous) != (tight.first, tight.ambiguous) || loose.ambiguous {
                ties += 1;
                continue;
            }
            checked += 1;
            hits += loose.first.is_some() as usize;
            cleared += (loose.cleared && tight.cleared) as usize;
            assert_eq!(got.hit, loose.first, "{bins} bins, R = {radius}: {q:?}");
        }
    }
    eprintln!("{checked} queries agree ({hits} hits, {cleared} cleared by a face), {ties} ties left out");
    assert!(hits > checked / 5 && hits < checked * 4 / 5, "the grids must give both hits and misses: {hits} of {checked}");
    // About 1 in 100 here; the test must exercise the face test on at least 1 in 200.
    assert!(cleared * 200 > checked, "the faces must clear some segments: {cleared} of {checked}");
    // Ties are segments within 0.004 px of a pixel corner or 0.002 bins of a bin boundary.
    assert!(ties * 100 < checked, "{ties} ties among {checked} queries");
}

/// The occlusion pass's per-pixel loop (every direction of a pixel in one loop, the directions'
/// azimuths carried by a rotation, pipelines specialised on the settings) gives the AO of its
/// directions traversed one by one through the test entry. The two differ only where a direction's
/// few ulps of rotation drift (sampling.rs) or of arithmetic order move a segment across a tie: a
/// pixel corner or a bin boundary, which the random-grid test above finds in under 1% of segments.
#[test]
fn the_occlusion_loop_gives_the_ao_of_its_directions_one_by_one() {
    let mut r = common::renderer();
    let scene = vsao::scene::builtin("default").unwrap();
    let (w, h) = (48, 36);
    let view = View::new(scene.camera.unwrap(), w, h);
    let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
    let s = Settings { radius: 3.0, denoise: 0, guard_band: Some(0.0), ..Settings::default() };
    r.render(&vsao::FrameInput::new(&geometry, &view, &s, Method::VsaoFull)).unwrap();
    let ao = r.last_frame().read_ao().unwrap();
    let depth = r.last_frame().read_depth().unwrap();
    let normals = r.last_frame().read_normals().unwrap();
    let mut queries = Vec::new();
    let mut pixels = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if !depth.covered[i] {
                continue;
            }
            let p = view.position_vs(x, y, depth.value[i]);
            let n = normals[i].normalize();
            let basis = vsao::testing::sampling::tangent_frame(n);
            let jitter = vsao::testing::sampling::gpu_pixel_jitter(x, y, s.seed);
            queries.extend((0..s.samples).map(|k| TraceQuery {
                p,
                n,
                dir: basis * vsao::testing::sampling::cosine_direction(k, s.samples, jitter),
            }));
            pixels.push(i);
        }
    }
    let hits = vsao::testing::trace_segments(&r, &queries).unwrap();
    let (mut differ, mut occluded) = (0, 0);
    for (k, &i) in pixels.iter().enumerate() {
        let blocked = hits[k * s.samples as usize..(k + 1) * s.samples as usize].iter().filter(|t| t.blocked()).count();
        let one_by_one = 1.0 - blocked as f32 / s.samples as f32;
        occluded += (blocked > 0) as usize;
        let d = (ao.value[i] - one_by_one).abs();
        if d > 1e-6 {
            differ += 1;
            assert!(d <= 1.0 / s.samples as f32 + 1e-6, "pixel {i}: {} against {one_by_one}: more than one direction apart", ao.value[i]);
        }
    }
    eprintln!("{} pixels, {occluded} occluded, {differ} differ by one direction", pixels.len());
    assert!(occluded * 4 > pixels.len(), "the view must hold occlusion: {occluded} of {} pixels", pixels.len());
    assert!(differ * 100 <= pixels.len(), "{differ} of {} pixels differ", pixels.len());
}

//! The multiresolution stages against CPU models on small images.

mod common;

use glam::Vec3;
use vsao::scene::{builtin, shapes};
use vsao::testing::multires::{MultiresLayout, COVERED, MARKED, OTHER_SURFACE_WEIGHT, SAME_SURFACE_COS, SAME_SURFACE_RELATIVE, VALID};
use vsao::{Camera, Method, Renderer, SceneGeometry, Settings, View};

fn run(r: &mut Renderer, mesh: &vsao::Mesh, view: &View, s: &Settings) -> (MultiresLayout, Vec<[f32; 4]>) {
    let geometry = SceneGeometry::upload(r.context(), mesh).unwrap();
    r.render(&vsao::FrameInput::new(&geometry, view, s, Method::Vsao)).unwrap();
    r.last_frame().read_multires().unwrap()
}

fn flags(t: &[f32; 4]) -> u32 {
    t[3] as u32
}

/// Kim et al.'s κ on a sphere of radius ρ is ∓1/ρ: seen from outside (normals spreading) it is
/// convex and the concave metric is 0; from inside (normals converging) it is R/ρ.
#[test]
fn curvature_sign_on_convex_and_concave_spheres() {
    let mut r = common::renderer();
    let radius = 1.0;
    let s = Settings { radius, samples: 4, ..Settings::paper() };
    let sphere = shapes::uv_sphere(Vec3::ZERO, 5.0, 128, 64);
    // Convex: from outside.
    let outside = View::new(
        Camera { eye: Vec3::new(0.0, 0.0, 15.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 30.0, near: 1.0, far: 40.0 },
        64,
        64,
    );
    let (layout, t) = run(&mut r, &sphere, &outside, &s);
    let level0: Vec<&[f32; 4]> = (0..64 * 64).map(|i| &t[i]).filter(|t| flags(t) & COVERED != 0).collect();
    assert!(level0.len() > 1000);
    let worst = level0.iter().map(|t| t[0]).fold(0.0, f32::max);
    assert!(worst < 1e-3, "a convex sphere shows concave curvature {worst}");
    // Concave: from inside, looking at the far wall.
    let inside = View::new(
        Camera { eye: Vec3::new(0.3, 0.2, 2.0), target: Vec3::new(0.0, 0.0, -5.0), up: Vec3::Y, fov_y_deg: 40.0, near: 0.1, far: 20.0 },
        64,
        64,
    );
    let (_, t) = run(&mut r, &sphere, &inside, &s);
    let mut values: Vec<f32> = (0..64 * 64).filter(|&i| flags(&t[i]) & COVERED != 0).map(|i| t[i][0]).collect();
    values.sort_by(f32::total_cmp);
    let median = values[values.len() / 2];
    // R/ρ = 0.2; the tessellation (faces of 2.8°) and f16 normals put a few percent on it.
    assert!((median - 0.2).abs() < 0.03, "median concave curvature inside the sphere {median}, expected 0.2");
    assert_eq!(layout.levels(), s.levels);
}

/// The mip chain is the max of the children; the flags follow the thresholds exactly; every
/// covered pixel lies under exactly one marked texel.
#[test]
fn refinement_masks_follow_the_thresholds() {
    let mut r = common::renderer();
    let scene = builtin("default").unwrap();
    let view = View::new(scene.camera.unwrap(), 96, 80);
    for (ct, dt) in [(0.05, 0.02), (0.2, 0.1), (0.0, 0.0), (1.0, 1.0)] {
        let s = Settings { radius: 1.0, samples: 4, levels: 4, curvature_threshold: ct, depth_threshold: dt, ..Settings::paper() };
        let (layout, t) = run(&mut r, &scene.mesh, &view, &s);
        let needs = |v: &[f32; 4]| v[0] > ct || v[1] > dt;
        for l in 1..layout.levels() {
            let (w, h) = layout.sizes[l as usize];
            let (cw, ch) = layout.sizes[l as usize - 1];
            for y in 0..h {
                for x in 0..w {
                    let (mut m, mut covered) = ([0.0f32; 2], false);
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let (cx, cy) = (2 * x + dx, 2 * y + dy);
                        if cx < cw && cy < ch {
                            let c = t[layout.index(l - 1, cx, cy)];
                            m = [m[0].max(c[0]), m[1].max(c[1])];
                            covered |= flags(&c) & COVERED != 0;
                        }
                    }
                    let g = t[layout.index(l, x, y)];
                    assert_eq!([g[0], g[1]], m, "level {l} texel {x},{y}: max of children");
                    assert_eq!(flags(&g) & COVERED != 0, covered);
                }
            }
        }
        for l in 0..layout.levels() {
            let (w, h) = layout.sizes[l as usize];
            for y in 0..h {
                for x in 0..w {
                    let g = t[layout.index(l, x, y)];
                    let covered = flags(&g) & COVERED != 0;
                    let valid = covered && (l == 0 || !needs(&g));
                    let parent_smooth = l + 1 < layout.levels() && !needs(&t[layout.index(l + 1, x / 2, y / 2)]);
                    let expect = (if covered { COVERED } else { 0 })
                        | (if valid { VALID } else { 0 })
                        | (if valid && !parent_smooth { MARKED } else { 0 });
                    assert_eq!(flags(&g), expect, "thresholds {ct}/{dt}, level {l} texel {x},{y}");
                }
            }
        }
        let (w, h) = layout.sizes[0];
        let mut per_level = vec![0usize; layout.levels() as usize];
        for y in 0..h {
            for x in 0..w {
                if flags(&t[layout.index(0, x, y)]) & COVERED == 0 {
                    continue;
                }
                let marked: Vec<u32> = (0..layout.levels()).filter(|&l| flags(&t[layout.index(l, x >> l, y >> l)]) & MARKED != 0).collect();
                assert_eq!(marked.len(), 1, "pixel {x},{y} is under marked texels at levels {marked:?}");
                per_level[marked[0] as usize] += 1;
            }
        }
        if ct == 1.0 && dt == 1.0 {
            assert!(per_level[3] > per_level[0], "nothing exceeds the thresholds: mostly coarse {per_level:?}");
        }
        if ct == 0.0 && dt == 0.0 {
            assert!(per_level[0] > per_level[3], "everything is refined: mostly full resolution {per_level:?}");
        }
    }
}

/// With `surface_aware`, a pixel beside a normal edge (a neighbour on the same depth whose normal
/// turns by more than acos SAME_SURFACE_COS) has discontinuity 1, so the edge is refined; elsewhere the metric
/// is the paper's, unchanged. A box seen across a corner shows three faces and their convex edges,
/// which the concave curvature and the depth jumps do not mark.
#[test]
fn normal_edges_count_as_discontinuities() {
    let mut r = common::renderer();
    let mesh = shapes::cuboid(Vec3::splat(-1.0), Vec3::splat(1.0));
    let view =
        View::new(Camera { eye: Vec3::new(2.5, 2.0, 3.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 45.0, near: 0.5, far: 10.0 }, 64, 64);
    let s = Settings { radius: 0.5, samples: 4, ..Settings::paper() };
    let (_, paper) = run(&mut r, &mesh, &view, &s);
    let (_, aware) = run(&mut r, &mesh, &view, &Settings { surface_aware: true, ..s });
    let (depth, normals) = (r.last_frame().read_depth().unwrap(), r.last_frame().read_normals().unwrap());
    let (mut edges, mut paper_unmarked) = (0, 0);
    for y in 0..64u32 {
        for x in 0..64u32 {
            let i = (y * 64 + x) as usize;
            if !depth.covered[i] {
                continue;
            }
            let (d, n) = (depth.value[i], normals[i].normalize());
            let across = [(1i32, 0i32), (-1, 0), (0, 1), (0, -1)].iter().any(|&(dx, dy)| {
                let (qx, qy) = (x as i32 + dx, y as i32 + dy);
                if !(0..64).contains(&qx) || !(0..64).contains(&qy) {
                    return false;
                }
                let j = (qy * 64 + qx) as usize;
                let dq = depth.value[j];
                depth.covered[j] && (dq - d).abs() / dq.min(d) <= SAME_SURFACE_RELATIVE && normals[j].normalize().dot(n) < SAME_SURFACE_COS
            });
            if across {
                edges += 1;
                assert_eq!(aware[i][1], 1.0, "pixel {x},{y} beside a normal edge");
                paper_unmarked += (paper[i][1] <= s.depth_threshold) as usize;
            } else {
                assert_eq!(aware[i][1], paper[i][1], "pixel {x},{y} away from normal edges");
            }
            assert_eq!(aware[i][0], paper[i][0], "pixel {x},{y}: the curvature does not change");
        }
    }
    assert!(edges > 60, "the box's three edges are in view: {edges} pixels");
    // Off the silhouette, the paper's metrics do not see the convex edges.
    assert!(paper_unmarked > 40, "only {paper_unmarked} of {edges} edge pixels are below the paper's depth threshold");
}

/// Upsampling, level by level, reads only valid texels: the GPU's result equals a CPU model that
/// skips invalid parents, weighs parents between the representative pixels' centres and by
/// whether their representative pixels lie on this texel's surface (bilateral), blends the coarse
/// result into marked texels (§7.2), and leaves no level-0 value at the "not computed" marker.
/// The marked texels' own computed AO comes from a run without the blend.
#[test]
fn upsampling_reads_only_valid_texels() {
    let mut r = common::renderer();
    // The paper's bilinear upsampling, and the bilateral one of `surface_aware`.
    for surface_aware in [false, true] {
        upsampling_matches_its_model(&mut r, surface_aware);
    }
}

fn upsampling_matches_its_model(r: &mut Renderer, surface_aware: bool) {
    let scene = builtin("default").unwrap();
    let view = View::new(scene.camera.unwrap(), 96, 80);
    let s = Settings { radius: 1.0, samples: 8, coarse_blend: 0.0, surface_aware, ..Settings::paper() };
    let (_, computed) = run(r, &scene.mesh, &view, &s);
    let blend = vsao::settings::DEFAULT_COARSE_BLEND;
    let (layout, t) = run(r, &scene.mesh, &view, &Settings { coarse_blend: blend, ..s });
    let (depth, normals) = (r.last_frame().read_depth().unwrap(), r.last_frame().read_normals().unwrap());
    // The representative pixel of texel (x, y) of level l (common.wgsl): view-space position and
    // normal, or None on background.
    let sample = |x: u32, y: u32, l: u32| {
        let half = (1u32 << l) >> 1;
        let (px, py) = ((x * (1 << l) + half).min(view.width - 1), (y * (1 << l) + half).min(view.height - 1));
        let d = depth.at(px, py);
        (d > 0.0).then(|| (view.position_vs(px, py, d), normals[(py * view.width + px) as usize].normalize()))
    };
    // With surface_aware, parents off this texel's tangent plane by more than SAME_SURFACE_RELATIVE
    // of its depth, or with normals more than acos SAME_SURFACE_COS apart, count
    // OTHER_SURFACE_WEIGHT of their bilinear weight (multires.wgsl, upsample).
    let surface_weight = |s: Option<(Vec3, Vec3)>, q: Option<(Vec3, Vec3)>| match (s, q) {
        _ if !surface_aware => 1.0,
        (None, _) => 1.0,
        (Some((p, n)), Some((pq, nq))) if (pq - p).dot(n).abs() <= SAME_SURFACE_RELATIVE * -p.z && nq.dot(n) >= SAME_SURFACE_COS => 1.0,
        _ => OTHER_SURFACE_WEIGHT,
    };
    let (mut model, mut across, mut from_pulled) = (computed.clone(), 0, 0);
    // Forget everything the GPU upsampled or pulled; keep what it computed at marked texels.
    for v in model.iter_mut() {
        if flags(v) & MARKED == 0 {
            v[2] = f32::NAN;
        }
    }
    // With surface_aware, each covered texel that is not valid takes the mean of its covered
    // children's AO (computed, or pulled one level down), weighted as the upsampling weighs
    // parents: the pull, level 1 up (multires.wgsl, pull).
    if surface_aware {
        for l in 1..layout.levels() {
            let (w, h) = layout.sizes[l as usize];
            let (cw, ch) = layout.sizes[l as usize - 1];
            for y in 0..h {
                for x in 0..w {
                    let i = layout.index(l, x, y);
                    if flags(&model[i]) & COVERED == 0 || flags(&model[i]) & VALID != 0 {
                        continue;
                    }
                    let here = sample(x, y, l);
                    let (mut sum, mut weight) = (0.0f32, 0.0f32);
                    for (ox, oy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let (cx, cy) = (2 * x + ox, 2 * y + oy);
                        if cx >= cw || cy >= ch {
                            continue;
                        }
                        let c = model[layout.index(l - 1, cx, cy)];
                        if flags(&c) & COVERED != 0 && !c[2].is_nan() {
                            let wc = surface_weight(here, sample(cx, cy, l - 1));
                            sum += wc * c[2];
                            weight += wc;
                        }
                    }
                    if weight > 0.0 {
                        model[i][2] = sum / weight;
                    }
                }
            }
        }
    }
    for l in (0..layout.levels() - 1).rev() {
        let (w, h) = layout.sizes[l as usize];
        let (pw, ph) = layout.sizes[l as usize + 1];
        let cell = (1u32 << l) as f32;
        for y in 0..h {
            for x in 0..w {
                let i = layout.index(l, x, y);
                let f = flags(&model[i]);
                if f & VALID == 0 {
                    continue;
                }
                // This texel's representative pixel centre in the parent level's texel coordinates.
                let centre = |t: u32| (t * (1 << l) + ((1u32 << l) >> 1)) as f32 + 0.5;
                let pos = ((centre(x) - cell - 0.5) / (2.0 * cell), (centre(y) - cell - 0.5) / (2.0 * cell));
                let (bx, by) = (pos.0.floor() as i32, pos.1.floor() as i32);
                let (fx, fy) = (pos.0 - bx as f32, pos.1 - by as f32);
                let (mut sum, mut weight) = (0.0f32, 0.0f32);
                let here = sample(x, y, l);
                for (ox, oy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let qx = (bx + ox).clamp(0, pw as i32 - 1) as u32;
                    let qy = (by + oy).clamp(0, ph as i32 - 1) as u32;
                    let p = model[layout.index(l + 1, qx, qy)];
                    // A parent that is not valid counts where it was pulled, for a texel that is
                    // not marked, with surface_aware.
                    let pulled = surface_aware && f & MARKED == 0 && flags(&p) & VALID == 0 && !p[2].is_nan();
                    if flags(&p) & VALID == 0 && !pulled {
                        continue;
                    }
                    assert!(!p[2].is_nan(), "model read an unset valid texel at level {}", l + 1);
                    from_pulled += pulled as usize;
                    let bilateral = surface_weight(here, sample(qx, qy, l + 1));
                    across += (bilateral < 1.0) as usize;
                    let w = (if ox == 1 { fx } else { 1.0 - fx }) * (if oy == 1 { fy } else { 1.0 - fy }) * bilateral;
                    sum += w * p[2];
                    weight += w;
                }
                model[i][2] = if f & MARKED != 0 {
                    (model[i][2] + blend * sum) / (1.0 + blend * weight)
                } else if weight > 0.0 {
                    sum / weight
                } else {
                    model[layout.index(l + 1, x / 2, y / 2)][2]
                };
            }
        }
    }
    let (mut checked, mut blended) = (0, 0);
    for (i, (g, m)) in t.iter().zip(&model).enumerate() {
        if flags(g) & VALID != 0 {
            assert!((g[2] - m[2]).abs() < 1e-5, "texel {i}: gpu {} model {}", g[2], m[2]);
            assert!((0.0..=1.0).contains(&g[2]), "texel {i} holds {}", g[2]);
            checked += 1;
            blended += (flags(g) & MARKED != 0 && (g[2] - computed[i][2]).abs() > 1e-4) as usize;
        } else if !m[2].is_nan() {
            assert!((g[2] - m[2]).abs() < 1e-5, "pulled texel {i}: gpu {} model {}", g[2], m[2]);
        }
    }
    assert!(!surface_aware || from_pulled > 50, "only {from_pulled} texels were upsampled from a pulled parent: the pull went untested");
    assert!(checked > 5000, "{checked}");
    assert!(blended > 100, "only {blended} marked texels took in the coarse result");
    assert!(!surface_aware || across > 50, "only {across} valid parents lay on another surface: the bilateral weights went untested");
    // The final image: covered pixels carry level-0 values, all computed.
    let ao = r.last_frame().read_ao().unwrap();
    for y in 0..80 {
        for x in 0..96 {
            if ao.is_covered(x, y) {
                let v = ao.at(x, y);
                assert!((0.0..=1.0).contains(&v) && (v - t[layout.index(0, x, y)][2]).abs() < 1e-6);
            }
        }
    }
}

/// The lists of marked texels are filled in atomic order, which varies; the image must not.
#[test]
fn multiresolution_is_deterministic_and_cheaper() {
    let mut r = common::renderer();
    let scene = builtin("default").unwrap();
    let view = View::new(scene.camera.unwrap(), 128, 96);
    let s = Settings { radius: 1.0, samples: 8, ..Settings::paper() };
    let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
    let mut images = Vec::new();
    for _ in 0..3 {
        r.render(&vsao::FrameInput::new(&geometry, &view, &s, Method::Vsao)).unwrap();
        images.push(r.last_frame().read_ao().unwrap());
    }
    assert!(images.windows(2).all(|w| w[0] == w[1]));
    // Fewer pixels are computed than vsao-full computes: count the marked texels.
    let (layout, t) = r.last_frame().read_multires().unwrap();
    let marked = t.iter().filter(|v| flags(v) & MARKED != 0).count();
    let covered = (0..layout.sizes[0].0 * layout.sizes[0].1).filter(|&i| flags(&t[i as usize]) & COVERED != 0).count();
    assert!(marked * 2 < covered, "{marked} marked texels for {covered} covered pixels");
}

/// The denoiser filters only near AO computed at level 0 (denoise.rs, "Smooth tiles"): the tiles
/// it filters are those within its reach (one pixel a pass) of a texel marked at level 0, by a CPU
/// model over the frame's flags; a pixel of any other tile keeps the AO of the frame without the
/// denoiser, bit for bit; and the filtered tiles change it. The default scene at 128 × 96 has both.
#[test]
fn the_denoiser_filters_only_tiles_near_pixels_computed_at_level_0() {
    use vsao::testing::denoise::TILE;
    let mut r = common::renderer();
    let scene = builtin("default").unwrap();
    let view = View::new(scene.camera.unwrap(), 128, 96);
    let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
    let settings = |denoise| Settings { radius: 1.5, denoise, ..Settings::default() };
    r.render(&vsao::FrameInput::new(&geometry, &view, &settings(0), Method::Vsao)).unwrap();
    let raw = r.last_frame().read_ao().unwrap();
    for passes in [1, 2] {
        r.render(&vsao::FrameInput::new(&geometry, &view, &settings(passes), Method::Vsao)).unwrap();
        let frame = r.last_frame();
        let (ao, (tiles, mut list), (layout, t)) =
            (frame.read_ao().unwrap(), frame.read_denoise_tiles().unwrap(), frame.read_multires().unwrap());
        let (w, h) = layout.sizes[0];
        assert_eq!((w, h), (raw.width, raw.height), "no guard band at the defaults");
        let per_row = w.div_ceil(TILE);
        let mut expect = vec![0u32; (per_row * h.div_ceil(TILE)) as usize];
        for y in 0..h {
            for x in 0..w {
                let f = flags(&t[layout.index(0, x, y)]);
                if f & VALID == 0 || f & MARKED == 0 {
                    continue;
                }
                let (x0, x1) = (x.saturating_sub(passes) / TILE, (x + passes).min(w - 1) / TILE);
                let (y0, y1) = (y.saturating_sub(passes) / TILE, (y + passes).min(h - 1) / TILE);
                for ty in y0..=y1 {
                    for tx in x0..=x1 {
                        expect[(ty * per_row + tx) as usize] = 1;
                    }
                }
            }
        }
        let flagged: Vec<bool> = tiles.iter().map(|&v| v != 0).collect();
        assert_eq!(flagged, expect.iter().map(|&v| v != 0).collect::<Vec<_>>(), "{passes} passes: tiles against the model");
        list.sort_unstable();
        let listed: Vec<u32> = (0..flagged.len() as u32).filter(|&i| flagged[i as usize]).collect();
        assert_eq!(list, listed, "{passes} passes: every flagged tile listed once");
        let count = flagged.iter().filter(|&&f| f).count();
        assert!(count > 0 && count < flagged.len(), "{passes} passes: {count} of {} tiles filtered", flagged.len());
        let (mut kept, mut changed) = (0, 0);
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                if !raw.covered[i] {
                    continue;
                }
                if flagged[((y / TILE) * per_row + x / TILE) as usize] {
                    changed += (ao.value[i] != raw.value[i]) as usize;
                } else {
                    assert_eq!(ao.value[i].to_bits(), raw.value[i].to_bits(), "{passes} passes: pixel {x},{y} of an unfiltered tile");
                    kept += 1;
                }
            }
        }
        assert!(kept > 0 && changed > 0, "{passes} passes: {kept} pixels kept, {changed} changed");
    }
}

/// A change of levels between frames remakes only the multiresolution buffer: the image is the one
/// a fresh renderer gives.
#[test]
fn changing_levels_between_frames_gives_a_fresh_renderers_image() {
    let scene = builtin("default").unwrap();
    let view = View::new(scene.camera.unwrap(), 64, 48);
    let mut r = common::renderer();
    let image = |r: &mut Renderer, levels: u32| {
        let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
        r.render(&vsao::FrameInput::new(&geometry, &view, &Settings { radius: 1.5, levels, ..Settings::default() }, Method::Vsao)).unwrap();
        r.last_frame().read_ao().unwrap()
    };
    let (four, two, four_again) = (image(&mut r, 4), image(&mut r, 2), image(&mut r, 4));
    let mut fresh = common::renderer();
    assert_eq!(two, image(&mut fresh, 2), "two levels after four");
    assert_eq!(four, four_again, "four levels after two");
    assert_ne!(four, two, "the level count changes the image");
}

/// vsao approximates vsao-full, as the shared sample pattern says it must. A level-0 texel that
/// refinement marked is computed by the same estimator as vsao-full's pixel, at the same pixel,
/// with the same directions (the pattern is indexed by texel, and a level-0 texel is its pixel):
/// without the coarse blend the two images are equal there, bit for bit. Every other pixel is
/// upsampled from coarser texels computed with n_l = `level_samples(samples, l)` directions of
/// another rotation: where vsao-full reads v, the two are independent means of binary
/// directions, so they differ by E|d| ≤ sqrt(2/π)·sqrt(v(1 − v)(1/samples + 1/n_l)), and their
/// mean difference over m pixels has σ ≤ sqrt(Σ var)/m. The bounds add 0.01 for the
/// upsampling's interpolation across smooth surfaces.
#[test]
fn vsao_approximates_vsao_full() {
    let mut r = common::renderer();
    let scene = builtin("default").unwrap();
    let view = View::new(scene.camera.unwrap(), 128, 96);
    // 25% of the diagonal, no denoiser, no blend: the difference is the sampling's and the
    // upsampling's alone. No guard band: the multiresolution buffer is the image's.
    let s = Settings { radius: 3.34, denoise: 0, coarse_blend: 0.0, guard_band: Some(0.0), ..Settings::default() };
    let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
    r.render(&vsao::FrameInput::new(&geometry, &view, &s, Method::VsaoFull)).unwrap();
    let full = r.last_frame().read_ao().unwrap();
    r.render(&vsao::FrameInput::new(&geometry, &view, &s, Method::Vsao)).unwrap();
    let multi = r.last_frame().read_ao().unwrap();
    let (layout, texels) = r.last_frame().read_multires().unwrap();
    let w = view.width;
    let (mut shared, mut upsampled) = (0usize, Vec::new());
    for i in (0..full.value.len()).filter(|&i| full.covered[i]) {
        let (x, y) = (i as u32 % w, i as u32 / w);
        let level = (0..layout.levels()).find(|&l| flags(&texels[layout.index(l, x >> l, y >> l)]) & MARKED != 0);
        match level {
            Some(0) => {
                assert_eq!(multi.value[i], full.value[i], "pixel ({x}, {y}), computed at level 0, differs from vsao-full's");
                shared += 1;
            }
            Some(l) => upsampled.push((i, vsao::testing::multires::level_samples(s.samples, l) as f64)),
            None => panic!("pixel ({x}, {y}) is covered but computed at no level"),
        }
    }
    let m = upsampled.len() as f64;
    assert!(shared > 0 && m > 0.0, "both kinds of pixel: {shared} computed at level 0, {m} upsampled");
    let samples = s.samples as f64;
    let (mut mae, mut bias, mut bound, mut var_sum) = (0.0, 0.0, 0.0, 0.0);
    for &(i, n_l) in &upsampled {
        let (a, b) = (multi.value[i] as f64, full.value[i] as f64);
        mae += (a - b).abs() / m;
        bias += (a - b) / m;
        let var = b * (1.0 - b) * (1.0 / samples + 1.0 / n_l);
        bound += (2.0 / std::f64::consts::PI).sqrt() * var.sqrt() / m;
        var_sum += var;
    }
    let (mae_bound, bias_bound) = (bound + 0.01, 4.0 * var_sum.sqrt() / m + 0.01);
    eprintln!(
        "vsao against vsao-full: {shared} pixels computed at level 0, equal; {m} upsampled: MAE {mae:.4} (bound {mae_bound:.4}), bias {bias:+.4} (bound {bias_bound:.4})"
    );
    assert!(mae <= mae_bound, "MAE {mae:.4} over the noise bound {mae_bound:.4}");
    assert!(bias.abs() <= bias_bound, "bias {bias:+.4} beyond {bias_bound:.4}");
}

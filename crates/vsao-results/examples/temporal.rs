//! The temporal path's measurements (docs/temporal.md), at both radii, each frame against the
//! reference at its own camera:
//!
//!     cargo run --release -p vsao-results --example temporal -- [SIZE] [SPP] [MODELS]
//!
//! - a still camera: the temporal preset's MAE after 1, 2, 4, 8, 16 and 32 frames, against one
//!   frame of the default preset;
//! - an orbit of 10° over 16 frames: the last frame's MAE, bias, outliers and FLIP; the pixels it
//!   rejected and their error; the other pixels' error by kind (away from an edge with the whole
//!   history, at an edge, with partial taps); and the flicker, mean |frame_i − frame_{i−1}|,
//!   beside the reference's and GTAO's.
//!
//! SIZE is the image's side (default 256), SPP the reference's rays a pixel (default 128),
//! MODELS the folder with `stanford-bunny.obj` and `flight-helmet/` (default ../shared/models);
//! a fourth argument names the scenes to measure (default,bunny+floor,helmet,room); a fifth, a
//! sixth, a seventh and an eighth replace the temporal preset's directions a frame, denoise
//! passes, history and top-up directions.

use vsao::compare::compare;
use vsao::glam::{Vec2, Vec3};
use vsao::image_io::AoImage;
use vsao::reference::RayScene;
use vsao::{FrameInput, Method, Renderer, Result, Scene, SceneGeometry, Settings, View};

const STILL_FRAMES: [u32; 6] = [1, 2, 4, 8, 16, 32];
const ORBIT_DEG: f32 = 10.0;
const ORBIT_FRAMES: u32 = 16;
const RADII: [f32; 2] = [0.08, 0.25];

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let size: u32 = args.first().and_then(|a| a.parse().ok()).unwrap_or(256);
    let spp: u32 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(128);
    let models = args.get(2).cloned().unwrap_or_else(|| "../shared/models".into());
    // A fourth argument picks scenes by name, comma-separated.
    let only: Option<Vec<String>> = args.get(3).map(|a| a.split(',').map(String::from).collect());
    let scenes = [
        ("default", "default".to_string(), false),
        ("bunny+floor", format!("{models}/stanford-bunny.obj"), true),
        ("helmet", format!("{models}/flight-helmet/FlightHelmet.gltf"), false),
        ("room", "room".to_string(), false),
    ];
    let mut r = Renderer::new(vsao::GpuContext::new_headless()?)?;
    println!("adapter: {}; {size}x{size}, reference {spp} spp", r.context().adapter_label());
    // A fifth and sixth argument replace the preset's directions a frame and denoise passes.
    let mut temporal = Settings::temporal();
    if let Some(n) = args.get(4).and_then(|a| a.parse().ok()) {
        temporal.samples = n;
    }
    if let Some(n) = args.get(5).and_then(|a| a.parse().ok()) {
        temporal.denoise = n;
    }
    // A seventh, the history a moving camera keeps.
    if let Some(n) = args.get(6).and_then(|a| a.parse().ok()) {
        temporal.history = n;
    }
    // An eighth, the top-up's directions.
    if let Some(n) = args.get(7).and_then(|a| a.parse().ok()) {
        temporal.top_up = n;
    }
    println!(
        "temporal preset: {} directions a frame, denoise {}, history {}, top-up {}",
        temporal.samples, temporal.denoise, temporal.history, temporal.top_up
    );
    for (name, path, floor) in scenes {
        if only.as_ref().is_some_and(|o| !o.iter().any(|n| n == name)) {
            continue;
        }
        let framed = Scene::load(&path)?.framed(floor, 1.0);
        let diagonal = framed.default_radius / 0.08;
        let mesh = &framed.scene.mesh;
        let rays = RayScene::new(mesh)?;
        let geometry = SceneGeometry::upload(r.context(), mesh)?;
        for fraction in RADII {
            let radius = fraction * diagonal;
            let still = View::new(framed.camera, size, size);
            let reference = rays.render(&still, spp, radius, 1, &|_| {})?.ao;
            let single = Settings { radius, ..Settings::default() };
            let single_m = compare(&render(&mut r, &geometry, &still, &single, Method::Vsao, 0, true)?, &reference, None)?;
            let (single_mae, mut bias) = (single_m.mae, format!("bias: single {:+.4}", single_m.bias));
            let s = Settings { radius, ..temporal };
            let mut line = format!("{name:<12} {fraction:<5} still: single (high) {single_mae:.4}; temporal");
            let mut frame = 0;
            for &k in &STILL_FRAMES {
                let mut ao = None;
                while frame < k {
                    ao = Some(render(&mut r, &geometry, &still, &s, Method::Vsao, frame, frame == 0)?);
                    frame += 1;
                }
                let m = compare(ao.as_ref().expect("a frame"), &reference, None)?;
                line += &format!(" {k}: {:.4} ({:.2}x)", m.mae, m.mae / single_mae);
                bias += &format!(" {k}: {:+.4}", m.bias);
            }
            println!("{line}; {bias}");
            orbit(&mut r, &geometry, &rays, &framed.camera, size, spp, &s, name, fraction)?;
        }
    }
    Ok(())
}

/// Frame `index` of `method` with `s`; `cut` drops the history first.
fn render(r: &mut Renderer, g: &SceneGeometry, view: &View, s: &Settings, method: Method, index: u32, cut: bool) -> Result<AoImage> {
    let frame = FrameInput::new(g, view, s, method).with_frame_index(index);
    r.render(&if cut { frame.with_camera_cut() } else { frame })?;
    r.last_frame().read_ao()
}

/// Mean |a − b| over the pixels both cover.
fn flicker(a: &AoImage, b: &AoImage) -> f64 {
    let d: Vec<f64> =
        (0..a.value.len()).filter(|&p| a.covered[p] && b.covered[p]).map(|p| f64::from((a.value[p] - b.value[p]).abs())).collect();
    d.iter().sum::<f64>() / d.len().max(1) as f64
}

#[allow(clippy::too_many_arguments)]
fn orbit(
    r: &mut Renderer,
    g: &SceneGeometry,
    rays: &RayScene,
    camera: &vsao::Camera,
    size: u32,
    spp: u32,
    s: &Settings,
    name: &str,
    fraction: f32,
) -> Result<()> {
    let gtao = Settings { history: 0, ..Settings { samples: Settings::default().samples, ..*s } };
    let (mut last, mut last_ref, mut last_gtao) = (None::<AoImage>, None::<AoImage>, None::<AoImage>);
    let (mut f_vsao, mut f_ref, mut f_gtao) = (0.0, 0.0, 0.0);
    let mut rejected = None;
    let mut prev: Option<(View, AoImage, Vec<Vec3>)> = None;
    for i in 0..ORBIT_FRAMES {
        let view = View::new(camera.orbit_frame(ORBIT_DEG, i, ORBIT_FRAMES), size, size);
        let reference = rays.render(&view, spp, s.radius, 1 + i, &|_| {})?.ao;
        let ao = render(r, g, &view, s, Method::Vsao, i, i == 0)?;
        let frames = r.last_frame().read_history_frames()?.expect("a history");
        let restarted = r.last_frame().restarted_frames()?.expect("a history");
        // This frame's depth and normals, read before the frames rendered beside it: the last
        // frame's disocclusions are found from them and the frame's before.
        let (depth, normals) = (r.last_frame().read_depth()?, r.last_frame().read_normals()?);
        let baseline = {
            // GTAO in a view of its own, so that the renderer's view keeps vsao's history.
            let mut v = vsao::ViewTargets::new();
            let mut encoder = r.context().device.create_command_encoder(&Default::default());
            r.encode_view(&mut v, &mut encoder, &FrameInput::new(g, &view, &gtao, Method::Gtao))?;
            r.context().queue.submit([encoder.finish()]);
            vsao::LastFrame::of_view(r, &v).read_ao()?
        };
        if let (Some(a), Some(b), Some(c)) = (&last, &last_ref, &last_gtao) {
            f_vsao += flicker(&ao, a) / (ORBIT_FRAMES - 1) as f64;
            f_ref += flicker(&reference, b) / (ORBIT_FRAMES - 1) as f64;
            f_gtao += flicker(&baseline, c) / (ORBIT_FRAMES - 1) as f64;
        }
        if i + 1 == ORBIT_FRAMES {
            let m = compare(&ao, &reference, None)?;
            let single = render(
                r,
                g,
                &view,
                &Settings { history: 0, ..Settings { samples: Settings::default().samples, ..*s } },
                Method::Vsao,
                0,
                true,
            )?;
            let ms = compare(&single, &reference, None)?;
            let err = |p: usize| f64::from((ao.value[p] - reference.value[p]).abs());
            let covered: Vec<usize> = (0..ao.value.len()).filter(|&p| ao.covered[p] && reference.covered[p]).collect();
            // The disocclusions: the pixels none of whose four bilinear texels in the last frame
            // saw their surface, whether the stage then filled them from the texels around or
            // started them again (one frame's weight).
            let gone = disoccluded(prev.as_ref().expect("a frame before"), &view, &depth, &normals);
            let (rej, kept): (Vec<usize>, Vec<usize>) = covered.iter().partition(|&&p| gone[p] != Disoccluded::No);
            let n_filled = rej.iter().filter(|&&p| frames[p] > restarted + 0.01).count();
            let n_off = rej.iter().filter(|&&p| gone[p] == Disoccluded::OffImage).count();
            println!(
                "{name:<12} {fraction:<5} disoccluded {}: {n_off} off the last image; filled from the texels around {n_filled}",
                rej.len()
            );
            let mean = |v: &[usize]| v.iter().map(|&p| err(p)).sum::<f64>() / v.len().max(1) as f64;
            // The still image's error at the same pixels: what more directions there could reach.
            let single_there =
                rej.iter().map(|&p| f64::from((single.value[p] - reference.value[p]).abs())).sum::<f64>() / rej.len().max(1) as f64;
            rejected = Some((rej.len(), covered.len(), mean(&rej), mean(&kept), single_there));
            split_by_history(name, fraction, (&ao, &single, &reference), &kept, &frames, (&depth, &normals), s.history);
            println!(
                "{name:<12} {fraction:<5} orbit {ORBIT_DEG}° / {ORBIT_FRAMES}: last frame mae {:.4} bias {:+.4} outliers {:.4} flip {:.4}; single high frame there mae {:.4} bias {:+.4} outliers {:.4} flip {:.4}",
                m.mae, m.bias, m.outliers, m.flip.unwrap_or(f64::NAN), ms.mae, ms.bias, ms.outliers, ms.flip.unwrap_or(f64::NAN)
            );
        }
        (last, last_ref, last_gtao) = (Some(ao), Some(reference), Some(baseline));
        prev = Some((view, depth, normals));
    }
    let (n, of, mae_rej, mae_kept, single_there) = rejected.expect("the last frame");
    println!(
        "{name:<12} {fraction:<5} rejected {n} of {of} pixels ({:.2}%): mae {mae_rej:.4} there (a still high frame {single_there:.4}), {mae_kept:.4} elsewhere; flicker vsao {f_vsao:.4}, reference {f_ref:.4}, gtao {f_gtao:.4}",
        100.0 * n as f64 / of as f64
    );
    Ok(())
}

/// The last frame's error beside the single frame's, over the pixels that kept a history
/// (`kept`), split three ways: those whose history holds the whole `history` frames away from
/// an edge, those at an edge (a 4-neighbour off the surface, 2% of the depth away or turned by
/// more than about 26°), and those some of whose bilinear taps saw another surface, which hold
/// fewer frames, or more where the top-up traced more directions there ("Partial taps" and
/// "The top-up" of docs/temporal.md). MAE and bias (vsao − reference).
fn split_by_history(
    name: &str,
    fraction: f32,
    (ao, single, reference): (&AoImage, &AoImage, &AoImage),
    kept: &[usize],
    frames: &[f32],
    (depth, normals): (&AoImage, &[Vec3]),
    history: u32,
) {
    let w = depth.width as i64;
    let at_edge = |p: usize| {
        let (x, y) = (p as i64 % w, p as i64 / w);
        [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|&(dx, dy)| {
            let (qx, qy) = (x + dx, y + dy);
            if qx < 0 || qy < 0 || qx >= w || qy >= depth.height as i64 {
                return true;
            }
            let q = (qy * w + qx) as usize;
            depth.value[q] <= 0.0
                || (depth.value[q] - depth.value[p]).abs() > 0.02 * depth.value[p]
                || normals[q].normalize().dot(normals[p].normalize()) < 0.9
        })
    };
    let (full, partial): (Vec<usize>, Vec<usize>) = kept.iter().partition(|&&p| (frames[p] - history as f32).abs() < 0.5);
    let (edge, interior): (Vec<usize>, Vec<usize>) = full.iter().partition(|&&p| at_edge(p));
    let stats = |img: &AoImage, v: &[usize]| {
        let n = v.len().max(1) as f64;
        let d = |p: usize| f64::from(img.value[p] - reference.value[p]);
        (v.iter().map(|&p| d(p).abs()).sum::<f64>() / n, v.iter().map(|&p| d(p)).sum::<f64>() / n)
    };
    let line: Vec<String> = [("interior", &interior), ("edge", &edge), ("partial taps", &partial)]
        .iter()
        .map(|(label, v)| {
            let ((m, b), (ms, bs)) = (stats(ao, v), stats(single, v));
            format!("{label} {} ({m:.4} {b:+.4}; single {ms:.4} {bs:+.4})", v.len())
        })
        .collect();
    println!("{name:<12} {fraction:<5} kept pixels, mae and bias: {}", line.join(", "));
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Disoccluded {
    No,
    /// Its point was off the last image (or behind its camera).
    OffImage,
    /// On it, but none of the four texels around it saw its surface.
    Hidden,
}

/// Per pixel of `view` (its depth and view-space normals), whether none of the four texels of the
/// last frame (`prev`: its view, depth and normals) around its reprojected point saw its
/// surface: temporal.wgsl's test, with the last frame's depth and normals at full precision
/// instead of the history's half float and 24-bit code.
fn disoccluded(prev: &(View, AoImage, Vec<Vec3>), view: &View, depth: &AoImage, normals: &[Vec3]) -> Vec<Disoccluded> {
    let (pv, pdepth, pnormals) = prev;
    let (w, h) = (view.width, view.height);
    let size = Vec2::new(w as f32, h as f32);
    let prev_from_view = pv.view_from_world * view.view_from_world.inverse();
    let tan = pv.tan_half_fov();
    (0..(w * h) as usize)
        .map(|p| {
            if !depth.covered[p] {
                return Disoccluded::No;
            }
            let q = prev_from_view.transform_point3(view.position_vs(p as u32 % w, p as u32 / w, depth.value[p]));
            let n = prev_from_view.transform_vector3(normals[p]).normalize();
            let ndc = Vec2::new(q.x, q.y) / (-q.z * tan);
            let prev_px = Vec2::new((ndc.x + 1.0) * 0.5, (1.0 - ndc.y) * 0.5) * size;
            if q.z >= 0.0 || prev_px.cmplt(Vec2::ZERO).any() || prev_px.cmpge(size).any() {
                return Disoccluded::OffImage;
            }
            let f = prev_px - 0.5;
            let (base, t) = (f.floor(), f - f.floor());
            let mut weight = 0.0;
            for k in 0..4 {
                let (ox, oy) = (k & 1, k >> 1);
                let (tx, ty) = (base.x as i32 + ox, base.y as i32 + oy);
                if tx < 0 || ty < 0 || tx >= w as i32 || ty >= h as i32 {
                    continue;
                }
                let i = (ty as u32 * w + tx as u32) as usize;
                if !pdepth.covered[i] {
                    continue;
                }
                let r = pv.position_vs(tx as u32, ty as u32, pdepth.value[i]);
                let on = (r - q).dot(n).abs() <= vsao::tools::TEMPORAL_PLANE_TOLERANCE * pdepth.value[i]
                    && pnormals[i].normalize().dot(n) >= vsao::tools::SAME_SURFACE_COS;
                if on {
                    weight += (if ox == 1 { t.x } else { 1.0 - t.x }) * (if oy == 1 { t.y } else { 1.0 - t.y });
                }
            }
            if weight < 1e-3 {
                Disoccluded::Hidden
            } else {
                Disoccluded::No
            }
        })
        .collect()
}

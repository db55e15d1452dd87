//! The temporal stage: a still camera's frames average as a running mean (the first, with the
//! still image's directions, weighed by them), a camera cut (or a change of settings) gives the
//! single-frame image, a moving camera's history is reprojected,
//! rejected and blended as the CPU model does it, and motion vectors reproject (and clamp) as the
//! CPU model does, finding the pixels the views find. The denoiser after the stage filters the
//! history's AO as its CPU model does, taking its second pass only where the history holds few
//! directions.

mod common;

use vsao::image_io::AoImage;
use vsao::settings::{MAX_TOP_UP, STILL_SAMPLES};
use vsao::testing::denoise::{pass, GBuffer};
use vsao::testing::temporal::{
    read_history, resolve_listing, top_up, top_up_directions, uniforms, Inputs, Listed, ONE_PASS_DIRECTIONS, TOP_UP_SEED,
};
use vsao::{glam::Vec2, FrameInput, Method, Renderer, Scene, SceneGeometry, Settings, View, ViewTargets};

struct Setup {
    view: View,
    settings: Settings,
    mesh: vsao::Mesh,
}

/// Still frames before a camera or an object moves: the first weighs three frames, so that after
/// these the history holds more than the 8 frames a moving pixel keeps, and more than a rejected
/// pixel holds after its frame and the top-up.
const STILL_FRAMES: u32 = 8;

/// The default scene at 64², four directions a frame, a history of 8 frames.
fn setup() -> Setup {
    let framed = Scene::load("default").unwrap().framed(false, 1.0);
    let settings = Settings { radius: framed.default_radius, history: 8, ..Settings::temporal() };
    Setup { view: View::new(framed.camera, 64, 64), settings, mesh: framed.scene.mesh }
}

fn render(r: &mut Renderer, g: &SceneGeometry, view: &View, s: &Settings, index: u32) -> AoImage {
    r.render(&FrameInput::new(g, view, s, Method::VsaoFull).with_frame_index(index)).unwrap();
    assert_eq!(r.last_frame().output_origin(), (0, 0), "the world grid takes no guard band");
    r.last_frame().read_ao().unwrap()
}

/// The single-frame image of frame `index` with `s`'s directions, or the still image's where the
/// frame starts a history.
fn still(s: &Settings, starts: bool) -> Settings {
    Settings { history: 0, samples: if starts { STILL_SAMPLES } else { s.samples }, ..*s }
}

/// `s` without the denoiser: the AO the temporal stage takes.
fn raw(s: &Settings) -> Settings {
    Settings { denoise: 0, ..*s }
}

/// The directions the top-up traces at each of `listed` pixels of a frame at `view`, and where
/// the history held fewer frames than a still image's: `top_up`, and twice it, within the frame's
/// budget.
fn top_up_counts(s: &Settings, view: &View, listed: &[Option<Listed>]) -> (u32, u32) {
    let count = listed.iter().filter(|l| l.is_some()).count() as u32;
    let (n, few) = top_up_directions(s, Method::VsaoFull, view, count);
    assert!(n <= s.top_up && few <= (2 * s.top_up).min(MAX_TOP_UP) && few == (2 * n).min(MAX_TOP_UP));
    (n, few)
}

/// The top-up's AO at every pixel of frame [`STILL_FRAMES`] at `view`: its directions at each of
/// the `listed` pixels and where the history held few frames ([`top_up_counts`]), each traced by
/// a still frame of the same index at its seed.
fn top_up_frames(mesh: &vsao::Mesh, view: &View, s: &Settings, listed: &[Option<Listed>]) -> (AoImage, AoImage) {
    let at = |samples: u32| alone(mesh, view, &Settings { samples, seed: s.seed.wrapping_add(TOP_UP_SEED), ..*s }, STILL_FRAMES).0;
    let (n, few) = top_up_counts(s, view, listed);
    (at(n), at(few))
}

/// The frames a pixel whose history `r`'s last frame rejected holds after it: its own one and
/// the top-up's.
fn restarted(r: &Renderer) -> f32 {
    r.last_frame().restarted_frames().unwrap().expect("a history")
}

/// The frames a still pixel that kept its history holds after [`STILL_FRAMES`] frames and one
/// more: the first's weight and one a frame; not the count of a rejected one (`restarted`).
fn still_history(s: &Settings, restarted: f32) -> f32 {
    let frames = (STILL_SAMPLES / s.samples + STILL_FRAMES) as f32;
    assert_ne!(frames, restarted, "a kept pixel's count tells it from a rejected one's");
    frames
}

/// Frame `index`'s own AO (undenoised), depth and normals at `view`, from a renderer without the
/// history: the CPU model's inputs.
fn alone(mesh: &vsao::Mesh, view: &View, s: &Settings, index: u32) -> (AoImage, AoImage, Vec<vsao::glam::Vec3>) {
    let mut r = common::renderer();
    let g = SceneGeometry::upload(r.context(), mesh).unwrap();
    let ao = render(&mut r, &g, view, &raw(&still(s, false)), index);
    (ao, r.last_frame().read_depth().unwrap(), r.last_frame().read_normals().unwrap())
}

/// The denoiser's CPU model over the history's AO as the frame wrote it: `passes` passes, those
/// after the first only where the history holds fewer than `one_pass_frames`.
fn denoised(r: &Renderer, view: &View, passes: u32, one_pass_frames: f32) -> Vec<f32> {
    denoised_in(r, view, passes, one_pass_frames, |_| true)
}

/// [`denoised`] over the pixels where `filtered` holds (multiresolution's listed tiles); the
/// others keep the history's AO.
fn denoised_in(r: &Renderer, view: &View, passes: u32, one_pass_frames: f32, filtered: impl Fn(usize) -> bool) -> Vec<f32> {
    let history = read_history(r).unwrap().expect("a history");
    let (depth, normals) = (r.last_frame().read_depth().unwrap(), r.last_frame().read_normals().unwrap());
    let g = GBuffer { view, depth: &depth.value, normals: &normals };
    let mut ao: Vec<f32> = history.iter().map(|t| t[0]).collect();
    for k in 0..passes {
        ao = pass(&g, &ao, |p| filtered(p) && (k == 0 || history[p][1] < one_pass_frames));
    }
    ao
}

/// The pixels of `out` within `tolerance` of `model`, and the number covered.
fn agreeing(out: &AoImage, model: &[f32], tolerance: f32) -> (usize, usize) {
    let covered = (0..out.value.len()).filter(|&p| out.covered[p]);
    (covered.clone().filter(|&p| (out.value[p] - model[p]).abs() <= tolerance).count(), covered.count())
}

/// The denoiser's output is a weighted mean of the history's AO, which keeps it to 16 bits: the
/// output lies within half a step of the model's over the stored AO, and a few f32 ulps.
const DENOISED_TOLERANCE: f32 = 0.5 / 65535.0 + 1e-6;

#[test]
fn a_still_camera_averages_its_frames_as_a_running_mean() {
    // The first frame takes the still image's 12 directions and weighs as 3 frames of 4; every
    // frame after it one. Past the history's 8 frames too: a pixel that has not moved keeps
    // averaging, up to 64. The history averages the AO before the denoiser; the denoiser then
    // takes both its passes while the history holds fewer than 32 directions (8 frames of 4),
    // and its first only from there.
    let Setup { view, settings, mesh } = setup();
    let mut r = common::renderer();
    let g = SceneGeometry::upload(r.context(), &mesh).unwrap();
    let frames = 12;
    let first_weight = (STILL_SAMPLES / settings.samples) as f32;
    let one_pass_frames = (ONE_PASS_DIRECTIONS / settings.samples) as f32;
    let singles: Vec<AoImage> = (0..frames).map(|i| render(&mut r, &g, &view, &raw(&still(&settings, i == 0)), i)).collect();
    let mut took = [0, 0];
    for k in 1..=frames {
        let out = render(&mut r, &g, &view, &settings, k - 1);
        let history = read_history(&r).unwrap().unwrap();
        let weights = |i: usize| if i == 0 { first_weight } else { 1.0 };
        let total: f32 = (0..k as usize).map(weights).sum();
        let worst = (0..out.value.len())
            .filter(|&p| out.covered[p])
            .map(|p| (history[p][0] - (0..k as usize).map(|i| weights(i) * singles[i].value[p]).sum::<f32>() / total).abs())
            .fold(0.0f32, f32::max);
        // The history keeps its AO to 16 bits: each frame's stored value is within half a step,
        // 0.5/65535, of its mean, and the next frame keeps (1 − w/n) of that error. The bound,
        // this frame's own half step, and a few f32 ulps.
        let mut bound = 0.0f32;
        let mut n = first_weight;
        for _ in 1..k {
            n += 1.0;
            bound = (1.0 - 1.0 / n) * (bound + 0.5 / 65535.0);
        }
        let bound = bound + 0.5 / 65535.0;
        assert!(worst <= bound + 1e-6, "frame {k}: the history is {worst} from the weighted mean of {k} frames (bound {bound})");
        let counts = r.last_frame().read_history_frames().unwrap().unwrap();
        assert!(counts.iter().zip(&out.covered).all(|(&n, &c)| !c || n == total), "frame {k}: every pixel averages {total} frames");

        // The output is the denoiser's over the history: both passes or the first alone, as
        // the frames say, and not the other.
        let (both, first) = (denoised(&r, &view, settings.denoise, f32::MAX), denoised(&r, &view, settings.denoise, 0.0));
        let (expected, other) = if total < one_pass_frames { (&both, &first) } else { (&first, &both) };
        let (agree, covered) = agreeing(&out, expected, DENOISED_TOLERANCE);
        assert_eq!(agree, covered, "frame {k} ({total} frames): the output is the denoiser's model over the history");
        let (alike, _) = agreeing(&out, other, DENOISED_TOLERANCE);
        assert!(alike < covered / 2, "frame {k}: the other count of passes gives another image ({alike} of {covered} pixels alike)");
        took[(total >= one_pass_frames) as usize] += 1;
    }
    assert!(first_weight > 1.0, "the temporal preset takes fewer directions a frame than a still image");
    assert!(settings.denoise == 2 && took[0] > 0 && took[1] > 0, "frames both below and past {one_pass_frames} frames: {took:?}");
}

#[test]
fn multiresolution_denoises_the_history_in_its_listed_tiles() {
    // Multiresolution VSAO filters only the tiles its upsampling listed (denoise.rs, "Smooth
    // tiles"); after the temporal stage, whose blend both AO textures hold, those tiles are the
    // denoiser's model over the history, and the others are the history's AO. The default scene
    // at 128 × 96 has both kinds of tile; frames before and after the second pass stops.
    use vsao::testing::denoise::TILE;
    let scene = Scene::load("default").unwrap().framed(false, 1.0);
    let view = View::new(scene.camera, 128, 96);
    let settings = Settings { radius: 1.5, history: 8, ..Settings::temporal() };
    let one_pass_frames = (ONE_PASS_DIRECTIONS / settings.samples) as f32;
    let mut r = common::renderer();
    let g = SceneGeometry::upload(r.context(), &scene.scene.mesh).unwrap();
    let mut seen = [0, 0];
    for i in 0..8 {
        r.render(&FrameInput::new(&g, &view, &settings, Method::Vsao).with_frame_index(i)).unwrap();
        let out = r.last_frame().read_ao().unwrap();
        assert_eq!((out.width, out.height), (128, 96), "no guard band at the defaults");
        let (tiles, _) = r.last_frame().read_denoise_tiles().unwrap();
        let per_row = view.width.div_ceil(TILE) as usize;
        let in_listed =
            |p: usize| tiles[(p / view.width as usize) / TILE as usize * per_row + (p % view.width as usize) / TILE as usize] != 0;
        let frames = read_history(&r).unwrap().unwrap().iter().map(|t| t[1]).fold(0.0, f32::max);
        let model = denoised_in(&r, &view, settings.denoise, one_pass_frames, in_listed);
        let (agree, covered) = agreeing(&out, &model, DENOISED_TOLERANCE);
        assert_eq!(agree, covered, "frame {i} ({frames} frames): the listed tiles denoised as the model, the others the history");
        let listed = tiles.iter().filter(|&&t| t != 0).count();
        assert!(listed > 0 && listed < tiles.len(), "frame {i}: {listed} of {} tiles listed", tiles.len());
        seen[(frames >= one_pass_frames) as usize] += 1;
    }
    assert!(seen[0] > 0 && seen[1] > 0, "frames both below and past {one_pass_frames} frames: {seen:?}");
}

#[test]
fn a_camera_cut_a_reset_and_new_settings_give_the_single_frame_image() {
    // A frame that starts a history is the still image of its index: the default preset's.
    let Setup { view, settings, mesh } = setup();
    let single = still(&settings, true);
    let mut r = common::renderer();
    let g = SceneGeometry::upload(r.context(), &mesh).unwrap();
    let expected = render(&mut r, &g, &view, &single, 3);
    assert_eq!(single, Settings { radius: settings.radius, ..Settings::default() }, "the still image's settings are the defaults");
    for i in 0..3 {
        render(&mut r, &g, &view, &settings, i);
    }
    let blended = render(&mut r, &g, &view, &settings, 3);
    assert_ne!(blended.value, expected.value, "frame 3 averages four frames");
    for i in 0..3 {
        render(&mut r, &g, &view, &settings, i);
    }
    r.render(&FrameInput::new(&g, &view, &settings, Method::VsaoFull).with_frame_index(3).with_camera_cut()).unwrap();
    assert_eq!(r.last_frame().read_ao().unwrap().value, expected.value, "after a cut, the single frame bit for bit");
    let counts = r.last_frame().read_history_frames().unwrap().unwrap();
    let start = (STILL_SAMPLES / settings.samples) as f32;
    assert!(counts.iter().zip(&expected.covered).all(|(&n, &c)| n == if c { start } else { 0.0 }), "a cut starts every pixel anew");

    // A change of radius is a new image: its history starts again.
    let wider = Settings { radius: 1.5 * settings.radius, ..settings };
    let expected = render(&mut r, &g, &view, &still(&wider, true), 3);
    render(&mut r, &g, &view, &settings, 2);
    assert_eq!(render(&mut r, &g, &view, &wider, 3).value, expected.value, "new settings take no history");

    // GTAO keeps a history too; it samples by its own constants, so its cut frame is its still
    // image at the same settings.
    let gtao = |r: &mut Renderer, s: &Settings, i: u32, cut: bool| {
        let frame = FrameInput::new(&g, &view, s, Method::Gtao).with_frame_index(i);
        r.render(&if cut { frame.with_camera_cut() } else { frame }).unwrap();
        r.last_frame().read_ao().unwrap().value
    };
    let gtao_still = gtao(&mut r, &Settings { history: 0, ..settings }, 2, false);
    gtao(&mut r, &settings, 0, false);
    gtao(&mut r, &settings, 1, false);
    assert_eq!(gtao(&mut r, &settings, 2, true), gtao_still, "GTAO after a cut is its still frame");

    // A view of the engine's own keeping, reset on demand.
    let mut targets = ViewTargets::new();
    let frame = |r: &mut Renderer, targets: &mut ViewTargets, i: u32| {
        let mut encoder = r.context().device.create_command_encoder(&Default::default());
        r.encode_view(targets, &mut encoder, &FrameInput::new(&g, &view, &wider, Method::VsaoFull).with_frame_index(i)).unwrap();
        r.context().queue.submit([encoder.finish()]);
        vsao::LastFrame::of_view(r, targets).read_ao().unwrap().value
    };
    frame(&mut r, &mut targets, 2);
    assert_eq!(targets.history_bytes(), 64 * 64 * 24, "24 bytes a pixel: two textures of 8 and the top-up's list");
    targets.reset_history();
    assert_eq!(frame(&mut r, &mut targets, 3), expected.value, "a reset view's next frame is the single frame");
}

#[test]
fn a_moving_camera_reprojects_rejects_and_blends_as_the_cpu_model() {
    // An orbit about the target (parallax: some of the floor is uncovered) and a pure rotation
    // about the eye (no parallax: every point stays in view or leaves it, nothing is uncovered).
    let Setup { view, .. } = setup();
    let turned = vsao::Camera {
        target: view.camera.eye + vsao::glam::Quat::from_rotation_y(0.04) * (view.camera.target - view.camera.eye),
        ..view.camera
    };
    moving_camera_against_the_model(View::new(view.camera.orbited(3.0), view.width, view.height), true, true);
    moving_camera_against_the_model(View::new(turned, view.width, view.height), false, true);
    // Without the top-up, the stage alone.
    moving_camera_against_the_model(View::new(view.camera.orbited(3.0), view.width, view.height), true, false);
}

/// A camera that moves to `moved` after four still frames, its last frame's history against the
/// temporal stage's CPU model and the top-up's (`with_top_up`) over the GPU's inputs: the frame's
/// own AO, and at the pixels the model lists the top-up's directions, traced by a still frame.
fn moving_camera_against_the_model(moved: View, parallax: bool, with_top_up: bool) {
    let Setup { view, settings, mesh } = setup();
    let settings = if with_top_up { settings } else { Settings { top_up: 0, ..settings } };
    let mut r = common::renderer();
    let g = SceneGeometry::upload(r.context(), &mesh).unwrap();
    // Enough frames that the history is whole (the first weighs three).
    for i in 0..STILL_FRAMES {
        render(&mut r, &g, &view, &settings, i);
    }
    let before = read_history(&r).unwrap().expect("a history");
    let (ao, depth, normals) = alone(&mesh, &moved, &settings, STILL_FRAMES);
    let out = render(&mut r, &g, &moved, &settings, STILL_FRAMES);
    let gpu = read_history(&r).unwrap().unwrap();
    let u = uniforms(&view, &moved, &settings, false);
    let (resolved, listed) = resolve_listing(&Inputs {
        size: (view.width, view.height),
        tan_half_fov: moved.tan_half_fov(),
        ao: &ao.value,
        depth: &depth.value,
        normals: &normals,
        history: &before,
        motion: None,
        uniforms: u,
    });
    let model = if with_top_up {
        let (fresh, few) = top_up_frames(&mesh, &moved, &settings, &listed);
        top_up(&resolved, &listed, (&fresh.value, &few.value), settings.samples, &u)
    } else {
        resolved.clone()
    };
    let covered: Vec<usize> = (0..out.value.len()).filter(|&p| out.covered[p]).collect();
    let agree = covered.iter().filter(|&&p| (gpu[p][0] - model[p][0]).abs() < 1e-4 && gpu[p][1] == model[p][1]).count();
    // Rejected and filled as the stage found them, before the top-up; the GPU agrees with the
    // model after it.
    let rejected = covered.iter().filter(|&&p| resolved[p][1] == 1.0).count();
    let n_listed = covered.iter().filter(|&&p| listed[p].is_some()).count();
    let topped_up = covered.iter().filter(|&&p| listed[p].is_some() && gpu[p] != resolved[p]).count();
    let one_pass_frames = (ONE_PASS_DIRECTIONS / settings.samples) as f32;
    let (denoised_alike, _) = agreeing(&out, &denoised(&r, &moved, settings.denoise, one_pass_frames), DENOISED_TOLERANCE);
    // Disoccluded pixels on a surface that the texels around their bilinear four saw take those
    // texels' history, counting for TEMPORAL_FILL_FRAMES and this frame's one (the history
    // before holds the same frames everywhere, so no blend of it counts so).
    let fill = vsao::tools::TEMPORAL_FILL_FRAMES + 1.0;
    let filled = covered.iter().filter(|&&p| (resolved[p][1] - fill).abs() < 1e-3).count();
    let n = covered.len();
    eprintln!("{agree} of {n} pixels as the model; {rejected} rejected, {filled} filled from the texels around, {n_listed} listed");
    // Every pixel whose history lost frames is listed (those that lost less than half a frame
    // may not be), and only with the top-up, which changes most listed pixels' history (not an
    // open pixel's AO of 1, nor the frames of one already at the history's).
    let short = covered.iter().filter(|&&p| resolved[p][1] < settings.history as f32 - 0.5 && listed[p].is_none()).count();
    if with_top_up {
        assert!(n_listed >= rejected + filled && short == 0, "{n_listed} listed; {short} short of the history unlisted");
        // Those that start again, or take the texels around, take the top-up's twice.
        let few = covered.iter().filter(|&&p| listed[p].is_some_and(|l| l.few)).count();
        assert!(few >= rejected + filled && few < n_listed, "{few} of {n_listed} listed with fewer frames than a still image");
        assert!(n_listed < n / 3, "{n_listed} of {n} pixels listed: the history the others keep is whole");
        assert!(2 * topped_up > n_listed, "the top-up changes {topped_up} of the {n_listed} listed pixels' history");
    } else {
        assert_eq!(n_listed, 0, "no top-up, no list");
    }
    // A tap's test on the plane or the normal can fall either side of its tolerance by a
    // rounding: a handful of pixels may differ, no more.
    assert!(agree as f64 >= 0.995 * n as f64, "{agree} of {n} pixels agree with the CPU model");
    assert_eq!(denoised_alike, n, "the output is the denoiser's model over the history");
    // A 3° orbit uncovers the floor beside the objects: some pixels, not most. A rotation about
    // the eye uncovers nothing: only what comes into view at a side has no history.
    if parallax {
        assert!(rejected > 0 && (rejected as f64) < 0.2 * n as f64, "{rejected} of {n} pixels rejected");
        assert!(filled > 0, "the orbit uncovers floor beside seen floor: {filled} pixels filled from the texels around");
    } else {
        // 2.3° turns the image by 3.7 pixels at 64² and 40°: what is rejected came in at a side,
        // or lies at a depth or normal edge (a thin part, a curve turning by more than the
        // rejection's 26° a pixel), where the last texels around its point saw other surfaces.
        let (w, h) = (view.width as i64, view.height as i64);
        let at_edge = |p: usize| {
            let (x, y) = (p as i64 % w, p as i64 / w);
            [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|(dx, dy)| {
                let (qx, qy) = (x + dx, y + dy);
                let q = (qy * w + qx) as usize;
                !(0..w).contains(&qx)
                    || !(0..h).contains(&qy)
                    || (depth.value[q] - depth.value[p]).abs() > 0.05 * depth.value[p]
                    || normals[q].normalize().dot(normals[p].normalize()) < 0.9
            })
        };
        let inner: Vec<usize> =
            covered.iter().copied().filter(|&p| resolved[p][1] == 1.0 && (5..w - 5).contains(&(p as i64 % w)) && !at_edge(p)).collect();
        assert!(rejected > 0 && inner.is_empty(), "a rotation rejects {inner:?} away from the sides and edges ({rejected} in all)");
    }
    // A moved pixel keeps at most the history's frames, and the top-up's where it took them.
    let (n, n_few) = if with_top_up { top_up_counts(&settings, &moved, &listed) } else { (0, 0) };
    let top_up_weight = |few: bool| if few { n_few } else { n } as f32 / settings.samples as f32;
    let most = |p: usize| settings.history as f32 + listed[p].map_or(0.0, |l| top_up_weight(l.few));
    assert!(covered.iter().all(|&p| gpu[p][1] <= most(p)), "a moved pixel keeps at most the history's frames and the top-up's");
}

#[test]
fn the_top_up_dispatched_in_rows_gives_the_same_history() {
    // The temporal stage sizes the top-up's dispatch as rows of at most the device's workgroups
    // a dimension; capped at one workgroup a row, the orbit's listed pixels take several rows
    // and the history is the same. Without the top-up, the listed pixels' history is another.
    let Setup { view, settings, mesh } = setup();
    let moved = View::new(view.camera.orbited(3.0), view.width, view.height);
    let orbit = |s: &Settings, max_groups: Option<u32>| {
        let mut r = common::renderer();
        if let Some(m) = max_groups {
            vsao::testing::set_max_dispatch_groups(&mut r, m);
        }
        let g = SceneGeometry::upload(r.context(), &mesh).unwrap();
        for i in 0..STILL_FRAMES {
            render(&mut r, &g, &view, s, i);
        }
        render(&mut r, &g, &moved, s, STILL_FRAMES);
        read_history(&r).unwrap().unwrap()
    };
    let whole = orbit(&settings, None);
    assert_eq!(orbit(&settings, Some(1)), whole, "the same history in rows of one workgroup");
    let without = orbit(&Settings { top_up: 0, ..settings }, None);
    let changed = whole.iter().zip(&without).filter(|(a, b)| a != b).count();
    let workgroup = vsao::testing::temporal::LIST_WORKGROUP as usize;
    assert!(changed > 2 * workgroup, "the top-up changes {changed} texels: more than two workgroups' entries");
}

#[test]
fn motion_vectors_reproject_and_clamp_as_the_cpu_model() {
    let Setup { view, settings, mesh } = setup();
    let moved = View::new(view.camera.orbited(3.0), view.width, view.height);
    let mut by_views = common::renderer();
    let mut by_motion = common::renderer();
    let gv = SceneGeometry::upload(by_views.context(), &mesh).unwrap();
    let gm = SceneGeometry::upload(by_motion.context(), &mesh).unwrap();
    for i in 0..STILL_FRAMES {
        render(&mut by_views, &gv, &view, &settings, i);
        render(&mut by_motion, &gm, &view, &settings, i);
    }
    let before = read_history(&by_motion).unwrap().expect("a history");
    let (ao, depth, normals) = alone(&mesh, &moved, &settings, STILL_FRAMES);
    let views = render(&mut by_views, &gv, &moved, &settings, STILL_FRAMES);
    // Each pixel's motion from its surface point seen by both views, as an engine's prepass
    // writes it: this position minus the last, in UV units.
    let (w, h) = (view.width, view.height);
    let prev_from_now = view.view_from_world * moved.view_from_world.inverse();
    let mut halves = Vec::with_capacity((2 * w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let d = depth.value[(y * w + x) as usize];
            let here = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) / Vec2::new(w as f32, h as f32);
            let motion = if d > 0.0 {
                let ndc = Vec2::new(2.0 * here.x - 1.0, 1.0 - 2.0 * here.y);
                let q = prev_from_now.transform_point3((ndc * moved.tan_half_fov()).extend(-1.0) * d);
                let pndc = Vec2::new(q.x, q.y) / (-q.z * view.tan_half_fov());
                here - Vec2::new(pndc.x + 1.0, 1.0 - pndc.y) * 0.5
            } else {
                Vec2::ZERO
            };
            halves.extend([half::f16::from_f32(motion.x), half::f16::from_f32(motion.y)]);
        }
    }
    let ctx = by_motion.context();
    let texture = ctx.device.create_texture(&vsao::wgpu::TextureDescriptor {
        label: Some("motion"),
        size: vsao::wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: vsao::wgpu::TextureDimension::D2,
        format: vsao::wgpu::TextureFormat::Rg16Float,
        usage: vsao::wgpu::TextureUsages::TEXTURE_BINDING | vsao::wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let bytes: Vec<u8> = halves.iter().flat_map(|h| h.to_le_bytes()).collect();
    ctx.queue.write_texture(
        texture.as_image_copy(),
        &bytes,
        vsao::wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * w), rows_per_image: Some(h) },
        texture.size(),
    );
    by_motion
        .render(&FrameInput::new(&gm, &moved, &settings, Method::VsaoFull).with_frame_index(STILL_FRAMES).with_motion_vectors(&texture))
        .unwrap();
    let got = by_motion.last_frame().read_ao().unwrap();
    let gpu = read_history(&by_motion).unwrap().unwrap();
    let motion: Vec<Vec2> = halves.chunks_exact(2).map(|h| Vec2::new(h[0].to_f32(), h[1].to_f32())).collect();
    let u = uniforms(&view, &moved, &settings, true);
    let (resolved, listed) = resolve_listing(&Inputs {
        size: (w, h),
        tan_half_fov: moved.tan_half_fov(),
        ao: &ao.value,
        depth: &depth.value,
        normals: &normals,
        history: &before,
        motion: Some(&motion),
        uniforms: u,
    });
    let (fresh, few) = top_up_frames(&mesh, &moved, &settings, &listed);
    let model = top_up(&resolved, &listed, (&fresh.value, &few.value), settings.samples, &u);
    let covered: Vec<usize> = (0..got.value.len()).filter(|&p| got.covered[p]).collect();
    let agree = covered.iter().filter(|&&p| (gpu[p][0] - model[p][0]).abs() < 1e-4 && gpu[p][1] == model[p][1]).count();
    assert!(agree as f64 >= 0.995 * covered.len() as f64, "{agree} of {} pixels agree with the CPU model", covered.len());
    // The vectors find the pixels the views find (half floats put them within about 0.003
    // pixels), and the clamp that comes with them moves the AO only a little on a still scene.
    let (restarted_motion, restarted_views) = (restarted(&by_motion), restarted(&by_views));
    let rejected = |a: &[[f32; 4]], p: usize, restarted: f32| a[p][1] == restarted;
    assert!(covered.iter().any(|&p| rejected(&gpu, p, restarted_motion)), "the orbit rejects some pixels");
    let views_history = read_history(&by_views).unwrap().unwrap();
    let same = covered.iter().filter(|&&p| rejected(&gpu, p, restarted_motion) == rejected(&views_history, p, restarted_views)).count();
    assert!(same as f64 >= 0.99 * covered.len() as f64, "{same} of {} pixels rejected alike", covered.len());
    let mean_change = covered.iter().map(|&p| f64::from((got.value[p] - views.value[p]).abs())).sum::<f64>() / covered.len() as f64;
    assert!(mean_change < 0.02, "the clamp moves the AO by {mean_change} on average");

    // A texture of another size is refused by name.
    let small = by_motion.context().device.create_texture(&vsao::wgpu::TextureDescriptor {
        size: vsao::wgpu::Extent3d { width: 8, height: 8, depth_or_array_layers: 1 },
        ..texture_descriptor()
    });
    let e =
        by_motion.render(&FrameInput::new(&gm, &moved, &settings, Method::VsaoFull).with_motion_vectors(&small)).unwrap_err().to_string();
    assert!(e.contains("motion vectors") && e.contains("8x8"), "{e}");
}

fn texture_descriptor() -> vsao::wgpu::TextureDescriptor<'static> {
    vsao::wgpu::TextureDescriptor {
        label: Some("motion"),
        size: vsao::wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: vsao::wgpu::TextureDimension::D2,
        format: vsao::wgpu::TextureFormat::Rg16Float,
        usage: vsao::wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    }
}

/// The unit box centred at (`x`, 0, 0), before the wall of [`scene_with_box_at`].
fn box_at(x: f32) -> vsao::scene::Bounds {
    use vsao::glam::Vec3;
    vsao::scene::Bounds { min: Vec3::new(x - 0.5, -0.5, -0.5), max: Vec3::new(x + 0.5, 0.5, 0.5) }
}

/// A wall at z = −1 with the box of [`box_at`] `x` half a unit in front of it.
fn scene_with_box_at(x: f32) -> vsao::Mesh {
    use vsao::glam::Vec3;
    let mut mesh = vsao::scene::shapes::cuboid(Vec3::new(-4.0, -3.0, -1.2), Vec3::new(4.0, 3.0, -1.0));
    mesh.append(&vsao::scene::shapes::cuboid(box_at(x).min, box_at(x).max));
    mesh
}

/// The still camera that sees the wall and the box from the front, 64².
fn wall_view() -> View {
    use vsao::glam::Vec3;
    common::view(common::camera(Vec3::new(0.0, 0.0, 6.0), Vec3::new(0.0, 0.0, -1.0), 50.0, 1.0, 10.0), 64, 64)
}

#[test]
fn a_box_moved_in_front_of_a_wall_rejects_the_wall_it_uncovers() {
    // A still camera sees a box before a wall; the box then moves sideways by half its width.
    // The wall the box leaves was seen as the box's front, a quarter of the radius nearer: its
    // history is rejected there and nowhere on the wall away from the box.
    let view = wall_view();
    let settings = Settings { radius: 2.0, history: 8, ..Settings::temporal() };
    let mut r = common::renderer();
    let before = SceneGeometry::upload(r.context(), &scene_with_box_at(0.0)).unwrap();
    for i in 0..STILL_FRAMES {
        r.render(&FrameInput::new(&before, &view, &settings, Method::VsaoFull).with_frame_index(i)).unwrap();
    }
    let box_before = r.last_frame().read_depth().unwrap();
    let after = SceneGeometry::upload(r.context(), &scene_with_box_at(0.5)).unwrap();
    r.render(&FrameInput::new(&after, &view, &settings, Method::VsaoFull).with_frame_index(STILL_FRAMES)).unwrap();
    let depth = r.last_frame().read_depth().unwrap();
    let frames = r.last_frame().read_history_frames().unwrap().unwrap();
    let restarted_count = restarted(&r);
    // The box's front is at view depth 5.5, the wall's at 7.
    let (mut uncovered, mut uncovered_rejected, mut far_wall, mut far_wall_kept) = (0, 0, 0, 0);
    for y in 0..64u32 {
        for x in 0..64u32 {
            let p = (y * 64 + x) as usize;
            let (was, is) = (box_before.value[p], depth.value[p]);
            if was > 0.0 && was < 6.0 && is > 6.5 {
                uncovered += 1;
                uncovered_rejected += (frames[p] == restarted_count) as u32;
            }
            // Wall pixels more than 6 pixels from the box, before and after.
            let near_box = (-6..=6i32).any(|dy| {
                (-6..=6i32).any(|dx| {
                    let (qx, qy) = (x as i32 + dx, y as i32 + dy);
                    (0..64).contains(&qx) && (0..64).contains(&qy) && {
                        let q = (qy * 64 + qx) as usize;
                        box_before.value[q] < 6.0 || depth.value[q] < 6.0
                    }
                })
            });
            if !near_box && is > 6.5 {
                far_wall += 1;
                far_wall_kept += (frames[p] == still_history(&settings, restarted_count)) as u32;
            }
        }
    }
    assert!(uncovered > 50, "the move uncovers {uncovered} pixels of wall");
    assert_eq!(uncovered_rejected, uncovered, "every pixel of wall the box uncovered is rejected");
    assert!(
        far_wall > 500 && far_wall_kept == far_wall,
        "{far_wall_kept} of {far_wall} pixels of wall away from the box keep their history"
    );
}

#[test]
fn a_changed_region_drops_the_history_within_the_radius_of_it() {
    // The same box moved before the wall, the caller naming the change: every pixel whose point
    // lies within the radius of the box's two places starts again from this frame, the wall's
    // pixels further away keep their history.
    use vsao::scene::Bounds;
    let view = wall_view();
    let settings = Settings { radius: 0.5, history: 8, ..Settings::temporal() };
    let mut r = common::renderer();
    let before = SceneGeometry::upload(r.context(), &scene_with_box_at(0.0)).unwrap();
    for i in 0..STILL_FRAMES {
        r.render(&FrameInput::new(&before, &view, &settings, Method::VsaoFull).with_frame_index(i)).unwrap();
    }
    let after = SceneGeometry::upload(r.context(), &scene_with_box_at(0.5)).unwrap();
    let changed = Bounds { min: box_at(0.0).min, max: box_at(0.5).max };
    r.render(&FrameInput::new(&after, &view, &settings, Method::VsaoFull).with_frame_index(STILL_FRAMES).with_changed_regions(&[changed]))
        .unwrap();
    let depth = r.last_frame().read_depth().unwrap();
    let frames = r.last_frame().read_history_frames().unwrap().unwrap();
    let restarted_count = restarted(&r);
    let world_from_view = view.view_from_world.inverse();
    let (mut near, mut near_dropped, mut far_wall, mut far_wall_kept) = (0, 0, 0, 0);
    for y in 0..64u32 {
        for x in 0..64u32 {
            let p = (y * 64 + x) as usize;
            if depth.value[p] <= 0.0 {
                continue;
            }
            let world = world_from_view.transform_point3(r.last_frame().position_vs(x, y, depth.value[p]).unwrap());
            // A pixel's point is within a few thousandths of the wall's or the box's face: keep
            // off the widened box's own faces by more than that.
            let d = (changed.min - settings.radius - world).max(world - changed.max - settings.radius).max_element();
            if d < -0.02 {
                near += 1;
                near_dropped += (frames[p] == restarted_count) as u32;
            } else if d > 0.02 && depth.value[p] > 6.5 {
                far_wall += 1;
                far_wall_kept += (frames[p] == still_history(&settings, restarted_count)) as u32;
            }
        }
    }
    assert!(near > 100, "{near} pixels see points within the radius of the change");
    assert_eq!(near_dropped, near, "every one of them starts again from this frame");
    assert!(far_wall > 500 && far_wall_kept == far_wall, "{far_wall_kept} of {far_wall} pixels of wall further away keep their history");
}

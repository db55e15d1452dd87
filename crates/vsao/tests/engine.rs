//! vsao as an engine calls it: on a device created with WebGPU's default limits, recording into
//! the caller's encoder, handing over its AO texture, allocating nothing per frame, and leaving the
//! caller's error handlers alone.

mod common;
#[path = "../examples/embed/scene.rs"]
mod embed_scene;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use glam::Vec3;
use vsao::image_io::AoImage;
use vsao::scene::builtin;
use vsao::{GpuContext, Method, Renderer, SceneGeometry, Settings, View};

/// A device as an engine would make one: WebGPU's default limits, and the features vsao can use.
fn default_limits_context() -> GpuContext {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).expect("an adapter");
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("engine"),
        required_features: adapter.features() & vsao::OPTIONAL_FEATURES,
        required_limits: wgpu::Limits::default(),
        ..Default::default()
    }))
    .expect("a device with the default limits");
    GpuContext::from_device(device, queue, adapter.get_info())
}

/// The visibility texture `texture` (R32Float) read back.
fn read_r32(ctx: &GpuContext, texture: &wgpu::Texture) -> Vec<f32> {
    bytemuck::cast_slice::<u8, f32>(&ctx.read_texture(texture).unwrap()).to_vec()
}

fn default_view(w: u32, h: u32) -> (vsao::Scene, View) {
    let scene = builtin("default").unwrap();
    let view = View::new(scene.camera.unwrap(), w, h);
    (scene, view)
}

/// WebGPU's default limits (8 storage buffers a stage, 128 MiB bindings) hold every pass: the
/// image is the one the adapter's own limits give, bit for bit, for every method.
#[test]
fn a_device_with_default_limits_renders_every_method() {
    let (scene, view) = default_view(64, 48);
    let mut engine = Renderer::new(default_limits_context()).expect("a renderer on default limits");
    let mut own = common::renderer();
    let s = Settings { radius: 1.5, ..Settings::default() };
    for method in [Method::Vsao, Method::VsaoFull, Method::Gtao, Method::Vbao, Method::Vbao2Layer, Method::Ssao] {
        let a = common::render_ao(&mut engine, &scene.mesh, &view, &s, method);
        let b = common::render_ao(&mut own, &scene.mesh, &view, &s, method);
        assert_eq!(a, b, "{}", method.name());
    }
    // A grid past one 128 MiB binding takes slabs, within the 8 storage buffers a stage.
    let big = View::new(scene.camera.unwrap(), 1400, 1400);
    let fits = engine.tools().check_size(big.width, big.height, 1024, 4);
    assert!(fits.is_ok(), "{fits:?}");
}

/// One frame recorded into the caller's encoder gives, once submitted, in the AO output texture,
/// the image the blocking render gives.
#[test]
fn a_frame_recorded_into_the_callers_encoder_is_the_rendered_image() {
    let (scene, view) = default_view(80, 60);
    let mut r = Renderer::new(default_limits_context()).unwrap();
    let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
    let s = Settings { radius: 1.5, ..Settings::default() };
    let mut encoder = r.context().device.create_command_encoder(&Default::default());
    r.encode(&mut encoder, &vsao::FrameInput::new(&geometry, &view, &s, Method::Vsao)).unwrap();
    r.context().queue.submit([encoder.finish()]);
    let out = r.ao_output().expect("an output after a frame");
    assert_eq!((out.texture.width(), out.texture.height(), out.format), (80, 60, wgpu::TextureFormat::R32Float));
    assert!(out.texture.usage().contains(wgpu::TextureUsages::TEXTURE_BINDING));
    let encoded = read_r32(r.context(), out.texture);
    r.render(&vsao::FrameInput::new(&geometry, &view, &s, Method::Vsao)).unwrap();
    let rendered = r.last_frame().read_ao().unwrap();
    let expected: Vec<f32> = rendered.value.iter().zip(&rendered.covered).map(|(&v, &c)| if c { v } else { 1.0 }).collect();
    assert_eq!(encoded, expected);
}

/// After the first frame, frames with new views create no buffer and no texture, still images
/// and frames of a sequence with a history alike, and the per-stage times come back through the
/// ring without a wait inside vsao.
#[test]
fn frames_after_the_first_allocate_nothing() {
    frames_after_the_first_allocate_nothing_with(Settings { radius: 1.5, ..Settings::default() });
    frames_after_the_first_allocate_nothing_with(Settings { radius: 1.5, ..Settings::temporal() });
}

fn frames_after_the_first_allocate_nothing_with(s: Settings) {
    let (scene, view) = default_view(64, 48);
    let mut r = Renderer::new(default_limits_context()).unwrap();
    r.set_frame_timing(true);
    let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
    let mut created = Vec::new();
    let mut timed = None;
    for frame in 0..8 {
        let mut camera = view.camera;
        camera.eye += Vec3::new(0.05 * frame as f32, 0.0, 0.0);
        let mut encoder = r.context().device.create_command_encoder(&Default::default());
        let moved = View::new(camera, view.width, view.height);
        r.encode(&mut encoder, &vsao::FrameInput::new(&geometry, &moved, &s, Method::Vsao).with_frame_index(frame)).unwrap();
        r.context().queue.submit([encoder.finish()]);
        created.push(r.context().created());
        // The engine's own wait between frames (vsao never waits): lets the timestamps arrive.
        r.context().device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
        timed = timed.or(r.frame_timings().filter(|_| r.context().has_timestamps()));
    }
    assert!(created.windows(2).skip(1).all(|w| w[0] == w[1]), "buffers and textures created after each frame: {created:?}");
    if r.context().has_timestamps() {
        let t = timed.expect("the timestamps of an earlier frame");
        check_stage_times(&t, &s);
        // A blocking frame's stages lie within the time from its recording to the end of the
        // wait for it.
        let start = std::time::Instant::now();
        let stats = r.render(&vsao::FrameInput::new(&geometry, &view, &s, Method::Vsao)).unwrap();
        let wall = start.elapsed().as_secs_f64() * 1e3;
        check_stage_times(&stats.timings, &s);
        let total = stats.timings.total_ms().unwrap();
        assert!(total <= wall, "the stages' {total:.2} ms exceed the frame's {wall:.2} ms");
    }
}

/// Every stage a `vsao` frame with `s` runs has a time, every other stage 0, and the total is
/// their sum.
fn check_stage_times(t: &vsao::timing::StageTimings, s: &Settings) {
    use vsao::timing::Stage;
    let ms = t.ms.as_ref().expect("timestamps");
    assert_eq!(ms.keys().copied().collect::<Vec<_>>(), Stage::ALL.to_vec(), "every stage is reported, in order");
    for stage in Stage::ALL {
        // With more than one multiresolution level the last upsampling writes the image and
        // nothing is gathered.
        let runs = match stage {
            Stage::Gather => s.levels == 1,
            Stage::Upsample => s.levels > 1,
            Stage::Denoise => s.denoise > 0,
            Stage::Temporal => s.history > 0,
            // Its dispatch is as long as the temporal stage's list, which may be empty.
            Stage::TopUp if s.history > 0 && s.top_up > 0 => {
                assert!(t.stage_ms(stage).unwrap() >= 0.0);
                continue;
            }
            Stage::TopUp => false,
            _ => true,
        };
        let v = t.stage_ms(stage).unwrap();
        assert!(if runs { v > 0.0 } else { v == 0.0 }, "{stage}: {v} ms, where it {} run", if runs { "does" } else { "does not" });
    }
    let sum: f64 = Stage::ALL.iter().map(|&st| t.stage_ms(st).unwrap()).sum();
    assert!((t.total_ms().unwrap() - sum).abs() < 1e-9);
}

/// Several views share one renderer's pipelines: each `ViewTargets` keeps its own targets and AO
/// output, so frames of two views of different sizes, recorded alternately, give each view the
/// image the renderer's own view renders for it, and after each view's first frame nothing more is
/// allocated.
#[test]
fn views_share_the_renderers_pipelines() {
    let (scene, a) = default_view(64, 48);
    let mut camera = a.camera;
    camera.eye = Vec3::new(-3.0, 4.0, 6.0);
    let b = View::new(camera, 40, 40);
    let mut r = Renderer::new(default_limits_context()).unwrap();
    let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
    let s = Settings { radius: 1.5, ..Settings::default() };
    let mut states = [vsao::ViewTargets::new(), vsao::ViewTargets::new()];
    let mut created = Vec::new();
    for _ in 0..3 {
        for (state, view) in states.iter_mut().zip([&a, &b]) {
            let mut encoder = r.context().device.create_command_encoder(&Default::default());
            r.encode_view(state, &mut encoder, &vsao::FrameInput::new(&geometry, view, &s, Method::Vsao)).unwrap();
            r.context().queue.submit([encoder.finish()]);
        }
        created.push(r.context().created());
    }
    assert!(created.windows(2).all(|w| w[0] == w[1]), "buffers and textures created after the views' first frames: {created:?}");
    assert!(r.ao_output().is_none(), "the renderer's own view rendered nothing");
    for (state, view) in states.iter().zip([&a, &b]) {
        let out = state.ao_output().expect("the view's output");
        assert_eq!((out.texture.width(), out.texture.height()), (view.width, view.height));
        let encoded = read_r32(r.context(), out.texture);
        r.render(&vsao::FrameInput::new(&geometry, view, &s, Method::Vsao)).unwrap();
        let rendered = r.last_frame().read_ao().unwrap();
        let expected: Vec<f32> = rendered.value.iter().zip(&rendered.covered).map(|(&v, &c)| if c { v } else { 1.0 }).collect();
        assert_eq!(encoded, expected, "{}x{}: the view's own image", view.width, view.height);
    }
}

/// Long lists of marked texels are dispatched as rows of workgroups within the device's limit per
/// dimension; capped at 2 workgroups a row, the image is the same.
#[test]
fn long_lists_are_dispatched_in_rows() {
    let (scene, view) = default_view(64, 48);
    let mut r = common::renderer();
    let s = Settings { radius: 1.5, levels: 1, ..Settings::default() };
    let whole = common::render_ao(&mut r, &scene.mesh, &view, &s, Method::Vsao);
    vsao::testing::set_max_dispatch_groups(&mut r, 2);
    let rows = common::render_ao(&mut r, &scene.mesh, &view, &s, Method::Vsao);
    assert_eq!(whole, rows);
    let covered = whole.covered.iter().filter(|&&c| c).count();
    assert!(covered > 2 * 64 * 2, "the list must need more than one row: {covered} texels");
}

/// The caller's uncaptured-error handler stays the caller's: vsao installs none on a device it
/// did not create.
#[test]
fn the_callers_error_handler_stays_in_place() {
    let ctx = default_limits_context();
    let seen = Arc::new(AtomicUsize::new(0));
    let count = seen.clone();
    ctx.device.on_uncaptured_error(Arc::new(move |_| {
        count.fetch_add(1, Ordering::SeqCst);
    }));
    let mut r = Renderer::new(ctx.clone()).unwrap();
    let (scene, view) = default_view(32, 24);
    let _: AoImage = common::render_ao(&mut r, &scene.mesh, &view, &Settings { radius: 1.5, ..Settings::default() }, Method::Vsao);
    // An error of the caller's own: MAP_READ may only be combined with COPY_DST.
    let _bad = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("invalid"),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    assert_eq!(seen.load(Ordering::SeqCst), 1, "the caller's handler saw its error");
}

/// The embed example (built with the tests) runs headless, a frame loop in its own encoder on a
/// default-limits device, and its image is vsao's own render of its sequence's last frame, shaded as its
/// shading pass shades it, to the grey level.
#[test]
fn the_embed_example_shows_the_renderers_image() {
    // `cargo test` builds the examples beside the tests: target/<profile>/examples/embed.
    let exe = std::env::current_exe().unwrap();
    let profile_dir = exe.parent().and_then(|deps| deps.parent()).unwrap();
    let example = profile_dir.join("examples").join(format!("embed{}", std::env::consts::EXE_SUFFIX));
    assert!(example.exists(), "no embed example at {} (cargo test builds the examples)", example.display());
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("embed.png");
    let frames = 5;
    let out = std::process::Command::new(&example).arg(&png).arg(frames.to_string()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains(&format!("{frames} frames")), "{stdout}");
    let image = vsao::image_io::read_png(&png).unwrap();

    // The same view, rendered and read back by vsao on a device like the example's.
    let mut r = Renderer::new(default_limits_context()).unwrap();
    let geometry = embed_scene::engine_geometry(r.context()).unwrap();
    // Its sequence of frames: each blends into the history of the ones before it.
    let settings = embed_scene::settings();
    assert!(settings.history > 0, "the example renders with a history");
    for f in 0..frames {
        let view = embed_scene::view(f);
        r.render(&vsao::FrameInput::new(&geometry, &view, &settings, Method::Vsao).with_frame_index(f as u32)).unwrap();
    }
    let ao = r.last_frame().read_ao().unwrap();
    assert_eq!((image.width, image.height), (ao.width, ao.height));
    let mut worst = 0.0f32;
    for ((&shown, &v), &covered) in image.value.iter().zip(&ao.value).zip(&ao.covered) {
        // The AO output is 1 on background; the shading pass writes 8-bit unorm.
        let expected = (embed_scene::ALBEDO_RED * if covered { v } else { 1.0 } * 255.0).round() / 255.0;
        worst = worst.max((shown - expected).abs());
    }
    assert!(worst <= 1.0 / 255.0 + 1e-6, "the example's image is off vsao's render by {} grey levels", worst * 255.0);
}

/// `vsao = { default-features = false }` is the GPU core alone: no scene loader, no image codec,
/// no ray tracer or thread pool among its dependencies.
#[test]
fn the_core_alone_pulls_in_no_loader_image_or_ray_tracing_crate() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["tree", "-p", "vsao", "--no-default-features", "-e", "normal", "--prefix", "none", "--offline"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(tree.lines().any(|l| l.starts_with("wgpu ")), "{tree}");
    for name in ["tobj", "gltf", "ply-rs-bw", "obvhs", "rayon", "png", "exr"] {
        assert!(!tree.lines().any(|l| l.split(' ').next() == Some(name)), "{name} in the core's tree:\n{tree}");
    }
}

/// The guard band is rasterized and voxelized, so that what lies just off screen occludes, but
/// its AO is computed only where the image or the denoiser reads it: the image is the one a frame
/// that shades the whole band gives, bit for bit, and no texel far in the band is marked.
#[test]
fn the_guard_band_occludes_but_is_not_shaded() {
    use vsao::testing::multires::MARKED;
    let (scene, view) = default_view(80, 60);
    let mut r = Renderer::new(GpuContext::new_headless().unwrap()).unwrap();
    let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
    // Without the world grid, which would answer for the band's geometry as well.
    let settings = Settings {
        radius: 3.34,
        guard_band: Some(0.25),
        denoise: vsao::settings::MAX_DENOISE,
        samples: 6,
        world_grid: false,
        ..Settings::default()
    };
    for method in [Method::Vsao, Method::VsaoFull, Method::Gtao, Method::Vbao, Method::Vbao2Layer] {
        let mut images = Vec::new();
        let mut marked_far = Vec::new();
        for shade_band in [false, true] {
            vsao::testing::set_shade_guard_band(&mut r, shade_band);
            r.render(&vsao::FrameInput::new(&geometry, &view, &settings, method)).unwrap();
            images.push(r.last_frame().read_ao().unwrap());
            if method == Method::Vsao {
                // Level 0 texels more than twice the margin out from the image.
                let (layout, texels) = r.last_frame().read_multires().unwrap();
                let (ox, oy) = r.last_frame().output_origin();
                let far = 2 * vsao::testing::frame::ACTIVE_MARGIN + 2;
                let (w, h) = layout.sizes[0];
                let mut n = 0;
                for y in 0..h {
                    for x in 0..w {
                        let outside = x + far < ox || y + far < oy || x >= ox + 80 + far || y >= oy + 60 + far;
                        if outside && texels[layout.index(0, x, y)][3] as u32 & MARKED != 0 {
                            n += 1;
                        }
                    }
                }
                marked_far.push(n);
            }
        }
        assert_eq!(images[0], images[1], "{}: the image does not depend on the band's AO", method.name());
        if method == Method::Vsao {
            assert_eq!(marked_far[0], 0, "no texel far in the band is computed");
            assert!(marked_far[1] > 100, "shading the band computes its texels ({})", marked_far[1]);
        }
    }
    vsao::testing::set_shade_guard_band(&mut r, false);
    // And the band still occludes: without it the image is lighter (the default scene's walls
    // reach past the image's edges).
    r.render(&vsao::FrameInput::new(&geometry, &view, &Settings { guard_band: Some(0.25), ..settings }, Method::VsaoFull)).unwrap();
    let with_band = r.last_frame().read_ao().unwrap().mean_covered().unwrap();
    r.render(&vsao::FrameInput::new(&geometry, &view, &Settings { guard_band: Some(0.0), ..settings }, Method::VsaoFull)).unwrap();
    let without = r.last_frame().read_ao().unwrap().mean_covered().unwrap();
    assert!(with_band < without - 0.002, "the band's geometry occludes: mean {with_band:.4} with it, {without:.4} without");
}

/// The guard band's rule: for a scene framed by `Camera::frame` the reach of R from the scene's
/// centre is R·cos 20° / diagonal of the image (the bounding sphere fills the 40° field), rounded
/// up to a step and held within the rule's bounds; where the device cannot hold the widened frame
/// it narrows to the widest band that fits, while a band that is set is taken as set. With the
/// world grid, which answers for what lies off screen, the rule takes none.
#[test]
fn the_guard_bands_rule_follows_the_radius_and_fits_the_device() {
    use vsao::settings::{AUTO_GUARD_BAND_MAX, AUTO_GUARD_BAND_MIN, AUTO_GUARD_BAND_STEP};
    let scene = builtin("sphere").unwrap();
    let bounds = scene.mesh.bounds();
    let diagonal = bounds.extent().length();
    let mut engine = Renderer::new(default_limits_context()).unwrap();
    let small = View::new(vsao::Camera::frame(&bounds, 1.0), 256, 256);
    let half_angle = (0.5 * vsao::camera::AUTO_FOV_Y_DEG).to_radians();
    for fraction in [0.02, 0.08, 0.25, 0.3, 0.6] {
        let with_grid = Settings { radius: fraction * diagonal, ..Settings::default() };
        assert_eq!(engine.guard_band(&small, &bounds, &with_grid, vsao::Method::Vsao), 0.0, "no band with the world grid");
        let settings = Settings { world_grid: false, ..with_grid };
        let gtao = engine.guard_band(&small, &bounds, &with_grid, vsao::Method::Gtao);
        assert_eq!(gtao, engine.guard_band(&small, &bounds, &settings, vsao::Method::Vsao), "the baselines keep the rule's band");
        let reach = fraction * half_angle.cos();
        let expected = ((reach / AUTO_GUARD_BAND_STEP).ceil() * AUTO_GUARD_BAND_STEP).clamp(AUTO_GUARD_BAND_MIN, AUTO_GUARD_BAND_MAX);
        let band = engine.guard_band(&small, &bounds, &settings, vsao::Method::Vsao);
        assert!((band - expected).abs() < 1e-5, "radius {fraction} of the diagonal: band {band}, expected {expected}");
        let set = Settings { guard_band: Some(0.05), ..settings };
        assert_eq!(engine.guard_band(&small, &bounds, &set, vsao::Method::Vsao), 0.05, "a band that is set is taken as set");
    }
    // At 2048² with 25% of the diagonal the rule's 25% makes a 3072² frame, whose multiresolution
    // buffer is over the default 128 MiB binding: the band narrows to the widest that fits.
    let big = View::new(vsao::Camera::frame(&bounds, 1.0), 2048, 2048);
    let settings = Settings { radius: 0.25 * diagonal, world_grid: false, ..Settings::default() };
    let band = engine.guard_band(&big, &bounds, &settings, vsao::Method::Vsao);
    let mut fits = |b: f32| {
        let (wide, _) = big.with_guard_band(b);
        engine.tools().check_size(wide.width, wide.height, settings.bins, settings.levels).is_ok()
    };
    assert!(band < 0.25 && fits(band), "narrowed to {band}");
    assert!(!fits(band + AUTO_GUARD_BAND_STEP), "the widest band that fits: {band}");
}

/// A frustum wider than the traversal renders is refused before anything runs, naming the field
/// of view; the guard band's rule narrows the band until the widened frustum fits.
#[test]
fn too_wide_a_field_of_view_is_refused_and_the_band_narrows_to_fit() {
    use vsao::tools::MAX_FOV_DEG;
    let mut r = common::renderer();
    let scene = builtin("default").unwrap();
    let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
    let camera = scene.camera.unwrap();
    let s = Settings { radius: 1.0, ..Settings::default() };
    // Square images: the vertical field of view is the widest.
    let wide = View::new(vsao::Camera { fov_y_deg: MAX_FOV_DEG + 5.0, ..camera }, 32, 32);
    let e = r.render(&vsao::FrameInput::new(&geometry, &wide, &s, Method::Vsao)).unwrap_err();
    assert!(matches!(e, vsao::Error::Invalid { param: vsao::error::Param::Fov, .. }), "{e}");
    // 140° fits with no band, not with the rule's 10% or more: the rule narrows to what fits.
    let view = View::new(vsao::Camera { fov_y_deg: 140.0, ..camera }, 32, 32);
    let stats = r.render(&vsao::FrameInput::new(&geometry, &view, &s, Method::Vsao)).unwrap();
    let (banded, _) = view.with_guard_band(stats.guard_band);
    let t = banded.tan_half_fov();
    assert!(2.0 * t.x.max(t.y).atan().to_degrees() <= MAX_FOV_DEG, "band {} widens past the limit", stats.guard_band);
    // A band that is set is taken as set, and refused where it does not fit.
    let set = Settings { guard_band: Some(0.3), ..s };
    let e = r.render(&vsao::FrameInput::new(&geometry, &view, &set, Method::Vsao)).unwrap_err();
    assert!(e.to_string().contains("guard band of 0.3"), "{e}");
}

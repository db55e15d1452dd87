//! A frame index moves every pixel's sample pattern along the sequence: frame 0 is the still
//! image, the pattern cycles every `FRAME_CYCLE` frames, the directions of successive frames are
//! all distinct, and the mean of several frames is nearer the ray-traced reference than one frame.

mod common;

use vsao::image_io::AoImage;
use vsao::reference::RayScene;
use vsao::testing::sampling::{cosine_direction, gpu_pixel_jitter};
use vsao::{FrameInput, Method, Scene, SceneGeometry, Settings, View};

fn frame(r: &mut vsao::Renderer, geometry: &SceneGeometry, view: &View, s: &Settings, index: u32) -> AoImage {
    r.render(&FrameInput::new(geometry, view, s, Method::VsaoFull).with_frame_index(index)).unwrap();
    r.last_frame().read_ao().unwrap()
}

fn mae(a: &[f32], b: &AoImage) -> f64 {
    let pairs: Vec<f64> = a.iter().zip(&b.value).zip(&b.covered).filter(|(_, &c)| c).map(|((x, y), _)| f64::from((x - y).abs())).collect();
    pairs.iter().sum::<f64>() / pairs.len() as f64
}

#[test]
fn frame_zero_is_the_still_image_and_the_pattern_cycles() {
    let scene = Scene::load("default").unwrap();
    let framed = scene.framed(false, 1.0);
    let view = View::new(framed.camera, 48, 48);
    let s = Settings { radius: framed.default_radius, ..Settings::default() };
    let mut r = common::renderer();
    let geometry = SceneGeometry::upload(r.context(), &framed.scene.mesh).unwrap();
    r.render(&FrameInput::new(&geometry, &view, &s, Method::VsaoFull)).unwrap();
    let still = r.last_frame().read_ao().unwrap();
    assert_eq!(frame(&mut r, &geometry, &view, &s, 0).value, still.value, "frame 0 is the still image");
    let first = frame(&mut r, &geometry, &view, &s, 1);
    assert_ne!(first.value, still.value, "frame 1 samples other directions");
    let cycle = vsao::testing::frame::FRAME_CYCLE;
    assert_eq!(frame(&mut r, &geometry, &view, &s, cycle + 1).value, first.value, "the pattern cycles");
    assert_eq!(frame(&mut r, &geometry, &view, &s, 1).value, first.value, "a fixed index gives the same image");
}

#[test]
fn successive_frames_sample_distinct_directions() {
    // Every pixel's k frames of d directions are k·d distinct directions (at least 1e-4 apart).
    let (k, d) = (8u32, 12u32);
    for (x, y) in [(0, 0), (5, 9), (31, 2), (63, 63)] {
        let dirs: Vec<_> = (0..k)
            .flat_map(|f| {
                let jitter = gpu_pixel_jitter(x, y, vsao::testing::frame::pattern_seed(0, f));
                (0..d).map(move |i| cosine_direction(i, d, jitter))
            })
            .collect();
        for (a, da) in dirs.iter().enumerate() {
            for db in &dirs[a + 1..] {
                assert!(da.distance(*db) > 1e-4, "pixel ({x}, {y}): two of its {} directions coincide", k * d);
            }
        }
    }
}

#[test]
fn the_mean_of_frames_is_nearer_the_reference_than_one_frame() {
    // The default scene at 64², 6 directions a pixel and no denoiser, so that one frame's noise
    // dominates its error; 8 frames average 48 directions a pixel.
    let scene = Scene::load("default").unwrap();
    let framed = scene.framed(false, 1.0);
    let view = View::new(framed.camera, 64, 64);
    let s = Settings { radius: framed.default_radius, samples: 6, denoise: 0, ..Settings::default() };
    let reference = RayScene::new(&framed.scene.mesh).unwrap().render(&view, 1024, s.radius, 1, &|_| {}).unwrap().ao;
    let mut r = common::renderer();
    let geometry = SceneGeometry::upload(r.context(), &framed.scene.mesh).unwrap();
    let frames: Vec<AoImage> = (0..8).map(|i| frame(&mut r, &geometry, &view, &s, i)).collect();
    let single = mae(&frames[0].value, &reference);
    let mean: Vec<f32> = (0..frames[0].value.len()).map(|p| frames.iter().map(|f| f.value[p]).sum::<f32>() / 8.0).collect();
    let averaged = mae(&mean, &reference);
    eprintln!("one frame: MAE {single:.4}; the mean of 8: {averaged:.4}");
    // The noise of 6 binary directions is √(v(1−v)/6), 0.2 at v = 0.5; averaging 8 frames divides
    // it by √8, so the mean's error must fall clearly, to under 0.8 of one frame's.
    assert!(averaged < 0.8 * single, "8 frames' mean: MAE {averaged:.4}, one frame: {single:.4}");
}

//! The work counters (`vsao::counters`): the same counts for the same frame, counts that add up,
//! and no change to the image.

mod common;

use vsao::scene::builtin;
use vsao::{Method, SceneGeometry, Settings, View};

#[test]
fn counters_are_deterministic_add_up_and_leave_the_image_alone() {
    let mut r = common::renderer();
    let scene = builtin("default").unwrap();
    let view = View::new(scene.camera.unwrap(), 96, 72);
    let geometry = SceneGeometry::upload(r.context(), &scene.mesh).unwrap();
    let s = Settings { radius: 3.0, samples: 8, ..Settings::default() };
    for method in [Method::VsaoFull, Method::Vsao] {
        let frame = vsao::FrameInput::new(&geometry, &view, &s, method);
        r.render(&frame).unwrap();
        let plain = r.last_frame().read_ao().unwrap();
        assert_eq!(r.tools().read_counters().unwrap(), None, "off by default");
        r.tools().set_counters(true).unwrap();
        let mut runs = Vec::new();
        for _ in 0..2 {
            r.render(&frame).unwrap();
            assert_eq!(r.last_frame().read_ao().unwrap(), plain, "{}: counting changes no pixel", method.name());
            runs.push(r.tools().read_counters().unwrap().expect("counters are on"));
        }
        r.tools().set_counters(false).unwrap();
        let c = &runs[0];
        assert_eq!(runs[0], runs[1], "{}: the same counts for the same frame", method.name());
        eprintln!(
            "{}: {} points, {} directions, {:.1} words a point (p99 {}), {:.2} cells and {:.2} world voxels a direction, {} handed off, {} cut short; voxelization {} fragments, {} atomics",
            method.name(),
            c.points,
            c.directions,
            c.words_per_point(),
            c.words_per_point_quantile(0.99),
            c.screen_cells as f64 / c.directions as f64,
            c.world_voxels as f64 / c.directions as f64,
            c.handed_off,
            c.cut_short,
            c.voxel_fragments,
            c.voxel_atomics
        );
        assert_eq!(c.histogram.iter().sum::<u64>(), c.points, "every point is in the histogram");
        if method == Method::VsaoFull {
            // Every covered pixel is a point (no guard band with the world grid), of `samples`
            // directions.
            assert_eq!(c.points, plain.covered.iter().filter(|&&v| v).count() as u64);
            assert_eq!(c.directions, c.points * s.samples as u64);
        } else {
            // Each level takes its own number of directions.
            assert!(c.directions >= c.points, "{} directions", c.directions);
            assert!(c.points > 0 && c.points < plain.covered.iter().filter(|&&v| v).count() as u64, "{} points", c.points);
        }
        assert!(c.screen_cells >= c.directions, "every direction visits a cell");
        assert!(c.screen_words >= c.screen_cells / 2 && c.world_words > 0, "{c:?}");
        assert!(c.handed_off > 0 && c.handed_off < c.directions, "{} of {} handed off", c.handed_off, c.directions);
        assert_eq!(c.cut_short, 0, "no traversal meets its step limit here");
        // The near field reads at most a depth and a normal in each of two pixels a direction, and
        // blocks some directions at the scene's creases, not most.
        assert!(c.near_field_texels >= c.directions / 2 && c.near_field_texels <= 4 * c.directions, "{c:?}");
        assert!(c.near_field_blocked > 0 && 10 * c.near_field_blocked < c.directions, "{c:?}");
        // The voxelization (parity, closed solids): two atomics (the flip and its word in the
        // flip mask) a fragment whose first bin is in the grid, and every covered pixel has at
        // least two fragments (a solid's front and back).
        assert!(c.voxel_fragments >= 2 * plain.covered.iter().filter(|&&v| v).count() as u64, "{} fragments", c.voxel_fragments);
        assert!(c.voxel_atomics <= 2 * c.voxel_fragments && c.voxel_atomics * 10 >= c.voxel_fragments * 18, "{c:?}");
        // The resolves: the parity resolve reads every pixel's flip mask and writes its
        // occupied-word mask, and more for each covered pixel (its flip words, and the word masks
        // and words a union adds).
        let pixels = (view.width * view.height) as u64;
        let covered = plain.covered.iter().filter(|&&v| v).count() as u64;
        assert!(c.resolve_words_read >= pixels + covered && c.resolve_words_written >= pixels + covered, "{c:?}");
        // The pyramid: every column's mask, and its nonzero words (closed solids by parity: the
        // occupied-word masks name exactly those), each from four.
        let layout = vsao::testing::pyramid::PyramidLayout::new(view.width, view.height, s.bins);
        let columns: u64 = layout.sizes.iter().map(|&(w, h)| w as u64 * h as u64).sum();
        let nonzero = r.last_frame().read_pyramid().unwrap().iter().filter(|&&w| w != 0).count() as u64;
        assert_eq!(c.pyramid_words_written, columns + nonzero);
        assert_eq!(c.pyramid_words_read, 4 * (columns + nonzero));
        assert_eq!(c.pyramid_words_cleared, layout.total_words);
    }
    // The paper's point stepping builds no pyramid, and none is counted.
    r.tools().set_counters(true).unwrap();
    let steps = Settings { traversal: vsao::settings::Traversal::Steps, ..s };
    r.render(&vsao::FrameInput::new(&geometry, &view, &steps, Method::Vsao)).unwrap();
    let c = r.tools().read_counters().unwrap().expect("counters are on");
    assert_eq!((c.pyramid_words_read, c.pyramid_words_written, c.pyramid_words_cleared), (0, 0, 0));
    // Nor has it a near field; nor has the exact traversal without one.
    assert_eq!((c.near_field_texels, c.near_field_blocked), (0, 0));
    let without = Settings { near_field: false, ..s };
    r.render(&vsao::FrameInput::new(&geometry, &view, &without, Method::Vsao)).unwrap();
    let c = r.tools().read_counters().unwrap().expect("counters are on");
    assert_eq!((c.near_field_texels, c.near_field_blocked), (0, 0));
    assert!(c.directions > 0);
}

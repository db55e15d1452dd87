//! `vsao view` in a real window: under Xvfb on the machine's Vulkan driver (lavapipe where there
//! is no GPU), screenshots taken with ImageMagick's `import`, the mouse moved with `xdotool`.
//! `sh scripts/ensure-test-tools.sh` installs the three where they are missing.
#![cfg(all(feature = "viewer", target_os = "linux"))]

use std::path::Path;
use std::process::Command;

const VSAO: &str = env!("CARGO_BIN_EXE_vsao");
/// The rendered image's size: small, so that lavapipe draws a frame in a fraction of a second.
const SIZE: &str = "320x240";

fn require_tools() {
    for tool in ["xvfb-run", "xdotool", "import", "convert"] {
        let found = Command::new("sh").args(["-c", &format!("command -v {tool}")]).output().is_ok_and(|o| o.status.success());
        assert!(found, "{tool} is missing: `sh scripts/ensure-test-tools.sh` installs xvfb, xdotool and imagemagick");
    }
}

/// Runs `script` (sh) under a fresh Xvfb display in `dir`, with `$VSAO` set; its output on failure.
fn under_xvfb(dir: &Path, script: &str) {
    std::fs::write(dir.join("script.sh"), script).unwrap();
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24", "sh", "script.sh"])
        .current_dir(dir)
        .env("VSAO", VSAO)
        .env("WGPU_BACKEND", "vulkan")
        .output()
        .unwrap();
    let log = std::fs::read_to_string(dir.join("viewer.log")).unwrap_or_default();
    assert!(
        out.status.success(),
        "the script failed:\n{}\n{}\nviewer: {log}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A binary PPM (what `import` and `convert` write for `.ppm`): width, height, RGB bytes.
struct Rgb {
    width: usize,
    height: usize,
    data: Vec<u8>,
}

impl Rgb {
    fn read(path: &Path) -> Rgb {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // "P6" w h maxval, whitespace-separated, then one whitespace byte and the pixels.
        let mut fields = Vec::new();
        let mut i = 0;
        while fields.len() < 4 {
            while bytes[i].is_ascii_whitespace() {
                i += 1;
            }
            let start = i;
            while !bytes[i].is_ascii_whitespace() {
                i += 1;
            }
            fields.push(String::from_utf8_lossy(&bytes[start..i]).into_owned());
        }
        assert_eq!((fields[0].as_str(), fields[3].as_str()), ("P6", "255"), "{}", path.display());
        let (width, height) = (fields[1].parse().unwrap(), fields[2].parse().unwrap());
        let data = bytes[i + 1..i + 1 + width * height * 3].to_vec();
        Rgb { width, height, data }
    }

    /// The grey level (mean of R, G, B) at (x, y).
    fn grey(&self, x: usize, y: usize) -> f64 {
        let p = &self.data[(y * self.width + x) * 3..][..3];
        (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0
    }
}

/// The `name x0 y0 x1 y1` lines and the state line of the viewer's widget map.
fn widget(map: &str, name: &str) -> [usize; 4] {
    let line = map.lines().find(|l| l.split_whitespace().next() == Some(name)).unwrap_or_else(|| panic!("no {name} in the map:\n{map}"));
    let v: Vec<usize> = line.split_whitespace().skip(1).map(|n| n.parse().unwrap()).collect();
    [v[0], v[1], v[2], v[3]]
}

/// Shell functions for the scripts: wait until the viewer's map says its average is complete
/// with more than N frames rendered; take a screenshot of the whole screen.
const HELPERS: &str = r#"
set -eu
settled() {
    # settled N: the viewer has rendered more than N frames and its average is complete.
    for i in $(seq 1 600); do
        if [ -f map.txt ] && awk -v n="$1" '$1 == "state" && $2 > n && $4 == "complete" { ok = 1 } END { exit !ok }' map.txt; then
            sleep 0.3
            return 0
        fi
        sleep 0.3
    done
    echo "the viewer did not settle after frame $1" >&2
    cat map.txt >&2 || true
    exit 1
}
rendered() { awk '$1 == "state" { print $2 }' map.txt; }
drawn() {
    # drawn N: the viewer has rendered more than N frames, so it has taken the input before them.
    for i in $(seq 1 600); do
        if [ "$(rendered)" -gt "$1" ]; then
            return 0
        fi
        sleep 0.1
    done
    echo "the viewer drew nothing after frame $1" >&2
    exit 1
}
"#;

/// The window shows the default scene shaded, as `vsao render --preset temporal --shaded` (the
/// viewer's preset, whose first frame has no history) shades it, and moving the
/// radius slider with the mouse darkens the image (a wider radius finds more occluders).
#[test]
fn the_window_shows_the_shaded_scene_and_the_radius_slider_darkens_it() {
    require_tools();
    let dir = tempfile::tempdir().unwrap();
    let script = format!(
        r#"{HELPERS}
"$VSAO" view default --size {SIZE} --accumulate 1 --widget-map map.txt 2>viewer.log &
pid=$!
settled 0
import -window root -depth 8 before.ppm
cp map.txt map_before.txt
wid=$(xdotool search --name "vsao view" | head -n 1)
eval "$(xdotool getwindowgeometry --shell "$wid")"
set -- $(awk '$1 == "radius" {{ print $2, $3, $4, $5 }}' map.txt)
# Press on the radius rail's left end and drag to 95% of it. Each step waits for a frame drawn
# after it, so that the press, the move and the release reach the slider in three frames, however
# slowly the machine draws (in one frame the slider would take only the press).
y=$(( ($2 + $4) / 2 ))
x0=$(( $1 + 4 ))
x1=$(( $1 + ($3 - $1) * 95 / 100 ))
n=$(rendered)
xdotool mousemove $((X + x0)) $((Y + y))
sleep 0.3
xdotool mousedown 1
sleep 0.3
drawn "$n"
m=$(rendered)
xdotool mousemove $((X + x1)) $((Y + y))
sleep 0.3
drawn "$m"
xdotool mouseup 1
sleep 0.3
settled "$n"
import -window root -depth 8 after.ppm
kill $pid
"$VSAO" render default --size {SIZE} --preset temporal --shaded shaded.png -o ao.png 2>>viewer.log
convert shaded.png -depth 8 shaded.ppm
"#
    );
    under_xvfb(dir.path(), &script);
    let map = std::fs::read_to_string(dir.path().join("map_before.txt")).unwrap();
    let [x0, y0, x1, y1] = widget(&map, "image");
    assert_eq!((x1 - x0, y1 - y0), (320, 240), "the image is shown at its own size: {map}");
    let before = Rgb::read(&dir.path().join("before.ppm"));
    let after = Rgb::read(&dir.path().join("after.ppm"));
    let shaded = Rgb::read(&dir.path().join("shaded.ppm"));
    let (w, h) = (shaded.width, shaded.height);
    assert_eq!((w, h), (320, 240));
    // Where there is geometry (the viewer's background is dark grey, render's black).
    let covered = vsao::image_io::read_png(&dir.path().join("ao.png")).unwrap().covered;

    // The window's image is `render --shaded`'s, texel for texel: the same frame, the same shading,
    // shown one texel a pixel without dithering (8-bit rounding of the two paths may differ by one
    // level where a value falls on a rounding boundary).
    let mut off = 0;
    let mut levels = std::collections::BTreeSet::new();
    for y in 0..h {
        for x in 0..w {
            if !covered[y * w + x] {
                continue;
            }
            let (shown, expected) = (before.grey(x0 + x, y0 + y), shaded.grey(x, y));
            levels.insert(shown as u32);
            if (shown - expected).abs() > 1.0 {
                off += 1;
            }
        }
    }
    let n = covered.iter().filter(|&&c| c).count();
    assert!(n > w * h / 2, "the default scene fills most of the image");
    assert!(off * 1000 <= n, "{off} of {n} pixels differ from render --shaded by more than a level");
    assert!(levels.len() > 50, "a shaded image has many grey levels, this one {}", levels.len());

    // A larger radius can only add occluders: the image darkens, and hardly any pixel lightens.
    let map_after = std::fs::read_to_string(dir.path().join("map.txt")).unwrap();
    assert_eq!(widget(&map_after, "image"), [x0, y0, x1, y1]);
    let (mut sum_before, mut sum_after, mut lighter) = (0.0, 0.0, 0);
    for y in 0..h {
        for x in 0..w {
            if !covered[y * w + x] {
                continue;
            }
            let (b, a) = (before.grey(x0 + x, y0 + y), after.grey(x0 + x, y0 + y));
            sum_before += b;
            sum_after += a;
            if a > b + 2.0 {
                lighter += 1;
            }
        }
    }
    let covered = covered.iter().filter(|&&c| c).count();
    let (mean_before, mean_after) = (sum_before / covered as f64, sum_after / covered as f64);
    eprintln!(
        "window image against render --shaded: {off} of {n} pixels off by more than a level, {} grey levels; \
         radius slider dragged: mean grey {mean_before:.1} -> {mean_after:.1}, {lighter} of {covered} pixels lighter",
        levels.len()
    );
    assert!(mean_after < mean_before - 5.0, "the wider radius darkens the image: mean {mean_before:.1} → {mean_after:.1}");
    assert!(lighter * 100 <= covered, "{lighter} of {covered} pixels got lighter");
}

/// `--screenshot` with `--exit-after-screenshot` writes the AO as `vsao render` does, bit for bit:
/// the viewer renders through the engine API (`Renderer::encode` into its own encoder), and an
/// average of one frame is that frame. With more frames, it is their mean: closer to a
/// many-direction render than one frame is.
#[test]
fn the_viewers_screenshot_is_renders_image() {
    require_tools();
    let dir = tempfile::tempdir().unwrap();
    let script = format!(
        r#"{HELPERS}
"$VSAO" view default --size {SIZE} --preset high --samples 4 --accumulate 1 --screenshot one.png --exit-after-screenshot 2>viewer.log
"$VSAO" view default --size {SIZE} --preset high --samples 4 --accumulate 16 --screenshot sixteen.png --exit-after-screenshot 2>>viewer.log
"$VSAO" render default --size {SIZE} --samples 4 -o render.png 2>>viewer.log
"$VSAO" render default --size {SIZE} --samples 64 -o many.png 2>>viewer.log
"#
    );
    under_xvfb(dir.path(), &script);
    let read = |name: &str| vsao::image_io::read_png(&dir.path().join(name)).unwrap();
    let (one, render) = (read("one.png"), read("render.png"));
    assert_eq!(one, render, "one averaged frame is render's image");
    let (sixteen, many) = (read("sixteen.png"), read("many.png"));
    let mae = |a: &vsao::image_io::AoImage| {
        let d: Vec<f64> =
            a.value.iter().zip(&many.value).zip(&many.covered).filter(|(_, &c)| c).map(|((x, y), _)| (x - y).abs() as f64).collect();
        d.iter().sum::<f64>() / d.len() as f64
    };
    // Sixteen frames of 4 directions against one frame of 64: the noise of the mean falls as
    // 1/√16; it is not the same pattern, so not zero. One frame of 4 has 4× the noise's σ.
    let (err_one, err_sixteen) = (mae(&one), mae(&sixteen));
    eprintln!("against 64 directions in one frame: MAE {err_one:.4} (1 frame of 4), {err_sixteen:.4} (16 frames of 4 averaged)");
    assert!(err_sixteen < 0.5 * err_one, "the average converges: MAE {err_one:.4} (1 frame) → {err_sixteen:.4} (16 frames)");
}

/// `--wipe reference`: the right side of the split is the ray-traced reference of the view,
/// traced on demand, pixel for pixel the image `vsao reference` writes for the same view, seed and
/// rays; the left side stays vsao's frame.
#[test]
fn the_reference_wipe_shows_the_ray_traced_image() {
    require_tools();
    let dir = tempfile::tempdir().unwrap();
    let script = format!(
        r#"{HELPERS}
"$VSAO" view default --size {SIZE} --accumulate 1 --show ao --wipe reference --reference-spp 16 --widget-map map.txt 2>viewer.log &
pid=$!
settled 0
import -window root -depth 8 window.ppm
cp map.txt map_shown.txt
kill $pid
"$VSAO" reference default --size {SIZE} --spp 16 -o reference.png 2>>viewer.log
"$VSAO" render default --size {SIZE} --preset temporal -o render.png 2>>viewer.log
"#
    );
    under_xvfb(dir.path(), &script);
    let map = std::fs::read_to_string(dir.path().join("map_shown.txt")).unwrap();
    let [x0, y0, ..] = widget(&map, "image");
    let window = Rgb::read(&dir.path().join("window.ppm"));
    let read = |name: &str| vsao::image_io::read_png(&dir.path().join(name)).unwrap();
    let (reference, render) = (read("reference.png"), read("render.png"));
    let (w, h) = (reference.width as usize, reference.height as usize);
    // The AO view shows visibility v as the grey level round(255·v). Away from the split's line
    // (drawn at the middle column, 1.5 points wide) and the labels over the top corners (the top
    // 24 rows), each side is its own image.
    let off_by = |image: &vsao::image_io::AoImage, columns: std::ops::Range<usize>| {
        let (mut off, mut n) = (0, 0);
        for y in 24..h {
            for x in columns.clone() {
                if image.covered[y * w + x] {
                    n += 1;
                    if (window.grey(x0 + x, y0 + y) - 255.0 * image.value[y * w + x] as f64).abs() > 1.0 {
                        off += 1;
                    }
                }
            }
        }
        (off, n)
    };
    let (off_right, n_right) = off_by(&reference, w / 2 + 3..w);
    let (off_left, n_left) = off_by(&render, 0..w / 2 - 3);
    eprintln!("reference side: {off_right} of {n_right} pixels off by more than a level; vsao side: {off_left} of {n_left}");
    assert!(n_right > w * h / 4 && n_left > w * h / 4, "both halves show the scene");
    // As in the shaded test: 8-bit rounding on two paths may differ by a level at a boundary.
    assert!(off_right * 1000 <= n_right, "the right side is the reference: {off_right} of {n_right} pixels differ");
    assert!(off_left * 1000 <= n_left, "the left side is vsao's frame: {off_left} of {n_left} pixels differ");
    // And the two sides differ: the reference is not vsao's image.
    let (off_cross, _) = off_by(&render, w / 2 + 3..w);
    assert!(off_cross > n_right / 4, "the reference side differs from vsao's frame ({off_cross} of {n_right} pixels)");
}

//! Where an image's error lies: its MAE and bias split by what the G-buffer's depth says about
//! each pixel, so that a systematic error can be traced to the geometry that makes it.
//!
//! Each *axis* splits the pixels both images cover into classes; every covered pixel falls in
//! exactly one class of each axis. For each class: its pixels, its MAE and bias, and its shares
//! of the image's error: `error_share` = ∑|A − B| over the class / ∑|A − B| over the image, and
//! `bias_share` = ∑(A − B) over the class / the image's pixel count, so the classes' `bias_share`s
//! add up to the image's bias.
//!
//! - **Edge distance and side.** A pixel is on a *depth edge* when a 4-neighbour is background or its view
//!   depth differs by more than [`EDGE_SLOPE`] pixel footprints at the nearer depth (a surface
//!   turned more than 76° from the view ray steps by less). The rule follows the pixel, not the
//!   depth: a fin 1,300 units away and a gap behind it 10 units deep is an edge, where the halo
//!   band's relative jump ([`super::DISCONTINUITY_RELATIVE`], 65 units there) sees none. The
//!   distance is the 8-connected (chessboard) distance in pixels to the nearest edge pixel. Within
//!   7 pixels the classes also say whether that edge pixel is the near side (a silhouette: the
//!   pixel's surface is in front of what lies across the edge, or of the background) or the far
//!   side (what a silhouette hides part of: a halo's place, and the floor of a gap).
//! - **Width on screen.** Along each row and column the covered pixels between depth edges form
//!   runs. A run whose two ends are both near sides is a *part* (in front of what lies on either
//!   side: a strap, a fin); one whose two ends are both far sides is a *gap* (behind: between two
//!   fins); one with a near end and a far end is a step (a ledge). A pixel takes the narrower of
//!   its row's and its column's runs that end at edges on both sides (not at the image's border),
//!   and is classed by that run's kind and width: a run one or two pixels wide is where a voxel
//!   column a whole pixel wide is wider than the geometry.
//! - **Reference AO** (the second image's value): the error's split between open surfaces and
//!   creases.
//! - **View depth**: the covered pixels' quarters by depth, nearest first. A pixel's footprint
//!   grows with its depth while the depth bins do not, so a bias that follows the pixel's size
//!   shows as a trend across the quarters.

use std::collections::VecDeque;

use crate::error::{Error, Result};
use crate::image_io::AoImage;

/// A depth step between neighbours, in pixel footprints at the nearer depth, beyond which they
/// lie across a depth edge (tan 76°).
pub const EDGE_SLOPE: f32 = 4.0;

/// One class of an axis, with the error over its pixels.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Class {
    pub label: String,
    pub pixels: usize,
    pub mae: f64,
    pub bias: f64,
    /// This class's ∑|A − B| over the image's.
    pub error_share: f64,
    /// This class's ∑(A − B) over the image's pixel count: the classes' add up to the image's bias.
    pub bias_share: f64,
}

/// One way of splitting the pixels.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Axis {
    pub name: String,
    pub classes: Vec<Class>,
}

/// Splits the error of `a` against the reference `b` along each axis of the module docs, with
/// `depth` the view depth of the images (0 and uncovered on background) and `fov_y_deg` the
/// camera's vertical field of view.
pub fn breakdown(a: &AoImage, b: &AoImage, depth: &AoImage, fov_y_deg: f32) -> Result<Vec<Axis>> {
    if !(fov_y_deg.is_finite() && fov_y_deg > 0.0 && fov_y_deg < 180.0) {
        return Err(Error::Setting(format!("the field of view {fov_y_deg}° is outside (0, 180)")));
    }
    let size = (a.width, a.height);
    if (b.width, b.height) != size || (depth.width, depth.height) != size {
        return Err(Error::Setting(format!(
            "the images and the depth differ in size: {}x{}, {}x{} and {}x{}",
            a.width, a.height, b.width, b.height, depth.width, depth.height
        )));
    }
    let both: Vec<bool> = (0..a.covered.len()).map(|i| a.covered[i] && b.covered[i] && depth.covered[i]).collect();
    let n = both.iter().filter(|&&c| c).count();
    if n == 0 {
        return Err(Error::Setting("the images and the depth share no covered pixel".into()));
    }
    // A pixel's footprint at view depth 1.
    let footprint = 2.0 * (0.5 * fov_y_deg.to_radians()).tan() / depth.height as f32;
    let edges = Edges::of(depth, EDGE_SLOPE * footprint);
    let (distance, nearest_is_near) = edges.distances();
    let widths = Widths::of(&edges, depth);
    let mut depths: Vec<f32> = (0..both.len()).filter(|&i| both[i]).map(|i| depth.value[i]).collect();
    depths.sort_by(f32::total_cmp);
    let quartile = |q: usize| depths[(q * n / 4).min(n - 1)];
    let cuts = [quartile(1), quartile(2), quartile(3)];

    let split = |name: String, labels: Vec<String>, class_of: &dyn Fn(usize) -> usize| {
        let mut sums = vec![(0usize, 0.0f64, 0.0f64); labels.len()];
        for i in (0..both.len()).filter(|&i| both[i]) {
            let c = class_of(i);
            let d = a.value[i] as f64 - b.value[i] as f64;
            sums[c].0 += 1;
            sums[c].1 += d.abs();
            sums[c].2 += d;
        }
        let total_abs: f64 = sums.iter().map(|s| s.1).sum::<f64>().max(f64::MIN_POSITIVE);
        let classes = labels
            .into_iter()
            .zip(sums)
            .map(|(label, (pixels, abs, signed))| {
                let mean = |s: f64| if pixels > 0 { s / pixels as f64 } else { 0.0 };
                Class { label, pixels, mae: mean(abs), bias: mean(signed), error_share: abs / total_abs, bias_share: signed / n as f64 }
            })
            .collect();
        Axis { name, classes }
    };
    let strings = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();

    // Within 7 pixels, by the nearest edge's side; farther, by distance alone.
    const NEAR_CLASSES: [(u32, &str); 4] = [(0, "0"), (1, "1"), (3, "2-3"), (7, "4-7")];
    let mut edge_labels: Vec<String> = Vec::new();
    for side in ["near side", "far side"] {
        edge_labels.extend(NEAR_CLASSES.iter().map(|c| format!("{side} {}", c.1)));
    }
    edge_labels.extend(["8-15".to_string(), "16+".to_string()]);
    let edges_axis = split("edge distance (px), by the nearest edge's side".into(), edge_labels, &|i| {
        let d = distance[i];
        match NEAR_CLASSES.iter().position(|&(upto, _)| d <= upto) {
            Some(k) if nearest_is_near[i] => k,
            Some(k) => NEAR_CLASSES.len() + k,
            None if d <= 15 => 2 * NEAR_CLASSES.len(),
            None => 2 * NEAR_CLASSES.len() + 1,
        }
    });
    let width = split(
        "width on screen (px)".into(),
        strings(&["part 1-2", "part 3-8", "gap 1-2", "gap 3-8", "step 1-2", "step 3-8", "wider"]),
        &|i| match widths.narrowest[i] {
            Some((kind, w)) if w <= 8 => 2 * kind as usize + (w > 2) as usize,
            _ => 6,
        },
    );
    const AO_CLASSES: [(f32, &str); 4] = [(0.5, "< 0.5"), (0.8, "0.5-0.8"), (0.95, "0.8-0.95"), (f32::INFINITY, ">= 0.95")];
    let reference_ao = split("reference AO".into(), AO_CLASSES.iter().map(|c| c.1.to_string()).collect(), &|i| {
        AO_CLASSES.iter().position(|&(below, _)| b.value[i] < below).unwrap_or(AO_CLASSES.len() - 1)
    });
    let bounds = [depths[0], cuts[0], cuts[1], cuts[2], depths[n - 1]];
    let depth_labels = (0..4).map(|q| format!("quarter {}: {:.4}-{:.4}", q + 1, bounds[q], bounds[q + 1])).collect();
    let view_depth = split("view depth".into(), depth_labels, &|i| cuts.iter().filter(|&&c| depth.value[i] >= c).count());
    Ok(vec![edges_axis, width, reference_ao, view_depth])
}

/// The breakdown as a Markdown table, one row a class.
pub fn table(axes: &[Axis]) -> String {
    let mut s = String::from("| axis | class | pixels | MAE | bias | share of error | share of bias |\n|---|---|---|---|---|---|---|\n");
    for axis in axes {
        for c in &axis.classes {
            s += &format!(
                "| {} | {} | {} | {:.4} | {:+.4} | {:.1}% | {:+.4} |\n",
                axis.name,
                c.label,
                c.pixels,
                c.mae,
                c.bias,
                100.0 * c.error_share,
                c.bias_share
            );
        }
    }
    s
}

/// What crosses a pixel's four sides: for each pixel, whether it is an edge pixel and, if so,
/// whether it is the edge's near side.
struct Edges {
    width: usize,
    height: usize,
    /// `None` off edges; `Some(true)` where the pixel is nearer than something across an edge.
    side: Vec<Option<bool>>,
    /// Whether the step from pixel i to its right neighbour (`.0`) or the one below (`.1`) is an edge.
    cut: Vec<(bool, bool)>,
}

impl Edges {
    /// `step` is the depth step at view depth 1 beyond which two neighbours lie across an edge.
    fn of(depth: &AoImage, step: f32) -> Edges {
        let (w, h) = (depth.width as usize, depth.height as usize);
        let jump = |i: usize, j: usize| {
            let (d0, d1) = (depth.value[i], depth.value[j]);
            !depth.covered[j] || (d0 - d1).abs() > step * d0.min(d1)
        };
        let mut side = vec![None; w * h];
        let mut cut = vec![(false, false); w * h];
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if !depth.covered[i] {
                    continue;
                }
                let right = (x + 1 < w).then(|| i + 1);
                let below = (y + 1 < h).then(|| i + w);
                cut[i] = (right.is_some_and(|j| jump(i, j)), below.is_some_and(|j| jump(i, j)));
                let neighbours = [(x > 0).then(|| i - 1), right, (y > 0).then(|| i - w), below];
                for j in neighbours.into_iter().flatten() {
                    if jump(i, j) {
                        // Near when what lies across is background or farther.
                        let near = !depth.covered[j] || depth.value[j] > depth.value[i];
                        side[i] = Some(side[i].unwrap_or(false) || near);
                    }
                }
            }
        }
        Edges { width: w, height: h, side, cut }
    }

    /// Each pixel's chessboard distance to the nearest edge pixel (`u32::MAX` where there is
    /// none), and whether that edge pixel is a near side: a breadth-first search from every edge
    /// pixel at once.
    fn distances(&self) -> (Vec<u32>, Vec<bool>) {
        let (w, h) = (self.width as i64, self.height as i64);
        let mut distance = vec![u32::MAX; self.side.len()];
        let mut near = vec![false; self.side.len()];
        let mut queue = VecDeque::new();
        for (i, s) in self.side.iter().enumerate() {
            if let Some(is_near) = *s {
                distance[i] = 0;
                near[i] = is_near;
                queue.push_back(i);
            }
        }
        while let Some(i) = queue.pop_front() {
            let (x, y) = ((i as i64) % w, (i as i64) / w);
            for (dx, dy) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let j = (ny * w + nx) as usize;
                if distance[j] == u32::MAX {
                    distance[j] = distance[i] + 1;
                    near[j] = near[i];
                    queue.push_back(j);
                }
            }
        }
        (distance, near)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Run {
    Part,
    Gap,
    Step,
}

/// For each pixel, the narrower of its row's and column's runs whose two ends are edges (not the
/// image's border).
struct Widths {
    narrowest: Vec<Option<(Run, u32)>>,
}

impl Widths {
    fn of(edges: &Edges, depth: &AoImage) -> Widths {
        let (w, h) = (edges.width, edges.height);
        let mut narrowest: Vec<Option<(Run, u32)>> = vec![None; w * h];
        // A line of pixels (a row or a column) as indices, and whether the step after each is an edge.
        let mut scan = |line: &[usize], cut_after: &dyn Fn(usize) -> bool| {
            let mut start = 0;
            while start < line.len() {
                if !depth.covered[line[start]] {
                    start += 1;
                    continue;
                }
                let mut end = start;
                while end + 1 < line.len() && !cut_after(line[end]) {
                    end += 1;
                }
                // A run's end is near where what lies across it is background or farther, far
                // where it is nearer; the image's border tells nothing.
                let across =
                    |inside: usize, outside: Option<usize>| outside.map(|o| !depth.covered[o] || depth.value[o] > depth.value[inside]);
                let before = start.checked_sub(1).map(|k| line[k]);
                let after = (end + 1 < line.len()).then(|| line[end + 1]);
                let kind = match (across(line[start], before), across(line[end], after)) {
                    (Some(true), Some(true)) => Some(Run::Part),
                    (Some(false), Some(false)) => Some(Run::Gap),
                    (Some(_), Some(_)) => Some(Run::Step),
                    _ => None,
                };
                if let Some(kind) = kind {
                    let width = (end - start + 1) as u32;
                    for &i in &line[start..=end] {
                        if narrowest[i].is_none_or(|(_, old)| width < old) {
                            narrowest[i] = Some((kind, width));
                        }
                    }
                }
                start = end + 1;
            }
        };
        for y in 0..h {
            let row: Vec<usize> = (0..w).map(|x| y * w + x).collect();
            scan(&row, &|i| edges.cut[i].0);
        }
        for x in 0..w {
            let column: Vec<usize> = (0..h).map(|y| y * w + x).collect();
            scan(&column, &|i| edges.cut[i].1);
        }
        Widths { narrowest }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 12 × 8 image: a floor at depth 10, a 2-pixel-wide post at depth 5 in columns 3–4, a
    /// 1-pixel gap (depth 20) at column 9.
    fn scene() -> AoImage {
        let mut d = AoImage::new(12, 8);
        for y in 0..8 {
            for x in 0..12 {
                let i = y * 12 + x;
                d.covered[i] = true;
                d.value[i] = match x {
                    3 | 4 => 5.0,
                    9 => 20.0,
                    _ => 10.0,
                };
            }
        }
        d
    }

    fn image(depth: &AoImage, f: impl Fn(usize) -> f32) -> AoImage {
        let mut img = depth.clone();
        for (i, v) in img.value.iter_mut().enumerate() {
            *v = f(i);
        }
        img
    }

    #[test]
    fn a_post_and_a_gap_are_classed_by_their_width_and_side() {
        let depth = scene();
        let edges = Edges::of(&depth, 0.05);
        let widths = Widths::of(&edges, &depth);
        // The post's two columns are a part 2 wide, the gap's column a gap 1 wide. The floor
        // between them (columns 5–8) is a step: its left end lies behind the post (a far side),
        // its right end in front of the gap (a near side). The columns run border to border.
        assert_eq!(widths.narrowest[3], Some((Run::Part, 2)));
        assert_eq!(widths.narrowest[4], Some((Run::Part, 2)));
        assert_eq!(widths.narrowest[9], Some((Run::Gap, 1)));
        assert_eq!(widths.narrowest[6], Some((Run::Step, 4)));
        assert_eq!(widths.narrowest[0], None, "the run from the border");
        let (distance, near) = edges.distances();
        assert_eq!((distance[3], near[3]), (0, true));
        assert_eq!((distance[2], near[2]), (0, false));
        assert_eq!((distance[0], near[0]), (2, false));
        assert_eq!((distance[6], near[6]), (1, false), "column 5, the post's far side, is next to it");
        assert_eq!((distance[7], near[7]), (1, true), "column 8 lies in front of the gap");
        assert_eq!((distance[10], near[10]), (0, true), "beside the gap, in front of it");
    }

    #[test]
    fn the_classes_share_out_the_error_and_the_bias() {
        let depth = scene();
        // A darker post, a lighter gap, and a small error elsewhere that changes sign by row.
        let reference = image(&depth, |_| 0.8);
        let a = image(&depth, |i| match i % 12 {
            3 | 4 => 0.6,
            9 => 0.9,
            _ => 0.8 + if (i / 12) % 2 == 0 { 0.01 } else { -0.01 },
        });
        let axes = breakdown(&a, &reference, &depth, 40.0).unwrap();
        let n = 96.0;
        let image_bias = (16.0 * -0.2 + 8.0 * 0.1) / n;
        for axis in &axes {
            assert_eq!(axis.classes.iter().map(|c| c.pixels).sum::<usize>(), 96, "{}", axis.name);
            let bias: f64 = axis.classes.iter().map(|c| c.bias_share).sum();
            assert!((bias - image_bias).abs() < 1e-6, "{}: {bias} against {image_bias}", axis.name);
            let share: f64 = axis.classes.iter().map(|c| c.error_share).sum();
            assert!((share - 1.0).abs() < 1e-9, "{}: {share}", axis.name);
        }
        let width = &axes[1];
        assert_eq!((width.classes[0].pixels, width.classes[2].pixels), (16, 8));
        assert!((width.classes[0].bias + 0.2).abs() < 1e-6 && (width.classes[2].bias - 0.1).abs() < 1e-6);
        // The post is nearest: the first quarter of the depths holds its 16 pixels (the floor's
        // depth is every cut, so the ties go to the last quarter).
        let nearest = &axes[3].classes[0];
        assert_eq!(nearest.pixels, 16, "{}", nearest.label);
    }

    #[test]
    fn images_of_another_size_are_refused() {
        let depth = scene();
        let small = AoImage::new(4, 4);
        assert!(breakdown(&small, &depth, &depth, 40.0).is_err());
        assert!(breakdown(&depth, &depth, &depth, 180.0).is_err());
    }
}

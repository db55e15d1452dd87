//! Line plots (plotters, bitmap) and image grids, written atomically as PNG.

use std::path::Path;

use plotters::prelude::*;
use vsao::image_io::{write_rgb_png, AoImage};
use vsao::{Error, Result};

/// One line of a plot: its name and its (x, y) points.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// Plot size, pixels.
const PLOT_SIZE: (u32, u32) = (900, 560);

/// Font files tried for the plots' text, after `$VSAO_FONT`.
const FONT_PATHS: [&str; 5] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/Library/Fonts/Arial Unicode.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Registers a TrueType font for the plots' text, once.
pub fn register_font() -> Result<()> {
    let env = std::env::var("VSAO_FONT").ok();
    let candidates = env.iter().map(String::as_str).chain(FONT_PATHS);
    for path in candidates {
        if let Ok(bytes) = std::fs::read(path) {
            // plotters keeps fonts for the life of the program.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                return Ok(());
            }
        }
    }
    Err(Error::Setting(format!("no TrueType font for the plots' text: set VSAO_FONT to a .ttf file (tried {})", FONT_PATHS.join(", "))))
}

fn plot_error(e: impl std::fmt::Display) -> Error {
    Error::Gpu(format!("drawing a plot: {e}"))
}

/// Range of the series' values along one axis, widened a little; `log` keeps it positive, and
/// `headroom` leaves space above the data for the legend (the y axis).
fn range(values: impl Iterator<Item = f64>, log: bool, headroom: bool) -> (f64, f64) {
    let v: Vec<f64> = values.filter(|v| v.is_finite() && (!log || *v > 0.0)).collect();
    let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        return (1.0, 10.0);
    }
    // The legend sits in the upper left, over the headroom.
    let (log_top, linear_top) = if headroom { (4.0, 0.45) } else { (1.25, 0.08) };
    if log {
        (lo / 1.25, hi * log_top)
    } else {
        // Errors and other non-negative values start at 0, so that slopes read true.
        let span = (hi - lo).max(1e-6);
        (if lo >= 0.0 { 0.0 } else { lo - 0.08 * span }, hi + linear_top * span)
    }
}

/// A tick label: integers without decimals, small values with enough of them.
fn tick(v: f64) -> String {
    if v.abs() >= 100.0 || (v.fract() == 0.0 && v.abs() >= 1.0) {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.3}")
    }
}

/// Draws `series` against a log-scaled x axis, with a log (`log_y`) or linear y axis, to `path`.
pub fn line_plot(path: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series], log_y: bool) -> Result<()> {
    let (w, h) = PLOT_SIZE;
    let mut buffer = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let (x0, x1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)), true, false);
        let (y0, y1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)), log_y, true);
        let mut builder = ChartBuilder::on(&root);
        builder.caption(title, ("sans-serif", 24)).margin(16).x_label_area_size(48).y_label_area_size(72);
        // The two y scales are different types in plotters; one macro draws either.
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart.map_err(plot_error)?;
                chart
                    .configure_mesh()
                    .x_desc(x_label)
                    .y_desc(y_label)
                    .x_labels(8)
                    .y_labels(8)
                    .x_label_formatter(&|v| tick(*v))
                    .y_label_formatter(&|v| tick(*v))
                    .light_line_style(RGBColor(235, 235, 235))
                    .label_style(("sans-serif", 16))
                    .axis_desc_style(("sans-serif", 18))
                    .draw()
                    .map_err(plot_error)?;
                for (i, s) in series.iter().enumerate() {
                    let color = Palette99::pick(i).to_rgba();
                    chart
                        .draw_series(LineSeries::new(s.points.clone(), color.stroke_width(2)))
                        .map_err(plot_error)?
                        .label(s.name.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2)));
                    chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 4, color.filled()))).map_err(plot_error)?;
                }
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperLeft)
                    .label_font(("sans-serif", 16))
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .draw()
                    .map_err(plot_error)?;
            }};
        }
        if log_y {
            draw!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale()));
        } else {
            draw!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1));
        }
        root.present().map_err(plot_error)?;
    }
    write_rgb_png(path, w, h, &buffer)
}

/// An RGB8 image.
pub struct Rgb {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

/// Visibility as grey, background mid-blue so that white (unoccluded) stays visible.
pub fn ao_rgb(img: &AoImage) -> Rgb {
    let mut data = Vec::with_capacity(img.value.len() * 3);
    for (v, &c) in img.value.iter().zip(&img.covered) {
        data.extend(if c { [(v.clamp(0.0, 1.0) * 255.0).round() as u8; 3] } else { BACKGROUND });
    }
    Rgb { width: img.width, height: img.height, data }
}

const BACKGROUND: [u8; 3] = [40, 48, 64];
/// Gap between grid cells, pixels.
const GAP: u32 = 4;

/// Cells laid out in rows (each row a slice of cells), left to right, top to bottom; rows and
/// columns as tall and wide as their largest cell.
pub fn grid(path: &Path, rows: &[Vec<Rgb>]) -> Result<()> {
    let columns = rows.iter().map(Vec::len).max().unwrap_or(0);
    let col_w: Vec<u32> = (0..columns).map(|c| rows.iter().filter_map(|r| r.get(c)).map(|i| i.width).max().unwrap_or(0)).collect();
    let row_h: Vec<u32> = rows.iter().map(|r| r.iter().map(|i| i.height).max().unwrap_or(0)).collect();
    let w = col_w.iter().sum::<u32>() + GAP * (columns as u32 + 1);
    let h = row_h.iter().sum::<u32>() + GAP * (rows.len() as u32 + 1);
    let mut data = vec![255u8; (w * h * 3) as usize];
    let mut y0 = GAP;
    for (r, row) in rows.iter().enumerate() {
        let mut x0 = GAP;
        for (c, cell) in row.iter().enumerate() {
            for y in 0..cell.height {
                let src = (y * cell.width * 3) as usize;
                let dst = (((y0 + y) * w + x0) * 3) as usize;
                data[dst..dst + (cell.width * 3) as usize].copy_from_slice(&cell.data[src..src + (cell.width * 3) as usize]);
            }
            x0 += col_w[c] + GAP;
        }
        y0 += row_h[r] + GAP;
    }
    write_rgb_png(path, w, h, &data)
}

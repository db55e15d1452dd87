//! Image files, and how every output reaches its path ([`write_atomic`]):
//!
//! - a regular file, or a path where nothing is: written under a temporary name in the same folder
//!   and renamed into place when complete, so an error never leaves a partial file that looks like
//!   a result;
//! - a symbolic link: resolved, and its target written as above, beside the target; the link stays
//!   as it is. A dangling link is created through, as `cp` does: its target is written;
//! - anything else (a FIFO, a character or block device, a socket): written in place, in one
//!   stream, with no rename, so that nothing is ever replaced; a failed write (`/dev/full`) is
//!   reported;
//! - `-`: standard output.
//!
//! The AO image format: a 16-bit grey + alpha PNG, grey = visibility in [0, 1] stored linearly
//! (1 = unoccluded), alpha = 0 on background pixels. The EXR holds the same values as floats in
//! channels `Y` and `A`.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A single-channel float image with a coverage mask: AO (visibility) or view depth.
#[derive(Clone, Debug, PartialEq)]
pub struct AoImage {
    pub width: u32,
    pub height: u32,
    /// Row-major, row 0 at the top.
    pub value: Vec<f32>,
    /// `false` on background pixels.
    pub covered: Vec<bool>,
}

impl AoImage {
    pub fn new(width: u32, height: u32) -> AoImage {
        let n = (width * height) as usize;
        AoImage { width, height, value: vec![0.0; n], covered: vec![false; n] }
    }
    pub fn at(&self, x: u32, y: u32) -> f32 {
        self.value[(y * self.width + x) as usize]
    }
    pub fn is_covered(&self, x: u32, y: u32) -> bool {
        self.covered[(y * self.width + x) as usize]
    }
    /// Mean value over covered pixels, `None` if none is covered.
    pub fn mean_covered(&self) -> Option<f64> {
        let (sum, n) =
            self.value.iter().zip(&self.covered).filter(|(_, &c)| c).fold((0.0, 0usize), |(s, n), (&v, _)| (s + v as f64, n + 1));
        (n > 0).then(|| sum / n as f64)
    }
}

/// The path that names standard output.
pub const STDOUT_PATH: &str = "-";

/// Whether `path` names standard output (`-`).
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == STDOUT_PATH
}

/// Where a write to `path` goes. Where something is there (through any links, which the kernel
/// follows): a regular file is replaced at its canonical path, beside itself, so a link to it
/// stays a link; anything else (a FIFO, a device, a terminal, `/dev/stdout`'s pipe) is opened by
/// the name given. Where nothing is: a dangling link is followed, link by link (up to 40, as the
/// kernel does), to the path its target would have, which is created.
pub fn resolve_output(path: &Path) -> Result<PathBuf> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => return std::fs::canonicalize(path).map_err(|e| Error::io(path, e)),
        Ok(_) => return Ok(path.to_path_buf()),
        Err(_) => {}
    }
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(&p).map_err(|e| Error::io(&p, e))?;
                p = if target.is_absolute() { target } else { p.parent().unwrap_or(Path::new("")).join(target) };
            }
            _ => return Ok(p),
        }
    }
    Err(Error::Io { path: path.into(), reason: "too many levels of symbolic links".into() })
}

/// Writes what `fill` produces to `path`, by the rule for what is there (see the module docs):
/// atomically for a regular file or a new path (a symbolic link's target, for a link), in place
/// for a FIFO, device or socket, and to standard output for `-`.
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<()> {
    if is_stdout(path) {
        let stdout = std::io::stdout();
        let mut w = std::io::BufWriter::new(stdout.lock());
        return fill(&mut w).and_then(|_| w.flush()).map_err(|e| Error::io(Path::new("standard output"), e));
    }
    let target = resolve_output(path)?;
    match std::fs::metadata(&target) {
        Ok(m) if m.is_dir() => Err(Error::Io { path: path.into(), reason: "is a folder, not a file".into() }),
        Ok(m) if !m.is_file() => write_in_place(path, &target, fill),
        _ => write_replacing(path, &target, fill),
    }
}

/// A regular file or a new one: a temporary file beside `target`, fsynced, then renamed over it.
/// On any error the temporary file is removed. Errors name `shown`, the path the user gave.
fn write_replacing(shown: &Path, target: &Path, fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<()> {
    let tmp = temp_path(target);
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, target)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(shown, e));
    }
    Ok(())
}

/// A FIFO, device or socket: opened for writing as it is and written in one stream. Nothing is
/// created, truncated or renamed.
fn write_in_place(shown: &Path, target: &Path, fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<()> {
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::OpenOptions::new().write(true).open(target)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush()
    })();
    result.map_err(|e| Error::io(shown, e))
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

#[cfg(feature = "images")]
fn png_err(e: png::EncodingError) -> std::io::Error {
    std::io::Error::other(e)
}

#[cfg(feature = "images")]
fn write_png(path: &Path, width: u32, height: u32, color: png::ColorType, depth: png::BitDepth, data: &[u8]) -> Result<()> {
    write_atomic(path, |w| {
        let mut enc = png::Encoder::new(w, width, height);
        enc.set_color(color);
        enc.set_depth(depth);
        let mut writer = enc.write_header().map_err(png_err)?;
        writer.write_image_data(data).map_err(png_err)?;
        writer.finish().map_err(png_err)
    })
}

/// Quantizes [0, 1] to 16 bits, rounding to nearest.
#[cfg(feature = "images")]
fn to_u16(v: f32) -> u16 {
    (v.clamp(0.0, 1.0) * 65535.0).round() as u16
}

/// Writes an AO image as a 16-bit grey + alpha PNG (big-endian samples, as PNG stores them).
#[cfg(feature = "images")]
pub fn write_ao_png(path: &Path, img: &AoImage) -> Result<()> {
    let mut data = Vec::with_capacity(img.value.len() * 4);
    for (&v, &c) in img.value.iter().zip(&img.covered) {
        data.extend_from_slice(&to_u16(if c { v } else { 0.0 }).to_be_bytes());
        data.extend_from_slice(&(if c { u16::MAX } else { 0 }).to_be_bytes());
    }
    write_png(path, img.width, img.height, png::ColorType::GrayscaleAlpha, png::BitDepth::Sixteen, &data)
}

/// Writes an 8-bit RGB PNG (debug views, shaded images).
#[cfg(feature = "images")]
pub fn write_rgb_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    write_png(path, width, height, png::ColorType::Rgb, png::BitDepth::Eight, rgb)
}

/// Writes an image as float channels `Y` (value) and `A` (coverage) in OpenEXR.
#[cfg(feature = "images")]
pub fn write_exr(path: &Path, img: &AoImage) -> Result<()> {
    use exr::prelude::{Image, SpecificChannels, Vec2, WritableImage};
    let w = img.width as usize;
    let channels = SpecificChannels::build().with_channel("Y").with_channel("A").with_pixel_fn(|p: Vec2<usize>| {
        let i = p.1 * w + p.0;
        (img.value[i], if img.covered[i] { 1.0f32 } else { 0.0 })
    });
    let image = Image::from_channels((img.width as usize, img.height as usize), channels);
    // exr writes to a seekable stream: encode in memory, then write like any other output. One
    // thread, so that the blocks are written in order and the same image gives the same file.
    let mut bytes = std::io::Cursor::new(Vec::new());
    image.write().non_parallel().to_buffered(&mut bytes).map_err(|e| Error::io(path, e.to_string()))?;
    write_atomic(path, |w| w.write_all(bytes.get_ref()))
}

/// Reads an EXR written by [`write_exr`] (or any EXR with a `Y`, `Z` or `R` channel; an `A`
/// channel, if present, gives coverage, else a value of 0 means background).
#[cfg(feature = "images")]
pub fn read_exr(path: &Path) -> Result<AoImage> {
    let image = exr::prelude::read_first_flat_layer_from_file(path).map_err(|e| Error::io(path, format!("not a readable EXR: {e}")))?;
    let layer = &image.layer_data;
    let (w, h) = (layer.size.0 as u32, layer.size.1 as u32);
    let find = |names: &[&str]| {
        layer
            .channel_data
            .list
            .iter()
            .find(|c| names.iter().any(|n| c.name.eq(n)))
            .map(|c| c.sample_data.values_as_f32().collect::<Vec<f32>>())
    };
    let value = find(&["Y", "Z", "R"]).ok_or_else(|| Error::io(path, "EXR has no Y, Z or R channel"))?;
    let covered = match find(&["A"]) {
        Some(a) => a.iter().map(|&a| a > 0.5).collect(),
        None => value.iter().map(|&v| v != 0.0).collect(),
    };
    Ok(AoImage { width: w, height: h, value, covered })
}

/// Reads a PNG as an AO image: the first channel is the value (scaled to [0, 1]); alpha, if
/// present, is coverage (> half = covered), else every pixel is covered.
#[cfg(feature = "images")]
pub fn read_png(path: &Path) -> Result<AoImage> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    decode_png(std::io::BufReader::new(file), path)
}

/// As [`read_png`], from the bytes of a PNG in memory (standard output, say).
#[cfg(feature = "images")]
pub fn read_png_bytes(bytes: &[u8]) -> Result<AoImage> {
    decode_png(std::io::Cursor::new(bytes), Path::new("PNG bytes"))
}

/// Decodes a PNG from `source`; errors name `path`.
#[cfg(feature = "images")]
fn decode_png<R: std::io::BufRead + std::io::Seek>(source: R, path: &Path) -> Result<AoImage> {
    let mut decoder = png::Decoder::new(source);
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().map_err(|e| Error::io(path, format!("not a readable PNG: {e}")))?;
    let size = reader.output_buffer_size().ok_or_else(|| Error::io(path, "PNG too large"))?;
    let mut buf = vec![0; size];
    let info = reader.next_frame(&mut buf).map_err(|e| Error::io(path, format!("not a readable PNG: {e}")))?;
    let channels = info.color_type.samples();
    let sixteen = info.bit_depth == png::BitDepth::Sixteen;
    let sample = |i: usize| -> f32 {
        if sixteen {
            u16::from_be_bytes([buf[2 * i], buf[2 * i + 1]]) as f32 / 65535.0
        } else {
            buf[i] as f32 / 255.0
        }
    };
    let has_alpha = matches!(info.color_type, png::ColorType::GrayscaleAlpha | png::ColorType::Rgba);
    let n = (info.width * info.height) as usize;
    let mut img = AoImage::new(info.width, info.height);
    for p in 0..n {
        img.value[p] = sample(p * channels);
        img.covered[p] = !has_alpha || sample(p * channels + channels - 1) > 0.5;
    }
    Ok(img)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ao_png_round_trips_at_16_bits() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ao.png");
        let mut img = AoImage::new(3, 2);
        img.value = vec![0.0, 0.25, 1.0, 0.123456, 0.9, 0.5];
        img.covered = vec![true, true, true, true, false, true];
        write_ao_png(&path, &img).unwrap();
        let back = read_png(&path).unwrap();
        assert_eq!(back.covered, img.covered);
        for i in 0..6 {
            let expect = if img.covered[i] { img.value[i] } else { 0.0 };
            assert!((back.value[i] - expect).abs() <= 0.5 / 65535.0 + 1e-7, "{i}: {} vs {expect}", back.value[i]);
        }
        let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(leftovers.len(), 1, "the temporary file was renamed away");
    }

    #[test]
    fn exr_round_trips_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ao.exr");
        let mut img = AoImage::new(2, 2);
        img.value = vec![0.1, 0.2, 0.3, 7.5];
        img.covered = vec![true, false, true, true];
        write_exr(&path, &img).unwrap();
        assert_eq!(read_exr(&path).unwrap(), img);
    }

    #[test]
    fn failed_write_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.png");
        let r = write_atomic(&path, |_| Err(std::io::Error::other("boom")));
        assert!(r.is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}

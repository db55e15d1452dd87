//! PLY, ASCII and binary, through `ply-rs-bw`. Reads `vertex` (x, y, z and optional nx, ny, nz),
//! `face` polygons (fan-triangulated) and `tristrips` (strips with −1 restarts, alternating
//! winding), which scans such as igea use.

use std::path::Path;

use glam::Vec3;
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, Property};

use super::{read_file, Mesh, MAX_ELEMENTS};
use crate::camera::Camera;
use crate::error::{Error, Result};

pub(super) fn load(path: &Path) -> Result<(Mesh, Option<Camera>, bool)> {
    let bytes = read_file(path)?;
    parse(&bytes).map_err(|reason| Error::load(path, reason))
}

pub(crate) fn parse(bytes: &[u8]) -> std::result::Result<(Mesh, Option<Camera>, bool), String> {
    check_header_counts(bytes)?;
    let parser = Parser::<DefaultElement>::new();
    let mut reader = std::io::BufReader::new(bytes);
    let ply = parser.read_ply(&mut reader).map_err(|e| format!("malformed PLY: {e}"))?;
    let vertices = ply.payload.get("vertex").ok_or("malformed PLY: no 'vertex' element")?;
    let scalar = |e: &DefaultElement, key: &str| e.get(key).and_then(as_f32);
    let mut mesh = Mesh::default();
    let has_normals = vertices.first().is_some_and(|v| v.contains_key("nx") && v.contains_key("ny") && v.contains_key("nz"));
    for (i, v) in vertices.iter().enumerate() {
        let p = match (scalar(v, "x"), scalar(v, "y"), scalar(v, "z")) {
            (Some(x), Some(y), Some(z)) => Vec3::new(x, y, z),
            _ => return Err(format!("malformed PLY: vertex {i} lacks numeric x, y, z")),
        };
        mesh.positions.push(p);
        if has_normals {
            let n = match (scalar(v, "nx"), scalar(v, "ny"), scalar(v, "nz")) {
                (Some(x), Some(y), Some(z)) => Vec3::new(x, y, z).normalize_or_zero(),
                _ => return Err(format!("malformed PLY: vertex {i} lacks numeric nx, ny, nz")),
            };
            mesh.normals.push(n);
        }
    }
    let list =
        |e: &DefaultElement| -> Option<Vec<i64>> { e.get("vertex_indices").or_else(|| e.get("vertex_index")).and_then(as_index_list) };
    if let Some(faces) = ply.payload.get("face") {
        for (k, f) in faces.iter().enumerate() {
            let idx = list(f).ok_or_else(|| format!("malformed PLY: face {k} has no vertex_indices list"))?;
            for j in 1..idx.len().saturating_sub(1) {
                push_triangle(&mut mesh.indices, [idx[0], idx[j], idx[j + 1]], vertices.len())?;
            }
        }
    }
    if let Some(strips) = ply.payload.get("tristrips") {
        for (k, s) in strips.iter().enumerate() {
            let idx = list(s).ok_or_else(|| format!("malformed PLY: tristrip {k} has no vertex_indices list"))?;
            // Each run between −1 restarts is a strip; every other triangle is wound backwards.
            for run in idx.split(|&i| i < 0) {
                for j in 0..run.len().saturating_sub(2) {
                    let tri = if j % 2 == 0 { [run[j], run[j + 1], run[j + 2]] } else { [run[j + 1], run[j], run[j + 2]] };
                    // Strips repeat a vertex to turn; those triangles are degenerate, not faces.
                    if tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2] {
                        push_triangle(&mut mesh.indices, tri, vertices.len())?;
                    }
                }
            }
        }
    }
    Ok((mesh, None, has_normals))
}

fn push_triangle(indices: &mut Vec<u32>, tri: [i64; 3], vertex_count: usize) -> std::result::Result<(), String> {
    for i in tri {
        if i < 0 || i as u64 >= vertex_count as u64 {
            return Err(format!("malformed PLY: vertex index {i} is out of range for {vertex_count} vertices"));
        }
        indices.push(i as u32);
    }
    Ok(())
}

fn as_f32(p: &Property) -> Option<f32> {
    Some(match *p {
        Property::Char(v) => v as f32,
        Property::UChar(v) => v as f32,
        Property::Short(v) => v as f32,
        Property::UShort(v) => v as f32,
        Property::Int(v) => v as f32,
        Property::UInt(v) => v as f32,
        Property::Float(v) => v,
        Property::Double(v) => v as f32,
        _ => return None,
    })
}

fn as_index_list(p: &Property) -> Option<Vec<i64>> {
    Some(match p {
        Property::ListChar(v) => v.iter().map(|&i| i as i64).collect(),
        Property::ListUChar(v) => v.iter().map(|&i| i as i64).collect(),
        Property::ListShort(v) => v.iter().map(|&i| i as i64).collect(),
        Property::ListUShort(v) => v.iter().map(|&i| i as i64).collect(),
        Property::ListInt(v) => v.iter().map(|&i| i as i64).collect(),
        Property::ListUInt(v) => v.iter().map(|&i| i as i64).collect(),
        _ => return None,
    })
}

/// Rejects element counts the file cannot hold before the parser allocates for them: every
/// element takes at least one byte, so a header that claims 10¹² vertices in a 1 kB file is a lie.
fn check_header_counts(bytes: &[u8]) -> std::result::Result<(), String> {
    let end = find(bytes, b"end_header").ok_or("malformed PLY: no end_header line")?;
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| "malformed PLY: header is not text")?;
    if !header.starts_with("ply") {
        return Err("malformed PLY: the file does not start with 'ply'".into());
    }
    let body = (bytes.len() - end) as u64;
    let mut total: u64 = 0;
    for line in header.lines() {
        let mut words = line.split_whitespace();
        if words.next() == Some("element") {
            let name = words.next().unwrap_or("?");
            let count: u64 =
                words.next().and_then(|c| c.parse().ok()).ok_or_else(|| format!("malformed PLY: bad count for element '{name}'"))?;
            total = total.saturating_add(count);
            if count > MAX_ELEMENTS || total > body {
                return Err(format!("malformed PLY: header claims {count} '{name}' elements, more than the file can hold"));
            }
        }
    }
    Ok(())
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n";

    #[test]
    fn ascii_faces_are_fan_triangulated() {
        let text =
            format!("{HEADER}element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
        let (m, _, normals) = parse(text.as_bytes()).unwrap();
        assert!(!normals);
        assert_eq!(m.indices, vec![0, 1, 2, 0, 2, 3]);
    }

    #[test]
    fn strips_alternate_winding_and_restart() {
        // Strip 0 1 2 3 is two triangles of one quad; -1 restarts; 0 2 2 3 has only degenerates.
        let text = format!("{HEADER}element tristrips 1\nproperty list int int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n9 0 1 2 3 -1 0 2 2 3\n");
        let (m, _, _) = parse(text.as_bytes()).unwrap();
        assert_eq!(m.indices, vec![0, 1, 2, 2, 1, 3]);
        // Both triangles wind the same way.
        let n0 = (m.positions[1] - m.positions[0]).cross(m.positions[2] - m.positions[0]);
        let n1 = (m.positions[1] - m.positions[2]).cross(m.positions[3] - m.positions[2]);
        assert!(n0.dot(n1) > 0.0);
    }

    #[test]
    fn lying_header_is_rejected_before_allocating() {
        let text = "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\nend_header\n";
        assert!(parse(text.as_bytes()).unwrap_err().contains("more than the file can hold"));
    }
}

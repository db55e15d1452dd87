//! Wavefront OBJ through `tobj`: polygons are triangulated, normals kept when every face has them.

use std::path::Path;

use glam::Vec3;

use super::{read_file, Mesh, MAX_ELEMENTS, MAX_FILE_BYTES};
use crate::camera::Camera;
use crate::error::{Error, Result};

pub(super) fn load(path: &Path) -> Result<(super::Parsed, Vec<String>)> {
    let bytes = read_file(path)?;
    let parsed = parse(&bytes).map_err(|reason| Error::load(path, reason))?;
    Ok((parsed, warnings(&bytes, path.parent())))
}

/// What is wrong with an OBJ file beside its geometry, one line each: a material library that is
/// missing or does not parse, with the lines it fails on (looked up beside the file, as `mtllib`
/// names it; AO needs no materials, so the geometry loads), materials that `usemtl` names and no
/// library read defines (one line for them all), and bytes that are not UTF-8 (names in Latin-1).
pub(crate) fn warnings(bytes: &[u8], folder: Option<&Path>) -> Vec<String> {
    let mut out = Vec::new();
    if std::str::from_utf8(bytes).is_err() {
        out.push("not valid UTF-8: names were read with replacement characters; the geometry is unaffected".to_string());
    }
    let Some(folder) = folder else { return out };
    let (mut defined, mut read_any, mut used) = (std::collections::HashSet::new(), false, Vec::new());
    for line in bytes.split(|&b| b == b'\n') {
        let line = String::from_utf8_lossy(line);
        let mut words = line.split_whitespace();
        let keyword = words.next();
        if !matches!(keyword, Some("usemtl" | "mtllib")) {
            continue;
        }
        // A name may contain spaces; tobj takes the rest of the line, as here.
        let name = words.collect::<Vec<_>>().join(" ");
        if name.is_empty() {
            continue;
        }
        match keyword {
            Some("usemtl") if !used.contains(&name) => used.push(name),
            Some("mtllib") => match std::fs::File::open(folder.join(&name)) {
                Err(e) => out.push(format!("material library {name} could not be read ({e}); the geometry is loaded without materials")),
                Ok(f) => match read_mtl(f) {
                    Ok(names) => {
                        read_any = true;
                        defined.extend(names);
                    }
                    Err(why) => {
                        out.push(format!("material library {name} does not parse ({why}); the geometry is loaded without materials"))
                    }
                },
            },
            _ => {}
        }
    }
    let undefined: Vec<&str> = used.iter().filter(|n| !defined.contains(*n)).map(String::as_str).collect();
    if read_any && !undefined.is_empty() {
        out.push(format!(
            "material{} {} used but not defined in the material library; the geometry is loaded without {}",
            if undefined.len() == 1 { "" } else { "s" },
            undefined.join(", "),
            if undefined.len() == 1 { "it" } else { "them" }
        ));
    }
    out
}

/// Most bad lines of a material library one warning lists.
const MAX_BAD_MTL_LINES: usize = 3;

/// The material names a material library defines, or the lines tobj cannot read and why.
fn read_mtl(file: std::fs::File) -> std::result::Result<Vec<String>, String> {
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut std::io::Read::take(file, MAX_FILE_BYTES + 1), &mut bytes).map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(format!("over the {MAX_FILE_BYTES}-byte limit"));
    }
    // Lines count as tobj's do: split at \n, a \r before it dropped.
    let bad: Vec<String> = bytes
        .split(|&b| b == b'\n')
        .enumerate()
        .filter_map(|(n, line)| {
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            let why = mtl_line_error(line)?;
            Some(format!("line {}: `{}`, {why}", n + 1, String::from_utf8_lossy(line).trim()))
        })
        .collect();
    if bad.len() > MAX_BAD_MTL_LINES {
        return Err(format!("{}; and {} more lines", bad[..MAX_BAD_MTL_LINES].join("; "), bad.len() - MAX_BAD_MTL_LINES));
    }
    if !bad.is_empty() {
        return Err(bad.join("; "));
    }
    tobj::load_mtl_buf(&mut bytes.as_slice()).map(|(_, names)| names.into_keys().collect()).map_err(|e| e.to_string())
}

/// Why tobj cannot read a line of a material library, if it cannot. Each of its refusals depends
/// on the line alone (a number that does not parse, a `newmtl` without a name, a byte that is not
/// UTF-8), so the line is tried on its own. A colour of fewer than three values is MTL (`Ks 0` is
/// a grey) that tobj 4.0 panics on, so it is caught before tobj sees it.
fn mtl_line_error(line: &[u8]) -> Option<String> {
    if let Ok(text) = std::str::from_utf8(line) {
        let mut words = text.split_whitespace();
        if matches!(words.next(), Some("Ka" | "Kd" | "Ks" | "Ke")) {
            let values: Vec<&str> = words.take(3).collect();
            if values.len() < 3 && values.iter().all(|v| v.parse::<f32>().is_ok()) {
                return Some("a colour of fewer than 3 values, which tobj cannot read".into());
            }
        }
    }
    tobj::load_mtl_buf(&mut &line[..]).err().map(|e| e.to_string())
}

/// Parses OBJ text; materials are not read (AO needs none).
pub(crate) fn parse(bytes: &[u8]) -> std::result::Result<(Mesh, Option<Camera>, bool), String> {
    // A line of OBJ is at least 2 bytes, so the line count bounds every element count: a file
    // cannot make tobj allocate more than it holds.
    if bytes.len() as u64 / 2 > MAX_ELEMENTS {
        return Err(format!("too large: over {MAX_ELEMENTS} lines"));
    }
    check_faces(bytes)?;
    // tobj reads lines as UTF-8 and fails the file on any other byte; names are all that can hold
    // one (a Latin-1 `usemtl`, say), and vsao reads none, so replace them.
    let text = String::from_utf8_lossy(bytes);
    let text = without_nameless_usemtl(&text);
    let bytes = text.as_bytes();
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let mut reader = std::io::BufReader::new(bytes);
    let (models, _materials) =
        tobj::load_obj_buf(&mut reader, &options, |_| Err(tobj::LoadError::OpenFileFailed)).map_err(|e| format!("malformed OBJ: {e}"))?;
    let mut mesh = Mesh::default();
    let all_have_normals = models.iter().all(|m| !m.mesh.normals.is_empty());
    for model in &models {
        let m = &model.mesh;
        if m.positions.len() % 3 != 0 || (all_have_normals && m.normals.len() != m.positions.len()) {
            return Err("malformed OBJ: vertex data is not whole triples".into());
        }
        let part = Mesh {
            positions: m.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])).collect(),
            normals: if all_have_normals {
                m.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2]).normalize_or_zero()).collect()
            } else {
                Vec::new()
            },
            indices: m.indices.clone(),
        };
        let n = part.positions.len() as u32;
        if let Some(&bad) = part.indices.iter().find(|&&i| i >= n) {
            return Err(format!("malformed OBJ: face index {} is out of range for {n} vertices", bad + 1));
        }
        mesh.append(&part);
    }
    Ok((mesh, None, all_have_normals))
}

/// The text with every `usemtl` line that tobj would refuse for naming no material emptied (the
/// line kept, so that line numbers hold). tobj fails the whole file on one; it names no material,
/// and vsao reads none. tobj takes the name after the first space, so a name after a tab is no
/// name to it either.
fn without_nameless_usemtl(text: &str) -> std::borrow::Cow<'_, str> {
    let nameless = |line: &str| {
        line.split_whitespace().next() == Some("usemtl") && line.split_once(' ').is_none_or(|(_, name)| name.trim().is_empty())
    };
    if !text.lines().any(nameless) {
        return text.into();
    }
    text.split('\n').map(|line| if nameless(line) { "" } else { line }).collect::<Vec<_>>().join("\n").into()
}

/// Checks every face before tobj reads the file. tobj drops a face of fewer than three vertices
/// silently; in a file cut short that is the last line, and the user should hear the file is
/// broken rather than get a mesh with a hole. And tobj 4.0 checks a face's position index but
/// overflows on a texture-coordinate or normal index far out of range (a panic, found by
/// fuzzing), so every index of a face is checked here against the elements defined before it,
/// as OBJ's relative (negative) indices count back from there.
fn check_faces(bytes: &[u8]) -> std::result::Result<(), String> {
    let mut counts = [0i64; 3]; // v, vt, vn defined so far
    for (n, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let mut words = line.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty());
        match words.next() {
            Some(b"v") => counts[0] += 1,
            Some(b"vt") => counts[1] += 1,
            Some(b"vn") => counts[2] += 1,
            Some(b"f") => {
                let corners: Vec<&[u8]> = words.collect();
                if corners.len() < 3 {
                    return Err(format!("malformed OBJ: line {} has a face of fewer than 3 vertices (truncated file?)", n + 1));
                }
                for corner in corners {
                    for (k, part) in corner.split(|&b| b == b'/').enumerate().take(3) {
                        if part.is_empty() {
                            continue;
                        }
                        let index = std::str::from_utf8(part).ok().and_then(|t| t.parse::<i64>().ok());
                        let ok = index.is_some_and(|i| (1..=counts[k]).contains(&i) || (-counts[k]..=-1).contains(&i));
                        if !ok {
                            let what = ["vertex", "texture coordinate", "normal"][k];
                            return Err(format!(
                                "malformed OBJ: line {} names {what} {} of {} defined before it",
                                n + 1,
                                String::from_utf8_lossy(part),
                                counts[k]
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quads_are_triangulated_and_normals_kept() {
        let text = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n";
        let (m, _, has_normals) = parse(text).unwrap();
        assert!(has_normals);
        assert_eq!(m.triangle_count(), 2);
        assert_eq!(m.positions.len(), 4);
        assert!(m.normals.iter().all(|n| *n == Vec3::Z));
    }

    #[test]
    fn latin1_names_do_not_fail_the_file() {
        let text = b"o caf\xe9\nusemtl m\xe9tal\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let (m, _, _) = parse(text).unwrap();
        assert_eq!(m.triangle_count(), 1);
        assert_eq!(warnings(text, None).len(), 1, "one line about the encoding");
    }

    #[test]
    fn material_lines_tobj_cannot_read_are_found_one_by_one() {
        for bad in ["Ks 0", "Kd 1 0", "Ka", "Kd x y z", "newmtl", "newmtl   ", "Ns", "illum x", "map_Kd"] {
            assert!(mtl_line_error(bad.as_bytes()).is_some(), "{bad:?}");
        }
        for good in ["Ks 0 0 0", "Kd 1 0 0 0", "newmtl a", "usemtl", "# Ks 0", "", "  ", "Tf 1"] {
            assert_eq!(mtl_line_error(good.as_bytes()), None, "{good:?}");
        }
        assert!(mtl_line_error(b"newmtl caf\xe9").is_some(), "not UTF-8");
    }

    #[test]
    fn garbage_is_an_error() {
        assert!(parse(b"v 0 0 0\nv 1 x 0\nf 1 2 3\n").is_err());
        assert!(parse(b"v 0 0 0\nf 1 2 9\n").is_err());
        assert!(parse(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2").unwrap_err().contains("fewer than 3"));
        // Out of range texture-coordinate and normal indices, positive and relative.
        let e = parse(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/9\n").unwrap_err();
        assert!(e.contains("texture coordinate 9 of 1"), "{e}");
        let e = parse(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//-3\n").unwrap_err();
        assert!(e.contains("normal -3 of 1"), "{e}");
        assert!(parse(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n").is_ok());
    }
}

//! glTF 2.0 (`.gltf` with external or embedded buffers, and `.glb`) through the `gltf` crate.
//! Meshes of the default scene are placed by their node transforms; the first perspective camera
//! met in that traversal becomes the scene camera.

use std::path::Path;

use glam::{Mat4, Vec3};

use super::{Mesh, Parsed, MAX_ELEMENTS};
use crate::camera::Camera;
use crate::error::{Error, Result};

pub(super) fn load(path: &Path) -> Result<(Parsed, Vec<String>)> {
    let bytes = super::read_file(path)?;
    parse(&bytes, Some(path.parent().unwrap_or(Path::new(".")))).map_err(|reason| Error::load(path, reason))
}

/// Parses glTF JSON or GLB, with the loader's warnings; external buffers are resolved against
/// `base`, and are an error without one.
///
/// A file whose JSON repeats a key, or whose materials, textures or skins are malformed (a
/// texture index out of bounds), still holds its geometry: the `gltf` crate refuses the whole
/// file, so it is read again with only what the geometry needs ([`geometry_only`]), and a
/// warning names what was wrong.
pub(crate) fn parse(bytes: &[u8], base: Option<&Path>) -> std::result::Result<(Parsed, Vec<String>), String> {
    // gltf 1.4 subtracts the header's size from a GLB's declared length unchecked (an overflow
    // panic for a length under 12, found by fuzzing); check the header first.
    if bytes.starts_with(b"glTF") {
        let declared = bytes.get(8..12).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64);
        if !declared.is_some_and(|n| (12..=bytes.len() as u64).contains(&n)) {
            return Err(format!("malformed glTF: the GLB header declares {} bytes of a {}-byte file", declared.unwrap_or(0), bytes.len()));
        }
    }
    refuse_unsupported(bytes)?;
    let (gltf, warnings) = match document(bytes) {
        Ok(gltf) => (gltf, Vec::new()),
        Err(whole) => {
            let Some((json, blob)) = geometry_only(bytes) else {
                return Err(whole);
            };
            let unchecked = gltf::Gltf::from_slice_without_validation(&json).map_err(|_| whole.clone())?;
            let gltf = validated(unchecked.document.into_json(), blob)?;
            let whole = whole.trim_end_matches([';', ' ']);
            (gltf, vec![format!("{whole}; the geometry is loaded without the materials, textures, animations and skins")])
        }
    };
    Ok((geometry(&gltf, base)?, warnings))
}

/// The file's document, validated, and its GLB blob.
fn document(bytes: &[u8]) -> std::result::Result<gltf::Gltf, String> {
    let unchecked = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| format!("malformed glTF: {e}"))?;
    validated(unchecked.document.into_json(), unchecked.blob)
}

/// The file's JSON with only what the geometry needs, re-serialized, and the GLB's binary chunk;
/// `None` where the JSON does not parse even as plain JSON. A repeated key keeps its last value.
fn geometry_only(bytes: &[u8]) -> Option<(Vec<u8>, Option<Vec<u8>>)> {
    let (json, blob) = if bytes.starts_with(b"glTF") {
        let glb = gltf::Glb::from_slice(bytes).ok()?;
        (glb.json.into_owned(), glb.bin.map(|b| b.into_owned()))
    } else {
        (bytes.to_vec(), None)
    };
    let mut value: serde_json::Value = serde_json::from_slice(&json).ok()?;
    let root = value.as_object_mut()?;
    const GEOMETRY: [&str; 9] = ["asset", "scene", "scenes", "nodes", "meshes", "accessors", "bufferViews", "buffers", "cameras"];
    root.retain(|key, _| GEOMETRY.contains(&key.as_str()));
    // The objects of the array `key` of `within`, those that are objects.
    fn objects<'a>(
        within: &'a mut serde_json::Value,
        key: &str,
    ) -> impl Iterator<Item = &'a mut serde_json::Map<String, serde_json::Value>> {
        within.get_mut(key).and_then(|v| v.as_array_mut()).into_iter().flatten().filter_map(|v| v.as_object_mut())
    }
    for node in objects(&mut value, "nodes") {
        node.remove("skin");
    }
    for mesh in objects(&mut value, "meshes") {
        for prim in mesh.get_mut("primitives").and_then(|p| p.as_array_mut()).into_iter().flatten().filter_map(|p| p.as_object_mut()) {
            prim.remove("material");
        }
    }
    Some((serde_json::to_vec(&value).ok()?, blob))
}

/// Validates a document's JSON, after the checks the `gltf` crate's validation needs first.
fn validated(json: gltf::json::Root, blob: Option<Vec<u8>>) -> std::result::Result<gltf::Gltf, String> {
    // gltf-json 1.4's validation indexes a primitive's POSITION accessor without a bounds check
    // and panics on a file that names a missing one (found by fuzzing); check first.
    for (m, mesh) in json.meshes.iter().enumerate() {
        for p in &mesh.primitives {
            if let Some(a) = p.attributes.values().chain(p.indices.iter()).find(|a| a.value() >= json.accessors.len()) {
                return Err(format!("malformed glTF: mesh {m} names accessor {} of {}", a.value(), json.accessors.len()));
            }
        }
    }
    let document = gltf::Document::from_json(json).map_err(|e| format!("malformed glTF: {e}"))?;
    Ok(gltf::Gltf { document, blob })
}

/// The default scene's meshes, placed, and its first perspective camera.
fn geometry(gltf: &gltf::Gltf, base: Option<&Path>) -> std::result::Result<Parsed, String> {
    let blob = gltf.blob.clone();
    let buffers = gltf::import_buffers(&gltf.document, base, blob).map_err(|e| match e {
        gltf::Error::Base64(e) => format!("glTF buffers: a buffer's data URI is not base64 ({e})"),
        e => format!("glTF buffers: {e}"),
    })?;
    // The crate's accessor reads trust the declared counts against the buffer lengths it checks
    // on import; still cap the declared counts, so nothing is allocated for a lying file.
    for a in gltf.document.accessors() {
        if a.count() as u64 > MAX_ELEMENTS {
            return Err(format!("malformed glTF: accessor {} claims {} elements, over the limit of {MAX_ELEMENTS}", a.index(), a.count()));
        }
        let view_ok = a.view().is_some_and(|v| {
            let need = a.offset() as u64 + (a.count().saturating_sub(1) as u64) * v.stride().unwrap_or(a.size()) as u64 + a.size() as u64;
            need <= v.length() as u64 && (v.offset() + v.length()) as u64 <= buffers.get(v.buffer().index()).map_or(0, |b| b.len() as u64)
        });
        if !view_ok && a.count() > 0 {
            return Err(format!("malformed glTF: accessor {} reads past its buffer", a.index()));
        }
    }
    for mesh in gltf.document.meshes() {
        for prim in mesh.primitives() {
            check_accessors(&prim).map_err(|e| format!("malformed glTF: mesh {}: {e}", mesh.index()))?;
        }
    }
    let scene = gltf.document.default_scene().or_else(|| gltf.document.scenes().next());
    let Some(scene) = scene else {
        return Err("glTF has no scene".into());
    };
    let mut out = Loaded { mesh: Mesh::default(), camera: None, all_normals: true, any_primitive: false };
    for node in scene.nodes() {
        visit(&node, Mat4::IDENTITY, &buffers, &mut out, 0)?;
    }
    let has_normals = out.all_normals && out.any_primitive;
    if !has_normals {
        out.mesh.normals.clear();
    }
    Ok((out.mesh, out.camera, has_normals))
}

/// Refuses, by name, what the `gltf` crate cannot read and would report as a parse error: glTF
/// 1.0 (JSON with `asset.version` 1.x, or a version-1 GLB) and geometry compressed by an
/// extension the file requires (Draco, meshopt).
fn refuse_unsupported(bytes: &[u8]) -> std::result::Result<(), String> {
    const CONVERT: &str = "convert it to glTF 2.0 (Blender, or the Khronos glTF-Pipeline, reads it)";
    let json = if bytes.starts_with(b"glTF") {
        let version = bytes.get(4..8).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        if version == Some(1) {
            return Err(format!("glTF 1.0 (binary, KHR_binary_glTF) is not supported; {CONVERT}"));
        }
        // GLB 2: the JSON chunk follows the 12-byte header and its own 8-byte header.
        let len = bytes.get(12..16).map_or(0, |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
        bytes.get(20..20usize.saturating_add(len)).unwrap_or(&[])
    } else {
        bytes
    };
    let Ok(value) = serde_json::from_slice::<serde_json::Value>(json) else {
        // Not JSON at all: the gltf crate says what is wrong.
        return Ok(());
    };
    let version = value.pointer("/asset/version").and_then(|v| v.as_str());
    // glTF 1.0 also allowed no `asset`, and named its objects by id in maps, not arrays.
    let version_1 =
        version.is_some_and(|v| v.starts_with('1')) || (version.is_none() && value.get("meshes").is_some_and(|m| m.is_object()));
    if version_1 {
        return Err(format!("glTF 1.0 is not supported; {CONVERT}"));
    }
    let required: Vec<&str> =
        value.get("extensionsRequired").and_then(|e| e.as_array()).map_or(Vec::new(), |a| a.iter().filter_map(|e| e.as_str()).collect());
    for (ext, what) in [
        ("KHR_draco_mesh_compression", "Draco-compressed"),
        ("EXT_meshopt_compression", "meshopt-compressed"),
        ("KHR_mesh_quantization", "quantized"),
    ] {
        if required.contains(&ext) {
            return Err(format!(
                "{what} glTF ({ext}) is not supported; decompress it first (for example `gltf-transform copy` with glTF-Transform, or re-export from Blender)"
            ));
        }
    }
    Ok(())
}

/// The accessors vsao reads (POSITION, NORMAL, indices) must have the shape the gltf crate's
/// readers assume: its readers check it with debug assertions only, and a file that broke them
/// panicked (found by fuzzing). Sparse accessors are not read.
fn check_accessors(prim: &gltf::Primitive) -> std::result::Result<(), String> {
    use gltf::accessor::{DataType, Dimensions};
    let wanted = [
        ("POSITION", prim.get(&gltf::Semantic::Positions), &[DataType::F32][..], Dimensions::Vec3),
        ("NORMAL", prim.get(&gltf::Semantic::Normals), &[DataType::F32][..], Dimensions::Vec3),
        ("indices", prim.indices(), &[DataType::U8, DataType::U16, DataType::U32][..], Dimensions::Scalar),
    ];
    for (name, accessor, types, dims) in wanted {
        let Some(a) = accessor else { continue };
        if !types.contains(&a.data_type()) || a.dimensions() != dims {
            return Err(format!("{name} accessor {} is {:?} {:?}, not {dims:?} of {types:?}", a.index(), a.dimensions(), a.data_type()));
        }
        if a.sparse().is_some() {
            return Err(format!("{name} accessor {} is sparse, which vsao does not read", a.index()));
        }
        if a.count() == 0 {
            return Err(format!("{name} accessor {} has no elements", a.index()));
        }
        if let Some(stride) = a.view().and_then(|v| v.stride()) {
            if stride < a.size() {
                return Err(format!("{name} accessor {} has a stride of {stride} bytes, under its element's {}", a.index(), a.size()));
            }
        }
    }
    Ok(())
}

/// Deepest node hierarchy followed: deeper is a cycle or an attack on the stack, not a scene.
const MAX_NODE_DEPTH: u32 = 256;

struct Loaded {
    mesh: Mesh,
    camera: Option<Camera>,
    all_normals: bool,
    any_primitive: bool,
}

fn visit(node: &gltf::Node, parent: Mat4, buffers: &[gltf::buffer::Data], out: &mut Loaded, depth: u32) -> std::result::Result<(), String> {
    if depth > MAX_NODE_DEPTH {
        return Err(format!("malformed glTF: node hierarchy deeper than {MAX_NODE_DEPTH} (a cycle?)"));
    }
    let world_from_node = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
    if let (Some(cam), None) = (node.camera(), &out.camera) {
        if let gltf::camera::Projection::Perspective(p) = cam.projection() {
            let eye = world_from_node.transform_point3(Vec3::ZERO);
            // glTF cameras look down their local −z with +y up.
            let forward = world_from_node.transform_vector3(-Vec3::Z).normalize_or_zero();
            let up = world_from_node.transform_vector3(Vec3::Y).normalize_or_zero();
            out.camera = Some(Camera {
                eye,
                target: eye + forward,
                up,
                fov_y_deg: p.yfov().to_degrees(),
                near: p.znear(),
                // An infinite far (none given) is made finite by Scene::from_parsed.
                far: p.zfar().unwrap_or(f32::INFINITY),
            });
        }
    }
    if let Some(mesh) = node.mesh() {
        for prim in mesh.primitives() {
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let positions: Vec<Vec3> = match reader.read_positions() {
                Some(p) => p.map(Vec3::from).collect(),
                None => continue,
            };
            let n = positions.len() as u32;
            let flat: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..n).collect(),
            };
            if let Some(&bad) = flat.iter().find(|&&i| i >= n) {
                return Err(format!("malformed glTF: index {bad} is out of range for {n} vertices"));
            }
            let indices = match prim.mode() {
                gltf::mesh::Mode::Triangles => flat.chunks_exact(3).flatten().copied().collect(),
                gltf::mesh::Mode::TriangleStrip => (0..flat.len().saturating_sub(2))
                    .flat_map(|j| if j % 2 == 0 { [flat[j], flat[j + 1], flat[j + 2]] } else { [flat[j + 1], flat[j], flat[j + 2]] })
                    .collect(),
                gltf::mesh::Mode::TriangleFan => (1..flat.len().saturating_sub(1)).flat_map(|j| [flat[0], flat[j], flat[j + 1]]).collect(),
                _ => continue,
            };
            let normals: Vec<Vec3> = reader.read_normals().map(|it| it.map(Vec3::from).collect()).unwrap_or_default();
            out.all_normals &= normals.len() == positions.len();
            out.any_primitive = true;
            let mut part = Mesh { positions, normals, indices };
            if part.normals.len() != part.positions.len() {
                part.normals = vec![Vec3::Z; part.positions.len()];
            }
            part.transform(world_from_node);
            out.mesh.append(&part);
        }
    }
    for child in node.children() {
        visit(&child, world_from_node, buffers, out, depth + 1)?;
    }
    Ok(())
}

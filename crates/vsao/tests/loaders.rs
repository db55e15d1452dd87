//! Loaders: counts, normals, transforms, strips, on the shared test models and on files the
//! tests write.

use std::path::PathBuf;

use glam::Vec3;
use vsao::Scene;

/// `../shared/models` beside the checkout. Missing only outside the project's machines; there
/// (and in CI, `CI` set) its absence is a failure, not a skip.
fn models() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models");
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(std::env::var_os("CI").is_none(), "the shared test models are missing at {}", dir.display());
    eprintln!("skipped: no shared models at {}", dir.display());
    None
}

#[test]
fn stanford_bunny_counts_and_holes() {
    let Some(dir) = models() else { return };
    let s = Scene::load_file(&dir.join("stanford-bunny.obj")).unwrap();
    assert_eq!(s.mesh.triangle_count(), 69_451);
    assert_eq!(s.boundary_edges, 223, "the bunny's base has holes");
    assert!(s.watertight_warning().unwrap().contains("223 boundary edges"));
    assert_eq!(s.mesh.normals.len(), s.mesh.positions.len());
    assert!(s.mesh.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-4));
}

#[test]
fn igea_triangle_strips_unroll_to_a_consistent_surface() {
    let Some(dir) = models() else { return };
    let s = Scene::load_file(&dir.join("igea.ply")).unwrap();
    let tris = s.mesh.triangle_count();
    assert!((250_000..290_000).contains(&tris), "{tris} triangles");
    // Consistent winding: the alternating strip order must make neighbouring faces agree, so
    // the area-weighted normals point the same way as their own faces almost everywhere.
    let agree = (0..tris)
        .filter(|&t| {
            let [a, b, c] = s.mesh.triangle(t);
            let face = (b - a).cross(c - a);
            let n = s.mesh.normals[s.mesh.indices[3 * t] as usize];
            face.dot(n) > 0.0
        })
        .count();
    assert!(agree as f64 > 0.99 * tris as f64, "{agree} of {tris} faces agree with their normals");
}

#[test]
fn closed_models_are_reported_watertight() {
    let Some(dir) = models() else { return };
    for (name, tris) in
        [("cow.obj", 5_804), ("fandisk.obj", 12_946), ("rocker-arm.obj", 20_088), ("spot.obj", 5_856), ("homer.obj", 12_000)]
    {
        let s = Scene::load_file(&dir.join(name)).unwrap();
        assert_eq!(s.mesh.triangle_count(), tris, "{name}");
        assert_eq!(s.boundary_edges, 0, "{name} is closed");
    }
    let teapot = Scene::load_file(&dir.join("teapot.obj")).unwrap();
    // The models' README counts 1,036 boundary edges by index; vsao welds bit-identical positions
    // first (a duplicated seam vertex is no hole for a ray), which leaves the real openings.
    assert!(teapot.boundary_edges > 0 && teapot.boundary_edges < 1_036, "{}", teapot.boundary_edges);
}

#[test]
fn fandisk_keeps_its_creases_sharp() {
    let Some(dir) = models() else { return };
    let s = Scene::load_file(&dir.join("fandisk.obj")).unwrap();
    // Crease splitting duplicates the vertices on sharp edges; blind averaging would not.
    assert!(s.mesh.positions.len() > 6_475, "{} vertices", s.mesh.positions.len());
}

/// Writes a glTF with a node hierarchy (translation, then a child with rotation and scale), a
/// quad without normals and a camera, and checks the placed geometry and the camera.
#[test]
fn gltf_node_transforms_and_camera() {
    let dir = tempfile::tempdir().unwrap();
    let positions: [f32; 12] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    let indices: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mut bin: Vec<u8> = positions.iter().flat_map(|f| f.to_le_bytes()).collect();
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    std::fs::write(dir.path().join("quad.bin"), &bin).unwrap();
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 2]}],
        "nodes": [
            {"translation": [10.0, 0.0, 0.0], "children": [1]},
            // 90° about +z, then scale 2: local (1,0,0) -> (0,2,0).
            {"rotation": [0.0, 0.0, s, s], "scale": [2.0, 2.0, 2.0], "mesh": 0},
            {"translation": [0.0, 1.0, 5.0], "camera": 0}
        ],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.1, "zfar": 50.0, "aspectRatio": 1.0}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"uri": "quad.bin", "byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 12}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
            {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ]
    });
    let path = dir.path().join("scene.gltf");
    std::fs::write(&path, serde_json::to_string(&gltf).unwrap()).unwrap();
    let scene = Scene::load_file(&path).unwrap();
    assert_eq!(scene.mesh.triangle_count(), 2);
    let b = scene.mesh.bounds();
    // Quad (0..1)² scaled by 2, rotated 90° about z: x in [−2, 0], y in [0, 2]; then +10 in x.
    assert!((b.min - Vec3::new(8.0, 0.0, 0.0)).length() < 1e-5 && (b.max - Vec3::new(10.0, 2.0, 0.0)).length() < 1e-5, "{b:?}");
    // No normals in the file: computed, facing +z (the quad's winding).
    assert!(scene.mesh.normals.iter().all(|n| (*n - Vec3::Z).length() < 1e-5));
    let cam = scene.camera.expect("the file's camera");
    assert!((cam.eye - Vec3::new(0.0, 1.0, 5.0)).length() < 1e-6);
    assert!((cam.target - cam.eye - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6, "looks down −z");
    // The file's planes (0.1 and 50) narrowed to the quad, 5 ahead at every corner: ±5%.
    assert!((cam.fov_y_deg - 0.7f32.to_degrees()).abs() < 1e-4, "{cam:?}");
    assert!((cam.near - 4.75).abs() < 1e-5 && (cam.far - 5.25).abs() < 1e-5, "{cam:?}");
    // The same scene as .glb loads the same.
    let glb = gltf_to_glb(
        &serde_json::to_string(&{
            let mut g = gltf.clone();
            g["buffers"] = serde_json::json!([{"byteLength": bin.len()}]);
            g
        })
        .unwrap(),
        &bin,
    );
    let glb_path = dir.path().join("scene.glb");
    std::fs::write(&glb_path, glb).unwrap();
    let from_glb = Scene::load_file(&glb_path).unwrap();
    assert_eq!(from_glb.mesh, scene.mesh);
}

/// Real files are imperfect: a glTF whose materials are wrong (a texture index out of bounds, or
/// a key the JSON repeats) still loads its geometry, the same triangles as the clean file, with
/// one warning naming the problem; as .gltf and as .glb. A clean file gets no warning.
#[test]
fn gltf_with_malformed_materials_loads_its_geometry_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let positions: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let bin: Vec<u8> = positions.iter().flat_map(|f| f.to_le_bytes()).collect();
    std::fs::write(dir.path().join("tri.bin"), &bin).unwrap();
    let file = |material: serde_json::Value, uri: bool| {
        let mut buffer = serde_json::json!({"byteLength": bin.len()});
        if uri {
            buffer["uri"] = "tri.bin".into();
        }
        serde_json::json!({
            "asset": {"version": "2.0"},
            "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
            "materials": [material],
            "buffers": [buffer],
            "bufferViews": [{"buffer": 0, "byteLength": 36}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]}]
        })
        .to_string()
    };
    let clean = serde_json::json!({"name": "plain"});
    let missing_texture = serde_json::json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 3}}});
    // serde_json writes a map once per key; the repeated key goes in as text.
    let repeated = file(clean.clone(), true).replace(r#""name":"plain""#, r#""name":"plain","name":"again""#);
    let repeated_glb = file(clean.clone(), false).replace(r#""name":"plain""#, r#""name":"plain","name":"again""#);
    let reference = {
        let path = dir.path().join("clean.gltf");
        std::fs::write(&path, file(clean.clone(), true)).unwrap();
        let s = Scene::load_file(&path).unwrap();
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        assert_eq!(s.mesh.triangle_count(), 1);
        s.mesh
    };
    let cases = [
        ("a texture out of bounds", file(missing_texture.clone(), true), file(missing_texture, false), "Index out of bounds"),
        ("a repeated key", repeated, repeated_glb, "duplicate field `name`"),
    ];
    for (name, gltf, glb_json, problem) in cases {
        let path = dir.path().join("bad.gltf");
        std::fs::write(&path, &gltf).unwrap();
        let from_gltf = Scene::load_file(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let from_glb = Scene::from_bytes(vsao::scene::Format::Gltf, &gltf_to_glb(&glb_json, &bin), "bad.glb")
            .unwrap_or_else(|e| panic!("{name}, .glb: {e}"));
        for (form, s) in [(".gltf", &from_gltf), (".glb", &from_glb)] {
            assert_eq!(s.mesh, reference, "{name}, {form}");
            assert_eq!(s.warnings.len(), 1, "{name}, {form}: {:?}", s.warnings);
            assert!(s.warnings[0].contains(problem) && s.warnings[0].contains("without the materials"), "{name}, {form}: {:?}", s.warnings);
        }
    }
}

fn gltf_to_glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while b.len() % 4 != 0 {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(j);
    out.extend((b.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(b);
    out
}

/// Real files are imperfect: an OBJ whose material library is missing, or does not parse, or is
/// empty while `usemtl` names a material it does not define, or whose names are Latin-1, loads its
/// geometry with one warning line each.
#[test]
fn obj_loads_despite_missing_or_broken_materials_and_latin1_names() {
    let dir = tempfile::tempdir().unwrap();
    let geometry = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let cases: [(&str, Vec<u8>, Option<&str>, &str); 4] = [
        ("missing.obj", format!("mtllib nowhere.mtl\nusemtl a\n{geometry}").into_bytes(), None, "nowhere.mtl could not be read"),
        (
            "broken.obj",
            format!("mtllib broken.mtl\nusemtl a\n{geometry}").into_bytes(),
            Some("newmtl a\nKd x y z\n"),
            "broken.mtl does not parse",
        ),
        (
            "undefined.obj",
            format!("mtllib broken.mtl\nusemtl nothing\n{geometry}").into_bytes(),
            Some(""),
            "material nothing used but not defined in the material library",
        ),
        ("latin1.obj", [b"o caf\xe9\nusemtl m\xe9tal\n".as_slice(), geometry.as_bytes()].concat(), None, "not valid UTF-8"),
    ];
    for (name, obj, mtl, warning) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, obj).unwrap();
        if let Some(mtl) = mtl {
            std::fs::write(dir.path().join("broken.mtl"), mtl).unwrap();
        }
        let s = Scene::load_file(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s.mesh.triangle_count(), 1, "{name}");
        assert_eq!(s.warnings.len(), 1, "{name}: {:?}", s.warnings);
        assert!(s.warnings[0].contains(warning), "{name}: {:?}", s.warnings);
    }
}

/// A material library that tobj refuses (a one-value `Ks`, a `newmtl` without a name) leaves the
/// geometry to load, with one warning naming the library and each line it fails on; a `usemtl`
/// without a name, in the OBJ, names no material and loads without a warning.
#[test]
fn obj_with_an_unparsable_material_library_loads_with_a_warning_naming_the_lines() {
    let dir = tempfile::tempdir().unwrap();
    // A `usemtl` in a material library is a keyword tobj does not know, and keeps: not a bad line.
    std::fs::write(dir.path().join("materials.mtl"), "# exported\nnewmtl red\nKd 1 0 0\nKs 0\nnewmtl\nusemtl\n").unwrap();
    let geometry = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nusemtl red\nf 1 2 3\nusemtl\nf 2 4 3\nusemtl \r\nf 1 2 4\n";
    let path = dir.path().join("model.obj");
    std::fs::write(&path, format!("mtllib materials.mtl\n{geometry}")).unwrap();
    let s = Scene::load_file(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.mesh.triangle_count(), 3);
    let b = s.mesh.bounds();
    assert_eq!((b.min, b.max), (Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0)));
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    let w = &s.warnings[0];
    assert!(w.starts_with("material library materials.mtl does not parse"), "{w}");
    assert!(w.contains("line 4: `Ks 0`") && w.contains("line 5: `newmtl`"), "{w}");
    assert!(!w.contains("line 6") && !w.contains("line 1:") && !w.contains("line 3:"), "only the bad lines: {w}");
    // The nameless `usemtl` alone: no material library, no warning, from a file and from memory.
    let plain = dir.path().join("plain.obj");
    std::fs::write(&plain, geometry).unwrap();
    let s = Scene::load_file(&plain).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((s.mesh.triangle_count(), s.warnings.len()), (3, 0), "{:?}", s.warnings);
    let s = Scene::from_bytes(vsao::scene::Format::Obj, geometry.as_bytes(), "plain.obj").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((s.mesh.triangle_count(), s.warnings.len()), (3, 0), "{:?}", s.warnings);
}

/// glTF nodes that reuse one mesh under several transforms give every instance, written to a
/// file and read back.
#[test]
fn gltf_instances_each_get_their_transform() {
    let dir = tempfile::tempdir().unwrap();
    let positions: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let bin: Vec<u8> = positions.iter().flat_map(|f| f.to_le_bytes()).collect();
    std::fs::write(dir.path().join("tri.bin"), &bin).unwrap();
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"mesh": 0},
            {"mesh": 0, "translation": [5.0, 0.0, 0.0]},
            // An instance inside a transformed parent: 2× scale, then +10 in z.
            {"translation": [0.0, 0.0, 10.0], "children": [3]},
            {"mesh": 0, "scale": [2.0, 2.0, 2.0]}
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"uri": "tri.bin", "byteLength": bin.len()}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]}]
    });
    let path = dir.path().join("instances.gltf");
    std::fs::write(&path, serde_json::to_string(&gltf).unwrap()).unwrap();
    let s = Scene::load_file(&path).unwrap();
    assert_eq!(s.mesh.triangle_count(), 3, "one triangle per instance");
    let mut corners: Vec<[f32; 3]> = (0..3).map(|t| s.mesh.triangle(t)[1].to_array()).collect();
    corners.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(corners, vec![[1.0, 0.0, 0.0], [2.0, 0.0, 10.0], [6.0, 0.0, 0.0]]);
    // Three separate triangles: three open sheets.
    let c = vsao::scene::ComponentCounts::of(&s.mesh.components());
    assert_eq!((c.closed, c.open), (0, 3));
}

/// What the gltf crate cannot read is refused by name, not with a parse error.
#[test]
fn gltf_1_and_draco_are_refused_by_name() {
    let v1 = br#"{"asset": {"version": "1.0"}, "meshes": {"m": {"primitives": []}}}"#;
    let e = Scene::from_bytes(vsao::scene::Format::Gltf, v1, "v1.gltf").unwrap_err().to_string();
    assert!(e.contains("glTF 1.0 is not supported; convert it to glTF 2.0"), "{e}");
    let no_asset = br#"{"meshes": {"m": {"primitives": []}}, "nodes": {}}"#;
    assert!(Scene::from_bytes(vsao::scene::Format::Gltf, no_asset, "v1.gltf").unwrap_err().to_string().contains("glTF 1.0"));
    let mut glb1 = b"glTF".to_vec();
    glb1.extend(1u32.to_le_bytes());
    glb1.extend(20u32.to_le_bytes());
    glb1.extend([0u8; 8]);
    assert!(Scene::from_bytes(vsao::scene::Format::Gltf, &glb1, "v1.glb").unwrap_err().to_string().contains("glTF 1.0 (binary"));
    let draco = br#"{"asset": {"version": "2.0"}, "extensionsRequired": ["KHR_draco_mesh_compression"], "meshes": []}"#;
    let e = Scene::from_bytes(vsao::scene::Format::Gltf, draco, "d.gltf").unwrap_err().to_string();
    assert!(e.contains("Draco-compressed glTF (KHR_draco_mesh_compression) is not supported"), "{e}");
}

//! The structs the host writes into uniform buffers lie where the shaders read them. Their WGSL
//! declarations are generated from one description on the Rust side (`vsao::shared_structs`); here
//! naga lays the generated WGSL out, and every field's offset and size is compared with the Rust
//! struct's (`offset_of!`, `size_of`), field by field. No GPU is needed.

/// Every shared struct, as the shaders declare it, against its `#[repr(C)]` Rust struct.
#[test]
fn shared_structs_lie_where_the_shaders_read_them() {
    let wgsl = vsao::shared_wgsl();
    let structs = vsao::shared_structs();
    let names: Vec<_> = structs.iter().map(|s| s.name).collect();
    assert_eq!(names, ["Frame", "Level", "PyramidLevel", "LayerExtent", "Temporal", "WorldBuild"]);
    for s in &structs {
        let mismatches = s.layout_mismatches(&wgsl);
        assert!(mismatches.is_empty(), "{}", mismatches.join("\n"));
        eprintln!("{} ({}): {} fields, {} bytes", s.name, s.rust, s.fields.len(), s.size);
    }
}

/// A struct whose Rust layout differs from its WGSL declaration is caught: the checker compares
/// field by field, not only the total size.
#[test]
fn a_misplaced_field_is_reported() {
    let mut frame = vsao::shared_structs().into_iter().find(|s| s.name == "Frame").unwrap();
    let wgsl = vsao::shared_wgsl();
    // The Rust side with two same-sized fields swapped: the WGSL (generated from the real order)
    // and the struct's size agree, the fields' offsets do not.
    let (a, b) =
        (frame.fields.iter().position(|f| f.name == "bins").unwrap(), frame.fields.iter().position(|f| f.name == "radius").unwrap());
    let (oa, ob) = (frame.fields[a].offset, frame.fields[b].offset);
    frame.fields[a].offset = ob;
    frame.fields[b].offset = oa;
    let mismatches = frame.layout_mismatches(&wgsl);
    assert_eq!(mismatches.len(), 2, "{mismatches:?}");
    assert!(mismatches[0].starts_with("Frame.bins:"), "{mismatches:?}");
}

/// Every shader module validates with naga exactly as the pipelines are made from it
/// (`vsao::testing::shaders::shader_sources`: the prelude, common.wgsl, the pass's files and the WGSL
/// generated for the grid), for grids in one slab and in several, with the column pyramid in the
/// grid's buffer and in its own; and every file in `src/shaders/` is in some module, so that one
/// left out of a composition fails here rather than on first use. An error names its file and line.
#[test]
fn shaders_validate_with_the_shared_declarations() {
    use vsao::testing::shaders::GridShape;
    let shapes = [
        GridShape { slabs: 1, pyramid_in_grid: true },
        GridShape { slabs: 1, pyramid_in_grid: false },
        GridShape { slabs: 3, pyramid_in_grid: false },
        GridShape { slabs: vsao::testing::voxelize::MAX_SLABS, pyramid_in_grid: false },
    ];
    let mut composed = std::collections::BTreeSet::new();
    for shape in shapes {
        for source in vsao::testing::shaders::shader_sources(shape) {
            source.validate().unwrap_or_else(|e| panic!("{shape:?}:\n{e}"));
            composed.extend(source.files().map(String::from));
        }
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/shaders");
    let mut on_disk = Vec::new();
    let mut dirs = vec![root.clone()];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "wgsl") {
                on_disk.push(path.strip_prefix(&root).unwrap().to_str().unwrap().replace('\\', "/"));
            }
        }
    }
    on_disk.sort();
    let left_out: Vec<_> = on_disk.iter().filter(|f| !composed.contains(*f)).collect();
    assert!(left_out.is_empty(), "in src/shaders/ but in no shader module: {left_out:?}");
    assert!(on_disk.iter().any(|f| f == "common.wgsl"), "found the shaders: {on_disk:?}");
}

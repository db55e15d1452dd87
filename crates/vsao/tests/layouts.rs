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
    assert_eq!(names, ["Frame", "Level", "PyramidLevel", "LayerExtent", "WorldBuild"]);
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

/// The shader modules that bind no voxel grid parse and validate with the shared declarations
/// prepended, their pipeline constants' defaults included (the grid's modules get their slab
/// bindings per grid shape, and are built by the GPU tests).
#[test]
fn shaders_validate_with_the_shared_declarations() {
    use vsao::wgpu::naga;
    let common = include_str!("../src/shaders/common.wgsl");
    let files = [
        ("gbuffer.wgsl", include_str!("../src/shaders/gbuffer.wgsl")),
        ("multires.wgsl", include_str!("../src/shaders/multires.wgsl")),
        ("screen_space.wgsl", include_str!("../src/shaders/screen_space.wgsl")),
        ("denoise.wgsl", include_str!("../src/shaders/denoise.wgsl")),
        ("depth_fit.wgsl", include_str!("../src/shaders/depth_fit.wgsl")),
    ];
    for (name, file) in files {
        let source = format!("{}\n{common}\n{file}", vsao::shared_wgsl());
        let module = naga::front::wgsl::parse_str(&source).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&source)));
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&source)));
    }
}

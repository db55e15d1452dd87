//! `vsao info`: the adapter and the features and limits vsao uses, or what a scene holds.

use vsao::{Result, Scene};

use super::shared::renderer;

/// What a scene holds and how the voxelization will treat it; needs no adapter.
pub(super) fn scene(spec: &str) -> Result<()> {
    let scene = Scene::load(spec)?;
    let mesh = &scene.mesh;
    let b = mesh.bounds();
    let draws = vsao::tools::VoxelDraws::plan(mesh);
    let c = draws.plan.counts;
    println!("scene:      {}", scene.name);
    println!("triangles:  {}", mesh.triangle_count());
    println!("vertices:   {}", mesh.positions.len());
    println!("bounds:     {:?} to {:?} (diagonal {:.4})", b.min.to_array(), b.max.to_array(), b.extent().length());
    println!("boundary edges: {}", scene.boundary_edges);
    println!(
        "components: {} closed (voxelized solid, by parity), {} open: {} nearly closed (parity with the tail clipped), {} sheets (thin shells)",
        c.closed,
        c.open,
        c.nearly_closed,
        c.sheets()
    );
    println!(
        "parity layers: {}{} (components that may overlap go in different layers, united; nearly closed ones in layers of their own)",
        draws.plan.layers.len(),
        if draws.plan.capped { format!(", capped at {}", vsao::tools::MAX_UNION_LAYERS) } else { String::new() }
    );
    println!("camera:     {}", if scene.camera.is_some() { "from the file" } else { "none (framed on the bounds)" });
    for w in &scene.warnings {
        println!("warning:    {w}");
    }
    Ok(())
}

/// The adapter, its backend, and the features and limits vsao uses.
pub(super) fn adapter() -> Result<()> {
    let r = renderer()?;
    let ctx = r.context();
    let l = ctx.device.limits();
    let i = &ctx.adapter_info;
    println!("adapter:   {}", i.name);
    println!("backend:   {:?}", i.backend);
    println!("driver:    {} {}", i.driver, i.driver_info);
    println!("type:      {:?}", i.device_type);
    println!("timestamp queries:   {}", if ctx.has_timestamps() { "yes (per-stage GPU timings)" } else { "no (timings unavailable)" });
    println!(
        "depth clip control:  {}",
        if ctx.has_depth_clip_control() { "yes (geometry before the near plane is voxelized)" } else { "no" }
    );
    println!("max texture size:    {}", l.max_texture_dimension_2d);
    println!("max storage binding: {} MiB", l.max_storage_buffer_binding_size >> 20);
    println!("max buffer size:     {} MiB", l.max_buffer_size >> 20);
    println!(
        "storage buffers per stage: {} (vsao needs {}: the voxel grid, the column pyramid, the world grid, the work counters and 3 multiresolution buffers; a grid split into slabs takes one more a slab)",
        l.max_storage_buffers_per_shader_stage,
        vsao::tools::REQUIRED_STORAGE_BUFFERS
    );
    println!(
        "world grid:          up to {} MiB, {} voxels a side; by default a voxel of the power of two at most R/{} (a scene's grid, its memory and build time: `vsao render --stats`)",
        vsao::tools::MAX_WORLD_GRID_BYTES >> 20,
        vsao::tools::MAX_WORLD_GRID_SIDE,
        vsao::tools::VOXELS_PER_RADIUS
    );
    Ok(())
}

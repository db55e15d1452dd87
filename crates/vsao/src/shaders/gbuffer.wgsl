// G-buffer pass (§8 "Deferred Shading"): view depth and view-space normal per pixel.
// Reads: positions, normals (vertex buffers). Writes: depth_vs (R32Float), normal_vs (Rgba16Float).

@group(0) @binding(0) var<uniform> frame: Frame;

struct VertexOut {
    @builtin(position) clip: vec4f,
    @location(0) normal_vs: vec3f,
    @location(1) depth_vs: f32,
}

@vertex
fn vs_main(@location(0) pos_ws: vec3f, @location(1) normal_ws: vec3f) -> VertexOut {
    let pos_vs = frame.view_from_world * vec4f(pos_ws, 1.0);
    var out: VertexOut;
    out.clip = frame.clip_from_view * pos_vs;
    // view_from_world is rigid, so it transforms normals as directions.
    out.normal_vs = (frame.view_from_world * vec4f(normal_ws, 0.0)).xyz;
    out.depth_vs = -pos_vs.z;
    return out;
}

struct GBufferOut {
    @location(0) depth_vs: f32,
    @location(1) normal_vs: vec4f,
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> GBufferOut {
    // The back side of an open surface (the bunny's holes) is shaded as seen: its normal faces
    // the camera.
    var n = normalize(in.normal_vs);
    if !front {
        n = -n;
    }
    var out: GBufferOut;
    out.depth_vs = in.depth_vs;
    out.normal_vs = vec4f(n, 1.0);
    return out;
}

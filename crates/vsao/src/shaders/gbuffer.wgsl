// G-buffer pass (§8 "Deferred Shading"): view depth, view-space shading normal and the
// triangle's own (geometric) normal per pixel.
// Reads: positions, normals (vertex buffers, object space), each instance's transforms.
// Writes: depth_vs (R32Float), normal_vs (Rgba16Float), geometric_normal_vs (Rgba16Float).

@group(0) @binding(0) var<uniform> frame: Frame;

struct VertexOut {
    @builtin(position) clip: vec4f,
    @location(0) normal_vs: vec3f,
    @location(1) pos_vs: vec3f,
    // −1 for an instance whose transform mirrors, which reverses its triangles' winding on screen.
    @location(2) @interpolate(flat) mirror: f32,
}

@vertex
fn vs_main(@location(0) pos_os: vec3f, @location(1) normal_os: vec3f, instance: Instance) -> VertexOut {
    let pos_vs = frame.view_from_world * world_position(instance, pos_os);
    // The normal's matrix (the inverse transpose) keeps it perpendicular under non-uniform scale.
    let normal_ws = mat3x3f(instance.normal_0.xyz, instance.normal_1.xyz, instance.normal_2.xyz) * normal_os;
    var out: VertexOut;
    out.clip = frame.clip_from_view * pos_vs;
    // view_from_world is rigid, so it transforms normals as directions.
    out.normal_vs = (frame.view_from_world * vec4f(normal_ws, 0.0)).xyz;
    out.pos_vs = pos_vs.xyz;
    out.mirror = select(1.0, -1.0, determinant(mat3x3f(instance.world_0.xyz, instance.world_1.xyz, instance.world_2.xyz)) < 0.0);
    return out;
}

struct GBufferOut {
    @location(0) depth_vs: f32,
    @location(1) normal_vs: vec4f,
    @location(2) geometric_normal_vs: vec4f,
}

// The shading normal n turned towards the geometric normal ng just far enough that the viewer's
// direction i mirrors about it to at least t = min(0.9 i·ng, 0.01) above the surface; the
// derivation is in reference.rs (valid_reflection_normal), which this follows step for step.
fn valid_reflection_normal(ng: vec3f, i: vec3f, n: vec3f) -> vec3f {
    let iz = dot(i, ng);
    let t = min(0.9 * iz, 0.01);
    if dot(2.0 * dot(n, i) * n - i, ng) >= t {
        return n;
    }
    let across = n - dot(n, ng) * ng;
    if dot(across, across) < 1e-12 {
        return n;
    }
    let x = normalize(across);
    let ix = dot(i, x);
    let len = sqrt(ix * ix + iz * iz);
    let theta0 = atan2(dot(n, x), dot(n, ng));
    let alpha = atan2(ix, iz);
    let beta = acos(clamp(t / len, -1.0, 1.0));
    let candidates = array<f32, 4>(alpha - beta, alpha + beta, alpha - beta + 2.0 * PI, alpha + beta - 2.0 * PI);
    var best = -1.0;
    for (var k = 0; k < 4; k++) {
        let theta = 0.5 * candidates[k];
        if theta >= 0.0 && theta <= theta0 {
            best = max(best, theta);
        }
    }
    if best < 0.0 {
        return ng;
    }
    return normalize(sin(best) * x + cos(best) * ng);
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front_facing: bool) -> GBufferOut {
    // Every surface is two-sided, and its side is decided as Cycles decides it: by the triangle.
    // The geometric normal, the triangle's plane from the position's screen derivatives, is
    // turned towards the camera (ng · v < 0 for the view ray v = pos_vs); seen from behind its
    // winding, the interpolated shading normal is turned over with it. So back sides of open
    // surfaces and floors modelled upside down are shaded as seen, and at a silhouette, where an
    // interpolated normal may face away from the camera though its triangle does not, it is kept,
    // not turned inside out. A shading normal still below the surface (a file's normals swinging
    // across a triangle) is bent into its tangent plane, then turned towards ng as far as the
    // viewer's mirror direction needs to clear the surface (Cycles' rule). The reference does the
    // same (reference.rs, facing_normals); scenes are loaded with their winding agreeing with
    // their normals (Mesh::orient_to_normals).
    var ng = cross(dpdx(in.pos_vs), dpdy(in.pos_vs));
    if dot(ng, in.pos_vs) > 0.0 {
        ng = -ng;
    }
    ng = normalize(ng);
    var n = normalize(in.normal_vs);
    if front_facing != (in.mirror > 0.0) {
        n = -n;
    }
    let up = dot(n, ng);
    if up < 0.0 {
        let across = n - up * ng;
        n = select(ng, normalize(across), dot(across, across) > 1e-12);
    }
    n = valid_reflection_normal(ng, -normalize(in.pos_vs), n);
    var out: GBufferOut;
    out.depth_vs = -in.pos_vs.z;
    out.normal_vs = vec4f(n, 1.0);
    out.geometric_normal_vs = vec4f(ng, 1.0);
    return out;
}

// The second depth layer (vbao-2layer; Mara et al. 2016, "Deep G-Buffers", in its portable form:
// no geometry shader, one more depth-only pass). A fragment is kept when it lies at least
// `second_layer_gap` behind the first layer at its pixel; the depth test keeps the nearest kept.
// Writes: the second layer's view depth (R32Float, 0 where there is none).
@group(1) @binding(0) var first_layer: texture_2d<f32>;

@fragment
fn fs_second_layer(in: VertexOut) -> @location(0) f32 {
    let depth = -in.pos_vs.z;
    let first = textureLoad(first_layer, vec2u(in.clip.xy), 0).r;
    if depth < first + frame.second_layer_gap {
        discard;
    }
    return depth;
}

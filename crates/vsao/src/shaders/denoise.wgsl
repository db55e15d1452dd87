// Edge-aware spatial denoiser: one pass of a 3 × 3 filter over the AO, weighted by how well each
// neighbour lies on the centre pixel's surface. Reads: G-buffer, AO. Writes: AO.
//
// After XeGTAO's denoiser and Bevy's spatial_denoise.wgsl: the AO of neighbours on the same
// surface is averaged, and nothing is taken across a depth edge or a crease. Because neighbouring
// pixels rotate their sample sets along the Hilbert curve's R2 sequence (common.wgsl), their
// errors are spread evenly and largely cancel in the average.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(0) var depth_vs_tex: texture_2d<f32>;
@group(1) @binding(1) var normal_vs_tex: texture_2d<f32>;
@group(1) @binding(2) var ao_in: texture_2d<f32>;
@group(1) @binding(3) var ao_out: texture_storage_2d<r32float, write>;

// A neighbour counts fully when its distance from the centre's tangent plane is 0, and not at all
// from this fraction of its distance to the centre on: a tilted plane keeps every neighbour, a
// depth edge (plane distance about the distance itself) keeps none.
const PLANE_TOLERANCE: f32 = 0.25;
// Normal weight (n·n_q)^NORMAL_POWER: neighbours across a crease of 30° weigh 0.3, of 60° 0.004.
const NORMAL_POWER: f32 = 8.0;

@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn denoise(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= frame.size_px) || !is_active(frame, id.xy) {
        return;
    }
    let px = vec2i(id.xy);
    let centre = textureLoad(ao_in, px, 0).r;
    let depth = textureLoad(depth_vs_tex, px, 0).r;
    if depth <= 0.0 {
        textureStore(ao_out, px, vec4f(centre));
        return;
    }
    let p = position_vs_from_px(frame, vec2f(px) + 0.5, depth);
    let n = normalize(textureLoad(normal_vs_tex, px, 0).xyz);
    // The binomial kernel [1 2 1] ⊗ [1 2 1] / 16, renormalised over the neighbours kept.
    var sum = 4.0 * centre;
    var weight = 4.0;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let q = px + vec2i(dx, dy);
            if (dx == 0 && dy == 0) || any(q < vec2i(0)) || any(q >= vec2i(frame.size_px)) {
                continue;
            }
            let dq = textureLoad(depth_vs_tex, q, 0).r;
            if dq <= 0.0 {
                continue;
            }
            let pq = position_vs_from_px(frame, vec2f(q) + 0.5, dq);
            let nq = normalize(textureLoad(normal_vs_tex, q, 0).xyz);
            let off = pq - p;
            let plane = saturate(1.0 - abs(dot(off, n)) / (PLANE_TOLERANCE * length(off) + 1e-20));
            let normal = pow(saturate(dot(n, nq)), NORMAL_POWER);
            let w = f32((2 - abs(dx)) * (2 - abs(dy))) * plane * normal;
            sum += w * textureLoad(ao_in, q, 0).r;
            weight += w;
        }
    }
    textureStore(ao_out, px, vec4f(sum / weight));
}

// Edge-aware spatial denoiser: one pass of a 3 × 3 filter over the AO, weighted by how well each
// neighbour lies on the centre pixel's surface. Reads: G-buffer, AO. Writes: AO.
//
// After XeGTAO's denoiser and Bevy's spatial_denoise.wgsl: the AO of neighbours on the same
// surface is averaged, and nothing is taken across a depth edge or a crease. Because neighbouring
// pixels rotate their sample sets along the Hilbert curve's R2 sequence (common.wgsl), their
// errors are spread evenly and largely cancel in the average.
// One more edge lies within a surface: the foot of a step, where another surface rises beside
// the pixel (a lens's rim in its frame, a strap's edge on another strap). AO falls fastest there,
// from the face's to about half within a pixel, so a line of pixels at the foot is averaged along
// the line and weighs little against the face beside it, which would lighten it.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(0) var depth_vs_tex: texture_2d<f32>;
@group(1) @binding(1) var normal_vs_tex: texture_2d<f32>;
@group(1) @binding(2) var ao_in: texture_2d<f32>;
@group(1) @binding(3) var ao_out: texture_storage_2d<r32float, write>;
// The DENOISE_TILE × DENOISE_TILE tiles that denoise_listed filters (denoise.rs, "Smooth tiles"),
// [count, flags[n], list[n]] for the image's n tiles, as the finest upsampling pass wrote them
// (multires.wgsl).
@group(1) @binding(4) var<storage, read> tiles: array<u32>;

// A neighbour counts fully when its distance from the centre's tangent plane is 0, and not at all
// from this fraction of its distance to the centre on: a tilted plane keeps every neighbour, a
// depth edge (plane distance about the distance itself) keeps none.
const PLANE_TOLERANCE: f32 = 0.25;
// Normal weight (n·n_q)^NORMAL_POWER: neighbours across a crease of 30° weigh 0.3, of 60° 0.004.
const NORMAL_POWER: f32 = 8.0;
// A pixel is at a step's foot when one of its four neighbours stands above its tangent plane by
// more than this sine of elevation (17°): more than a curved surface's own neighbours rise, or a
// scanned mesh's facets (docs/estimator.md, "The near field").
const STEP_SINE: f32 = 0.3;
// Weight of a neighbour on the other side of a step's foot (one at the foot and one not).
const ACROSS_STEP_WEIGHT: f32 = 0.25;

// Whether pixel `q` (position `pq`, normal `nq`) is at the foot of a step.
fn at_step_foot(q: vec2i, pq: vec3f, nq: vec3f) -> bool {
    let offsets = array<vec2i, 4>(vec2i(1, 0), vec2i(-1, 0), vec2i(0, 1), vec2i(0, -1));
    var foot = false;
    for (var k = 0; k < 4; k++) {
        let r = q + offsets[k];
        if any(r < vec2i(0)) || any(r >= vec2i(frame.size_px)) {
            continue;
        }
        let dr = textureLoad(depth_vs_tex, r, 0).r;
        if dr <= 0.0 {
            continue;
        }
        let off = position_vs_from_px(frame, vec2f(r) + 0.5, dr) - pq;
        foot = foot || dot(off, nq) > STEP_SINE * length(off);
    }
    return foot;
}

// Every pixel.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn denoise(@builtin(global_invocation_id) id: vec3u) {
    denoise_at(id.xy);
}

// The listed tiles' pixels, a workgroup a tile; the dispatch is rows of workgroups
// (multires.wgsl, prepare_denoise).
@compute @workgroup_size(DENOISE_TILE, DENOISE_TILE)
fn denoise_listed(@builtin(workgroup_id) group: vec3u, @builtin(num_workgroups) groups: vec3u,
                  @builtin(local_invocation_id) local: vec3u) {
    let entry = group.y * groups.x + group.x;
    if entry >= tiles[0] {
        return;
    }
    let per_row = (frame.size_px.x + DENOISE_TILE - 1u) / DENOISE_TILE;
    let n = per_row * ((frame.size_px.y + DENOISE_TILE - 1u) / DENOISE_TILE);
    let tile = tiles[1u + n + entry];
    denoise_at(vec2u(tile % per_row, tile / per_row) * DENOISE_TILE + local.xy);
}

fn denoise_at(at: vec2u) {
    if any(at >= frame.size_px) || !is_active(frame, at) {
        return;
    }
    let px = vec2i(at);
    let centre = textureLoad(ao_in, px, 0).r;
    let depth = textureLoad(depth_vs_tex, px, 0).r;
    if depth <= 0.0 {
        textureStore(ao_out, px, vec4f(centre));
        return;
    }
    let p = position_vs_from_px(frame, vec2f(px) + 0.5, depth);
    let n = normalize(textureLoad(normal_vs_tex, px, 0).xyz);
    // The binomial kernel [1 2 1] ⊗ [1 2 1] / 16, renormalised over the neighbours kept.
    let foot = at_step_foot(px, p, n);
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
            let step = select(ACROSS_STEP_WEIGHT, 1.0, at_step_foot(q, pq, nq) == foot);
            let w = f32((2 - abs(dx)) * (2 - abs(dy))) * plane * normal * step;
            sum += w * textureLoad(ao_in, q, 0).r;
            weight += w;
        }
    }
    textureStore(ao_out, px, vec4f(sum / weight));
}

// Edge-aware spatial denoiser: one pass of a 3 × 3 filter over the AO, weighted by how well each
// neighbour lies on the centre pixel's surface. Reads: G-buffer, AO (and, after the temporal
// stage, the history it wrote). Writes: AO.
//
// After XeGTAO's denoiser and Bevy's spatial_denoise.wgsl: the AO of neighbours on the same
// surface is averaged, and nothing is taken across a depth edge or a crease. Because neighbouring
// pixels rotate their sample sets along the Hilbert curve's R2 sequence (common.wgsl), their
// errors are spread evenly and largely cancel in the average.
// One more edge lies within a surface: the foot of a step, where another surface rises beside
// the pixel (a lens's rim in its frame, a strap's edge on another strap). AO falls fastest there,
// from the face's to about half within a pixel, so the line of pixels at the foot is averaged
// along itself and weighs little against the face beside it, which would lighten it.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(0) var depth_vs_tex: texture_2d<f32>;
@group(1) @binding(1) var normal_vs_tex: texture_2d<f32>;
@group(1) @binding(2) var ao_in: texture_2d<f32>;
@group(1) @binding(3) var ao_out: VisibilityStorage;
// The DENOISE_TILE × DENOISE_TILE tiles that denoise_listed filters (denoise.rs, "Smooth tiles"),
// [count, flags[n], list[n]] for the image's n tiles, as the finest upsampling pass wrote them
// (multires.wgsl).
@group(1) @binding(4) var<storage, read> tiles: array<u32>;
// The passes after the first, after the temporal stage (the `_history` entry points): the history
// texels the stage wrote this frame and its constants. A pixel whose history holds
// `one_pass_frames` or more takes the first pass only: its AO averages enough directions that a
// second pass would blur more than it takes away (docs/temporal.md, "Denoising after the
// history").
@group(2) @binding(0) var history: texture_2d<u32>;
@group(2) @binding(1) var<uniform> temporal: Temporal;

// The weights' constants (DENOISE_PLANE_TOLERANCE, DENOISE_NORMAL_POWER, DENOISE_STEP_SINE,
// DENOISE_ACROSS_STEP_WEIGHT) are shared with the CPU model (shader/shared.rs).

// Where steps rise around pixel `px` (position `p`, normal `n`), along the four axes: `.xy` sums
// the offsets of the neighbours that stand above its tangent plane by more than
// DENOISE_STEP_SINE (the pixel is at a step's foot), `.zw` those of the axes where the pixel
// beyond the neighbour stands so above the neighbour (the neighbour is at a foot). The neighbour's own test is made with this
// pixel's normal, on the same face.
fn step_rise(px: vec2i, p: vec3f, n: vec3f) -> vec4f {
    let offsets = array<vec2i, 4>(vec2i(1, 0), vec2i(-1, 0), vec2i(0, 1), vec2i(0, -1));
    var rise = vec4f(0.0);
    for (var k = 0; k < 4; k++) {
        let o = offsets[k];
        let q = surface_point(px + o);
        if q.w == 0.0 {
            continue;
        }
        if rises_above(q.xyz - p, n) {
            rise += vec4f(vec2f(o), 0.0, 0.0);
            continue;
        }
        let r = surface_point(px + 2 * o);
        if r.w != 0.0 && rises_above(r.xyz - q.xyz, n) {
            rise += vec4f(0.0, 0.0, vec2f(o));
        }
    }
    return rise;
}

// The view-space point of pixel `q`'s surface, w = 1; w = 0 off the image or on background.
fn surface_point(q: vec2i) -> vec4f {
    if any(q < vec2i(0)) || any(q >= vec2i(frame.size_px)) {
        return vec4f(0.0);
    }
    let depth = textureLoad(depth_vs_tex, q, 0).r;
    if depth <= 0.0 {
        return vec4f(0.0);
    }
    return vec4f(position_vs_from_px(frame, vec2f(q) + 0.5, depth), 1.0);
}

// Whether offset `off` climbs above the plane of normal `n` by more than DENOISE_STEP_SINE.
fn rises_above(off: vec3f, n: vec3f) -> bool {
    return dot(off, n) > DENOISE_STEP_SINE * length(off);
}

// Whether neighbour `o` lies across a step's foot from the pixel whose steps rise as `rise`
// (step_rise): one at the foot and the other not. From a pixel at a foot, that is a neighbour on
// the far side from the step; from a pixel beside a foot, one on the foot's side.
fn across_step_foot(o: vec2f, rise: vec4f) -> bool {
    if any(rise.xy != vec2f(0.0)) {
        return dot(o, rise.xy) < 0.0;
    }
    return dot(o, rise.zw) > 0.0;
}

// Every pixel.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn denoise(@builtin(global_invocation_id) id: vec3u) {
    denoise_at(id.xy, true);
}

// Every pixel, in a pass after the first after the temporal stage: those whose history holds
// enough frames pass their AO on.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn denoise_history(@builtin(global_invocation_id) id: vec3u) {
    denoise_at(id.xy, takes_pass(id.xy));
}

// The listed tiles' pixels, a workgroup a tile; the dispatch is rows of workgroups
// (multires.wgsl, prepare_denoise).
@compute @workgroup_size(DENOISE_TILE, DENOISE_TILE)
fn denoise_listed(@builtin(workgroup_id) group: vec3u, @builtin(num_workgroups) groups: vec3u,
                  @builtin(local_invocation_id) local: vec3u) {
    denoise_at(listed_pixel(group, groups, local), true);
}

// The listed tiles' pixels, in a pass after the first after the temporal stage.
@compute @workgroup_size(DENOISE_TILE, DENOISE_TILE)
fn denoise_listed_history(@builtin(workgroup_id) group: vec3u, @builtin(num_workgroups) groups: vec3u,
                          @builtin(local_invocation_id) local: vec3u) {
    let at = listed_pixel(group, groups, local);
    denoise_at(at, takes_pass(at));
}

// The pixel of workgroup `group`'s tile of the list at `local`; past the image where the
// workgroup lies past the list's end.
fn listed_pixel(group: vec3u, groups: vec3u, local: vec3u) -> vec2u {
    let entry = group.y * groups.x + group.x;
    if entry >= tiles[0] {
        return frame.size_px;
    }
    let per_row = (frame.size_px.x + DENOISE_TILE - 1u) / DENOISE_TILE;
    let n = per_row * ((frame.size_px.y + DENOISE_TILE - 1u) / DENOISE_TILE);
    let tile = tiles[1u + n + entry];
    return vec2u(tile % per_row, tile / per_row) * DENOISE_TILE + local.xy;
}

// Whether pixel `at` takes a pass after the first: whether its history holds fewer than
// `one_pass_frames` frames.
fn takes_pass(at: vec2u) -> bool {
    if any(at >= frame.size_px) {
        return true;
    }
    return history_frames(textureLoad(history, vec2i(at), 0).xy) < temporal.one_pass_frames;
}

// Filters pixel `at` where `filtered`, and passes its AO on unchanged where not.
fn denoise_at(at: vec2u, filtered: bool) {
    if any(at >= frame.size_px) || !is_active(frame, at) {
        return;
    }
    let px = vec2i(at);
    let centre = textureLoad(ao_in, px, 0).r;
    let depth = textureLoad(depth_vs_tex, px, 0).r;
    if depth <= 0.0 || !filtered {
        textureStore(ao_out, px, vec4f(centre));
        return;
    }
    let p = position_vs_from_px(frame, vec2f(px) + 0.5, depth);
    let n = normalize(textureLoad(normal_vs_tex, px, 0).xyz);
    // The binomial kernel [1 2 1] ⊗ [1 2 1] / 16, renormalised over the neighbours kept.
    let rise = step_rise(px, p, n);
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
            let plane = saturate(1.0 - abs(dot(off, n)) / (DENOISE_PLANE_TOLERANCE * length(off) + 1e-20));
            let normal = pow(saturate(dot(n, nq)), DENOISE_NORMAL_POWER);
            let step = select(1.0, DENOISE_ACROSS_STEP_WEIGHT, across_step_foot(vec2f(f32(dx), f32(dy)), rise));
            let w = f32((2 - abs(dx)) * (2 - abs(dy))) * plane * normal * step;
            sum += w * textureLoad(ao_in, q, 0).r;
            weight += w;
        }
    }
    textureStore(ao_out, px, vec4f(sum / weight));
}

// The temporal stage: this frame's AO blended into the history of the frames before it,
// reprojected into this view where they saw the same surface. Reads: G-buffer, this frame's AO
// (as gathered: the denoiser runs after this stage), the last frame's history, motion vectors.
// Writes: the history, the AO, and the top-up's list of the pixels whose history lost frames,
// with its dispatch (occlusion.wgsl, occlusion_top_up, runs after this stage over them).
//
// A history texel holds the AO, the frames it averages, the view depth and the normal of its
// frame's view, packed into two words (`unpack_history`). A pixel finds its point in the last
// frame by the two views (or its motion vector), takes the bilinear taps there that lie on its
// own surface (plane and normal, as the denoiser's weights), their frames counted by the share of
// the bilinear weight they hold, and averages its AO into theirs: as a running mean up to
// `still_frames` where the pixel has not moved on screen, up to `moving_frames` where it has,
// clamped there to this frame's range around it (the undenoised range, wider than a filtered
// one). Where no tap lies on its surface (a disocclusion) the history is rejected and the pixel
// starts again from this frame and the top-up's directions (docs/temporal.md); so it does where
// the frame names a change of the geometry within the radius (a mesh that moved over a still
// floor changed the floor's AO).

@group(0) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(0) var depth_vs_tex: texture_2d<f32>;
@group(1) @binding(1) var normal_vs_tex: texture_2d<f32>;
@group(1) @binding(2) var ao_in: texture_2d<f32>;
@group(1) @binding(3) var history_in: texture_2d<u32>;
@group(1) @binding(4) var history_out: texture_storage_2d<rg32uint, write>;
@group(1) @binding(5) var ao_out: VisibilityStorage;
// Each pixel's motion on screen since the last frame, in UV units (x right, y down): this
// position minus the last, as Bevy's and Unreal's prepasses write it. Read with `temporal.motion`.
@group(1) @binding(6) var motion_tex: texture_2d<f32>;
@group(1) @binding(7) var<uniform> temporal: Temporal;
// The pixels the top-up traces again (occlusion.wgsl, occlusion_top_up), and its dispatch's
// workgroups: both zeroed before the stage, filled by it.
@group(1) @binding(8) var<storage, read_write> top_up: TopUpList;
@group(1) @binding(9) var<storage, read_write> top_up_dispatch: array<atomic<u32>, 3>;

// A listed pixel: its coordinates (x in the low 16 bits, y in the high) and the frames its
// history holds with this frame's, the bits of an f32, negated where the history held fewer
// than a still image's (the top-up then traces `top_up_few_samples`).
struct TopUpList {
    count: atomic<u32>,
    entries: array<vec2u>,
}

// A tap lies on the pixel's surface when its point is off the pixel's tangent plane (in the last
// view) by at most TEMPORAL_PLANE_TOLERANCE of its depth, and its normal within SAME_SURFACE_COS
// (about 26°) of the pixel's. A pixel that reprojects to within TEMPORAL_STILL_PX of itself has
// not moved: its history is its own texel's, unresampled.

// A history texel's two words are packed by pack_history (common.wgsl).
fn unpack_history(w: vec2u, far: f32) -> vec4f {
    let ao = f32(w.x & 0xffffu) / 65535.0;
    let depth = unpack2x16float(w.x >> 16u).x * far;
    return vec4f(ao, history_frames(w), depth, f32(w.y & 0xffffffu));
}

fn load_history(t: vec2i) -> vec4f {
    return unpack_history(textureLoad(history_in, t, 0).xy, temporal.prev_far);
}

fn decode_normal(code: f32) -> vec3f {
    let c = u32(code);
    // Shifts and masks, not a division: a CPU adapter has no vector integer division.
    let o = vec2f(f32(c >> 12u), f32(c & 4095u)) / 4095.0 * 2.0 - 1.0;
    var n = vec3f(o, 1.0 - abs(o.x) - abs(o.y));
    if n.z < 0.0 {
        n = vec3f((1.0 - abs(n.yx)) * select(vec2f(-1.0), vec2f(1.0), n.xy >= vec2f(0.0)), n.z);
    }
    return normalize(n);
}

fn in_active(q: vec2i) -> bool {
    return all(q >= vec2i(frame.active_min)) && all(q < vec2i(frame.active_max));
}

// The last frame's history at `prev_px` (pixel coordinates of the last view) for a surface point
// `q` with normal `n` there: (AO, frames), frames 0 where no tap lies on the surface.
fn reprojected(prev_px: vec2f, q: vec3f, n: vec3f, still: bool) -> vec2f {
    let size = vec2i(frame.size_px);
    if still {
        let t = vec2i(floor(prev_px));
        let s = load_history(t);
        return select(vec2f(0.0), s.xy, s.y > 0.0 && on_surface(t, s, q, n));
    }
    let f = prev_px - 0.5;
    let base = vec2i(floor(f));
    let w = f - floor(f);
    var sum = vec2f(0.0);
    var weight = 0.0;
    for (var k = 0; k < 4; k++) {
        let o = vec2i(k & 1, k >> 1);
        let t = base + o;
        if any(t < vec2i(0)) || any(t >= size) {
            continue;
        }
        let s = load_history(t);
        if s.y <= 0.0 || !on_surface(t, s, q, n) {
            continue;
        }
        let b = select(1.0 - w.x, w.x, o.x == 1) * select(1.0 - w.y, w.y, o.y == 1);
        sum += b * s.xy;
        weight += b;
    }
    if weight < 1e-3 {
        return surrounding(base, q, n);
    }
    // The AO is the mean of the taps on the surface; the frames count by their share of the
    // bilinear weight, so that a history a tap or two saw counts for less than one all four saw.
    return vec2f(sum.x / weight, sum.y);
}

// A disocclusion's history from the twelve texels around the bilinear four (the 4 × 4 block's
// ring) that lie on the pixel's surface: the surface just uncovered continues under the
// neighbouring pixels that saw it last frame, and its AO there is their mean. It counts for
// TEMPORAL_FILL_FRAMES, less than a reprojected history, being the AO a pixel or two away.
// (0, 0) where none lies on the surface.
fn surrounding(base: vec2i, q: vec3f, n: vec3f) -> vec2f {
    let size = vec2i(frame.size_px);
    var sum = 0.0;
    var count = 0.0;
    for (var k = 0; k < 16; k++) {
        let o = vec2i(k & 3, k >> 2) - 1;
        let t = base + o;
        if (all(o >= vec2i(0)) && all(o <= vec2i(1))) || any(t < vec2i(0)) || any(t >= size) {
            continue;
        }
        let s = load_history(t);
        if s.y > 0.0 && on_surface(t, s, q, n) {
            sum += s.x;
            count += 1.0;
        }
    }
    return select(vec2f(0.0), vec2f(sum / count, TEMPORAL_FILL_FRAMES), count > 0.0);
}

// Whether history texel `t`, holding `s`, saw the surface through `q` of normal `n` (last view).
fn on_surface(t: vec2i, s: vec4f, q: vec3f, n: vec3f) -> bool {
    let ndc = vec2f(2.0 * (f32(t.x) + 0.5) / f32(frame.size_px.x) - 1.0, 1.0 - 2.0 * (f32(t.y) + 0.5) / f32(frame.size_px.y));
    let r = vec3f(ndc * temporal.prev_tan_half_fov, -1.0) * s.z;
    return abs(dot(r - q, n)) <= TEMPORAL_PLANE_TOLERANCE * s.z && dot(decode_normal(s.w), n) >= SAME_SURFACE_COS;
}

// Whether world-space point `p` lies in one of the frame's changed regions: geometry moved, came
// or went within the radius of it since the last frame.
fn in_changed(p: vec3f) -> bool {
    for (var k = 0u; k < temporal.changed_count; k++) {
        if all(p >= temporal.changed[2u * k].xyz) && all(p <= temporal.changed[2u * k + 1u].xyz) {
            return true;
        }
    }
    return false;
}

// The range of this frame's AO over the 3 × 3 pixels around `px` that show a surface.
fn neighbourhood(px: vec2i) -> vec2f {
    var lo = 1.0;
    var hi = 0.0;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let q = clamp(px + vec2i(dx, dy), vec2i(frame.active_min), vec2i(frame.active_max) - 1);
            if textureLoad(depth_vs_tex, q, 0).r > 0.0 {
                let a = textureLoad(ao_in, q, 0).r;
                lo = min(lo, a);
                hi = max(hi, a);
            }
        }
    }
    return vec2f(lo, hi);
}

@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn temporal_resolve(@builtin(global_invocation_id) gid: vec3u) {
    if any(gid.xy >= frame.size_px) {
        return;
    }
    let px = vec2i(gid.xy);
    let current = textureLoad(ao_in, px, 0).r;
    let depth = textureLoad(depth_vs_tex, px, 0).r;
    if depth <= 0.0 || !in_active(px) {
        // Background, and the guard band's pixels, whose AO is never computed: no history.
        textureStore(history_out, px, vec4u(0u));
        textureStore(ao_out, px, vec4f(current, 0.0, 0.0, 0.0));
        return;
    }
    let n = normalize(textureLoad(normal_vs_tex, px, 0).xyz);
    let p = position_vs_from_px(frame, vec2f(px) + 0.5, depth);
    var q = (temporal.prev_from_view * vec4f(p, 1.0)).xyz;
    let n_prev = normalize((temporal.prev_from_view * vec4f(n, 0.0)).xyz);
    var prev_px: vec2f;
    if temporal.motion == 1u {
        // The object's own motion moves the point on screen, as the vector says; along the view
        // axis only the camera's is known, so the point keeps the depth the camera gives it.
        prev_px = vec2f(px) + 0.5 - textureLoad(motion_tex, px, 0).xy * vec2f(frame.size_px);
        let ndc = vec2f(2.0 * prev_px.x / f32(frame.size_px.x) - 1.0, 1.0 - 2.0 * prev_px.y / f32(frame.size_px.y));
        q = vec3f(ndc * temporal.prev_tan_half_fov, -1.0) * -q.z;
    } else {
        let ndc = q.xy / (-q.z * temporal.prev_tan_half_fov);
        prev_px = vec2f((ndc.x + 1.0) * 0.5, (1.0 - ndc.y) * 0.5) * vec2f(frame.size_px);
    }
    let still = all(abs(prev_px - (vec2f(px) + 0.5)) < vec2f(TEMPORAL_STILL_PX));
    // Near geometry that changed, the surface's AO may have changed though the surface did not
    // move: its history no longer holds, as at a disocclusion.
    let changed = in_changed((temporal.world_from_view * vec4f(p, 1.0)).xyz);
    let inside = q.z < 0.0 && all(prev_px >= vec2f(0.0)) && all(prev_px < vec2f(frame.size_px));
    var history = vec2f(0.0);
    if temporal.reset == 0u && inside && !changed {
        history = reprojected(prev_px, q, n_prev, still);
    }
    // The frame counts by its directions: more than one frame where it starts a history.
    let weight = temporal.frame_weight;
    var out = current;
    var frames = weight;
    if history.y > 0.0 {
        var h = history.x;
        if !still && temporal.clamp == 1u {
            let range = neighbourhood(px);
            h = clamp(h, range.x, range.y);
        }
        let cap = select(temporal.moving_frames, temporal.still_frames, still);
        frames = min(history.y + weight, max(cap, weight));
        out = mix(h, current, weight / frames);
    }
    textureStore(history_out, px, vec4u(pack_history(out, frames, depth, encode_normal(n), temporal.far), 0u, 0u));
    textureStore(ao_out, px, vec4f(out, 0.0, 0.0, 0.0));
    // A pixel whose history lost frames is listed for more directions this frame: one that moved
    // and holds less than the history it keeps (a disocclusion, or taps off its surface at a thin
    // part's edge), one that did not and holds less than a still image (rejected). Not after a
    // reset: the frame then takes a still image's directions everywhere.
    let below = select(temporal.moving_frames - 0.5, temporal.top_up_below, still);
    if temporal.top_up_samples > 0u && temporal.reset == 0u && history.y < below {
        list_top_up(vec2u(px), select(frames, -frames, history.y < temporal.top_up_below));
    }
}

// Appends pixel `px`, whose history holds |`held`| frames with this frame's (negative: few), to
// the top-up's list, and widens its dispatch to cover it: rows of at most `temporal.max_groups`
// workgroups of LIST_WORKGROUP entries.
fn list_top_up(px: vec2u, held: f32) {
    let i = atomicAdd(&top_up.count, 1u);
    if i >= arrayLength(&top_up.entries) {
        return;
    }
    top_up.entries[i] = vec2u(px.x | (px.y << 16u), bitcast<u32>(held));
    let groups = i / LIST_WORKGROUP + 1u;
    atomicMax(&top_up_dispatch[0], min(groups, temporal.max_groups));
    atomicMax(&top_up_dispatch[1], (groups + temporal.max_groups - 1u) / temporal.max_groups);
    atomicMax(&top_up_dispatch[2], 1u);
}

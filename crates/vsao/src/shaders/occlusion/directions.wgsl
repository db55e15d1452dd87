// The occlusion pass's directions, in a pixel's sequence, and its work counters.

// cosine_direction's sequence for one pixel, with the azimuth's cosine and sine carried from one
// direction to the next by a fixed rotation of 2π·GOLDEN instead of evaluated anew: the traversal
// loop (occlusion_at) starts a direction in any iteration where one of its neighbouring
// invocations needs one, and on lavapipe it then pays for sin and cos in every invocation
// (docs/performance.md, "What was removed"). The rotation and the evaluated angle each round by a
// few ulps a direction: the two sequences differ by under 4.7e-7 per direction, 3e-6 over 12 and
// 4e-4 over 1024 (sampling.rs, cosine_directions_rotated, checks it).
struct Directions {
    azimuth: vec2f,
    jitter_u: f32,
    part: Part,
}

// GOLDEN_ROTATION, (cos, sin)(2π·GOLDEN), is shared with the host (shader/shared.rs).

// The directions one invocation traces: `count` of a point's sequence of `n`, from `first`. A
// point's directions are shared among SPLIT invocations (occlusion.wgsl), part `k` of them taking
// the k-th contiguous run; with SPLIT = 1 the one part is the whole sequence.
struct Part {
    first: u32,
    count: u32,
    n: u32,
}

fn part_of(n: u32, k: u32) -> Part {
    let per = (n + SPLIT - 1u) / SPLIT;
    let first = min(k * per, n);
    return Part(first, min(per, n - first), n);
}

// Starts the sequence of `part` at its first direction: cosine_direction's azimuth there.
fn directions_begin(part: Part, jitter: vec2f) -> Directions {
    let phi = 2.0 * PI * fract(f32(part.first) * GOLDEN + jitter.y);
    return Directions(vec2f(cos(phi), sin(phi)), jitter.x, part);
}

// Direction first + k of the sequence in the local frame; call with k = 0, 1, 2, … in turn.
fn directions_next(d: ptr<function, Directions>, k: u32) -> vec3f {
    let a = (*d).azimuth;
    let u = fract((f32((*d).part.first + k) + 0.5) / f32((*d).part.n) + (*d).jitter_u);
    let r = GOLDEN_ROTATION;
    (*d).azimuth = vec2f(a.x * r.x - a.y * r.y, a.x * r.y + a.y * r.x);
    return vec3f(sqrt(u) * a, sqrt(max(0.0, 1.0 - u)));
}

// Adds one invocation's work to the counters (counters.rs): its point (once, by the part that
// starts the sequence), its directions, the voxel words it read, and `tally` (cells, world voxels,
// directions cut short, directions handed off). The histogram of words counts each part's words
// apart where a point's directions are split.
fn count_point(part: Part, tally: vec4u) {
    atomicAdd(&counters[COUNTER_POINTS], u32(part.first == 0u));
    atomicAdd(&counters[COUNTER_DIRECTIONS], part.count);
    atomicAdd(&counters[COUNTER_SCREEN_WORDS], screen_words);
    atomicAdd(&counters[COUNTER_SCREEN_CELLS], tally.x);
    atomicAdd(&counters[COUNTER_WORLD_VOXELS], tally.y);
    atomicAdd(&counters[COUNTER_WORLD_WORDS], world_words);
    atomicAdd(&counters[COUNTER_CUT_SHORT], tally.z);
    atomicAdd(&counters[COUNTER_HANDED_OFF], tally.w);
    atomicAdd(&counters[COUNTER_NEAR_FIELD_TEXELS], near_texels);
    atomicAdd(&counters[COUNTER_NEAR_FIELD_BLOCKED], near_blocked);
    let bucket = min((screen_words + world_words) / COUNTER_BUCKET_WORDS, COUNTER_BUCKETS - 1u);
    atomicAdd(&counters[COUNTER_TOTALS + bucket], 1u);
}

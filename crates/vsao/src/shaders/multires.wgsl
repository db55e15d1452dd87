// Multiresolution VSAO (§7): curvature and depth-discontinuity metrics, their mip chain in one
// buffer, refinement, and the coarse-to-fine upsampling and final gather.
// Reads: G-buffer. Writes: the multiresolution buffer; the final visibility (gather).

@group(0) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(0) var depth_vs_tex: texture_2d<f32>;
@group(1) @binding(1) var normal_vs_tex: texture_2d<f32>;
@group(1) @binding(2) var visibility_out: VisibilityStorage;
@group(2) @binding(0) var<uniform> level: Level;
@group(2) @binding(1) var<storage, read_write> multires: array<vec4f>;
// Per level, the marked texels' indices (at the level's offset), the list's length, and the
// indirect dispatch [x, y, z] of the level's occlusion pass.
@group(2) @binding(2) var<storage, read_write> worklist: array<u32>;
@group(2) @binding(3) var<storage, read_write> counts: array<atomic<u32>>;
@group(2) @binding(4) var<storage, read_write> dispatch: array<u32>;
// The denoiser's tiles (denoise.rs, "Smooth tiles"), [count, flags[n], list[n]] for the image's
// n tiles: the finest upsampling flags those within `level.denoise_reach` pixels of a texel
// computed at level 0 and lists each once, after the host clears them; prepare_denoise turns the
// list's length into the denoiser's indirect dispatch [x, y, z].
@group(2) @binding(5) var<storage, read_write> denoise_tiles: array<atomic<u32>>;
@group(2) @binding(6) var<storage, read_write> denoise_dispatch: array<u32>;

// AO of a texel not yet computed or upsampled: out of [0, 1], so that reading one by mistake
// shows in the result (the tests check that none does).
const NOT_COMPUTED: f32 = -1.0;
// What counts as one surface, shared with the host (shader/shared.rs, which gives the reasons):
// SAME_SURFACE_RELATIVE, the largest relative depth jump between neighbours (curvature is not
// taken across a larger one; the discontinuity metric reports it instead), and, with
// `surface_aware`, SAME_SURFACE_COS, the cosine of the largest angle between their normals.

// §7.1. Concave curvature after Kim et al. 2008 from a pixel and its 4 neighbours: along each
// neighbour offset, κ = (n_q − n)·(p_q − p) / |p_q − p|², positive where the normals spread
// (convex), negative where they converge (concave). Only concave curvature is kept, scaled by the
// AO radius to be unitless. The degenerate cases the paper names are clamped: a flat surface gives
// κ = 0, and at right angles (n·n_q = 0), where κ swings between large values of either sign,
// the result is clamped to [0, 1].
// Nichols & Wyman 2009: the depth discontinuity is the largest relative depth jump to a
// neighbour; a neighbour on the background counts as 1, and so, with `surface_aware`, does one
// across a normal edge, convex or concave: there the upsampling could only blend two surfaces.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn metrics(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= frame.size_px) {
        return;
    }
    let px = vec2i(id.xy);
    let i = texel_index(level.offset, level.size, id.xy);
    let depth = textureLoad(depth_vs_tex, px, 0).r;
    if depth <= 0.0 {
        multires[i] = vec4f(0.0, 0.0, NOT_COMPUTED, 0.0);
        return;
    }
    let p = position_vs_from_px(frame, vec2f(px) + 0.5, depth);
    let n = normalize(textureLoad(normal_vs_tex, px, 0).xyz);
    var concave = 0.0;
    var jump = 0.0;
    let offsets = array<vec2i, 4>(vec2i(1, 0), vec2i(-1, 0), vec2i(0, 1), vec2i(0, -1));
    for (var k = 0; k < 4; k++) {
        let q = px + offsets[k];
        if any(q < vec2i(0)) || any(q >= vec2i(frame.size_px)) {
            continue;
        }
        let dq = textureLoad(depth_vs_tex, q, 0).r;
        if dq <= 0.0 {
            jump = 1.0;
            continue;
        }
        let rel = abs(dq - depth) / min(dq, depth);
        jump = max(jump, rel);
        if rel > SAME_SURFACE_RELATIVE {
            continue;
        }
        let pq = position_vs_from_px(frame, vec2f(q) + 0.5, dq);
        let nq = normalize(textureLoad(normal_vs_tex, q, 0).xyz);
        // Across a normal edge the upsampling would blend two surfaces' AO: refine there too.
        if level.surface_aware != 0u && dot(n, nq) < SAME_SURFACE_COS {
            jump = 1.0;
        }
        let dp = pq - p;
        let kappa = dot(nq - n, dp) / max(dot(dp, dp), 1e-20);
        concave = max(concave, clamp(-kappa * frame.radius, 0.0, 1.0));
    }
    multires[i] = vec4f(concave, min(jump, 1.0), NOT_COMPUTED, f32(COVERED));
}

// The mip chain (Fig. 4): a texel of level l holds the maxima of its four children at l − 1, and
// is covered if any child is.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn reduce(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= level.size) {
        return;
    }
    var m = vec2f(0.0);
    var covered = 0u;
    for (var k = 0u; k < 4u; k++) {
        let c = id.xy * 2u + vec2u(k & 1u, k >> 1u);
        if any(c >= level.child_size) {
            continue;
        }
        let t = multires[texel_index(level.child_offset, level.child_size, c)];
        m = max(m, t.xy);
        covered |= texel_flags(t) & COVERED;
    }
    multires[texel_index(level.offset, level.size, id.xy)] = vec4f(m, NOT_COMPUTED, f32(covered));
}

fn needs_refinement(t: vec4f) -> bool {
    return t.x > level.curvature_threshold || t.y > level.depth_threshold;
}

// §7.2. The paper sets stencil bits; here a flag per texel. A texel is valid at level l when it
// is smooth enough there (level 0 always is); it is marked, and its AO computed at l, when it is
// valid at l but its parent is not valid at l + 1 (or l is the coarsest level). Metrics are
// max-pooled, so a texel that is smooth at l has smooth descendants: every covered pixel ends up
// under exactly one marked texel.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn refine(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= level.size) {
        return;
    }
    let i = texel_index(level.offset, level.size, id.xy);
    let t = multires[i];
    var flags = texel_flags(t) & COVERED;
    // Texels in the guard band beyond the active pixels are neither valid nor marked: no AO is
    // computed or upsampled there. A parent's footprint holds its children's, so a computed
    // texel's parent is computed too, and the texels the image needs are as without the band.
    if flags != 0u && is_active_texel(frame, id.xy, level.level) && (level.level == 0u || !needs_refinement(t)) {
        flags |= VALID;
        var parent_smooth = false;
        if level.level + 1u < level.levels {
            let pt = id.xy / 2u;
            parent_smooth = !needs_refinement(multires[texel_index(level.parent_offset, level.parent_size, pt)]);
        }
        if !parent_smooth {
            flags |= MARKED;
            // Compaction: the occlusion pass runs over this list, so its threads are all busy
            // instead of most exiting at once beside a few that work.
            let slot = atomicAdd(&counts[level.level], 1u);
            worklist[level.offset + slot] = texel_index(0u, level.size, id.xy);
        }
    }
    multires[i].w = f32(flags);
}

// Pull, level 1 up to L−1, after the occlusion and before the upsampling: a texel that needs
// refinement (covered, not valid) has no AO of its own; it takes the mean of its covered
// children's, each computed (marked) or itself pulled. Under a texel that is not valid every
// covered child is marked or not valid, so at level 1 every child is computed. The upsampling
// then blends these texels too, so that a texel beside a refined band is not upsampled from the
// parents on its far side alone.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn pull(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= level.size) {
        return;
    }
    let i = texel_index(level.offset, level.size, id.xy);
    let flags = texel_flags(multires[i]);
    if (flags & COVERED) == 0u || (flags & VALID) != 0u {
        return;
    }
    var sum = 0.0;
    var n = 0.0;
    let here = representative_sample(id.xy, level.level);
    for (var k = 0u; k < 4u; k++) {
        let c = id.xy * 2u + vec2u(k & 1u, k >> 1u);
        if any(c >= level.child_size) {
            continue;
        }
        let t = multires[texel_index(level.child_offset, level.child_size, c)];
        if (texel_flags(t) & COVERED) != 0u && t.z >= 0.0 {
            var w = 1.0;
            if here.covered {
                w = surface_weight(here, representative_sample(c, level.level - 1u));
            }
            sum += w * t.z;
            n += w;
        }
    }
    if n > 0.0 {
        multires[i].z = sum / n;
    }
}

// Turns each level's list length into its occlusion dispatch size (occlusion_split threads a
// texel, occlusion.wgsl's SPLIT): rows of
// at most max_groups workgroups, so that no dimension exceeds the device's limit (a 2048² image
// with a 10% guard band and one level lists 6 million texels, 94 000 workgroups of 64).
@compute @workgroup_size(MAX_LEVELS)
fn prepare_dispatch(@builtin(local_invocation_index) l: u32) {
    let count = atomicLoad(&counts[l]);
    let rows = dispatch_rows((count * level.occlusion_split + LIST_WORKGROUP - 1u) / LIST_WORKGROUP);
    dispatch[3u * l] = rows.x;
    dispatch[3u * l + 1u] = rows.y;
    dispatch[3u * l + 2u] = rows.z;
}

// An indirect dispatch of `groups` workgroups as rows of at most level.max_groups: [x, y, 1].
// The passes it dispatches find their entry as group.y · x + group.x and skip those past the end.
fn dispatch_rows(groups: u32) -> vec3u {
    let x = min(groups, level.max_groups);
    return vec3u(x, select(1u, (groups + x - 1u) / x, x > 0u), 1u);
}

// Upsampling (Nichols et al. 2010), level L−2 down to 0. A texel valid here but not marked takes
// its AO from the level above, bilinearly over the four nearest parent texels, skipping those not
// valid there (whose AO is undefined), and renormalising the weights. A marked texel keeps the AO
// computed for it, blended with the same valid parents at COARSE_BLEND of their weights: "the
// result of a coarse layer is also integrated into the next finer layer, producing a smooth
// transition between layers" (§7.2). Every texel's AO stands at its representative pixel
// (common.wgsl), so the bilinear weights are taken between those pixels' centres.
// With `surface_aware`, the weights are bilateral: a parent whose representative pixel is not on
// this texel's surface (off its tangent plane, or with a normal turned away) counts
// OTHER_SURFACE_WEIGHT times its bilinear weight, so that a face's AO does not bleed into the
// next face in blocks the size of the parent texels where a coarse texel reaches across an edge.
// The host sets COARSE_BLEND and SURFACE_AWARE only to change them (multires.rs, set_upsampling).
override COARSE_BLEND: f32 = DEFAULT_COARSE_BLEND;
override SURFACE_AWARE: bool = true;
// OTHER_SURFACE_WEIGHT (shared with the host, shader/shared.rs) is small rather than 0, so that a
// texel whose parents are all on other surfaces still takes their bilinear blend, as without the
// bilateral weights.

// The representative pixel of texel `t` of level `l`: its view-space position and normal, and
// whether it is covered.
struct Sample {
    p: vec3f,
    n: vec3f,
    covered: bool,
}

fn representative_sample(t: vec2u, l: u32) -> Sample {
    let px = representative_px(t, l, frame.size_px);
    let depth = textureLoad(depth_vs_tex, px, 0).r;
    if depth <= 0.0 {
        return Sample(vec3f(0.0), vec3f(0.0), false);
    }
    let p = position_vs_from_px(frame, vec2f(px) + 0.5, depth);
    return Sample(p, normalize(textureLoad(normal_vs_tex, px, 0).xyz), true);
}

// The bilateral factor of parent sample `q` for the covered texel sample `s`: 1 on the same
// surface, OTHER_SURFACE_WEIGHT otherwise. (A texel whose own representative pixel is background,
// a coarse texel only partly covered, has no surface to compare with and takes every parent.)
fn surface_weight(s: Sample, q: Sample) -> f32 {
    let same = q.covered && abs(dot(q.p - s.p, s.n)) <= SAME_SURFACE_RELATIVE * -s.p.z && dot(q.n, s.n) >= SAME_SURFACE_COS;
    return select(OTHER_SURFACE_WEIGHT, 1.0, same);
}

// Flags and lists the denoiser's tiles that hold a pixel within `level.denoise_reach` of pixel
// `px` (at most 2 × 2 tiles: the reach is below a tile); the first to flag a tile lists it.
fn flag_denoise_tiles(px: vec2u) {
    let reach = vec2i(i32(level.denoise_reach));
    let tiles = (vec2i(level.size) + i32(DENOISE_TILE) - 1) / i32(DENOISE_TILE);
    let n = u32(tiles.x * tiles.y);
    let lo = clamp((vec2i(px) - reach) / i32(DENOISE_TILE), vec2i(0), tiles - 1);
    let hi = clamp((vec2i(px) + reach) / i32(DENOISE_TILE), vec2i(0), tiles - 1);
    for (var y = lo.y; y <= hi.y; y++) {
        for (var x = lo.x; x <= hi.x; x++) {
            let tile = u32(y * tiles.x + x);
            if atomicExchange(&denoise_tiles[1u + tile], 1u) == 0u {
                let slot = atomicAdd(&denoise_tiles[0], 1u);
                atomicStore(&denoise_tiles[1u + n + slot], tile);
            }
        }
    }
}

// The denoiser's indirect dispatch over the listed tiles, a workgroup a tile.
@compute @workgroup_size(1)
fn prepare_denoise() {
    let rows = dispatch_rows(atomicLoad(&denoise_tiles[0]));
    denoise_dispatch[0] = rows.x;
    denoise_dispatch[1] = rows.y;
    denoise_dispatch[2] = rows.z;
}

@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn upsample(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= level.size) {
        return;
    }
    let i = texel_index(level.offset, level.size, id.xy);
    let t = multires[i];
    let flags = texel_flags(t);
    if (flags & VALID) == 0u {
        // At level 0 only the background is not valid (refine); its visibility is 1, as gather's.
        if level.level == 0u {
            textureStore(visibility_out, id.xy, vec4f(1.0));
        }
        return;
    }
    let marked = (flags & MARKED) != 0u;
    if level.level == 0u && marked {
        flag_denoise_tiles(id.xy);
    }
    // This texel's representative pixel centre, in the parent level's texel coordinates: parent q
    // stands at pixel q·2^(l+1) + 2^l + 0.5.
    let cell = f32(1u << level.level);
    let centre_px = vec2f(id.xy * (1u << level.level) + vec2u((1u << level.level) >> 1u)) + 0.5;
    let pos = (centre_px - cell - 0.5) / (2.0 * cell);
    let base = vec2i(floor(pos));
    let f = pos - vec2f(base);
    var here = Sample(vec3f(0.0), vec3f(0.0), false);
    if SURFACE_AWARE {
        here = representative_sample(id.xy, level.level);
    }
    var sum = 0.0;
    var weight = 0.0;
    for (var k = 0; k < 4; k++) {
        let o = vec2i(k & 1, k >> 1);
        let q = vec2u(clamp(base + o, vec2i(0), vec2i(level.parent_size) - 1));
        let pt = multires[texel_index(level.parent_offset, level.parent_size, q)];
        // With SURFACE_AWARE a parent that is not valid holds its children's mean (pull), which an
        // unmarked texel takes too: beside a refined band its parents across the band are such.
        if (texel_flags(pt) & VALID) == 0u && !(SURFACE_AWARE && !marked && pt.z >= 0.0) {
            continue;
        }
        let bilinear = select(1.0 - f.x, f.x, o.x == 1) * select(1.0 - f.y, f.y, o.y == 1);
        var w = bilinear;
        if here.covered {
            w *= surface_weight(here, representative_sample(q, level.level + 1u));
        }
        sum += w * pt.z;
        weight += w;
    }
    var ao = 0.0;
    if marked {
        ao = (t.z + COARSE_BLEND * sum) / (1.0 + COARSE_BLEND * weight);
    } else if weight > 0.0 {
        ao = sum / weight;
    } else {
        // All four weights were zero or invalid: the parent itself is valid (this texel is not
        // marked, so its parent is smooth) and holds the value.
        let pt = id.xy / 2u;
        ao = multires[texel_index(level.parent_offset, level.parent_size, pt)].z;
    }
    // Only the AO changes: a store of the one component.
    multires[i].z = ao;
    // The finest level is also the image: the gather's work, without its pass over the buffer.
    if level.level == 0u {
        textureStore(visibility_out, id.xy, vec4f(ao));
    }
}

// Final gather: level 0 of the multiresolution buffer becomes the visibility image. Only with one
// level, where no upsampling runs; with more, the finest upsampling writes the image.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn gather(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= frame.size_px) {
        return;
    }
    let t = multires[texel_index(level.offset, level.size, id.xy)];
    textureStore(visibility_out, id.xy, vec4f(select(1.0, t.z, (texel_flags(t) & COVERED) != 0u)));
}

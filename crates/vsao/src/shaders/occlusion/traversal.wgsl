// The occlusion pass's exact traversal of one direction through the screen's voxels, coarse to
// fine over the column pyramid (occlusion.wgsl holds the bindings and the entry points).

// MAX_TRAVERSAL_CELLS (shared with the host, shader/shared.rs): most cells one traversal visits.
// Cells are found by flooring the segment's position pushed this far (pixels) along its
// direction, so that a position on a cell boundary lies in the cell being entered. Segments
// passing within this distance of a pixel corner are the traversal's only ties.
const BOUNDARY_NUDGE_PX: f32 = 1e-3;

// The bits of word `w` that are bins in [b0, b1].
fn range_mask(w: u32, b0: u32, b1: u32) -> u32 {
    let lo = w * 32u;
    var m = 0xffffffffu;
    if b0 > lo {
        m = m << (b0 - lo);
    }
    if b1 < lo + 31u {
        m = m & (0xffffffffu >> (lo + 31u - b1));
    }
    return m;
}

// Word offset of pyramid level l ≥ 1 in its buffer, by selects: an index into the uniform array
// that differs between invocations is a per-invocation memory read on lavapipe.
fn pyramid_offset(l: u32) -> u32 {
    let o = frame.pyramid_offsets;
    var r = o[0].x;
    r = select(r, o[0].y, l == 2u);
    r = select(r, o[0].z, l == 3u);
    r = select(r, o[0].w, l == 4u);
    r = select(r, o[1].x, l == 5u);
    r = select(r, o[1].y, l == 6u);
    r = select(r, o[1].z, l == 7u);
    return select(r, o[1].w, l == 8u);
}

// The first occupied bin of column `c` (level `l`; level 0 is the grid itself) in [b0, b1],
// nearest first when `ascending`, else farthest first; -1 if none. In the tiled layout word w of a
// column lies w planes after its word 0, so the column's address is found once. The loop breaks
// rather than returns from its body, and tests its end at the bottom (most ranges are one word),
// which lavapipe runs faster (docs/performance.md, "What was removed").
fn first_occupied(l: u32, c: vec2u, b0: u32, b1: u32, ascending: bool) -> i32 {
    let w0 = b0 / 32u;
    let w1 = b1 / 32u;
    let size = pyramid_size(frame, l);
    let base = tiled_index(size, c, 0u);
    let plane = tiled_index(size, vec2u(0u), 1u);
    let offset = select(pyramid_offset(l), 0u, l == 0u);
    var found = -1;
    var k = 0u;
    loop {
        let w = select(w1 - k, w0 + k, ascending);
        var word: u32;
        if COUNTERS {
            screen_words += 1u;
        }
        if PYRAMID_IN_GRID || l > 0u {
            // With the pyramid in the grid's buffer, every level, the grid included (at offset
            // 0), is read through one binding.
            word = pyramid_word(offset + base + w * plane);
        } else if SLABS == 1u {
            word = slab0[base + w * plane];
        } else {
            word = voxel_word(c, w);
        }
        let bits = word & range_mask(w, b0, b1);
        if bits != 0u {
            found = i32(w * 32u + select(firstLeadingBit(bits), firstTrailingBit(bits), ascending));
            break;
        }
        k++;
        if k > w1 - w0 {
            break;
        }
    }
    return found;
}

// The tangent plane through a shaded point `p` with normal `n`, as the shaded point's traversals
// use it: (A, B, C, h) with g(c) = A·c.x + B·c.y + C = n·r(c) for the centre ray r(c) of column c
// at depth 1, and h = n·p. Set up once per pixel, so that each cell costs a multiply-add.
fn tangent_plane(p: vec3f, n: vec3f) -> vec4f {
    let size = vec2f(frame.size_px);
    let t = frame.tan_half_fov;
    // r(c) = ((2(c.x + ½)/W − 1)·t.x, (1 − 2(c.y + ½)/H)·t.y, −1), as position_vs_from_px.
    let a = 2.0 * n.x * t.x / size.x;
    let b = -2.0 * n.y * t.y / size.y;
    let c = n.x * t.x * (1.0 / size.x - 1.0) + n.y * t.y * (1.0 - 1.0 / size.y) - n.z;
    return vec4f(a, b, c, dot(p, n));
}

// The bins of column `c` that may occlude the shaded point whose tangent plane is `plane`, as
// [lo, hi] (empty when lo > hi): those whose centres lie above the plane by more than
// SELF_MARGIN_BINS (shared with the host, shader/shared.rs, which gives its measure), in depth
// along the column's centre ray. Voxel centres on that ray are r·z, so (r·z − p)·n = g·z − h > 0
// is linear in z: one interval of bins. This is the rule that keeps the surface's own solid from
// occluding it (docs/estimator.md).
fn bins_above_plane(c: vec2f, plane: vec4f) -> vec2i {
    let g = plane.x * c.x + plane.y * c.y + plane.z;
    let h = plane.w;
    let all = vec2i(0, i32(frame.bins) - 1);
    if g == 0.0 {
        return select(vec2i(1, 0), all, h < 0.0);
    }
    // Bin k's centre is at depth bin_near + (k + 0.5)·Δ; the plane meets the ray at depth h/g.
    let x = (h / g - frame.bin_near) / bin_size(frame) - 0.5;
    let xc = clamp(x, -2.0, f32(frame.bins) + 1.0);
    if g < 0.0 {
        return vec2i(0, i32(ceil(xc - SELF_MARGIN_BINS)) - 1);   // in front of the plane: k < x − margin
    }
    return vec2i(i32(floor(xc + SELF_MARGIN_BINS)) + 1, i32(frame.bins) - 1);   // behind it: k > x + margin
}

// WORLD_HIT (shared with the host, shader/shared.rs): trace_step's z for a direction that a world
// voxel blocked; a screen voxel's is its bin, ≥ 0, and nothing's is -1.
// A voxel a traversal stopped at: its pixel and bin; bin < 0 when the segment met nothing
// (WORLD_HIT: a world voxel, whose index is in px.x).
struct Hit {
    px: vec2u,
    bin: i32,
    // Cells visited, for the test entry's statistics.
    cells: u32,
}

// Exact traversal of the segment from `p` (on the surface) to `p + dir·R` through the voxel
// grid, coarse to fine over the column pyramid as a Hi-Z trace does.
//
// In screen space the segment is a line from s0 to s0 + d; at screen parameter σ its view depth
// is 1 / mix(1/z0, 1/z1, σ) (perspective-correct interpolation), monotonic in σ. In each cell the
// segment crosses, the bins between its entry and exit depths are tested against the cell's
// column: an empty range skips the cell and steps one level coarser; a set bit at level l > 0
// steps one level finer without moving; at level 0 it is a hit, after removing the bins of the
// surface's own solid. The segment is cut where it leaves the screen (nothing is known there) and
// at the bin range's near end (nothing is voxelized in front of it).
//
// The traversal is a state and a step, so that a pixel's directions run in one loop that starts
// the next direction as soon as one ends (occlusion_at): neighbouring invocations, which run in
// lockstep, then wait on the longest sum of their directions' cells, not on the longest cell
// count of each direction in turn (Aila & Laine 2009, "while-while" traversal).
//
// The state holds only what differs between directions (the origin's screen point and inverse
// depth are the pixel's, in Origin), and nothing that follows from the rest. A direction that
// leaves the screen's voxels without a hit is marked `handoff`; its part in the world grid is a
// WorldTrace, run after the pixel's screen traversals (occlusion_at).
struct Trace {
    // How far along the direction the screen's voxels reach (known_length), scene units.
    known: f32,
    // The screen's part ended without a hit short of R with a world grid to continue in.
    handoff: bool,
    d: vec2f,
    // σ per pixel along each axis (0 on an axis the segment does not move along).
    inv_d: vec2f,
    // 1/z1 − 1/z0: negative when the segment goes away from the camera.
    dk: f32,
    sigma: f32,
    z_sigma: f32,
    level: u32,
    cells: u32,
    done: bool,
}

// What the traversals of one shaded point share, found once per pixel: its position, screen
// point and inverse depth; in world-grid coordinates, its position and tangent plane (unit
// normal, and the normal's dot product with the position).
struct Origin {
    p: vec3f,
    s0: vec2f,
    k0: f32,
    grid_p: vec3f,
    grid_n: vec3f,
    grid_h: f32,
}

fn trace_origin(p: vec3f, n: vec3f) -> Origin {
    let m = frame.grid_from_view;
    let gp = (m * vec4f(p, 1.0)).xyz;
    let gn = normalize((m * vec4f(n, 0.0)).xyz);
    return Origin(p, px_from_position_vs(frame, p).xy, 1.0 / -p.z, gp, gn, dot(gn, gp));
}

// How far from p along `dir` the screen's voxels hold the scene, at most R: to where the ray
// leaves the guard-banded frustum (its side planes ±x = tan·depth, ±y likewise) or the bins'
// depths. That region is convex and holds p, so the segment is inside it up to this length and
// outside after.
fn known_length(p: vec3f, dir: vec3f) -> f32 {
    var t = frame.radius;
    let depth_rate = -dir.z;
    if depth_rate < 0.0 {
        t = min(t, (frame.bin_near + p.z) / depth_rate);
    } else if depth_rate > 0.0 {
        t = min(t, (frame.bin_far + p.z) / depth_rate);
    }
    // Inside where ±x + tan·z ≤ 0 (z = −depth): each plane's value at p and its rate along dir.
    let tf = vec4f(frame.tan_half_fov.xx, frame.tan_half_fov.yy);
    let f0 = vec4f(p.x, -p.x, p.y, -p.y) + tf * p.z;
    let rate = vec4f(dir.x, -dir.x, dir.y, -dir.y) + tf * dir.z;
    let exits = select(vec4f(frame.radius), -f0 / rate, rate > vec4f(0.0));
    t = min(t, min(min(exits.x, exits.y), min(exits.z, exits.w)));
    return max(t, 0.0);
}

fn trace_begin(o: Origin, dir: vec3f) -> Trace {
    var t: Trace;
    let p = o.p;
    var q = p + dir * frame.radius;
    let z0 = -p.z;
    var z1 = -q.z;
    t.done = false;
    if z1 < frame.bin_near {
        if z0 <= frame.bin_near {
            t.done = true;
            z1 = z0;
        } else {
            q = p + dir * (frame.radius * (z0 - frame.bin_near) / (z0 - z1));
            z1 = frame.bin_near;
        }
    }
    t.known = known_length(p, dir);
    t.handoff = false;
    t.d = px_from_position_vs(frame, q).xy - o.s0;
    t.inv_d = select(vec2f(0.0), 1.0 / t.d, t.d != vec2f(0.0));
    t.dk = 1.0 / z1 - o.k0;
    t.sigma = 0.0;
    t.z_sigma = z0;
    t.level = 0u;
    t.cells = 0u;
    return t;
}

// As trace_begin for direction `i` of the invocation's part of the sequence, but one already known blocked counts
// so and its trace is over before it starts: a direction below the facet `ng` (the triangle's
// plane), which enters the surface, and one the near field found blocked.
fn trace_begin_above(o: Origin, dir: vec3f, ng: vec3f, i: u32, occlusion: ptr<function, f32>) -> Trace {
    var t = trace_begin(o, dir);
    let near = NEAR_FIELD && (near_bits[i / 32u] & (1u << (i % 32u))) != 0u;
    if dot(dir, ng) < 0.0 || near {
        t.done = true;
        // Known to R: trace_step then leaves nothing for the world grid to continue.
        t.known = frame.radius;
        *occlusion += 1.0;
    }
    return t;
}

// Visits one cell. Returns the voxel (x, y, bin) hit, with bin = -1 if none; sets `done` when the
// screen's part is over (a hit, or the segment's end, the screen's edge or MAX_TRAVERSAL_CELLS),
// and `handoff` when it ended without a hit where a world grid holds the rest of the segment.
fn trace_step(t: ptr<function, Trace>, o: Origin, plane: vec4f) -> vec3i {
    let none = vec3i(0, 0, -1);
    let pos = o.s0 + (*t).d * (*t).sigma + sign((*t).d) * BOUNDARY_NUDGE_PX;
    if (*t).done || (*t).sigma >= 1.0 || (*t).cells >= MAX_TRAVERSAL_CELLS
        || any(pos < vec2f(0.0)) || any(pos >= vec2f(frame.size_px)) {
        (*t).done = true;
        (*t).handoff = frame.world_dims.w != 0u && (*t).known < frame.radius;
        return none;
    }
    (*t).cells += 1u;
    let level = (*t).level;
    let cell_px = f32(1u << level);
    let cell = floor(pos * (1.0 / cell_px));
    // The screen parameter where the segment leaves the cell.
    let far_edge = (cell + select(vec2f(0.0), vec2f(1.0), (*t).d > vec2f(0.0))) * cell_px;
    let te = select(vec2f(2.0), (far_edge - o.s0) * (*t).inv_d, (*t).d != vec2f(0.0));
    let exit = max(min(1.0, min(te.x, te.y)), (*t).sigma);
    let z_exit = 1.0 / (o.k0 + (*t).dk * exit);
    let bins_per_depth = 1.0 / bin_size(frame);
    var za = (*t).z_sigma;
    var zb = z_exit;
    var s_in = (*t).sigma;
    var s_out = exit;
    // The bins that may occlude: all of them, or at level 0 those above the tangent plane.
    var keep = vec2i(0, i32(frame.bins) - 1);
    if level == 0u {
        // A pixel's voxels are met within its footprint, VOXEL_FOOTPRINT_PX about its centre
        // (shader/shared.rs): the segment's part there, at its depths there. The coarser cells
        // take the whole square, so their skipping stays exact.
        let half = 0.5 * VOXEL_FOOTPRINT_PX;
        let centre = cell + 0.5;
        let toward = select(vec2f(-half), vec2f(half), (*t).d > vec2f(0.0));
        let moving = (*t).d != vec2f(0.0);
        let enter = select(vec2f(-1.0), (centre - toward - o.s0) * (*t).inv_d, moving);
        let leave = select(vec2f(2.0), (centre + toward - o.s0) * (*t).inv_d, moving);
        s_in = max((*t).sigma, max(enter.x, enter.y));
        s_out = min(exit, min(leave.x, leave.y));
        let outside = s_in > s_out || any(!moving & (abs(o.s0 - centre) > vec2f(half)));
        za = 1.0 / (o.k0 + (*t).dk * s_in);
        zb = 1.0 / (o.k0 + (*t).dk * s_out);
        keep = select(bins_above_plane(cell, plane), vec2i(0, -1), outside);
    }
    let b0 = max(i32(floor((min(za, zb) - frame.bin_near) * bins_per_depth)), max(keep.x, 0));
    let b1 = min(i32(floor((max(za, zb) - frame.bin_near) * bins_per_depth)), min(keep.y, i32(frame.bins) - 1));
    var found = -1;
    if b0 <= b1 {
        found = first_occupied(level, vec2u(cell), u32(b0), u32(b1), (*t).dk < 0.0);
    }
    if found >= 0 && level == 0u && passes_in_front_of_face(vec2u(cell), found, o, (*t).d, s_in, s_out, za, zb) {
        found = -1;
    }
    if found >= 0 {
        if level == 0u {
            (*t).done = true;
            return vec3i(vec2i(cell), found);
        }
        (*t).level = level - 1u;
    } else {
        (*t).sigma = exit;
        (*t).z_sigma = z_exit;
        (*t).level = min(level + 1u, frame.pyramid_levels);
    }
    return none;
}

// Whether the segment's part in pixel `cell`'s footprint, from screen parameter s_in at depth
// za to s_out at zb, passes in front of the face that pixel shows, where the voxel hit, `found`,
// is that face's own: the first bins of its column's solid. The column sets a bin where its
// centre ray is inside the solid, so its solid's front is flat across the pixel, at the depth the
// centre sees; the face itself is tilted, and stands behind that front over part of the pixel.
// The G-buffer holds the face's plane (its depth and geometric normal, turned towards the
// camera). A segment in front of that plane over its whole part in the footprint (both ends, a
// line against a plane) misses the face there.
fn passes_in_front_of_face(cell: vec2u, found: i32, o: Origin, d: vec2f, s_in: f32, s_out: f32, za: f32, zb: f32) -> bool {
    let depth = textureLoad(depth_vs_tex, cell, 0).r;
    if depth <= 0.0 {
        return false;
    }
    let front = i32(floor((depth - frame.bin_near) / bin_size(frame)));
    if found < front || found > front + 1 {
        return false;
    }
    let ng = textureLoad(geometric_normal_vs_tex, cell, 0).xyz;
    let face = position_vs_from_px(frame, vec2f(cell) + 0.5, depth);
    let a = position_vs_from_px(frame, o.s0 + d * s_in, za);
    let b = position_vs_from_px(frame, o.s0 + d * s_out, zb);
    return dot(a - face, ng) > 0.0 && dot(b - face, ng) > 0.0;
}

// One whole traversal (the test entry's): the screen's part, then the world grid's. Its cells
// count the world voxels visited too.
fn trace_exact(p: vec3f, n: vec3f, dir: vec3f) -> Hit {
    let origin = trace_origin(p, n);
    let plane = tangent_plane(p, n);
    var t = trace_begin(origin, dir);
    loop {
        let r = trace_step(&t, origin, plane);
        if r.z >= 0 {
            return Hit(vec2u(u32(r.x), u32(r.y)), r.z, t.cells);
        }
        if t.done {
            break;
        }
    }
    if !t.handoff {
        return Hit(vec2u(0u), -1, t.cells);
    }
    var w = world_begin(origin, dir, t.known);
    while !w.done {
        let r = world_step(&w, origin);
        if r.z == WORLD_HIT {
            return Hit(vec2u(u32(r.x), u32(r.y)), r.z, t.cells + w.steps);
        }
    }
    return Hit(vec2u(0u), -1, t.cells + w.steps);
}

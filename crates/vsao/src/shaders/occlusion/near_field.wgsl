// The near field (docs/estimator.md, "The near field"). The grid cannot tell an occluder within
// SELF_MARGIN_BINS of the shaded triangle's plane from the surface's own solid: a strap laid on a
// strap, a lens's rim, a step lower than a bin. The G-buffer holds those surfaces' depths exactly,
// so each direction is first tested against them over the first NEAR_FIELD_PX pixels of its path
// on screen, as a screen-space method tests it: the direction is blocked where it passes behind a
// neighbouring pixel's surface (its triangle's plane, by NEAR_FIELD_EPSILON_BINS to
// NEAR_FIELD_THICKNESS_BINS in depth) that stands above the shaded triangle's plane. Beyond that,
// and for everything thicker, the voxels answer. The host sets NEAR_FIELD (occlusion.rs,
// Variant::constants) for the exact traversal only.
override NEAR_FIELD: bool = true;
const NEAR_FIELD_PX: u32 = 2u;
// How far behind a neighbour's surface (in depth) a direction counts as inside it: half a bin,
// within the margin where the voxels cannot answer. Farther behind, it may pass behind a thin part
// rather than through it, and the voxels decide; the thicker the assumed solid, the more such
// directions are blocked by mistake (docs/estimator.md, "The near field", measured 0.25 to 1 bin).
const NEAR_FIELD_THICKNESS_BINS: f32 = 0.5;
// Passing this close behind a neighbour's plane is the neighbour's own depth's rounding.
const NEAR_FIELD_EPSILON_BINS: f32 = 0.02;
// The directions of the invocation's part that the near field found blocked (bit k of word k / 32
// for the part's direction k).
var<private> near_bits: array<u32, HANDOFF_WORDS>;

fn near_field_blocked(o: Origin, dir: vec3f, ng: vec3f) -> bool {
    // The segment as the traversal takes it: screen point o.s0 + d·σ at inverse depth k0 + dk·σ.
    let t = trace_begin(o, dir);
    if t.done || all(t.d == vec2f(0.0)) {
        return false;
    }
    let bin = bin_size(frame);
    // The pixels the path enters, in turn, each tested where the path enters it: there the
    // direction is lowest over the pixel (it rises from the surface), and the neighbour's
    // surface is taken to reach its pixel's edge.
    var cell = floor(o.s0);
    let toward = select(vec2f(0.0), vec2f(1.0), t.d > vec2f(0.0));
    let step = vec2f(sign(t.d));
    for (var k = 1u; k <= NEAR_FIELD_PX; k++) {
        let te = select(vec2f(2.0), (cell + toward - o.s0) * t.inv_d, t.d != vec2f(0.0));
        let sigma = min(te.x, te.y);
        cell += select(vec2f(0.0, step.y), vec2f(step.x, 0.0), te.x <= te.y);
        let s = o.s0 + t.d * sigma;
        if sigma > 1.0 || any(cell < vec2f(0.0)) || any(cell >= vec2f(frame.size_px)) {
            break;
        }
        let c = vec2u(cell);
        let depth = textureLoad(depth_vs_tex, c, 0).r;
        if COUNTERS {
            near_texels += 1u;
        }
        if depth <= 0.0 {
            continue;
        }
        // Only a surface above the shaded triangle's plane occludes: a neighbour below it is the
        // far side of a convex edge, which the direction leaves behind.
        let pc = position_vs_from_px(frame, vec2f(c) + 0.5, depth);
        if dot(pc - o.p, ng) <= 0.0 {
            continue;
        }
        // The neighbour's triangle's plane, where the view ray through s meets it (depth ray·z).
        let nc = normalize(textureLoad(geometric_normal_vs_tex, c, 0).xyz);
        if COUNTERS {
            near_texels += 1u;
        }
        let ray = position_vs_from_px(frame, s, 1.0);
        let rn = dot(ray, nc);
        if rn == 0.0 {
            continue;
        }
        let behind = 1.0 / (o.k0 + t.dk * sigma) - dot(pc, nc) / rn;
        if behind > NEAR_FIELD_EPSILON_BINS * bin && behind < NEAR_FIELD_THICKNESS_BINS * bin {
            return true;
        }
    }
    return false;
}

// Marks in near_bits the directions of the invocation's part of the sequence that the near field
// finds blocked (bit k for direction first + k).
fn near_field(o: Origin, basis: mat3x3f, ng: vec3f, jitter: vec2f, part: Part) {
    var dirs = directions_begin(part, jitter);
    for (var k = 0u; k < part.count; k++) {
        let dir = basis * directions_next(&dirs, k);
        if dot(dir, ng) >= 0.0 && near_field_blocked(o, dir, ng) {
            near_bits[k / 32u] |= 1u << (k % 32u);
            if COUNTERS {
                near_blocked += 1u;
            }
        }
    }
}

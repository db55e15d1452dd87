// The VSAO occlusion pass (§4–§6) at full resolution.
// Reads: G-buffer (depth_vs, normal_vs), the voxel slabs. Writes: visibility (R32Float).
//
// Per pixel: `samples` cosine-weighted directions around the normal, each marched in `steps`
// steps at radii R·s/steps (§6). Each step point is projected to the screen; its pixel and view
// depth name a voxel. The nearest occupied voxel along a direction is the occluder and the
// farther steps are not looked at (§6). Its contribution is set by the estimator; see
// docs/estimator.md for the derivation.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(0) var<storage, read> slab0: array<u32>;
@group(1) @binding(1) var<storage, read> slab1: array<u32>;
@group(1) @binding(2) var<storage, read> slab2: array<u32>;
@group(1) @binding(3) var<storage, read> slab3: array<u32>;
@group(1) @binding(4) var<storage, read> slab4: array<u32>;
@group(1) @binding(5) var<storage, read> slab5: array<u32>;
@group(1) @binding(6) var<storage, read> slab6: array<u32>;
@group(1) @binding(7) var<storage, read> slab7: array<u32>;
@group(2) @binding(0) var depth_vs_tex: texture_2d<f32>;
@group(2) @binding(1) var normal_vs_tex: texture_2d<f32>;
@group(2) @binding(2) var visibility_out: texture_storage_2d<r32float, write>;

const WORKGROUP: u32 = 8u;
const ESTIMATOR_AREA: u32 = 0u;

fn voxel_word(px: vec2u, word: u32) -> u32 {
    let i = voxel_index(frame, px, word);
    switch voxel_slab(frame, word) {
        case 0u: { return slab0[i]; }
        case 1u: { return slab1[i]; }
        case 2u: { return slab2[i]; }
        case 3u: { return slab3[i]; }
        case 4u: { return slab4[i]; }
        case 5u: { return slab5[i]; }
        case 6u: { return slab6[i]; }
        case 7u: { return slab7[i]; }
        default: { return 0u; }
    }
}

fn voxel_occupied(px: vec2u, bin: u32) -> bool {
    return ((voxel_word(px, bin / 32u) >> (bin % 32u)) & 1u) != 0u;
}

// The area form (eq. 8) over one voxel's six faces, seen from p with normal n: the fraction of
// the voxel's projected solid angle that lies above the tangent plane, the AO integral's domain.
// 1 for a voxel small against its distance and wholly above the horizon; less for one that
// straddles it (the surface's own neighbourhood). The radius is not tested here: the step point
// lies within R by construction, and the voxel only witnesses that the ray entered solid before
// that point.
fn voxel_area_weight(p: vec3f, n: vec3f, px: vec2u, bin: u32) -> f32 {
    let dz = bin_size(frame);
    let d0 = frame.bin_near + f32(bin) * dz;
    let d1 = d0 + dz;
    let c = vec2f(px);
    // Corners: front (d0) then back (d1), each (x0,y0), (x1,y0), (x1,y1), (x0,y1).
    var k: array<vec3f, 8>;
    let q = array<vec2f, 4>(c, c + vec2f(1.0, 0.0), c + vec2f(1.0, 1.0), c + vec2f(0.0, 1.0));
    for (var i = 0u; i < 4u; i++) {
        k[i] = position_vs_from_px(frame, q[i], d0);
        k[i + 4u] = position_vs_from_px(frame, q[i], d1);
    }
    // Faces as corner indices wound outward: front, back, left, right, top, bottom.
    let faces = array<vec4u, 6>(vec4u(0u, 3u, 2u, 1u), vec4u(4u, 5u, 6u, 7u), vec4u(0u, 4u, 7u, 3u),
                                vec4u(1u, 2u, 6u, 5u), vec4u(0u, 1u, 5u, 4u), vec4u(3u, 7u, 6u, 2u));
    var inside = 0.0;
    var total = 0.0;
    for (var f = 0u; f < 6u; f++) {
        let idx = faces[f];
        let a = k[idx.x];
        let b = k[idx.y];
        let cc = k[idx.z];
        let d = k[idx.w];
        let n2 = cross(cc - a, d - b);        // |n2| = 2 · area, outward
        let centre = 0.25 * (a + b + cc + d);
        let to_face = centre - p;
        let r2 = max(dot(to_face, to_face), 1e-20);
        let psi = to_face * inverseSqrt(r2);
        // (N_y · −ψ) dA: the face's area projected towards p; only faces turned to p count.
        let facing = 0.5 * dot(n2, -psi);
        if facing <= 0.0 {
            continue;
        }
        // (N_x · ψ) (N_y · −ψ) dA / r², eq. 8's term for this face.
        let cos_x = dot(n, psi);
        let g = abs(cos_x) * facing / r2;
        total += g;
        if cos_x > 0.0 {
            inside += g;
        }
    }
    if total <= 0.0 {
        return 0.0;
    }
    return inside / total;
}

// Visibility at pixel `px` of the G-buffer, 1 on background: the per-pixel estimator that both
// vsao-full and every level of the multiresolution pipeline run.
fn visibility_at(px: vec2u) -> f32 {
    let depth = textureLoad(depth_vs_tex, px, 0).r;
    if depth <= 0.0 {
        return 1.0;
    }
    let p = position_vs_from_px(frame, vec2f(px) + 0.5, depth);
    let n = normalize(textureLoad(normal_vs_tex, px, 0).xyz);
    let basis = tangent_frame(n);
    let jitter = pixel_jitter(px, frame.seed);
    var occlusion = 0.0;
    for (var i = 0u; i < frame.samples; i++) {
        let dir = basis * cosine_direction(i, frame.samples, jitter);
        for (var s = 1u; s <= frame.steps; s++) {
            let q = p + dir * (frame.radius * f32(s) / f32(frame.steps));
            let q_px = px_from_position_vs(frame, q);
            if q_px.z <= 0.0 || any(q_px.xy < vec2f(0.0)) || any(q_px.xy >= vec2f(frame.size_px)) {
                continue;   // off screen: nothing is known there, so nothing occludes
            }
            let bin = bin_of_depth(frame, q_px.z);
            if bin < 0 {
                continue;
            }
            let vpx = vec2u(q_px.xy);
            if !voxel_occupied(vpx, u32(bin)) {
                continue;
            }
            // Occupancy is known at voxel centres only. A centre at or below the tangent plane
            // is the surface's own solid, not an occluder of the upper hemisphere.
            let centre = position_vs_from_px(frame, vec2f(vpx) + 0.5, frame.bin_near + (f32(bin) + 0.5) * bin_size(frame));
            if dot(centre - p, n) <= 0.0 {
                continue;
            }
            if frame.estimator == ESTIMATOR_AREA {
                occlusion += voxel_area_weight(p, n, vpx, u32(bin));
            } else {
                occlusion += 1.0;
            }
            break;   // the nearest occupied voxel wins (§6)
        }
    }
    return 1.0 - occlusion / f32(frame.samples);
}

@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn occlusion_full(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= frame.size_px) {
        return;
    }
    textureStore(visibility_out, id.xy, vec4f(visibility_at(id.xy)));
}

// Multiresolution (§7.2): AO only at the texels that refinement marked for this level, at the
// texel's representative pixel, one thread per entry of the level's list of marked texels.
@group(3) @binding(0) var<uniform> level: Level;
@group(3) @binding(1) var<storage, read_write> multires: array<vec4f>;
@group(3) @binding(2) var<storage, read_write> worklist: array<u32>;
@group(3) @binding(3) var<storage, read_write> counts: array<u32>;

@compute @workgroup_size(LIST_WORKGROUP)
fn occlusion_level(@builtin(global_invocation_id) id: vec3u) {
    if id.x >= counts[level.level] {
        return;
    }
    let local = worklist[level.offset + id.x];
    let t = vec2u(local % level.size.x, local / level.size.x);
    let i = level.offset + local;
    let texel = multires[i];
    multires[i] = vec4f(texel.xy, visibility_at(representative_px(t, level.level, frame.size_px)), texel.w);
}

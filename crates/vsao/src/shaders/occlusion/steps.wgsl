// The paper's point stepping (§6) and the area form of the estimator (eq. 8).

fn voxel_occupied(px: vec2u, bin: u32) -> bool {
    return ((voxel_word(px, bin / 32u) >> (bin % 32u)) & 1u) != 0u;
}

// The paper's point stepping (§6): the nearest occupied voxel among the `steps` step points.
fn trace_steps(p: vec3f, n: vec3f, dir: vec3f) -> Hit {
    var miss: Hit;
    miss.bin = -1;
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
        return Hit(vpx, bin, s);   // the nearest occupied voxel wins (§6)
    }
    return miss;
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
        // No face turns towards p: p lies inside the voxel, which then blocks the direction whole.
        return 1.0;
    }
    return inside / total;
}

// What a blocked direction whose first occupied voxel is (px, bin) adds to the occlusion.
fn occlusion_of(p: vec3f, n: vec3f, px: vec2u, bin: u32) -> f32 {
    if ESTIMATOR == ESTIMATOR_AREA {
        return voxel_area_weight(p, n, px, bin);
    }
    return 1.0;
}

// The screen-space baselines: G-buffer AO that sees only the first surface, to measure what the
// voxels add (docs/baselines.md). Same G-buffer, radius and output as the VSAO occlusion pass.
// Reads: G-buffer (depth_vs, normal_vs). Writes: visibility (R32Float, 1 on background).

@group(0) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(0) var depth_vs_tex: texture_2d<f32>;
@group(1) @binding(1) var normal_vs_tex: texture_2d<f32>;
@group(1) @binding(2) var visibility_out: VisibilityStorage;


// View depth at a pixel-space point, 0 off screen and on background (no surface known there).
fn depth_at(q_px: vec2f) -> f32 {
    if any(q_px < vec2f(0.0)) || any(q_px >= vec2f(frame.size_px)) {
        return 0.0;
    }
    return textureLoad(depth_vs_tex, vec2u(q_px), 0).r;
}

// The view depth of the pixel a thread shades, or 0 where there is nothing to shade: outside the
// image, or on background, whose visibility (1) it writes.
fn shaded_depth(px: vec2u) -> f32 {
    if any(px >= frame.size_px) || !is_active(frame, px) {
        return 0.0;
    }
    let depth = textureLoad(depth_vs_tex, px, 0).r;
    if depth <= 0.0 {
        textureStore(visibility_out, px, vec4f(1.0));
    }
    return depth;
}

// ---- SSAO: normal-oriented hemisphere, with a range check ----
//
// Exactly the sample set of the VSAO occlusion pass (the same cosine-weighted directions, the same
// per-pixel rotation and the same steps at R·s/steps), so that the two differ only in the test of
// a step point. SSAO's test: the point is occluded when the depth buffer's surface at its pixel lies
// in front of it, by more than a bias. The depth buffer holds no thickness, so everything behind the
// first surface counts as solid; the range check drops occluders whose surface lies more than R in
// depth from the shaded point (Chapman's `abs(origin.z - sampleDepth) < radius`): they cannot be
// within R of it, and counting them is the classic dark halo around a silhouette.

// Depth bias as a fraction of R: a step point counts as hidden only this far behind the buffer's
// surface, so that a tessellated or pixel-quantized surface does not occlude itself.
const SSAO_BIAS: f32 = 0.02;

@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn ssao(@builtin(global_invocation_id) id: vec3u) {
    let px = id.xy;
    let depth = shaded_depth(px);
    if depth <= 0.0 {
        return;
    }
    let p = position_vs_from_px(frame, vec2f(px) + 0.5, depth);
    let n = normalize(textureLoad(normal_vs_tex, px, 0).xyz);
    let basis = tangent_frame(n);
    let jitter = pixel_jitter(px, frame.seed);
    var occluded = 0u;
    for (var i = 0u; i < frame.samples; i++) {
        let dir = basis * cosine_direction(i, frame.samples, jitter);
        for (var s = 1u; s <= frame.steps; s++) {
            let q = p + dir * (frame.radius * f32(s) / f32(frame.steps));
            let q_px = px_from_position_vs(frame, q);
            let surface = depth_at(q_px.xy);
            if q_px.z <= 0.0 || surface <= 0.0 {
                continue;
            }
            let hidden = q_px.z > surface + SSAO_BIAS * frame.radius;
            let in_range = abs(depth - surface) < frame.radius;
            if hidden && in_range {
                occluded += 1u;
                break;   // the nearest occluded step decides the direction, as in VSAO
            }
        }
    }
    textureStore(visibility_out, px, vec4f(1.0 - f32(occluded) / f32(frame.samples)));
}

// ---- GTAO: horizon-based, after Jimenez et al. 2016, as Intel's XeGTAO computes it ----
//
// Per slice (a plane through the view vector at a screen-space angle), the largest horizon angle
// on each side is searched in screen space, then the cosine-weighted visibility of the arc between
// the two horizons is integrated in closed form against the normal projected into the slice. The
// constants are XeGTAO's defaults (XeGTAO.h, "High" quality preset); the effect radius is vsao's R.

// Pipeline-overridable so that tests can run the same code in its limit of many slices and steps
// without XeGTAO's heuristics. The host sets them all from `GtaoConstants` (screen_space.rs); the
// defaults, GTAO_DEFAULT_*, are `GtaoConstants::default()`, XeGTAO's defaults (shader/shared.rs).
override GTAO_SLICES: u32 = GTAO_DEFAULT_SLICES;
// Steps per side of each slice.
override GTAO_STEPS: u32 = GTAO_DEFAULT_STEPS;
override GTAO_RADIUS_MULTIPLIER: f32 = GTAO_DEFAULT_RADIUS_MULTIPLIER;
override GTAO_FALLOFF_RANGE: f32 = GTAO_DEFAULT_FALLOFF_RANGE;
override GTAO_SAMPLE_DISTRIBUTION_POWER: f32 = GTAO_DEFAULT_SAMPLE_DISTRIBUTION_POWER;
override GTAO_THIN_OCCLUDER_COMPENSATION: f32 = GTAO_DEFAULT_THIN_OCCLUDER_COMPENSATION;
override GTAO_FINAL_VALUE_POWER: f32 = GTAO_DEFAULT_FINAL_VALUE_POWER;
// XeGTAO skips samples closer than GTAO_PIXEL_TOO_CLOSE pixels to the centre (they only see the
// surface itself); shared with the host (shader/shared.rs).
const HALF_PI: f32 = 1.57079632679490;

// One side's horizon cosine after one sample: XeGTAO's falloff blends a sample towards the lowest
// horizon as its distance goes from R·(1 − falloff) to R.
fn gtao_horizon(p: vec3f, view_vec: vec3f, q_px: vec2f, low_cos: f32, horizon_cos: f32) -> f32 {
    let z = depth_at(q_px);
    if z <= 0.0 {
        return horizon_cos;
    }
    let delta = position_vs_from_px(frame, floor(q_px) + 0.5, z) - p;
    let dist = length(delta);
    if dist <= 0.0 {
        return horizon_cos;
    }
    let effect_radius = frame.radius * GTAO_RADIUS_MULTIPLIER;
    let falloff_range = GTAO_FALLOFF_RANGE * effect_radius;
    let falloff_from = effect_radius * (1.0 - GTAO_FALLOFF_RANGE);
    // View-space z is along the view axis here as in XeGTAO's (its sign does not matter to a length).
    let falloff_base = length(vec3f(delta.xy, delta.z * (1.0 + GTAO_THIN_OCCLUDER_COMPENSATION)));
    // A zero falloff range is a hard cut at the effect radius.
    var weight = select(0.0, 1.0, falloff_base <= effect_radius);
    if falloff_range > 0.0 {
        weight = saturate((falloff_from - falloff_base) / falloff_range + 1.0);
    }
    let cos_h = mix(low_cos, dot(delta / dist, view_vec), weight);
    return max(horizon_cos, cos_h);
}

// The shaded point of the horizon methods (GTAO, VBAO) at pixel `px`: its depth (0 where nothing
// is shaded), pixel centre, position (moved a hair towards the camera against depth-buffer
// imprecision, as XeGTAO does), normal, view vector, the size of a pixel at its depth (to turn R
// into pixels), and the pixel's jitter of the slices and steps.
struct HorizonPoint {
    depth: f32,
    centre: vec2f,
    p: vec3f,
    n: vec3f,
    view_vec: vec3f,
    pixel_size: f32,
    noise: vec2f,
}

fn horizon_point(px: vec2u) -> HorizonPoint {
    let depth = shaded_depth(px);
    if depth <= 0.0 {
        return HorizonPoint();   // nothing shaded here: the caller returns on depth 0
    }
    let centre = vec2f(px) + 0.5;
    let p = position_vs_from_px(frame, centre, depth * 0.99999);
    let pixel_size = 2.0 * frame.tan_half_fov.x / f32(frame.size_px.x) * depth;
    let n = normalize(textureLoad(normal_vs_tex, px, 0).xyz);
    return HorizonPoint(depth, centre, p, n, normalize(-p), pixel_size, pixel_jitter(px, frame.seed));
}

// One slice at screen angle phi: its direction on screen (y down, scaled to `radius_px`), the
// unit direction in view space within the slice orthogonal to the view vector, and the normal
// projected into the slice: its length, the cosine of its angle to the view vector, and that
// angle γ, signed towards `ortho`.
struct HorizonSlice {
    omega: vec2f,
    ortho: vec3f,
    projected_length: f32,
    cos_norm: f32,
    gamma: f32,
}

fn horizon_slice(phi: f32, radius_px: f32, hp: HorizonPoint) -> HorizonSlice {
    let direction = vec3f(cos(phi), sin(phi), 0.0);
    let ortho = normalize(direction - dot(direction, hp.view_vec) * hp.view_vec);
    let axis = normalize(cross(ortho, hp.view_vec));
    let projected_normal = hp.n - axis * dot(hp.n, axis);
    let projected_length = length(projected_normal);
    let cos_norm = saturate(dot(projected_normal, hp.view_vec) / max(projected_length, 1e-6));
    let gamma = sign(dot(ortho, projected_normal)) * acos(cos_norm);
    return HorizonSlice(vec2f(cos(phi), -sin(phi)) * radius_px, ortho, projected_length, cos_norm, gamma);
}

// The screen angle of slice `slice` of `slices`, rotated by the pixel's noise (XeGTAO's).
fn slice_angle(slice: u32, slices: u32, noise: vec2f) -> f32 {
    return (f32(slice) + noise.x) / f32(slices) * PI;
}

// Where step `step` of `steps` lies along a slice, in (0, 1], before its distribution: jittered
// per slice and step along the golden-ratio sequence (XeGTAO's).
fn step_fraction(slice: u32, step: u32, steps: u32, noise: vec2f) -> f32 {
    let step_noise = fract(noise.y + f32(slice + step * steps) * GOLDEN);
    return (f32(step) + step_noise) / f32(steps);
}

@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn gtao(@builtin(global_invocation_id) id: vec3u) {
    let hp = horizon_point(id.xy);
    if hp.depth <= 0.0 {
        return;
    }

    // The effect radius in pixels at this depth.
    let radius_px = frame.radius * GTAO_RADIUS_MULTIPLIER / hp.pixel_size;
    if radius_px < GTAO_PIXEL_TOO_CLOSE {
        textureStore(visibility_out, id.xy, vec4f(1.0));   // the radius is under a pixel: nothing to see
        return;
    }
    // XeGTAO fades the effect out where the radius covers only a few pixels.
    var visibility = saturate((10.0 - radius_px) / 100.0) * 0.5;
    let min_s = GTAO_PIXEL_TOO_CLOSE / radius_px;

    for (var slice = 0u; slice < GTAO_SLICES; slice++) {
        let sl = horizon_slice(slice_angle(slice, GTAO_SLICES, hp.noise), radius_px, hp);
        let omega = sl.omega;
        let cos_norm = sl.cos_norm;
        let angle_n = sl.gamma;
        var projected_length = sl.projected_length;
        let low_cos0 = cos(angle_n + HALF_PI);
        let low_cos1 = cos(angle_n - HALF_PI);
        var horizon_cos0 = low_cos0;
        var horizon_cos1 = low_cos1;
        for (var step = 0u; step < GTAO_STEPS; step++) {
            let s = pow(step_fraction(slice, step, GTAO_STEPS, hp.noise), GTAO_SAMPLE_DISTRIBUTION_POWER) + min_s;
            // Samples at pixel centres, as XeGTAO rounds the offset.
            let offset = round(s * omega);
            horizon_cos0 = gtao_horizon(hp.p, hp.view_vec, hp.centre + offset, low_cos0, horizon_cos0);
            horizon_cos1 = gtao_horizon(hp.p, hp.view_vec, hp.centre - offset, low_cos1, horizon_cos1);
        }
        // XeGTAO's fudge towards 1 for a small bias reduction with few slices.
        projected_length = mix(projected_length, 1.0, 0.05);
        var h0 = -acos(clamp(horizon_cos1, -1.0, 1.0));
        var h1 = acos(clamp(horizon_cos0, -1.0, 1.0));
        h0 = angle_n + clamp(h0 - angle_n, -HALF_PI, HALF_PI);
        h1 = angle_n + clamp(h1 - angle_n, -HALF_PI, HALF_PI);
        let arc0 = (cos_norm + 2.0 * h0 * sin(angle_n) - cos(2.0 * h0 - angle_n)) / 4.0;
        let arc1 = (cos_norm + 2.0 * h1 * sin(angle_n) - cos(2.0 * h1 - angle_n)) / 4.0;
        visibility += projected_length * (arc0 + arc1);
    }
    visibility /= f32(GTAO_SLICES);
    visibility = max(0.03, pow(saturate(visibility), GTAO_FINAL_VALUE_POWER));
    textureStore(visibility_out, id.xy, vec4f(visibility));
}

// ---- VBAO: visibility bitmask, after Therrien, Levesque & Gilet 2023, in its GT form ----
//
// Per slice, as GTAO, but the hemisphere of the slice is 32 sectors of equal angle, and each depth
// sample occludes the sectors between its front point and a back point `thickness` behind it along
// the view ray (the depth buffer's surface, extruded), the segment clipped to the AO sphere. The
// slice's visibility is the cosine-weighted integral over the unoccluded sectors, in closed form
// per sector against the normal projected into the slice, as GTAO integrates its arc; no radius
// multiplier, falloff or final power, so that the estimate tends to the hard-cut cosine-weighted AO
// the reference computes (the form EEVEE-Next's horizon scan uses). Bevy's `ssao.wgsl` counts
// sectors unweighted; vsao weights them.

// Set by the host from `VbaoConstants` (screen_space.rs); the defaults are its Default's.
override VBAO_SLICES: u32 = VBAO_DEFAULT_SLICES;
override VBAO_STEPS: u32 = VBAO_DEFAULT_STEPS;
const VBAO_SECTORS: u32 = 32u;
// VBAO_DEFAULT_THICKNESS (shared with the host): the thickness of each depth sample when
// --thickness is not given, as a fraction of R: scenes have no unit, and a surface seen in the
// depth buffer is taken to be this deep behind.

// vbao-2layer (Mara et al. 2016's deep G-buffer, two layers): each sample also tests the second
// layer, the nearest surface at least Frame.second_layer_gap behind the first, extruded by the
// same thickness. Group 2 holds it; the one-layer pipeline binds it too but never reads it.
// VBAO_LAYERS is the count of depth layers tested: 1, or 2 in the vbao-2layer pipeline
// (screen_space.rs, vbao_pipelines).
override VBAO_LAYERS: u32 = 1u;
@group(2) @binding(0) var second_layer_tex: texture_2d<f32>;

// The second layer's view depth at a pixel-space point, 0 off screen and where there is none.
fn second_depth_at(q_px: vec2f) -> f32 {
    if any(q_px < vec2f(0.0)) || any(q_px >= vec2f(frame.size_px)) {
        return 0.0;
    }
    return textureLoad(second_layer_tex, vec2u(q_px), 0).r;
}

// ∫ cos(t − γ)|sin t| dt between 0 and h (either sign of h): GTAO's arc integral.
fn vbao_arc(h: f32, gamma: f32) -> f32 {
    return (cos(gamma) + 2.0 * h * sin(gamma) - cos(2.0 * h - gamma)) / 4.0;
}

// ∫ cos(t − γ)|sin t| dt over [a, b], a ≤ b.
fn vbao_sector_weight(a: f32, b: f32, gamma: f32) -> f32 {
    if a >= 0.0 {
        return vbao_arc(b, gamma) - vbao_arc(a, gamma);
    }
    if b <= 0.0 {
        return vbao_arc(a, gamma) - vbao_arc(b, gamma);
    }
    return vbao_arc(a, gamma) + vbao_arc(b, gamma);
}

// The slice angle of `d` (from the view vector, towards `ortho`), as a fraction of the slice's
// hemisphere [γ − π/2, γ + π/2].
fn vbao_fraction(d: vec3f, view_vec: vec3f, ortho: vec3f, gamma: f32) -> f32 {
    let theta = atan2(dot(d, ortho), dot(d, view_vec));
    return (theta - gamma + HALF_PI) / PI;
}

// Marks the sectors a sample's thickness segment [delta, delta − thickness·v] covers, within R.
fn vbao_occlude(delta: vec3f, view_vec: vec3f, ortho: vec3f, gamma: f32, thickness: f32, bits: u32) -> u32 {
    // x(t) = delta − t·thickness·v, t ∈ [0, 1]; keep the part with |x| ≤ R.
    let back = -thickness * view_vec;
    let qa = dot(back, back);
    let qb = 2.0 * dot(delta, back);
    let qc = dot(delta, delta) - frame.radius * frame.radius;
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 || qa <= 0.0 {
        return bits;
    }
    let root = sqrt(disc);
    let t0 = max((-qb - root) / (2.0 * qa), 0.0);
    let t1 = min((-qb + root) / (2.0 * qa), 1.0);
    if t0 > t1 {
        return bits;
    }
    let f0 = vbao_fraction(delta + t0 * back, view_vec, ortho, gamma);
    let f1 = vbao_fraction(delta + t1 * back, view_vec, ortho, gamma);
    let lo = saturate(min(f0, f1));
    let hi = saturate(max(f0, f1));
    // The sectors whose centres the interval covers: rounding outwards (Bevy's floor and ceil)
    // widens every occluder by up to a sector on each side, a bias towards occluded (measured
    // −0.03 against the closed form at d = R/8).
    let first = u32(max(ceil(lo * f32(VBAO_SECTORS) - 0.5), 0.0));
    let end = min(u32(max(floor(hi * f32(VBAO_SECTORS) - 0.5) + 1.0, 0.0)), VBAO_SECTORS);
    if end <= first {
        return bits;
    }
    return insertBits(bits, 0xffffffffu, first, end - first);
}

@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn vbao(@builtin(global_invocation_id) id: vec3u) {
    let hp = horizon_point(id.xy);
    if hp.depth <= 0.0 {
        return;
    }
    var thickness = VBAO_DEFAULT_THICKNESS * frame.radius;
    if frame.shell_override > 0.0 {
        thickness = frame.shell_override;
    }
    let radius_px = frame.radius / hp.pixel_size;
    if radius_px < GTAO_PIXEL_TOO_CLOSE {
        textureStore(visibility_out, id.xy, vec4f(1.0));
        return;
    }
    let min_s = GTAO_PIXEL_TOO_CLOSE / radius_px;
    var visibility = 0.0;
    for (var slice = 0u; slice < VBAO_SLICES; slice++) {
        let sl = horizon_slice(slice_angle(slice, VBAO_SLICES, hp.noise), radius_px, hp);
        let omega = sl.omega;
        let ortho = sl.ortho;
        let gamma = sl.gamma;
        var bits = 0u;
        for (var step = 0u; step < VBAO_STEPS; step++) {
            let f = step_fraction(slice, step, VBAO_STEPS, hp.noise);
            let s = f * f + min_s;
            let offset = round(s * omega);
            for (var side = 0u; side < 2u; side++) {
                let q_px = hp.centre + select(-offset, offset, side == 0u);
                let z = depth_at(q_px);
                if z <= 0.0 {
                    continue;
                }
                let delta = position_vs_from_px(frame, floor(q_px) + 0.5, z) - hp.p;
                bits = vbao_occlude(delta, hp.view_vec, ortho, gamma, thickness, bits);
                if VBAO_LAYERS > 1u {
                    let z2 = second_depth_at(q_px);
                    if z2 > 0.0 {
                        let delta2 = position_vs_from_px(frame, floor(q_px) + 0.5, z2) - hp.p;
                        bits = vbao_occlude(delta2, hp.view_vec, ortho, gamma, thickness, bits);
                    }
                }
            }
        }
        var open = 0.0;
        for (var k = 0u; k < VBAO_SECTORS; k++) {
            if (bits & (1u << k)) == 0u {
                let a = gamma - HALF_PI + PI * f32(k) / f32(VBAO_SECTORS);
                open += vbao_sector_weight(a, a + PI / f32(VBAO_SECTORS), gamma);
            }
        }
        visibility += sl.projected_length * open;
    }
    textureStore(visibility_out, id.xy, vec4f(saturate(visibility / f32(VBAO_SLICES))));
}

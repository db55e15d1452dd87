//! The CPU model of `temporal.wgsl`, which `tests/temporal.rs` holds the GPU stage against.

use glam::{Mat4, Vec2, Vec3};

pub use super::unpack;
use super::TemporalUniforms;
use crate::shader::{SAME_SURFACE_COS, TEMPORAL_FILL_FRAMES, TEMPORAL_PLANE_TOLERANCE, TEMPORAL_STILL_PX};

/// One frame's inputs over its whole targets (every pixel active), row-major.
pub struct Inputs<'a> {
    pub size: (u32, u32),
    pub tan_half_fov: Vec2,
    /// This frame's AO (as gathered, before the denoiser), view depth (0 on background) and view-space normals.
    pub ao: &'a [f32],
    pub depth: &'a [f32],
    pub normals: &'a [Vec3],
    /// The last frame's history texels.
    pub history: &'a [[f32; 4]],
    /// The motion vectors, where the frame has them (UV units, this position minus the last).
    pub motion: Option<&'a [Vec2]>,
    pub uniforms: TemporalUniforms,
}

/// A history texel's two words from (AO, frames, view depth, normal code) of a frame whose
/// camera's far distance is `far`, as `pack_history` of temporal.wgsl.
pub fn pack(t: [f32; 4], far: f32) -> [u32; 2] {
    let depth_bits = half::f16::from_f32(t[2] / far).to_bits() as u32;
    let ao_bits = (t[0].clamp(0.0, 1.0) * 65535.0).round() as u32;
    [ao_bits | depth_bits << 16, t[3] as u32 | ((t[1].min(crate::shader::MAX_HISTORY_FRAMES) * 3.0).round() as u32) << 24]
}

pub fn encode_normal(n: Vec3) -> f32 {
    let mut o = Vec2::new(n.x, n.y) / (n.x.abs() + n.y.abs() + n.z.abs());
    if n.z < 0.0 {
        let sign = Vec2::new(if o.x >= 0.0 { 1.0 } else { -1.0 }, if o.y >= 0.0 { 1.0 } else { -1.0 });
        o = (Vec2::ONE - Vec2::new(o.y.abs(), o.x.abs())) * sign;
    }
    let q = ((o * 0.5 + 0.5).clamp(Vec2::ZERO, Vec2::ONE) * 4095.0).round();
    ((q.x as u32) << 12 | q.y as u32) as f32
}

pub fn decode_normal(code: f32) -> Vec3 {
    let c = code as u32;
    let o = Vec2::new((c >> 12) as f32, (c & 4095) as f32) / 4095.0 * 2.0 - 1.0;
    let mut n = Vec3::new(o.x, o.y, 1.0 - o.x.abs() - o.y.abs());
    if n.z < 0.0 {
        let sign = Vec2::new(if n.x >= 0.0 { 1.0 } else { -1.0 }, if n.y >= 0.0 { 1.0 } else { -1.0 });
        let xy = (Vec2::ONE - Vec2::new(n.y.abs(), n.x.abs())) * sign;
        n = Vec3::new(xy.x, xy.y, n.z);
    }
    n.normalize()
}

/// The history this frame's temporal stage writes, texel by texel, as the shader computes
/// it, unpacked ([`unpack`]), before the top-up; `history` is the last frame's, unpacked.
pub fn resolve(inp: &Inputs) -> Vec<[f32; 4]> {
    resolve_listing(inp).0
}

/// A pixel the stage lists for the top-up: its blend and the frames it holds, unrounded
/// (as the top-up reads them, from the stage's AO and its list), and whether its history
/// held fewer than a still image's (`few`: it takes `top_up_few_samples`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Listed {
    pub ao: f32,
    pub frames: f32,
    pub few: bool,
}

/// [`resolve`], and the pixels the stage lists for the top-up.
pub fn resolve_listing(inp: &Inputs) -> (Vec<[f32; 4]>, Vec<Option<Listed>>) {
    let (w, h) = inp.size;
    let u = &inp.uniforms;
    let prev_from_view = Mat4::from_cols_array_2d(&u.prev_from_view);
    let prev_tan = Vec2::from_array(u.prev_tan_half_fov);
    let size = Vec2::new(w as f32, h as f32);
    let index = |x: i32, y: i32| (y as u32 * w + x as u32) as usize;
    let on_surface = |tx: i32, ty: i32, s: [f32; 4], q: Vec3, n: Vec3| {
        let ndc = Vec2::new(2.0 * (tx as f32 + 0.5) / size.x - 1.0, 1.0 - 2.0 * (ty as f32 + 0.5) / size.y);
        let r = (ndc * prev_tan).extend(-1.0) * s[2];
        (r - q).dot(n).abs() <= TEMPORAL_PLANE_TOLERANCE * s[2] && decode_normal(s[3]).dot(n) >= SAME_SURFACE_COS
    };
    // The ring of twelve texels around the bilinear four, as `surrounding` of temporal.wgsl.
    let surrounding = |bx: i32, by: i32, q: Vec3, n: Vec3| {
        let (mut sum, mut count) = (0.0, 0.0);
        for k in 0..16 {
            let (ox, oy) = ((k & 3) - 1, (k >> 2) - 1);
            let (tx, ty) = (bx + ox, by + oy);
            if ((0..=1).contains(&ox) && (0..=1).contains(&oy)) || tx < 0 || ty < 0 || tx >= w as i32 || ty >= h as i32 {
                continue;
            }
            let s = inp.history[index(tx, ty)];
            if s[1] > 0.0 && on_surface(tx, ty, s, q, n) {
                sum += s[0];
                count += 1.0;
            }
        }
        if count > 0.0 {
            Vec2::new(sum / count, TEMPORAL_FILL_FRAMES)
        } else {
            Vec2::ZERO
        }
    };
    let mut out = vec![[0.0; 4]; (w * h) as usize];
    let mut listed = vec![None; (w * h) as usize];
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let i = index(x, y);
            let (current, depth) = (inp.ao[i], inp.depth[i]);
            if depth <= 0.0 {
                out[i] = [0.0; 4];
                continue;
            }
            let n = inp.normals[i].normalize();
            let ndc = Vec2::new(2.0 * (x as f32 + 0.5) / size.x - 1.0, 1.0 - 2.0 * (y as f32 + 0.5) / size.y);
            let p = (ndc * inp.tan_half_fov).extend(-1.0) * depth;
            let mut q = prev_from_view.transform_point3(p);
            let n_prev = prev_from_view.transform_vector3(n).normalize();
            let here = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let prev_px = match inp.motion {
                Some(m) => {
                    let prev_px = here - m[i] * size;
                    let ndc = Vec2::new(2.0 * prev_px.x / size.x - 1.0, 1.0 - 2.0 * prev_px.y / size.y);
                    q = (ndc * prev_tan).extend(-1.0) * -q.z;
                    prev_px
                }
                None => {
                    let pndc = Vec2::new(q.x, q.y) / (-q.z * prev_tan);
                    Vec2::new((pndc.x + 1.0) * 0.5, (1.0 - pndc.y) * 0.5) * size
                }
            };
            let still = (prev_px - here).abs().max_element() < TEMPORAL_STILL_PX;
            let changed = super::in_changed_region(u, Mat4::from_cols_array_2d(&u.world_from_view).transform_point3(p));
            let inside = q.z < 0.0 && prev_px.cmpge(Vec2::ZERO).all() && prev_px.cmplt(size).all();
            let mut history = Vec2::ZERO;
            if u.reset == 0 && inside && !changed {
                history = if still {
                    let (tx, ty) = (prev_px.x.floor() as i32, prev_px.y.floor() as i32);
                    let s = inp.history[index(tx, ty)];
                    if s[1] > 0.0 && on_surface(tx, ty, s, q, n_prev) {
                        Vec2::new(s[0], s[1])
                    } else {
                        Vec2::ZERO
                    }
                } else {
                    let f = prev_px - 0.5;
                    let base = f.floor();
                    let t = f - base;
                    let (mut sum, mut weight) = (Vec2::ZERO, 0.0);
                    for k in 0..4 {
                        let (ox, oy) = (k & 1, k >> 1);
                        let (tx, ty) = (base.x as i32 + ox, base.y as i32 + oy);
                        if tx < 0 || ty < 0 || tx >= w as i32 || ty >= h as i32 {
                            continue;
                        }
                        let s = inp.history[index(tx, ty)];
                        if s[1] <= 0.0 || !on_surface(tx, ty, s, q, n_prev) {
                            continue;
                        }
                        let b = (if ox == 1 { t.x } else { 1.0 - t.x }) * (if oy == 1 { t.y } else { 1.0 - t.y });
                        sum += b * Vec2::new(s[0], s[1]);
                        weight += b;
                    }
                    if weight < 1e-3 {
                        surrounding(base.x as i32, base.y as i32, q, n_prev)
                    } else {
                        Vec2::new(sum.x / weight, sum.y)
                    }
                };
            }
            let weight = u.frame_weight;
            let (mut ao, mut frames) = (current, weight);
            if history.y > 0.0 {
                let mut hv = history.x;
                if !still && u.clamp == 1 {
                    let (mut lo, mut hi) = (1.0f32, 0.0f32);
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let (qx, qy) = ((x + dx).clamp(0, w as i32 - 1), (y + dy).clamp(0, h as i32 - 1));
                            if inp.depth[index(qx, qy)] > 0.0 {
                                lo = lo.min(inp.ao[index(qx, qy)]);
                                hi = hi.max(inp.ao[index(qx, qy)]);
                            }
                        }
                    }
                    hv = hv.clamp(lo, hi);
                }
                let cap = if still { u.still_frames } else { u.moving_frames };
                frames = (history.y + weight).min(cap.max(weight));
                ao = hv + (current - hv) * (weight / frames);
            }
            out[i] = unpack(pack([ao, frames, depth, encode_normal(n)], u.far), u.far);
            let below = if still { u.top_up_below } else { u.moving_frames - 0.5 };
            if u.top_up_samples > 0 && u.reset == 0 && history.y < below {
                listed[i] = Some(Listed { ao, frames, few: history.y < u.top_up_below });
            }
        }
    }
    (out, listed)
}

/// The top-up (occlusion.wgsl, `occlusion_top_up`) over the stage's history `resolved` and
/// its list: at each listed pixel, `fresh` (the AO of the top-up's directions, as many as
/// [`super::top_up_share`] gives for this list), or `fresh_few` where its history held few
/// frames, averaged in, weighing its directions over the frame's `samples` frames.
pub fn top_up(
    resolved: &[[f32; 4]],
    listed: &[Option<Listed>],
    (fresh, fresh_few): (&[f32], &[f32]),
    samples: u32,
    u: &TemporalUniforms,
) -> Vec<[f32; 4]> {
    let mut out = resolved.to_vec();
    let count = listed.iter().filter(|l| l.is_some()).count() as u32;
    let (most, most_few) = super::top_up_share(u.top_up_budget, count, samples, (u.top_up_samples, u.top_up_few_samples));
    for (p, l) in listed.iter().enumerate() {
        if let Some(Listed { ao, frames, few }) = *l {
            let (n, fresh) = if few { (most_few, fresh_few[p]) } else { (most, fresh[p]) };
            let weight = n as f32 / samples as f32;
            let blended = (frames * ao + weight * fresh) / (frames + weight);
            out[p] = unpack(pack([blended, frames + weight, resolved[p][2], resolved[p][3]], u.far), u.far);
        }
    }
    out
}

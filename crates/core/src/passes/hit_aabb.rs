//! The CPU twin of `shaders/hit_aabb.wgsl`: the AABB of the AO ray origins
//! (spec section 7) computed from the hit points instead of the rays.
//!
//! Inputs are read in the shader's binding order, outputs last.
//!
//! The origin of every AO ray of hit `h` is `offset_ray_origin(position,
//! geometric_normal)` (spec section 4), the same for all `N` samples and
//! for cast and below-surface slots alike, so the AABB of all slots'
//! origins (spec section 7: cast or not) is the AABB of one origin per hit:
//! one reduction over the hits (693K on The City at 1024 x 1024) instead of
//! the rays (11M). Min and max are exact, so the result has the bits of
//! [`crate::keys::ray_aabb`] of the generated rays.

use super::CHUNK;
use crate::layout::HitPoint;
use crate::sampling::offset_ray_origin;
use glam::Vec3;
use rayon::prelude::*;

/// The AO ray origin of a hit point (spec section 4: the Wächter-Binder
/// offset along the geometric normal), the `origin` of every [`super::ao_ray`]
/// of that hit.
pub fn hit_origin(point: &HitPoint) -> Vec3 {
    offset_ray_origin(Vec3::from_array(point.position), Vec3::from_array(point.geometric_normal))
}

/// `hit_aabb`: `(min, max)` of [`hit_origin`] over `points` (the identity
/// `(+inf, -inf)` for none, as [`crate::keys::ray_aabb`] of no rays). NaN
/// coordinates are ignored (`f32::min` / `max`; hit points never hold them).
pub fn hit_aabb(points: &[HitPoint]) -> (Vec3, Vec3) {
    let identity = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    let fold = |(lo, hi): (Vec3, Vec3), p: &HitPoint| {
        let o = hit_origin(p).to_array();
        let (mut l, mut h) = (lo.to_array(), hi.to_array());
        for a in 0..3 {
            l[a] = l[a].min(o[a]);
            h[a] = h[a].max(o[a]);
        }
        (Vec3::from_array(l), Vec3::from_array(h))
    };
    let merge = |(alo, ahi): (Vec3, Vec3), (blo, bhi): (Vec3, Vec3)| {
        let (mut l, mut h) = (alo.to_array(), ahi.to_array());
        let (bl, bh) = (blo.to_array(), bhi.to_array());
        for a in 0..3 {
            l[a] = l[a].min(bl[a]);
            h[a] = h[a].max(bh[a]);
        }
        (Vec3::from_array(l), Vec3::from_array(h))
    };
    points.par_chunks(CHUNK).map(|c| c.iter().fold(identity, fold)).reduce(|| identity, merge)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::keys::ray_aabb;
    use crate::layout::{AoParams, AoRay};
    use crate::passes::{ao_ray_gen, tests_support::random_points};
    use crate::sampling::halton_table;

    #[test]
    fn equals_the_ray_aabb_of_the_generated_rays() {
        for (case, &hits) in [0usize, 1, 255, 256, 257, 10_001].iter().enumerate() {
            let points = random_points(hits, case as u64 + 1);
            for spp in [1u32, 3, 16] {
                let params = AoParams { spp, scramble: 1, radius: 1.0, hit_count: hits as u32 };
                let mut rays = vec![AoRay::default(); hits * spp as usize];
                ao_ray_gen(&params, &halton_table(spp), &points, &mut rays);
                let (a, b) = (hit_aabb(&points), ray_aabb(&rays));
                let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                assert_eq!((bits(a.0), bits(a.1)), (bits(b.0), bits(b.1)), "hits={hits} spp={spp}");
            }
        }
    }
}

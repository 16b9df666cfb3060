//! Shared test helpers: a seeded generator, procedural meshes, seeded rays
//! and the brute-force reference (every triangle, the same watertight test as the default intersector).

#![allow(dead_code)]

use glam::Vec3;
use rayorder_accel::SceneBvh;
use rayorder_core::bvh::{intersect_watertight, ray_box, Query, SlabRay, WatertightRay};

/// The default intersector of the traversals (watertight), as brute force uses it.
pub fn intersect_triangle(a: Vec3, b: Vec3, c: Vec3, origin: Vec3, dir: Vec3) -> Option<(f32, f32, f32)> {
    intersect_watertight(a, b, c, &WatertightRay::new(origin, dir))
}
use rayorder_core::layout::PrimaryHit;

/// SplitMix64: small, seeded, reproducible.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn vec3(&mut self) -> Vec3 {
        Vec3::new(self.f32(), self.f32(), self.f32())
    }
    /// Uniform on the unit sphere.
    pub fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            let l = v.length_squared();
            if l > 1e-4 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
    /// `+0.0` or `-0.0`.
    pub fn signed_zero(&mut self) -> f32 {
        if self.next_u64() & 1 == 0 {
            0.0
        } else {
            -0.0
        }
    }
}

pub type Tri = [Vec3; 3];

pub fn single() -> Vec<Tri> {
    vec![[Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.2), Vec3::new(0.1, 1.0, 0.0)]]
}

/// Two triangles sharing the diagonal of a unit quad.
pub fn two() -> Vec<Tri> {
    let (a, b, c, d) = (Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y);
    vec![[a, b, c], [a, c, d]]
}

/// Random triangle soup in the unit cube, sizes from 0.001 to 0.5, plus one
/// zero-area (collinear) triangle that must never be hit.
pub fn soup(rng: &mut Rng, n: usize) -> Vec<Tri> {
    let mut tris = Vec::with_capacity(n + 1);
    for _ in 0..n {
        let c = rng.vec3();
        let size = 0.001 * 500f32.powf(rng.f32());
        tris.push([c + rng.unit() * size, c + rng.unit() * size, c + rng.unit() * size]);
    }
    tris.push([Vec3::ZERO, Vec3::splat(0.5), Vec3::ONE]);
    tris
}

/// A `k x k` grid of quads (two triangles each) in the plane `z = 0`.
pub fn grid(k: usize) -> Vec<Tri> {
    let mut tris = Vec::with_capacity(2 * k * k);
    let s = 1.0 / k as f32;
    for j in 0..k {
        for i in 0..k {
            let p = |x: usize, y: usize| Vec3::new(x as f32 * s, y as f32 * s, 0.0);
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    tris
}

/// The six faces of the unit cube, each a `k x k` grid: axis-aligned planes
/// on every axis, shared edges and corners.
pub fn cube_shell(k: usize) -> Vec<Tri> {
    let mut tris = Vec::new();
    for axis in 0..3 {
        for side in [0.0f32, 1.0] {
            for t in grid(k) {
                tris.push(t.map(|v| {
                    let mut out = [0.0f32; 3];
                    out[axis] = side;
                    out[(axis + 1) % 3] = v.x;
                    out[(axis + 2) % 3] = v.y;
                    Vec3::from_array(out)
                }));
            }
        }
    }
    tris
}

/// A latitude-longitude unit sphere: `2 * slices * (stacks - 1)` triangles
/// (fans at the poles, no degenerate ones).
pub fn sphere(stacks: usize, slices: usize) -> Vec<Tri> {
    use std::f32::consts::PI;
    let p = |i: usize, j: usize| {
        let theta = PI * i as f32 / stacks as f32;
        let phi = 2.0 * PI * (j % slices) as f32 / slices as f32;
        Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin())
    };
    let mut tris = Vec::with_capacity(2 * slices * stacks);
    for i in 0..stacks {
        for j in 0..slices {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            if i > 0 {
                tris.push([a, c, d]);
            }
            if i + 1 < stacks {
                tris.push([a, b, c]);
            }
        }
    }
    tris
}

/// Exact duplicates and coplanar overlaps: ties in `t`.
pub fn duplicates() -> Vec<Tri> {
    let t = [Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
    let u = [Vec3::new(0.2, 0.2, 0.0), Vec3::new(1.2, 0.2, 0.0), Vec3::new(0.2, 1.2, 0.0)];
    vec![t, t, u, [t[2], t[1], t[0]], u]
}

pub fn transform(tris: &[Tri], scale: f32, offset: Vec3) -> Vec<Tri> {
    tris.iter().map(|t| t.map(|v| v * scale + offset)).collect()
}

/// One triangle's hit as brute force sees it: the watertight
/// `(t, u, v)` with `t > 0`, and whether the ray enters the triangle's own
/// AABB (the robust slab test of core) within `[0, t]`.
#[derive(Clone, Copy, Debug)]
pub struct BruteHit {
    pub prim: u32,
    pub t: f32,
    pub u: f32,
    pub v: f32,
    pub enters_box: bool,
}

/// All hits with `t > 0`, in index order.
pub fn brute_hits(tris: &[Tri], origin: Vec3, dir: Vec3) -> Vec<BruteHit> {
    let ray = SlabRay::new(origin, dir);
    let mut out = Vec::new();
    for (i, [a, b, c]) in tris.iter().enumerate() {
        if let Some((t, u, v)) = intersect_triangle(*a, *b, *c, origin, dir) {
            if t > 0.0 {
                let (lo, hi) = (a.min(*b).min(*c), a.max(*b).max(*c));
                let enters_box = ray_box(lo, hi, &ray, 0.0, t).is_some();
                out.push(BruteHit { prim: i as u32, t, u, v, enters_box });
            }
        }
    }
    out
}

/// Closest of `hits` (ties: lowest index), optionally only those that
/// enter their own box.
pub fn closest_of(hits: &[BruteHit], only_entering: bool) -> PrimaryHit {
    let mut best = PrimaryHit::NONE;
    for h in hits.iter().filter(|h| h.enters_box || !only_entering) {
        if h.t < best.t {
            best = PrimaryHit { t: h.t, u: h.u, v: h.v, prim: h.prim };
        }
    }
    best
}

/// Closest hit over all triangles in index order (ties: lowest index).
pub fn brute_closest(tris: &[Tri], origin: Vec3, dir: Vec3) -> PrimaryHit {
    closest_of(&brute_hits(tris, origin, dir), false)
}

/// Any hit over all triangles with `t in (0, t_max]`.
pub fn brute_any(tris: &[Tri], origin: Vec3, dir: Vec3, t_max: f32) -> bool {
    brute_hits(tris, origin, dir).iter().any(|h| h.t <= t_max)
}

/// Seeded rays around a mesh: origins in and around its bounds and on its
/// triangles, random and axis-aligned directions (with `+0`/`-0`
/// components), and rays aimed at triangle interiors, edges and corners
/// (axis-aligned ones among them, through box faces exactly).
pub fn rays(rng: &mut Rng, tris: &[Tri], count: usize) -> Vec<(Vec3, Vec3)> {
    let mut lo = Vec3::INFINITY;
    let mut hi = Vec3::NEG_INFINITY;
    for t in tris {
        for v in t {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    let ext = (hi - lo).max(Vec3::splat((hi - lo).max_element() * 0.1));
    let around = |rng: &mut Rng| lo - ext * 0.25 + rng.vec3() * ext * 1.5;
    let axis_dir = |rng: &mut Rng| {
        let axis = rng.below(3);
        let mut d = [rng.signed_zero(), rng.signed_zero(), rng.signed_zero()];
        d[axis] = if rng.next_u64() & 1 == 0 { 1.0 } else { -1.0 };
        Vec3::from_array(d)
    };
    let target = |rng: &mut Rng| {
        let [a, b, c] = tris[rng.below(tris.len())];
        let (u, v) = match rng.below(4) {
            0 => {
                let (u, v) = (rng.f32(), rng.f32());
                if u + v > 1.0 {
                    (1.0 - u, 1.0 - v)
                } else {
                    (u, v)
                }
            }
            1 => (0.0, rng.f32()),
            2 => {
                let u = rng.f32();
                (u, 1.0 - u)
            }
            _ => [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)][rng.below(3)],
        };
        a * (1.0 - u - v) + b * u + c * v
    };
    let mut out = Vec::with_capacity(count);
    for _ in 0..count {
        let ray = match rng.below(6) {
            0 => (around(rng), rng.unit()),
            1 => (around(rng), axis_dir(rng)),
            2 => {
                let o = around(rng);
                let d = target(rng) - o;
                (o, if rng.next_u64() & 1 == 0 { d } else { d.normalize() })
            }
            3 => {
                // Axis-aligned, through a target point: the other two
                // coordinates equal the target's exactly.
                let p = target(rng);
                let d = axis_dir(rng);
                let back = ext.max_element() * rng.range(0.1, 2.0);
                (p - d * back, d)
            }
            4 => (target(rng), rng.unit()),
            _ => (lo + rng.vec3() * (hi - lo), rng.unit()),
        };
        out.push(ray);
    }
    out
}

/// What a comparison saw.
#[derive(Debug, Default)]
pub struct Checked {
    /// Rays traced.
    pub rays: usize,
    /// Rays with a brute-force closest hit.
    pub hits: usize,
    /// Closest hits where the BVH returned another triangle at a `t`
    /// within 1e-6 (relative) of brute force's.
    pub ties: usize,
    /// Any-hit queries.
    pub any_queries: usize,
    /// Any-hit queries that hit.
    pub any_hits: usize,
    /// Queries where brute force with and without the own-box condition
    /// differ (grazing rays, hits a rounding step outside their box, or an
    /// interval end within rounding of a hit): the BVH may answer either.
    pub rounding_cases: usize,
    /// Of those, the ones where the BVH's answer differs from plain brute force.
    pub rounding_differences: usize,
    /// Of those, closest hits (the rest are any hits).
    pub closest_differences: usize,
}

/// Holds the BVH's closest and any hits against brute force over `tris`
/// (the BVH's source, scene order) for `count` seeded rays.
///
/// The BVH must agree with brute force exactly whenever brute force gives
/// the same answer with and without the condition that the ray enters the
/// hit triangle's own box within `[0, t]` (the robust slab test is
/// monotone in the box, so the BVH visits every such triangle's leaf). Where
/// the two differ (a rounding case: the intersector's rounded `t` or edge
/// test says hit a hair outside the exact box), the BVH's answer must lie
/// between them. Closest hits of different triangles are accepted as ties
/// within 1e-6 relative.
pub fn check(label: &str, bvh: &SceneBvh, tris: &[Tri], count: usize, seed: u64) -> Checked {
    let mut rng = Rng::new(seed);
    let mut seen = Checked::default();
    let diag = {
        let mut lo = Vec3::INFINITY;
        let mut hi = Vec3::NEG_INFINITY;
        for v in tris.iter().flatten() {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        (hi - lo).length()
    };
    for (r, (origin, dir)) in rays(&mut rng, tris, count).into_iter().enumerate() {
        seen.rays += 1;
        let hits = brute_hits(tris, origin, dir);
        let want = closest_of(&hits, false);
        let want_in_box = closest_of(&hits, true);
        let got = bvh.traverse(&Query::closest(origin, dir)).hit;
        let counted = bvh.traverse(&Query::closest(origin, dir).counted());
        let (got_counted, counts) = (counted.hit, counted.counts);
        assert_eq!(got, got_counted, "{label} ray {r}: counted variant differs");
        assert!(counts.node_visits >= 1, "{label} ray {r}");
        let ctx = || {
            format!("{label} ray {r}: origin {origin:?} dir {dir:?} want {want:?} (in box {want_in_box:?}) got {got:?}")
        };
        if want.is_hit() {
            seen.hits += 1;
        }
        if want.t.to_bits() != want_in_box.t.to_bits() {
            seen.rounding_cases += 1;
            seen.rounding_differences += (got.t.to_bits() != want.t.to_bits()) as usize;
            seen.closest_differences += (got.t.to_bits() != want.t.to_bits()) as usize;
        }
        // want.t <= got.t <= want_in_box.t (misses have t = inf).
        assert!(want.t <= got.t && got.t <= want_in_box.t, "{}", ctx());
        if got.is_hit() {
            let [a, b, c] = tris[got.prim as usize];
            let mt = intersect_triangle(a, b, c, origin, dir);
            assert_eq!(mt, Some((got.t, got.u, got.v)), "{}: reported hit is not the triangle's", ctx());
            if got.prim == want.prim {
                assert_eq!(got, want, "{}", ctx());
            } else if got.t - want.t <= 1e-6 * want.t {
                seen.ties += 1;
            } else {
                // Not a tie: only a rounding case may do this.
                assert!(want.t.to_bits() != want_in_box.t.to_bits(), "{}: not a tie", ctx());
            }
        }

        let mut t_maxes = vec![0.0, rng.range(0.0, 1.5) * diag, f32::INFINITY, f32::MIN_POSITIVE];
        if want.is_hit() {
            t_maxes.push(want.t);
            t_maxes.push(f32::from_bits(want.t.to_bits() - 1));
            t_maxes.push(f32::from_bits(want.t.to_bits() + 1));
        }
        for t_max in t_maxes {
            seen.any_queries += 1;
            let want_any = hits.iter().any(|h| h.t <= t_max);
            let want_any_in_box = hits.iter().any(|h| h.t <= t_max && h.enters_box);
            let got_any = bvh.traverse(&Query::any(origin, dir, t_max)).is_hit();
            assert_eq!(bvh.traverse(&Query::any(origin, dir, t_max).counted()).is_hit(), got_any);
            seen.any_hits += got_any as usize;
            if want_any != want_any_in_box {
                seen.rounding_cases += 1;
                seen.rounding_differences += (got_any != want_any) as usize;
            } else {
                assert_eq!(got_any, want_any, "{label} ray {r}: any_hit t_max {t_max} origin {origin:?} dir {dir:?}");
            }
        }
    }
    seen
}

//! Key families beyond the paper's (extension E7 of `docs/spec-extensions.md`;
//! issue 13's "key zoo"): the sort keys of the ray-reordering literature,
//! each at 32 bits and, where more bits can say more, at 64, for the
//! key-precision study of `rayorder bench` and for `--key`.
//!
//! | family | 32 bits | 64 bits | from |
//! | --- | --- | --- | --- |
//! | `origin` | 3-D Morton of the origin, 10 bits an axis | 21 bits an axis | origin-only sorting (paper section 3.2's key without its direction part) |
//! | `octant` | the direction's three sign bits | - | the coarsest direction classification (Garanzha and Loop 2010's first level) |
//! | `octahedral` | 2-D Morton of the octahedral map of the direction, 16 bits a coordinate | - | direction-only sorting |
//! | `origin-dir` | 6-D Morton of origin and direction, 5 bits a component | 10 bits a component | Aila and Karras 2010 (the 192-bit key's layout, shorter) |
//! | `two-point` | 6-D Morton of the origin and the end point `o + t_max d`, 5 bits a coordinate | 10 bits a coordinate | Meister et al. 2020, "two-point key" |
//!
//! The direction-only families have no 64-bit form: an octant is 3 bits,
//! and the 32-bit octahedral key already resolves directions to about
//! 1e-4 rad, finer than any two AO rays of one frame that could share a
//! traversal path.
//!
//! Everything here is exact integer or exactly rounded `f32` arithmetic,
//! so the WGSL twin (`shaders/shared/key_zoo.wgsl`) gives the same bits:
//! - positions go through [`translate`] and [`quantize`] (a multiply by
//!   the host's reciprocal and a power of two);
//! - directions through `(d + 1) / 2` as the 192-bit key does, or, for the
//!   octahedral map, through 16-bit fixed point and integer division (the
//!   map's `d / (|x| + |y| + |z|)` in `f32` would be a division, which WGSL
//!   may round differently from the CPU);
//! - the two-point key's end point is `o + (t_max d)`, the product kept
//!   apart from the sum (the GPU must not fuse it into an FMA) and then
//!   translated with the origins' box like the origin, so an end point
//!   outside the box clamps to its face.

use crate::keys::{morton2, quantize, translate, KeyParams};
use crate::layout::AoRay;
use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Rays per parallel chunk of the key loops.
const CHUNK: usize = 1 << 14;

/// A key family of extension E7 (see the module table).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum KeyFamily {
    /// 3-D Morton code of the origin.
    #[serde(rename = "origin")]
    Origin,
    /// The direction's octant (three sign bits).
    #[serde(rename = "octant")]
    Octant,
    /// 2-D Morton code of the direction's octahedral map.
    #[serde(rename = "octahedral")]
    Octahedral,
    /// 6-D Morton code of origin and direction (Aila and Karras 2010).
    #[serde(rename = "origin-dir")]
    OriginDir,
    /// 6-D Morton code of origin and end point (Meister et al. 2020).
    #[serde(rename = "two-point")]
    TwoPoint,
}

impl KeyFamily {
    /// Every family, in the order of the module table.
    pub const ALL: [KeyFamily; 5] =
        [KeyFamily::Origin, KeyFamily::Octant, KeyFamily::Octahedral, KeyFamily::OriginDir, KeyFamily::TwoPoint];

    /// The name the CLI and the reports write.
    pub fn name(self) -> &'static str {
        match self {
            KeyFamily::Origin => "origin",
            KeyFamily::Octant => "octant",
            KeyFamily::Octahedral => "octahedral",
            KeyFamily::OriginDir => "origin-dir",
            KeyFamily::TwoPoint => "two-point",
        }
    }

    /// Whether the family has a 64-bit form.
    pub fn has_wide(self) -> bool {
        matches!(self, KeyFamily::Origin | KeyFamily::OriginDir | KeyFamily::TwoPoint)
    }

    /// The family's number in the WGSL key functions (`KEY_FAMILY`, a
    /// pipeline constant of `key_zoo.wgsl`'s callers).
    pub fn index(self) -> u32 {
        match self {
            KeyFamily::Origin => 0,
            KeyFamily::Octant => 1,
            KeyFamily::Octahedral => 2,
            KeyFamily::OriginDir => 3,
            KeyFamily::TwoPoint => 4,
        }
    }
}

impl fmt::Display for KeyFamily {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for KeyFamily {
    type Err = ();
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        KeyFamily::ALL.into_iter().find(|f| f.name() == s).ok_or(())
    }
}

/// Bit `b` of `v` (for `b < bits`) moved to bit `c + stride b`:
/// component `c` of a Morton code of `stride` components, component 0
/// lowest (`spread_bits` of `shaders/shared/key_hash.wgsl`). `c + stride
/// (bits - 1) < 64`.
#[inline]
pub fn spread(v: u32, c: u32, bits: u32, stride: u32) -> u64 {
    let mut w = 0u64;
    for b in 0..bits {
        w |= (((v >> b) & 1) as u64) << (c + stride * b);
    }
    w
}

/// The sign bit of `x` (1 for `-0.0` and negative values).
#[inline]
fn sign_bit(x: f32) -> u32 {
    x.to_bits() >> 31
}

/// The direction's octant: `sign(x) | sign(y) << 1 | sign(z) << 2`, each
/// the sign bit (so `-0.0` counts as negative, the same on every device).
#[inline]
pub fn octant(d: Vec3) -> u32 {
    sign_bit(d.x) | (sign_bit(d.y) << 1) | (sign_bit(d.z) << 2)
}

/// The octahedral map of `d` as two 16-bit coordinates `(u, v)`, `0.5`
/// at `32768`: `p = (x, y) / (|x| + |y| + |z|)`, folded for `z < 0` (sign
/// bit set) to `(1 - |p_y|, 1 - |p_x|)` with the signs of `(x, y)`, then
/// `32768 (p + 1)` clamped to `65535`. The components are first put in
/// 16-bit fixed point (`floor(|c| 2^16)`, exact) and `p` computed by
/// integer division, so every device gives the same bits. A direction
/// whose three fixed-point components are all 0 maps to `(0, 0)`.
pub fn octahedral16(d: Vec3) -> (u32, u32) {
    let fixed = |c: f32| (c.abs() * 65536.0) as u32;
    let (x, y, z) = (fixed(d.x), fixed(d.y), fixed(d.z));
    let s = x + y + z;
    if s == 0 {
        return (0, 0);
    }
    // |p| in units of 2^-15: at most 32768 each, a + b <= 32768.
    let (a, b) = ((x << 15) / s, (y << 15) / s);
    let (u, v) = if sign_bit(d.z) == 0 { (a, b) } else { (32768 - b, 32768 - a) };
    let signed = |m: u32, neg: bool| if neg { 32768 - m } else { (32768 + m).min(65535) };
    (signed(u, sign_bit(d.x) == 1), signed(v, sign_bit(d.y) == 1))
}

/// The six quantized components of a 6-D key: the origin and, for
/// [`KeyFamily::TwoPoint`], the end point `o + (t_max d)` (both through
/// [`translate`]), or for [`KeyFamily::OriginDir`] the direction as
/// `(d + 1) / 2`; `bits` per component.
fn components6(params: &KeyParams, family: KeyFamily, o: Vec3, d: Vec3, t_max: f32, bits: u32) -> [u32; 6] {
    let t = translate(params, o);
    let second = if family == KeyFamily::TwoPoint {
        // The product first, then the sum: no fused multiply-add.
        let step = d * t_max;
        translate(params, o + step)
    } else {
        [(d.x + 1.0) * 0.5, (d.y + 1.0) * 0.5, (d.z + 1.0) * 0.5]
    };
    let q = |v: f32| quantize(v, bits);
    [q(t[0]), q(t[1]), q(t[2]), q(second[0]), q(second[1]), q(second[2])]
}

/// The 6-D Morton code of six `bits`-bit components, component 0 lowest.
fn morton6(c: &[u32; 6], bits: u32) -> u64 {
    (0..6).fold(0u64, |w, i| w | spread(c[i], i as u32, bits, 6))
}

/// The 32-bit key of family `family` of a ray `(o, d, t_max)` (extension
/// E7; the module table). `t_max` is read by the two-point key only.
pub fn zoo_key32(params: &KeyParams, family: KeyFamily, o: Vec3, d: Vec3, t_max: f32) -> u32 {
    match family {
        KeyFamily::Origin => {
            let t = translate(params, o);
            (0..3).fold(0u64, |w, a| w | spread(quantize(t[a], 10), a as u32, 10, 3)) as u32
        }
        KeyFamily::Octant => octant(d),
        KeyFamily::Octahedral => {
            let (u, v) = octahedral16(d);
            morton2(u, v)
        }
        KeyFamily::OriginDir | KeyFamily::TwoPoint => morton6(&components6(params, family, o, d, t_max, 5), 5) as u32,
    }
}

/// The 64-bit key of family `family` (extension E7): 21 bits an origin
/// axis for [`KeyFamily::Origin`], 10 bits a component for the 6-D
/// families; the 32-bit key zero-extended for the families without a
/// 64-bit form ([`KeyFamily::has_wide`]).
pub fn zoo_key64(params: &KeyParams, family: KeyFamily, o: Vec3, d: Vec3, t_max: f32) -> u64 {
    match family {
        KeyFamily::Origin => {
            let t = translate(params, o);
            (0..3).fold(0u64, |w, a| w | spread(quantize(t[a], 21), a as u32, 21, 3))
        }
        KeyFamily::OriginDir | KeyFamily::TwoPoint => morton6(&components6(params, family, o, d, t_max, 10), 10),
        KeyFamily::Octant | KeyFamily::Octahedral => zoo_key32(params, family, o, d, t_max) as u64,
    }
}

/// [`zoo_key32`] of every ray. CPU twin of `keys.wgsl:zoo32`.
///
/// # Panics
/// If `keys` is shorter than `rays`.
pub fn keys_zoo32(params: &KeyParams, family: KeyFamily, rays: &[AoRay], keys: &mut [u32]) {
    keys[..rays.len()].par_chunks_mut(CHUNK).zip(rays.par_chunks(CHUNK)).for_each(|(k, r)| {
        for (k, r) in k.iter_mut().zip(r) {
            *k = zoo_key32(params, family, r.origin(), r.dir(), r.t_max);
        }
    });
}

/// [`zoo_key64`] of every ray. CPU twin of `keys.wgsl:zoo64`.
///
/// # Panics
/// If `keys` is shorter than `rays`.
pub fn keys_zoo64(params: &KeyParams, family: KeyFamily, rays: &[AoRay], keys: &mut [u64]) {
    keys[..rays.len()].par_chunks_mut(CHUNK).zip(rays.par_chunks(CHUNK)).for_each(|(k, r)| {
        for (k, r) in k.iter_mut().zip(r) {
            *k = zoo_key64(params, family, r.origin(), r.dir(), r.t_max);
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit box `[0, 1]^3`: `translate` is the identity inside it.
    fn unit() -> KeyParams {
        KeyParams::from_aabb(Vec3::ZERO, Vec3::ONE)
    }

    #[test]
    fn names_round_trip() {
        for f in KeyFamily::ALL {
            assert_eq!(f.name().parse::<KeyFamily>(), Ok(f));
            assert_eq!(KeyFamily::ALL[f.index() as usize], f);
        }
        assert!("zorder".parse::<KeyFamily>().is_err());
    }

    #[test]
    fn octants_of_the_axes_and_signed_zeros() {
        let cases = [
            // Axis directions with +0.0 in the other components.
            (Vec3::X, 0),
            (Vec3::new(-1.0, 0.0, 0.0), 1),
            (Vec3::Y, 0),
            (Vec3::new(0.0, -1.0, 0.0), 2),
            (Vec3::Z, 0),
            (Vec3::new(0.0, 0.0, -1.0), 4),
            // `-Vec3::X` is (-1, -0, -0): every sign bit set.
            (-Vec3::X, 7),
            (Vec3::new(-0.0, -0.0, 1.0), 3),
            (Vec3::new(-0.6, -0.0, -0.8), 7),
        ];
        for (d, want) in cases {
            assert_eq!(octant(d), want, "{d:?}");
            assert_eq!(zoo_key32(&unit(), KeyFamily::Octant, Vec3::ZERO, d, 1.0), want, "{d:?}");
        }
    }

    #[test]
    fn octahedral_map_by_hand() {
        // +z is the centre, the equator the diamond |u - .5| + |v - .5| = .5,
        // -z the four corners (folded to the sign of x and y).
        let cases = [
            (Vec3::Z, (32768, 32768)),
            (Vec3::X, (65535, 32768)),
            (Vec3::new(-1.0, 0.0, 0.0), (0, 32768)),
            (Vec3::Y, (32768, 65535)),
            (Vec3::new(0.0, -1.0, 0.0), (32768, 0)),
            // The equator maps to the same point from either hemisphere.
            (Vec3::new(-1.0, -0.0, -0.0), (0, 32768)),
            (Vec3::new(0.0, 0.0, -1.0), (65535, 65535)),
            (Vec3::new(-0.0, -0.0, -1.0), (0, 0)),
            // (0.6, 0, 0.8): p = (0.6 / 1.4, 0) = 0.428571.., 32768 * 1.428571.. = 46811.
            (Vec3::new(0.6, 0.0, 0.8), (46811, 32768)),
            // Folded: (0.6, 0, -0.8) -> (1 - 0, 1 - 0.4286) = (1, 0.5714) with signs (+, +).
            (Vec3::new(0.6, 0.0, -0.8), (65535, 32768 + (32768 - 14043))),
            (Vec3::ZERO, (0, 0)),
        ];
        for (d, want) in cases {
            assert_eq!(octahedral16(d), want, "{d:?}");
        }
        // (0.6, 0, 0.8): x = floor(0.6 * 65536) = 39321, s = 39321 + 52428 = 91749.
        assert_eq!((39321u32 << 15) / 91749, 14043);
        assert_eq!(
            zoo_key32(&unit(), KeyFamily::Octahedral, Vec3::ZERO, Vec3::Z, 1.0),
            morton2(32768, 32768),
            "the centre is bit 31 and bit 30 set"
        );
        assert_eq!(morton2(32768, 32768), 0xc000_0000);
    }

    #[test]
    fn origin_keys_on_the_box_faces_and_corners() {
        let p = unit();
        let cases: [(Vec3, u32, u64); 5] = [
            (Vec3::ZERO, 0, 0),
            // The max corner clamps to 2^bits - 1 on every axis: all bits set.
            (Vec3::ONE, (1 << 30) - 1, (1 << 63) - 1),
            // x = 1 face: every x bit (bits 0, 3, 6, ..).
            (Vec3::new(1.0, 0.0, 0.0), 0x0924_9249, 0x1249_2492_4924_9249),
            // y = 0.5: the top y bit only (bit 3 * 9 + 1, bit 3 * 20 + 1).
            (Vec3::new(0.0, 0.5, 0.0), 1 << 28, 1 << 61),
            // Outside the box clamps to its faces.
            (Vec3::new(-5.0, 9.0, 0.0), 0x0924_9249 << 1, 0x1249_2492_4924_9249 << 1),
        ];
        for (o, k32, k64) in cases {
            assert_eq!(zoo_key32(&p, KeyFamily::Origin, o, Vec3::Z, 1.0), k32, "{o:?}");
            assert_eq!(zoo_key64(&p, KeyFamily::Origin, o, Vec3::Z, 1.0), k64, "{o:?}");
        }
    }

    #[test]
    fn six_d_keys_by_hand() {
        let p = unit();
        // Origin 0, direction +x: components (0, 0, 0, 1.0 -> max, 0.5, 0.5).
        // 32 bits, 5 bits a component: c3 = 31 at bits 3, 9, 15, 21, 27;
        // c4 = c5 = 16 (top bit only) at bits 4 + 24 and 5 + 24.
        let want32 = (0..5).fold(0u32, |w, b| w | (1 << (3 + 6 * b))) | (1 << 28) | (1 << 29);
        assert_eq!(zoo_key32(&p, KeyFamily::OriginDir, Vec3::ZERO, Vec3::X, 1.0), want32);
        let want64 = (0..10).fold(0u64, |w, b| w | (1 << (3 + 6 * b))) | (1 << 58) | (1 << 59);
        assert_eq!(zoo_key64(&p, KeyFamily::OriginDir, Vec3::ZERO, Vec3::X, 1.0), want64);
        // Two points: origin (0, 0, 0), end (0.5, 0, 0) (t_max 0.5 along +x):
        // component 3 has its top bit only.
        let k = zoo_key32(&p, KeyFamily::TwoPoint, Vec3::ZERO, Vec3::X, 0.5);
        assert_eq!(k, 1 << (3 + 6 * 4));
        // A ray below the surface (t_max = 0) has its origin twice.
        let o = Vec3::new(0.25, 0.5, 0.75);
        let k = zoo_key64(&p, KeyFamily::TwoPoint, o, Vec3::Y, 0.0);
        let c = [256u32, 512, 768, 256, 512, 768];
        assert_eq!(k, morton6(&c, 10));
        // The end point leaves the box: it clamps to the face x = 1.
        let k = zoo_key32(&p, KeyFamily::TwoPoint, Vec3::ZERO, Vec3::X, 7.0);
        assert_eq!(k, (0..5).fold(0u32, |w, b| w | (1 << (3 + 6 * b))));
    }

    #[test]
    fn spreads_place_every_bit() {
        assert_eq!(spread(0b1011, 2, 4, 6), (1 << 2) | (1 << 8) | (1 << 20));
        assert_eq!(spread(1 << 20, 2, 21, 3), 1 << 62);
        assert_eq!(spread(u32::MAX, 5, 10, 6), (0..10).fold(0, |w, b| w | (1u64 << (5 + 6 * b))));
        // The 64-bit key's origin spread (`part1by2_u64`), shifted.
        for v in [0u32, 1, 0xffff, 0x1234] {
            assert_eq!(spread(v, 1, 16, 3), crate::keys::part1by2_u64(v as u64) << 1);
        }
    }

    #[test]
    fn batch_functions_equal_the_single_keys() {
        let rays: Vec<AoRay> = (0..40_000u32)
            .map(|i| {
                let a = i as f32 * 0.001;
                let d = Vec3::new(a.cos(), a.sin(), (a * 0.37).sin()).normalize();
                AoRay { origin: [(i % 97) as f32 * 0.01; 3], t_max: (i % 5) as f32 * 0.1, dir: d.to_array(), hit: i }
            })
            .collect();
        let params = KeyParams::from_rays(&rays);
        for f in KeyFamily::ALL {
            let mut k32 = vec![7u32; rays.len()];
            let mut k64 = vec![7u64; rays.len()];
            keys_zoo32(&params, f, &rays, &mut k32);
            keys_zoo64(&params, f, &rays, &mut k64);
            for (i, r) in rays.iter().enumerate() {
                assert_eq!(k32[i], zoo_key32(&params, f, r.origin(), r.dir(), r.t_max), "{f} ray {i}");
                assert_eq!(k64[i], zoo_key64(&params, f, r.origin(), r.dir(), r.t_max), "{f} ray {i}");
            }
        }
    }
}

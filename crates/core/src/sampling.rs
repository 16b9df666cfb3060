//! Sampling and the ray frame of spec sections 3 and 4: exact Halton
//! points, the PCG hash and Cranley-Patterson rotation, the cosine-weighted
//! hemisphere, the Duff et al. orthonormal basis and the Wächter-Binder
//! origin offset.

use glam::Vec3;

/// The radical inverse of `index` in `base` (2 or 3 here), computed exactly
/// as a rational `num / den` in integers and rounded once to the nearest
/// f32, ties to even (spec section 4: "computed exactly in integers and
/// rounded once to f32").
pub fn radical_inverse(base: u32, index: u32) -> f32 {
    debug_assert!(base >= 2);
    let base = base as u128;
    let mut n = index as u128;
    let mut num: u128 = 0;
    let mut den: u128 = 1;
    while n > 0 {
        num = num * base + n % base;
        den *= base;
        n /= base;
    }
    rational_to_f32(num, den)
}

/// `num / den` for `0 <= num < den`, correctly rounded to f32 (ties to even).
fn rational_to_f32(num: u128, den: u128) -> f32 {
    if num == 0 {
        return 0.0;
    }
    // Scale so that the quotient has 24 significant bits: 2^23 <= q < 2^24
    // (num < den, so the loop ends with scaled < den << 24).
    let mut shift: i32 = 0;
    let mut scaled = num;
    while scaled < den << 23 {
        scaled <<= 1;
        shift += 1;
    }
    let mut q = scaled / den;
    let r = scaled % den;
    // Round to nearest, ties to even.
    if 2 * r > den || (2 * r == den && q & 1 == 1) {
        q += 1;
    }
    // q may have become 2^24; that is still exact in f32.
    (q as f32) * 2f32.powi(-shift)
}

/// The 2-D Halton point of sample `k`: `(h2(k), h3(k))` (spec section 4).
pub fn halton2(k: u32) -> [f32; 2] {
    [radical_inverse(2, k), radical_inverse(3, k)]
}

/// The Halton points of samples `0..n`: the table the AO ray generation
/// pass reads, computed once on the host so that CPU and GPU use the same
/// bits.
pub fn halton_table(n: u32) -> Vec<[f32; 2]> {
    (0..n).map(halton2).collect()
}

/// The PCG hash (O'Neill's PCG-RXS-M-XS 32-bit output function, as in
/// Jarzynski and Olano, "Hash Functions for GPU Rendering", 2020).
pub fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// The Cranley-Patterson shift `s(p)` of pixel `p` (spec section 4):
/// `pcg(p) / 2^32` and `pcg(pcg(p)) / 2^32`. The u32 is converted to f32
/// with round-to-nearest-even (as Rust's `as` and SPIR-V's OpConvertUToF
/// under Vulkan do), then scaled by the exact power of two `2^-32`; the
/// result can round to 1.0, which `fract` below wraps to 0.
pub fn cp_shift(pixel: u32) -> [f32; 2] {
    const INV_2_32: f32 = 1.0 / 4_294_967_296.0;
    let a = pcg_hash(pixel);
    let b = pcg_hash(a);
    [a as f32 * INV_2_32, b as f32 * INV_2_32]
}

/// `x - floor(x)`, as WGSL's `fract`.
pub fn fract(x: f32) -> f32 {
    x - x.floor()
}

/// The sample point of sample `k` at pixel `p`: the Halton point, rotated
/// by `s(p)` when `scramble` is on (`u = fract(h + s(p))`, spec section 4).
pub fn sample_point(halton: [f32; 2], pixel: u32, scramble: bool) -> [f32; 2] {
    if scramble {
        let s = cp_shift(pixel);
        [fract(halton[0] + s[0]), fract(halton[1] + s[1])]
    } else {
        halton
    }
}

/// Cosine-weighted hemisphere (spec section 4): `r = sqrt(u1)`,
/// `phi = 2 pi u2`, local `(r cos phi, r sin phi, sqrt(max(0, 1 - u1)))`.
pub fn cosine_hemisphere(u: [f32; 2]) -> Vec3 {
    let r = u[0].sqrt();
    let phi = 2.0 * std::f32::consts::PI * u[1];
    Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u[0]).max(0.0).sqrt())
}

/// The branchless orthonormal basis `(b1, b2)` around the unit normal `n`
/// of Duff et al. 2017, "Building an Orthonormal Basis, Revisited" (spec
/// section 3); stable for every unit normal, `(0, 0, -1)` included, since
/// `sign` follows the sign bit of `n.z` (so `-0` picks -1).
pub fn onb_duff(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let b1 = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let b2 = Vec3::new(b, sign + n.y * n.y * a, -n.y);
    (b1, b2)
}

/// Maps a local direction through the frame `(b1, b2, n)`:
/// `x b1 + y b2 + z n`, not renormalised (spec section 3).
pub fn to_world(local: Vec3, b1: Vec3, b2: Vec3, n: Vec3) -> Vec3 {
    local.x * b1 + local.y * b2 + local.z * n
}

/// Constants of Wächter and Binder, "A Fast and Robust Method for Avoiding
/// Self-Intersection", Ray Tracing Gems ch. 6 (spec section 4).
pub mod offset_constants {
    /// Below this magnitude a component is offset by a float step.
    pub const ORIGIN: f32 = 1.0 / 32.0;
    /// Float offset scale.
    pub const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    /// Integer (ulp) offset scale.
    pub const INT_SCALE: f32 = 256.0;
}

/// Pushes the point `p` off the surface along the normal `n` by the method
/// of Wächter and Binder (Ray Tracing Gems ch. 6, listing 6-1; spec
/// section 4): an offset in ulps proportional to `n` far from the origin,
/// a small float offset near it.
pub fn offset_ray_origin(p: Vec3, n: Vec3) -> Vec3 {
    use offset_constants::*;
    let comp = |p: f32, n: f32| -> f32 {
        // `as i32` truncates toward zero, as the listing's int() does.
        let of_i = (INT_SCALE * n) as i32;
        let bits = p.to_bits() as i32;
        let p_i = f32::from_bits(if p < 0.0 { bits.wrapping_sub(of_i) } else { bits.wrapping_add(of_i) } as u32);
        if p.abs() < ORIGIN {
            p + FLOAT_SCALE * n
        } else {
            p_i
        }
    };
    Vec3::new(comp(p.x, n.x), comp(p.y, n.y), comp(p.z, n.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radical_inverse_known_values() {
        assert_eq!(radical_inverse(2, 0), 0.0);
        assert_eq!(radical_inverse(2, 1), 0.5);
        assert_eq!(radical_inverse(2, 2), 0.25);
        assert_eq!(radical_inverse(2, 3), 0.75);
        assert_eq!(radical_inverse(3, 1), 1.0 / 3.0);
        assert_eq!(radical_inverse(3, 2), 2.0 / 3.0);
        assert_eq!(radical_inverse(3, 3), 1.0 / 9.0);
        // 5 = 12 in base 3, mirrored: 0.21 = 2/3 + 1/9 = 7/9.
        assert_eq!(radical_inverse(3, 5), (7.0f64 / 9.0) as f32);
    }

    #[test]
    fn radical_inverse_is_correctly_rounded() {
        // Compare with an f64 computation where double rounding cannot bite
        // (the f64 quotient is 29 bits more precise; we check the f32 is the
        // nearest to the exact rational by bracketing).
        for k in [1u32, 7, 100, 12345, 999_999, u32::MAX] {
            let f = radical_inverse(3, k) as f64;
            let mut n = k as u64;
            let (mut num, mut den) = (0u128, 1u128);
            while n > 0 {
                num = num * 3 + (n % 3) as u128;
                den *= 3;
                n /= 3;
            }
            let exact = num as f64 / den as f64;
            let ulp = (f as f32).to_bits();
            let lo = f32::from_bits(ulp - 1) as f64;
            let hi = f32::from_bits(ulp + 1) as f64;
            assert!((exact - f).abs() <= (exact - lo).abs() && (exact - f).abs() <= (exact - hi).abs(), "k={k}");
        }
    }

    #[test]
    fn pcg_reference_values() {
        // pcg_hash(0) from the published function: state = 2891336453.
        let state: u32 = 2_891_336_453;
        let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
        assert_eq!(pcg_hash(0), (word >> 22) ^ word);
        assert_ne!(pcg_hash(1), pcg_hash(2));
    }

    #[test]
    fn onb_is_orthonormal_at_the_poles_and_near_them() {
        let normals = [
            Vec3::Z,
            -Vec3::Z,
            Vec3::new(0.0, 0.0, -0.0),
            Vec3::new(1e-7, 0.0, 1.0).normalize(),
            Vec3::new(0.0, 1e-7, -1.0).normalize(),
            Vec3::new(0.3, -0.4, 0.866).normalize(),
            Vec3::X,
            -Vec3::Y,
        ];
        for n in normals {
            let n = if n.length() == 0.0 { -Vec3::Z } else { n };
            let (b1, b2) = onb_duff(n);
            for (a, b) in [(b1, b2), (b1, n), (b2, n)] {
                assert!(a.dot(b).abs() < 1e-6, "n={n:?}");
            }
            for v in [b1, b2] {
                assert!((v.length() - 1.0).abs() < 1e-6, "n={n:?}");
                assert!(v.is_finite());
            }
            // Right-handed: b1 x b2 = n.
            assert!((b1.cross(b2) - n).length() < 1e-5, "n={n:?}");
        }
    }

    #[test]
    fn cosine_samples_are_in_the_hemisphere() {
        for k in 0..256 {
            let d = cosine_hemisphere(halton2(k));
            assert!(d.z >= 0.0);
            assert!((d.length() - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn offset_moves_along_the_normal() {
        for p in [Vec3::ZERO, Vec3::splat(1e6), Vec3::splat(-3.5), Vec3::new(1e-4, -2.0, 40.0)] {
            for n in [Vec3::Y, -Vec3::X, Vec3::new(0.6, 0.0, -0.8)] {
                let o = offset_ray_origin(p, n);
                assert!((o - p).dot(n) > 0.0, "p={p:?} n={n:?}");
            }
        }
    }

    #[test]
    fn scrambled_points_stay_in_the_unit_square() {
        for p in [0u32, 1, 77, u32::MAX] {
            for k in 0..64 {
                let u = sample_point(halton2(k), p, true);
                assert!((0.0..1.0).contains(&u[0]) && (0.0..1.0).contains(&u[1]));
            }
        }
    }
}

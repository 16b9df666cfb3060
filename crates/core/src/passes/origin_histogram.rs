//! The CPU twin of `shaders/origin_histogram.wgsl`: the histogram of the
//! AO ray origins over their box, one origin per hit point, that the
//! quantile origin grid is made from (extension E10; [`crate::origin_grid`]).
//!
//! Inputs are read in the shader's binding order, outputs last.

use super::hit_aabb::hit_origin;
use super::CHUNK;
use crate::keys::{translate_box, KeyParams};
use crate::layout::HitPoint;
use crate::origin_grid::{grid_bin, GRID_BINS, GRID_HISTOGRAM_LEN};
use rayon::prelude::*;

/// `origin_histogram`: per axis, how many hit points' AO ray origins
/// ([`hit_origin`]) fall in each of [`GRID_BINS`] even bins of the box of
/// `params` ([`translate_box`], [`grid_bin`]); [`GRID_HISTOGRAM_LEN`]
/// counts, axis `a`'s bin `b` at `a * GRID_BINS + b`. Every AO ray of a
/// hit has the hit's origin, so these are the rays' counts divided by `N`.
pub fn origin_histogram(params: &KeyParams, points: &[HitPoint]) -> Vec<u32> {
    let count = |mut h: Vec<u32>, p: &HitPoint| {
        let t = translate_box(params, hit_origin(p));
        for (a, &c) in t.iter().enumerate() {
            h[a * GRID_BINS + grid_bin(c) as usize] += 1;
        }
        h
    };
    let merge = |mut a: Vec<u32>, b: Vec<u32>| {
        for (x, y) in a.iter_mut().zip(b) {
            *x += y;
        }
        a
    };
    points
        .par_chunks(CHUNK)
        .map(|c| c.iter().fold(vec![0u32; GRID_HISTOGRAM_LEN], count))
        .reduce(|| vec![0u32; GRID_HISTOGRAM_LEN], merge)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::passes::hit_aabb;
    use crate::passes::tests_support::random_points;

    #[test]
    fn counts_every_hit_once_per_axis_in_its_bin() {
        for (case, &hits) in [0usize, 1, 255, 256, 257, 10_001].iter().enumerate() {
            let points = random_points(hits, case as u64 + 7);
            let (lo, hi) = hit_aabb(&points);
            let params = KeyParams::from_aabb(lo, hi);
            let h = origin_histogram(&params, &points);
            assert_eq!(h.len(), GRID_HISTOGRAM_LEN);
            for a in 0..3 {
                assert_eq!(h[a * GRID_BINS..(a + 1) * GRID_BINS].iter().sum::<u32>() as usize, hits, "axis {a}");
            }
            // The serial count, bin by bin.
            let mut serial = vec![0u32; GRID_HISTOGRAM_LEN];
            for p in &points {
                let t = translate_box(&params, hit_origin(p));
                for a in 0..3 {
                    serial[a * GRID_BINS + grid_bin(t[a]) as usize] += 1;
                }
            }
            assert_eq!(h, serial, "hits={hits}");
        }
    }
}

//! Prefix scans: the CPU twins of the scan passes used by run-length
//! encoding and compress-sort-decompress (spec section 7, paper sections
//! 3.3.1 and 3.3.3), and by the radix sort's digit offsets.
//!
//! All additions wrap (`u32` arithmetic as on the GPU). Inputs come first,
//! outputs last (binding order).

use rayon::prelude::*;

/// The "infinity" marker of the paper's decompression (section 3.3.3): an
/// element of `H` that is not the start of a segment. Ray positions are
/// below `u32::MAX`, so the marker never collides with one.
pub const MARKER: u32 = u32::MAX;

/// Exclusive scan: `output[i] = input[0] + ... + input[i - 1]` (wrapping),
/// `output[0] = 0`; returns the total `input[0] + ... + input[n - 1]`.
///
/// # Panics
/// If `output.len() != input.len()`.
pub fn exclusive_scan(input: &[u32], output: &mut [u32]) -> u32 {
    assert_eq!(input.len(), output.len(), "exclusive_scan: output has the input's length");
    let mut sum = 0u32;
    for (o, &x) in output.iter_mut().zip(input) {
        *o = sum;
        sum = sum.wrapping_add(x);
    }
    sum
}

/// [`exclusive_scan`] in place; returns the total.
pub fn exclusive_scan_in_place(data: &mut [u32]) -> u32 {
    let mut sum = 0u32;
    for x in data.iter_mut() {
        let v = *x;
        *x = sum;
        sum = sum.wrapping_add(v);
    }
    sum
}

/// Inclusive scan: `output[i] = input[0] + ... + input[i]` (wrapping);
/// returns the total.
///
/// # Panics
/// If `output.len() != input.len()`.
pub fn inclusive_scan(input: &[u32], output: &mut [u32]) -> u32 {
    assert_eq!(input.len(), output.len(), "inclusive_scan: output has the input's length");
    let mut sum = 0u32;
    for (o, &x) in output.iter_mut().zip(input) {
        sum = sum.wrapping_add(x);
        *o = sum;
    }
    sum
}

/// Elements per task of [`par_exclusive_scan`].
const PAR_CHUNK: usize = 1 << 16;

/// Multithreaded [`exclusive_scan`] (same result): per-chunk totals,
/// exclusive scan of the totals, then each chunk scanned from its offset
/// (the reduce-then-scan structure of a GPU scan).
///
/// # Panics
/// If `output.len() != input.len()`.
pub fn par_exclusive_scan(input: &[u32], output: &mut [u32]) -> u32 {
    assert_eq!(input.len(), output.len(), "par_exclusive_scan: output has the input's length");
    if input.len() <= PAR_CHUNK {
        return exclusive_scan(input, output);
    }
    let sums: Vec<u32> = input.par_chunks(PAR_CHUNK).map(|c| c.iter().fold(0u32, |a, &x| a.wrapping_add(x))).collect();
    let mut offsets = vec![0u32; sums.len()];
    let total = exclusive_scan(&sums, &mut offsets);
    output.par_chunks_mut(PAR_CHUNK).zip(input.par_chunks(PAR_CHUNK)).zip(offsets.par_iter()).for_each(
        |((out, inp), &off)| {
            let mut sum = off;
            for (o, &x) in out.iter_mut().zip(inp) {
                *o = sum;
                sum = sum.wrapping_add(x);
            }
        },
    );
    total
}

/// The operator of the segmented scan on `(head, value)` pairs, for a tree
/// (GPU) scan: `(f1, v1) . (f2, v2) = (f1 | f2, if f2 { v2 } else { v1 + v2 })`.
/// It is associative; [`inclusive_segmented_scan`] is its sequential fold.
#[inline]
pub fn segmented_combine(a: (bool, u32), b: (bool, u32)) -> (bool, u32) {
    (a.0 | b.0, if b.0 { b.1 } else { a.1.wrapping_add(b.1) })
}

/// The inclusive segmented scan of the paper's decompression (section
/// 3.3.3): segments are delimited by the non-[`MARKER`] elements, which
/// start a segment with their value; a [`MARKER`] counts as 1 inside a
/// segment:
///
/// `output[i] = input[i]` if `input[i] != MARKER`, else `output[i - 1] + 1`
/// (wrapping).
///
/// It is the inclusive scan under [`segmented_combine`] of `(input[i] !=
/// MARKER, if marker { 1 } else { input[i] })` with identity `(false, 0)`, so
/// markers before the first segment start count up from 0 (`1, 2, ...`);
/// decompression never produces them (`H[0]` is always a block start).
///
/// # Panics
/// If `output.len() != input.len()`.
pub fn inclusive_segmented_scan(input: &[u32], output: &mut [u32]) {
    assert_eq!(input.len(), output.len(), "inclusive_segmented_scan: output has the input's length");
    let mut prev = 0u32;
    for (o, &h) in output.iter_mut().zip(input) {
        prev = if h != MARKER { h } else { prev.wrapping_add(1) };
        *o = prev;
    }
}

/// [`inclusive_segmented_scan`] in place.
pub fn inclusive_segmented_scan_in_place(data: &mut [u32]) {
    let mut prev = 0u32;
    for x in data.iter_mut() {
        prev = if *x != MARKER { *x } else { prev.wrapping_add(1) };
        *x = prev;
    }
}

/// Multithreaded [`inclusive_segmented_scan`] (same result), reduce-then-scan
/// with [`segmented_combine`].
///
/// # Panics
/// If `output.len() != input.len()`.
pub fn par_inclusive_segmented_scan(input: &[u32], output: &mut [u32]) {
    assert_eq!(input.len(), output.len(), "par_inclusive_segmented_scan: output has the input's length");
    if input.len() <= PAR_CHUNK {
        return inclusive_segmented_scan(input, output);
    }
    let lift = |h: u32| if h != MARKER { (true, h) } else { (false, 1) };
    let sums: Vec<(bool, u32)> =
        input.par_chunks(PAR_CHUNK).map(|c| c.iter().fold((false, 0), |a, &h| segmented_combine(a, lift(h)))).collect();
    let mut carry = Vec::with_capacity(sums.len());
    let mut acc = (false, 0u32);
    for &s in &sums {
        carry.push(acc);
        acc = segmented_combine(acc, s);
    }
    output.par_chunks_mut(PAR_CHUNK).zip(input.par_chunks(PAR_CHUNK)).zip(carry.par_iter()).for_each(
        |((out, inp), &(_, start))| {
            let mut prev = start;
            for (o, &h) in out.iter_mut().zip(inp) {
                prev = if h != MARKER { h } else { prev.wrapping_add(1) };
                *o = prev;
            }
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_cases() {
        let mut out = [0u32; 4];
        assert_eq!(exclusive_scan(&[3, 1, 4, 1], &mut out), 9);
        assert_eq!(out, [0, 3, 4, 8]);
        assert_eq!(inclusive_scan(&[3, 1, 4, 1], &mut out), 9);
        assert_eq!(out, [3, 4, 8, 9]);
        let mut e: [u32; 0] = [];
        assert_eq!(exclusive_scan(&[], &mut e), 0);
        let h = [7, MARKER, MARKER, 2, MARKER, 0];
        let mut o = [0u32; 6];
        inclusive_segmented_scan(&h, &mut o);
        assert_eq!(o, [7, 8, 9, 2, 3, 0]);
        let mut o2 = [0u32; 3];
        inclusive_segmented_scan(&[MARKER, MARKER, 5], &mut o2);
        assert_eq!(o2, [1, 2, 5]);
    }
}

//! `bitonic_sort`: bitonic sort of `(key, value)` pairs compared
//! lexicographically, padded to a power of two with `(MAX, MAX)` sentinels.
//! CPU twins: [`rayorder_core::sort::bitonic_sort_pairs32`] and
//! [`rayorder_core::sort::bitonic_sort_pairs192`]; with distinct values
//! (slot or block indices) the result is the stable radix sort's.
//!
//! 32-bit keys: the padded length is `m = max(next_pow2(n), LT)` with
//! [`LOCAL_TILE`]` = LT`; every step with `j < LT` runs inside a work group
//! (`local32`: first all `k <= LT`, then after the global steps `j >= LT` of
//! each larger `k` its tail `j < LT`), the others one dispatch per `(k, j)`
//! (`step32`). 192-bit keys: one dispatch per step (`step192`), all six
//! words and the value moved per exchange.
//!
//! The pairs are sorted in scratch buffers of `m` elements (kept between
//! calls) and copied back; one timer entry per sort.

use crate::bindings::{read_write, uniform as uniform_binding, Binding, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{storage, uniform, Arg, Kernel, PassTimer};
use crate::passes::{SortPairs192, SortPairs32};
use bytemuck::{Pod, Zeroable};
use std::sync::Mutex;

/// Elements per work group tile of `local32`.
pub const LOCAL_TILE: u32 = 2048;
/// Threads per work group.
const BWG: u32 = 256;

/// The bindings of the 32-bit entries.
const PAIRS32: &[Binding] = &[uniform_binding(0, "params"), read_write(1, "keys"), read_write(2, "values")];

/// The bindings of the 192-bit entries (`keys` holds word 0).
const PAIRS192: &[Binding] = &[
    uniform_binding(0, "params"),
    read_write(1, "keys"),
    read_write(2, "values"),
    read_write(3, "word1"),
    read_write(4, "word2"),
    read_write(5, "word3"),
    read_write(6, "word4"),
    read_write(7, "word5"),
];

/// `bitonic_sort.wgsl:fill32`.
pub const FILL32: KernelDecl = KernelDecl { file: "bitonic_sort.wgsl", entry: "fill32", bindings: PAIRS32 };
/// `bitonic_sort.wgsl:step32`.
pub const STEP32: KernelDecl = KernelDecl { file: "bitonic_sort.wgsl", entry: "step32", bindings: PAIRS32 };
/// `bitonic_sort.wgsl:local32`.
pub const LOCAL32: KernelDecl = KernelDecl { file: "bitonic_sort.wgsl", entry: "local32", bindings: PAIRS32 };
/// `bitonic_sort.wgsl:fill192`.
pub const FILL192: KernelDecl = KernelDecl { file: "bitonic_sort.wgsl", entry: "fill192", bindings: PAIRS192 };
/// `bitonic_sort.wgsl:step192`.
pub const STEP192: KernelDecl = KernelDecl { file: "bitonic_sort.wgsl", entry: "step192", bindings: PAIRS192 };

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] = &[&FILL32, &STEP32, &LOCAL32, &FILL192, &STEP192];

/// The uniform, mirrored by `BitonicParams` in `shaders/bitonic_sort.wgsl`
/// (size and offsets checked by `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct BitonicParams {
    /// Real elements.
    pub n: u32,
    /// Padded elements (a power of two).
    pub m: u32,
    /// Step `k` (local: the first `k`).
    pub k: u32,
    /// Step `j` (local: the last `k`).
    pub j: u32,
}

/// The compiled bitonic sort.
pub struct BitonicSort {
    fill32: Kernel,
    step32: Kernel,
    local32: Kernel,
    fill192: Kernel,
    step192: Kernel,
    scratch: Mutex<Vec<wgpu::Buffer>>,
}

fn padded(n: u32) -> Result<u32, GpuError> {
    n.checked_next_power_of_two()
        .map(|m| m.max(LOCAL_TILE))
        .ok_or_else(|| GpuError::Limits(format!("bitonic sort of {n} pairs: the padded length overflows u32")))
}

impl BitonicSort {
    /// Compiles the sort.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        let k = |decl: &'static KernelDecl| Kernel::new(ctx, decl);
        Ok(BitonicSort {
            fill32: k(&FILL32)?,
            step32: k(&STEP32)?,
            local32: k(&LOCAL32)?,
            fill192: k(&FILL192)?,
            step192: k(&STEP192)?,
            scratch: Mutex::new(Vec::new()),
        })
    }

    /// `count` scratch buffers of at least `m` elements.
    fn scratch(&self, ctx: &GpuContext, m: u32, count: usize) -> Vec<wgpu::Buffer> {
        let mut guard = self.scratch.lock().unwrap_or_else(|e| e.into_inner());
        let bytes = m as u64 * 4;
        if guard.len() < count || guard.iter().take(count).any(|b| b.size() < bytes) {
            *guard = (0..count.max(guard.len())).map(|_| storage(ctx, "bitonic scratch", bytes)).collect();
        }
        guard[..count].to_vec()
    }

    fn check(ctx: &GpuContext, m: u32, n: u32, buffers: &[&wgpu::Buffer]) -> Result<(), GpuError> {
        let bytes = m as u64 * 4;
        if bytes > ctx.max_binding_bytes() {
            return Err(GpuError::Limits(format!(
                "bitonic sort of {n} pairs pads to {m} elements: {bytes}-byte bindings exceed the device's {}",
                ctx.max_binding_bytes()
            )));
        }
        for b in buffers {
            if b.size() < n as u64 * 4 {
                return Err(GpuError::Limits(format!("a {}-byte buffer cannot hold {n} sort elements", b.size())));
            }
        }
        Ok(())
    }

    /// Sorts the first `n` pairs of `(keys, values)` in place by `(key,
    /// value)`. One timer entry, `"bitonic_sort32"`.
    pub fn sort_pairs32(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: SortPairs32<'_>,
        n: u32,
    ) -> Result<(), GpuError> {
        let SortPairs32 { keys, values } = b;
        let m = padded(n)?;
        Self::check(ctx, m, n, &[keys, values])?;
        if n < 2 {
            return Ok(());
        }
        let s = self.scratch(ctx, m, 2);
        let bytes = n as u64 * 4;
        timer.encoder().copy_buffer_to_buffer(keys, 0, &s[0], 0, bytes);
        timer.encoder().copy_buffer_to_buffer(values, 0, &s[1], 0, bytes);
        let mut steps: Vec<(&Kernel, wgpu::BindGroup, u32)> = Vec::new();
        let mut keep = Vec::new();
        let mut push = |kernel: &'static str, p: BitonicParams, groups: u32, steps: &mut Vec<_>| {
            let u = uniform(ctx, "bitonic params", &p);
            let k = match kernel {
                "fill" => &self.fill32,
                "step" => &self.step32,
                _ => &self.local32,
            };
            let bind = k.bind(ctx, &[("params", (&u).into()), ("keys", (&s[0]).into()), ("values", (&s[1]).into())])?;
            steps.push((k, bind, groups));
            keep.push(u);
            Ok::<(), GpuError>(())
        };
        push("fill", BitonicParams { n, m, k: 0, j: 0 }, (m - n).div_ceil(BWG), &mut steps)?;
        let tiles = m / LOCAL_TILE;
        push("local", BitonicParams { n, m, k: 2, j: LOCAL_TILE }, tiles, &mut steps)?;
        let mut k = 2 * LOCAL_TILE;
        while k <= m {
            let mut j = k / 2;
            while j >= LOCAL_TILE {
                push("step", BitonicParams { n, m, k, j }, (m / 2).div_ceil(BWG), &mut steps)?;
                j /= 2;
            }
            push("local", BitonicParams { n, m, k, j: k }, tiles, &mut steps)?;
            k *= 2;
        }
        timer.pass("bitonic_sort32", n as u64, |pass| {
            for (k, b, g) in &steps {
                k.dispatch(pass, b, *g);
            }
        });
        timer.encoder().copy_buffer_to_buffer(&s[0], 0, keys, 0, bytes);
        timer.encoder().copy_buffer_to_buffer(&s[1], 0, values, 0, bytes);
        Ok(())
    }

    /// Sorts the first `n` values by `(192-bit key, value)`, the key held
    /// in six word buffers (word 0 least significant), in place: the words
    /// and the values end sorted. One timer entry, `"bitonic_sort192"`.
    pub fn sort_pairs192(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: SortPairs192<'_>,
        n: u32,
    ) -> Result<(), GpuError> {
        let SortPairs192 { words: key_words, values } = b;
        let m = padded(n)?;
        let mut all = key_words.to_vec();
        all.push(values);
        Self::check(ctx, m, n, &all)?;
        if n < 2 {
            return Ok(());
        }
        let s = self.scratch(ctx, m, 7);
        // Scratch order: word0 (`keys`), values, word1 .. word5.
        let originals = [key_words[0], values, key_words[1], key_words[2], key_words[3], key_words[4], key_words[5]];
        let bytes = n as u64 * 4;
        for (src, dst) in originals.iter().zip(&s) {
            timer.encoder().copy_buffer_to_buffer(src, 0, dst, 0, bytes);
        }
        let mut steps: Vec<(&Kernel, wgpu::BindGroup, u32)> = Vec::new();
        let mut keep = Vec::new();
        let names = ["keys", "values", "word1", "word2", "word3", "word4", "word5"];
        let bind = |k: &Kernel, u: &wgpu::Buffer| {
            let mut args: Vec<(&str, Arg<'_>)> = vec![("params", u.into())];
            args.extend(names.iter().zip(&s).map(|(&name, b)| (name, b.into())));
            k.bind(ctx, &args)
        };
        let u = uniform(ctx, "bitonic params", &BitonicParams { n, m, k: 0, j: 0 });
        steps.push((&self.fill192, bind(&self.fill192, &u)?, (m - n).div_ceil(BWG)));
        keep.push(u);
        let mut k = 2;
        while k <= m {
            let mut j = k / 2;
            while j >= 1 {
                let u = uniform(ctx, "bitonic params", &BitonicParams { n, m, k, j });
                steps.push((&self.step192, bind(&self.step192, &u)?, (m / 2).div_ceil(BWG)));
                keep.push(u);
                j /= 2;
            }
            k *= 2;
        }
        timer.pass("bitonic_sort192", n as u64, |pass| {
            for (k, b, g) in &steps {
                k.dispatch(pass, b, *g);
            }
        });
        for (src, dst) in s.iter().zip(originals) {
            timer.encoder().copy_buffer_to_buffer(src, 0, dst, 0, bytes);
        }
        Ok(())
    }
}

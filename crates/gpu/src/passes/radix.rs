//! `radix_sort`: stable LSD radix sort of `(u32 key, u32 value)` pairs on
//! the GPU, 8-bit digits, and of 192-bit keys held as six word buffers.
//! CPU twins: [`rayorder_core::sort::radix_sort_pairs32`] and
//! [`rayorder_core::sort::radix_sort_pairs192`] (same permutation).
//!
//! # Structure
//!
//! Per digit pass (`shaders/radix_sort.wgsl`): `upsweep` writes per-tile
//! digit histograms digit-major (`hist[d * tiles + tile]`), the
//! [`ExclusiveScan`] of that array gives every (digit, tile) its output
//! offset, and `downsweep` scatters each tile stably. A tile is 8 lanes x
//! [`RUN`] contiguous items per lane. In the upsweep each lane counts its
//! digits into its own column of a `256 x 8` workgroup table (keys read as
//! vec4s), records each item's rank among its lane's items of the same
//! digit (the count before it, stored as vec4s in a scratch `ranks`
//! buffer), and after one barrier stores the tile's per-lane counts, 16
//! bits each, as one vec4 per digit (`lanecnt`). The downsweep turns
//! `lanecnt` and the scanned offsets into each lane's start per digit (one
//! barrier, no recount) and places item `i` at `start[digit][lane] +
//! ranks[i]` (keys, values and ranks read as vec4s): stable by
//! construction, no per-item barrier and no per-item read-modify-write of
//! workgroup memory. When `lanecnt` would exceed one binding (tiny runs,
//! e.g. the tests' 8-pair tiles) a uniform flag makes the downsweep recount
//! its run instead.
//!
//! The 32-bit sort always runs 4 passes (an even count: the result ends in
//! the caller's buffers). The 192-bit sort keeps a slot permutation `idx`
//! (initially the identity): for each word `w` of the caller's `words`
//! list (least significant first) it gathers `cur[i] = word_w[idx[i]]` and
//! runs the 4 byte passes on `(cur, idx)`; finally `values = values[idx]`.
//! So only one key word moves per pass, and the word buffers (67 MB each for
//! 16.7M rays) are read but never written.
//!
//! # What was tried (lavapipe, 2 CPU threads, 16.7M pairs)
//!
//! * The naive 4-bit LSD version measured before this one: 1.55 s.
//! * This design (8-lane work groups = one SIMD row, so a barrier switches
//!   no coroutines; 512-item runs per lane; per-lane counts in workgroup
//!   memory; the downsweep recounts instead of storing per-lane counts):
//!   about 1.1 s for 16.7M pairs with CPU `par_radix_sort_pairs32` at
//!   230-330 ms in the same run (3.4-4.7x; the machine was shared, load
//!   about 3 on 2 cores, so both sides varied up to 2x between runs).
//! * Runs of 128 items per lane: 1.75 s (more tiles, more histogram scan);
//!   2048: the same as 512.
//! * Without shader bounds checks (`with_options(.., false)`, a trusted
//!   shader module): no gain measured (within the noise, if anything
//!   slower), so the default keeps them.
//! * Since then (same machine, shared with other jobs: load 4-6 on 2 cores,
//!   so GPU times varied about 30% between runs; ratios are against the CPU
//!   sort of the same run). Baseline at the start of this round: 2255 ms vs
//!   396 ms CPU (5.7x); on a quiet machine it had given 1049 vs 216 (4.9x).
//!   - vec4 loads of keys/values + per-lane counts stored by the upsweep
//!     (`lanecnt`, the downsweep no longer recounts): 1560 ms vs 401 (3.9x).
//!     Per kernel (4 passes): upsweep 430 ms, scan 34, downsweep 1150.
//!   - Workgroup atomics (`atomicAdd` on the lane's own `cnt` entry instead
//!     of a load and a store): much slower, 2865 ms (7.2x); reverted.
//!   - 1-lane work groups (hoping the accesses become uniform): 10.4 s
//!     (18x); reverted. Making `WG` an override (even at 8) also measured
//!     slower, so it stays a const.
//!   - Per-item ranks stored by the upsweep (downsweep: one gather of the
//!     lane's start instead of a load+store of `cnt` per item): RUN 512
//!     1578 ms (4.0x), 1024 1327 (3.3x), 2048 1250-1376 (2.9-3.4x), 4096
//!     1198-1266 (2.7-3.1x), 8192 1259 (2.9x). RUN = 4096 is the default:
//!     upsweep about 310-360 ms, scan 5-8, downsweep 880-900 for 4 passes;
//!     the downsweep's two scattered stores and one scattered gather per
//!     item now dominate.
//!   - Final check, back to back in one session (load about 4.7): new
//!     1288 ms vs CPU 468 (2.75x), old code 2140 vs 387 (5.53x), new again
//!     1212 vs 434 (2.79x); a last run of the final code 1276 vs 402
//!     (3.17x). So about 2.8-3.2x under this load: at the 3x bound, not
//!     safely inside it.
//!   - An interleaved `(key, value)` scratch (passes 0 and 2 scatter one
//!     vec2 per item into it, passes 1 and 3 read it as vec4s): 1269 and
//!     1254 ms vs 431 and 410 (2.95x, 3.06x): no gain; reverted.
//!   - Bounds checks off (`with_options(.., false)`): still within the
//!     noise (1148 vs 1198, 1232 vs 1376, 1507 vs 1327 ms), default kept.
//!   - 11-bit digits, 3 passes (16-bit lane counts packed two to a word to
//!     fit lavapipe's 32 KiB of workgroup memory, start positions in global
//!     memory, a final copy for the odd pass count): correct, but 10-25%
//!     slower than 4 x 8 bits back to back (median 1465 vs 1310 ms): 2048
//!     digits x 8 lanes x 2 arrays spread a tile's writes over ~32K targets
//!     against 4K. A variant that sorted each lane's run locally first was
//!     2.2x slower still. Reverted.
//!   - On a quiet machine the kept version took 748 ms against 232 ms for
//!     the CPU (3.23x).
//!   - Ranks stored in 16 bits, two per word (`ranks` is a vec2 per 4
//!     items; RUN rounded to a multiple of 4 so no two lanes share a word):
//!     half the ranks traffic and scratch. With `sort_speed` now
//!     alternating GPU and CPU runs and taking medians of 7 (so load hits
//!     both sides alike): 607 ms vs 224 (2.71x) and 651 vs 241 (2.70x);
//!     the previous 32-bit ranks in the same session 652 vs 257 (2.54x):
//!     the same within noise, so the gain is the memory (8 bytes per 4
//!     items instead of 16). Both at 2.5-2.7x: inside the 3x target.
//! * Not tried yet: skipping constant digits (random keys have none, so it
//!   would not show in `sort_speed`), 4-lane work groups with start
//!   positions in workgroup memory, a subgroup path.

use crate::bindings::{read_write, uniform as uniform_binding, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{storage, uniform, Arg, Kernel, PassTimer};
use crate::passes::scan::ExclusiveScan;
use crate::passes::{SortPairs192, SortPairs32};
use bytemuck::{Pod, Zeroable};
use std::sync::Mutex;

/// Lanes per work group of `radix_sort.wgsl`.
pub const WG: u32 = 8;
/// Items per lane (the default of the shader's `RUN` override).
pub const RUN: u32 = 4096;
/// The largest items per lane: the upsweep stores per-lane digit counts
/// and ranks in 16 bits. Larger runs are clamped to it.
pub const MAX_RUN: u32 = 65_532;
/// The words of the spec's 192-bit keys that can be non-zero (word 5 is
/// always 0).
pub const SPEC192_WORDS: [usize; 5] = [0, 1, 2, 3, 4];

/// `radix_sort.wgsl:upsweep`.
pub const UPSWEEP: KernelDecl = KernelDecl {
    file: "radix_sort.wgsl",
    entry: "upsweep",
    bindings: &[
        uniform_binding(0, "params"),
        read_write(1, "keys_in"),
        read_write(2, "hist"),
        read_write(6, "keys_in4"),
        read_write(8, "lanecnt"),
        read_write(9, "ranks"),
    ],
};

/// `radix_sort.wgsl:downsweep`.
pub const DOWNSWEEP: KernelDecl = KernelDecl {
    file: "radix_sort.wgsl",
    entry: "downsweep",
    bindings: &[
        uniform_binding(0, "params"),
        read_write(1, "keys_in"),
        read_write(2, "values_in"),
        read_write(3, "offsets"),
        read_write(4, "keys_out"),
        read_write(5, "values_out"),
        read_write(6, "keys_in4"),
        read_write(7, "values_in4"),
        read_write(8, "lanecnt"),
        read_write(9, "ranks"),
    ],
};

/// `radix_sort.wgsl:gather`.
pub const GATHER: KernelDecl = KernelDecl {
    file: "radix_sort.wgsl",
    entry: "gather",
    bindings: &[
        uniform_binding(0, "params"),
        read_write(1, "gather_src"),
        read_write(2, "gather_idx"),
        read_write(3, "gather_dst"),
    ],
};

/// `radix_sort.wgsl:iota`.
pub const IOTA: KernelDecl = KernelDecl {
    file: "radix_sort.wgsl",
    entry: "iota",
    bindings: &[uniform_binding(0, "params"), read_write(1, "iota_dst")],
};

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] = &[&UPSWEEP, &DOWNSWEEP, &GATHER, &IOTA];

/// The per-pass uniform, mirrored by `RadixParams` in
/// `shaders/radix_sort.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct RadixParams {
    /// Pairs.
    pub n: u32,
    /// Bit shift of the digit.
    pub shift: u32,
    /// Tiles (work groups).
    pub tiles: u32,
    /// 1 when the per-lane counts would not fit one binding (tiny runs):
    /// the downsweep then recounts its run instead of reading them.
    pub recount: u32,
}

/// Scratch buffers, kept between calls (grown to the largest `n`).
#[derive(Clone)]
struct Scratch {
    cap: u32,
    keys: wgpu::Buffer,
    values: wgpu::Buffer,
    cur: wgpu::Buffer,
    idx: wgpu::Buffer,
    ranks: wgpu::Buffer,
}

/// One recorded dispatch: a kernel, its bind group and its work-group count.
type Step<'a> = (&'a Kernel, wgpu::BindGroup, u32);

fn dispatch_steps(pass: &mut wgpu::ComputePass<'_>, steps: &[Step<'_>]) {
    for (kernel, bind, groups) in steps {
        kernel.dispatch(pass, bind, *groups);
    }
}

/// The compiled radix sort.
pub struct RadixSort {
    upsweep: Kernel,
    downsweep: Kernel,
    gather: Kernel,
    iota: Kernel,
    scan: ExclusiveScan,
    run: u32,
    scratch: Mutex<Option<Scratch>>,
}

impl RadixSort {
    /// Compiles the sort with the default tile (8 x [`RUN`] items).
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Self::with_run(ctx, RUN)
    }

    /// Compiles the sort with `run` items per lane (tile `8 * run`); small
    /// runs let a test reach past 65,535 work groups with few pairs. `run`
    /// is rounded up to a multiple of 4 (runs start on whole vec4s, so no
    /// two lanes share a packed rank word) and clamped to `4..=`[`MAX_RUN`].
    pub fn with_run(ctx: &GpuContext, run: u32) -> Result<Self, GpuError> {
        Self::with_options(ctx, run, true)
    }

    /// [`RadixSort::with_run`], choosing whether the upsweep and downsweep
    /// kernels keep the shader runtime bounds checks (the default keeps
    /// them: dropping them measured no gain on lavapipe, see the module
    /// docs; `false` builds them with `create_shader_module_trusted`).
    pub fn with_options(ctx: &GpuContext, run: u32, bounds_checks: bool) -> Result<Self, GpuError> {
        let run = run.clamp(4, MAX_RUN).next_multiple_of(4);
        let c = [("RUN", run as f64)];
        let k = |decl: &'static KernelDecl| Kernel::with_constants(ctx, decl, &c);
        // The sweeps without runtime bounds checks are sound because every
        // index they form is in range by construction: the host checks that
        // the buffers hold `n` elements, `cnt` indices are
        // `digit * 8 + lane < 2048`, histogram and `lanecnt` indices are
        // `< 256 * tiles` (`lanecnt` unused when recounting), `ranks` indices
        // `< ceil(n / 4)` (its buffer is sized so), the vec4 views are read
        // only for whole vec4s below `n`, and scatter positions are exclusive
        // offsets of histograms of the very keys being scattered, hence `< n`.
        let sweep = |decl: &'static KernelDecl| {
            if bounds_checks {
                k(decl)
            } else {
                // SAFETY: the in-bounds argument above.
                unsafe { Kernel::with_constants_unchecked(ctx, decl, &c) }
            }
        };
        Ok(RadixSort {
            upsweep: sweep(&UPSWEEP)?,
            downsweep: sweep(&DOWNSWEEP)?,
            gather: k(&GATHER)?,
            iota: k(&IOTA)?,
            scan: ExclusiveScan::new(ctx)?,
            run,
            scratch: Mutex::new(None),
        })
    }

    /// Pairs per tile (work group).
    pub fn tile(&self) -> u32 {
        WG * self.run
    }

    fn scratch(&self, ctx: &GpuContext, n: u32) -> Scratch {
        let mut guard = self.scratch.lock().unwrap_or_else(|e| e.into_inner());
        match &*guard {
            Some(s) if s.cap >= n => s.clone(),
            _ => {
                let bytes = n as u64 * 4;
                let s = Scratch {
                    cap: n,
                    keys: storage(ctx, "radix scratch keys", bytes),
                    values: storage(ctx, "radix scratch values", bytes),
                    cur: storage(ctx, "radix cur key word", bytes),
                    idx: storage(ctx, "radix idx", bytes),
                    ranks: storage(ctx, "radix ranks", n.div_ceil(4) as u64 * 8),
                };
                *guard = Some(s.clone());
                s
            }
        }
    }

    fn check(ctx: &GpuContext, n: u32, buffers: &[&wgpu::Buffer]) -> Result<(), GpuError> {
        let bytes = n as u64 * 4;
        if bytes > ctx.max_binding_bytes() {
            return Err(GpuError::Limits(format!(
                "sorting {n} pairs needs {bytes}-byte bindings; the device allows {}",
                ctx.max_binding_bytes()
            )));
        }
        for b in buffers {
            if b.size() < bytes {
                return Err(GpuError::Limits(format!("a {}-byte buffer cannot hold {n} sort elements", b.size())));
            }
        }
        Ok(())
    }

    /// The 4 byte passes over `(keys, values)` with the scratch's `(keys,
    /// values)` as the other pair and its `ranks` (the result ends in
    /// `(keys, values)`).
    fn passes32<'a>(
        &'a self,
        ctx: &GpuContext,
        (steps, keep): (&mut Vec<Step<'a>>, &mut Vec<wgpu::Buffer>),
        pairs: SortPairs32<'_>,
        s: &Scratch,
        n: u32,
    ) -> Result<(), GpuError> {
        let SortPairs32 { keys, values } = pairs;
        let (tk, tv, ranks) = (&s.keys, &s.values, &s.ranks);
        let tiles = n.div_ceil(self.tile());
        let hist = storage(ctx, "radix histograms", tiles as u64 * 256 * 4);
        let lanecnt_bytes = tiles as u64 * 256 * 16;
        let recount = lanecnt_bytes > ctx.max_binding_bytes();
        let lanecnt = storage(ctx, "radix lane counts", if recount { 16 } else { lanecnt_bytes });
        let total = storage(ctx, "radix total", 4);
        // The vec4 views need 16-byte bindings; a buffer under 16 bytes
        // holds fewer than 4 pairs, so the shader never reads its vec4 view
        // and a dummy stands in.
        let dummy = storage(ctx, "radix dummy vec4", 16);
        for pass in 0..4u32 {
            let (ik, iv, ok, ov) = if pass % 2 == 0 { (keys, values, tk, tv) } else { (tk, tv, keys, values) };
            let ik4 = if ik.size() >= 16 { ik } else { &dummy };
            let iv4 = if iv.size() >= 16 { iv } else { &dummy };
            let u = uniform(ctx, "radix params", &RadixParams { n, shift: 8 * pass, tiles, recount: recount as u32 });
            let up = self.upsweep.bind(
                ctx,
                &[
                    ("params", (&u).into()),
                    ("keys_in", ik.into()),
                    ("hist", (&hist).into()),
                    ("keys_in4", ik4.into()),
                    ("lanecnt", (&lanecnt).into()),
                    ("ranks", ranks.into()),
                ],
            )?;
            steps.push((&self.upsweep, up, tiles));
            let (scan_steps, scan_bufs) = self.scan.plan(ctx, &hist, &hist, tiles * 256, Some(&total))?.into_parts();
            steps.extend(scan_steps);
            keep.extend(scan_bufs);
            let down = self.downsweep.bind(
                ctx,
                &[
                    ("params", (&u).into()),
                    ("keys_in", ik.into()),
                    ("values_in", iv.into()),
                    ("offsets", (&hist).into()),
                    ("keys_out", ok.into()),
                    ("values_out", ov.into()),
                    ("keys_in4", ik4.into()),
                    ("values_in4", iv4.into()),
                    ("lanecnt", (&lanecnt).into()),
                    ("ranks", ranks.into()),
                ],
            )?;
            steps.push((&self.downsweep, down, tiles));
            keep.push(u);
        }
        keep.push(hist);
        keep.push(lanecnt);
        keep.push(dummy);
        keep.push(total);
        Ok(())
    }

    /// Sorts the first `n` pairs of `(keys, values)` in place, stably by
    /// key (the permutation of
    /// [`radix_sort_pairs32`](rayorder_core::sort::radix_sort_pairs32)).
    /// One timer entry, `"radix_sort32"`.
    pub fn sort_pairs32(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: SortPairs32<'_>,
        n: u32,
    ) -> Result<(), GpuError> {
        let SortPairs32 { keys, values } = b;
        Self::check(ctx, n, &[keys, values])?;
        if n < 2 {
            return Ok(());
        }
        let s = self.scratch(ctx, n);
        let mut steps = Vec::new();
        let mut keep = Vec::new();
        self.passes32(ctx, (&mut steps, &mut keep), SortPairs32 { keys, values }, &s, n)?;
        timer.pass("radix_sort32", n as u64, |pass| dispatch_steps(pass, &steps));
        Ok(())
    }

    /// Sorts the first `n` values stably by the 192-bit keys held in the
    /// six word buffers (word 0 least significant), using only the words
    /// listed in `words` (least significant first; [`SPEC192_WORDS`] for the
    /// spec's keys, whose word 5 is always 0): the values end permuted in
    /// place (the permutation of
    /// [`radix_sort_pairs192`](rayorder_core::sort::radix_sort_pairs192));
    /// the word buffers are not modified. One timer entry, `"radix_sort192"`.
    pub fn sort_pairs192(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: SortPairs192<'_>,
        n: u32,
        words: &[usize],
    ) -> Result<(), GpuError> {
        let SortPairs192 { words: key_words, values } = b;
        let mut all = key_words.to_vec();
        all.push(values);
        Self::check(ctx, n, &all)?;
        if let Some(&w) = words.iter().find(|&&w| w >= 6) {
            return Err(GpuError::Limits(format!("192-bit keys have words 0..6, not {w}")));
        }
        if n < 2 || words.is_empty() {
            return Ok(());
        }
        let s = self.scratch(ctx, n);
        let mut steps: Vec<Step<'_>> = Vec::new();
        let mut keep = Vec::new();
        let groups = n.div_ceil(256);
        let u = uniform(ctx, "radix params", &RadixParams { n, shift: 0, tiles: 0, recount: 0 });
        let iota = self.iota.bind(ctx, &[("params", (&u).into()), ("iota_dst", (&s.idx).into())])?;
        steps.push((&self.iota, iota, groups));
        let gather = |src: &wgpu::Buffer, dst: &wgpu::Buffer| {
            let args: [(&str, Arg<'_>); 4] = [
                ("params", (&u).into()),
                ("gather_src", src.into()),
                ("gather_idx", (&s.idx).into()),
                ("gather_dst", dst.into()),
            ];
            self.gather.bind(ctx, &args)
        };
        for &w in words {
            steps.push((&self.gather, gather(key_words[w], &s.cur)?, groups));
            self.passes32(ctx, (&mut steps, &mut keep), SortPairs32 { keys: &s.cur, values: &s.idx }, &s, n)?;
        }
        // values = values[idx], through the scratch keys.
        steps.push((&self.gather, gather(values, &s.keys)?, groups));
        keep.push(u);
        timer.pass("radix_sort192", n as u64, |pass| dispatch_steps(pass, &steps));
        timer.encoder().copy_buffer_to_buffer(&s.keys, 0, values, 0, n as u64 * 4);
        Ok(())
    }
}

//! `radix_sort`: stable LSD radix sort of `(u32 key, u32 value)` pairs on
//! the GPU, 8-bit digits, and of 192-bit keys held as six word buffers.
//! CPU twins: [`rayorder_core::sort::radix_sort_pairs32`] and
//! [`rayorder_core::sort::radix_sort_pairs192`] (same permutation).
//!
//! # Structure (reduce-then-scan; no work group waits for another)
//!
//! Per sort of one key word (`shaders/radix_sort.wgsl`):
//!
//! 1. `varying_bits` reads the keys once and ORs every key and every
//!    key's complement; `plan` (one invocation) keeps the digits with a
//!    bit that varies, least significant first, and writes the indirect
//!    dispatch arguments of up to four digit passes ("slots") and of the
//!    final copy. A digit whose histogram would have one non-empty bucket
//!    is the same byte in every key, so its stable pass is the identity and
//!    is skipped; keys with fewer significant bits sort only those. Two
//!    ORs answer exactly the question a whole histogram per digit would
//!    (is one bucket non-empty?) at the cost of a vec4 read, with no
//!    per-item counter update; the per-tile histograms each pass needs
//!    are the upsweep's. [`RadixPasses`] reads back how many passes ran
//!    (a frame sums them into the report's `sort_passes`).
//! 2. Per slot: `upsweep` writes per-tile digit histograms digit-major
//!    (`hist[d * tiles + tile]`), the [`ExclusiveScan`] of that array gives
//!    every (digit, tile) its output offset, and `downsweep` scatters each
//!    tile stably. A tile is 8 lanes x [`RUN`] contiguous items per lane.
//!    In the upsweep each lane counts its digits into its own column of a
//!    `256 x 8` workgroup table (keys read as vec4s), records each item's
//!    rank among its lane's items of the same digit (16 bits, eight per
//!    vec4 of the `counts` scratch), and after one barrier stores the
//!    tile's per-lane counts, 16 bits each, as one vec4 per digit (the
//!    second region of `counts`). The downsweep turns those and the scanned
//!    offsets into each lane's start per digit (one barrier) and places
//!    item `i` at `start[digit][lane] + rank[i]`: stable by construction,
//!    no per-item barrier, no per-item read-modify-write of workgroup
//!    memory, no subgroup operation (so no assumption on its width). When
//!    the lane counts would exceed one binding (tiny runs, e.g. the tests'
//!    8-pair tiles) a uniform flag makes the downsweep recount its run.
//! 3. The slots ping-pong between the caller's pair and a scratch pair;
//!    after an odd number of passes `copy_back` (dispatched with 0 work
//!    groups otherwise) moves the result into the caller's buffers.
//!
//! Each kernel binds at most 7 storage buffers and 8 KiB of workgroup
//! memory, with at most 256 invocations (the WebGPU defaults are 8, 16 KiB
//! and 256). The pair buffers are read as vec4s, so they must hold whole
//! vec4s past `n` (`ceil(n / 4) * 16` bytes); a caller's buffer that does
//! not is copied into scratch first and back after (two buffer copies).
//!
//! The 192-bit sort keeps a slot permutation `idx` (initially the
//! identity): for each word `w` of the caller's `words` list (least
//! significant first) it gathers `cur[i] = word_w[idx[i]]` and runs the
//! digit passes that vary on `(cur, idx)`; finally `values = values[idx]`.
//! So only one key word moves per pass, the word buffers (67 MB each for
//! 16.7M rays) are read but never written, and a word whose bytes never
//! vary costs its gather and one read.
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
//! * Issue 12 round (this version; lavapipe, same machine, medians of 5,
//!   GPU and CPU alternating; the machine was shared, so the same binary
//!   varied about 25% between runs and only ratios of one run are quoted):
//!   - Constant digits skipped (`varying_bits` + `plan`, indirect
//!     dispatch): random keys with a constant low byte sort in 3 passes,
//!     3.7-4.5x the CPU (666-770 ms); random keys 4.1-4.8x (680-990 ms),
//!     against 3.7-4.9x (657-927 ms) for the previous version in the same
//!     session: the same speed. The extra read of the keys costs 12-36 ms.
//!   - Ranks packed eight to a vec4 (8 items per loop step, two vec4 loads
//!     of keys and of values), the scalar views dropped so that no kernel
//!     binds more than 7 storage buffers: no measurable change.
//!   - Where the time goes (4 passes, 16.7M random pairs, each kernel in
//!     its own timed pass): upsweep 106-151 ms, scans 3-5, downsweep
//!     390-478 ms, `varying_bits` 12-36. With keys whose digits take only
//!     2-16 values (masks 0x0f0f0f0f, 0x03030303, 0x01010101) the
//!     downsweep of the previous version fell from 570-750 to 270-310 ms:
//!     about 60% of the downsweep is the memory system absorbing 8 lanes x
//!     256 digits x 2 arrays of interleaved scattered stores, the rest the
//!     lane-by-lane cost of one workgroup gather and two scattered stores
//!     per item.
//!   - Sizes that stay in cache (measured under load): 262,144 pairs 18 ms
//!     against 2.4 ms on the CPU (7.6x), 1M 71 ms against 14 ms (5.0x).
//!     Per item the GPU sort costs 40-70 ns at every size from 262K to
//!     16.7M pairs, the CPU 9-14 ns. So an MSD-first variant that sorts each bucket in cache (what
//!     `par_radix_sort_pairs` does on the CPU) would gain little here: the
//!     gap is lavapipe's per-lane emulation of scattered memory access.
//!   - Unchecked sweeps (`with_options(.., false)`): within the noise
//!     again (random32 1337 vs 1774 ms, 1526 vs 1891 in two runs, the
//!     unchecked one slower), default kept.
//!   - The target (GPU at most 1.5x the CPU radix sort) is not met.
//! * Not tried yet: 4-lane work groups with start positions in workgroup
//!   memory, a subgroup path (warp-level multisplit ranking), an
//!   interleaved (key, value) layout written as one vec2 per item.

use crate::bindings::{read, read_write, uniform as uniform_binding, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{fill_noise, read_buffer, storage, uniform, Arg, Kernel, PassTimer, STORAGE};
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
pub const MAX_RUN: u32 = 65_528;
/// The digit passes of a 32-bit key word.
pub const DIGITS: u32 = 4;
/// The words of the spec's 192-bit keys that can be non-zero (word 5 is
/// always 0).
pub const SPEC192_WORDS: [usize; 5] = [0, 1, 2, 3, 4];

/// `radix_sort.wgsl:upsweep`.
pub const UPSWEEP: KernelDecl = KernelDecl {
    file: "radix_sort.wgsl",
    entry: "upsweep",
    bindings: &[
        uniform_binding(0, "params"),
        read(1, "keys_in4"),
        read_write(3, "hist"),
        read_write(6, "counts"),
        read(7, "plan_in"),
    ],
};

/// `radix_sort.wgsl:downsweep`.
pub const DOWNSWEEP: KernelDecl = KernelDecl {
    file: "radix_sort.wgsl",
    entry: "downsweep",
    bindings: &[
        uniform_binding(0, "params"),
        read(1, "keys_in4"),
        read(2, "values_in4"),
        read(3, "offsets"),
        read_write(4, "keys_out"),
        read_write(5, "values_out"),
        read_write(6, "counts"),
        read(7, "plan_in"),
    ],
};

/// `radix_sort.wgsl:varying_bits`.
pub const VARYING_BITS: KernelDecl = KernelDecl {
    file: "radix_sort.wgsl",
    entry: "varying_bits",
    bindings: &[uniform_binding(0, "params"), read(1, "keys_in4"), read_write(7, "plan_rw")],
};

/// `radix_sort.wgsl:plan`.
pub const PLAN: KernelDecl = KernelDecl {
    file: "radix_sort.wgsl",
    entry: "plan",
    bindings: &[uniform_binding(0, "params"), read_write(7, "plan_rw")],
};

/// `radix_sort.wgsl:copy_back`.
pub const COPY_BACK: KernelDecl = KernelDecl {
    file: "radix_sort.wgsl",
    entry: "copy_back",
    bindings: &[
        uniform_binding(0, "params"),
        read(1, "keys_in4"),
        read(2, "values_in4"),
        read_write(4, "keys_back4"),
        read_write(5, "values_back4"),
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
pub const KERNELS: &[&KernelDecl] = &[&UPSWEEP, &DOWNSWEEP, &VARYING_BITS, &PLAN, &COPY_BACK, &GATHER, &IOTA];

/// The per-dispatch uniform, mirrored by `RadixParams` in
/// `shaders/radix_sort.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct RadixParams {
    /// Pairs.
    pub n: u32,
    /// The digit pass (slot, 0..4) of an upsweep or downsweep; its shift
    /// is the plan's `shifts[slot]`.
    pub slot: u32,
    /// Tiles (work groups of a sweep).
    pub tiles: u32,
    /// 1 when the per-lane counts would not fit one binding (tiny runs):
    /// the downsweep then recounts its run instead of reading them.
    pub recount: u32,
    /// Where the lane counts start in the `counts` scratch, in vec4s.
    pub lanecnt_base: u32,
    /// Padding to the uniform's 16-byte size.
    pub pad0: u32,
    /// Padding.
    pub pad1: u32,
    /// Padding.
    pub pad2: u32,
}

/// The plan a sort's first two kernels write on the GPU, mirrored by
/// `RadixPlan` in `shaders/radix_sort.wgsl`: which digits vary and the
/// indirect dispatches of the digit passes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct RadixPlan {
    /// OR of every key.
    pub or_keys: u32,
    /// OR of every key's complement.
    pub or_not_keys: u32,
    /// Digit passes that run (0..=4).
    pub passes: u32,
    /// The bits that vary (`or_keys & or_not_keys`).
    pub varying_mask: u32,
    /// The shifts of the passes that run, least significant first.
    pub shifts: [u32; 4],
    /// Work groups (x, y, z) of each slot's upsweep and downsweep.
    pub sweep: [[u32; 3]; 4],
    /// Work groups of `copy_back`.
    pub copy: [u32; 3],
}

/// Byte offset of `RadixPlan::sweep[slot]`.
fn sweep_args_offset(slot: u32) -> u64 {
    32 + 12 * slot as u64
}

/// Byte offset of `RadixPlan::copy`.
const COPY_ARGS_OFFSET: u64 = 80;

/// The digit passes a recorded radix sort runs, known once its commands
/// have executed: one GPU-written plan per sorted key word.
#[derive(Clone, Debug, Default)]
pub struct RadixPasses {
    plans: Vec<wgpu::Buffer>,
}

impl RadixPasses {
    /// Adds the plans of `other` (a frame collects its sorts' passes).
    pub fn merge(&mut self, other: RadixPasses) {
        self.plans.extend(other.plans);
    }

    /// Reads the plans back (after the sort's commands were submitted):
    /// the digit passes that ran, summed over the key words (0 to 4 per
    /// word; 0 when every key was equal or fewer than 2 pairs).
    pub fn read(&self, ctx: &GpuContext) -> Result<u32, GpuError> {
        let mut total = 0;
        for plan in &self.plans {
            let p: Vec<RadixPlan> = read_buffer(ctx, plan, 1)?;
            total += p.first().map_or(0, |p| p.passes);
        }
        Ok(total)
    }
}

/// Scratch buffers, kept between calls (grown to the largest `n`).
#[derive(Clone)]
struct Scratch {
    cap: u32,
    /// The scratch pair every sort ping-pongs with.
    keys: wgpu::Buffer,
    values: wgpu::Buffer,
    /// The 192-bit sort's current key word and permutation; a 32-bit
    /// sort's copy of a caller's pair that does not hold whole vec4s.
    cur: wgpu::Buffer,
    idx: wgpu::Buffer,
    /// Ranks (vec4s `0..lanecnt_base`), then lane counts when they fit.
    counts: wgpu::Buffer,
    lanecnt_base: u32,
    lanecnt_fits: bool,
}

/// How a recorded step is dispatched.
enum Groups {
    /// A fixed number of work groups.
    Fixed(u32),
    /// Work groups a previous step wrote to `(buffer, byte offset)`.
    Indirect(wgpu::Buffer, u64),
}

/// One recorded dispatch: a kernel, its bind group and its work groups.
type Step<'a> = (&'a Kernel, wgpu::BindGroup, Groups);

fn dispatch_steps(pass: &mut wgpu::ComputePass<'_>, steps: &[Step<'_>]) {
    for (kernel, bind, groups) in steps {
        match groups {
            Groups::Fixed(g) => kernel.dispatch(pass, bind, *g),
            Groups::Indirect(buffer, offset) => kernel.dispatch_indirect(pass, bind, buffer, *offset),
        }
    }
}

/// Bytes of `n` pairs' buffer read as whole vec4s.
fn vec4_bytes(n: u32) -> u64 {
    n.div_ceil(4) as u64 * 16
}

/// The compiled radix sort.
pub struct RadixSort {
    upsweep: Kernel,
    downsweep: Kernel,
    varying: Kernel,
    plan: Kernel,
    copy_back: Kernel,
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
    /// is rounded up to a multiple of 8 (runs start on whole rank vec4s, so
    /// no two lanes share one) and clamped to `8..=`[`MAX_RUN`].
    pub fn with_run(ctx: &GpuContext, run: u32) -> Result<Self, GpuError> {
        Self::with_options(ctx, run, true)
    }

    /// [`RadixSort::with_run`], choosing whether the upsweep and downsweep
    /// kernels keep the shader runtime bounds checks (the default keeps
    /// them: dropping them measured within the noise on lavapipe, see the
    /// module docs; `false` builds them with `create_shader_module_trusted`).
    pub fn with_options(ctx: &GpuContext, run: u32, bounds_checks: bool) -> Result<Self, GpuError> {
        let run = run.clamp(8, MAX_RUN).next_multiple_of(8);
        let c = [("RUN", run as f64)];
        let k = |decl: &'static KernelDecl| Kernel::with_constants(ctx, decl, &c);
        // The sweeps without runtime bounds checks are sound because every
        // index they form is in range by construction: the host checks that
        // the pair buffers hold ceil(n / 4) vec4s, `cnt` indices are
        // `digit * 8 + lane < 2048`, histogram indices are `< 256 * tiles`,
        // rank indices `< ceil(n / 8) <= lanecnt_base` and lane-count indices
        // `< lanecnt_base + 256 * tiles` (the `counts` buffer is sized so;
        // unused when recounting), `shifts[slot]` has `slot < 4`, and scatter
        // positions are exclusive offsets of histograms of the very keys
        // being scattered, hence `< n`.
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
            varying: k(&VARYING_BITS)?,
            plan: k(&PLAN)?,
            copy_back: k(&COPY_BACK)?,
            gather: k(&GATHER)?,
            iota: k(&IOTA)?,
            scan: ExclusiveScan::new(ctx)?,
            run,
            scratch: Mutex::new(None),
        })
    }

    /// Grows the scratch buffers to `n` pairs and fills them with noise
    /// (for tests: no pass may rely on zeroed or left-over memory).
    pub fn fill_scratch_noise(&self, ctx: &GpuContext, n: u32, seed: u32) {
        let s = self.scratch(ctx, n.max(1));
        for (i, b) in [&s.keys, &s.values, &s.cur, &s.idx, &s.counts].into_iter().enumerate() {
            fill_noise(ctx, b, seed.wrapping_add(i as u32));
        }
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
                let bytes = vec4_bytes(n);
                // Ranks: one vec4 per 8 items; lane counts: one vec4 per
                // (tile, digit), when both fit one binding.
                let lanecnt_base = n.div_ceil(8);
                let ranks_bytes = lanecnt_base as u64 * 16;
                let lanecnt_bytes = n.div_ceil(self.tile()) as u64 * 256 * 16;
                let lanecnt_fits = ranks_bytes + lanecnt_bytes <= ctx.max_binding_bytes();
                let counts_bytes = if lanecnt_fits { ranks_bytes + lanecnt_bytes } else { ranks_bytes };
                let s = Scratch {
                    cap: n,
                    keys: storage(ctx, "radix scratch keys", bytes),
                    values: storage(ctx, "radix scratch values", bytes),
                    cur: storage(ctx, "radix cur key word", bytes),
                    idx: storage(ctx, "radix idx", bytes),
                    counts: storage(ctx, "radix ranks and lane counts", counts_bytes),
                    lanecnt_base,
                    lanecnt_fits,
                };
                *guard = Some(s.clone());
                s
            }
        }
    }

    fn check(ctx: &GpuContext, n: u32, buffers: &[&wgpu::Buffer]) -> Result<(), GpuError> {
        let bytes = vec4_bytes(n);
        if bytes > ctx.max_binding_bytes() {
            return Err(GpuError::Limits(format!(
                "sorting {n} pairs needs {bytes}-byte bindings; the device allows {}",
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

    fn plan_buffer(ctx: &GpuContext) -> wgpu::Buffer {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("radix plan"),
            size: std::mem::size_of::<RadixPlan>() as u64,
            usage: STORAGE | wgpu::BufferUsages::INDIRECT,
            mapped_at_creation: false,
        })
    }

    /// The digit passes that vary over `(keys, values)` (both holding
    /// whole vec4s past `n`) with the scratch's `(keys, values)` as the
    /// other pair; the result ends in `(keys, values)`. `plan` must be
    /// cleared before the steps run.
    fn passes32<'a>(
        &'a self,
        ctx: &GpuContext,
        (steps, keep): (&mut Vec<Step<'a>>, &mut Vec<wgpu::Buffer>),
        pairs: SortPairs32<'_>,
        s: &Scratch,
        n: u32,
        plan: &wgpu::Buffer,
    ) -> Result<(), GpuError> {
        let SortPairs32 { keys, values } = pairs;
        let (tk, tv) = (&s.keys, &s.values);
        let tiles = n.div_ceil(self.tile());
        let hist = storage(ctx, "radix histograms", tiles as u64 * 256 * 4);
        let total = storage(ctx, "radix total", 4);
        let params = |slot: u32| RadixParams {
            n,
            slot,
            tiles,
            recount: (!s.lanecnt_fits) as u32,
            lanecnt_base: s.lanecnt_base,
            ..Default::default()
        };
        let u = uniform(ctx, "radix params", &params(0));
        let varying_groups = n.div_ceil(4).div_ceil(256 * 16).clamp(1, 4096);
        let bind =
            self.varying.bind(ctx, &[("params", (&u).into()), ("keys_in4", keys.into()), ("plan_rw", plan.into())])?;
        steps.push((&self.varying, bind, Groups::Fixed(varying_groups)));
        let bind = self.plan.bind(ctx, &[("params", (&u).into()), ("plan_rw", plan.into())])?;
        steps.push((&self.plan, bind, Groups::Fixed(1)));
        keep.push(u);
        for slot in 0..DIGITS {
            let (ik, iv, ok, ov) = if slot % 2 == 0 { (keys, values, tk, tv) } else { (tk, tv, keys, values) };
            let u = uniform(ctx, "radix params", &params(slot));
            let up = self.upsweep.bind(
                ctx,
                &[
                    ("params", (&u).into()),
                    ("keys_in4", ik.into()),
                    ("hist", (&hist).into()),
                    ("counts", (&s.counts).into()),
                    ("plan_in", plan.into()),
                ],
            )?;
            steps.push((&self.upsweep, up, Groups::Indirect(plan.clone(), sweep_args_offset(slot))));
            let (scan_steps, scan_bufs) = self.scan.plan(ctx, &hist, &hist, tiles * 256, Some(&total))?.into_parts();
            steps.extend(scan_steps.into_iter().map(|(k, b, g)| (k, b, Groups::Fixed(g))));
            keep.extend(scan_bufs);
            let down = self.downsweep.bind(
                ctx,
                &[
                    ("params", (&u).into()),
                    ("keys_in4", ik.into()),
                    ("values_in4", iv.into()),
                    ("offsets", (&hist).into()),
                    ("keys_out", ok.into()),
                    ("values_out", ov.into()),
                    ("counts", (&s.counts).into()),
                    ("plan_in", plan.into()),
                ],
            )?;
            steps.push((&self.downsweep, down, Groups::Indirect(plan.clone(), sweep_args_offset(slot))));
            keep.push(u);
        }
        let u = uniform(ctx, "radix params", &params(0));
        let back = self.copy_back.bind(
            ctx,
            &[
                ("params", (&u).into()),
                ("keys_in4", tk.into()),
                ("values_in4", tv.into()),
                ("keys_back4", keys.into()),
                ("values_back4", values.into()),
            ],
        )?;
        steps.push((&self.copy_back, back, Groups::Indirect(plan.clone(), COPY_ARGS_OFFSET)));
        keep.push(u);
        keep.push(hist);
        keep.push(total);
        Ok(())
    }

    /// Sorts the first `n` pairs of `(keys, values)` in place, stably by
    /// key (the permutation of
    /// [`radix_sort_pairs32`](rayorder_core::sort::radix_sort_pairs32)),
    /// running only the digit passes whose byte varies. One timer entry,
    /// `"radix_sort32"`. Buffers holding `ceil(n / 4) * 16` bytes are
    /// sorted where they are (elements past `n` are left as they were);
    /// smaller ones are copied to scratch and back.
    pub fn sort_pairs32(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: SortPairs32<'_>,
        n: u32,
    ) -> Result<RadixPasses, GpuError> {
        let SortPairs32 { keys, values } = b;
        Self::check(ctx, n, &[keys, values])?;
        if n < 2 {
            return Ok(RadixPasses::default());
        }
        let s = self.scratch(ctx, n);
        let whole = vec4_bytes(n);
        let in_place = keys.size() >= whole && values.size() >= whole;
        let (ak, av) = if in_place { (keys, values) } else { (&s.cur, &s.idx) };
        let plan = Self::plan_buffer(ctx);
        let mut steps = Vec::new();
        let mut keep = Vec::new();
        self.passes32(ctx, (&mut steps, &mut keep), SortPairs32 { keys: ak, values: av }, &s, n, &plan)?;
        let bytes = n as u64 * 4;
        let enc = timer.encoder();
        enc.clear_buffer(&plan, 0, None);
        if !in_place {
            enc.copy_buffer_to_buffer(keys, 0, ak, 0, bytes);
            enc.copy_buffer_to_buffer(values, 0, av, 0, bytes);
        }
        timer.pass("radix_sort32", n as u64, |pass| dispatch_steps(pass, &steps));
        if !in_place {
            let enc = timer.encoder();
            enc.copy_buffer_to_buffer(ak, 0, keys, 0, bytes);
            enc.copy_buffer_to_buffer(av, 0, values, 0, bytes);
        }
        Ok(RadixPasses { plans: vec![plan] })
    }

    /// Sorts the first `n` values stably by the 192-bit keys held in the
    /// six word buffers (word 0 least significant), using only the words
    /// listed in `words` (least significant first; [`SPEC192_WORDS`] for the
    /// spec's keys, whose word 5 is always 0) and in each only the digits
    /// that vary: the values end permuted in place (the permutation of
    /// [`radix_sort_pairs192`](rayorder_core::sort::radix_sort_pairs192));
    /// the word buffers are not modified. One timer entry, `"radix_sort192"`.
    pub fn sort_pairs192(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: SortPairs192<'_>,
        n: u32,
        words: &[usize],
    ) -> Result<RadixPasses, GpuError> {
        let SortPairs192 { words: key_words, values } = b;
        let mut all = key_words.to_vec();
        all.push(values);
        Self::check(ctx, n, &all)?;
        if let Some(&w) = words.iter().find(|&&w| w >= 6) {
            return Err(GpuError::Limits(format!("192-bit keys have words 0..6, not {w}")));
        }
        if n < 2 || words.is_empty() {
            return Ok(RadixPasses::default());
        }
        let s = self.scratch(ctx, n);
        let mut steps: Vec<Step<'_>> = Vec::new();
        let mut keep = Vec::new();
        let groups = n.div_ceil(256);
        let u = uniform(ctx, "radix params", &RadixParams { n, ..Default::default() });
        let iota = self.iota.bind(ctx, &[("params", (&u).into()), ("iota_dst", (&s.idx).into())])?;
        steps.push((&self.iota, iota, Groups::Fixed(groups)));
        let gather = |src: &wgpu::Buffer, dst: &wgpu::Buffer| {
            let args: [(&str, Arg<'_>); 4] = [
                ("params", (&u).into()),
                ("gather_src", src.into()),
                ("gather_idx", (&s.idx).into()),
                ("gather_dst", dst.into()),
            ];
            self.gather.bind(ctx, &args)
        };
        let mut plans = Vec::new();
        for &w in words {
            steps.push((&self.gather, gather(key_words[w], &s.cur)?, Groups::Fixed(groups)));
            let plan = Self::plan_buffer(ctx);
            self.passes32(ctx, (&mut steps, &mut keep), SortPairs32 { keys: &s.cur, values: &s.idx }, &s, n, &plan)?;
            plans.push(plan);
        }
        // values = values[idx], through the scratch keys.
        steps.push((&self.gather, gather(values, &s.keys)?, Groups::Fixed(groups)));
        keep.push(u);
        for plan in &plans {
            timer.encoder().clear_buffer(plan, 0, None);
        }
        timer.pass("radix_sort192", n as u64, |pass| dispatch_steps(pass, &steps));
        timer.encoder().copy_buffer_to_buffer(&s.keys, 0, values, 0, n as u64 * 4);
        Ok(RadixPasses { plans })
    }
}

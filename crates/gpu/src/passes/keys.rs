//! `ray_aabb` and `keys`: the ray AABB reduction and the 32-bit and
//! 192-bit key passes (spec section 7). CPU twins:
//! [`rayorder_core::keys::ray_aabb`], [`rayorder_core::keys::keys_hash32`],
//! [`rayorder_core::keys::keys_hash192`]. Their fused forms for a dynamic
//! order's AO rays, which read the hit frame instead of ray records:
//! `hit_aabb` and `hit_keys` in [`super::hit_keys`]: the same accumulator,
//! readback and key buffers, over the whole frame's slots in one dispatch.
//!
//! Flow for a frame whose rays come in batches (a ray binding holds at most
//! 128 MiB = 4M rays):
//!
//! 1. [`RayAabb::new_buffer`] (or [`RayAabb::record_reset`] on a kept
//!    buffer), then [`RayAabb::record`] per batch: the 6 x `u32` buffer
//!    accumulates `(min x, y, z, max x, y, z)` as order-preserving uint images
//!    of the floats (atomicMin / atomicMax).
//! 2. **The one readback**: [`RayAabb::read_params`] submits the timer's
//!    work so far (via [`PassTimer::finish`] by the caller, or any submit),
//!    reads the 24 bytes back and builds
//!    [`KeyParams::from_aabb`](rayorder_core::keys::KeyParams::from_aabb) on
//!    the host, so `inv_extent` has the CPU's exact f32 bits (spec 7).
//! 3. [`Keys::record_hash32`] / [`Keys::record_hash192`] per batch, with the
//!    batch's first slot as `offset`: keys into the whole-frame key buffer
//!    (or six word buffers, structure of arrays: a 16.7M-ray frame's 192-bit
//!    keys are 400 MB, over the 128 MiB binding limit; each word is 67 MB),
//!    and the slot ids `values[offset + i] = offset + i`.

use crate::bindings::{read, read_write, uniform as uniform_binding, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{read_buffer, storage_init, uniform, Arg, Kernel, PassTimer};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use rayorder_core::keys::{DirBins, KeyParams, KeySplit, COS_THETA_EDGES, PHI_EDGE_COS, PHI_EDGE_SIN};
use rayorder_core::layout::AoRay;
use rayorder_core::settings::{SettingsError, SortKey, MAX_KEY_DIR_BITS};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// The edge constants of the direction bins, from `rayorder_core::keys` (so
/// both sides compare with the same f32 bits), mirrored by `KeyEdges` in
/// `shaders/shared/keys.wgsl` (size and offsets checked by
/// `crates/gpu/tests/bindings_reflection.rs`): edge `i` (1..=15) at
/// index `i - 1`, entry 15 unused.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct KeyEdges {
    /// `cos(pi i / 16)`.
    pub cos_theta: [f32; 16],
    /// `cos(-pi + 2 pi i / 16)`.
    pub phi_cos: [f32; 16],
    /// `sin(-pi + 2 pi i / 16)`.
    pub phi_sin: [f32; 16],
}
const _: () = assert!(std::mem::size_of::<KeyEdges>() == 192);

impl KeyEdges {
    /// The spec's 16-bin edges.
    pub fn spec() -> Self {
        let pad = |a: &[f32; 15]| {
            let mut o = [0.0f32; 16];
            o[..15].copy_from_slice(a);
            o
        };
        KeyEdges { cos_theta: pad(&COS_THETA_EDGES), phi_cos: pad(&PHI_EDGE_COS), phi_sin: pad(&PHI_EDGE_SIN) }
    }
}

/// The batch uniform, mirrored by `KeyBatch` in `shaders/shared/keys.wgsl`
/// (size and offsets checked by `crates/gpu/tests/bindings_reflection.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct KeyBatch {
    /// Rays in the batch.
    pub count: u32,
    /// The batch's first slot in the frame.
    pub offset: u32,
    /// Padding, always 0: `hit_keys.wgsl` XORs the ray with `pad0` to keep
    /// the driver from fusing the ray's arithmetic into the key's.
    pub _pad: [u32; 2],
}

/// `ray_aabb.wgsl:reduce`.
pub const RAY_AABB: KernelDecl = KernelDecl {
    file: "ray_aabb.wgsl",
    entry: "reduce",
    bindings: &[uniform_binding(0, "batch"), read_write(1, "rays"), read_write(2, "aabb")],
};

/// The bindings every `keys.wgsl` entry starts with.
macro_rules! key_bindings {
    ($($extra:expr),*) => {
        &[
            uniform_binding(0, "params"),
            uniform_binding(1, "edges"),
            uniform_binding(2, "batch"),
            read_write(3, "rays"),
            read_write(4, "keys"),
            read_write(5, "values"),
            $($extra),*
        ]
    };
}

/// `keys.wgsl:hash32`.
pub const KEYS_HASH32: KernelDecl = KernelDecl { file: "keys.wgsl", entry: "hash32", bindings: key_bindings!() };

/// `keys.wgsl:hash_split32`.
pub const KEYS_SPLIT32: KernelDecl =
    KernelDecl { file: "keys.wgsl", entry: "hash_split32", bindings: key_bindings!(read(11, "dir_edges")) };

/// `keys.wgsl:hash192` (`keys` holds word 0).
pub const KEYS_HASH192: KernelDecl = KernelDecl {
    file: "keys.wgsl",
    entry: "hash192",
    bindings: key_bindings!(
        read_write(6, "word1"),
        read_write(7, "word2"),
        read_write(8, "word3"),
        read_write(9, "word4"),
        read_write(10, "word5")
    ),
};

/// `keys.wgsl:hash64` (`keys` holds word 0).
pub const KEYS_HASH64: KernelDecl = KernelDecl {
    file: "keys.wgsl",
    entry: "hash64",
    bindings: key_bindings!(read_write(6, "word1"), read(11, "dir_edges")),
};

/// `keys.wgsl:zoo32` (extension E7's family keys, one pipeline per family).
pub const KEYS_ZOO32: KernelDecl = KernelDecl { file: "keys.wgsl", entry: "zoo32", bindings: key_bindings!() };

/// `keys.wgsl:zoo64` (`keys` holds word 0).
pub const KEYS_ZOO64: KernelDecl =
    KernelDecl { file: "keys.wgsl", entry: "zoo64", bindings: key_bindings!(read_write(6, "word1")) };

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] =
    &[&RAY_AABB, &KEYS_HASH32, &KEYS_SPLIT32, &KEYS_HASH192, &KEYS_HASH64, &KEYS_ZOO32, &KEYS_ZOO64];

/// Rays per work group of `ray_aabb.wgsl` (256 threads x 16 rays).
pub const AABB_TILE: u32 = 256 * 16;
/// Work-group size of `keys.wgsl` (one ray per thread).
pub const KEYS_WORKGROUP: u32 = 256;

/// The order-preserving image of `+inf` (the identity of the minimum).
const KEY_POS_INF: u32 = 0xff80_0000;
/// The image of `-inf` (the identity of the maximum).
const KEY_NEG_INF: u32 = 0x007f_ffff;

/// Inverse of the shader's `float_key`.
pub fn float_from_key(k: u32) -> f32 {
    if k & 0x8000_0000 != 0 {
        f32::from_bits(k ^ 0x8000_0000)
    } else {
        f32::from_bits(!k)
    }
}

/// The shader's `float_key` (monotonic for non-NaN floats).
pub fn float_key(x: f32) -> u32 {
    let b = x.to_bits();
    if b >> 31 != 0 {
        !b
    } else {
        b ^ 0x8000_0000
    }
}

fn check_rays(ctx: &GpuContext, rays: &wgpu::Buffer, count: u32) -> Result<(), GpuError> {
    let bytes = count as u64 * std::mem::size_of::<AoRay>() as u64;
    if bytes > rays.size() || bytes > ctx.max_binding_bytes() {
        return Err(GpuError::Limits(format!(
            "a batch of {count} rays ({bytes} bytes) exceeds its buffer ({}) or the binding limit ({})",
            rays.size(),
            ctx.max_binding_bytes()
        )));
    }
    Ok(())
}

pub(crate) fn check_slots(buffer: &wgpu::Buffer, end: u64, what: &str) -> Result<(), GpuError> {
    if end * 4 > buffer.size() {
        return Err(GpuError::Limits(format!("{what}: slots up to {end} do not fit a {}-byte buffer", buffer.size())));
    }
    Ok(())
}

/// The ray-AABB reduction (`ray_aabb.wgsl`).
pub struct RayAabb {
    reduce: Kernel,
    /// The empty box, copied over an accumulator to reset it.
    identity: wgpu::Buffer,
}

impl RayAabb {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(RayAabb { reduce: Kernel::new(ctx, &RAY_AABB)?, identity: Self::new_buffer(ctx) })
    }

    /// A 6 x `u32` accumulator holding the empty box (the identities).
    pub fn new_buffer(ctx: &GpuContext) -> wgpu::Buffer {
        let init = [KEY_POS_INF, KEY_POS_INF, KEY_POS_INF, KEY_NEG_INF, KEY_NEG_INF, KEY_NEG_INF];
        storage_init(ctx, "ray aabb", &init)
    }

    /// Records a reset of `aabb` to the empty box (a 24-byte copy in the
    /// timer's encoder, not a timed pass).
    pub fn record_reset(&self, timer: &mut PassTimer<'_>, aabb: &wgpu::Buffer) {
        timer.encoder().copy_buffer_to_buffer(&self.identity, 0, aabb, 0, 24);
    }

    /// Records the reduction of the origins of `rays[0..count]` into `aabb`
    /// (accumulating: call once per batch). Timer label `ray_aabb`. `rays`
    /// holds at least `count` rays (and at least one: a binding of an
    /// `array<AoRay>` needs 32 bytes) unless `count` is 0.
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: RayAabbBuffers<'_>,
        count: u32,
    ) -> Result<(), GpuError> {
        let RayAabbBuffers { rays, aabb } = b;
        check_rays(ctx, rays, count)?;
        if count == 0 {
            return Ok(());
        }
        let batch = KeyBatch { count, offset: 0, _pad: [0; 2] };
        let args = [("batch", Arg::uniform(&batch)), ("rays", rays.into()), ("aabb", aabb.into())];
        self.reduce.record(ctx, timer, "ray_aabb", count as u64, AABB_TILE, &args)
    }

    /// Decodes the 6 accumulator words into `(min, max)` (the empty box is
    /// `(+inf, -inf)`, as [`rayorder_core::keys::ray_aabb`] gives).
    pub fn decode(raw: &[u32]) -> (Vec3, Vec3) {
        let f = |i: usize| float_from_key(raw[i]);
        (Vec3::new(f(0), f(1), f(2)), Vec3::new(f(3), f(4), f(5)))
    }

    /// The one readback of the key pipeline: waits for the submitted work,
    /// reads `aabb` (24 bytes) and returns `(min, max)`. The caller must
    /// have submitted the recorded reductions (e.g. [`PassTimer::finish`]).
    pub fn read(ctx: &GpuContext, aabb: &wgpu::Buffer) -> Result<(Vec3, Vec3), GpuError> {
        let raw: Vec<u32> = read_buffer(ctx, aabb, 6)?;
        Ok(Self::decode(&raw))
    }

    /// [`RayAabb::read`] then
    /// [`KeyParams::from_aabb`](rayorder_core::keys::KeyParams::from_aabb).
    pub fn read_params(ctx: &GpuContext, aabb: &wgpu::Buffer) -> Result<KeyParams, GpuError> {
        let (min, max) = Self::read(ctx, aabb)?;
        Ok(KeyParams::from_aabb(min, max))
    }
}

/// The buffers of `ray_aabb`, by binding name.
pub struct RayAabbBuffers<'a> {
    /// `rays`: the batch's `AoRay`s.
    pub rays: &'a wgpu::Buffer,
    /// `aabb`: the 6 x `u32` accumulator ([`RayAabb::new_buffer`]).
    pub aabb: &'a wgpu::Buffer,
}

/// The slots a key pass writes: keys and values `offset..offset + count`
/// for `rays[0..count]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct KeySlots {
    /// Rays in the batch.
    pub count: u32,
    /// The batch's first slot in the key and value buffers.
    pub offset: u32,
}

/// The buffers of the 32-bit key entries (`hash32`, `hash_split32`), by
/// binding name.
pub struct Keys32<'a> {
    /// `rays`: the batch's `AoRay`s.
    pub rays: &'a wgpu::Buffer,
    /// `keys`: one `u32` key per slot, written.
    pub keys: &'a wgpu::Buffer,
    /// `values`: one `u32` slot index per slot, written.
    pub values: &'a wgpu::Buffer,
}

/// The buffers of the 192-bit key entries (`hash192`, `hash64`), by
/// binding name.
pub struct Keys192<'a> {
    /// `rays`: the batch's `AoRay`s.
    pub rays: &'a wgpu::Buffer,
    /// `keys`, `word1` .. `word5`: the six key words (word 0 least
    /// significant), one `u32` per slot each, written.
    pub words: [&'a wgpu::Buffer; 6],
    /// `values`: one `u32` slot index per slot, written.
    pub values: &'a wgpu::Buffer,
}

/// The key passes (`keys.wgsl`).
pub struct Keys {
    hash32: Kernel,
    hash192: Kernel,
    hash64: Kernel,
    edges: wgpu::Buffer,
    /// The 256-bin edges of `hash64`.
    edges256: wgpu::Buffer,
    /// `hash_split32` pipelines and their edge buffers by `(origin_bits,
    /// dir_bits)`, compiled on first use (pipeline constants).
    splits: SplitCache,
    /// `zoo32` and `zoo64` pipelines by family.
    families: FamilyCache,
}

/// A `hash_split32` pipeline and the edge buffer of its bin count.
pub(crate) type SplitKernel = (Kernel, wgpu::Buffer);

/// `hash_split32` pipelines of one WGSL file by `(origin_bits, dir_bits)`,
/// compiled on first use (pipeline constants).
#[derive(Default)]
pub(crate) struct SplitCache(Mutex<HashMap<(u32, u32, u32), Arc<SplitKernel>>>);

impl SplitCache {
    /// The `decl` (a `hash_split32` entry) pipeline of a split on origin
    /// grid `grid` (`KeyParams::grid`, the `ORIGIN_GRID` constant), compiled once.
    pub(crate) fn get(
        &self,
        ctx: &GpuContext,
        decl: &'static KernelDecl,
        origin_bits: u32,
        dir_bits: u32,
        grid: u32,
    ) -> Result<Arc<SplitKernel>, GpuError> {
        let mut map = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(k) = map.get(&(origin_bits, dir_bits, grid)) {
            return Ok(k.clone());
        }
        // The same bit budget as the CPU's `KeySplit` (checked before any
        // pipeline is made), and the GPU's edge-loop bound.
        let key = SortKey::Split32 { origin_bits: origin_bits as u8, dir_bits: dir_bits as u8 };
        if dir_bits > MAX_KEY_DIR_BITS || KeySplit::new(origin_bits, dir_bits).is_err() {
            return Err(bad_key(key));
        }
        let bins = DirBins::new(1 << dir_bits).map_err(|_| bad_key(key))?;
        let c = [("ORIGIN_BITS", origin_bits as f64), ("DIR_BITS", dir_bits as f64), ("ORIGIN_GRID", grid as f64)];
        let kernel = Kernel::with_constants(ctx, decl, &c)?;
        let k = Arc::new((kernel, dir_edge_buffer(ctx, &bins)));
        map.insert((origin_bits, dir_bits, grid), k.clone());
        Ok(k)
    }
}

/// A pipeline's entry, family and origin grid.
type FamilyId = (&'static str, u32, u32);

/// Pipelines of extension E7's family keys by `(entry, family, grid)`
/// (and of the fixed entries on the quantile origin grid, extension E10),
/// compiled on first use (the `KEY_FAMILY` and `ORIGIN_GRID` pipeline
/// constants), so a frame compiles only the family and grid it sorts by.
#[derive(Default)]
pub(crate) struct FamilyCache(Mutex<HashMap<FamilyId, Arc<Kernel>>>);

impl FamilyCache {
    /// The `decl` pipeline of family `family` (`KeyFamily::index`, the
    /// `KEY_FAMILY` constant; any for an entry that is not a family's) on
    /// origin grid `grid` (the `ORIGIN_GRID` constant), compiled once.
    pub(crate) fn get(
        &self,
        ctx: &GpuContext,
        decl: &'static KernelDecl,
        family: u32,
        grid: u32,
    ) -> Result<Arc<Kernel>, GpuError> {
        let mut map = self.0.lock().unwrap_or_else(|e| e.into_inner());
        let id = (decl.entry, family, grid);
        if let Some(k) = map.get(&id) {
            return Ok(k.clone());
        }
        let c = [("KEY_FAMILY", family as f64), ("ORIGIN_GRID", grid as f64)];
        let kernel = Arc::new(Kernel::with_constants(ctx, decl, &c)?);
        map.insert(id, kernel.clone());
        Ok(kernel)
    }
}

/// The unfused key entries (`keys.wgsl`) key the box grid only: the
/// quantile grid (extension E10) is made for a dynamic order's AO set,
/// which `hit_keys` keys.
fn box_grid_only(params: &KeyParams) -> Result<(), GpuError> {
    if params.grid != rayorder_core::keys::GRID_BOX {
        return Err(GpuError::Limits("keys: the quantile origin grid is keyed by hit_keys, not keys.wgsl".into()));
    }
    Ok(())
}

pub(crate) fn bad_key(key: SortKey) -> GpuError {
    GpuError::Settings(SettingsError::BadKey(key.name()))
}

/// The `dir_edges` buffer of `keys.wgsl` for `bins` bins: the theta, phi
/// cosine and phi sine edges of [`DirBins`], one after the other (at least
/// one float: a binding cannot be empty).
pub(crate) fn dir_edge_buffer(ctx: &GpuContext, bins: &DirBins) -> wgpu::Buffer {
    let (c, s) = bins.phi_edges();
    let mut all: Vec<f32> = bins.cos_theta_edges().iter().chain(c).chain(s).copied().collect();
    if all.is_empty() {
        all.push(0.0);
    }
    storage_init(ctx, "key dir edges", &all)
}

impl Keys {
    /// Compiles the passes and uploads the edge constants.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(Keys {
            hash32: Kernel::new(ctx, &KEYS_HASH32)?,
            hash192: Kernel::new(ctx, &KEYS_HASH192)?,
            hash64: Kernel::new(ctx, &KEYS_HASH64)?,
            edges: uniform(ctx, "key edges", &KeyEdges::spec()),
            edges256: dir_edge_buffer(ctx, &DirBins::new(256).map_err(|_| bad_key(SortKey::Key64))?),
            splits: SplitCache::default(),
            families: FamilyCache::default(),
        })
    }

    /// Records the 32-bit keys of a family key (`key`, a
    /// [`SortKey::Family`] without `wide`) for `rays[0..count]`:
    /// `keys[offset + i]`, `values[offset + i] = offset + i`. Timer label
    /// `keys_hash32`. CPU twin: [`rayorder_core::key_zoo::keys_zoo32`].
    pub fn record_zoo32(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &KeyParams,
        key: SortKey,
        b: Keys32<'_>,
        slots: KeySlots,
    ) -> Result<(), GpuError> {
        box_grid_only(params)?;
        let SortKey::Family { family, wide: false } = key else {
            return Err(bad_key(key));
        };
        let (Keys32 { rays, keys, values }, KeySlots { count, offset }) = (b, slots);
        check_rays(ctx, rays, count)?;
        let end = offset as u64 + count as u64;
        check_slots(keys, end, "keys")?;
        check_slots(values, end, "values")?;
        let kernel = self.families.get(ctx, &KEYS_ZOO32, family.index(), 0)?;
        if count == 0 {
            return Ok(());
        }
        let batch = KeyBatch { count, offset, _pad: [0; 2] };
        let args = self.key_args(params, &batch, rays, keys, values);
        kernel.record(ctx, timer, "keys_hash32", count as u64, KEYS_WORKGROUP, &args)
    }

    /// Records the 64-bit keys of a family key (`key`, a wide
    /// [`SortKey::Family`]) for `rays[0..count]` as words 0 (low) and 1
    /// (high) of the 192-bit layout, words 2..5 zeroed, and `values[offset
    /// + i] = offset + i`. Timer label `keys_hash64`. CPU twin:
    /// [`rayorder_core::key_zoo::keys_zoo64`].
    pub fn record_zoo64(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &KeyParams,
        key: SortKey,
        b: Keys192<'_>,
        slots: KeySlots,
    ) -> Result<(), GpuError> {
        box_grid_only(params)?;
        let SortKey::Family { family, wide: true } = key else {
            return Err(bad_key(key));
        };
        let (Keys192 { rays, words, values }, KeySlots { count, offset }) = (b, slots);
        check_rays(ctx, rays, count)?;
        let end = offset as u64 + count as u64;
        for w in words {
            check_slots(w, end, "key words")?;
        }
        check_slots(values, end, "values")?;
        let kernel = self.families.get(ctx, &KEYS_ZOO64, family.index(), 0)?;
        if count == 0 {
            return Ok(());
        }
        let batch = KeyBatch { count, offset, _pad: [0; 2] };
        let mut args = self.key_args(params, &batch, rays, words[0], values);
        args.push(("word1", words[1].into()));
        clear_upper_words(timer, &words, offset, count);
        kernel.record(ctx, timer, "keys_hash64", count as u64, KEYS_WORKGROUP, &args)
    }

    /// Records the keys of `key` (a [`SortKey::Split32`]; the spec's split
    /// runs [`Keys::record_hash32`]) for `rays[0..count]`: `keys[offset +
    /// i]`, `values[offset + i] = offset + i`. Timer label `keys_hash32`.
    /// CPU twin: [`rayorder_core::keys::keys_split32`].
    pub fn record_split32(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &KeyParams,
        key: SortKey,
        b: Keys32<'_>,
        slots: KeySlots,
    ) -> Result<(), GpuError> {
        box_grid_only(params)?;
        let SortKey::Split32 { origin_bits, dir_bits } = key else {
            return Err(bad_key(key));
        };
        if key == SortKey::SPEC {
            return self.record_hash32(ctx, timer, params, b, slots);
        }
        let (Keys32 { rays, keys, values }, KeySlots { count, offset }) = (b, slots);
        check_rays(ctx, rays, count)?;
        let end = offset as u64 + count as u64;
        check_slots(keys, end, "keys")?;
        check_slots(values, end, "values")?;
        let k = self.splits.get(ctx, &KEYS_SPLIT32, origin_bits as u32, dir_bits as u32, 0)?;
        if count == 0 {
            return Ok(());
        }
        let (kernel, dir_edges) = &*k;
        let batch = KeyBatch { count, offset, _pad: [0; 2] };
        let mut args = self.key_args(params, &batch, rays, keys, values);
        args.push(("dir_edges", dir_edges.into()));
        kernel.record(ctx, timer, "keys_hash32", count as u64, KEYS_WORKGROUP, &args)
    }

    /// Records the 64-bit keys of `rays[0..count]` as words 0 (low) and 1
    /// (high) of the 192-bit layout, words 2..5 zeroed, and `values[offset
    /// + i] = offset + i`. Timer label `keys_hash64`. CPU twin:
    /// [`rayorder_core::keys::keys_hash64`].
    pub fn record_hash64(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &KeyParams,
        b: Keys192<'_>,
        slots: KeySlots,
    ) -> Result<(), GpuError> {
        box_grid_only(params)?;
        let (Keys192 { rays, words, values }, KeySlots { count, offset }) = (b, slots);
        check_rays(ctx, rays, count)?;
        let end = offset as u64 + count as u64;
        for w in words {
            check_slots(w, end, "key words")?;
        }
        check_slots(values, end, "values")?;
        if count == 0 {
            return Ok(());
        }
        let batch = KeyBatch { count, offset, _pad: [0; 2] };
        let mut args = self.key_args(params, &batch, rays, words[0], values);
        args.push(("word1", words[1].into()));
        args.push(("dir_edges", (&self.edges256).into()));
        clear_upper_words(timer, &words, offset, count);
        self.hash64.record(ctx, timer, "keys_hash64", count as u64, KEYS_WORKGROUP, &args)
    }

    /// Records the 32-bit keys of `rays[0..count]`: `keys[offset + i]` and
    /// `values[offset + i] = offset + i`. Timer label `keys_hash32`.
    pub fn record_hash32(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &KeyParams,
        b: Keys32<'_>,
        slots: KeySlots,
    ) -> Result<(), GpuError> {
        box_grid_only(params)?;
        let (Keys32 { rays, keys, values }, KeySlots { count, offset }) = (b, slots);
        check_rays(ctx, rays, count)?;
        let end = offset as u64 + count as u64;
        check_slots(keys, end, "keys")?;
        check_slots(values, end, "values")?;
        if count == 0 {
            return Ok(());
        }
        let batch = KeyBatch { count, offset, _pad: [0; 2] };
        let args = self.key_args(params, &batch, rays, keys, values);
        self.hash32.record(ctx, timer, "keys_hash32", count as u64, KEYS_WORKGROUP, &args)
    }

    /// Records the 192-bit keys of `rays[0..count]` into the six word
    /// buffers (`words[w][offset + i]`, word 0 least significant) and
    /// `values[offset + i] = offset + i`. Timer label `keys_hash192`.
    pub fn record_hash192(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &KeyParams,
        b: Keys192<'_>,
        slots: KeySlots,
    ) -> Result<(), GpuError> {
        box_grid_only(params)?;
        let (Keys192 { rays, words, values }, KeySlots { count, offset }) = (b, slots);
        check_rays(ctx, rays, count)?;
        let end = offset as u64 + count as u64;
        for w in words {
            check_slots(w, end, "key words")?;
        }
        check_slots(values, end, "values")?;
        if count == 0 {
            return Ok(());
        }
        let batch = KeyBatch { count, offset, _pad: [0; 2] };
        let mut args = self.key_args(params, &batch, rays, words[0], values);
        args.extend(upper_words(&words));
        self.hash192.record(ctx, timer, "keys_hash192", count as u64, KEYS_WORKGROUP, &args)
    }

    /// The bindings every key entry starts with, by name.
    fn key_args<'a>(
        &'a self,
        params: &'a KeyParams,
        batch: &'a KeyBatch,
        rays: &'a wgpu::Buffer,
        keys: &'a wgpu::Buffer,
        values: &'a wgpu::Buffer,
    ) -> Vec<(&'static str, Arg<'a>)> {
        vec![
            ("params", Arg::uniform(params)),
            ("edges", (&self.edges).into()),
            ("batch", Arg::uniform(batch)),
            ("rays", rays.into()),
            ("keys", keys.into()),
            ("values", values.into()),
        ]
    }
}

/// Words 1..=5 of a 192-bit key by binding name (word 0 is `keys`).
/// Zeroes words 2..5 of slots `offset .. offset + count` (the 64-bit key's
/// upper words), on the host's side of the queue rather than in the
/// shader, so the `hash64` entries bind at most 8 storage buffers.
pub(crate) fn clear_upper_words(timer: &mut PassTimer<'_>, words: &[&wgpu::Buffer; 6], offset: u32, count: u32) {
    for w in &words[2..] {
        timer.encoder().clear_buffer(w, offset as u64 * 4, Some(count as u64 * 4));
    }
}

pub(crate) fn upper_words<'a>(words: &[&'a wgpu::Buffer; 6]) -> [(&'static str, Arg<'a>); 5] {
    [
        ("word1", words[1].into()),
        ("word2", words[2].into()),
        ("word3", words[3].into()),
        ("word4", words[4].into()),
        ("word5", words[5].into()),
    ]
}

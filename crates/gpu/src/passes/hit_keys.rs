//! `hit_aabb` and `hit_keys`: the AABB and key passes of a dynamic order's
//! AO rays, fused with the ray generation (spec section 7). They read the
//! hit frame (hit points, Halton table) instead of ray records: the AABB
//! reduces one origin per hit pixel, and the keys of every slot of the
//! frame are written in one dispatch, each ray made in registers with the
//! same `ao_ray` as `ao_ray_gen` (the same bits as `keys.wgsl` of the
//! generated rays). CPU twins: [`rayorder_core::passes::hit_aabb`],
//! [`rayorder_core::passes::hit_keys_hash32`], `hit_keys_split32`,
//! `hit_keys_hash64`, `hit_keys_hash192`.
//!
//! They share the accumulator and its readback ([`RayAabb::new_buffer`],
//! [`RayAabb::read_params`]), the key parameters and the key and value
//! buffers with the unfused passes of [`super::keys`].

#[cfg(doc)]
use super::keys::RayAabb;
use super::keys::{
    bad_key, check_slots, clear_upper_words, dir_edge_buffer, upper_words, FamilyCache, KeyBatch, KeyEdges, KeySlots,
    SplitCache, AABB_TILE, KEYS_WORKGROUP,
};
use crate::bindings::{read, read_write, uniform as uniform_binding, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::kernel::{uniform, Arg, Kernel, PassTimer};
use bytemuck::{Pod, Zeroable};
use rayorder_core::keys::{DirBins, KeyParams, GRID_BOX};
use rayorder_core::layout::{AoParams, HitPoint};
use rayorder_core::schedule::KeyKind;
use rayorder_core::settings::{SortKey, MAX_SPP};

/// `hit_aabb.wgsl:reduce`: the AABB of the AO ray origins from the hit points.
pub const HIT_AABB: KernelDecl = KernelDecl {
    file: "hit_aabb.wgsl",
    entry: "reduce",
    bindings: &[uniform_binding(0, "batch"), read(1, "points"), read_write(2, "aabb")],
};

/// The bindings every `hit_keys.wgsl` entry starts with.
macro_rules! hit_key_bindings {
    ($($extra:expr),*) => {
        &[
            uniform_binding(0, "params"),
            uniform_binding(1, "edges"),
            uniform_binding(2, "batch"),
            uniform_binding(3, "ao"),
            read_write(4, "keys"),
            read_write(5, "values"),
            uniform_binding(12, "halton"),
            read(13, "points"),
            $($extra),*
        ]
    };
}

/// The key words 1..=5 of the wide `hit_keys.wgsl` entries.
macro_rules! hit_key_words {
    ($($extra:expr),*) => {
        hit_key_bindings!(
            read_write(6, "word1"),
            read_write(7, "word2"),
            read_write(8, "word3"),
            read_write(9, "word4"),
            read_write(10, "word5")
            $(, $extra)*
        )
    };
}

/// `hit_keys.wgsl:hash32`.
pub const HIT_KEYS_HASH32: KernelDecl =
    KernelDecl { file: "hit_keys.wgsl", entry: "hash32", bindings: hit_key_bindings!() };

/// `hit_keys.wgsl:hash_split32`.
pub const HIT_KEYS_SPLIT32: KernelDecl =
    KernelDecl { file: "hit_keys.wgsl", entry: "hash_split32", bindings: hit_key_bindings!(read(11, "dir_edges")) };

/// `hit_keys.wgsl:hash192` (`keys` holds word 0).
pub const HIT_KEYS_HASH192: KernelDecl =
    KernelDecl { file: "hit_keys.wgsl", entry: "hash192", bindings: hit_key_words!() };

/// `hit_keys.wgsl:hash64` (`keys` holds word 0).
pub const HIT_KEYS_HASH64: KernelDecl = KernelDecl {
    file: "hit_keys.wgsl",
    entry: "hash64",
    bindings: hit_key_bindings!(read_write(6, "word1"), read(11, "dir_edges")),
};

/// `hit_keys.wgsl:zoo32` (extension E7's family keys, one pipeline per family).
pub const HIT_KEYS_ZOO32: KernelDecl =
    KernelDecl { file: "hit_keys.wgsl", entry: "zoo32", bindings: hit_key_bindings!() };

/// `hit_keys.wgsl:zoo64` (`keys` holds word 0).
pub const HIT_KEYS_ZOO64: KernelDecl =
    KernelDecl { file: "hit_keys.wgsl", entry: "zoo64", bindings: hit_key_bindings!(read_write(6, "word1")) };

/// The hit frame the BVH-leaf entries read (extension E11).
macro_rules! leaf_bindings {
    ($($extra:expr),*) => {
        hit_key_bindings!(
            $($extra,)*
            read(14, "hit_pixels"),
            read(15, "hits"),
            read(16, "leaf_table")
        )
    };
}

/// `hit_keys.wgsl:leaf32` (extension E11's 32-bit BVH-leaf key).
pub const HIT_KEYS_LEAF32: KernelDecl =
    KernelDecl { file: "hit_keys.wgsl", entry: "leaf32", bindings: leaf_bindings!() };

/// `hit_keys.wgsl:leaf64` (`keys` holds word 0).
pub const HIT_KEYS_LEAF64: KernelDecl =
    KernelDecl { file: "hit_keys.wgsl", entry: "leaf64", bindings: leaf_bindings!(read_write(6, "word1")) };

/// The kernels of this module.
pub const KERNELS: &[&KernelDecl] = &[
    &HIT_AABB,
    &HIT_KEYS_HASH32,
    &HIT_KEYS_SPLIT32,
    &HIT_KEYS_HASH192,
    &HIT_KEYS_HASH64,
    &HIT_KEYS_ZOO32,
    &HIT_KEYS_ZOO64,
    &HIT_KEYS_LEAF32,
    &HIT_KEYS_LEAF64,
];

/// Rows of [`HaltonUniform`]: two points a row, [`MAX_SPP`] points.
pub const HALTON_ROWS: usize = MAX_SPP as usize / 2;

/// The Halton table of `hit_keys.wgsl` as a uniform, mirrored by
/// `HaltonTable` in `shaders/shared/keys.wgsl` (size checked by
/// `crates/gpu/tests/bindings_reflection.rs`): point `k` at row `k / 2`,
/// components 0..2 for even `k`, 2..4 for odd. A uniform, not a storage
/// array, because the wide key entries already bind eight storage buffers.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct HaltonUniform {
    /// The points, two a row.
    pub rows: [[f32; 4]; HALTON_ROWS],
}
const _: () = assert!(std::mem::size_of::<HaltonUniform>() == 32_768);

impl HaltonUniform {
    /// A uniform buffer holding `table` (at most [`MAX_SPP`] points; the
    /// rest zero). Fails when the table is longer or the device's uniform
    /// bindings hold less than 32 KiB.
    pub fn buffer(ctx: &GpuContext, table: &[[f32; 2]]) -> Result<wgpu::Buffer, GpuError> {
        let bytes = std::mem::size_of::<HaltonUniform>() as u64;
        if table.len() > MAX_SPP as usize || ctx.limits.max_uniform_buffer_binding_size < bytes {
            return Err(GpuError::Limits(format!(
                "hit_keys: a Halton table of {} points in a {bytes}-byte uniform (the device binds {} bytes)",
                table.len(),
                ctx.limits.max_uniform_buffer_binding_size
            )));
        }
        let mut u = Box::new(HaltonUniform::zeroed());
        for (k, p) in table.iter().enumerate() {
            u.rows[k / 2][2 * (k % 2)..2 * (k % 2) + 2].copy_from_slice(p);
        }
        Ok(uniform(ctx, "halton uniform", &*u))
    }
}

/// The AABB of the AO ray origins from the hit points (`hit_aabb.wgsl`),
/// into the same accumulator as [`RayAabb`] (make it with
/// [`RayAabb::new_buffer`], read it with [`RayAabb::read_params`]). CPU
/// twin: [`rayorder_core::passes::hit_aabb`].
pub struct HitAabb {
    reduce: Kernel,
}

/// The buffers of `hit_aabb`, by binding name.
pub struct HitAabbBuffers<'a> {
    /// `points`: the frame's `HitPoint`s.
    pub points: &'a wgpu::Buffer,
    /// `aabb`: the 6 x `u32` accumulator ([`RayAabb::new_buffer`]).
    pub aabb: &'a wgpu::Buffer,
}

impl HitAabb {
    /// Compiles the pass.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(HitAabb { reduce: Kernel::new(ctx, &HIT_AABB)? })
    }

    /// Records the reduction of the AO ray origins of `points[0..count]`
    /// into `aabb` (accumulating). Timer label `hit_aabb`.
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        b: HitAabbBuffers<'_>,
        count: u32,
    ) -> Result<(), GpuError> {
        let HitAabbBuffers { points, aabb } = b;
        let bytes = count as u64 * std::mem::size_of::<HitPoint>() as u64;
        if bytes > points.size() {
            return Err(GpuError::Limits(format!("hit_aabb: {count} hit points do not fit {} bytes", points.size())));
        }
        if count == 0 {
            return Ok(());
        }
        let batch = KeyBatch { count, offset: 0, _pad: [0; 2] };
        let args = [("batch", Arg::uniform(&batch)), ("points", points.into()), ("aabb", aabb.into())];
        self.reduce.record(ctx, timer, "hit_aabb", count as u64, AABB_TILE, &args)
    }
}

/// What the `hit_keys.wgsl` entries make their rays from, by binding name.
#[derive(Clone, Copy)]
pub struct HitKeyInputs<'a> {
    /// `ao`: the frame's AO parameters (`spp`, `scramble`, `radius`).
    pub ao: &'a AoParams,
    /// `halton`: the Halton table as a [`HaltonUniform`] buffer.
    pub halton: &'a wgpu::Buffer,
    /// `points`: the frame's `HitPoint`s.
    pub points: &'a wgpu::Buffer,
    /// What a BVH-leaf key reads (extension E11); `None` for every other key.
    pub leaf: Option<LeafBuffers<'a>>,
}

/// The hit frame of the BVH-leaf keys (extension E11), by binding name.
/// CPU twin: [`rayorder_core::passes::LeafInputs`].
#[derive(Clone, Copy)]
pub struct LeafBuffers<'a> {
    /// `hit_pixels`: the frame's hit pixels (hit -> pixel).
    pub hit_pixels: &'a wgpu::Buffer,
    /// `hits`: the frame's `PrimaryHit`s, by pixel.
    pub hits: &'a wgpu::Buffer,
    /// `leaf_table`: the leaf id of every scene triangle in the traced
    /// layout ([`rayorder_core::leaf_key::leaf_table`]), one `u32` a
    /// triangle. The shader takes the id count from its length for the
    /// 32-bit key's shift; padding it to a few entries changes no shift
    /// (0 up to 2^24 ids).
    pub leaf_table: &'a wgpu::Buffer,
}

/// The outputs of a key pass: one key word (`keys`) or six (`keys`,
/// `word1` .. `word5`), and the slot ids (`values`).
#[derive(Clone, Copy)]
pub enum KeyWords<'a> {
    /// A 32-bit key.
    One(&'a wgpu::Buffer),
    /// A 192-bit key (or the 64-bit key in words 0 and 1), word 0 least significant.
    Six([&'a wgpu::Buffer; 6]),
}

/// The key passes of `hit_keys.wgsl`.
pub struct HitKeys {
    hash32: Kernel,
    hash192: Kernel,
    hash64: Kernel,
    leaf32: Kernel,
    leaf64: Kernel,
    edges: wgpu::Buffer,
    /// The 256-bin edges of `hash64`.
    edges256: wgpu::Buffer,
    /// `hash_split32` pipelines, compiled on first use.
    splits: SplitCache,
    /// `zoo32` and `zoo64` pipelines by family, compiled on first use.
    families: FamilyCache,
}

impl HitKeys {
    /// Compiles the passes and uploads the edge constants.
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(HitKeys {
            hash32: Kernel::new(ctx, &HIT_KEYS_HASH32)?,
            hash192: Kernel::new(ctx, &HIT_KEYS_HASH192)?,
            hash64: Kernel::new(ctx, &HIT_KEYS_HASH64)?,
            leaf32: Kernel::new(ctx, &HIT_KEYS_LEAF32)?,
            leaf64: Kernel::new(ctx, &HIT_KEYS_LEAF64)?,
            edges: uniform(ctx, "key edges", &KeyEdges::spec()),
            edges256: dir_edge_buffer(ctx, &DirBins::new(256).map_err(|_| bad_key(SortKey::Key64))?),
            splits: SplitCache::default(),
            families: FamilyCache::default(),
        })
    }

    /// Records the keys of the AO ray slots `offset .. offset + count`
    /// made from the hit frame (`hit_keys.wgsl`; no ray records) into
    /// `words` and `values[s] = s`: for [`KeyKind::Hash32`] one word, the
    /// spec's key or the split `key` ([`SortKey::Split32`]); for
    /// [`KeyKind::Hash64`] (words 0 and 1, the rest zero) and
    /// [`KeyKind::Hash192`] six words; a [`SortKey::Family`] key (extension
    /// E7) as one word (32 bits) or words 0 and 1 (64). Timer label `hit_keys_hash32`,
    /// `_hash64` or `_hash192`. CPU twins:
    /// [`rayorder_core::passes::hit_keys_hash32`], `hit_keys_split32`,
    /// `hit_keys_hash64`, `hit_keys_hash192`, `hit_keys_zoo32`, `hit_keys_zoo64`.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        params: &KeyParams,
        (kind, key): (KeyKind, SortKey),
        inputs: HitKeyInputs<'_>,
        words: KeyWords<'_>,
        values: &wgpu::Buffer,
        slots: KeySlots,
    ) -> Result<(), GpuError> {
        let KeySlots { count, offset } = slots;
        let end = offset as u64 + count as u64;
        let list: Vec<&wgpu::Buffer> = match words {
            KeyWords::One(w) => vec![w],
            KeyWords::Six(w) => w.to_vec(),
        };
        for w in list.iter().copied().chain([values]) {
            check_slots(w, end, "hit_keys: key words and values")?;
        }
        let point_bytes = std::mem::size_of::<HitPoint>() as u64;
        if count > 0 && (inputs.ao.spp == 0 || end.div_ceil(inputs.ao.spp as u64) * point_bytes > inputs.points.size())
        {
            return Err(GpuError::Limits(format!("hit_keys: slots up to {end} need more hit points than bound")));
        }
        // A split's or family's pipeline is compiled (and its bits
        // checked) even for no slots.
        // The box grid's pipelines are compiled with the pass; the quantile
        // grid's (ORIGIN_GRID = 1) on first use, as the families' are.
        let grid = params.grid;
        let cached;
        // The quantile-grid pipeline of a fixed entry; `None` on the box grid.
        let quantile =
            |k: &'static KernelDecl| (grid != GRID_BOX).then(|| self.families.get(ctx, k, 0, grid)).transpose();
        let (kernel, split, label) = match (kind, words, key) {
            // The 192-bit key is the paper's, whatever `key` says (as the
            // CPU twin reads it): `--key` picks hash32's and csd32's keys.
            (KeyKind::Hash192, KeyWords::Six(_), _) => {
                cached = quantile(&HIT_KEYS_HASH192)?;
                (Some(cached.as_deref().unwrap_or(&self.hash192)), None, "hit_keys_hash192")
            }
            (KeyKind::Hash32, KeyWords::One(_), SortKey::Family { family, wide: false }) => {
                cached = Some(self.families.get(ctx, &HIT_KEYS_ZOO32, family.index(), grid)?);
                (cached.as_deref(), None, "hit_keys_hash32")
            }
            (KeyKind::Hash64, KeyWords::Six(_), SortKey::Family { family, wide: true }) => {
                cached = Some(self.families.get(ctx, &HIT_KEYS_ZOO64, family.index(), grid)?);
                (cached.as_deref(), None, "hit_keys_hash64")
            }
            (_, _, SortKey::Family { .. }) => return Err(bad_key(key)),
            (KeyKind::Hash32, KeyWords::One(_), SortKey::Leaf { wide: false }) if inputs.leaf.is_some() => {
                (Some(&self.leaf32), None, "hit_keys_hash32")
            }
            (KeyKind::Hash64, KeyWords::Six(_), SortKey::Leaf { wide: true }) if inputs.leaf.is_some() => {
                (Some(&self.leaf64), None, "hit_keys_hash64")
            }
            (_, _, SortKey::Leaf { .. }) => return Err(bad_key(key)),
            (KeyKind::Hash32, KeyWords::One(_), SortKey::Split32 { origin_bits, dir_bits }) if key != SortKey::SPEC => {
                let k = self.splits.get(ctx, &HIT_KEYS_SPLIT32, origin_bits as u32, dir_bits as u32, grid)?;
                (None, Some(k), "hit_keys_hash32")
            }
            (KeyKind::Hash32, KeyWords::One(_), _) => {
                cached = quantile(&HIT_KEYS_HASH32)?;
                (Some(cached.as_deref().unwrap_or(&self.hash32)), None, "hit_keys_hash32")
            }
            (KeyKind::Hash64, KeyWords::Six(_), _) => {
                cached = quantile(&HIT_KEYS_HASH64)?;
                (Some(cached.as_deref().unwrap_or(&self.hash64)), None, "hit_keys_hash64")
            }
            _ => return Err(bad_key(key)),
        };
        if count == 0 {
            return Ok(());
        }
        let batch = KeyBatch { count, offset, _pad: [0; 2] };
        let mut args: Vec<(&'static str, Arg<'_>)> = vec![
            ("params", Arg::uniform(params)),
            ("edges", (&self.edges).into()),
            ("batch", Arg::uniform(&batch)),
            ("ao", Arg::uniform(inputs.ao)),
            ("keys", list[0].into()),
            ("values", values.into()),
            ("halton", inputs.halton.into()),
            ("points", inputs.points.into()),
        ];
        match (kind, words) {
            (KeyKind::Hash64, KeyWords::Six(w)) => {
                args.push(("word1", w[1].into()));
                clear_upper_words(timer, &w, offset, count);
            }
            (_, KeyWords::Six(w)) => args.extend(upper_words(&w)),
            _ => {}
        }
        if let (Some(leaf), SortKey::Leaf { .. }) = (inputs.leaf, key) {
            args.push(("hit_pixels", leaf.hit_pixels.into()));
            args.push(("hits", leaf.hits.into()));
            args.push(("leaf_table", leaf.leaf_table.into()));
        }
        if kind == KeyKind::Hash64 && !matches!(key, SortKey::Family { .. } | SortKey::Leaf { .. }) {
            args.push(("dir_edges", (&self.edges256).into()));
        }
        if let Some(k) = &split {
            args.push(("dir_edges", (&k.1).into()));
        }
        let kernel = match (&split, kernel) {
            (Some(k), _) => &k.0,
            (None, Some(k)) => k,
            (None, None) => return Err(bad_key(key)),
        };
        // One invocation per hit point of the slots (the shader loops over
        // each hit's N slots).
        let spp = inputs.ao.spp as u64;
        let hits = end.div_ceil(spp) - offset as u64 / spp;
        kernel.record(ctx, timer, label, hits, KEYS_WORKGROUP, &args)
    }
}

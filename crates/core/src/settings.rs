//! Frame settings shared by every backend: image size, samples, radius,
//! scrambling and the ray order (spec sections 4 and 7).

use crate::key_zoo::KeyFamily;
use crate::tile::{TileRect, TileSize};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The largest image side this project accepts (pixels).
pub const MAX_IMAGE_SIDE: u32 = 16_384;
/// The most AO samples per pixel this project accepts.
pub const MAX_SPP: u32 = 4_096;

/// The default of [`FrameSettings::memory_budget`]: 1 GiB of frame
/// buffers per tile. A 1024 x 1024 frame at 16 spp fits it whole (its
/// worst case, every pixel hit, peaks near 0.8 GB); larger frames are
/// tiled. Bounded, so that peak memory does not grow with the frame beyond
/// the output images; a GPU with more memory may raise it.
pub const DEFAULT_MEMORY_BUDGET: u64 = 1 << 30;

/// The ray orders of spec section 7.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Order {
    /// Pixel-major (`p * N + k`), 1-D work groups of 128.
    #[serde(rename = "static-1d")]
    Static1d,
    /// `(x, y, k)` grid, work groups of 8 x 16 x 1.
    #[serde(rename = "static-3d")]
    Static3d,
    /// Stable sort by the 32-bit key.
    #[serde(rename = "hash32")]
    Hash32,
    /// Stable sort by the 192-bit key.
    #[serde(rename = "hash192")]
    Hash192,
    /// 32-bit keys through compress-sort-decompress.
    #[serde(rename = "csd32")]
    Csd32,
    /// A counting sort of each tile of consecutive slots by a 4-bit
    /// direction bin, in work-group memory, with no global sort
    /// (extension E8; issue 13).
    #[serde(rename = "tile-sort")]
    TileSort,
    /// `tile-sort`'s permutation made as the AO rays are generated: one
    /// pass bins each tile's rays by direction in work-group memory, with
    /// no key buffer, no origin box and no sort pass (issue 13 item 2).
    #[serde(rename = "coherent-gen")]
    CoherentGen,
}

impl Order {
    /// Every order, in the spec's table order.
    pub const ALL: [Order; 7] = [
        Order::Static1d,
        Order::Static3d,
        Order::Hash32,
        Order::Hash192,
        Order::Csd32,
        Order::TileSort,
        Order::CoherentGen,
    ];

    /// The order's name as the spec and the CLI write it.
    pub fn name(self) -> &'static str {
        match self {
            Order::Static1d => "static-1d",
            Order::Static3d => "static-3d",
            Order::Hash32 => "hash32",
            Order::Hash192 => "hash192",
            Order::Csd32 => "csd32",
            Order::TileSort => "tile-sort",
            Order::CoherentGen => "coherent-gen",
        }
    }

    /// Whether `--sort` (radix or bitonic) applies: the paper's dynamic
    /// orders; `tile-sort` and `coherent-gen` have their own counting sort.
    pub fn uses_sort_setting(self) -> bool {
        matches!(self, Order::Hash32 | Order::Hash192 | Order::Csd32)
    }

    /// Whether the order sorts rays (the dynamic orders of the paper, section 3.2).
    pub fn is_dynamic(self) -> bool {
        matches!(self, Order::Hash32 | Order::Hash192 | Order::Csd32 | Order::TileSort | Order::CoherentGen)
    }

    /// Whether the order bins each tile of slots by direction (extension
    /// E8): `tile-sort` from a key pass, `coherent-gen` as it makes the rays.
    pub fn is_tiled(self) -> bool {
        matches!(self, Order::TileSort | Order::CoherentGen)
    }
}

impl fmt::Display for Order {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not one of the known choices.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {kind} `{given}`; expected one of: {expected}")]
pub struct UnknownName {
    /// What was being parsed (`order`, `sort`).
    pub kind: &'static str,
    /// The text given.
    pub given: String,
    /// The accepted names, comma-separated.
    pub expected: &'static str,
}

impl FromStr for Order {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Order::ALL.into_iter().find(|o| o.name() == s).ok_or_else(|| UnknownName {
            kind: "order",
            given: s.to_string(),
            expected: "static-1d, static-3d, hash32, hash192, csd32, tile-sort, coherent-gen",
        })
    }
}

/// The sort algorithm of the dynamic orders.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SortAlgorithm {
    /// Stable LSD radix sort, 8-bit digits.
    Radix,
    /// Bitonic sort comparing `(key, ray index)`.
    Bitonic,
}

impl SortAlgorithm {
    /// Both algorithms.
    pub const ALL: [SortAlgorithm; 2] = [SortAlgorithm::Radix, SortAlgorithm::Bitonic];

    /// The algorithm's name as the CLI writes it.
    pub fn name(self) -> &'static str {
        match self {
            SortAlgorithm::Radix => "radix",
            SortAlgorithm::Bitonic => "bitonic",
        }
    }
}

impl fmt::Display for SortAlgorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SortAlgorithm {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SortAlgorithm::ALL.into_iter().find(|o| o.name() == s).ok_or_else(|| UnknownName {
            kind: "sort",
            given: s.to_string(),
            expected: "radix, bitonic",
        })
    }
}

/// The ray/triangle intersection test of both trace passes (primary rays
/// and AO rays), on every backend.
///
/// `Watertight` is the default: it never lets a ray slip between two
/// triangles that share an edge or a vertex (no AO leaks, no background
/// speckles on closed meshes). `MollerTrumbore` is the paper's test
/// (section 5), kept so that the cost of robustness can be measured. Both
/// are documented in `docs/ROBUSTNESS.md`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Intersector {
    /// Woop, Benthin and Wald, "Watertight Ray/Triangle Intersection"
    /// (JCGT 2(1), 2013), with exact edge-function signs and a consistent
    /// tie rule for rays exactly on an edge (`bvh::intersect_watertight`).
    #[default]
    #[serde(rename = "watertight")]
    Watertight,
    /// Möller and Trumbore, "Fast, Minimum Storage Ray/Triangle
    /// Intersection" (1997), the paper's test (`bvh::intersect_triangle`).
    #[serde(rename = "mt")]
    MollerTrumbore,
}

impl Intersector {
    /// Both tests, the default first.
    pub const ALL: [Intersector; 2] = [Intersector::Watertight, Intersector::MollerTrumbore];

    /// The name as the CLI and the run report write it (`watertight`, `mt`).
    pub fn name(self) -> &'static str {
        match self {
            Intersector::Watertight => "watertight",
            Intersector::MollerTrumbore => "mt",
        }
    }

    /// The value the trace shaders read (`TraceParams.intersector`; keep in
    /// sync with `BVH_WATERTIGHT` in `shaders/shared/bvh.wgsl`).
    pub fn shader_id(self) -> u32 {
        match self {
            Intersector::Watertight => 0,
            Intersector::MollerTrumbore => 1,
        }
    }
}

impl fmt::Display for Intersector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Intersector {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "watertight" => Ok(Intersector::Watertight),
            "mt" | "moller-trumbore" => Ok(Intersector::MollerTrumbore),
            _ => Err(UnknownName { kind: "intersector", given: s.to_string(), expected: "watertight, mt" }),
        }
    }
}

/// The most bits per direction angle a [`SortKey::Split32`] may use: the
/// GPU key pass compares with `2^dir_bits - 1` edge constants per angle
/// (an O(bins) loop per ray, spec section 7's bins without `acos`/`atan2`),
/// so 256 bins (8 bits) bound its cost.
pub const MAX_KEY_DIR_BITS: u32 = 8;

/// The key the `hash32` and `csd32` orders sort by: the spec's 32-bit key
/// (section 7: 8 bits per origin axis, 16 bins = 4 bits per angle, written
/// `24+8` as the paper counts it) or another precision for the
/// key-precision study of `rayorder bench` (issue 4). Not part of the
/// spec; the default is the spec's key, so a frame without this setting
/// renders exactly as the spec says. `hash192` always uses the spec's
/// 192-bit key; the static orders use no key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SortKey {
    /// A 32-bit key: `origin_bits` per origin axis (Morton-interleaved in
    /// the low `3 * origin_bits` bits) and `dir_bits` per angle above them
    /// (`rayorder_core::keys::KeySplit`). Written `O+D` with `O = 3 *
    /// origin_bits` and `D = 2 * dir_bits`.
    Split32 {
        /// Bits per origin axis, `0..=10`.
        origin_bits: u8,
        /// Bits per direction angle, `0..=`[`MAX_KEY_DIR_BITS`].
        dir_bits: u8,
    },
    /// The 64-bit key (`rayorder_core::keys::key64`: 16 bits per origin
    /// axis, 8 per angle, written `64`), sorted as two words. `hash32` only:
    /// compress-sort-decompress is a 32-bit technique (paper section 3.3).
    Key64,
    /// A key of extension E7's families
    /// ([`crate::key_zoo::KeyFamily`]): 32 bits, or 64 (`wide`, sorted as
    /// two words like [`SortKey::Key64`]) for the families that have a
    /// 64-bit form. Written `FAMILY-32` or `FAMILY-64`.
    Family {
        /// The family.
        family: KeyFamily,
        /// The 64-bit form.
        wide: bool,
    },
    /// The BVH-leaf key of extension E11 ([`crate::leaf_key`]): the leaf
    /// of the ray's primary hit in the traced layout over its octahedral
    /// direction, 32 bits (24 + 8) or 64 (32 + 32, sorted as two words).
    /// Written `leaf-32` or `leaf-64`. Keys made from the hit frame only:
    /// shadow rays, made as records, sort by [`SortKey::record_key`].
    Leaf {
        /// The 64-bit form.
        wide: bool,
    },
}

impl SortKey {
    /// The spec's 32-bit key (`24+8`).
    pub const SPEC: SortKey = SortKey::Split32 { origin_bits: 8, dir_bits: 4 };

    /// The keys of the key-precision study, coarse to fine in origin: the
    /// paper's `24+8` among 32-bit splits, then the 64-bit key (the 192-bit
    /// key is the `hash192` order).
    pub const STUDY: [SortKey; 5] = [
        SortKey::Split32 { origin_bits: 10, dir_bits: 1 },
        SortKey::Split32 { origin_bits: 9, dir_bits: 2 },
        SortKey::SPEC,
        SortKey::Split32 { origin_bits: 6, dir_bits: 7 },
        SortKey::Key64,
    ];

    /// The key `tile-sort` bins by (extension E8): the octahedral key,
    /// whose top 4 bits are a 4 x 4 grid over the octahedral map.
    pub const TILE_SORT: SortKey = SortKey::Family { family: KeyFamily::Octahedral, wide: false };

    /// The keys of extension E7's families, every family at 32 bits and
    /// those with a 64-bit form at 64 (issue 13's key zoo).
    pub const FAMILIES: [SortKey; 8] = [
        SortKey::Family { family: KeyFamily::Origin, wide: false },
        SortKey::Family { family: KeyFamily::Origin, wide: true },
        SortKey::Family { family: KeyFamily::Octant, wide: false },
        SortKey::Family { family: KeyFamily::Octahedral, wide: false },
        SortKey::Family { family: KeyFamily::OriginDir, wide: false },
        SortKey::Family { family: KeyFamily::OriginDir, wide: true },
        SortKey::Family { family: KeyFamily::TwoPoint, wide: false },
        SortKey::Family { family: KeyFamily::TwoPoint, wide: true },
    ];

    /// The BVH-leaf keys of extension E11, 32 and 64 bits.
    pub const LEAVES: [SortKey; 2] = [SortKey::Leaf { wide: false }, SortKey::Leaf { wide: true }];

    /// The name the CLI writes: `O+D` (total origin and direction bits),
    /// `64`, `FAMILY-32` / `FAMILY-64`, or `leaf-32` / `leaf-64`.
    pub fn name(self) -> String {
        match self {
            SortKey::Split32 { origin_bits, dir_bits } => format!("{}+{}", 3 * origin_bits as u32, 2 * dir_bits as u32),
            SortKey::Key64 => "64".to_string(),
            SortKey::Family { family, wide } => format!("{}-{}", family.name(), if wide { 64 } else { 32 }),
            SortKey::Leaf { wide } => format!("leaf-{}", if wide { 64 } else { 32 }),
        }
    }

    /// The key's bits as the key-precision study counts them (`O + D` of a
    /// split; 64; a family's 32 or 64, the octant's 3).
    pub fn bits(self) -> u32 {
        match self {
            SortKey::Split32 { origin_bits, dir_bits } => 3 * origin_bits as u32 + 2 * dir_bits as u32,
            SortKey::Key64 | SortKey::Family { wide: true, .. } | SortKey::Leaf { wide: true } => 64,
            SortKey::Family { family: KeyFamily::Octant, .. } => 3,
            SortKey::Family { .. } | SortKey::Leaf { wide: false } => 32,
        }
    }

    /// Whether the key is sorted as two words (the 64-bit keys): `hash32`
    /// only, compress-sort-decompress is a 32-bit technique.
    pub fn is_wide(self) -> bool {
        matches!(self, SortKey::Key64 | SortKey::Family { wide: true, .. } | SortKey::Leaf { wide: true })
    }

    /// The key of rays sorted as records (shadow rays): this key, or for a
    /// leaf key, which is made from the hit frame, the spec's key of the
    /// same width (`24+8` or `64`). A shadow ray starts at its hit point,
    /// so the AO rays' leaf order already groups their origins.
    pub fn record_key(self) -> SortKey {
        match self {
            SortKey::Leaf { wide: false } => SortKey::SPEC,
            SortKey::Leaf { wide: true } => SortKey::Key64,
            key => key,
        }
    }

    /// Checks the bit budget: `3 * origin_bits + 2 * dir_bits <= 32`,
    /// `origin_bits <= 10`, `dir_bits <=` [`MAX_KEY_DIR_BITS`].
    pub fn validate(self) -> Result<(), SettingsError> {
        match self {
            SortKey::Split32 { origin_bits, dir_bits } => {
                let (o, d) = (origin_bits as u32, dir_bits as u32);
                if o > 10 || d > MAX_KEY_DIR_BITS || 3 * o + 2 * d > 32 {
                    return Err(SettingsError::BadKey(self.name()));
                }
            }
            SortKey::Family { family, wide: true } if !family.has_wide() => {
                return Err(SettingsError::BadKey(self.name()));
            }
            _ => {}
        }
        Ok(())
    }
}

impl SortKey {
    /// Whether the key has an origin part (the origin grid applies to it).
    pub fn has_origin(self) -> bool {
        match self {
            SortKey::Split32 { origin_bits, .. } => origin_bits > 0,
            SortKey::Key64 => true,
            SortKey::Family { family, .. } => {
                matches!(family, KeyFamily::Origin | KeyFamily::OriginDir | KeyFamily::TwoPoint)
            }
            // Its origin part is a leaf, not a grid cell.
            SortKey::Leaf { .. } => false,
        }
    }
}

impl Default for SortKey {
    fn default() -> Self {
        SortKey::SPEC
    }
}

impl fmt::Display for SortKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl FromStr for SortKey {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || {
            UnknownName {
            kind: "key",
            given: s.to_string(),
            expected: "64, O+D with O a multiple of 3 and D even, 3 O/3 + D <= 32 (e.g. 24+8, 30+2, 18+14), or a family \
                       key: origin-32, origin-64, octant-32, octahedral-32, origin-dir-32, origin-dir-64, two-point-32, \
                       two-point-64; or a BVH-leaf key: leaf-32, leaf-64",
        }
        };
        match s {
            "64" => return Ok(SortKey::Key64),
            "leaf-32" => return Ok(SortKey::Leaf { wide: false }),
            "leaf-64" => return Ok(SortKey::Leaf { wide: true }),
            _ => {}
        }
        if let Some((family, bits)) = s.rsplit_once('-') {
            if let Ok(family) = family.parse::<KeyFamily>() {
                let key = match bits {
                    "32" => SortKey::Family { family, wide: false },
                    "64" => SortKey::Family { family, wide: true },
                    _ => return Err(bad()),
                };
                key.validate().map_err(|_| bad())?;
                return Ok(key);
            }
        }
        let (o, d) = s.split_once('+').ok_or_else(bad)?;
        let o: u8 = o.trim().parse().map_err(|_| bad())?;
        let d: u8 = d.trim().parse().map_err(|_| bad())?;
        if o % 3 != 0 || d % 2 != 0 {
            return Err(bad());
        }
        let key = SortKey::Split32 { origin_bits: o / 3, dir_bits: d / 2 };
        key.validate().map_err(|_| bad())?;
        Ok(key)
    }
}

/// The BVH layout both trace passes traverse (`--bvh`). Both give the same
/// hits (closest hit ties go to the lower triangle index, render contract
/// section 2), so the choice changes speed and memory, never the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BvhLayout {
    /// The compressed wide BVH (Ylitie, Karras and Laine, HPG 2017): eight
    /// children per 80-byte node, quantized boxes (`bvh::CwbvhNode`).
    #[default]
    #[serde(rename = "cwbvh")]
    Cwbvh,
    /// The binary BVH with both child boxes in each 64-byte node (Aila and
    /// Laine 2009; `bvh::BvhNode`).
    #[serde(rename = "bvh2")]
    Bvh2,
}

impl BvhLayout {
    /// Both layouts, the default first.
    pub const ALL: [BvhLayout; 2] = [BvhLayout::Cwbvh, BvhLayout::Bvh2];

    /// The name as the CLI and the run report write it (`cwbvh`, `bvh2`).
    pub fn name(self) -> &'static str {
        match self {
            BvhLayout::Cwbvh => "cwbvh",
            BvhLayout::Bvh2 => "bvh2",
        }
    }
}

impl FromStr for BvhLayout {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "cwbvh" => Ok(BvhLayout::Cwbvh),
            "bvh2" => Ok(BvhLayout::Bvh2),
            _ => Err(UnknownName { kind: "BVH layout", given: s.to_string(), expected: "cwbvh, bvh2" }),
        }
    }
}

impl fmt::Display for BvhLayout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Where the cells of a key's origin part lie (`--origin-grid`; extension
/// E10, issue 13 item 3): evenly over the box of the AO ray origins (spec
/// section 7) or at the quantiles of the frame's origins on each axis
/// ([`crate::origin_grid`]). Like the key, it changes which rays are
/// traced together, never the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum OriginGrid {
    /// The spec's even grid over the box.
    #[default]
    #[serde(rename = "box")]
    Box,
    /// The cell edges at each axis's quantiles of the frame's AO ray
    /// origins (an `origin_histogram` pass before the keys).
    #[serde(rename = "quantile")]
    Quantile,
}

impl OriginGrid {
    /// Both grids, the default first.
    pub const ALL: [OriginGrid; 2] = [OriginGrid::Box, OriginGrid::Quantile];

    /// The name as the CLI and the run report write it (`box`, `quantile`).
    pub fn name(self) -> &'static str {
        match self {
            OriginGrid::Box => "box",
            OriginGrid::Quantile => "quantile",
        }
    }
}

impl FromStr for OriginGrid {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        OriginGrid::ALL.into_iter().find(|g| g.name() == s).ok_or_else(|| UnknownName {
            kind: "origin grid",
            given: s.to_string(),
            expected: "box, quantile",
        })
    }
}

impl fmt::Display for OriginGrid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything about a frame that is not the scene or the camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// AO samples per hit pixel, `N` (spec section 4; default 16).
    pub spp: u32,
    /// AO radius `R`; `None` means the spec's default `0.1 * diag`.
    pub radius: Option<f32>,
    /// Cranley-Patterson rotation of the Halton points per pixel (spec section 4).
    pub scramble: bool,
    /// The order in which AO rays are traced (spec section 7).
    pub order: Order,
    /// The sort used by the dynamic orders.
    pub sort: SortAlgorithm,
    /// Background colour, linear RGB (spec section 5; default black).
    pub background: [f32; 3],
    /// The ray/triangle test of both trace passes (default watertight).
    #[serde(default)]
    pub intersector: Intersector,
    /// The key of `hash32` and `csd32` (default: the spec's 32-bit key).
    #[serde(default)]
    pub key: SortKey,
    /// Where the key's origin cells lie (default: the spec's even grid
    /// over the origins' box; extension E10).
    #[serde(default)]
    pub origin_grid: OriginGrid,
    /// The BVH layout both trace passes traverse (default: the compressed
    /// wide BVH). It changes speed and memory, never the image: both
    /// layouts give the same hits.
    #[serde(default)]
    pub bvh: BvhLayout,
    /// Sample base-colour textures (spec section 5: off by default; extension E4).
    #[serde(default)]
    pub textures: bool,
    /// Report the order the trace passes consumed (`order_digest`,
    /// `shadow_order_digest`; see `schedule::digest`). Off by default: on
    /// the GPU it reads the sorted permutation back.
    #[serde(default)]
    pub order_digest: bool,
    /// The tile size (`--tile WxH`): `None` lets the renderer choose it
    /// from the device's per-binding limit and [`FrameSettings::memory_budget`]
    /// (extension E6, docs/spec-extensions.md).
    #[serde(default)]
    pub tile: Option<TileSize>,
    /// The bytes one tile's frame buffers may use at their peak
    /// (`--memory-budget`); `None` is [`DEFAULT_MEMORY_BUDGET`]. The
    /// scene's buffers (BVH, triangles, textures) are not in it.
    #[serde(default)]
    pub memory_budget: Option<u64>,
    /// Render only this rectangle of the `width x height` frame
    /// (`--tile-rect`): the images are its size, its pixels those of the
    /// whole frame. `None` renders the whole frame.
    #[serde(default)]
    pub region: Option<TileRect>,
}

impl Default for FrameSettings {
    fn default() -> Self {
        FrameSettings {
            width: 1024,
            height: 1024,
            spp: 16,
            radius: None,
            scramble: false,
            order: Order::Static1d,
            sort: SortAlgorithm::Radix,
            background: [0.0; 3],
            intersector: Intersector::Watertight,
            key: SortKey::SPEC,
            origin_grid: OriginGrid::Box,
            bvh: BvhLayout::Cwbvh,
            textures: false,
            order_digest: false,
            tile: None,
            memory_budget: None,
            region: None,
        }
    }
}

/// Settings that no renderer can honour.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingsError {
    /// Width or height is 0 or above [`MAX_IMAGE_SIDE`].
    #[error("image size {width}x{height} is outside 1..={max} per side")]
    ImageSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// The limit.
        max: u32,
    },
    /// More than [`MAX_SPP`] samples.
    #[error("{spp} samples per pixel is above the limit of {max}")]
    TooManySamples {
        /// Requested samples.
        spp: u32,
        /// The limit.
        max: u32,
    },
    /// The radius is not a finite positive number.
    #[error("AO radius {0} must be finite and greater than 0")]
    BadRadius(f32),
    /// A background component is not finite.
    #[error("background colour must be finite")]
    BadBackground,
    /// A sort key outside the bit budget (see [`SortKey::validate`]).
    #[error("sort key {0} does not fit: 32-bit keys need 3 x origin + 2 x direction bits <= 32, at most 10 bits per axis and 8 per angle")]
    BadKey(String),
    /// A tile size with a zero side.
    #[error("tile size {0} must be at least 1x1 pixels")]
    ZeroTile(TileSize),
    /// A region (`--tile-rect`) that is empty or reaches outside the frame.
    #[error("tile rectangle {rect} must be non-empty and inside the {width}x{height} frame")]
    BadRegion {
        /// The region.
        rect: TileRect,
        /// Frame width.
        width: u32,
        /// Frame height.
        height: u32,
    },
    /// A memory budget of 0 bytes.
    #[error("a memory budget of 0 bytes holds no tile")]
    ZeroBudget,
    /// The 64-bit key with an order other than `hash32`.
    #[error("the 64-bit key sorts only the hash32 order (csd32 compresses 32-bit keys), not {0}")]
    KeyOrder(String),
}

impl FrameSettings {
    /// Checks the settings against the stated limits.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if self.width == 0 || self.height == 0 || self.width > MAX_IMAGE_SIDE || self.height > MAX_IMAGE_SIDE {
            return Err(SettingsError::ImageSize { width: self.width, height: self.height, max: MAX_IMAGE_SIDE });
        }
        if self.spp > MAX_SPP {
            return Err(SettingsError::TooManySamples { spp: self.spp, max: MAX_SPP });
        }
        if let Some(r) = self.radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(SettingsError::BadRadius(r));
            }
        }
        if !self.background.iter().all(|c| c.is_finite()) {
            return Err(SettingsError::BadBackground);
        }
        self.key.validate()?;
        if let Some(tile) = self.tile.filter(|t| t.width == 0 || t.height == 0) {
            return Err(SettingsError::ZeroTile(tile));
        }
        if let Some(rect) = self.region.filter(|r| r.is_empty() || !r.inside(self.width, self.height)) {
            return Err(SettingsError::BadRegion { rect, width: self.width, height: self.height });
        }
        if self.memory_budget == Some(0) {
            return Err(SettingsError::ZeroBudget);
        }
        if self.key.is_wide() && self.order == Order::Csd32 {
            return Err(SettingsError::KeyOrder(self.order.name().to_string()));
        }
        Ok(())
    }

    /// The key the frame's keys are made with: [`SortKey::TILE_SORT`] for
    /// `tile-sort` and `coherent-gen` (their bins are fixed, extension E8),
    /// else `key`.
    pub fn sort_key(&self) -> SortKey {
        match self.order {
            order if order.is_tiled() => SortKey::TILE_SORT,
            _ => self.key,
        }
    }

    /// Whether the frame's AO keys use the quantile origin grid: the grid
    /// asked for, an order that sorts by a key (not the static orders,
    /// `tile-sort` or `coherent-gen`), and a key with an origin part (not
    /// `octant-32`, `octahedral-32` or a 32-bit split with 0 origin bits).
    pub fn quantile_grid(&self) -> bool {
        self.origin_grid == OriginGrid::Quantile
            && self.order.is_dynamic()
            && !self.order.is_tiled()
            && (self.order == Order::Hash192 || self.key.has_origin())
    }

    /// Whether the frame's AO keys are BVH-leaf keys (extension E11): a
    /// leaf key asked for and an order that sorts by `--key` (`hash32`,
    /// `csd32`; `hash192` has its own key, the tiled orders theirs).
    pub fn leaf_key(&self) -> bool {
        matches!(self.sort_key(), SortKey::Leaf { .. }) && matches!(self.order, Order::Hash32 | Order::Csd32)
    }

    /// The AO radius for a scene of diagonal `diag`: the given one, or the
    /// spec's default `0.1 * diag` (section 4).
    pub fn radius_for(&self, diag: f32) -> f32 {
        self.radius.unwrap_or(0.1 * diag)
    }

    /// The rectangle of the frame rendered: [`FrameSettings::region`] or
    /// the whole frame.
    pub fn region(&self) -> TileRect {
        self.region.unwrap_or(TileRect::whole(self.width, self.height))
    }

    /// The memory budget of one tile's frame buffers in bytes.
    pub fn memory_budget(&self) -> u64 {
        self.memory_budget.unwrap_or(DEFAULT_MEMORY_BUDGET)
    }
}

//! The passes of a frame as a type: [`Pass`], with the one function that
//! names them ([`Pass::name`]), the name the report's `passes`,
//! `skipped_passes` and `plan` write and `--plan` prints.

use crate::settings::SortAlgorithm;
use std::borrow::Cow;
use std::fmt;

/// A set of rays a frame traces: the AO rays (render contract section 4)
/// or the shadow rays (extension E2). The passes of the shadow set are
/// named with a `shadow_` prefix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RaySet {
    /// AO rays, slot `h * N + k` (the `static-1d` order), or `k * H + h`
    /// per sample batch for `static-3d`.
    Ao,
    /// Shadow rays, one per light per hit pixel (extension E2).
    Shadow,
}

/// The key a dynamic order sorts by (contract section 7; the 64-bit key of
/// the key-precision study).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum KeyKind {
    /// A 32-bit key (the contract's 24 + 8 bits, or another split).
    Hash32,
    /// The 64-bit key, held as the two low words of the 192-bit layout.
    Hash64,
    /// The 192-bit key.
    Hash192,
}

impl KeyKind {
    /// Whether the key is held in the six-word (192-bit) layout.
    pub fn is_wide(self) -> bool {
        !matches!(self, KeyKind::Hash32)
    }
}

/// One pass of a frame. Every WGSL pass under `shaders/` (and its CPU twin)
/// is one variant; the variants with `None` name a group of passes in a
/// skipped entry of the plan only (the report's `skipped_passes` lists
/// `keys` and `sort` for the static orders, `reorder` for a frame without
/// AO work).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Pass {
    /// One primary ray per pixel (contract section 2).
    PrimaryRays,
    /// Closest hit of every primary ray.
    ClosestHit,
    /// Flags, scan and scatter into the list of hit pixels.
    CompactHits,
    /// Shading frame of every hit pixel (contract section 3).
    HitPoints,
    /// Bilinear base-colour texture samples (extension E4).
    TextureFetch,
    /// `N` AO rays per hit pixel (contract section 4).
    AoRayGen,
    /// The AO stage's reordering as a whole (skipped entries only).
    Reorder,
    /// AABB of a ray set's origins (contract section 7).
    RayAabb(RaySet),
    /// Keys of a ray set (`None`: the key passes as a group).
    Keys(RaySet, Option<KeyKind>),
    /// Stable sort of the keys (`None`: the sort as a group).
    Sort(RaySet, Option<SortAlgorithm>),
    /// Compress-sort-decompress: run-length blocks (paper 3.3).
    CsdCompress(RaySet),
    /// Compress-sort-decompress: sort of the blocks.
    CsdSort(RaySet, SortAlgorithm),
    /// Compress-sort-decompress: blocks back to rays.
    CsdDecompress(RaySet),
    /// `tile-sort`: a counting sort of each tile of slots by a 4-bit
    /// direction bin (extension E8), the permutation in one dispatch.
    TileSort(RaySet),
    /// Rays into the traced order, regenerated from their slots.
    Gather(RaySet),
    /// AABB of the AO ray origins, reduced over the hit points (contract
    /// section 7): a dynamic order's AO set, fused `ray_aabb`.
    HitAabb,
    /// Histogram of the AO ray origins over their box, reduced over the
    /// hit points: the quantile origin grid's input (extension E10).
    OriginHistogram,
    /// Keys of every AO ray slot, each ray made in registers from its hit
    /// frame (contract section 7): a dynamic order's AO set, fused
    /// `ao_ray_gen` + `keys`.
    HitKeys(KeyKind),
    /// `coherent-gen`: the AO rays of each tile of slots made in registers
    /// from the hit frame and placed by their 4-bit direction bin (the
    /// `tile-sort` permutation) in one dispatch: fused `hit_keys` +
    /// `tile_sort`, with no key buffer and no origin box (issue 13 item 2).
    CoherentGen,
    /// Any-hit traversal (contract section 4).
    AnyHit(RaySet),
    /// Unoccluded samples per hit pixel.
    AoAccumulate,
    /// One shadow ray per light per hit pixel (extension E2).
    ShadowRays,
    /// Sorted shadow flags back to their slots (extension E2).
    ShadowScatter,
    /// Dot-normal shading (contract section 5).
    Shade,
    /// Lit, textured shading (extension E3).
    ShadeLit,
}

impl Pass {
    /// The pass's name in the report and the plan: the WGSL file's stem or
    /// entry (`any_hit`, `keys_hash32`, `sort_radix`, `csd_compress`), with
    /// `shadow_` before the passes of the shadow rays.
    pub fn name(&self) -> Cow<'static, str> {
        let sorted = |set: RaySet, name: &str| -> Cow<'static, str> {
            match set {
                RaySet::Ao => Cow::Owned(name.to_string()),
                RaySet::Shadow => Cow::Owned(format!("shadow_{name}")),
            }
        };
        match *self {
            Pass::PrimaryRays => "primary_rays".into(),
            Pass::ClosestHit => "closest_hit".into(),
            Pass::CompactHits => "compact_hits".into(),
            Pass::HitPoints => "hit_points".into(),
            Pass::TextureFetch => "texture_fetch".into(),
            Pass::AoRayGen => "ao_ray_gen".into(),
            Pass::Reorder => "reorder".into(),
            Pass::RayAabb(set) => sorted(set, "ray_aabb"),
            Pass::Keys(set, None) => sorted(set, "keys"),
            Pass::Keys(set, Some(KeyKind::Hash32)) => sorted(set, "keys_hash32"),
            Pass::Keys(set, Some(KeyKind::Hash64)) => sorted(set, "keys_hash64"),
            Pass::Keys(set, Some(KeyKind::Hash192)) => sorted(set, "keys_hash192"),
            Pass::Sort(set, None) => sorted(set, "sort"),
            Pass::Sort(set, Some(sort)) => sorted(set, &format!("sort_{}", sort.name())),
            Pass::CsdCompress(set) => sorted(set, "csd_compress"),
            Pass::CsdSort(set, sort) => sorted(set, &format!("csd_sort_{}", sort.name())),
            Pass::CsdDecompress(set) => sorted(set, "csd_decompress"),
            Pass::TileSort(set) => sorted(set, "tile_sort"),
            Pass::Gather(set) => sorted(set, "gather"),
            Pass::HitAabb => "hit_aabb".into(),
            Pass::OriginHistogram => "origin_histogram".into(),
            Pass::HitKeys(KeyKind::Hash32) => "hit_keys_hash32".into(),
            Pass::HitKeys(KeyKind::Hash64) => "hit_keys_hash64".into(),
            Pass::HitKeys(KeyKind::Hash192) => "hit_keys_hash192".into(),
            Pass::CoherentGen => "coherent_gen".into(),
            Pass::AnyHit(set) => sorted(set, "any_hit"),
            Pass::AoAccumulate => "ao_accumulate".into(),
            Pass::ShadowRays => "shadow_rays".into(),
            Pass::ShadowScatter => "shadow_scatter".into(),
            Pass::Shade => "shade".into(),
            Pass::ShadeLit => "shade_lit".into(),
        }
    }
}

impl fmt::Display for Pass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_report_names() {
        assert_eq!(Pass::AnyHit(RaySet::Shadow).name(), "shadow_any_hit");
        assert_eq!(Pass::Keys(RaySet::Ao, Some(KeyKind::Hash64)).name(), "keys_hash64");
        assert_eq!(Pass::CsdSort(RaySet::Shadow, SortAlgorithm::Bitonic).name(), "shadow_csd_sort_bitonic");
        assert_eq!(Pass::Sort(RaySet::Ao, None).name(), "sort");
        assert_eq!(Pass::Gather(RaySet::Ao).to_string(), "gather");
        assert_eq!(Pass::HitKeys(KeyKind::Hash192).name(), "hit_keys_hash192");
    }
}

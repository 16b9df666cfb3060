//! The frame's buffers and their sizes, computed once per frame
//! ([`FrameSizes`], after vello's `BufferSizes`): both renderers allocate
//! from it and the GPU's memory-budget refusal sums it, so a buffer cannot
//! be made without being counted.

use crate::layout::{AoRay, HitPoint, PrimaryHit};
use crate::schedule::pass::KeyKind;
use crate::schedule::RaySet;
use crate::settings::Order;

/// One buffer of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FrameBuffer {
    /// One primary ray per pixel.
    PrimaryRays,
    /// One closest hit per pixel.
    PrimaryHits,
    /// Hit flags, scanned in place into offsets (`compact_hits`).
    HitOffsets,
    /// The pixel of each hit (the compacted list).
    HitPixels,
    /// The hit index of each pixel (`u32::MAX` for background).
    HitOfPixel,
    /// The AO image.
    AoImage,
    /// The linear RGB image.
    RgbImage,
    /// The shading frame of each hit pixel.
    HitPoints,
    /// The textured albedo of each hit pixel (extension E4).
    HitAlbedo,
    /// Unoccluded samples per hit pixel.
    Visible,
    /// The rays of one trace batch of a ray set.
    RayBatch(RaySet),
    /// The occlusion flags of one trace batch.
    FlagBatch(RaySet),
    /// Sort values (slot ids) of a dynamic order, the whole ray set.
    SortValues(RaySet),
    /// Sort key word `w` (one word for 32-bit keys, six for the wide ones).
    SortKeyWord(RaySet, u8),
    /// What the sort (or c.s.d.) allocates itself: its double buffers,
    /// block arrays and the permutation (counted, made by the sort pass).
    SortScratch(RaySet),
    /// The occlusion flag of every shadow-ray slot.
    ShadowOccluded,
}

impl FrameBuffer {
    /// The buffer's label (GPU debug label and the name in a refusal).
    pub fn label(&self) -> String {
        let set = |s: &RaySet, what: &str| match s {
            RaySet::Ao => format!("AO {what}"),
            RaySet::Shadow => format!("shadow {what}"),
        };
        match self {
            FrameBuffer::PrimaryRays => "primary rays".into(),
            FrameBuffer::PrimaryHits => "primary hits".into(),
            FrameBuffer::HitOffsets => "hit flags and offsets".into(),
            FrameBuffer::HitPixels => "hit pixel list".into(),
            FrameBuffer::HitOfPixel => "hit map".into(),
            FrameBuffer::AoImage => "AO image".into(),
            FrameBuffer::RgbImage => "RGB image".into(),
            FrameBuffer::HitPoints => "hit points".into(),
            FrameBuffer::HitAlbedo => "hit albedo".into(),
            FrameBuffer::Visible => "visible counts".into(),
            FrameBuffer::RayBatch(s) => set(s, "ray batch"),
            FrameBuffer::FlagBatch(s) => set(s, "occluded flag batch"),
            FrameBuffer::SortValues(s) => set(s, "sort values (slot ids)"),
            FrameBuffer::SortKeyWord(s, w) => set(s, &format!("sort key word {w}")),
            FrameBuffer::SortScratch(s) => set(s, "sort scratch"),
            FrameBuffer::ShadowOccluded => "shadow occluded flags".into(),
        }
    }
}

/// The stages of a frame, for buffer lifetimes: a buffer lives through
/// the phases it lists, and the budget is checked against each phase's sum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Phase {
    /// Primary rays, closest hit, compaction.
    Head,
    /// Hit points and texture fetches.
    Hits,
    /// AO rays: generation, reordering, trace, accumulation.
    Ao,
    /// Shadow rays (extension E2).
    Shadows,
    /// Shading and readback.
    Shade,
}

impl Phase {
    /// Every phase, in frame order.
    pub const ALL: [Phase; 5] = [Phase::Head, Phase::Hits, Phase::Ao, Phase::Shadows, Phase::Shade];

    /// The phase's name in a refusal.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Head => "stage 1 (primary rays and hits)",
            Phase::Hits => "the hit stage",
            Phase::Ao => "the AO stage",
            Phase::Shadows => "the shadow stage",
            Phase::Shade => "shading",
        }
    }
}

/// A buffer's size and lifetime.
#[derive(Clone, Debug, PartialEq)]
pub struct BufferSize {
    /// Which buffer.
    pub buffer: FrameBuffer,
    /// Items it holds (at least the batch's or set's count).
    pub items: u64,
    /// Bytes per item.
    pub item_bytes: u64,
    /// First and last phase it lives in.
    pub live: (Phase, Phase),
}

impl BufferSize {
    /// Its bytes.
    pub fn bytes(&self) -> u64 {
        self.items * self.item_bytes
    }

    /// Whether it lives in `phase`.
    pub fn lives_in(&self, phase: Phase) -> bool {
        self.live.0 <= phase && phase <= self.live.1
    }
}

/// Every buffer of a frame with its size (see the module docs).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameSizes {
    /// The buffers, in allocation order.
    pub buffers: Vec<BufferSize>,
}

/// What the sizes depend on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SizeInput {
    /// Pixels of the frame.
    pub pixels: u64,
    /// Hit pixels (before compaction: `None`, only the head is sized).
    pub hits: Option<u64>,
    /// AO samples per hit pixel (0 when the AO stage does not run).
    pub spp: u32,
    /// Shadow rays per hit pixel (0 when the shadow stage does not run).
    pub lights: u32,
    /// The frame's order.
    pub order: Order,
    /// The key of a dynamic order.
    pub key: KeyKind,
    /// Rays per AO trace batch.
    pub ao_batch: u64,
    /// Rays per shadow trace batch.
    pub shadow_batch: u64,
    /// Whether the AO rays have records (a trace batch of them): false for
    /// a dynamic order whose trace reads through the permutation.
    pub ao_ray_records: bool,
    /// Whether the AO keys are BVH-leaf keys (extension E11), which read
    /// the hit pixels and primary hits in the AO phase: both live to it.
    pub leaf_key: bool,
}

const RAY: u64 = std::mem::size_of::<AoRay>() as u64;

impl FrameSizes {
    /// The sizes of a frame (contract section 6: only what the frame runs).
    pub fn new(input: &SizeInput) -> FrameSizes {
        use FrameBuffer as B;
        use Phase::*;
        let mut s = FrameSizes::default();
        let px = input.pixels;
        let mut add =
            |buffer, items: u64, item_bytes: u64, live| s.buffers.push(BufferSize { buffer, items, item_bytes, live });
        add(B::PrimaryRays, px, RAY, (Head, Hits));
        let hit_frame_end = if input.leaf_key { Ao } else { Hits };
        add(B::PrimaryHits, px, std::mem::size_of::<PrimaryHit>() as u64, (Head, hit_frame_end));
        add(B::HitOffsets, px, 4, (Head, Head));
        add(B::HitPixels, px, 4, (Head, hit_frame_end));
        add(B::HitOfPixel, px, 4, (Head, Shade));
        add(B::AoImage, px, 4, (Head, Shade));
        add(B::RgbImage, px, 12, (Head, Shade));
        let Some(hits) = input.hits else { return s };
        add(B::HitPoints, hits, std::mem::size_of::<HitPoint>() as u64, (Hits, Shade));
        add(B::HitAlbedo, hits, 16, (Hits, Shade));
        add(B::Visible, hits, 4, (Hits, Shade));
        let sets =
            [(RaySet::Ao, input.spp, input.ao_batch, Ao), (RaySet::Shadow, input.lights, input.shadow_batch, Shadows)];
        for (set, per_hit, batch, phase) in sets {
            let slots = hits * per_hit as u64;
            if slots == 0 {
                continue;
            }
            let batch = batch.min(slots).max(1);
            // A fused trace's AO rays are made where they are used: no ray records.
            if set == RaySet::Shadow || input.ao_ray_records {
                add(B::RayBatch(set), batch, RAY, (phase, phase));
            }
            add(B::FlagBatch(set), batch, 4, (phase, phase));
            if set == RaySet::Shadow {
                add(B::ShadowOccluded, slots, 4, (Shadows, Shade));
            }
            if !input.order.is_dynamic() {
                continue;
            }
            add(B::SortValues(set), slots, 4, (phase, phase));
            if set == RaySet::Ao && input.order == Order::CoherentGen {
                // Its one pass writes the permutation alone: no keys, no sort.
                continue;
            }
            let words = if input.key.is_wide() { 6 } else { 1 };
            for w in 0..words {
                add(B::SortKeyWord(set, w), slots, 4, (phase, phase));
            }
            // The sort's own buffers: key and value double buffers and the
            // permutation (28 + 4 bytes a slot for the six-word keys; 8 + 4
            // plus c.s.d.'s 12 bytes of blocks for 32-bit keys).
            let scratch = if words == 6 { 28 + 4 } else { 8 + 4 + 12 };
            add(B::SortScratch(set), slots, scratch, (phase, phase));
        }
        s
    }

    /// The size of `buffer`, if the frame has it.
    pub fn get(&self, buffer: FrameBuffer) -> Option<&BufferSize> {
        self.buffers.iter().find(|b| b.buffer == buffer)
    }

    /// Items of `buffer` (0 when the frame has none).
    pub fn items(&self, buffer: FrameBuffer) -> u64 {
        self.get(buffer).map_or(0, |b| b.items)
    }

    /// The buffers live in `phase`.
    pub fn live_in(&self, phase: Phase) -> impl Iterator<Item = &BufferSize> {
        self.buffers.iter().filter(move |b| b.lives_in(phase))
    }

    /// Bytes live in `phase`.
    pub fn bytes_in(&self, phase: Phase) -> u64 {
        self.live_in(phase).map(BufferSize::bytes).sum()
    }

    /// The phase with the most bytes live, and its bytes, among `phases`.
    pub fn peak(&self, phases: &[Phase]) -> Option<(Phase, u64)> {
        phases.iter().map(|&p| (p, self.bytes_in(p))).max_by_key(|&(_, b)| b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_head_is_76_bytes_a_pixel_and_sorted_frames_count_their_sort() {
        let mut input = SizeInput {
            pixels: 100,
            hits: None,
            spp: 4,
            lights: 0,
            order: Order::Hash192,
            key: KeyKind::Hash192,
            ao_batch: 1 << 20,
            shadow_batch: 1 << 20,
            ao_ray_records: false,
            leaf_key: false,
        };
        assert_eq!(FrameSizes::new(&input).bytes_in(Phase::Head), 7600);
        input.hits = Some(10);
        let s = FrameSizes::new(&input);
        assert_eq!(s.items(FrameBuffer::SortKeyWord(RaySet::Ao, 5)), 40);
        assert!(s.get(FrameBuffer::ShadowOccluded).is_none());
        // No AO ray batch: a fused trace's AO rays have no records.
        assert!(s.get(FrameBuffer::RayBatch(RaySet::Ao)).is_none());
        assert_eq!(s.bytes_in(Phase::Ao), 100 * 20 + 10 * (48 + 16 + 4) + 40 * (4 + 4 + 24 + 32));
        // A leaf key reads the hit pixels and primary hits in the AO phase.
        input.leaf_key = true;
        let leaf = FrameSizes::new(&input);
        assert_eq!(leaf.bytes_in(Phase::Ao), s.bytes_in(Phase::Ao) + 100 * (16 + 4));
        assert_eq!(leaf.bytes_in(Phase::Shadows), s.bytes_in(Phase::Shadows));
    }
}

//! The fused passes of a dynamic order's AO rays against their CPU twins:
//! `hit_aabb` (the ray AABB from the hit points), `hit_keys` (keys of rays
//! made in registers from the hit frame), `any_hit`'s `sorted` entry (the
//! trace reading its rays through the permutation) and `ao_accumulate`'s
//! `sorted` entry. The CPU twins are also held to the unfused passes they
//! replace (exactly: `ray_aabb` / `keys_*` of the `ao_ray_gen` rays,
//! `any_hit` of the `gather_rays` rays). Inputs are seeded, outputs filled
//! with noise first; integers exact except where the GPU's ray may differ
//! from the CPU's in a last bit (driver `sin`/`cos`, spec 5a), as stated.

mod hit_frame;

use glam::Vec3;
use hit_frame::{init, key_outputs, key_words, noisy, random_points, Rng};
use rayorder_accel::SceneBvh;
use rayorder_core::key_zoo::{keys_zoo32, keys_zoo64, KeyFamily};
use rayorder_core::keys::{keys_hash192, keys_hash32, keys_hash64, keys_split32, ray_aabb, KeyParams, KeySplit};
use rayorder_core::layout::{AoParams, AoRay, HitPoint, PrimaryHit};
use rayorder_core::passes;
use rayorder_core::sampling::halton_table;
use rayorder_core::schedule::KeyKind;
use rayorder_core::settings::{BvhLayout, Intersector, SortKey};
use rayorder_gpu::context::{test_context, GpuContext};
use rayorder_gpu::kernel::{read_buffer, storage, PassTimer};
use rayorder_gpu::passes::frame::{AoAccumulate, AoAccumulateSorted, AoRayGen, AoRayGenBuffers};
use rayorder_gpu::passes::hit_keys::{HaltonUniform, HitAabb, HitAabbBuffers, HitKeyInputs, HitKeys, KeyWords};
use rayorder_gpu::passes::keys::{KeySlots, Keys, Keys192, Keys32, RayAabb, AABB_TILE, KEYS_WORKGROUP};
use rayorder_gpu::passes::trace::{AnyHit, AnyHitSorted, GpuBvh};

/// A random permutation of `0..n` (Fisher-Yates).
fn random_perm(n: usize, rng: &mut Rng) -> Vec<u32> {
    let mut perm: Vec<u32> = (0..n as u32).collect();
    for i in (1..n).rev() {
        perm.swap(i, rng.below(i as u32 + 1) as usize);
    }
    perm
}

const WG: usize = 256;
/// Items past 65,535 work groups of 256 (a 2-D dispatch).
const PAST_GROUPS: usize = 65_535 * 256 + 1;

#[test]
fn hit_aabb_matches_the_cpu_twin_and_the_ray_aabb() {
    let Some(ctx) = test_context() else { return };
    let pass = HitAabb::new(&ctx).unwrap();
    let tile = AABB_TILE as usize;
    for (case, &hits) in [0usize, 1, WG - 1, WG, WG + 1, tile + 1, 100_003].iter().enumerate() {
        let points = random_points(hits, case as u64 + 1);
        let aabb = RayAabb::new_buffer(&ctx);
        let mut timer = PassTimer::new(&ctx);
        let buf = init(&ctx, "points", &points);
        pass.record(&ctx, &mut timer, HitAabbBuffers { points: &buf, aabb: &aabb }, hits as u32).unwrap();
        timer.finish().unwrap();
        let (gmin, gmax) = RayAabb::read(&ctx, &aabb).unwrap();
        let (cmin, cmax) = passes::hit_aabb(&points);
        assert_eq!((gmin.to_array(), gmax.to_array()), (cmin.to_array(), cmax.to_array()), "{hits} hit points");
        // The twin equals the AABB of the generated rays' origins.
        let spp = 3;
        let params = AoParams { spp, scramble: 1, radius: 1.0, hit_count: hits as u32 };
        let mut rays = vec![AoRay::default(); hits * spp as usize];
        passes::ao_ray_gen(&params, &halton_table(spp), &points, &mut rays);
        assert_eq!(ray_aabb(&rays), (cmin, cmax), "{hits}: hit_aabb vs ray_aabb");
    }
}

/// Compares `gpu` with `cpu` keys: a key may differ where the GPU's ray
/// differs from the CPU's in a last bit (direction within 1e-6, driver
/// `sin` / `cos`; spec 5a), which moves it across a bin edge: at most 1 in
/// 20,000 for the binned keys. (The 192-bit key quantizes directions to 21
/// bits, so it differs far more often; it is held to the GPU's unfused
/// path instead, bit for bit.)
fn assert_keys_close<T: PartialEq>(gpu: &[T], cpu: &[T], what: &str) {
    assert_eq!(gpu.len(), cpu.len());
    let differ = gpu.iter().zip(cpu).filter(|(g, c)| g != c).count();
    assert!(differ <= cpu.len().div_ceil(20_000), "{what}: {differ} of {} keys differ", cpu.len());
}

/// Compares octahedral keys (extension E7, 16 bits a coordinate): the
/// GPU's AO directions differ from the CPU's in a last bit (see
/// [`assert_keys_close`]), which moves a 16-bit coordinate by one step
/// in about 1 of 3,500 rays here (28 of 100,003 measured). So at most 1 in
/// 1,000 keys may differ, each by at most one step in each coordinate.
/// (Bit for bit, the key function is held to its twin on the same rays by
/// `reorder_passes.rs`.)
fn assert_octahedral_close(gpu: &[u32], cpu: &[u32], what: &str) {
    let unspread = |k: u32, s: u32| (0..16).fold(0i64, |v, b| v | ((((k >> (2 * b + s)) & 1) as i64) << b));
    let mut differ = 0;
    for (&g, &c) in gpu.iter().zip(cpu) {
        if g != c {
            differ += 1;
            let (du, dv) = (unspread(g, 0) - unspread(c, 0), unspread(g, 1) - unspread(c, 1));
            assert!(du.abs() <= 1 && dv.abs() <= 1, "{what}: key {g:#x} vs {c:#x} differ by ({du}, {dv}) steps");
        }
    }
    assert!(differ <= cpu.len().div_ceil(1000), "{what}: {differ} of {} octahedral keys differ", cpu.len());
}

/// The unfused GPU path of the same slots: `ao_ray_gen` rays, then the
/// `keys.wgsl` entry of `(kind, key)`; the key words, one `Vec` per word.
fn gpu_unfused_keys(
    ctx: &GpuContext,
    keys: &Keys,
    params: &KeyParams,
    (kind, key): (KeyKind, SortKey),
    (ao, halton, points): (&AoParams, &wgpu::Buffer, &wgpu::Buffer),
    slots: usize,
) -> Vec<Vec<u32>> {
    let gen = AoRayGen::new(ctx).unwrap();
    let rays = storage(ctx, "rays", (slots.max(1) * std::mem::size_of::<AoRay>()) as u64);
    let wide = kind != KeyKind::Hash32;
    let words: Vec<wgpu::Buffer> = (0..if wide { 6 } else { 1 }).map(|w| noisy(ctx, "word", slots, w + 11)).collect();
    let values = noisy(ctx, "values", slots, 19);
    let mut timer = PassTimer::new(ctx);
    gen.record_slots(ctx, &mut timer, ao, AoRayGenBuffers { halton, points, rays: &rays }, 0, slots as u32);
    let s = KeySlots { count: slots as u32, offset: 0 };
    match kind {
        KeyKind::Hash32 => {
            let b = Keys32 { rays: &rays, keys: &words[0], values: &values };
            if matches!(key, SortKey::Family { .. }) {
                keys.record_zoo32(ctx, &mut timer, params, key, b, s).unwrap();
            } else {
                keys.record_split32(ctx, &mut timer, params, key, b, s).unwrap();
            }
        }
        _ => {
            let w = [&words[0], &words[1], &words[2], &words[3], &words[4], &words[5]];
            let b = Keys192 { rays: &rays, words: w, values: &values };
            if kind == KeyKind::Hash64 && matches!(key, SortKey::Family { .. }) {
                keys.record_zoo64(ctx, &mut timer, params, key, b, s).unwrap();
            } else if kind == KeyKind::Hash64 {
                keys.record_hash64(ctx, &mut timer, params, b, s).unwrap();
            } else {
                keys.record_hash192(ctx, &mut timer, params, b, s).unwrap();
            }
        }
    }
    timer.finish().unwrap();
    words.iter().map(|w| read_buffer(ctx, w, slots).unwrap()).collect()
}

#[test]
fn hit_keys_match_the_cpu_twins_and_the_keys_of_the_generated_rays() {
    let Some(ctx) = test_context() else { return };
    let keys = Keys::new(&ctx).unwrap();
    let hit_keys = HitKeys::new(&ctx).unwrap();
    let kw = KEYS_WORKGROUP as usize;
    let spp = 16u32;
    let halton = halton_table(spp);
    let halton_buf = HaltonUniform::buffer(&ctx, &halton).unwrap();
    let mut kinds = vec![
        (KeyKind::Hash32, SortKey::SPEC),
        (KeyKind::Hash32, SortKey::Split32 { origin_bits: 6, dir_bits: 7 }),
        (KeyKind::Hash64, SortKey::Key64),
        (KeyKind::Hash192, SortKey::SPEC),
    ];
    // Extension E7's family keys, each at its width.
    kinds.extend(SortKey::FAMILIES.map(|k| (if k.is_wide() { KeyKind::Hash64 } else { KeyKind::Hash32 }, k)));
    // One invocation per hit point: sizes around the work group in hits
    // (x 16 slots), ragged ends, and 16.7M slots. (A dispatch of hits
    // cannot pass 65,535 groups of 256: 16.7M hit points are 805 MB, past
    // any binding of `points`.)
    let n = spp as usize;
    let sizes = [0usize, 1, kw - 1, n * (kw - 1), n * kw, n * kw + 1, 100_003, PAST_GROUPS];
    for (case, &slots) in sizes.iter().enumerate() {
        let hits = slots.div_ceil(spp as usize).max(1);
        let points = random_points(hits, case as u64 + 20);
        let points_buf = init(&ctx, "points", &points);
        let ao = AoParams { spp, scramble: (case % 2) as u32, radius: 2.0, hit_count: hits as u32 };
        let mut rays = vec![AoRay::default(); hits * spp as usize];
        passes::ao_ray_gen(&ao, &halton, &points, &mut rays);
        let params = KeyParams::from_rays(&rays);
        let rays = &rays[..slots];
        for &(kind, key) in &kinds {
            // Past 65,535 groups only the spec's key (the others share the dispatch).
            if slots == PAST_GROUPS && key != SortKey::SPEC {
                continue;
            }
            let what = format!("{kind:?} {key:?} slots={slots}");
            let (words, values) = key_outputs(&ctx, kind != KeyKind::Hash32, slots);
            let out = key_words(&words);
            let inputs = HitKeyInputs { ao: &ao, halton: &halton_buf, points: &points_buf, leaf: None };
            // Two dispatches, the second from an offset.
            let cut = slots / 3;
            let mut timer = PassTimer::new(&ctx);
            for (offset, count) in [(0, cut), (cut, slots - cut)] {
                let s = KeySlots { count: count as u32, offset: offset as u32 };
                hit_keys.record(&ctx, &mut timer, &params, (kind, key), inputs, out, &values, s).unwrap();
            }
            timer.finish().unwrap();
            let ids: Vec<u32> = (0..slots as u32).collect();
            assert_eq!(read_buffer::<u32>(&ctx, &values, slots).unwrap(), ids, "{what}: values");
            let gw: Vec<Vec<u32>> = words.iter().map(|w| read_buffer(&ctx, w, slots).unwrap()).collect();
            // On the device the fused pass gives the unfused one's bits
            // (the same `ao_ray` and key functions); its rays fit a binding
            // up to 4M slots.
            if slots <= 100_003 {
                let halton_storage = init(&ctx, "halton", &halton);
                let unfused =
                    gpu_unfused_keys(&ctx, &keys, &params, (kind, key), (&ao, &halton_storage, &points_buf), slots);
                assert!(unfused == gw, "{what}: fused and unfused GPU keys differ");
            }
            match kind {
                KeyKind::Hash32 if matches!(key, SortKey::Family { .. }) => {
                    let SortKey::Family { family, .. } = key else { unreachable!() };
                    let (mut twin, mut unfused) = (vec![0u32; slots], vec![1u32; slots]);
                    passes::hit_keys_zoo32(&params, family, 0, &ao, &halton, &points, &mut twin);
                    keys_zoo32(&params, family, rays, &mut unfused);
                    assert_eq!(twin, unfused, "{what}: twin vs keys of ao_ray_gen");
                    if family == KeyFamily::Octahedral {
                        assert_octahedral_close(&gw[0], &twin, &what);
                    } else {
                        // Origins have the CPU's bits, and these families
                        // quantize directions to 5 bits or fewer (or to
                        // the end point's): exact on the frames tested.
                        assert_eq!(gw[0], twin, "{what}: GPU vs CPU twin");
                    }
                }
                KeyKind::Hash64 if matches!(key, SortKey::Family { .. }) => {
                    let SortKey::Family { family, .. } = key else { unreachable!() };
                    let (mut twin, mut unfused) = (vec![0u64; slots], vec![1u64; slots]);
                    passes::hit_keys_zoo64(&params, family, 0, &ao, &halton, &points, &mut twin);
                    keys_zoo64(&params, family, rays, &mut unfused);
                    assert_eq!(twin, unfused, "{what}: twin vs keys of ao_ray_gen");
                    let g: Vec<u64> = (0..slots).map(|i| gw[0][i] as u64 | (gw[1][i] as u64) << 32).collect();
                    assert!((0..slots).all(|i| (2..6).all(|w| gw[w][i] == 0)), "{what}: words 2..5 zero");
                    assert_eq!(g, twin, "{what}: GPU vs CPU twin");
                }
                KeyKind::Hash32 => {
                    let (mut twin, mut unfused) = (vec![0u32; slots], vec![1u32; slots]);
                    if key == SortKey::SPEC {
                        passes::hit_keys_hash32(&params, 0, &ao, &halton, &points, &mut twin);
                        keys_hash32(&params, rays, &mut unfused);
                    } else {
                        let split = KeySplit::new(6, 7).unwrap();
                        passes::hit_keys_split32(&params, &split, 0, &ao, &halton, &points, &mut twin);
                        keys_split32(&params, &split, rays, &mut unfused);
                    }
                    assert_eq!(twin, unfused, "{what}: twin vs keys of ao_ray_gen");
                    assert_keys_close(&gw[0], &twin, &what);
                }
                KeyKind::Hash64 => {
                    let (mut twin, mut unfused) = (vec![0u64; slots], vec![1u64; slots]);
                    passes::hit_keys_hash64(&params, 0, &ao, &halton, &points, &mut twin);
                    keys_hash64(&params, rays, &mut unfused);
                    assert_eq!(twin, unfused, "{what}: twin vs keys of ao_ray_gen");
                    let g: Vec<u64> = (0..slots).map(|i| gw[0][i] as u64 | (gw[1][i] as u64) << 32).collect();
                    assert!((0..slots).all(|i| (2..6).all(|w| gw[w][i] == 0)), "{what}: words 2..5 zero");
                    assert_keys_close(&g, &twin, &what);
                }
                KeyKind::Hash192 => {
                    let (mut twin, mut unfused) = (vec![[0u32; 6]; slots], vec![[1u32; 6]; slots]);
                    passes::hit_keys_hash192(&params, 0, &ao, &halton, &points, &mut twin);
                    keys_hash192(&params, rays, &mut unfused);
                    assert_eq!(twin, unfused, "{what}: twin vs keys of ao_ray_gen");
                    // The origin components (bits 0..72 of the interleave
                    // hold c0..c2 at 6b, 6b+1, 6b+2) agree exactly.
                    let origin_bits = |k: [u32; 6]| -> Vec<u32> {
                        (0..144).filter(|g| g % 6 < 3).map(|g| (k[g / 32] >> (g % 32)) & 1).collect()
                    };
                    for i in 0..slots {
                        let g: [u32; 6] = std::array::from_fn(|w| gw[w][i]);
                        if g != twin[i] {
                            assert_eq!(origin_bits(g), origin_bits(twin[i]), "{what}: slot {i} origin bits");
                        }
                    }
                }
            }
        }
    }
}

/// The AO frame of a built-in scene on the CPU: its hit points.
fn scene_points(scene: &rayorder_scene::Scene, bvh: &SceneBvh, width: u32, height: u32) -> Vec<HitPoint> {
    let basis = scene.camera_or_framed().basis(width, height).unwrap();
    let pixels = (width * height) as usize;
    let mut rays = vec![AoRay::default(); pixels];
    passes::primary_rays(&basis, &rayorder_core::tile::TileRect::whole(basis.width, basis.height), &mut rays);
    let mut hits = vec![PrimaryHit::NONE; pixels];
    passes::closest_hit(bvh.view(), &rays, &mut hits);
    let (mut hit_of_pixel, mut hit_pixels) = (vec![0u32; pixels], Vec::new());
    let count = passes::compact_hits(&hits, &mut hit_of_pixel, &mut hit_pixels);
    let surface = rayorder_scene::records::surface_triangles(scene);
    let mut points = vec![HitPoint::default(); count as usize];
    passes::hit_points(&surface, &hits, &rays, &hit_pixels, &mut points);
    points
}

#[test]
fn sorted_any_hit_and_accumulation_match_the_cpu_twins_and_the_gathered_trace() {
    let Some(ctx) = test_context() else { return };
    let accumulate = AoAccumulate::new(&ctx).unwrap();
    let mut rng = Rng(5);
    // (scene, width, height, spp): the last past 65,535 groups of 128.
    let frames = [("city", 64, 48, 8u32), ("corner", 32, 32, 4), ("corner", 1024, 640, 32)];
    for layout in BvhLayout::ALL {
        let trace = AnyHit::new(&ctx, layout).unwrap();
        for (name, width, height, spp) in frames {
            if width > 64 && layout == BvhLayout::Bvh2 {
                continue; // one layout is enough for the dispatch size
            }
            let scene = rayorder_scene::builtin::build(name).unwrap();
            let bvh = SceneBvh::build(&scene, layout).unwrap();
            let gpu_bvh = GpuBvh::upload(&ctx, &bvh).unwrap();
            let points = scene_points(&scene, &bvh, width, height);
            let hits = points.len();
            assert!(hits > 0, "{name}: no hit pixels");
            let n = hits * spp as usize;
            if width > 64 {
                assert!(n > 65_535 * 128, "{name}: {n} rays do not pass 65,535 groups of 128");
            }
            let ao = AoParams { spp, scramble: 1, radius: 0.1 * scene.bounds().diagonal(), hit_count: hits as u32 };
            let halton = halton_table(spp);
            let perm = random_perm(n, &mut rng);
            let (halton_buf, points_buf, perm_buf) =
                (init(&ctx, "halton", &halton), init(&ctx, "points", &points), init(&ctx, "perm", &perm));
            // CPU: the twin is the trace of the gathered rays, with the cast bit.
            let mut twin = vec![7u32; n];
            passes::any_hit_sorted(bvh.view(), &ao, 0, &halton, &points, &perm, &mut twin, Intersector::default());
            let mut gathered = vec![AoRay::default(); n];
            passes::gather_rays(&ao, 0, &halton, &points, &perm, &mut gathered);
            let mut flags = vec![0u32; n];
            passes::any_hit(bvh.view(), &gathered, &mut flags);
            for i in 0..n {
                let cast = if gathered[i].is_cast() { passes::CAST } else { 0 };
                assert_eq!(twin[i], flags[i] | cast, "{name} {layout}: position {i}");
            }
            let mut visible_cpu = vec![0u32; hits];
            let cast_cpu = passes::ao_accumulate_sorted(spp, 0, &perm, &twin, &mut visible_cpu);
            let mut unfused = vec![0u32; hits];
            passes::ao_accumulate(&gathered, &flags, &mut unfused);
            assert_eq!(visible_cpu, unfused, "{name} {layout}: sorted accumulation vs ao_accumulate");
            assert_eq!(cast_cpu, gathered.iter().filter(|r| r.is_cast()).count() as u64);

            // GPU, in batches (the last short; sizes around the group of 128).
            let batch = if n > 1_000_000 { n } else { (n / 3).max(1) };
            let visible = noisy(&ctx, "visible", hits, 3);
            let counters = noisy(&ctx, "counters", 4, 4);
            let mut timer = PassTimer::new(&ctx);
            accumulate.clear(&mut timer, &visible, &counters);
            timer.finish().unwrap();
            let mut codes = Vec::with_capacity(n);
            // Spans around the group of 128 (the first empty), then batches.
            let mut spans: Vec<(usize, usize)> = Vec::new();
            let mut first = 0;
            for count in [0usize, 1, 127, 128, 129].into_iter().chain(std::iter::repeat(batch)) {
                if first >= n {
                    break;
                }
                let count = count.min(n - first);
                spans.push((first, count));
                first += count;
            }
            for (first, count) in spans {
                let occluded = noisy(&ctx, "occluded", count, count as u32 + 1);
                let mut timer = PassTimer::new(&ctx);
                let b = AnyHitSorted {
                    bvh_nodes: gpu_bvh.nodes(),
                    bvh_tris: gpu_bvh.triangles(),
                    occluded: &occluded,
                    halton: &halton_buf,
                    points: &points_buf,
                    perm: &perm_buf,
                };
                let span = (&ao, first as u32, count as u32);
                trace.record_sorted(&ctx, &mut timer, b, span, Intersector::default()).unwrap();
                let b =
                    AoAccumulateSorted { occluded: &occluded, visible: &visible, counters: &counters, perm: &perm_buf };
                accumulate.record_sorted(&ctx, &mut timer, &ao, b, first as u32, count as u32);
                timer.finish().unwrap();
                codes.extend(read_buffer::<u32>(&ctx, &occluded, count).unwrap());
            }
            assert_eq!(codes.len(), n, "{name}: every position traced once");
            let differ = codes.iter().zip(&twin).filter(|(g, c)| g != c).count();
            assert!(differ <= n / 100_000, "{name} {layout}: {differ} of {n} codes differ");
            // The cast bit depends on the ray alone: only the occluded bit may differ.
            let cast_differ = codes.iter().zip(&twin).filter(|(g, c)| (*g ^ *c) & !passes::OCCLUDED != 0).count();
            assert!(cast_differ <= n / 100_000, "{name} {layout}: {cast_differ} cast bits differ");
            let gv: Vec<u32> = read_buffer(&ctx, &visible, hits).unwrap();
            let cast: Vec<u32> = read_buffer(&ctx, &counters, 1).unwrap();
            // The GPU's accumulation of its own codes, exactly.
            let mut expected = vec![0u32; hits];
            let expected_cast = passes::ao_accumulate_sorted(spp, 0, &perm, &codes, &mut expected);
            assert_eq!(gv, expected, "{name} {layout}: visible");
            assert_eq!(cast[0] as u64, expected_cast, "{name} {layout}: cast rays");
            println!("{name} {layout}: {n} sorted AO rays, {differ} codes differ");
        }
    }
}

/// The sorted trace against the gather + linear trace it replaces, on the
/// same sorted positions and device, alternating (not a check: run with
/// `cargo test -p rayorder-gpu --test fused_passes -- --ignored --nocapture`,
/// `RAYORDER_TIMING_SCENE` naming an OBJ, default The City in an optional local scene folder).
#[test]
#[ignore]
fn sorted_trace_timing_against_gather_and_linear() {
    use rayorder_core::camera::Camera;
    use rayorder_gpu::passes::frame::{AoAccumulateBuffers, GatherRays, GatherRaysBuffers};
    use rayorder_gpu::passes::trace::AnyHitLinear;
    let Some(ctx) = test_context() else { return };
    let path = std::env::var("RAYORDER_TIMING_SCENE").unwrap_or_else(|_| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/scenes/the-city/the_city.obj").into()
    });
    let scene = rayorder_scene::open(&path).unwrap();
    let bvh = SceneBvh::build(&scene, BvhLayout::Cwbvh).unwrap();
    let gpu_bvh = GpuBvh::upload(&ctx, &bvh).unwrap();
    let camera =
        Camera { eye: Vec3::new(5.0, 6.5, 5.0), target: Vec3::new(-3.0, 0.8, -6.0), up: Vec3::Y, vfov_deg: 50.0 };
    let mut scene2 = scene.clone();
    scene2.camera = Some(camera);
    let points = scene_points(&scene2, &bvh, 1024, 1024);
    let spp = 16u32;
    let hits = points.len();
    let n = hits * spp as usize;
    let ao = AoParams { spp, scramble: 1, radius: 0.1 * scene.bounds().diagonal(), hit_count: hits as u32 };
    let halton = halton_table(spp);
    let mut rays = vec![AoRay::default(); n];
    passes::ao_ray_gen(&ao, &halton, &points, &mut rays);
    let params = KeyParams::from_rays(&rays);
    let mut keys = vec![0u32; n];
    keys_hash32(&params, &rays, &mut keys);
    drop(rays);
    let perm = rayorder_core::order::hash32_order(&keys, rayorder_core::settings::SortAlgorithm::Radix);
    let (halton_buf, points_buf, perm_buf) =
        (init(&ctx, "halton", &halton), init(&ctx, "points", &points), init(&ctx, "perm", &perm));
    let trace = AnyHit::new(&ctx, BvhLayout::Cwbvh).unwrap();
    let gather = GatherRays::new(&ctx).unwrap();
    let count = n.min(4 << 20) as u32;
    let rays = storage(&ctx, "rays", count as u64 * 32);
    let occ = storage(&ctx, "occluded", count as u64 * 4);
    let (visible, counters) = (storage(&ctx, "visible", hits as u64 * 4), storage(&ctx, "counters", 16));
    let (key_buf, values) = (storage(&ctx, "keys", count as u64 * 4), storage(&ctx, "values", count as u64 * 4));
    let (accumulate, gen) = (AoAccumulate::new(&ctx).unwrap(), AoRayGen::new(&ctx).unwrap());
    let (keys, hit_keys) = (Keys::new(&ctx).unwrap(), HitKeys::new(&ctx).unwrap());
    let halton_u = HaltonUniform::buffer(&ctx, &halton).unwrap();
    for run in 0..3 {
        let mut t = PassTimer::new(&ctx);
        let b = GatherRaysBuffers { halton: &halton_buf, points: &points_buf, perm: &perm_buf, rays: &rays };
        gather.record(&ctx, &mut t, &ao, b, 0, count);
        let b = AnyHitLinear { bvh_nodes: gpu_bvh.nodes(), bvh_tris: gpu_bvh.triangles(), rays: &rays, occluded: &occ };
        trace.record_linear(&ctx, &mut t, b, count, Intersector::default()).unwrap();
        let b = AoAccumulateBuffers { rays: &rays, occluded: &occ, visible: &visible, counters: &counters };
        accumulate.record(&ctx, &mut t, b, count);
        // The unfused keys of the same number of slots: rays, then their keys.
        let b = AoRayGenBuffers { halton: &halton_buf, points: &points_buf, rays: &rays };
        gen.record_slots(&ctx, &mut t, &ao, b, 0, count);
        let s = KeySlots { count, offset: 0 };
        keys.record_hash32(&ctx, &mut t, &params, Keys32 { rays: &rays, keys: &key_buf, values: &values }, s).unwrap();
        let unfused = t.finish().unwrap();
        let mut t = PassTimer::new(&ctx);
        let b = AnyHitSorted {
            bvh_nodes: gpu_bvh.nodes(),
            bvh_tris: gpu_bvh.triangles(),
            occluded: &occ,
            halton: &halton_buf,
            points: &points_buf,
            perm: &perm_buf,
        };
        trace.record_sorted(&ctx, &mut t, b, (&ao, 0, count), Intersector::default()).unwrap();
        let b = AoAccumulateSorted { occluded: &occ, visible: &visible, counters: &counters, perm: &perm_buf };
        accumulate.record_sorted(&ctx, &mut t, &ao, b, 0, count);
        let inputs = HitKeyInputs { ao: &ao, halton: &halton_u, points: &points_buf, leaf: None };
        let s = KeySlots { count, offset: 0 };
        let (kind, out) = ((KeyKind::Hash32, SortKey::SPEC), KeyWords::One(&key_buf));
        hit_keys.record(&ctx, &mut t, &params, kind, inputs, out, &values, s).unwrap();
        let fused = t.finish().unwrap();
        let ms = |v: &[(String, f64, u64)]| v.iter().map(|e| format!("{} {:.1} ms", e.0, e.1)).collect::<Vec<_>>();
        println!("run {run}: {count} of {n} rays: unfused {:?}, sorted {:?}", ms(&unfused), ms(&fused));
    }
}

/// `coherent_gen.wgsl` (issue 13 item 2) against its CPU twin, bit for
/// bit, and against what it fuses: the tile sort (`tile_sort.wgsl`) of the
/// octahedral keys of `hit_keys.wgsl`. Tiles of one slot, odd and ragged
/// tiles (3 samples a hit: a thread's 16 slots span several hits), one
/// full tile (2,048) and one past it, and 2,049 tiles; the permutation
/// buffer filled with noise first.
#[test]
fn coherent_gen_matches_the_cpu_twin_and_the_tile_sort_of_the_octahedral_keys() {
    use rayorder_core::passes::{coherent_gen, tile_sort, TILE_SORT_SLOTS};
    use rayorder_gpu::passes::coherent_gen::{CoherentGen, CoherentGenBuffers};
    use rayorder_gpu::passes::tile_sort::{TileSort, TileSortBuffers};
    let Some(ctx) = test_context() else { return };
    let pass = CoherentGen::new(&ctx).unwrap();
    let (hit_keys, tiles) = (HitKeys::new(&ctx).unwrap(), TileSort::new(&ctx).unwrap());
    let t = TILE_SORT_SLOTS;
    let cases = [(0usize, 16u32), (1, 1), (7, 3), (t - 1, 16), (t, 16), (t + 1, 3), (100_003, 16), (2049 * t + 3, 16)];
    for (case, &(slots, spp)) in cases.iter().enumerate() {
        let what = format!("{slots} slots at {spp} spp");
        let halton = halton_table(spp);
        let halton_buf = HaltonUniform::buffer(&ctx, &halton).unwrap();
        let hits = slots.div_ceil(spp as usize).max(1);
        let points = random_points(hits, case as u64 + 60);
        let points_buf = init(&ctx, "points", &points);
        let ao = AoParams { spp, scramble: (case % 2) as u32, radius: 2.0, hit_count: hits as u32 };
        let values = noisy(&ctx, "values", slots, case as u32 + 5);
        let mut timer = PassTimer::new(&ctx);
        let b = CoherentGenBuffers { halton: &halton_buf, points: &points_buf, values: &values };
        pass.record(&ctx, &mut timer, &ao, b, slots as u32).unwrap();
        timer.finish().unwrap();
        let gpu = read_buffer::<u32>(&ctx, &values, slots).unwrap();
        let mut cpu = vec![0u32; slots];
        coherent_gen(&ao, &halton, &points, &mut cpu);
        assert!(gpu == cpu, "{what}: GPU and CPU twin differ");

        // The two passes it replaces, on the GPU.
        let (keys, sorted) = (noisy(&ctx, "keys", slots, 1), noisy(&ctx, "sorted", slots, 2));
        let inputs = HitKeyInputs { ao: &ao, halton: &halton_buf, points: &points_buf, leaf: None };
        let family = SortKey::Family { family: KeyFamily::Octahedral, wide: false };
        let s = KeySlots { count: slots as u32, offset: 0 };
        let mut timer = PassTimer::new(&ctx);
        let params = KeyParams::default();
        hit_keys
            .record(&ctx, &mut timer, &params, (KeyKind::Hash32, family), inputs, KeyWords::One(&keys), &sorted, s)
            .unwrap();
        tiles.record(&ctx, &mut timer, TileSortBuffers { keys: &keys, values: &sorted }, slots as u32).unwrap();
        timer.finish().unwrap();
        assert!(read_buffer::<u32>(&ctx, &sorted, slots).unwrap() == gpu, "{what}: not hit_keys + tile_sort's");
        let mut twin = vec![0u32; slots];
        tile_sort(&read_buffer::<u32>(&ctx, &keys, slots).unwrap(), &mut twin);
        assert!(twin == gpu, "{what}: not the tile sort of the GPU's keys");
    }
    // More slots than the hit points or the permutation hold are refused.
    let (small, halton_buf) = (storage(&ctx, "small", 16), HaltonUniform::buffer(&ctx, &halton_table(4)).unwrap());
    let ao = AoParams { spp: 4, scramble: 0, radius: 1.0, hit_count: 1 };
    let mut timer = PassTimer::new(&ctx);
    let b = CoherentGenBuffers { halton: &halton_buf, points: &small, values: &small };
    assert!(pass.record(&ctx, &mut timer, &ao, b, 5).is_err());
}

//! `--order auto` on the CPU renderer (extension E9): the frame is the
//! chosen fixed order's, bit for bit; the report says what was chosen and
//! why and counts the probe; and the choice is a function of the stored
//! cost model, the frame and its settings.

use rayorder_core::auto::{self, CostEntry, CostModel, ResolvedModel, COST_MODEL_FORMAT};
use rayorder_core::settings::{BvhLayout, FrameSettings, Order, SortAlgorithm};
use rayorder_render::Renderer;

fn settings(scramble: bool) -> FrameSettings {
    FrameSettings { width: 64, height: 48, spp: 8, scramble, ..Default::default() }
}

/// A stored model in which only `cheap` costs nothing to reorder: every
/// other order pays 1 ms a slot, so `cheap` is chosen whatever the probe.
fn favouring(cheap: Order) -> ResolvedModel {
    let entries = Order::ALL
        .into_iter()
        .flat_map(|order| {
            let sorts: Vec<Option<SortAlgorithm>> =
                if order.uses_sort_setting() { SortAlgorithm::ALL.into_iter().map(Some).collect() } else { vec![None] };
            sorts.into_iter().map(move |sort| CostEntry {
                order,
                sort,
                bvh: BvhLayout::Cwbvh,
                reorder_ns_per_slot: if order == cheap { 0.0 } else { 1e6 },
                trace_ns_per_step: 1.0,
                samples: 1,
            })
        })
        .collect();
    let model = CostModel {
        format: COST_MODEL_FORMAT.into(),
        adapter: "cpu".into(),
        made_by: "test".into(),
        lanes: 8,
        entries,
    };
    // Through the file format and `resolve`, as `rayorder render --cost-model` reads it.
    let resolved = auto::resolve(Some(("stored.json", Ok(model.to_json()))), "cpu", "cpu");
    assert_eq!(resolved.warning, None);
    resolved
}

#[test]
fn an_auto_frame_is_the_chosen_orders_frame_and_says_why() {
    for name in ["corner", "city"] {
        let scene = rayorder_scene::builtin::build(name).unwrap();
        let camera = scene.camera_or_framed();
        let renderer = Renderer::new(&scene).unwrap();
        let builtin = auto::resolve(None, "cpu", "cpu");
        for scramble in [false, true] {
            let s = settings(scramble);
            let frame = renderer.render_auto(&camera, &s, &builtin).unwrap();
            let r = &frame.report;
            let a = r.auto.as_ref().expect("an auto frame reports `auto`");
            let what = format!("{name} scramble {scramble}: chose {}", a.chosen);
            assert_eq!(r.order, a.chosen.name(), "{what}");
            assert_eq!(a.cost_model, "built-in (cpu)");
            assert!(a.cost_model_warning.is_none());
            assert_eq!(a.candidates.len(), Order::ALL.len(), "{what}: the built-in model prices every order");
            assert!(a.candidates.windows(2).all(|w| w[0].predicted_ms <= w[1].predicted_ms), "{what}");
            assert!(a.predicted_ms.is_finite() && a.measured_ms >= 0.0, "{what}");
            assert!(a.probe.windows >= 1 && a.probe.slots > 0 && a.probe.lanes == 8, "{what}");
            // The probe is paid by the frame.
            assert_eq!(r.reorder_ms.probe, Some(a.probe.ms), "{what}");
            assert!(r.reorder_ms.total >= a.probe.ms && r.total_ms >= a.probe.ms, "{what}");
            // The chosen order's image, and every order's.
            let fixed = renderer.render(&camera, &FrameSettings { order: a.chosen, ..s }).unwrap();
            assert_eq!(frame.ao, fixed.ao, "{what}");
            assert_eq!(r.ao_checksum, renderer.render(&camera, &s).unwrap().report.ao_checksum, "{what}");
            // The same model, frame and settings: the same choice and candidates.
            let (probe, again) = renderer.choose_order(&camera, &s, &builtin.model).unwrap();
            assert_eq!(again.order, a.chosen, "{what}");
            assert_eq!(again.candidates, a.candidates, "{what}");
            assert_eq!(probe.slots, a.probe.slots);
        }
    }
}

#[test]
fn the_choice_follows_the_stored_cost_model() {
    let scene = rayorder_scene::builtin::build("forest").unwrap();
    let camera = scene.camera_or_framed();
    let renderer = Renderer::new(&scene).unwrap();
    let reference = renderer.render(&camera, &settings(true)).unwrap().report.ao_checksum;
    for cheap in Order::ALL {
        let model = favouring(cheap);
        let frame = renderer.render_auto(&camera, &settings(true), &model).unwrap();
        let a = frame.report.auto.as_ref().unwrap();
        assert_eq!(a.chosen, cheap, "{}", a.reason);
        assert_eq!(a.cost_model, "file stored.json");
        assert_eq!(frame.report.ao_checksum, reference, "{cheap}");
        // bvh2 frames take the cwbvh entries (no bvh2 entry in the model).
        let bvh2 = FrameSettings { bvh: BvhLayout::Bvh2, ..settings(true) };
        assert_eq!(renderer.choose_order(&camera, &bvh2, &model.model).unwrap().1.order, cheap);
    }
    // A 64-bit key: csd32 cannot sort it, so it is not a candidate.
    let wide = FrameSettings { key: rayorder_core::settings::SortKey::Key64, ..settings(true) };
    let (_, choice) = renderer.choose_order(&camera, &wide, &favouring(Order::Csd32).model).unwrap();
    assert_ne!(choice.order, Order::Csd32);
    assert!(choice.candidates.iter().all(|c| c.order != Order::Csd32));
}

#[test]
fn an_empty_frame_or_bad_settings_do_not_panic() {
    let scene = rayorder_scene::builtin::build("corner").unwrap();
    let renderer = Renderer::new(&scene).unwrap();
    let model = auto::resolve(None, "cpu", "cpu");
    // Looking away from the scene: no hit, nothing to order.
    let mut away = scene.camera_or_framed();
    away.target = away.eye + (away.eye - away.target);
    let frame = renderer.render_auto(&away, &settings(false), &model).unwrap();
    let a = frame.report.auto.unwrap();
    assert_eq!((a.chosen, a.probe.slots), (Order::Static1d, 0), "{}", a.reason);
    // Settings the renderer refuses are refused before the probe.
    let bad = FrameSettings { width: 0, ..settings(false) };
    assert!(renderer.render_auto(&scene.camera_or_framed(), &bad, &model).is_err());
}

#[test]
fn the_probe_counts_every_order_alike_with_one_lane_and_idle_lanes_with_more() {
    let scene = rayorder_scene::builtin::build("city").unwrap();
    let camera = scene.camera_or_framed();
    let renderer = Renderer::new(&scene).unwrap();
    let s = FrameSettings { width: 300, height: 200, spp: 16, scramble: true, ..Default::default() };
    let model = |lanes| CostModel { lanes, ..favouring(Order::Static1d).model };
    let (one, _) = renderer.choose_order(&camera, &s, &model(1)).unwrap();
    assert!(
        one.slots > 0
            && one.rays_cast > 0
            && one.windows.len() == auto::probe_window_count(s.region(), one.hit_share())
    );
    assert!(one.scout_rays > 0 && one.scout_hits <= one.scout_rays);
    // One lane: no lane idles, every order costs the sum of its rays' steps.
    let all_steps = one.nodes_per_ray * one.rays_cast as f64 / one.slots as f64;
    for o in &one.orders {
        assert!((o.lockstep_steps_per_slot - all_steps).abs() < 1e-9 * all_steps, "{:?}", o);
        assert!(o.active_lane_share <= 1.0 && o.active_lane_share > 0.0);
    }
    // Eight lanes: a group costs its slowest lane, so never less.
    let (eight, _) = renderer.choose_order(&camera, &s, &model(8)).unwrap();
    assert_eq!((eight.slots, eight.windows.clone()), (one.slots, one.windows.clone()), "the same sample");
    for (o8, o1) in eight.orders.iter().zip(&one.orders) {
        assert!(o8.lockstep_steps_per_slot >= o1.lockstep_steps_per_slot, "{o8:?}");
        assert!(o8.active_lane_share < 1.0, "{o8:?}");
    }
    // The windows are where the scene is: each holds a hit pixel.
    assert!(one.hit_pixels > 0);
}

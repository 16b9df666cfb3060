use super::*;
use crate::settings::{BvhLayout, SortAlgorithm};

/// A stored model: static orders trace at 2 ns a step, sorts cost per slot.
const STORED: &str = r#"{
  "format": "rayorder-cost-model/1",
  "adapter": "test adapter",
  "lanes": 8,
  "entries": [
    { "order": "static-1d", "bvh": "cwbvh", "reorder_ns_per_slot": 0.0, "trace_ns_per_step": 2.0 },
    { "order": "static-3d", "bvh": "cwbvh", "reorder_ns_per_slot": 0.0, "trace_ns_per_step": 2.0 },
    { "order": "hash32", "sort": "radix", "bvh": "cwbvh", "reorder_ns_per_slot": 40.0, "trace_ns_per_step": 2.0 },
    { "order": "tile-sort", "bvh": "cwbvh", "reorder_ns_per_slot": 10.0, "trace_ns_per_step": 2.0 }
  ]
}"#;

fn probe_of(steps: &[(Order, f64)]) -> Probe {
    Probe {
        pixels: 100,
        hit_pixels: 80,
        scout_rays: 200,
        scout_hits: 100,
        slots: 800,
        lanes: 8,
        orders: steps
            .iter()
            .map(|&(order, s)| OrderProbe { order, lockstep_steps_per_slot: s, active_lane_share: 0.5 })
            .collect(),
        ..Default::default()
    }
}

fn settings() -> FrameSettings {
    FrameSettings { width: 1000, height: 1000, spp: 16, ..Default::default() }
}

#[test]
fn the_choice_is_reproducible_from_a_stored_model_and_probe() {
    let model = CostModel::from_json(STORED).unwrap();
    // Half the scout rays hit: 8M expected slots (the windows' own share, 80%, is not the frame's).
    let probe = probe_of(&[
        (Order::Static1d, 100.0),
        (Order::Static3d, 90.0),
        (Order::Hash32, 60.0),
        (Order::TileSort, 80.0),
        (Order::Csd32, 10.0),
    ]);
    let choice = choose(&model, &probe, &settings());
    assert_eq!(choice.expected_slots, 8e6);
    // static-1d 1600 ms, static-3d 1440, hash32 320 + 960 = 1280, tile-sort 80 + 1280 = 1360.
    assert_eq!(choice.order, Order::Hash32);
    let names: Vec<Order> = choice.candidates.iter().map(|c| c.order).collect();
    assert_eq!(names, [Order::Hash32, Order::TileSort, Order::Static3d, Order::Static1d]);
    assert_eq!(choice.unpriced, [Order::Csd32]);
    let c = choice.chosen().unwrap();
    assert!((c.predicted_reorder_ms - 320.0).abs() < 1e-9 && (c.predicted_trace_ms - 960.0).abs() < 1e-9);
    assert!(choice.reason.starts_with("cheapest predicted: hash32 at 1280.0 ms"), "{}", choice.reason);
    // The same inputs, the same choice.
    assert_eq!(choose(&CostModel::from_json(STORED).unwrap(), &probe, &settings()), choice);
}

#[test]
fn a_dynamic_order_must_beat_the_best_static_one_by_the_margin() {
    let model = CostModel::from_json(STORED).unwrap();
    // hash32: 320 + 2 * 8 * 80 = 1600 ms; static-3d 1632 ms: 2% cheaper, under the margin.
    let probe = probe_of(&[(Order::Static1d, 110.0), (Order::Static3d, 102.0), (Order::Hash32, 80.0)]);
    let choice = choose(&model, &probe, &settings());
    assert_eq!(choice.order, Order::Static3d);
    assert_eq!(choice.candidates[0].order, Order::Hash32);
    assert!(choice.reason.contains("less than 4% cheaper"), "{}", choice.reason);
}

#[test]
fn nothing_to_order_or_nothing_priced_gives_static_1d() {
    let model = CostModel::from_json(STORED).unwrap();
    let empty = Probe { slots: 0, ..probe_of(&[(Order::Hash32, 1.0)]) };
    assert_eq!(choose(&model, &empty, &settings()).order, Order::Static1d);
    let unpriced = probe_of(&[(Order::Csd32, 1.0), (Order::Hash192, 1.0)]);
    let choice = choose(&model, &unpriced, &settings());
    assert_eq!((choice.order, choice.unpriced.len()), (Order::Static1d, 2));
}

#[test]
fn an_entry_of_the_other_layout_or_sort_is_not_confused() {
    let model = CostModel::from_json(STORED).unwrap();
    assert!(model.entry(Order::Hash32, SortAlgorithm::Radix, BvhLayout::Bvh2).is_some());
    assert!(model.entry(Order::Hash32, SortAlgorithm::Bitonic, BvhLayout::Cwbvh).is_none());
    // A 64-bit key leaves csd32 out of the candidates.
    let wide = FrameSettings { key: crate::settings::SortKey::Key64, ..settings() };
    assert!(!candidates(&wide).contains(&Order::Csd32));
    assert_eq!(candidates(&settings()), Order::ALL);
}

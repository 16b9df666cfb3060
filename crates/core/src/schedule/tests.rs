use super::*;
use crate::settings::SortAlgorithm;

fn names(s: &Schedule, run: bool) -> Vec<String> {
    s.plan.iter().filter(|p| p.run == run).map(|p| p.pass.name().into_owned()).collect()
}

fn build(settings: &FrameSettings, scene: SceneInfo, hits: Option<u64>) -> Schedule {
    Schedule::build(settings, scene, hits, 1 << 22).unwrap()
}

/// The passes of the steps, each once, in the order they first run.
fn step_names(s: &Schedule) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for step in &s.steps {
        let name = step.pass.name().into_owned();
        if !out.contains(&name) {
            out.push(name);
        }
    }
    out
}

#[test]
fn unlit_untextured_frames_run_only_the_spec_passes() {
    let s = FrameSettings { order: Order::Hash32, ..Default::default() };
    let plan = build(&s, SceneInfo::default(), None);
    assert!(plan.runs(Pass::AnyHit(RaySet::Ao)));
    assert!(plan.runs(Pass::Sort(RaySet::Ao, Some(SortAlgorithm::Radix))) && plan.runs(Pass::Shade));
    for pass in [Pass::ShadowRays, Pass::AnyHit(RaySet::Shadow), Pass::TextureFetch, Pass::ShadeLit] {
        assert!(!plan.runs(pass), "{pass}");
        assert!(plan.skipped().iter().any(|p| p.name == pass.name()), "{pass}");
    }
    // Before the hit count, only the head's steps exist.
    assert_eq!(step_names(&plan), ["primary_rays", "closest_hit", "compact_hits"]);
}

#[test]
fn no_samples_and_no_hits_skip_the_ao_stage() {
    let s = FrameSettings { spp: 0, ..Default::default() };
    let lit = SceneInfo { lights: 2, textured_materials: 1 };
    let plan = build(&FrameSettings { textures: true, ..s }, lit, Some(10));
    assert_eq!(names(&plan, false), ["ao_ray_gen", "reorder", "any_hit", "ao_accumulate", "shade"]);
    assert!(plan.runs(Pass::ShadowRays) && plan.runs(Pass::TextureFetch) && plan.runs(Pass::ShadeLit));
    let none = build(&FrameSettings::default(), lit, Some(0));
    for pass in [Pass::HitPoints, Pass::AnyHit(RaySet::Ao), Pass::ShadowRays, Pass::TextureFetch] {
        assert!(!none.runs(pass), "{pass}");
    }
    assert!(none.runs(Pass::ShadeLit));
    assert_eq!(step_names(&none), names(&none, true));
}

#[test]
fn each_order_plans_its_own_reorder_passes() {
    for order in Order::ALL {
        for sort in SortAlgorithm::ALL {
            let s = FrameSettings { order, sort, ..Default::default() };
            let plan = build(&s, SceneInfo::default(), None);
            // A dynamic order keys from the hit frame: no ray generation,
            // ray AABB or ray keys; it gathers unless the trace is fused.
            assert_eq!(plan.runs(Pass::Gather(RaySet::Ao)), order.is_dynamic(), "{order}");
            let fused = Schedule::build_with(&s, SceneInfo::default(), None, 1 << 22, true).unwrap();
            assert!(!fused.runs(Pass::Gather(RaySet::Ao)), "{order}");
            let gather = fused.skipped().into_iter().find(|p| p.name == "gather");
            assert!(gather.is_some_and(|p| p.reason.starts_with("fused")) || !order.is_dynamic(), "{order}");
            assert!(!plan.runs(Pass::RayAabb(RaySet::Ao)) && !plan.runs(Pass::Keys(RaySet::Ao, Some(plan.key))));
            assert_eq!(plan.runs(Pass::AoRayGen), !order.is_dynamic(), "{order}");
            // `coherent-gen` bins its rays as it makes them: no AABB, keys or sort pass.
            let keyed = order.is_dynamic() && order != Order::CoherentGen;
            assert_eq!(plan.runs(Pass::HitAabb), keyed, "{order}");
            assert_eq!(plan.runs(Pass::HitKeys(plan.key)), keyed, "{order}");
            assert_eq!(plan.runs(Pass::CoherentGen), order == Order::CoherentGen, "{order}");
            if order == Order::CoherentGen {
                for name in ["hit_aabb", "hit_keys_hash32", "tile_sort"] {
                    assert!(plan.skipped().iter().any(|p| p.name == name), "{order}: {name} not reported skipped");
                }
            }
            if order.is_dynamic() {
                // The report says what was fused.
                for name in ["ao_ray_gen", "ray_aabb"] {
                    let skipped = plan.skipped();
                    let entry = skipped.iter().find(|p| p.name == name);
                    assert!(entry.is_some_and(|p| p.reason.starts_with("fused")), "{order}: {name} {skipped:?}");
                }
            }
            let sorts = plan.runs(Pass::Sort(RaySet::Ao, Some(sort)));
            assert_eq!(sorts, matches!(order, Order::Hash32 | Order::Hash192));
            assert_eq!(plan.runs(Pass::CsdCompress(RaySet::Ao)), order == Order::Csd32);
        }
    }
}

#[test]
fn shadow_rays_follow_the_frame_order() {
    let lit = SceneInfo { lights: 2, ..Default::default() };
    for order in Order::ALL {
        let s = FrameSettings { order, ..Default::default() };
        let plan = build(&s, lit, Some(10));
        for pass in [Pass::RayAabb(RaySet::Shadow), Pass::Gather(RaySet::Shadow), Pass::ShadowScatter] {
            assert_eq!(plan.runs(pass), order.is_dynamic(), "{order}: {pass}");
        }
        let sorted = plan.runs(Pass::Sort(RaySet::Shadow, Some(SortAlgorithm::Radix)));
        assert_eq!(sorted, matches!(order, Order::Hash32 | Order::Hash192), "{order}");
        assert_eq!(plan.runs(Pass::CsdCompress(RaySet::Shadow)), order == Order::Csd32, "{order}");
        let expected = match order {
            Order::Static1d => "pixel-major".to_string(),
            Order::Static3d => "light-major".to_string(),
            o => format!("{o} (radix)"),
        };
        assert_eq!(shadow_order(&s, true), expected);
        assert_eq!(shadow_order(&s, false), "none");
        // No lights: no shadow pass of any kind runs.
        let unlit = build(&s, SceneInfo::default(), Some(10));
        assert!(!unlit.plan.iter().any(|p| p.run && p.pass.name().starts_with("shadow_")), "{order}");
    }
}

/// The steps run exactly the passes the plan says run, in the plan's
/// order, for every order, with and without lights and textures, N = 0,
/// one batch and many; and every slot of a ray set is covered once by
/// each batched pass.
#[test]
fn steps_run_the_planned_passes_in_plan_order_and_cover_every_slot() {
    let scenes = [SceneInfo::default(), SceneInfo { lights: 3, textured_materials: 2 }];
    for order in Order::ALL {
        for sort in SortAlgorithm::ALL {
            for scene in scenes {
                for (spp, textures) in [(0, false), (5, false), (5, true)] {
                    for (batch, fused) in [(1u32, false), (7, true), (64, false), (64, true), (1 << 22, false)] {
                        let s = FrameSettings { order, sort, spp, textures, ..Default::default() };
                        let hits = 13u64;
                        let sched = Schedule::build_with(&s, scene, Some(hits), batch, fused).unwrap();
                        let what =
                            format!("{order} {sort} {scene:?} spp {spp} textures {textures} batch {batch} {fused}");
                        assert_eq!(step_names(&sched), names(&sched, true), "{what}");
                        let before = Schedule::build_with(&s, scene, None, 1 << 22, fused).unwrap();
                        assert_eq!(names(&before, true), names(&sched, true), "{what}: plan before and after");
                        // Coverage: every AO and shadow slot once per pass.
                        let check = |pass: Pass, total: u64| {
                            let mut seen = vec![0u32; total as usize];
                            for st in sched.steps.iter().filter(|st| st.pass == pass) {
                                for i in st.span.first..st.span.first + st.span.count {
                                    seen[i as usize] += 1;
                                }
                            }
                            assert!(seen.iter().all(|&c| c == 1), "{what}: {pass} coverage {seen:?}");
                        };
                        if spp > 0 && order == Order::CoherentGen {
                            check(Pass::CoherentGen, hits * spp as u64);
                        } else if spp > 0 && order.is_dynamic() {
                            // The keys cover every slot in one step, the AABB every hit.
                            check(Pass::HitKeys(sched.key), hits * spp as u64);
                            check(Pass::HitAabb, hits);
                        }
                        if spp > 0 {
                            let total = if order == Order::Static3d { spp as u64 } else { hits * spp as u64 };
                            check(Pass::AnyHit(RaySet::Ao), total);
                            check(Pass::AoAccumulate, total);
                        }
                        if scene.lights > 0 {
                            check(Pass::AnyHit(RaySet::Shadow), hits * scene.lights as u64);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn frames_past_u32_slots_are_refused() {
    let s = FrameSettings { spp: 4096, ..Default::default() };
    let err = Schedule::build(&s, SceneInfo::default(), Some(1 << 21), 1 << 22).unwrap_err();
    assert!(matches!(err, ScheduleError::TooManySlots { .. }), "{err}");
}

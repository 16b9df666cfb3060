//! The pass plan of a frame (spec section 6, extension E5): which passes
//! the scene and the settings call for, made before any pass runs, and
//! the same for the CPU reference renderer and the GPU pipeline.
//!
//! A frame is planned twice: before the primary rays (`hit_pixels =
//! None`: hit pixels are assumed) and again once the hit pixels are
//! counted, when a frame without any drops every per-hit pass. The report's
//! `plan` is the second; its skipped entries are the report's
//! `skipped_passes`.

use crate::report::{ao_skip_reason, SkippedPass, AO_PASSES};
use crate::settings::{FrameSettings, Order, SortKey};
use serde::Serialize;

/// One pass of the plan: whether it runs, and why (or why not).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct PlannedPass {
    /// The pass name, as the report's `passes` writes it.
    pub name: String,
    /// Whether the pass runs.
    pub run: bool,
    /// What the pass is for, or why the frame does not call for it.
    pub reason: String,
}

/// What the plan depends on besides the frame settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct PlanScene {
    /// Lights the scene declares (spec extension E1).
    pub lights: u32,
    /// Materials with a base-colour texture that some triangle uses.
    pub textured_materials: u32,
    /// Whether the plan is for the GPU pipeline (whose `static-3d` is a
    /// dispatch layout, not a permutation).
    pub gpu: bool,
}

/// The passes of a frame, in the order they run.
#[derive(Clone, Debug, PartialEq, Eq, Default, Serialize)]
pub struct PassPlan {
    /// Every pass, run or skipped.
    pub passes: Vec<PlannedPass>,
}

/// The order a frame traces its shadow rays in (the report's
/// `shadow_order`): `none` without shadow rays, `pixel-major` for
/// `static-1d`, `light-major` for `static-3d`, else the dynamic order and
/// its sort, e.g. `hash32 (radix)`.
pub fn shadow_order(settings: &FrameSettings, shadows_run: bool) -> String {
    match settings.order {
        _ if !shadows_run => "none".to_string(),
        Order::Static1d => "pixel-major".to_string(),
        Order::Static3d => "light-major".to_string(),
        order => format!("{} ({})", order.name(), settings.sort.name()),
    }
}

impl PassPlan {
    /// Plans a frame of `scene` with `settings`. `hit_pixels` is the number
    /// of hit pixels once known (`None` before the primary rays).
    pub fn build(settings: &FrameSettings, scene: PlanScene, hit_pixels: Option<u64>) -> PassPlan {
        let mut plan = PassPlan::default();
        let no_hits = hit_pixels == Some(0);
        plan.run("primary_rays", "one ray per pixel (spec section 2)");
        plan.run("closest_hit", "closest hit of every primary ray (spec section 2)");
        plan.run("compact_hits", "list of hit pixels: only they spawn AO and shadow rays (spec section 6)");
        if no_hits {
            plan.skip("hit_points", "no primary ray hit the scene");
        } else {
            plan.run("hit_points", "shading frame of every hit pixel (spec section 3)");
        }

        // Textures (extension E4).
        let texture_reason = if !settings.textures {
            Some("texturing is off: albedo is the material base colour (spec section 5)".to_string())
        } else if scene.textured_materials == 0 {
            Some("no material has a base-colour texture: no texel fetches (spec section 6)".to_string())
        } else if no_hits {
            Some("no hit pixels: nothing to texture".to_string())
        } else {
            None
        };
        match texture_reason {
            Some(r) => plan.skip("texture_fetch", &r),
            None => plan.run(
                "texture_fetch",
                &format!("{} textured materials, bilinear, repeat (extension E4)", scene.textured_materials),
            ),
        }

        // AO (spec section 4).
        // One definition of the AO stage's skip reasons (`report`); before
        // the primary rays, hit pixels are assumed.
        if let Some(reason) = ao_skip_reason(settings.spp, hit_pixels.unwrap_or(1)) {
            for name in AO_PASSES {
                plan.skip(name, reason);
            }
        } else {
            plan.run("ao_ray_gen", &format!("{} AO rays per hit pixel (spec section 4)", settings.spp));
            plan.reorder(settings.order, settings.sort.name(), settings.key, scene.gpu);
            plan.run("any_hit", "any-hit traversal of the AO rays (spec section 4)");
            plan.run("ao_accumulate", "unoccluded samples per hit pixel (spec section 4)");
        }

        // Shadows (extension E2).
        let shadow_reason = if scene.lights == 0 {
            Some("the scene declares no lights: no shadow rays (spec section 6)")
        } else if no_hits {
            Some("no hit pixels: no shadow rays")
        } else {
            None
        };
        let layout = match settings.order {
            Order::Static3d => "light-major (static-3d)".to_string(),
            Order::Static1d => "pixel-major".to_string(),
            order => format!("pixel-major, traced in {order} order"),
        };
        match shadow_reason {
            Some(r) => {
                plan.skip("shadow_rays", r);
                plan.skip("shadow_any_hit", r);
            }
            // The frame's order applies to shadow rays too: the static ones
            // as the slot layout ("applicable to shadow rays", paper 3.1),
            // the dynamic ones as a sort of the shadow rays by their own
            // keys (extension E2).
            None if settings.order.is_dynamic() => {
                plan.run(
                    "shadow_rays",
                    &format!(
                        "one shadow ray per light per hit pixel, {} lights, {layout} (extension E2)",
                        scene.lights
                    ),
                );
                plan.sorted("shadow_", "shadow ray", settings.order, settings.sort.name(), settings.key);
                plan.run("shadow_any_hit", "any-hit traversal of the shadow rays (extension E2)");
                plan.run("shadow_scatter", "occlusion flags back to their (hit pixel, light) slots");
            }
            None => {
                plan.run(
                    "shadow_rays",
                    &format!(
                        "one shadow ray per light per hit pixel, {} lights, {layout} (extension E2)",
                        scene.lights
                    ),
                );
                plan.run("shadow_any_hit", "any-hit traversal of the shadow rays (extension E2)");
            }
        }

        // Shading: the spec's pass when neither lights nor textures apply.
        let lit = scene.lights > 0;
        let textured = plan.runs("texture_fetch");
        if lit || textured {
            plan.skip("shade", "lights or textures: shade_lit shades the frame");
            let what = match (lit, textured) {
                (true, true) => "lights with shadows, AO-weighted ambient, textured albedo (extension E3)",
                (true, false) => "lights with shadows and AO-weighted ambient (extension E3)",
                _ => "dot-normal shading with textured albedo (spec section 5, extension E4)",
            };
            plan.run("shade_lit", what);
        } else {
            plan.run("shade", "dot-normal shading (spec section 5)");
            plan.skip("shade_lit", "no lights and no textures: the spec's dot-normal shading");
        }
        plan
    }

    /// The reordering passes of `order` (spec section 7), under the names
    /// each backend reports.
    fn reorder(&mut self, order: Order, sort: &str, key: SortKey, gpu: bool) {
        match order {
            Order::Static1d => {
                for name in ["ray_aabb", "keys", "sort", "gather"] {
                    self.skip(name, "order static-1d traces the rays in slot order: no reordering");
                }
            }
            Order::Static3d if gpu => {
                let reason = "order static-3d is a dispatch layout: any_hit traces an (x, y, k) grid of 8 x 16 x 1 \
                              work groups over k-major ray batches; no keys, sort or gather";
                for name in ["ray_aabb", "keys", "sort", "gather"] {
                    self.skip(name, reason);
                }
            }
            Order::Static3d => {
                self.run("static_3d_order", "the (x, y, k) grid order as a permutation (spec section 7)");
                self.skip("keys", "order static-3d is a dispatch layout: no keys");
                self.run("gather", "rays into the traced order");
            }
            Order::Hash32 | Order::Hash192 | Order::Csd32 => self.sorted("", "AO ray", order, sort, key),
        }
    }

    /// The passes of a dynamic `order` over a ray set whose pass names
    /// start with `prefix` (`""` for the AO rays, `"shadow_"` for the
    /// shadow rays).
    fn sorted(&mut self, prefix: &str, rays: &str, order: Order, sort: &str, key: SortKey) {
        let keys = match (order, key) {
            (Order::Hash192, _) => "keys_hash192",
            (Order::Hash32, SortKey::Key64) => "keys_hash64",
            _ => "keys_hash32",
        };
        self.run(&format!("{prefix}ray_aabb"), &format!("AABB of the {rays} origins (spec section 7)"));
        self.run(&format!("{prefix}{keys}"), &format!("{rays} keys (spec section 7)"));
        if order == Order::Csd32 {
            self.run(&format!("{prefix}csd_compress"), "run-length blocks of equal keys (paper 3.3)");
            self.run(&format!("{prefix}csd_sort_{sort}"), "sort of the blocks (paper 3.3)");
            self.run(&format!("{prefix}csd_decompress"), "blocks back to rays (paper 3.3)");
        } else {
            self.run(&format!("{prefix}sort_{sort}"), "stable sort of the keys (spec section 7)");
        }
        self.run(&format!("{prefix}gather"), &format!("{rays}s into the sorted order"));
    }

    fn run(&mut self, name: &str, reason: &str) {
        self.passes.push(PlannedPass { name: name.to_string(), run: true, reason: reason.to_string() });
    }

    fn skip(&mut self, name: &str, reason: &str) {
        self.passes.push(PlannedPass { name: name.to_string(), run: false, reason: reason.to_string() });
    }

    /// Whether the plan runs `name`.
    pub fn runs(&self, name: &str) -> bool {
        self.passes.iter().any(|p| p.name == name && p.run)
    }

    /// The skipped passes with their reasons, in plan order (the report's
    /// `skipped_passes`).
    pub fn skipped(&self) -> Vec<SkippedPass> {
        self.passes
            .iter()
            .filter(|p| !p.run)
            .map(|p| SkippedPass { name: p.name.clone(), reason: p.reason.clone() })
            .collect()
    }

    /// The plan as text, one pass a line: `run  NAME  reason` or `skip NAME  reason`.
    pub fn to_text(&self) -> String {
        let width = self.passes.iter().map(|p| p.name.len()).max().unwrap_or(0);
        let mut out = String::new();
        for p in &self.passes {
            let tag = if p.run { "run " } else { "skip" };
            out.push_str(&format!("{tag}  {:<width$}  {}\n", p.name, p.reason));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::SortAlgorithm;

    fn names(plan: &PassPlan, run: bool) -> Vec<&str> {
        plan.passes.iter().filter(|p| p.run == run).map(|p| p.name.as_str()).collect()
    }

    #[test]
    fn unlit_untextured_frames_run_only_the_spec_passes() {
        let s = FrameSettings { order: Order::Hash32, ..Default::default() };
        let plan = PassPlan::build(&s, PlanScene::default(), None);
        assert!(plan.runs("any_hit") && plan.runs("sort_radix") && plan.runs("shade"));
        for name in ["shadow_rays", "shadow_any_hit", "texture_fetch", "shade_lit"] {
            assert!(!plan.runs(name), "{name}");
            assert!(plan.skipped().iter().any(|p| p.name == name), "{name}");
        }
    }

    #[test]
    fn no_samples_and_no_hits_skip_the_ao_stage() {
        let s = FrameSettings { spp: 0, ..Default::default() };
        let lit = PlanScene { lights: 2, textured_materials: 1, gpu: true };
        let plan = PassPlan::build(&FrameSettings { textures: true, ..s }, lit, Some(10));
        assert_eq!(names(&plan, false), ["ao_ray_gen", "reorder", "any_hit", "ao_accumulate", "shade"]);
        assert!(plan.runs("shadow_rays") && plan.runs("texture_fetch") && plan.runs("shade_lit"));
        let none = PassPlan::build(&FrameSettings::default(), lit, Some(0));
        for name in ["hit_points", "any_hit", "shadow_rays", "texture_fetch"] {
            assert!(!none.runs(name), "{name}");
        }
        assert!(none.runs("shade_lit"));
    }

    #[test]
    fn each_order_plans_its_own_reorder_passes() {
        for order in Order::ALL {
            for sort in SortAlgorithm::ALL {
                let s = FrameSettings { order, sort, ..Default::default() };
                let plan = PassPlan::build(&s, PlanScene { gpu: true, ..Default::default() }, None);
                assert_eq!(plan.runs("gather"), order.is_dynamic(), "{order}");
                assert_eq!(plan.runs(&format!("sort_{sort}")), matches!(order, Order::Hash32 | Order::Hash192));
                assert_eq!(plan.runs("csd_compress"), order == Order::Csd32);
            }
        }
    }

    #[test]
    fn shadow_rays_follow_the_frame_order() {
        let lit = PlanScene { lights: 2, gpu: true, ..Default::default() };
        for order in Order::ALL {
            let s = FrameSettings { order, ..Default::default() };
            let plan = PassPlan::build(&s, lit, Some(10));
            for name in ["shadow_ray_aabb", "shadow_gather", "shadow_scatter"] {
                assert_eq!(plan.runs(name), order.is_dynamic(), "{order}: {name}");
            }
            assert_eq!(plan.runs("shadow_sort_radix"), matches!(order, Order::Hash32 | Order::Hash192), "{order}");
            assert_eq!(plan.runs("shadow_csd_compress"), order == Order::Csd32, "{order}");
            let expected = match order {
                Order::Static1d => "pixel-major".to_string(),
                Order::Static3d => "light-major".to_string(),
                o => format!("{o} (radix)"),
            };
            assert_eq!(shadow_order(&s, true), expected);
            assert_eq!(shadow_order(&s, false), "none");
            // No lights: no shadow pass of any kind runs.
            let unlit = PassPlan::build(&s, PlanScene { gpu: true, ..Default::default() }, Some(10));
            assert!(!unlit.passes.iter().any(|p| p.run && p.name.starts_with("shadow_")), "{order}");
        }
    }
}

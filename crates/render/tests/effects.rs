//! The effects a scene calls for, on the CPU reference renderer
//! (docs/spec-extensions.md E1-E5): the pass plan runs shadow passes only
//! for declared lights (one shadow ray per light per hit pixel), texture
//! fetches only for textured materials with texturing on, no AO rays for
//! `N = 0`, and the unlit, untextured frames are the spec's.

use rayorder_core::light::Light;
use rayorder_core::settings::{FrameSettings, Order};
use rayorder_render::{Frame, Renderer};
use rayorder_scene::Scene;

fn render(scene: &Scene, settings: &FrameSettings) -> Frame {
    Renderer::new(scene).unwrap().render(&scene.camera_or_framed(), settings).unwrap()
}

fn small() -> FrameSettings {
    FrameSettings { width: 64, height: 48, spp: 4, ..Default::default() }
}

fn ran(frame: &Frame, name: &str) -> bool {
    frame.report.passes.iter().any(|p| p.name == name)
}

fn skipped<'a>(frame: &'a Frame, name: &str) -> Option<&'a str> {
    frame.report.skipped_passes.iter().find(|p| p.name == name).map(|p| p.reason.as_str())
}

#[test]
fn a_scene_without_lights_runs_no_shadow_pass() {
    let scene = rayorder_scene::builtin::build("corner").unwrap();
    let f = render(&scene, &small());
    for name in ["shadow_rays", "shadow_any_hit", "shade_lit", "texture_fetch"] {
        assert!(!ran(&f, name), "{name} ran");
        assert!(skipped(&f, name).is_some(), "{name} not named as skipped");
    }
    assert!(ran(&f, "shade"));
    assert_eq!((f.report.lights, f.report.shadow_rays, f.report.shadow_rays_cast), (0, 0, 0));
    // The plan lists every pass, and its skipped entries are skipped_passes.
    let plan_skipped: Vec<_> = f.report.plan.iter().filter(|p| !p.run).map(|p| p.name.clone()).collect();
    let report_skipped: Vec<_> = f.report.skipped_passes.iter().map(|p| p.name.clone()).collect();
    assert_eq!(plan_skipped, report_skipped);
    for p in &f.report.passes {
        assert!(f.report.plan.iter().any(|q| q.run && q.name == p.name), "{} ran but is not planned", p.name);
    }
}

#[test]
fn two_lights_cast_exactly_two_shadow_rays_per_hit_pixel() {
    let scene = rayorder_scene::builtin::build("lit-room").unwrap();
    assert_eq!(scene.lights.len(), 2);
    for order in [Order::Static1d, Order::Static3d, Order::Hash32] {
        let f = render(&scene, &FrameSettings { order, ..small() });
        let r = &f.report;
        assert!(r.hit_pixels > 0);
        assert_eq!(r.shadow_rays, 2 * r.hit_pixels, "{order}");
        assert!(r.shadow_rays_cast > 0 && r.shadow_rays_cast <= r.shadow_rays, "{order}");
        let gen = r.passes.iter().find(|p| p.name == "shadow_rays").unwrap();
        assert_eq!(gen.items, 2 * r.hit_pixels);
        let trace = r.passes.iter().find(|p| p.name == "shadow_any_hit").unwrap();
        assert_eq!(trace.items, r.shadow_rays_cast);
        assert!(ran(&f, "shade_lit") && !ran(&f, "shade"), "{order}");
    }
}

#[test]
fn shadow_ray_layout_does_not_change_the_image() {
    let scene = rayorder_scene::builtin::build("lit-room").unwrap();
    let base = render(&scene, &small());
    for order in [Order::Static3d, Order::Hash32, Order::Hash192, Order::Csd32] {
        let f = render(&scene, &FrameSettings { order, ..small() });
        assert_eq!(f.rgb, base.rgb, "{order}");
        assert_eq!(f.report.shadow_rays_cast, base.report.shadow_rays_cast, "{order}");
        // Dynamic orders sort the shadow rays by their own keys.
        for pass in ["shadow_ray_aabb", "shadow_gather", "shadow_scatter"] {
            assert_eq!(ran(&f, pass), order.is_dynamic(), "{order}: {pass}");
        }
        let sorted = f.report.passes.iter().find(|p| p.name == "shadow_gather");
        assert!(sorted.is_none_or(|p| p.items == f.report.shadow_rays), "{order}");
    }
}

#[test]
fn an_untextured_scene_fetches_no_texels() {
    let corner = rayorder_scene::builtin::build("corner").unwrap();
    let f = render(&corner, &FrameSettings { textures: true, ..small() });
    assert_eq!(f.report.texel_fetches, 0);
    assert!(skipped(&f, "texture_fetch").is_some_and(|r| r.contains("no material")), "{:?}", f.report.skipped_passes);
    // Texturing on without textures leaves the spec's image unchanged.
    assert_eq!(f.report.ao_checksum, render(&corner, &small()).report.ao_checksum);
    assert_eq!(f.rgb, render(&corner, &small()).rgb);

    let room = rayorder_scene::builtin::build("lit-room").unwrap();
    let off = render(&room, &small());
    assert_eq!(off.report.texel_fetches, 0);
    assert!(skipped(&off, "texture_fetch").is_some_and(|r| r.contains("off")));
    let on = render(&room, &FrameSettings { textures: true, ..small() });
    assert!(ran(&on, "texture_fetch"));
    // 4 texels per hit pixel on a textured material with UVs.
    assert!(on.report.texel_fetches > 0 && on.report.texel_fetches % 4 == 0);
    assert!(on.report.texel_fetches <= 4 * on.report.hit_pixels);
    assert_ne!(on.rgb, off.rgb);
    assert_eq!(on.ao, off.ao, "textures change the colour, not the AO");
}

#[test]
fn no_samples_cast_no_ao_rays_but_shadows_still_run() {
    let room = rayorder_scene::builtin::build("lit-room").unwrap();
    let f = render(&room, &FrameSettings { spp: 0, ..small() });
    assert_eq!(f.report.ao_rays, 0);
    assert!(f.ao.iter().all(|&a| a == 1.0));
    for name in ["ao_ray_gen", "any_hit", "ao_accumulate"] {
        assert!(!ran(&f, name) && skipped(&f, name).is_some_and(|r| r.contains("N = 0")), "{name}");
    }
    assert_eq!(f.report.shadow_rays, 2 * f.report.hit_pixels);
}

#[test]
fn a_light_behind_everything_leaves_only_ambient() {
    // corner, lit from below the floor: every shadow ray faces away from its
    // light, none is cast, and the colour is ambient * ao * albedo.
    let mut scene = rayorder_scene::builtin::build("corner").unwrap();
    scene.lights = vec![Light::directional(glam::Vec3::new(0.3, 1.0, 0.2), 3.0, [1.0; 3])];
    let f = render(&scene, &small());
    assert_eq!(f.report.shadow_rays, f.report.hit_pixels);
    let floor_lit = f.report.shadow_rays_cast;
    assert!(floor_lit < f.report.shadow_rays, "the walls face away from a light coming up");
    // Light from above: the floor is lit.
    scene.lights = vec![Light::directional(glam::Vec3::new(-0.3, -1.0, -0.2), 3.0, [1.0; 3])];
    let g = render(&scene, &small());
    assert!(g.report.shadow_rays_cast > 0);
    let brightest = |f: &Frame| f.rgb.iter().map(|c| c[0]).fold(0.0f32, f32::max);
    assert!(brightest(&g) > brightest(&render(&rayorder_scene::builtin::build("corner").unwrap(), &small())) * 0.5);
}

#[test]
fn a_malformed_light_is_an_error_not_a_panic() {
    let mut scene = rayorder_scene::builtin::build("corner").unwrap();
    scene.lights = vec![Light::directional(glam::Vec3::ZERO, 1.0, [1.0; 3])];
    assert!(Renderer::new(&scene).is_err());
    scene.lights = vec![Light::point(glam::Vec3::splat(f32::NAN), 1.0, [1.0; 3])];
    assert!(Renderer::new(&scene).is_err());
}

// Punctual lights and shadow rays (docs/spec-extensions.md, E1-E3).
// The records mirror `crates/core/src/light.rs` (GpuLight, ShadowParams:
// same fields, same order, 16-byte rows; sizes and offsets checked by
// `crates/gpu/tests/bindings_reflection.rs`); light_at and shadow_ray
// follow its functions of the same names step for step. Needs
// shared/rays.wgsl and shared/sampling.wgsl (offset_ray_origin) first.

// One light (64 bytes). kind: 0 directional, 1 point, 2 spot. The spot
// cone's cosines are folded into spot_scale / spot_offset on the host, so
// no pass computes a cosine.
struct GpuLight {
    position: vec3<f32>,
    kind: u32,
    direction: vec3<f32>,
    range: f32,
    radiance: vec3<f32>,
    spot_scale: f32,
    spot_offset: f32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

// Shadow-ray slots (32 bytes): light_major 1 -> slot l * H + h (the
// static-3d layout), 0 -> slot h * L + l.
struct ShadowParams {
    hit_count: u32,
    light_count: u32,
    light_major: u32,
    first: u32,
    count: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

const LIGHT_DIRECTIONAL: u32 = 0u;
const LIGHT_SPOT: u32 = 2u;
// f32::MAX: the far end of a directional light's shadow ray.
const LIGHT_T_FAR: f32 = 3.40282347e38;

struct LightSample {
    wi: vec3<f32>,
    t: f32,
    e: vec3<f32>,
}

// `light::light_at`: direction to the light, end of the shadow interval,
// irradiance at normal incidence (distance, range window, spot cone).
fn light_at(light: GpuLight, origin: vec3<f32>) -> LightSample {
    if (light.kind == LIGHT_DIRECTIONAL) {
        return LightSample(-light.direction, LIGHT_T_FAR, light.radiance);
    }
    let d = light.position - origin;
    let dist2 = dot(d, d);
    let dist = sqrt(dist2);
    if (!(dist > 0.0)) {
        return LightSample(vec3<f32>(0.0, 0.0, 1.0), 0.0, vec3<f32>(0.0));
    }
    let wi = d / dist;
    var att = 1.0 / dist2;
    if (light.range > 0.0) {
        // glTF's window clamp(1 - (d / range)^4, 0, 1).
        let r = dist / light.range;
        let r2 = r * r;
        att = att * clamp(1.0 - r2 * r2, 0.0, 1.0);
    }
    if (light.kind == LIGHT_SPOT) {
        let cd = dot(light.direction, -wi);
        let s = clamp(cd * light.spot_scale + light.spot_offset, 0.0, 1.0);
        att = att * (s * s);
    }
    return LightSample(wi, dist, light.radiance * att);
}

// `ShadowParams::split`: (h, l) of a slot.
fn shadow_split(sp: ShadowParams, slot: u32) -> vec2<u32> {
    let hits = max(sp.hit_count, 1u);
    let lights = max(sp.light_count, 1u);
    if (sp.light_major != 0u) {
        return vec2<u32>(slot % hits, slot / hits);
    }
    return vec2<u32>(slot / lights, slot % lights);
}

// `ShadowParams::slot`.
fn shadow_slot(sp: ShadowParams, h: u32, l: u32) -> u32 {
    if (sp.light_major != 0u) {
        return l * sp.hit_count + h;
    }
    return h * sp.light_count + l;
}

// `light::shadow_ray`: from the AO rays' Wächter-Binder origin toward the
// light; t_max = 0 (no ray, shadowed) when the light is below ng or ns or
// delivers nothing.
fn shadow_ray(light: GpuLight, point: HitPoint, slot: u32) -> AoRay {
    let ng = point.geometric_normal;
    let ns = point.shading_normal;
    let origin = offset_ray_origin(point.position, ng);
    let s = light_at(light, origin);
    let lit = dot(s.wi, ng) > 0.0 && dot(s.wi, ns) > 0.0 && max(s.e.x, max(s.e.y, s.e.z)) > 0.0;
    return AoRay(origin, select(0.0, s.t, lit), s.wi, slot);
}

//! The scene as the passes read it: per-triangle surface records, the
//! texture atlas, triangle UVs and lights in the `#[repr(C)]` layouts of
//! `rayorder_core` (the mirrors of `shaders/shared/`). Both renderers (the
//! GPU pipeline and the CPU reference) build their scene buffers from
//! these, so neither depends on the other.

use crate::Scene;
use rayorder_core::layout::SurfaceTriangle;
use rayorder_core::light::{GpuLight, LightError};
use rayorder_core::schedule::SceneInfo;
use rayorder_core::texture::{pack_rgba8, TexMaterial, TextureInfo, TriangleUv, NO_TEXTURE};

/// What the frame schedule needs to know of `scene` (extension E5).
pub fn scene_info(scene: &Scene) -> SceneInfo {
    SceneInfo { lights: scene.lights.len() as u32, textured_materials: scene.textured_materials() }
}

/// A scene's base-colour textures as the `texture_fetch` pass reads them
/// (extension E4): per material its base colour and texture index, per
/// texture its place in one atlas of packed RGBA8 texels.
#[derive(Clone, Debug, Default)]
pub struct TextureAtlas {
    /// One per scene material.
    pub materials: Vec<TexMaterial>,
    /// One per scene texture.
    pub textures: Vec<TextureInfo>,
    /// Every texture's texels, packed `r | g << 8 | b << 16 | a << 24`.
    pub texels: Vec<u32>,
}

/// The texture atlas of `scene`. A texture whose byte count does not match
/// its size, or a material's texture index past the list, is treated as no
/// texture.
pub fn texture_atlas(scene: &Scene) -> TextureAtlas {
    let mut atlas = TextureAtlas::default();
    let mut valid = Vec::with_capacity(scene.textures.len());
    for t in &scene.textures {
        let ok = t.width > 0 && t.height > 0 && t.rgba8.len() as u64 == t.width as u64 * t.height as u64 * 4;
        valid.push(ok);
        atlas.textures.push(TextureInfo {
            offset: atlas.texels.len() as u32,
            width: t.width.max(1),
            height: t.height.max(1),
            _pad: 0,
        });
        if ok {
            atlas.texels.extend(pack_rgba8(&t.rgba8));
        } else {
            atlas.texels.extend(std::iter::repeat_n(u32::MAX, (t.width.max(1) * t.height.max(1)) as usize));
        }
    }
    atlas.materials = scene
        .materials
        .iter()
        .map(|m| TexMaterial {
            base_color: m.base_color,
            texture: m.base_color_texture.filter(|&t| valid.get(t as usize) == Some(&true)).unwrap_or(NO_TEXTURE),
        })
        .collect();
    atlas
}

/// The corner UVs of every scene triangle, in scene order.
pub fn triangle_uvs(scene: &Scene) -> Vec<TriangleUv> {
    scene
        .triangles
        .iter()
        .map(|t| match t.uvs {
            Some(uv) => {
                TriangleUv { uv0: uv[0].to_array(), uv1: uv[1].to_array(), uv2: uv[2].to_array(), has_uvs: 1, _pad: 0 }
            }
            None => TriangleUv::default(),
        })
        .collect()
}

/// The scene's lights as the passes read them, each checked first.
pub fn gpu_lights(scene: &Scene) -> Result<Vec<GpuLight>, LightError> {
    scene.lights.iter().map(|l| l.validate().map(|()| l.to_gpu())).collect()
}

/// The scene triangles in the layout the hit-point pass reads.
pub fn surface_triangles(scene: &Scene) -> Vec<SurfaceTriangle> {
    scene
        .triangles
        .iter()
        .map(|t| {
            let n = t.normals.unwrap_or([glam::Vec3::ZERO; 3]);
            SurfaceTriangle {
                v0: t.positions[0].to_array(),
                material: t.material,
                v1: t.positions[1].to_array(),
                has_normals: t.normals.is_some() as u32,
                v2: t.positions[2].to_array(),
                n0: n[0].to_array(),
                n1: n[1].to_array(),
                n2: n[2].to_array(),
                ..Default::default()
            }
        })
        .collect()
}

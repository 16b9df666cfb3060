//! [`SceneBvh`]: the scene's BVH in the layout a frame asks for
//! ([`BvhLayout`]), owned; what the renderers keep and upload.

use crate::build::{AccelError, Builder, BvhStats};
use crate::bvh2::Bvh;
use crate::cwbvh::Cwbvh;
use glam::Vec3;
use rayorder_core::bvh::{BvhRef, BvhTriangle, Query, TraceResult};
use rayorder_core::settings::BvhLayout;
use rayorder_scene::Scene;

/// A built BVH of either layout.
#[derive(Clone, Debug)]
pub enum SceneBvh {
    /// The binary layout.
    Bvh2(Bvh),
    /// The compressed wide layout.
    Cwbvh(Cwbvh),
}

impl SceneBvh {
    /// Builds `scene`'s BVH in `layout` with [`Builder::Ploc`] (falling
    /// back to [`Builder::Median`] if too deep); triangle `i` of the scene
    /// is reported as `prim = i`.
    pub fn build(scene: &Scene, layout: BvhLayout) -> Result<SceneBvh, AccelError> {
        let positions: Vec<[Vec3; 3]> = scene.triangles.iter().map(|t| t.positions).collect();
        Self::build_from_positions(&positions, Builder::Ploc, layout)
    }

    /// Builds a BVH in `layout` over triangles given by their corners.
    pub fn build_from_positions(
        positions: &[[Vec3; 3]],
        builder: Builder,
        layout: BvhLayout,
    ) -> Result<SceneBvh, AccelError> {
        Ok(match layout {
            BvhLayout::Bvh2 => SceneBvh::Bvh2(Bvh::build_from_positions(positions, builder)?),
            BvhLayout::Cwbvh => SceneBvh::Cwbvh(Cwbvh::build_from_positions(positions, builder)?),
        })
    }

    /// The layout.
    pub fn layout(&self) -> BvhLayout {
        match self {
            SceneBvh::Bvh2(_) => BvhLayout::Bvh2,
            SceneBvh::Cwbvh(_) => BvhLayout::Cwbvh,
        }
    }

    /// Both buffers, borrowed.
    pub fn view(&self) -> BvhRef<'_> {
        match self {
            SceneBvh::Bvh2(b) => b.view(),
            SceneBvh::Cwbvh(b) => b.view(),
        }
    }

    /// The triangle buffer, in leaf order.
    pub fn triangles(&self) -> &[BvhTriangle] {
        self.view().triangles()
    }

    /// Figures about the build.
    pub fn stats(&self) -> &BvhStats {
        match self {
            SceneBvh::Bvh2(b) => b.stats(),
            SceneBvh::Cwbvh(b) => b.stats(),
        }
    }

    /// Traces `query` with the layout's traversal.
    pub fn traverse(&self, query: &Query) -> TraceResult {
        self.view().traverse(query)
    }
}

//! Pixel tiles: the rectangles of the image a frame renders one at a time
//! (extension E6, docs/spec-extensions.md). A tile runs through every stage, primary
//! rays to shading, with its own buffers; its pixels keep their frame
//! coordinates, so a tile's AO values are those of the same pixels in an
//! untiled frame (the sample pattern and the primary ray depend only on
//! the pixel, contract sections 2 and 4).

use serde::{Deserialize, Serialize};

/// A rectangle of pixels: columns `x .. x + width`, rows `y .. y + height`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct TileRect {
    /// First column.
    pub x: u32,
    /// First row (row 0 at the top).
    pub y: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

/// A tile's size, `width x height` pixels (`--tile WxH`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct TileSize {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

impl TileRect {
    /// The whole `width x height` image.
    pub fn whole(width: u32, height: u32) -> TileRect {
        TileRect { x: 0, y: 0, width, height }
    }

    /// Its pixels.
    pub fn pixels(&self) -> u64 {
        self.width as u64 * self.height as u64
    }

    /// Whether it has no pixel.
    pub fn is_empty(&self) -> bool {
        self.width == 0 || self.height == 0
    }

    /// Whether it lies inside a `width x height` image (every pixel of it).
    pub fn inside(&self, width: u32, height: u32) -> bool {
        self.x as u64 + self.width as u64 <= width as u64 && self.y as u64 + self.height as u64 <= height as u64
    }

    /// Its size.
    pub fn size(&self) -> TileSize {
        TileSize { width: self.width, height: self.height }
    }

    /// The tiles of at most `tile` pixels that cover it, row by row, left
    /// to right; the last column and row are cut at its edge. Empty when
    /// it or `tile` is empty.
    pub fn split(&self, tile: TileSize) -> Vec<TileRect> {
        if self.is_empty() || tile.width == 0 || tile.height == 0 {
            return Vec::new();
        }
        let mut tiles = Vec::new();
        for ty in (0..self.height).step_by(tile.height as usize) {
            for tx in (0..self.width).step_by(tile.width as usize) {
                tiles.push(TileRect {
                    x: self.x + tx,
                    y: self.y + ty,
                    width: tile.width.min(self.width - tx),
                    height: tile.height.min(self.height - ty),
                });
            }
        }
        tiles
    }

    /// Copies the row-major `tile` image of `self` into the row-major
    /// image of `region` (which must hold it), each pixel where it belongs.
    pub fn copy_into<T: Copy>(&self, tile: &[T], region: &TileRect, image: &mut [T]) {
        let (w, rw) = (self.width as usize, region.width as usize);
        for (row, src) in tile.chunks_exact(w.max(1)).enumerate().take(self.height as usize) {
            let y = (self.y - region.y) as usize + row;
            let x = (self.x - region.x) as usize;
            if let Some(dst) = image.get_mut(y * rw + x..y * rw + x + w) {
                dst.copy_from_slice(src);
            }
        }
    }
}

impl std::fmt::Display for TileRect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{} at ({}, {})", self.width, self.height, self.x, self.y)
    }
}

impl std::fmt::Display for TileSize {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_covers_every_pixel_once_and_cuts_the_edges() {
        let region = TileRect { x: 3, y: 2, width: 10, height: 7 };
        for (tw, th) in [(1, 1), (3, 4), (10, 7), (16, 16), (1, 7), (10, 1)] {
            let tiles = region.split(TileSize { width: tw, height: th });
            let mut seen = vec![0u8; region.pixels() as usize];
            for t in &tiles {
                assert!(t.width <= tw && t.height <= th && !t.is_empty());
                let ids: Vec<u32> = (0..t.pixels() as u32).collect();
                let mut image = vec![u32::MAX; region.pixels() as usize];
                t.copy_into(&ids, &region, &mut image);
                for (p, v) in image.iter().enumerate() {
                    if *v != u32::MAX {
                        seen[p] += 1;
                    }
                }
            }
            assert!(seen.iter().all(|&s| s == 1), "{tw}x{th}");
        }
        assert!(region.split(TileSize { width: 0, height: 3 }).is_empty());
        assert!(TileRect::whole(0, 5).split(TileSize { width: 1, height: 1 }).is_empty());
    }

    #[test]
    fn inside_checks_the_far_edges_without_overflow() {
        assert!(TileRect { x: 2, y: 0, width: 6, height: 4 }.inside(8, 4));
        assert!(!TileRect { x: 3, y: 0, width: 6, height: 4 }.inside(8, 4));
        assert!(!TileRect { x: u32::MAX, y: 0, width: 2, height: 1 }.inside(8, 4));
    }
}

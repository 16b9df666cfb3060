//! Image and report outputs (spec section 5; issue 14 item 6): the AO
//! image as a float EXR (whole, or one tile of a frame), the shaded image
//! as a PNG, and bytes such as a JSON report, and the readers of those
//! EXRs. Each writer encodes, and leaves where and how the result is
//! written to [`write_with`] of the `destination` module (standard output, a
//! temporary file renamed over a regular one, a special file written in
//! place), so that every output honours the same rules whatever its
//! format. The destination API is re-exported here, so that callers need
//! only `rayorder_render::output`.

use rayorder_core::tile::TileRect;
use std::path::Path;

pub use crate::destination::{check_writable, prepare_folder, write_with, OutputError, OutputTarget, WriteSeek};

/// Writes `bytes` to `path` ([`write_with`]).
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_with(path, |w| w.write_all(bytes).map_err(|source| OutputError::Io { path: path.to_path_buf(), source }))
}

fn check_size(path: &Path, width: u32, height: u32, len: usize, per_pixel: usize) -> Result<(), OutputError> {
    let expected = width as usize * height as usize * per_pixel;
    if len != expected {
        return Err(OutputError::Size { path: path.to_path_buf(), width, height, len, expected });
    }
    Ok(())
}

/// Writes the AO image as a 32-bit float EXR with the single channel `Y`
/// (spec section 5), row 0 at the top.
pub fn write_exr_y(path: &Path, width: u32, height: u32, ao: &[f32]) -> Result<(), OutputError> {
    write_exr_y_tile(path, (width, height), TileRect::whole(width, height), ao)
}

/// Writes the AO values of `rect` of a `frame` = `(width, height)` frame
/// as a one-channel (`Y`) float EXR whose display window is the frame and
/// whose data window is `rect` (EXR's pixel space: `y` grows downwards),
/// so that [`read_exr_y_tile`] and `rayorder merge-tiles` put it back
/// where it belongs (extension E6).
pub fn write_exr_y_tile(path: &Path, frame: (u32, u32), rect: TileRect, ao: &[f32]) -> Result<(), OutputError> {
    use exr::prelude::*;
    check_size(path, rect.width, rect.height, ao.len(), 1)?;
    write_with(path, |w| {
        let channel = AnyChannel::new("Y", FlatSamples::F32(ao.to_vec()));
        let attributes =
            LayerAttributes { layer_position: Vec2(rect.x as i32, rect.y as i32), ..LayerAttributes::default() };
        let layer = Layer::new(
            (rect.width as usize, rect.height as usize),
            attributes,
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(SmallVec::from_vec(vec![channel])),
        );
        let display = IntegerBounds::new((0, 0), (frame.0 as usize, frame.1 as usize));
        Image::new(ImageAttributes::new(display), layer)
            .write()
            .to_buffered(w)
            .map_err(|e| OutputError::Encode { path: path.to_path_buf(), message: e.to_string() })
    })
}

/// The `Y` channel of an EXR, with where it lies in its frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ExrTile {
    /// The frame's size (the display window).
    pub frame: (u32, u32),
    /// The pixels it holds (the data window).
    pub rect: TileRect,
    /// Its `Y` values, row-major within `rect`.
    pub values: Vec<f32>,
}

/// Reads the `Y` channel of an EXR written by [`write_exr_y`] (for tests
/// and comparisons): `(width, height, values)`.
pub fn read_exr_y(path: &Path) -> Result<(u32, u32, Vec<f32>), OutputError> {
    let tile = read_exr_y_tile(path)?;
    Ok((tile.rect.width, tile.rect.height, tile.values))
}

/// Reads the `Y` channel of an EXR with its data and display windows
/// ([`write_exr_y_tile`]'s files, or any one-layer EXR with a `Y`
/// channel inside a display window at the origin).
pub fn read_exr_y_tile(path: &Path) -> Result<ExrTile, OutputError> {
    use exr::prelude::*;
    let bad = |message: String| OutputError::Encode { path: path.to_path_buf(), message };
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(path)
        .map_err(|e| bad(e.to_string()))?;
    let layer = image.layer_data.first().ok_or_else(|| bad("no layer".into()))?;
    let size = layer.size;
    let channel = layer.channel_data.list.iter().find(|c| c.name.eq("Y")).ok_or_else(|| bad("no Y channel".into()))?;
    let values = match &channel.sample_data {
        FlatSamples::F32(v) => v.clone(),
        FlatSamples::F16(v) => v.iter().map(|h| h.to_f32()).collect(),
        FlatSamples::U32(v) => v.iter().map(|&u| u as f32).collect(),
    };
    let display = image.attributes.display_window;
    let pos = layer.attributes.layer_position;
    let (x, y) = (pos.0 - display.position.0, pos.1 - display.position.1);
    let (Ok(x), Ok(y)) = (u32::try_from(x), u32::try_from(y)) else {
        return Err(bad(format!("data window at ({x}, {y}) starts outside the display window")));
    };
    let rect = TileRect { x, y, width: size.0 as u32, height: size.1 as u32 };
    let frame = (display.size.0 as u32, display.size.1 as u32);
    if !rect.inside(frame.0, frame.1) {
        return Err(bad(format!("data window {rect} reaches outside the {}x{} display window", frame.0, frame.1)));
    }
    Ok(ExrTile { frame, rect, values })
}

/// Writes 8-bit sRGB RGB bytes as a PNG (spec section 5).
pub fn write_png_rgb8(path: &Path, width: u32, height: u32, rgb8: &[u8]) -> Result<(), OutputError> {
    check_size(path, width, height, rgb8.len(), 3)?;
    write_with(path, |mut w| {
        image::write_buffer_with_format(
            &mut w,
            rgb8,
            width,
            height,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| OutputError::Encode { path: path.to_path_buf(), message: e.to_string() })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::destination::test_support::{null_device, TestDir};
    use std::fs;
    use std::os::unix::fs::{symlink, FileTypeExt};

    #[test]
    fn an_exr_written_through_a_link_reads_back() {
        let dir = TestDir::new("exr");
        symlink("ao.exr", dir.join("link.exr")).unwrap();
        write_exr_y(&dir.join("link.exr"), 2, 1, &[0.25, 0.75]).unwrap();
        assert_eq!(read_exr_y(&dir.join("ao.exr")).unwrap(), (2, 1, vec![0.25, 0.75]));
        assert!(fs::symlink_metadata(dir.join("link.exr")).unwrap().file_type().is_symlink());
    }

    #[test]
    fn a_refused_image_size_creates_nothing() {
        let dir = TestDir::new("size");
        assert!(matches!(write_png_rgb8(&dir.join("i.png"), 2, 2, &[0; 3]), Err(OutputError::Size { .. })));
        assert!(matches!(write_exr_y(&dir.join("ao.exr"), 2, 2, &[0.0; 3]), Err(OutputError::Size { .. })));
        assert!(dir.names().is_empty(), "{:?}", dir.names());
    }

    #[test]
    fn every_writer_writes_a_device_in_place() {
        // A null device of the test's own as root (see `null_device`).
        let dir = TestDir::new("device");
        if let Some(null) = null_device(&dir.0) {
            write_bytes(&null, b"{}").unwrap();
            write_exr_y(&null, 2, 1, &[0.5, 1.0]).unwrap();
            write_png_rgb8(&null, 1, 1, &[1, 2, 3]).unwrap();
            assert!(fs::symlink_metadata(&null).unwrap().file_type().is_char_device(), "{}", null.display());
        }
        assert!(fs::symlink_metadata("/dev/null").unwrap().file_type().is_char_device());
    }
}

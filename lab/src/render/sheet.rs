//! A contact sheet of rendered views as a PNG, so a person can see what the image token is
//! trained on (`train views --sheet`).

use std::path::Path;

use super::{EgoView, VIEW_SIZE};
use crate::Result;

/// The `views` tiled `columns` to a row (the last row padded black), as RGB rows.
pub fn tile(views: &[EgoView], columns: usize) -> (Vec<u8>, usize, usize) {
    let columns = columns.clamp(1, views.len().max(1));
    let rows = views.len().div_ceil(columns);
    let (width, height) = (columns * VIEW_SIZE, rows * VIEW_SIZE);
    let mut rgb = vec![0u8; width * height * 3];
    for (index, view) in views.iter().enumerate() {
        let (left, top) = ((index % columns) * VIEW_SIZE, (index / columns) * VIEW_SIZE);
        for y in 0..VIEW_SIZE {
            for x in 0..VIEW_SIZE {
                let from = (y * VIEW_SIZE + x) * 4;
                let to = ((top + y) * width + left + x) * 3;
                rgb[to..to + 3].copy_from_slice(&view.rgba[from..from + 3]);
            }
        }
    }
    (rgb, width, height)
}

/// Writes `views` tiled `columns` to a row to the PNG file `path`.
pub fn write_sheet(path: &Path, views: &[EgoView], columns: usize) -> Result<()> {
    let (rgb, width, height) = tile(views, columns);
    if let Some(folder) = path.parent() {
        std::fs::create_dir_all(folder)?;
    }
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut encoder = png::Encoder::new(file, width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| format!("{}: {e}", path.display()))?;
    writer.write_image_data(&rgb).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plain(value: u8) -> EgoView {
        EgoView { rgba: vec![value; VIEW_SIZE * VIEW_SIZE * 4], surfaces: vec![super::super::Surface::Sky; VIEW_SIZE * VIEW_SIZE] }
    }

    #[test]
    fn views_are_tiled_row_by_row_and_the_last_row_padded() {
        let (rgb, width, height) = tile(&[plain(10), plain(20), plain(30)], 2);
        assert_eq!((width, height), (2 * VIEW_SIZE, 2 * VIEW_SIZE));
        let at = |x: usize, y: usize| rgb[(y * width + x) * 3];
        assert_eq!((at(0, 0), at(VIEW_SIZE, 0), at(0, VIEW_SIZE), at(VIEW_SIZE, VIEW_SIZE)), (10, 20, 30, 0));
    }
}

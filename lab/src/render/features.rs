//! The image token's training input: each window's egocentric view ([`window_view`]) through the
//! frozen image encoder, kept in a cache file under an ignored folder so rendering and encoding
//! (tens of milliseconds a window) happen once per window set. The file is raw little-endian f32
//! rows, appended in chunks, so a stopped run goes on where it was; its name is a hash of what
//! made it (the windows, the view seed, the renderer's version, the add-on's bytes, the
//! feature's width).

use std::io::{Seek, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use ego4o::image::{Frame, ImageEncoder, PixelLayout};
use ego4o::motion::JointSequence;
use ego4o::motion::representation::recover_joints;
use ego4o::motion::window::MOTION_FPS;
use ego4o::weights::fnv1a64;

use super::{EgoView, VIEW_SIZE};
use super::window::window_view;
use crate::Result;
use crate::data::dataset::WindowSet;

/// Bumped whenever a change to the renderer changes its pixels, so old caches are not read.
pub const RENDER_VERSION: u32 = 2;
const CHUNK: usize = 64;

/// The seed of window `index`'s look in a set seeded `seed`.
pub fn view_seed(seed: u64, index: usize) -> u64 {
    seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ index as u64
}

/// The seed of the looks of a set named `name`: its windows' views differ from set to set.
pub fn set_seed(name: &str) -> u64 {
    fnv1a64(name.as_bytes())
}

/// `name` as a file name: ASCII letters and digits kept, anything else a `-`.
pub fn file_stem(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '-' }).collect()
}

/// Where the `width`-number features of `windows` (each window's real frames, identified by
/// `data_hash`) seen in looks seeded `seed` through the add-on `add_on` are kept under `folder`.
pub fn cache_path(folder: &Path, name: &str, data_hash: &str, windows: usize, seed: u64, add_on: &[u8], width: usize) -> PathBuf {
    let key = format!("{data_hash}/{windows}/{seed}/{RENDER_VERSION}/{:016x}/{width}", fnv1a64(add_on));
    folder.join(format!("{}-{:016x}.f32", file_stem(name), fnv1a64(key.as_bytes())))
}

/// Each window's real frames as joints: what its view is rendered from.
pub fn window_joints(set: &WindowSet) -> Result<Vec<JointSequence>> {
    (0..set.windows.len()).map(|index| real_frames(set, index)).collect()
}

/// Window `index` of `set`'s real frames as joints.
pub fn real_frames(set: &WindowSet, index: usize) -> Result<JointSequence> {
    let joints = recover_joints(&set.windows[index], MOTION_FPS)?;
    Ok(joints.slice(0, set.valid[index].clamp(1, joints.frames())))
}

/// The views of `count` windows spread evenly over `set`, each as [`set_view_features`] renders
/// it (a contact sheet of what a set's cache holds).
pub fn spread_views(set: &WindowSet, name: &str, count: usize) -> Result<Vec<EgoView>> {
    let seed = set_seed(name);
    let total = set.windows.len();
    (0..count.min(total))
        .map(|k| {
            let index = k * total / count.min(total);
            Ok(window_view(&real_frames(set, index)?, view_seed(seed, index)))
        })
        .collect()
}

/// The image features of the view of each window of `set`, in looks seeded by the set's `name`,
/// through the add-on `add_on` (`encoder`); kept under `folder`.
pub fn set_view_features(set: &WindowSet, name: &str, encoder: &ImageEncoder, add_on: &[u8], folder: &Path) -> Result<Vec<Vec<f32>>> {
    let seed = set_seed(name);
    let cache = cache_path(folder, name, &set.data_hash, set.windows.len(), seed, add_on, encoder.feature_width());
    println!("views of {name}: {}", cache.display());
    window_image_features(&window_joints(set)?, seed, encoder, &cache)
}

/// The view of each window through `encoder`: read from `cache` as far as it goes, the rest made
/// and appended to it.
pub fn window_image_features(windows: &[JointSequence], seed: u64, encoder: &ImageEncoder, cache: &Path) -> Result<Vec<Vec<f32>>> {
    let width = encoder.feature_width();
    let row_bytes = width * 4;
    let mut features: Vec<Vec<f32>> = match std::fs::read(cache) {
        Ok(bytes) => bytes
            .chunks_exact(row_bytes)
            .take(windows.len())
            .map(|row| row.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
            .collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(e.into()),
    };
    if features.len() < windows.len() {
        if let Some(folder) = cache.parent() {
            std::fs::create_dir_all(folder)?;
        }
        // Whole rows only: a run stopped mid-write leaves a partial row, cut here.
        let mut file = std::fs::OpenOptions::new().create(true).write(true).truncate(false).open(cache)?;
        let kept = (features.len() * row_bytes) as u64;
        file.set_len(kept)?;
        file.seek(std::io::SeekFrom::Start(kept))?;
        let mut file = std::io::BufWriter::new(file);
        let (started, done) = (Instant::now(), features.len());
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        for start in (done..windows.len()).step_by(CHUNK) {
            let end = (start + CHUNK).min(windows.len());
            for feature in chunk_features(windows, start..end, seed, encoder, threads)? {
                for value in &feature {
                    file.write_all(&value.to_le_bytes())?;
                }
                features.push(feature);
            }
            file.flush()?;
            let made = features.len() - done;
            println!("rendered and encoded {} of {} views ({:.1} views/s)", features.len(), windows.len(), made as f64 / started.elapsed().as_secs_f64());
        }
    }
    Ok(features)
}

/// The features of the views of `windows[range]`, in order, made by `threads` threads (a view is
/// rendered and encoded on one core; each window's look comes from its own seed, so the split
/// changes nothing).
fn chunk_features(windows: &[JointSequence], range: std::ops::Range<usize>, seed: u64, encoder: &ImageEncoder, threads: usize) -> Result<Vec<Vec<f32>>> {
    let view_feature = |index: usize| -> ego4o::Result<Vec<f32>> {
        let view = window_view(&windows[index], view_seed(seed, index));
        encoder.features(Frame { bytes: &view.rgba, width: VIEW_SIZE, height: VIEW_SIZE, layout: PixelLayout::Rgba })
    };
    let threads = threads.clamp(1, range.len().max(1));
    let parts: Vec<ego4o::Result<Vec<Vec<f32>>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|thread| {
                let view_feature = &view_feature;
                let range = range.clone();
                scope.spawn(move || range.skip(thread).step_by(threads).map(view_feature).collect())
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("view thread")).collect()
    });
    let parts = parts.into_iter().collect::<ego4o::Result<Vec<_>>>()?;
    // Thread t made windows t, t + threads, ...: interleave them back into order.
    let mut parts: Vec<_> = parts.into_iter().map(Vec::into_iter).collect();
    Ok((0..range.len()).filter_map(|k| parts[k % threads].next()).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn still_window(arms: Vec3) -> JointSequence {
        let pose = super::super::tests::pose_with_arms(arms);
        JointSequence::new(20.0, pose.repeat(4)).unwrap()
    }

    #[test]
    fn views_are_cached_resumed_after_a_cut_and_differ_by_pose() {
        let add_on = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../weights/image-efficientnet-lite0.bin")).unwrap();
        let encoder = ImageEncoder::from_bytes(&add_on).unwrap();
        let windows = [still_window(Vec3::Z), still_window(Vec3::NEG_Y), still_window(Vec3::Y)];
        let folder = std::env::temp_dir().join(format!("ego4o-views-{}", std::process::id()));
        let cache = cache_path(&folder, "test windows", "hash", windows.len(), 9, &add_on, encoder.feature_width());
        let first = window_image_features(&windows[..2], 9, &encoder, &cache).unwrap();
        assert_eq!(first.len(), 2);
        assert!(first.iter().all(|f| f.len() == encoder.feature_width() && f.iter().all(|x| x.is_finite())));
        let apart = first[0].iter().zip(&first[1]).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
        assert!(apart > 0.1, "arms forward and arms down give other features ({apart})");
        // A stopped run's partial row is cut and the rest made: the rows before it are kept.
        let bytes = std::fs::read(&cache).unwrap();
        std::fs::write(&cache, &bytes[..bytes.len() - 100]).unwrap();
        let resumed = window_image_features(&windows, 9, &encoder, &cache).unwrap();
        assert_eq!(resumed.len(), 3);
        assert_eq!(resumed[0], first[0]);
        assert!(resumed[1].iter().zip(&first[1]).all(|(a, b)| (a - b).abs() < 1e-6), "the cut row is made again");
        assert_eq!(std::fs::read(&cache).unwrap().len(), 3 * encoder.feature_width() * 4);
        assert_eq!(window_image_features(&windows, 9, &encoder, &cache).unwrap(), resumed, "read back from the cache");
        assert_eq!(chunk_features(&windows, 0..3, 9, &encoder, 2).unwrap(), chunk_features(&windows, 0..3, 9, &encoder, 1).unwrap(), "two threads make the views one makes, in order");
        std::fs::remove_dir_all(&folder).unwrap();
    }
}

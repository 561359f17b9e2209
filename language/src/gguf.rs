//! Opening a GGUF file: its header (metadata and tensor directory), and the reader for its tensors.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use candle_core::quantized::gguf_file::{Content, Value};

use crate::{Error, Result};

pub(crate) fn open(path: &Path) -> Result<(Content, BufReader<File>)> {
    let file = File::open(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    let mut reader = BufReader::new(file);
    let content = Content::read(&mut reader).map_err(|e| Error::Format { path: path.to_path_buf(), message: format!("not a GGUF file: {e}") })?;
    Ok((content, reader))
}

/// The metadata value at `key`, or an error naming the file and the key.
pub(crate) fn metadata<'a>(content: &'a Content, key: &str, path: &Path) -> Result<&'a Value> {
    content.metadata.get(key).ok_or_else(|| Error::Format { path: path.to_path_buf(), message: format!("no {key}") })
}

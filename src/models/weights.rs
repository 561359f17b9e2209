//! The shipped weight-file layout shared by every model: an 8-byte magic naming the model, a
//! little-endian u32 length, that many bytes of JSON header (config and whatever else the model
//! needs), then the burnpack record.

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Bytes;
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::{Error, Result};

pub fn pack<M: Module>(magic: &[u8; 8], header: &impl Serialize, module: M) -> Result<Vec<u8>> {
    let header = serde_json::to_vec(header).map_err(|e| Error::Model(e.to_string()))?;
    let record = module
        .into_record()
        .into_bytes()
        .map_err(|e| Error::Model(format!("record: {e:?}")))?;
    let mut out = Vec::with_capacity(12 + header.len() + record.len());
    out.extend_from_slice(magic);
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(&header);
    out.extend_from_slice(&record);
    Ok(out)
}

/// The header and record of a weight file, refusing files of another model or cut short.
pub fn unpack<H: DeserializeOwned>(magic: &[u8; 8], bytes: &[u8]) -> Result<(H, ModuleRecord)> {
    let name = String::from_utf8_lossy(magic).to_string();
    let bad = |problem: String| Error::Model(format!("not {name} weights: {problem}"));
    if bytes.len() < 12 || &bytes[..8] != magic {
        return Err(bad(format!("missing the {name} header")));
    }
    let length = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
    let header_bytes = bytes.get(12..12 + length).ok_or_else(|| bad("truncated header".into()))?;
    let header = serde_json::from_slice(header_bytes).map_err(|e| bad(format!("header: {e}")))?;
    let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes[12 + length..].to_vec()))
        .map_err(|e| bad(format!("record (truncated?): {e:?}")))?;
    Ok((header, record))
}

/// Loads `record` into `module`, naming what does not fit.
pub fn load<M: Module>(module: M, record: ModuleRecord) -> Result<M> {
    module
        .try_load_record(record)
        .map_err(|e| Error::Model(format!("weights do not fit the config: {e:?}")))
}

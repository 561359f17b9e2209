//! The shipped weight-file layout shared by every model: an 8-byte magic naming the model, a
//! little-endian u32 length, that many bytes of JSON header (config and whatever else the model
//! needs, and `record_fnv1a64`, the checksum of the record), then the burnpack record. [`Bundle`] is that file for the models whose outputs are
//! normalised feature frames.

use burn::module::{Module, ModuleMapper, Param};
use burn::prelude::Device;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, DType, Tensor};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::motion::normalise::Normaliser;
use crate::{Error, Result};

/// How a weight file stores its floats. Loading takes either: values are cast to the model's f32.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// f32, as trained.
    Full,
    /// f16: half the bytes, for the npm package (the change in output is measured by
    /// `eval half-precision`).
    Half,
}

/// Casts every float parameter to one dtype.
struct CastFloats(DType);

impl ModuleMapper for CastFloats {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let dtype = self.0;
        param.map(|tensor| tensor.cast(dtype))
    }
}

/// The header field holding the record's checksum.
const CHECKSUM_FIELD: &str = "record_fnv1a64";

/// FNV-1a, 64 bits: any flipped bit changes it, and it costs a few milliseconds per file in wasm.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |hash, &byte| (hash ^ byte as u64).wrapping_mul(0x0100_0000_01b3))
}

pub fn pack<M: Module>(magic: &[u8; 8], header: &impl Serialize, module: M, precision: Precision) -> Result<Vec<u8>> {
    let module = match precision {
        Precision::Full => module,
        Precision::Half => module.map(&mut CastFloats(DType::F16)),
    };
    let record = module
        .into_record()
        .into_bytes()
        .map_err(|e| Error::Model(format!("record: {e:?}")))?;
    let mut header = serde_json::to_value(header).map_err(|e| Error::Model(e.to_string()))?;
    let serde_json::Value::Object(fields) = &mut header else {
        return Err(Error::Model("a weight header must be a JSON object".into()));
    };
    fields.insert(CHECKSUM_FIELD.into(), format!("{:016x}", fnv1a64(&record)).into());
    let header = serde_json::to_vec(&header).map_err(|e| Error::Model(e.to_string()))?;
    Ok(frame(magic, &header, &record))
}

/// The framing every ego4o file shares: the 8-byte magic, a little-endian u32 header length, the
/// header, then the body.
pub fn frame(magic: &[u8; 8], header: &[u8], body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(12 + header.len() + body.len());
    out.extend_from_slice(magic);
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(header);
    out.extend_from_slice(body);
    out
}

/// The header and body of a [`frame`]d file, refusing another file or one cut short; `name` says
/// what the file should have been.
pub fn unframe<'a>(magic: &[u8; 8], bytes: &'a [u8], name: &str) -> Result<(&'a [u8], &'a [u8])> {
    let bad = |problem: &str| Error::Model(format!("not {name}: {problem}"));
    if bytes.len() < 12 || &bytes[..8] != magic {
        return Err(bad(&format!("missing the {} header", String::from_utf8_lossy(magic))));
    }
    let length = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
    let header = bytes.get(12..12usize.saturating_add(length)).ok_or_else(|| bad("truncated header"))?;
    Ok((header, &bytes[12 + length..]))
}

/// The header and record of a weight file, refusing files of another model, cut short, or whose
/// record does not match its checksum (files written before the checksum load unchecked).
pub fn unpack<H: DeserializeOwned>(magic: &[u8; 8], bytes: &[u8]) -> Result<(H, ModuleRecord)> {
    let name = String::from_utf8_lossy(magic).to_string();
    let bad = |problem: String| Error::Model(format!("not {name} weights: {problem}"));
    let (header_bytes, record_bytes) = unframe(magic, bytes, &format!("{name} weights"))?;
    let mut header: serde_json::Value = serde_json::from_slice(header_bytes).map_err(|e| bad(format!("header: {e}")))?;
    if let Some(stored) = header.as_object_mut().and_then(|fields| fields.remove(CHECKSUM_FIELD)) {
        let found = format!("{:016x}", fnv1a64(record_bytes));
        if stored.as_str() != Some(found.as_str()) {
            return Err(bad(format!("the record's checksum is {found}, the header says {stored}: the file is damaged")));
        }
    }
    let header = serde_json::from_value(header).map_err(|e| bad(format!("header: {e}")))?;
    let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(record_bytes.to_vec()))
        .map_err(|e| bad(format!("record (truncated?): {e:?}")))?;
    Ok((header, record))
}

/// Loads `record` into `module`, naming what does not fit, then widens f16 files to f32. Casting
/// while loading would first draw every parameter's random initial value (burn reads each one's
/// dtype): slow, and a draw from the one process-wide generator other threads seed.
pub fn load<M: Module>(module: M, record: ModuleRecord) -> Result<M> {
    let loaded = module
        .try_load_record(record)
        .map_err(|e| Error::Model(format!("weights do not fit the config: {e:?}")))?;
    Ok(loaded.map(&mut CastFloats(DType::F32)))
}

/// A config read from a weight file's header, checked before any module is built from it: burn's
/// constructors assert (and a huge width exhausts memory), so a corrupt or hostile header must be
/// refused first.
pub trait CheckedConfig {
    fn check(&self) -> Result<()>;
}

/// Refuses a header value outside `range`, naming it.
pub fn check_within<T: PartialOrd + std::fmt::Display>(name: &str, value: T, range: std::ops::RangeInclusive<T>) -> Result<()> {
    if range.contains(&value) {
        Ok(())
    } else {
        Err(Error::Model(format!("the header's {name} is {value}, outside {}..={}", range.start(), range.end())))
    }
}

/// A model that ships as a [`Bundle`]: built from its config, named by its file magic.
pub trait BundledModel: Module + Sized {
    type Config: Clone + std::fmt::Debug + Serialize + DeserializeOwned + CheckedConfig;
    const MAGIC: &'static [u8; 8];
    fn build(config: &Self::Config, device: &Device) -> Self;
}

#[derive(Serialize, Deserialize)]
struct BundleHeader<C> {
    config: C,
    normaliser: Normaliser,
}

/// A trained model with its config and the normaliser of its feature frames, on the Flex CPU
/// backend (see the README for why Flex over NdArray), in one byte blob a page can hand over.
#[derive(Debug)]
pub struct Bundle<M: BundledModel> {
    pub config: M::Config,
    pub normaliser: Normaliser,
    pub model: M,
    pub(crate) device: Device,
}

impl<M: BundledModel> Bundle<M> {
    pub fn new(config: M::Config, normaliser: Normaliser, model: M) -> Self {
        let device = Device::flex();
        Self { config, normaliser, model: model.valid().to_device(&device), device }
    }

    /// Where the model's tensors live.
    pub fn device(&self) -> &Device {
        &self.device
    }

    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        self.to_bytes_with(Precision::Full)
    }

    pub fn to_bytes_with(&self, precision: Precision) -> Result<Vec<u8>> {
        let header = BundleHeader { config: self.config.clone(), normaliser: self.normaliser.clone() };
        pack(M::MAGIC, &header, self.model.clone(), precision)
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        Self::from_bytes_on(bytes, Device::flex())
    }

    /// Loads onto a given device (the backend benchmark compares CPU backends).
    pub fn from_bytes_on(bytes: &[u8], device: Device) -> Result<Self> {
        let (header, record): (BundleHeader<M::Config>, _) = unpack(M::MAGIC, bytes)?;
        header.config.check()?;
        let normaliser = Normaliser::new(header.normaliser.mean, header.normaliser.std)?;
        let model = load(M::build(&header.config, &device), record)?;
        Ok(Self { config: header.config, normaliser, model, device })
    }
}

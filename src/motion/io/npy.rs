//! NumPy `.npy` arrays: HumanML3D `new_joints` (T,22,3) and `new_joint_vecs` (T,263) files.

use npyz::{NpyFile, Order};

use crate::motion::JointSequence;
use crate::motion::skeleton::JOINT_COUNT;
use crate::{Error, Result};

/// A float array with its shape, in C order.
#[derive(Clone, Debug)]
pub struct Array {
    pub shape: Vec<usize>,
    pub values: Vec<f32>,
}

/// The longest header read: numpy writes under 200 bytes for the arrays read here.
const MAX_HEADER_BYTES: usize = 4096;
/// The deepest bracket nesting a header may have: its dict holds a shape tuple (depth 2).
const MAX_HEADER_NESTING: usize = 4;

/// Refuses a header too long or nested too deep before the header parser sees it (its work grows
/// quickly with nesting).
fn check_header(bytes: &[u8]) -> Result<()> {
    if bytes.len() < 10 || !bytes.starts_with(b"\x93NUMPY") {
        return Err(Error::Npy("not a .npy file (no \\x93NUMPY magic)".into()));
    }
    let (length, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        version => return Err(Error::Npy(format!("format version {version} is not 1, 2 or 3"))),
    };
    if length > MAX_HEADER_BYTES {
        return Err(Error::Npy(format!("header of {length} bytes, more than {MAX_HEADER_BYTES}")));
    }
    let header = bytes.get(start..start + length).ok_or_else(|| Error::Npy("header truncated".into()))?;
    let mut depth = 0usize;
    for &byte in header {
        match byte {
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_HEADER_NESTING {
                    return Err(Error::Npy(format!("header nests brackets more than {MAX_HEADER_NESTING} deep")));
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    // npyz multiplies the shape out unchecked (it panics on overflow in a debug build).
    let header = String::from_utf8_lossy(header);
    if let Some(shape) = header.split("'shape':").nth(1).and_then(|rest| rest.split(')').next()) {
        let sizes = shape.trim_start().trim_start_matches('(').split(',').map(str::trim).filter(|d| !d.is_empty());
        let total = sizes.map(|d| d.parse::<u64>().ok()).try_fold(1u64, |total, d| total.checked_mul(d?));
        if total.is_none() {
            return Err(Error::Npy(format!("shape ({shape}) is not a list of sizes whose product fits in 64 bits")));
        }
    }
    Ok(())
}

/// Reads an f32 or f64 array from `.npy` bytes.
pub fn read_array(bytes: &[u8]) -> Result<Array> {
    check_header(bytes)?;
    let file = NpyFile::new(bytes).map_err(|e| Error::Npy(format!("header: {e}")))?;
    let order = file.order();
    let shape: Vec<usize> = file.shape().iter().map(|&d| d as usize).collect();
    let type_name = match file.dtype() {
        npyz::DType::Plain(type_str) => type_str.to_string(),
        other => return Err(Error::Npy(format!("structured element type {}", other.descr()))),
    };
    let element_bytes = if type_name == "<f8" { 8 } else { 4 };
    // The shape sizes nothing until the file is known to hold it.
    let expected = shape
        .iter()
        .try_fold(1usize, |total, &d| total.checked_mul(d))
        .filter(|&n| n.checked_mul(element_bytes).is_some_and(|size| size <= bytes.len()))
        .ok_or_else(|| Error::Npy(format!("shape {shape:?} needs more data than the file's {} bytes (truncated?)", bytes.len())))?;
    let values: Vec<f32> = match type_name.as_str() {
        "<f4" => file.into_vec::<f32>(),
        "<f8" => file.into_vec::<f64>().map(|v| v.into_iter().map(|x| x as f32).collect()),
        other => return Err(Error::Npy(format!("element type {other} is not f32 or f64"))),
    }
    .map_err(|e| Error::Npy(format!("data (truncated?): {e}")))?;
    if values.len() != expected {
        return Err(Error::Npy(format!(
            "shape {shape:?} needs {expected} values, the file holds {}",
            values.len()
        )));
    }
    let values = match order {
        Order::C => values,
        // MATLAB's exports (UTD-MHAD's) are column-major.
        Order::Fortran => c_order(&shape, &values),
    };
    Ok(Array { shape, values })
}

/// A column-major array's values in row-major order.
fn c_order(shape: &[usize], column_major: &[f32]) -> Vec<f32> {
    let mut strides = vec![1; shape.len()];
    for axis in 1..shape.len() {
        strides[axis] = strides[axis - 1] * shape[axis - 1];
    }
    let mut index = vec![0; shape.len()];
    let mut values = Vec::with_capacity(column_major.len());
    for _ in 0..column_major.len() {
        values.push(column_major[index.iter().zip(&strides).map(|(i, s)| i * s).sum::<usize>()]);
        // The next row-major index: the last axis fastest.
        for axis in (0..shape.len()).rev() {
            index[axis] += 1;
            if index[axis] < shape[axis] {
                break;
            }
            index[axis] = 0;
        }
    }
    values
}

/// Reads a `(T, 22, 3)` joint array, HumanML3D's `new_joints` layout, at `fps`.
pub fn read_joints(bytes: &[u8], fps: f32) -> Result<JointSequence> {
    let array = read_array(bytes)?;
    if array.shape.len() != 3 || array.shape[1] != JOINT_COUNT || array.shape[2] != 3 {
        return Err(Error::Npy(format!("shape {:?} is not (T, 22, 3)", array.shape)));
    }
    JointSequence::from_flat(fps, &array.values)
}

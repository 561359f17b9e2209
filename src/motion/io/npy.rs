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

/// Reads an f32 or f64 array from `.npy` bytes.
pub fn read_array(bytes: &[u8]) -> Result<Array> {
    let file = NpyFile::new(bytes).map_err(|e| Error::Npy(format!("header: {e}")))?;
    if file.order() != Order::C {
        return Err(Error::Npy("Fortran-ordered arrays are not supported".into()));
    }
    let shape: Vec<usize> = file.shape().iter().map(|&d| d as usize).collect();
    let expected: usize = shape.iter().product();
    let type_name = match file.dtype() {
        npyz::DType::Plain(type_str) => type_str.to_string(),
        other => return Err(Error::Npy(format!("structured element type {}", other.descr()))),
    };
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
    Ok(Array { shape, values })
}

/// Reads a `(T, 22, 3)` joint array, HumanML3D's `new_joints` layout, at `fps`.
pub fn read_joints(bytes: &[u8], fps: f32) -> Result<JointSequence> {
    let array = read_array(bytes)?;
    if array.shape.len() != 3 || array.shape[1] != JOINT_COUNT || array.shape[2] != 3 {
        return Err(Error::Npy(format!("shape {:?} is not (T, 22, 3)", array.shape)));
    }
    JointSequence::from_flat(fps, &array.values)
}

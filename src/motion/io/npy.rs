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
    let order = file.order();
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

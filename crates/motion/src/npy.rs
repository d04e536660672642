//! Reading and writing `.npy` arrays of floats, with errors that name the file.

use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::{Path, PathBuf};

use npyz::{TypeChar, WriterBuilder};

/// Why an `.npy` file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum NpyError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The array holds something other than 32- or 64-bit floats.
    #[error("{path}: expected a float32 or float64 array, found dtype {dtype}")]
    DType {
        /// The file.
        path: PathBuf,
        /// The dtype found, as numpy spells it.
        dtype: String,
    },
    /// The array's shape is not the one the caller needs.
    #[error("{path}: expected shape {expected}, found {found:?}")]
    Shape {
        /// The file.
        path: PathBuf,
        /// The shape wanted, in words.
        expected: String,
        /// The shape found.
        found: Vec<u64>,
    },
}

/// A dense row-major float array read from an `.npy` file.
#[derive(Debug, Clone, PartialEq)]
pub struct FloatArray {
    /// The shape, outermost first.
    pub shape: Vec<u64>,
    /// The values in C (row-major) order.
    pub data: Vec<f32>,
}

/// Reads a float32 or float64 `.npy` array (float64 is narrowed to f32).
pub fn read_floats(path: &Path) -> Result<FloatArray, NpyError> {
    let io = |source| NpyError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = File::open(path).map_err(io)?;
    let npy = npyz::NpyFile::new(BufReader::new(file)).map_err(io)?;
    let shape = npy.shape().to_vec();
    if npy.order() != npyz::Order::C {
        return Err(NpyError::Shape {
            path: path.to_path_buf(),
            expected: "a C-ordered array".into(),
            found: shape,
        });
    }
    let dtype = npy.dtype();
    let type_str = match &dtype {
        npyz::DType::Plain(ts) => ts.clone(),
        other => {
            return Err(NpyError::DType {
                path: path.to_path_buf(),
                dtype: format!("{other:?}"),
            })
        }
    };
    let data = match (type_str.type_char(), type_str.size_field()) {
        (TypeChar::Float, 4) => npy.into_vec::<f32>().map_err(io)?,
        (TypeChar::Float, 8) => npy
            .into_vec::<f64>()
            .map_err(io)?
            .into_iter()
            .map(|v| v as f32)
            .collect(),
        _ => {
            return Err(NpyError::DType {
                path: path.to_path_buf(),
                dtype: type_str.to_string(),
            })
        }
    };
    Ok(FloatArray { shape, data })
}

/// Writes `data` as a little-endian float32 `.npy` array of the given shape.
pub fn write_f32(path: &Path, shape: &[u64], data: &[f32]) -> Result<(), NpyError> {
    let io = |source| NpyError::Io {
        path: path.to_path_buf(),
        source,
    };
    let expected: u64 = shape.iter().product();
    if expected != data.len() as u64 {
        return Err(NpyError::Shape {
            path: path.to_path_buf(),
            expected: format!("{} values for the data given", data.len()),
            found: shape.to_vec(),
        });
    }
    let file = File::create(path).map_err(io)?;
    let mut writer = npyz::WriteOptions::new()
        .default_dtype()
        .shape(shape)
        .writer(BufWriter::new(file))
        .begin_nd()
        .map_err(io)?;
    writer.extend(data.iter().copied()).map_err(io)?;
    writer.finish().map_err(io)
}

impl FloatArray {
    /// Checks that the array is 2-D with `cols` columns and returns its row count.
    pub fn expect_rows_of(&self, cols: u64, path: &Path) -> Result<usize, NpyError> {
        match self.shape.as_slice() {
            [rows, c] if *c == cols => Ok(*rows as usize),
            _ => Err(NpyError::Shape {
                path: path.to_path_buf(),
                expected: format!("(T, {cols})"),
                found: self.shape.clone(),
            }),
        }
    }
}

//! Streaming safetensors I/O for f32 matrices and vectors.
//!
//! The format (<https://github.com/huggingface/safetensors>): an 8-byte little-endian
//! header length `N`, `N` bytes of JSON (padded with spaces to a multiple of 8) mapping
//! each tensor name to `{dtype, shape, data_offsets}` plus an optional `__metadata__`
//! string map, then the tensor bytes, little-endian, **row-major** (C order).
//!
//! The header is built and parsed with the `safetensors` crate's own `Metadata` type; the
//! tensor bytes are streamed (matrices are column-major in memory, so they are transposed
//! block by block on the way), so a multi-GB model is never held twice.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use btf_core::Limits;
use ndarray::{Array1, Array2, ArrayView1, ArrayView2, ShapeBuilder};
use safetensors::Dtype;
use safetensors::tensor::{Metadata, TensorInfo};

use crate::{Error, Result};

/// A tensor to write.
pub(crate) enum Tensor<'a> {
    /// Written row-major with shape `[rows, cols]`.
    Matrix(ArrayView2<'a, f32>),
    /// Shape `[len]`.
    Vector(ArrayView1<'a, f32>),
}

impl Tensor<'_> {
    fn shape(&self) -> Vec<usize> {
        match self {
            Tensor::Matrix(m) => vec![m.nrows(), m.ncols()],
            Tensor::Vector(v) => vec![v.len()],
        }
    }
}

/// Largest header accepted when reading (the crate's own limit is 100 MB).
const MAX_HEADER: u64 = 100 << 20;

/// Rows transposed per block when writing a column-major matrix row-major.
const ROW_BLOCK: usize = 64;

/// Writes `tensors` (sorted by name in the file) and `metadata` to `path` atomically.
///
/// The header's keys are written in sorted order (metadata keys too), so the same tensors
/// and metadata always give the same bytes.
pub(crate) fn write(
    path: &Path,
    tensors: Vec<(String, Tensor<'_>)>,
    metadata: BTreeMap<String, String>,
) -> Result<()> {
    let mut tensors = tensors;
    tensors.sort_by(|a, b| a.0.cmp(&b.0));
    let mut infos = Vec::with_capacity(tensors.len());
    let mut offset = 0usize;
    for (name, t) in &tensors {
        let shape = t.shape();
        let bytes = shape.iter().product::<usize>() * 4;
        infos.push((
            name.clone(),
            TensorInfo { dtype: Dtype::F32, shape, data_offsets: (offset, offset + bytes) },
        ));
        offset += bytes;
    }
    // The crate's own type checks the header; its serialisation iterates a HashMap, so the
    // bytes are made here from ordered maps.
    Metadata::new(Some(metadata.clone().into_iter().collect()), infos.clone())
        .map_err(|e| file_error(path, format!("safetensors header: {e}")))?;
    let header_error = |e: serde_json::Error| file_error(path, format!("safetensors header: {e}"));
    let mut ordered = BTreeMap::new();
    ordered
        .insert("__metadata__".to_string(), serde_json::to_value(&metadata).map_err(header_error)?);
    for (name, info) in infos {
        ordered.insert(name, serde_json::to_value(&info).map_err(header_error)?);
    }
    let mut header = serde_json::to_vec(&ordered).map_err(header_error)?;
    header.resize(header.len().next_multiple_of(8), b' ');
    btf_core::write_atomic_with(path, |w| {
        w.write_all(&(header.len() as u64).to_le_bytes())?;
        w.write_all(&header)?;
        let mut buf: Vec<u8> = Vec::new();
        for (_, t) in &tensors {
            match t {
                Tensor::Vector(v) => {
                    buf.clear();
                    buf.extend(v.iter().flat_map(|x| x.to_le_bytes()));
                    w.write_all(&buf)?;
                }
                Tensor::Matrix(m) => {
                    let (rows, cols) = m.dim();
                    let mut start = 0;
                    while start < rows {
                        let end = (start + ROW_BLOCK).min(rows);
                        buf.clear();
                        buf.resize((end - start) * cols * 4, 0);
                        for (j, col) in m.columns().into_iter().enumerate() {
                            for i in start..end {
                                let at = ((i - start) * cols + j) * 4;
                                buf[at..at + 4].copy_from_slice(&col[i].to_le_bytes());
                            }
                        }
                        w.write_all(&buf)?;
                        start = end;
                    }
                }
            }
        }
        Ok(())
    })?;
    Ok(())
}

/// A safetensors file whose header has been read; tensors are read on request.
pub(crate) struct TensorFile {
    path: PathBuf,
    reader: BufReader<File>,
    header: Metadata,
    data_start: u64,
}

impl TensorFile {
    /// Opens `path` and parses and validates its header (offsets contiguous, sizes matching
    /// shapes, the file exactly as long as the header says).
    pub(crate) fn open(path: &Path) -> Result<Self> {
        let io = |e| Error::Io(btf_core::Error::io(path, e));
        let file = btf_core::open_input(path)?;
        let file_len = file.metadata().map_err(io)?.len();
        let mut reader = BufReader::with_capacity(1 << 20, file);
        let mut len = [0u8; 8];
        reader.read_exact(&mut len).map_err(|_| {
            file_error(path, "shorter than the 8-byte safetensors header length".into())
        })?;
        let n = u64::from_le_bytes(len);
        if n > MAX_HEADER || n.saturating_add(8) > file_len {
            return Err(file_error(
                path,
                format!("safetensors header length {n} is impossible for a {file_len}-byte file"),
            ));
        }
        let mut header = vec![0u8; n as usize];
        reader.read_exact(&mut header).map_err(io)?;
        let header: Metadata = serde_json::from_slice(&header)
            .map_err(|e| file_error(path, format!("invalid safetensors header at byte 8: {e}")))?;
        let data_start = 8 + n;
        let data_len = header.data_len() as u64;
        if data_start + data_len != file_len {
            return Err(file_error(
                path,
                format!(
                    "the header describes {data_len} data bytes, the file holds {}",
                    file_len - data_start
                ),
            ));
        }
        Ok(TensorFile { path: path.to_path_buf(), reader, header, data_start })
    }

    /// The `__metadata__` map (empty if absent).
    pub(crate) fn metadata(&self) -> HashMap<String, String> {
        self.header.metadata().clone().unwrap_or_default()
    }

    /// The shape of a tensor, if present.
    pub(crate) fn shape(&self, name: &str) -> Option<&[usize]> {
        self.header.info(name).map(|i| i.shape.as_slice())
    }

    /// Names of all tensors.
    pub(crate) fn names(&self) -> Vec<String> {
        self.header.offset_keys()
    }

    fn info(&self, name: &str, shape: &[usize]) -> Result<TensorInfo> {
        let info = self
            .header
            .info(name)
            .ok_or_else(|| file_error(&self.path, format!("tensor `{name}` is missing")))?;
        if info.dtype != Dtype::F32 {
            return Err(file_error(
                &self.path,
                format!("tensor `{name}` is {:?}, expected F32", info.dtype),
            ));
        }
        if info.shape != shape {
            return Err(file_error(
                &self.path,
                format!("tensor `{name}` has shape {:?}, the metadata say {shape:?}", info.shape),
            ));
        }
        Limits::default().check(
            &format!("{}: tensor `{name}`", self.path.display()),
            shape.iter().map(|&s| s as u128).product(),
            4,
        )?;
        Ok(info.clone())
    }

    fn seek(&mut self, info: &TensorInfo) -> Result<()> {
        self.reader
            .seek(SeekFrom::Start(self.data_start + info.data_offsets.0 as u64))
            .map_err(|e| Error::Io(btf_core::Error::io(&self.path, e)))?;
        Ok(())
    }

    /// Reads the row-major F32 tensor `name` of shape `[rows, cols]` into a column-major
    /// matrix.
    pub(crate) fn read_matrix(
        &mut self,
        name: &str,
        rows: usize,
        cols: usize,
    ) -> Result<Array2<f32>> {
        let info = self.info(name, &[rows, cols])?;
        self.seek(&info)?;
        let mut out = Array2::<f32>::zeros((rows, cols).f());
        let mut buf = vec![0u8; ROW_BLOCK * cols * 4];
        let mut start = 0;
        while start < rows {
            let end = (start + ROW_BLOCK).min(rows);
            let bytes = &mut buf[..(end - start) * cols * 4];
            self.reader
                .read_exact(bytes)
                .map_err(|e| Error::Io(btf_core::Error::io(&self.path, e)))?;
            for (j, mut col) in out.columns_mut().into_iter().enumerate() {
                for i in start..end {
                    let at = ((i - start) * cols + j) * 4;
                    col[i] = f32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
                }
            }
            start = end;
        }
        Ok(out)
    }

    /// Reads the F32 vector `name` of length `len`.
    pub(crate) fn read_vector(&mut self, name: &str, len: usize) -> Result<Array1<f32>> {
        let info = self.info(name, &[len])?;
        self.seek(&info)?;
        let mut bytes = vec![0u8; len * 4];
        self.reader
            .read_exact(&mut bytes)
            .map_err(|e| Error::Io(btf_core::Error::io(&self.path, e)))?;
        Ok(bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
            .collect())
    }
}

pub(crate) fn file_error(path: &Path, what: String) -> Error {
    Error::File { path: path.to_path_buf(), what }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    /// The byte layout against the safetensors spec, by hand: length, JSON, padding,
    /// row-major little-endian data, tensors sorted by name.
    #[test]
    fn byte_layout_follows_the_spec() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.safetensors");
        let m = array![[1.0f32, 2.0, 3.0], [4.0, 5.0, 6.0]];
        let mut cm = Array2::<f32>::zeros((2, 3).f());
        cm.assign(&m);
        let v = array![7.0f32, 8.0];
        let meta = BTreeMap::from([("k".to_string(), "{\"a\":1}".to_string())]);
        write(
            &path,
            vec![
                ("z.vec".into(), Tensor::Vector(v.view())),
                ("a.mat".into(), Tensor::Matrix(cm.view())),
            ],
            meta,
        )
        .unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        assert_eq!(n % 8, 0, "header padded to 8 bytes");
        let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
        assert_eq!(
            header["a.mat"],
            serde_json::json!({"dtype": "F32", "shape": [2, 3], "data_offsets": [0, 24]})
        );
        assert_eq!(
            header["z.vec"],
            serde_json::json!({"dtype": "F32", "shape": [2], "data_offsets": [24, 32]})
        );
        assert_eq!(header["__metadata__"], serde_json::json!({"k": "{\"a\":1}"}));
        let data: Vec<f32> = bytes[8 + n..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(data, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0], "row-major, little-endian");
        // The crate's own reader agrees.
        let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
        assert_eq!(st.tensor("a.mat").unwrap().shape(), &[2, 3]);
        // And ours round-trips.
        let mut f = TensorFile::open(&path).unwrap();
        assert_eq!(f.read_matrix("a.mat", 2, 3).unwrap(), cm);
        assert_eq!(f.read_vector("z.vec", 2).unwrap(), v);
        assert!(f.read_matrix("a.mat", 3, 2).is_err(), "shape checked");
        assert!(f.read_vector("nope", 2).is_err());
        assert_eq!(f.metadata()["k"], "{\"a\":1}");
    }

    /// The same tensors and metadata give the same bytes: header keys are sorted (a
    /// HashMap's iteration order differs between two maps of one process).
    #[test]
    fn equal_inputs_give_equal_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let m = Array2::from_shape_fn((3, 2).f(), |(i, j)| (i + 10 * j) as f32);
        let meta: BTreeMap<String, String> =
            (0..32).map(|i| (format!("key{i:02}"), format!("value {i}"))).collect();
        let bytes: Vec<Vec<u8>> = (0..2)
            .map(|i| {
                let path = dir.path().join(format!("{i}.safetensors"));
                write(&path, vec![("m".into(), Tensor::Matrix(m.view()))], meta.clone()).unwrap();
                std::fs::read(&path).unwrap()
            })
            .collect();
        assert_eq!(bytes[0], bytes[1]);
        let n = u64::from_le_bytes(bytes[0][..8].try_into().unwrap()) as usize;
        let header = std::str::from_utf8(&bytes[0][8..8 + n]).unwrap();
        let positions: Vec<usize> =
            meta.keys().map(|k| header.find(&format!("\"{k}\"")).unwrap()).collect();
        assert!(positions.windows(2).all(|w| w[0] < w[1]), "metadata keys sorted: {header}");
    }

    #[test]
    fn large_matrix_crosses_row_blocks() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.safetensors");
        let m = Array2::from_shape_fn((ROW_BLOCK * 2 + 5, 7).f(), |(i, j)| (i * 7 + j) as f32);
        write(&path, vec![("m".into(), Tensor::Matrix(m.view()))], BTreeMap::new()).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        let data: Vec<f32> = bytes[8 + n..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert!(data.iter().enumerate().all(|(i, &x)| x == i as f32), "row-major order");
        assert_eq!(
            TensorFile::open(&path).unwrap().read_matrix("m", ROW_BLOCK * 2 + 5, 7).unwrap(),
            m
        );
    }

    #[test]
    fn hostile_headers_fail_cleanly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.safetensors");
        for bytes in [
            vec![1u8, 2, 3],
            u64::MAX.to_le_bytes().to_vec(),
            [&16u64.to_le_bytes()[..], b"{\"x\":1}         "].concat(),
            [&8u64.to_le_bytes()[..], b"{}      ", &[0u8; 4]].concat(),
            [
                &64u64.to_le_bytes()[..],
                b"{\"m\":{\"dtype\":\"F32\",\"shape\":[1000,1000],\"data_offsets\":[0,4000000]}}",
            ]
            .concat(),
        ] {
            std::fs::write(&path, &bytes).unwrap();
            assert!(TensorFile::open(&path).is_err(), "{bytes:?}");
        }
    }
}

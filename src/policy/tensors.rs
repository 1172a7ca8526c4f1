//! Reading and writing the tensors of policy files and checkpoints (safetensors, PyTorch
//! layout: weights `[out, in]` row-major, so `safetensors.torch.load_file` reads them) and
//! their one JSON metadata entry.

use std::collections::HashMap;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::error::Error;
use crate::nn::mlp::Linear;
use crate::nn::{Activation, Mlp};

/// The safetensors metadata key holding the file's JSON header.
pub const META_KEY: &str = "rhyloc";

/// Column-major (out × in) → row-major [out, in].
pub fn to_row_major(l: &Linear<f32>) -> Vec<f32> {
    let mut out = vec![0.0; l.w.len()];
    for r in 0..l.n_out {
        for c in 0..l.n_in {
            out[r * l.n_in + c] = l.w[c * l.n_out + r];
        }
    }
    out
}

fn from_row_major(data: &[f32], n_out: usize, n_in: usize) -> Vec<f32> {
    let mut w = vec![0.0; data.len()];
    for r in 0..n_out {
        for c in 0..n_in {
            w[c * n_out + r] = data[r * n_in + c];
        }
    }
    w
}

/// Tensors to write, in order.
#[derive(Default)]
pub struct TensorWriter {
    names: Vec<String>,
    dtypes: Vec<Dtype>,
    shapes: Vec<Vec<usize>>,
    bytes: Vec<Vec<u8>>,
}

impl TensorWriter {
    fn push(&mut self, name: String, dtype: Dtype, shape: Vec<usize>, bytes: Vec<u8>) {
        self.names.push(name);
        self.dtypes.push(dtype);
        self.shapes.push(shape);
        self.bytes.push(bytes);
    }

    pub fn f32s(&mut self, name: impl Into<String>, shape: Vec<usize>, v: &[f32]) {
        let bytes = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.push(name.into(), Dtype::F32, shape, bytes);
    }

    pub fn f64s(&mut self, name: impl Into<String>, shape: Vec<usize>, v: &[f64]) {
        let bytes = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.push(name.into(), Dtype::F64, shape, bytes);
    }

    /// `PREFIX.K.weight` [out, in] and `PREFIX.K.bias` [out] for each layer K.
    pub fn mlp(&mut self, prefix: &str, m: &Mlp<f32>) {
        for (k, l) in m.layers.iter().enumerate() {
            self.f32s(
                format!("{prefix}.{k}.weight"),
                vec![l.n_out, l.n_in],
                &to_row_major(l),
            );
            self.f32s(format!("{prefix}.{k}.bias"), vec![l.n_out], &l.b);
        }
    }

    /// The file's bytes, with `header` as its one metadata entry (safetensors keeps
    /// metadata in a hash map, so several entries would be written in a random order and
    /// files would not be byte-identical).
    pub fn serialize(self, header: &impl serde::Serialize) -> Result<Vec<u8>, Error> {
        let views: Vec<(String, TensorView)> = (0..self.names.len())
            .map(|i| {
                let v = TensorView::new(self.dtypes[i], self.shapes[i].clone(), &self.bytes[i])
                    .expect("shapes match the data");
                (self.names[i].clone(), v)
            })
            .collect();
        let mut meta = HashMap::new();
        meta.insert(
            META_KEY.into(),
            serde_json::to_string(header).expect("serialisable header"),
        );
        safetensors::serialize(views, Some(meta))
            .map_err(|e| Error::invalid("safetensors", e.to_string()))
    }
}

/// A parsed file: its tensors and its JSON header.
pub struct TensorReader<'a> {
    st: SafeTensors<'a>,
    pub file: String,
    /// The header as JSON.
    pub header: serde_json::Value,
    /// What the shapes follow from, for messages ("mode rhy_inc with hidden [256, 256]").
    pub described_as: String,
}

impl<'a> TensorReader<'a> {
    /// Parses `bytes` (named `file` in messages) as a safetensors file with a rhyloc header.
    pub fn parse(bytes: &'a [u8], file: &str) -> Result<TensorReader<'a>, Error> {
        let bad = |msg: String| Error::Config {
            file: file.into(),
            msg,
        };
        let st = SafeTensors::deserialize(bytes)
            .map_err(|e| bad(format!("not a safetensors file: {e}")))?;
        let (_, meta) =
            SafeTensors::read_metadata(bytes).map_err(|e| bad(format!("bad header: {e}")))?;
        let meta = meta.metadata().clone().unwrap_or_default();
        let json = meta.get(META_KEY).ok_or_else(|| {
            bad(format!(
                "metadata '{META_KEY}' missing: not a rhyloc policy or checkpoint"
            ))
        })?;
        let header = serde_json::from_str(json)
            .map_err(|e| bad(format!("metadata '{META_KEY}' is not JSON: {e}")))?;
        Ok(TensorReader {
            st,
            file: file.into(),
            header,
            described_as: String::new(),
        })
    }

    /// The header's `format` string ("" if absent).
    pub fn format(&self) -> &str {
        self.header["format"].as_str().unwrap_or("")
    }

    /// An error naming this file.
    pub fn error(&self, msg: impl Into<String>) -> Error {
        Error::Config {
            file: self.file.clone(),
            msg: msg.into(),
        }
    }

    /// Deserialises the header (or the part of it at `pointer`, a JSON pointer like
    /// "/policy") as `T`.
    pub fn header_as<T: serde::de::DeserializeOwned>(&self, pointer: &str) -> Result<T, Error> {
        let v = self
            .header
            .pointer(pointer)
            .ok_or_else(|| self.error(format!("metadata '{META_KEY}' has no '{pointer}'")))?;
        serde_json::from_value(v.clone())
            .map_err(|e| self.error(format!("metadata '{META_KEY}{pointer}': {e}")))
    }

    fn raw(&self, name: &str, shape: &[usize], dtype: Dtype) -> Result<&'a [u8], Error> {
        let t = self
            .st
            .tensor(name)
            .map_err(|_| self.error(format!("tensor '{name}' missing")))?;
        if t.shape() != shape || t.dtype() != dtype {
            return Err(self.error(format!(
                "tensor '{name}' is {:?} {:?}, expected {dtype:?} {shape:?} for {}",
                t.dtype(),
                t.shape(),
                self.described_as
            )));
        }
        Ok(t.data())
    }

    pub fn f32s(&self, name: &str, shape: &[usize]) -> Result<Vec<f32>, Error> {
        Ok(self
            .raw(name, shape, Dtype::F32)?
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
            .collect())
    }

    pub fn f64s(&self, name: &str, shape: &[usize]) -> Result<Vec<f64>, Error> {
        Ok(self
            .raw(name, shape, Dtype::F64)?
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect())
    }

    /// The MLP `prefix` with layer sizes `sizes` (input first).
    pub fn mlp(
        &self,
        prefix: &str,
        sizes: &[usize],
        activation: Activation,
    ) -> Result<Mlp<f32>, Error> {
        let layers = sizes
            .windows(2)
            .enumerate()
            .map(|(k, s)| {
                let (n_in, n_out) = (s[0], s[1]);
                let w = self.f32s(&format!("{prefix}.{k}.weight"), &[n_out, n_in])?;
                let b = self.f32s(&format!("{prefix}.{k}.bias"), &[n_out])?;
                Ok(Linear {
                    n_in,
                    n_out,
                    w: from_row_major(&w, n_out, n_in),
                    b,
                })
            })
            .collect::<Result<Vec<_>, Error>>()?;
        Ok(Mlp { layers, activation })
    }
}

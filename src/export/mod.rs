//! `rhyloc export`: a trained policy for other runtimes.
//!
//! - [`onnx_proto`]: the ONNX protobuf messages (prost)
//! - [`onnx`]: the actor (with its normaliser) as an ONNX graph, and parity vectors

pub mod onnx;
pub mod onnx_proto;

use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::files::write_atomic;
use crate::policy::Policy;

/// Parity vectors written beside the model.
pub const PARITY_VECTORS: usize = 8;
/// Seed of the parity observations (fixed, so an export is reproducible byte for byte).
pub const PARITY_SEED: u64 = 0x0bb5;

/// What `export_onnx` wrote.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ExportSummary {
    pub onnx: PathBuf,
    pub parity: PathBuf,
    pub mode: String,
    pub obs_dim: usize,
    pub act_dim: usize,
    pub opset: i64,
    pub bytes: usize,
}

/// `OUT.onnx` → `OUT.onnx.json`.
pub fn parity_path(onnx: &Path) -> PathBuf {
    let mut s = onnx.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// Reads the policy file or checkpoint at `path` and exports it ([`export_onnx`]); nothing
/// is written if it is refused.
pub fn export_onnx_file(path: &Path, onnx: &Path) -> Result<ExportSummary, Error> {
    export_onnx(&Policy::load(path)?, onnx)
}

/// Writes `policy`'s actor to `onnx` and the parity vectors to `onnx` + `.json`, each
/// atomically.
pub fn export_onnx(policy: &Policy, onnx: &Path) -> Result<ExportSummary, Error> {
    let bytes = onnx::actor_onnx_bytes(policy);
    let parity = onnx::parity_vectors(policy, PARITY_VECTORS, PARITY_SEED);
    let json =
        serde_json::to_vec(&parity).map_err(|e| Error::invalid("parity vectors", e.to_string()))?;
    let parity_file = parity_path(onnx);
    write_atomic(onnx, &bytes)?;
    write_atomic(&parity_file, &json)?;
    Ok(ExportSummary {
        onnx: onnx.to_path_buf(),
        parity: parity_file,
        mode: policy.spec.mode().name().into(),
        obs_dim: policy.obs_dim(),
        act_dim: policy.act_dim(),
        opset: onnx::OPSET,
        bytes: bytes.len(),
    })
}

impl crate::report::Report for ExportSummary {
    fn text(&self) -> String {
        format!(
            "wrote {} ({} bytes, opset {}, {} mode: obs [batch, {}] -> action [batch, {}]) and parity vectors {}",
            self.onnx.display(),
            self.bytes,
            self.opset,
            self.mode,
            self.obs_dim,
            self.act_dim,
            self.parity.display()
        )
    }
}

//! `rhyloc export`: a policy as ONNX (with parity vectors and its runtime contract as
//! metadata), or a checkpoint's policy as a policy file.

use std::path::PathBuf;

use rhyloc::policy::Policy;
use rhyloc::{Error, report};

#[derive(clap::Args)]
pub struct Args {
    /// A policy file or a checkpoint written by `rhyloc train`
    #[arg(long)]
    pub policy: PathBuf,
    /// Where to write the ONNX model
    #[arg(long, required_unless_present = "policy_file")]
    pub onnx: Option<PathBuf>,
    /// Where to write the policy as a policy file (normaliser, actor, runtime contract)
    #[arg(long)]
    pub policy_file: Option<PathBuf>,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> Result<(), Error> {
    let Args {
        policy,
        onnx,
        policy_file,
        json,
    } = args;
    let policy = Policy::load(&policy)?;
    if let Some(path) = &policy_file {
        policy.save(path)?;
        if !json {
            println!("wrote policy file {}", path.display());
        }
    }
    let Some(onnx) = onnx else {
        if json {
            println!("{}", serde_json::json!({ "policy_file": policy_file }));
        }
        return Ok(());
    };
    report::print(&rhyloc::export::export_onnx(&policy, &onnx)?, json);
    Ok(())
}

//! Our neural-network code: an MLP with hand-written backpropagation on faer matrices,
//! Adam, a diagonal Gaussian policy head and a running observation normaliser.

pub mod adam;
pub mod gaussian;
pub mod mlp;
pub mod normalizer;
pub mod scalar;

pub use adam::Adam;
pub use gaussian::GaussianHead;
pub use mlp::{Activation, Mlp, MlpCache, MlpGrad};
pub use normalizer::Normalizer;
pub use scalar::{Scalar, ScalarElu, exp_f32, global_norm};

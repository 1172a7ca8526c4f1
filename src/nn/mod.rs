//! Our neural-network code: an MLP with hand-written backpropagation on faer matrices,
//! Adam, a diagonal Gaussian policy head and a running observation normaliser.

pub mod adam;
pub mod gaussian;
pub mod mlp;
pub mod normalizer;

pub use adam::Adam;
pub use gaussian::GaussianHead;
pub use mlp::{Activation, Mlp, MlpCache, MlpGrad};
pub use normalizer::Normalizer;

/// The float types the networks run in: f32 for training and inference, f64 for the
/// finite-difference gradient checks.
pub trait Scalar:
    faer::traits::ComplexField
    + faer::traits::RealField
    + num_traits::Float
    + num_traits::FromPrimitive
    + std::iter::Sum
    + std::fmt::Debug
    + Send
    + Sync
    + 'static
{
}

impl Scalar for f32 {}
impl Scalar for f64 {}

/// Euclidean norm over several buffers.
pub fn global_norm<T: Scalar>(bufs: &[&[T]]) -> T {
    bufs.iter()
        .flat_map(|b| b.iter())
        .map(|&v| v * v)
        .sum::<T>()
        .sqrt()
}

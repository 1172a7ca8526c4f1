//! The float types the networks run in and their hot elementwise kernels (ELU, a
//! matrix–vector product, a branch-free exponential).

/// The float types the networks run in: f32 for training and inference, f64 for the
/// finite-difference gradient checks.
pub trait Scalar:
    ScalarElu
    + faer::traits::ComplexField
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

/// ELU over a slice, y = x for x > 0 and eˣ − 1 otherwise: the hot elementwise loop of
/// training, so f32 gets a branch-free exponential the compiler vectorises (libm's expm1f
/// was a third of a PPO update's time).
pub trait ScalarElu: Sized {
    fn elu_slice(x: &[Self], y: &mut [Self]);
    /// d ← d·ELU'(x), with ELU'(x) = 1 for x > 0 and y + 1 otherwise.
    fn elu_backward_slice(x: &[Self], y: &[Self], d: &mut [Self]);
    /// y += W x for one sample, W column-major (y.len() × x.len()): inference's hot loop,
    /// where a general matrix product's set-up costs more than the arithmetic.
    fn gemv_acc(w: &[Self], x: &[Self], y: &mut [Self]);
}

/// y += W x, eight columns at a time so that each y element is loaded and stored once per
/// eight columns instead of once per column.
#[inline(always)]
fn gemv_loop<T: Copy + std::ops::Mul<Output = T> + std::ops::Add<Output = T>>(
    w: &[T],
    x: &[T],
    y: &mut [T],
) {
    let n = y.len();
    let blocks = x.len() / 8;
    for b in 0..blocks {
        let j = 8 * b;
        let c = |k: usize| &w[(j + k) * n..(j + k + 1) * n];
        let (c0, c1, c2, c3, c4, c5, c6, c7) = (c(0), c(1), c(2), c(3), c(4), c(5), c(6), c(7));
        let xs = &x[j..j + 8];
        for i in 0..n {
            y[i] = y[i]
                + (c0[i] * xs[0] + c1[i] * xs[1])
                + (c2[i] * xs[2] + c3[i] * xs[3])
                + (c4[i] * xs[4] + c5[i] * xs[5])
                + (c6[i] * xs[6] + c7[i] * xs[7]);
        }
    }
    for j in 8 * blocks..x.len() {
        let col = &w[j * n..(j + 1) * n];
        for i in 0..n {
            y[i] = y[i] + col[i] * x[j];
        }
    }
}

impl ScalarElu for f64 {
    fn elu_slice(x: &[f64], y: &mut [f64]) {
        for (y, &x) in y.iter_mut().zip(x) {
            *y = if x > 0.0 { x } else { x.exp_m1() };
        }
    }
    fn elu_backward_slice(x: &[f64], y: &[f64], d: &mut [f64]) {
        for ((d, &x), &y) in d.iter_mut().zip(x).zip(y) {
            *d *= if x > 0.0 { 1.0 } else { y + 1.0 };
        }
    }
    fn gemv_acc(w: &[f64], x: &[f64], y: &mut [f64]) {
        gemv_loop(w, x, y)
    }
}

/// The f32 kernels as pulp operations: `with_simd` is compiled once per instruction set
/// (`#[target_feature]`), and the plain loops inside are vectorised for each.
struct EluOp<'a>(&'a [f32], &'a mut [f32]);
struct EluBackOp<'a>(&'a [f32], &'a [f32], &'a mut [f32]);
struct GemvOp<'a>(&'a [f32], &'a [f32], &'a mut [f32]);

impl pulp::WithSimd for EluOp<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        for (y, &x) in self.1.iter_mut().zip(self.0) {
            let e = exp_f32(x.min(0.0)) - 1.0;
            *y = if x > 0.0 { x } else { e };
        }
    }
}

impl pulp::WithSimd for EluBackOp<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        for ((d, &x), &y) in self.2.iter_mut().zip(self.0).zip(self.1) {
            *d *= if x > 0.0 { 1.0 } else { y + 1.0 };
        }
    }
}

impl pulp::WithSimd for GemvOp<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        gemv_loop(self.0, self.1, self.2)
    }
}

impl ScalarElu for f32 {
    fn elu_slice(x: &[f32], y: &mut [f32]) {
        pulp::Arch::new().dispatch(EluOp(x, y))
    }
    fn elu_backward_slice(x: &[f32], y: &[f32], d: &mut [f32]) {
        pulp::Arch::new().dispatch(EluBackOp(x, y, d))
    }
    fn gemv_acc(w: &[f32], x: &[f32], y: &mut [f32]) {
        pulp::Arch::new().dispatch(GemvOp(w, x, y))
    }
}

/// eˣ for f32 within ~2 ulp on [−87, 88]: x = n ln 2 + r, |r| ≤ ln 2 / 2, a degree-6
/// Taylor polynomial for eʳ, 2ⁿ from the exponent bits. Branch-free, so loops vectorise.
#[inline(always)]
pub fn exp_f32(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_145_75;
    const LN2_LO: f32 = 1.428_606_8e-6;
    // 1.5·2²³: adding and subtracting it rounds to the nearest integer.
    const ROUND: f32 = 12_582_912.0;
    #[allow(clippy::manual_clamp)] // max/min lower to vector max/min instructions
    let x = x.max(-87.0).min(88.0);
    // t holds round(x·log2 e) in its low mantissa bits; n is the same as a float.
    let t = x * LOG2E + ROUND;
    let n = t - ROUND;
    let r = x - n * LN2_HI - n * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    // Integer n without a (scalarised, saturating) float→int cast.
    let n_int = t.to_bits().wrapping_sub(ROUND.to_bits());
    let scale = f32::from_bits(n_int.wrapping_add(127) << 23);
    p * scale
}

/// Euclidean norm over several buffers.
pub fn global_norm<T: Scalar>(bufs: &[&[T]]) -> T {
    bufs.iter()
        .flat_map(|b| b.iter())
        .map(|&v| v * v)
        .sum::<T>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_and_elu_are_accurate() {
        let mut worst_rel = 0.0f64;
        let mut x = -87.0f32;
        while x < 88.0 {
            let want = (x as f64).exp();
            worst_rel = worst_rel.max(((exp_f32(x) as f64) - want).abs() / want);
            x += 0.0137;
        }
        assert!(worst_rel < 3e-7, "exp: worst relative error {worst_rel}");
        let xs: Vec<f32> = (0..20001).map(|k| -20.0 + k as f32 * 0.002).collect();
        let mut ys = vec![0.0f32; xs.len()];
        f32::elu_slice(&xs, &mut ys);
        for (x, y) in xs.iter().zip(&ys) {
            let want = if *x > 0.0 {
                *x as f64
            } else {
                (*x as f64).exp_m1()
            };
            assert!(
                (*y as f64 - want).abs() < 2e-7,
                "elu({x}) = {y}, want {want}"
            );
        }
    }
}

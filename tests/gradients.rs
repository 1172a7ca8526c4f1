#![allow(clippy::needless_range_loop)] // parameter-indexed finite differences
//! Backpropagation against central finite differences, in f64.

use faer::Par;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rhyloc::nn::{Activation, GaussianHead, Mlp, MlpCache};

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / (a.abs() + b.abs()).max(1e-8)
}

/// L(θ, x) = Σ c ⊙ mlp(x) for fixed random c, so dL/d(out) = c.
fn loss(m: &Mlp<f64>, x: &[f64], batch: usize, c: &[f64]) -> f64 {
    let mut cache = MlpCache::default();
    m.forward(x, batch, &mut cache, Par::Seq);
    cache.out.iter().zip(c).map(|(o, c)| o * c).sum()
}

#[test]
fn mlp_gradients_match_finite_differences() {
    for act in [Activation::Elu, Activation::Tanh] {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut m = Mlp::<f64>::new(&[5, 7, 6, 3], act, &mut rng);
        let batch = 4;
        let x: Vec<f64> = (0..5 * batch)
            .map(|_| rng.random_range(-2.0..2.0))
            .collect();
        let c: Vec<f64> = (0..3 * batch)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let mut cache = MlpCache::default();
        m.forward(&x, batch, &mut cache, Par::Seq);
        let mut grad = m.zero_grad();
        let mut dx = Vec::new();
        m.backward(&mut cache, &c, &mut grad, Some(&mut dx), Par::Seq);
        let h = 1e-6;
        let analytic: Vec<Vec<f64>> = grad.bufs().iter().map(|b| b.to_vec()).collect();
        let mut worst = 0.0f64;
        for (k, g) in analytic.iter().enumerate() {
            for i in 0..g.len() {
                let orig = m.params()[k][i];
                m.params_mut()[k][i] = orig + h;
                let up = loss(&m, &x, batch, &c);
                m.params_mut()[k][i] = orig - h;
                let down = loss(&m, &x, batch, &c);
                m.params_mut()[k][i] = orig;
                worst = worst.max(rel_err(g[i], (up - down) / (2.0 * h)));
            }
        }
        for i in 0..x.len() {
            let mut xp = x.clone();
            xp[i] += h;
            let up = loss(&m, &xp, batch, &c);
            xp[i] -= 2.0 * h;
            let down = loss(&m, &xp, batch, &c);
            worst = worst.max(rel_err(dx[i], (up - down) / (2.0 * h)));
        }
        assert!(worst < 1e-6, "{act:?}: worst relative error {worst}");
    }
}

#[test]
fn backward_accumulates_over_calls() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let m = Mlp::<f64>::new(&[3, 4, 2], Activation::Elu, &mut rng);
    let x = [0.1, -0.4, 0.9];
    let d = [1.0, -1.0];
    let mut cache = MlpCache::default();
    let mut once = m.zero_grad();
    m.forward(&x, 1, &mut cache, Par::Seq);
    m.backward(&mut cache, &d, &mut once, None, Par::Seq);
    let mut twice = m.zero_grad();
    for _ in 0..2 {
        m.forward(&x, 1, &mut cache, Par::Seq);
        m.backward(&mut cache, &d, &mut twice, None, Par::Seq);
    }
    for (a, b) in once.bufs().iter().zip(twice.bufs()) {
        for (u, v) in a.iter().zip(b) {
            assert!((2.0 * u - v).abs() < 1e-12);
        }
    }
}

#[test]
fn gaussian_log_prob_gradients_match_finite_differences() {
    let mut g = GaussianHead::<f64>::new(4, 0.7);
    g.log_std = vec![-0.3, 0.2, 0.0, -1.1];
    let mean = [0.1, -0.5, 2.0, 0.3];
    let a = [0.4, -0.2, 1.0, 0.35];
    let mut dm = [0.0; 4];
    let mut dl = [0.0; 4];
    g.log_prob_grad(&mean, &a, 1.0, &mut dm, &mut dl);
    let h = 1e-6;
    for i in 0..4 {
        let mut mp = mean;
        mp[i] += h;
        let up = g.log_prob(&mp, &a);
        mp[i] -= 2.0 * h;
        let down = g.log_prob(&mp, &a);
        assert!(rel_err(dm[i], (up - down) / (2.0 * h)) < 1e-7, "d/dμ{i}");
        let orig = g.log_std[i];
        g.log_std[i] = orig + h;
        let up = g.log_prob(&mean, &a);
        g.log_std[i] = orig - h;
        let down = g.log_prob(&mean, &a);
        g.log_std[i] = orig;
        assert!(rel_err(dl[i], (up - down) / (2.0 * h)) < 1e-7, "d/dlogσ{i}");
    }
    // The log-density of a standard normal at 0 in 1D is −½ log 2π.
    let unit = GaussianHead::<f64>::new(1, 1.0);
    assert!(
        (unit.log_prob(&[0.0], &[0.0]) + 0.5 * (2.0 * std::f64::consts::PI).ln()).abs() < 1e-12
    );
    assert!(
        (unit.entropy() - 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln()).abs()
            < 1e-12
    );
}

//! Exploration noise: mean-zero Gaussian (the paper's choice) and Ornstein-Uhlenbeck.

use rand::{Rng, RngExt};

use crate::Real;

/// One standard normal draw by Box–Muller (two uniform draws, cosine branch only, so no cached
/// state), computed in f64.
pub fn standard_normal(rng: &mut dyn Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Independent N(0, σ²) per component and step.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianNoise {
    sigma: f64,
}

impl GaussianNoise {
    /// Noise with standard deviation `sigma`.
    pub fn new(sigma: f64) -> Self {
        Self { sigma }
    }

    /// Writes one draw per component into `out`.
    pub fn sample(&mut self, rng: &mut dyn Rng, out: &mut [Real]) {
        for o in out {
            *o = (self.sigma * standard_normal(rng)) as Real;
        }
    }
}

/// Ornstein-Uhlenbeck process x ← x + θ(μ − x)dt + σ√dt·N(0, 1) with μ = 0, one per component,
/// reset to 0 at every episode start.
#[derive(Clone, Debug, PartialEq)]
pub struct OrnsteinUhlenbeck {
    theta: f64,
    sigma: f64,
    dt: f64,
    state: Vec<f64>,
}

impl OrnsteinUhlenbeck {
    /// A process of `dim` components (DDPG's values: θ 0.15, σ 0.2, dt 1).
    pub fn new(dim: usize, theta: f64, sigma: f64, dt: f64) -> Self {
        Self { theta, sigma, dt, state: vec![0.0; dim] }
    }

    /// Sets the state back to μ = 0.
    pub fn reset(&mut self) {
        self.state.fill(0.0);
    }

    /// Advances the process one step and writes its state into `out`.
    pub fn sample(&mut self, rng: &mut dyn Rng, out: &mut [Real]) {
        let s = self.sigma * self.dt.sqrt();
        for (x, o) in self.state.iter_mut().zip(out) {
            *x += -self.theta * *x * self.dt + s * standard_normal(rng);
            *o = *x as Real;
        }
    }

    /// The current state.
    pub fn state(&self) -> &[f64] {
        &self.state
    }

    pub(crate) fn state_mut(&mut self) -> &mut [f64] {
        &mut self.state
    }
}

/// The exploration noise a [`crate::Ddpg`] uses.
#[derive(Clone, Debug, PartialEq)]
pub enum Noise {
    /// Mean-zero Gaussian.
    Gaussian(GaussianNoise),
    /// Ornstein-Uhlenbeck.
    OrnsteinUhlenbeck(OrnsteinUhlenbeck),
}

impl Noise {
    /// Writes one noise vector into `out`.
    pub fn sample(&mut self, rng: &mut dyn Rng, out: &mut [Real]) {
        match self {
            Noise::Gaussian(n) => n.sample(rng, out),
            Noise::OrnsteinUhlenbeck(n) => n.sample(rng, out),
        }
    }

    /// Resets per-episode state (OU only).
    pub fn reset(&mut self) {
        if let Noise::OrnsteinUhlenbeck(n) = self {
            n.reset();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rl_core::rng::stream;

    #[test]
    fn gaussian_has_the_asked_moments() {
        let mut rng = stream(1, "t");
        let mut n = GaussianNoise::new(0.5);
        let mut out = [0.0; 1];
        let (mut s, mut s2) = (0.0f64, 0.0f64);
        let k = 40_000;
        for _ in 0..k {
            n.sample(&mut rng, &mut out);
            s += f64::from(out[0]);
            s2 += f64::from(out[0]).powi(2);
        }
        let mean = s / k as f64;
        let var = s2 / k as f64 - mean * mean;
        // Standard errors: mean 0.5/√k = 0.0025; variance 0.25·√(2/k) = 0.0018.
        assert!(mean.abs() < 0.0125, "{mean}");
        assert!((var - 0.25).abs() < 0.01, "{var}");
    }

    #[test]
    fn ou_follows_its_recursion_and_resets() {
        let mut rng = stream(2, "t");
        let mut rng2 = stream(2, "t");
        let mut n = OrnsteinUhlenbeck::new(2, 0.15, 0.2, 1.0);
        let mut out = [0.0; 2];
        let mut x = [0.0f64; 2];
        for _ in 0..5 {
            n.sample(&mut rng, &mut out);
            for xi in &mut x {
                *xi = *xi - 0.15 * *xi + 0.2 * standard_normal(&mut rng2);
            }
        }
        assert_eq!(out, [x[0] as f32, x[1] as f32]);
        n.reset();
        assert_eq!(n.state(), &[0.0, 0.0]);
    }
}

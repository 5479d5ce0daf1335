//! The Adam optimiser (Kingma & Ba 2015) in PyTorch's formulation.

use crate::kernels;

/// Adam state for one flat parameter vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    lr: f32,
    beta1: f32,
    beta2: f32,
    eps: f32,
    m: Vec<f32>,
    v: Vec<f32>,
    t: u64,
}

impl Adam {
    /// Adam for `n` parameters with learning rate `lr`, moment decays `beta1`, `beta2` and `eps`.
    pub fn new(n: usize, lr: f32, beta1: f32, beta2: f32, eps: f32) -> Self {
        Self { lr, beta1, beta2, eps, m: vec![0.0; n], v: vec![0.0; n], t: 0 }
    }

    /// One step: t ← t + 1; m ← β1 m + (1−β1) g; v ← β2 v + (1−β2) g²;
    /// p ← p − (lr / (1 − β1ᵗ)) · m / (√v / √(1 − β2ᵗ) + ε). The bias corrections are computed in
    /// f64 and rounded once (1/√(1 − β2ᵗ) as a factor); moments below the smallest normal f32 are
    /// stored as 0 (subnormals are ~100× slower on x86 and far below ε). Returns whether every new
    /// parameter is finite.
    ///
    /// # Panics
    /// If `params` or `grads` do not have the optimiser's length.
    pub fn step(&mut self, params: &mut [f32], grads: &[f32]) -> bool {
        self.step_impl(params, grads, &mut [], 1.0)
    }

    /// [`Adam::step`] followed, in the same pass, by the soft update
    /// target ← τ·params + (1 − τ)·target (Lillicrap et al. 2015, Algorithm 1 step 15; the same
    /// formula as [`crate::ops::soft_update`], applied to each block of freshly stepped parameters).
    ///
    /// # Panics
    /// If the slices do not have the optimiser's length.
    pub fn step_and_soft_update(
        &mut self,
        params: &mut [f32],
        grads: &[f32],
        target: &mut [f32],
        tau: f32,
    ) -> bool {
        assert_eq!(target.len(), self.m.len(), "target length");
        self.step_impl(params, grads, target, tau)
    }

    fn step_impl(&mut self, params: &mut [f32], grads: &[f32], target: &mut [f32], tau: f32) -> bool {
        assert_eq!(params.len(), self.m.len(), "params length");
        assert_eq!(grads.len(), self.m.len(), "grads length");
        self.t += 1;
        let t = self.t as f64;
        let bc1 = 1.0 - f64::from(self.beta1).powf(t);
        let bc2 = 1.0 - f64::from(self.beta2).powf(t);
        let step_size = (f64::from(self.lr) / bc1) as f32;
        let inv_bc2_sqrt = (1.0 / bc2.sqrt()) as f32;
        kernels::adam_step_and_soft_update(
            params,
            grads,
            &mut self.m,
            &mut self.v,
            target,
            self.beta1,
            self.beta2,
            step_size,
            inv_bc2_sqrt,
            self.eps,
            tau,
        )
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.t
    }

    /// First moments.
    pub fn first_moments(&self) -> &[f32] {
        &self.m
    }

    /// Second moments.
    pub fn second_moments(&self) -> &[f32] {
        &self.v
    }

    /// Mutable moments and step count (for restoring a checkpoint).
    pub(crate) fn state_mut(&mut self) -> (&mut [f32], &mut [f32], &mut u64) {
        (&mut self.m, &mut self.v, &mut self.t)
    }
}

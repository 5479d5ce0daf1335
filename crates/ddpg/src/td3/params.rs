//! TD3 hyper-parameters: the unchecked serde struct and its checked form.

use serde::{Deserialize, Serialize};

use crate::error::ParamsError;
use crate::params::{DdpgParams, NoiseParams};

/// TD3 hyper-parameters as written in a config file (unchecked). The fields shared with
/// [`DdpgParams`] have its names, ranges and defaults (docs/DESIGN.md §4), so switching a config from
/// DDPG to TD3 changes only the algorithm; `policy_delay`, `target_noise` and `target_noise_clip`
/// default to Fujimoto et al.'s values (2, 0.2, 0.5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Td3Params {
    /// Hidden layer widths of the actor and of both critics (default [64, 64]).
    pub hidden: Vec<usize>,
    /// Actor Adam learning rate (default 1e-4).
    pub actor_lr: f32,
    /// Adam learning rate of each critic (default 1e-3).
    pub critic_lr: f32,
    /// Adam β1 (default 0.9).
    pub adam_beta1: f32,
    /// Adam β2 (default 0.999).
    pub adam_beta2: f32,
    /// Adam ε (default 1e-8).
    pub adam_eps: f32,
    /// Discount γ (default 0.99).
    pub gamma: f32,
    /// Soft target update rate τ (default 0.001).
    pub tau: f32,
    /// Mini-batch size (default 64).
    pub batch_size: usize,
    /// Replay buffer capacity (default 1,000,000).
    pub replay_capacity: usize,
    /// Explore steps with uniform random actions before learning starts (default 1,000).
    pub warmup_steps: u64,
    /// Exploration noise (default Gaussian σ 0.1).
    pub noise: NoiseParams,
    /// The actor and all three targets are updated on every `policy_delay`-th update (the 2nd,
    /// 4th, … for 2); the critics at every update (default 2).
    pub policy_delay: u64,
    /// σ̃ of the target policy smoothing noise N(0, σ̃²) added to μ'(s') (default 0.2).
    pub target_noise: f64,
    /// The smoothing noise is clipped to [−c, c] with c = `target_noise_clip` (default 0.5).
    pub target_noise_clip: f64,
}

impl Default for Td3Params {
    fn default() -> Self {
        let d = DdpgParams::default();
        Self {
            hidden: d.hidden,
            actor_lr: d.actor_lr,
            critic_lr: d.critic_lr,
            adam_beta1: d.adam_beta1,
            adam_beta2: d.adam_beta2,
            adam_eps: d.adam_eps,
            gamma: d.gamma,
            tau: d.tau,
            batch_size: d.batch_size,
            replay_capacity: d.replay_capacity,
            warmup_steps: d.warmup_steps,
            noise: d.noise,
            policy_delay: 2,
            target_noise: 0.2,
            target_noise_clip: 0.5,
        }
    }
}

crate::params::valid_params!(Td3ValidParams, Td3Params);
use crate::params::setter;

impl Td3Params {
    setter!(hidden: Vec<usize>);
    setter!(actor_lr: f32);
    setter!(critic_lr: f32);
    setter!(adam_beta1: f32);
    setter!(adam_beta2: f32);
    setter!(adam_eps: f32);
    setter!(gamma: f32);
    setter!(tau: f32);
    setter!(batch_size: usize);
    setter!(replay_capacity: usize);
    setter!(warmup_steps: u64);
    setter!(noise: NoiseParams);
    setter!(policy_delay: u64);
    setter!(target_noise: f64);
    setter!(target_noise_clip: f64);

    /// The fields shared with DDPG, as [`DdpgParams`].
    pub fn shared(&self) -> DdpgParams {
        DdpgParams {
            hidden: self.hidden.clone(),
            actor_lr: self.actor_lr,
            critic_lr: self.critic_lr,
            adam_beta1: self.adam_beta1,
            adam_beta2: self.adam_beta2,
            adam_eps: self.adam_eps,
            gamma: self.gamma,
            tau: self.tau,
            batch_size: self.batch_size,
            replay_capacity: self.replay_capacity,
            warmup_steps: self.warmup_steps,
            noise: self.noise.clone(),
        }
    }

    /// Checks every value (NaN fails every range): the shared fields exactly as
    /// [`DdpgParams::check`], then `policy_delay`, `target_noise`, `target_noise_clip`.
    ///
    /// # Errors
    /// The first invalid field, as a [`ParamsError`] naming it, its allowed range and its value.
    pub fn check(self) -> Result<Td3ValidParams, ParamsError> {
        self.shared().check()?;
        if self.policy_delay == 0 {
            return Err(ParamsError::ZeroPolicyDelay);
        }
        for (field, value) in
            [("target_noise", self.target_noise), ("target_noise_clip", self.target_noise_clip)]
        {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParamsError::TargetNoise { field, value });
            }
        }
        Ok(Td3ValidParams(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(p: Td3Params) -> ParamsError {
        p.check().unwrap_err()
    }

    fn p() -> Td3Params {
        Td3Params::default()
    }

    #[test]
    fn defaults_share_ddpg_values_and_add_fujimoto_s() {
        let t = p();
        assert_eq!(t.shared(), DdpgParams::default());
        assert_eq!((t.policy_delay, t.target_noise, t.target_noise_clip), (2, 0.2, 0.5));
        t.check().unwrap();
    }

    #[test]
    fn toml_shapes_parse_and_typos_fail() {
        let t: Td3Params = toml::from_str(
            "hidden = [400, 300]\npolicy_delay = 3\ntarget_noise = 0.1\nnoise = { gaussian = { sigma = 0.2 } }",
        )
        .unwrap();
        assert_eq!((t.hidden.clone(), t.policy_delay, t.target_noise), (vec![400, 300], 3, 0.1));
        assert_eq!(t.target_noise_clip, 0.5);
        assert_eq!(t.noise, NoiseParams::Gaussian { sigma: 0.2 });
        assert!(toml::from_str::<Td3Params>("policy_dealy = 2").is_err());
        assert!(toml::from_str::<Td3Params>("policy_delay = -1").is_err());
        let back: Td3Params = toml::from_str(&toml::to_string(&p()).unwrap()).unwrap();
        assert_eq!(back, p());
    }

    #[test]
    fn no_hidden_layers() {
        assert_eq!(err(p().hidden(vec![])), ParamsError::NoHiddenLayers);
    }

    #[test]
    fn zero_units() {
        assert_eq!(err(p().hidden(vec![0, 4])), ParamsError::ZeroUnits { layer: 0 });
    }

    #[test]
    fn learning_rate() {
        assert_eq!(err(p().actor_lr(-1.0)), ParamsError::LearningRate { field: "actor_lr", value: -1.0 });
        let e = err(p().critic_lr(f32::INFINITY));
        assert_eq!(e, ParamsError::LearningRate { field: "critic_lr", value: f32::INFINITY });
    }

    #[test]
    fn adam_beta() {
        assert_eq!(err(p().adam_beta2(1.0)), ParamsError::AdamBeta { field: "adam_beta2", value: 1.0 });
        assert_eq!(err(p().adam_beta1(-0.1)), ParamsError::AdamBeta { field: "adam_beta1", value: -0.1 });
    }

    #[test]
    fn adam_eps() {
        assert_eq!(err(p().adam_eps(-1e-8)), ParamsError::AdamEps { value: -1e-8 });
    }

    #[test]
    fn gamma() {
        assert_eq!(err(p().gamma(-0.5)), ParamsError::Gamma { value: -0.5 });
    }

    #[test]
    fn tau() {
        assert_eq!(err(p().tau(1.5)), ParamsError::Tau { value: 1.5 });
    }

    #[test]
    fn zero_batch() {
        assert_eq!(err(p().batch_size(0)), ParamsError::ZeroBatch);
    }

    #[test]
    fn zero_capacity() {
        assert_eq!(err(p().replay_capacity(0)), ParamsError::ZeroCapacity);
    }

    #[test]
    fn batch_exceeds_capacity() {
        assert_eq!(
            err(p().batch_size(256).replay_capacity(100)),
            ParamsError::BatchExceedsCapacity { batch_size: 256, capacity: 100 }
        );
    }

    #[test]
    fn noise() {
        let e = err(p().noise(NoiseParams::Gaussian { sigma: f64::NAN }));
        assert!(matches!(e, ParamsError::Noise { field: "sigma", allowed: "finite and ≥ 0", .. }), "{e}");
    }

    #[test]
    fn zero_policy_delay() {
        assert_eq!(err(p().policy_delay(0)), ParamsError::ZeroPolicyDelay);
        p().policy_delay(1).check().unwrap();
    }

    #[test]
    fn target_noise() {
        assert_eq!(
            err(p().target_noise(-0.2)),
            ParamsError::TargetNoise { field: "target_noise", value: -0.2 }
        );
        let e = err(p().target_noise_clip(f64::NAN));
        assert!(matches!(e, ParamsError::TargetNoise { field: "target_noise_clip", .. }), "{e}");
        assert_eq!(
            err(p().target_noise_clip(f64::INFINITY)).to_string(),
            "target_noise_clip = inf: must be finite and ≥ 0"
        );
        // σ̃ = 0 is plain clipped double-Q learning without smoothing.
        p().target_noise(0.0).target_noise_clip(0.0).check().unwrap();
    }
}

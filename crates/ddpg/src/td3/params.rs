//! TD3 hyper-parameters: the unchecked serde struct and its checked form.

use crate::error::ParamsError;
use crate::params::{actor_critic_params, valid_params};

actor_critic_params!(
    /// TD3 hyper-parameters as written in a config file (unchecked). The fields shared with
    /// [`DdpgParams`](crate::DdpgParams) have its names, ranges and defaults (docs/DESIGN.md §4), so
    /// switching a config from DDPG to TD3 changes only the algorithm; `policy_delay`,
    /// `target_noise` and `target_noise_clip` default to Fujimoto et al.'s values (2, 0.2, 0.5).
    Td3Params {
        /// The actor and all three targets are updated on every `policy_delay`-th update (the 2nd,
        /// 4th, … for 2); the critics at every update (default 2).
        policy_delay: u64 = 2,
        /// σ̃ of the target policy smoothing noise N(0, σ̃²) added to μ'(s') (default 0.2).
        target_noise: f64 = 0.2,
        /// The smoothing noise is clipped to [−c, c] with c = `target_noise_clip` (default 0.5).
        target_noise_clip: f64 = 0.5,
    }
);

valid_params!(Td3ValidParams, Td3Params);

impl Td3Params {
    /// Checks every value (NaN fails every range): the shared fields exactly as
    /// [`DdpgParams::check`](crate::DdpgParams::check), then `policy_delay`, `target_noise`, `target_noise_clip`.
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
    use crate::params::{DdpgParams, NoiseParams};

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

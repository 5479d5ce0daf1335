//! Hyper-parameters: the unchecked serde struct and its checked form.

use serde::{Deserialize, Serialize};

use crate::error::ParamsError;

/// Exploration noise, an externally tagged table: `noise = { gaussian = { sigma = 0.1 } }` or
/// `[agent.noise.ornstein_uhlenbeck]` with `theta`, `sigma`, `dt`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum NoiseParams {
    /// a = clip(μ(s) + N(0, σ²), −1, 1), independent per step (docs/DESIGN.md §4 default).
    Gaussian {
        /// Standard deviation (default 0.1).
        #[serde(default = "default_sigma")]
        sigma: f64,
    },
    /// Ornstein-Uhlenbeck noise, reset at every episode start.
    OrnsteinUhlenbeck {
        /// Mean reversion rate (default 0.15).
        #[serde(default = "default_theta")]
        theta: f64,
        /// Diffusion (default 0.2).
        #[serde(default = "default_ou_sigma")]
        sigma: f64,
        /// Time step (default 1).
        #[serde(default = "default_dt")]
        dt: f64,
    },
}

fn default_sigma() -> f64 {
    0.1
}
fn default_theta() -> f64 {
    0.15
}
fn default_ou_sigma() -> f64 {
    0.2
}
fn default_dt() -> f64 {
    1.0
}

impl Default for NoiseParams {
    fn default() -> Self {
        NoiseParams::Gaussian { sigma: default_sigma() }
    }
}

/// Declares an actor-critic agent's hyper-parameters as written in a config file (unchecked): the
/// fields every agent of this crate has, with docs/DESIGN.md §4's defaults, then the agent's own
/// `$field: $type = $default`; serde with `deny_unknown_fields` (a missing field takes its
/// default), `Default`, and a builder-style setter per field. With fields of its own the struct
/// also gets `shared()`, the common fields as `DdpgParams`.
macro_rules! actor_critic_params {
    ($(#[$doc:meta])* $name:ident {}) => {
        actor_critic_params!(@struct $(#[$doc])* $name {});
    };
    ($(#[$doc:meta])* $name:ident { $($(#[$fdoc:meta])* $field:ident: $ty:ty = $default:expr,)+ }) => {
        actor_critic_params!(@struct $(#[$doc])* $name { $($(#[$fdoc])* $field: $ty = $default,)+ });

        impl $name {
            /// The fields shared with DDPG, as [`DdpgParams`](crate::DdpgParams).
            pub fn shared(&self) -> $crate::DdpgParams {
                $crate::DdpgParams {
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
        }
    };
    (@struct $(#[$doc:meta])* $name:ident { $($(#[$fdoc:meta])* $field:ident: $ty:ty = $default:expr,)* }) => {
        $(#[$doc])*
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $name {
            /// Hidden layer widths of the actor and of each critic (default [64, 64]).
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
            pub noise: $crate::NoiseParams,
            $($(#[$fdoc])* pub $field: $ty,)*
        }

        impl Default for $name {
            fn default() -> Self {
                Self {
                    hidden: vec![64, 64],
                    actor_lr: 1e-4,
                    critic_lr: 1e-3,
                    adam_beta1: 0.9,
                    adam_beta2: 0.999,
                    adam_eps: 1e-8,
                    gamma: 0.99,
                    tau: 0.001,
                    batch_size: 64,
                    replay_capacity: 1_000_000,
                    warmup_steps: 1_000,
                    noise: $crate::NoiseParams::default(),
                    $($field: $default,)*
                }
            }
        }

        impl $name {
            $crate::params::setter!(hidden: Vec<usize>);
            $crate::params::setter!(actor_lr: f32);
            $crate::params::setter!(critic_lr: f32);
            $crate::params::setter!(adam_beta1: f32);
            $crate::params::setter!(adam_beta2: f32);
            $crate::params::setter!(adam_eps: f32);
            $crate::params::setter!(gamma: f32);
            $crate::params::setter!(tau: f32);
            $crate::params::setter!(batch_size: usize);
            $crate::params::setter!(replay_capacity: usize);
            $crate::params::setter!(warmup_steps: u64);
            $crate::params::setter!(noise: $crate::NoiseParams);
            $($crate::params::setter!($field: $ty);)*
        }
    };
}
pub(crate) use actor_critic_params;

actor_critic_params!(
    /// DDPG hyper-parameters as written in a config file (unchecked; defaults = docs/DESIGN.md §4).
    DdpgParams {}
);

/// `pub struct $valid($params)`: parameters that passed their check, readable through `params()`
/// and `Deref`.
macro_rules! valid_params {
    ($valid:ident, $params:ident) => {
        #[doc = concat!("Parameters that passed [`", stringify!($params), "::check`].")]
        #[derive(Clone, Debug, PartialEq)]
        pub struct $valid($params);

        impl $valid {
            /// The checked values.
            pub fn params(&self) -> &$params {
                &self.0
            }
        }

        impl std::ops::Deref for $valid {
            type Target = $params;
            fn deref(&self) -> &$params {
                &self.0
            }
        }
    };
}
pub(crate) use valid_params;

valid_params!(DdpgValidParams, DdpgParams);

impl DdpgValidParams {
    /// The shared fields of TD3 parameters, which [`crate::Td3Params::check`] checked as
    /// [`DdpgParams::check`] does.
    pub(crate) fn shared_of(p: &crate::Td3ValidParams) -> Self {
        Self(p.shared())
    }
}

/// A builder-style setter `fn $name(self, v) -> Self`.
macro_rules! setter {
    ($name:ident: $ty:ty) => {
        #[doc = concat!("Sets `", stringify!($name), "`.")]
        pub fn $name(mut self, v: $ty) -> Self {
            self.$name = v;
            self
        }
    };
}
pub(crate) use setter;

impl DdpgParams {
    /// Checks every value (NaN fails every range).
    ///
    /// # Errors
    /// The first invalid field, as a [`ParamsError`] naming it, its allowed range and its value.
    pub fn check(self) -> Result<DdpgValidParams, ParamsError> {
        if self.hidden.is_empty() {
            return Err(ParamsError::NoHiddenLayers);
        }
        if let Some(layer) = self.hidden.iter().position(|&h| h == 0) {
            return Err(ParamsError::ZeroUnits { layer });
        }
        for (field, value) in [("actor_lr", self.actor_lr), ("critic_lr", self.critic_lr)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParamsError::LearningRate { field, value });
            }
        }
        for (field, value) in [("adam_beta1", self.adam_beta1), ("adam_beta2", self.adam_beta2)] {
            if !((0.0..1.0).contains(&value)) {
                return Err(ParamsError::AdamBeta { field, value });
            }
        }
        if !(self.adam_eps.is_finite() && self.adam_eps > 0.0) {
            return Err(ParamsError::AdamEps { value: self.adam_eps });
        }
        if !((0.0..=1.0).contains(&self.gamma)) {
            return Err(ParamsError::Gamma { value: self.gamma });
        }
        if !(self.tau > 0.0 && self.tau <= 1.0) {
            return Err(ParamsError::Tau { value: self.tau });
        }
        if self.batch_size == 0 {
            return Err(ParamsError::ZeroBatch);
        }
        if self.replay_capacity == 0 {
            return Err(ParamsError::ZeroCapacity);
        }
        if self.batch_size > self.replay_capacity {
            return Err(ParamsError::BatchExceedsCapacity {
                batch_size: self.batch_size,
                capacity: self.replay_capacity,
            });
        }
        let nonneg = "finite and ≥ 0";
        match self.noise {
            NoiseParams::Gaussian { sigma } => {
                if !(sigma.is_finite() && sigma >= 0.0) {
                    return Err(ParamsError::Noise { field: "sigma", allowed: nonneg, value: sigma });
                }
            }
            NoiseParams::OrnsteinUhlenbeck { theta, sigma, dt } => {
                if !(theta.is_finite() && theta >= 0.0) {
                    return Err(ParamsError::Noise { field: "theta", allowed: nonneg, value: theta });
                }
                if !(sigma.is_finite() && sigma >= 0.0) {
                    return Err(ParamsError::Noise { field: "sigma", allowed: nonneg, value: sigma });
                }
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(ParamsError::Noise { field: "dt", allowed: "finite and > 0", value: dt });
                }
            }
        }
        Ok(DdpgValidParams(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(p: DdpgParams) -> ParamsError {
        p.check().unwrap_err()
    }

    #[test]
    fn defaults_are_design_section_4_and_valid() {
        let p = DdpgParams::default();
        assert_eq!(p.hidden, vec![64, 64]);
        assert_eq!((p.actor_lr, p.critic_lr), (1e-4, 1e-3));
        assert_eq!((p.adam_beta1, p.adam_beta2, p.adam_eps), (0.9, 0.999, 1e-8));
        assert_eq!((p.gamma, p.tau), (0.99, 0.001));
        assert_eq!((p.batch_size, p.replay_capacity, p.warmup_steps), (64, 1_000_000, 1_000));
        assert_eq!(p.noise, NoiseParams::Gaussian { sigma: 0.1 });
        p.check().unwrap();
    }

    #[test]
    fn toml_shapes_parse_and_typos_fail() {
        let p: DdpgParams = toml::from_str("tau = 0.005\nnoise = { gaussian = { sigma = 0.2 } }").unwrap();
        assert_eq!(p.tau, 0.005);
        assert_eq!(p.noise, NoiseParams::Gaussian { sigma: 0.2 });
        let p: DdpgParams = toml::from_str("[noise.ornstein_uhlenbeck]\nsigma = 0.3\n").unwrap();
        assert_eq!(p.noise, NoiseParams::OrnsteinUhlenbeck { theta: 0.15, sigma: 0.3, dt: 1.0 });
        assert!(toml::from_str::<DdpgParams>("taus = 0.1").is_err());
        assert!(toml::from_str::<DdpgParams>("noise = { gaussian = { sgma = 0.2 } }").is_err());
        assert!(toml::from_str::<DdpgParams>("noise = { brownian = {} }").is_err());
        let back: DdpgParams = toml::from_str(&toml::to_string(&DdpgParams::default()).unwrap()).unwrap();
        assert_eq!(back, DdpgParams::default());
    }

    #[test]
    fn no_hidden_layers() {
        assert_eq!(err(DdpgParams::default().hidden(vec![])), ParamsError::NoHiddenLayers);
    }

    #[test]
    fn zero_units() {
        assert_eq!(err(DdpgParams::default().hidden(vec![64, 0])), ParamsError::ZeroUnits { layer: 1 });
    }

    #[test]
    fn learning_rate() {
        assert_eq!(
            err(DdpgParams::default().actor_lr(0.0)),
            ParamsError::LearningRate { field: "actor_lr", value: 0.0 }
        );
        assert!(matches!(
            err(DdpgParams::default().critic_lr(f32::NAN)),
            ParamsError::LearningRate { field: "critic_lr", .. }
        ));
        assert!(matches!(err(DdpgParams::default().critic_lr(-1e-3)), ParamsError::LearningRate { .. }));
    }

    #[test]
    fn adam_beta() {
        assert_eq!(
            err(DdpgParams::default().adam_beta1(1.0)),
            ParamsError::AdamBeta { field: "adam_beta1", value: 1.0 }
        );
        assert!(matches!(
            err(DdpgParams::default().adam_beta2(f32::NAN)),
            ParamsError::AdamBeta { field: "adam_beta2", .. }
        ));
    }

    #[test]
    fn adam_eps() {
        assert_eq!(err(DdpgParams::default().adam_eps(0.0)), ParamsError::AdamEps { value: 0.0 });
    }

    #[test]
    fn gamma() {
        assert_eq!(err(DdpgParams::default().gamma(1.01)), ParamsError::Gamma { value: 1.01 });
        assert!(matches!(err(DdpgParams::default().gamma(f32::NAN)), ParamsError::Gamma { .. }));
        DdpgParams::default().gamma(0.0).check().unwrap();
        DdpgParams::default().gamma(1.0).check().unwrap();
    }

    #[test]
    fn tau() {
        assert_eq!(err(DdpgParams::default().tau(0.0)), ParamsError::Tau { value: 0.0 });
        assert!(matches!(err(DdpgParams::default().tau(f32::NAN)), ParamsError::Tau { .. }));
        DdpgParams::default().tau(1.0).check().unwrap();
    }

    #[test]
    fn zero_batch() {
        assert_eq!(err(DdpgParams::default().batch_size(0)), ParamsError::ZeroBatch);
    }

    #[test]
    fn zero_capacity() {
        assert_eq!(err(DdpgParams::default().replay_capacity(0)), ParamsError::ZeroCapacity);
    }

    #[test]
    fn batch_exceeds_capacity() {
        assert_eq!(
            err(DdpgParams::default().replay_capacity(10)),
            ParamsError::BatchExceedsCapacity { batch_size: 64, capacity: 10 }
        );
    }

    #[test]
    fn noise() {
        let e = err(DdpgParams::default().noise(NoiseParams::Gaussian { sigma: -0.1 }));
        assert!(matches!(e, ParamsError::Noise { field: "sigma", .. }));
        let ou = |theta, sigma, dt| NoiseParams::OrnsteinUhlenbeck { theta, sigma, dt };
        let e = err(DdpgParams::default().noise(ou(f64::NAN, 0.2, 1.0)));
        assert!(matches!(e, ParamsError::Noise { field: "theta", .. }));
        let e = err(DdpgParams::default().noise(ou(0.15, f64::INFINITY, 1.0)));
        assert!(matches!(e, ParamsError::Noise { field: "sigma", .. }));
        let e = err(DdpgParams::default().noise(ou(0.15, 0.2, 0.0)));
        assert_eq!(e, ParamsError::Noise { field: "dt", allowed: "finite and > 0", value: 0.0 });
    }
}

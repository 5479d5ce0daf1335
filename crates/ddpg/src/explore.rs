//! What DDPG and TD3 share outside the update: the network shapes, acting (warm-up, exploration
//! noise, clipping), input checks and the finiteness check of a network's parameters.

use rand::{Rng, RngExt};
use rl_core::{Mode, Real};

use crate::error::DdpgError;
use crate::kernels;
use crate::mlp::{Activation, Mlp, MlpWorkspace};
use crate::noise::{GaussianNoise, Noise, OrnsteinUhlenbeck};
use crate::params::NoiseParams;

/// Checks that `v` has `expected` values, all finite; the error names `what` and the index.
pub(crate) fn check_vec(what: &'static str, v: &[Real], expected: usize) -> Result<(), DdpgError> {
    Ok(rl_core::check_finite(what, v, expected)?)
}

/// Errors with the first non-finite value of `v` (the parameters or gradient of `mlp`), named by
/// network, layer and tensor.
pub(crate) fn check_net(
    what: &'static str,
    net: &'static str,
    mlp: &Mlp,
    v: &[f32],
    update: u64,
) -> Result<(), DdpgError> {
    if kernels::all_finite(v) {
        return Ok(());
    }
    let i = v.iter().position(|x| !x.is_finite()).unwrap_or(0);
    let (layer, tensor, index) = mlp.locate(i);
    Err(DdpgError::NonFiniteParam { what, net, layer, tensor, index, value: v[i], update })
}

/// An actor (state → hidden ReLU → tanh) and a critic (concat(state, action) → hidden ReLU →
/// linear scalar), all parameters zero.
pub(crate) fn actor_and_critic(
    hidden: &[usize],
    state_dim: usize,
    action_dim: usize,
) -> Result<(Mlp, Mlp), DdpgError> {
    for (what, v) in [("state_dim", state_dim), ("action_dim", action_dim)] {
        if v == 0 {
            return Err(DdpgError::ZeroDim { what });
        }
    }
    let acts = |last| {
        let mut v = vec![Activation::Relu; hidden.len()];
        v.push(last);
        v
    };
    let sizes = |inp, out| {
        let mut v = vec![inp];
        v.extend_from_slice(hidden);
        v.push(out);
        v
    };
    let actor = Mlp::new(&sizes(state_dim, action_dim), &acts(Activation::Tanh))
        .ok_or(DdpgError::ZeroDim { what: "hidden layer" })?;
    let critic = Mlp::new(&sizes(state_dim + action_dim, 1), &acts(Activation::Linear))
        .ok_or(DdpgError::ZeroDim { what: "hidden layer" })?;
    Ok((actor, critic))
}

/// The acting side of an agent: exploration noise, the batch-1 workspace and the counters.
#[derive(Clone, Debug)]
pub(crate) struct Explorer {
    pub(crate) noise: Noise,
    noise_buf: Vec<f32>,
    ws: MlpWorkspace,
    /// Explore actions chosen so far.
    pub(crate) explore_steps: u64,
    /// Action components that μ(s) + noise pushed outside [−1, 1].
    pub(crate) clipped_actions: u64,
}

impl Explorer {
    /// The explorer of `actor` with the noise `params`.
    pub(crate) fn new(params: &NoiseParams, actor: &Mlp) -> Self {
        let action_dim = actor.output_dim();
        let noise = match *params {
            NoiseParams::Gaussian { sigma } => Noise::Gaussian(GaussianNoise::new(sigma)),
            NoiseParams::OrnsteinUhlenbeck { theta, sigma, dt } => {
                Noise::OrnsteinUhlenbeck(OrnsteinUhlenbeck::new(action_dim, theta, sigma, dt))
            }
        };
        Self {
            noise,
            noise_buf: vec![0.0; action_dim],
            ws: actor.workspace(1),
            explore_steps: 0,
            clipped_actions: 0,
        }
    }

    /// Explore: uniform in [−1, 1] for the first `warmup_steps` Explore calls, then
    /// clip(μ(s) + noise, −1, 1); Greedy: μ(s). Written into `out`, no allocation.
    pub(crate) fn act(
        &mut self,
        actor: &Mlp,
        warmup_steps: u64,
        state: &[Real],
        mode: Mode,
        rng: &mut dyn Rng,
        out: &mut [Real],
    ) -> Result<(), DdpgError> {
        check_vec("state", state, actor.input_dim())?;
        if out.len() != actor.output_dim() {
            return Err(rl_core::LengthError {
                what: "action buffer",
                got: out.len(),
                expected: actor.output_dim(),
            }
            .into());
        }
        if mode == Mode::Explore && self.explore_steps < warmup_steps {
            self.explore_steps += 1;
            for o in out.iter_mut() {
                *o = 2.0 * rng.random::<f32>() - 1.0;
            }
            return Ok(());
        }
        self.ws.input_mut(1).copy_from_slice(state);
        actor.forward(&mut self.ws, 1);
        out.copy_from_slice(self.ws.output(1));
        if mode == Mode::Explore {
            self.explore_steps += 1;
            self.noise.sample(rng, &mut self.noise_buf);
            for (o, &n) in out.iter_mut().zip(&self.noise_buf) {
                let v = *o + n;
                *o = if v > 1.0 {
                    self.clipped_actions += 1;
                    1.0
                } else if v < -1.0 {
                    self.clipped_actions += 1;
                    -1.0
                } else {
                    v
                };
            }
        }
        Ok(())
    }

    /// The Ornstein-Uhlenbeck state for a checkpoint (`None` for Gaussian noise).
    pub(crate) fn ou_state(&self) -> Option<Vec<f64>> {
        match &self.noise {
            Noise::OrnsteinUhlenbeck(n) => Some(n.state().to_vec()),
            Noise::Gaussian(_) => None,
        }
    }

    /// Restores what [`Explorer::ou_state`] returned; false if the noise kind or size differs.
    pub(crate) fn set_ou_state(&mut self, state: Option<&[f64]>) -> bool {
        match (&mut self.noise, state) {
            (Noise::OrnsteinUhlenbeck(n), Some(s)) if s.len() == n.state().len() => {
                n.state_mut().copy_from_slice(s);
                true
            }
            (Noise::Gaussian(_), None) => true,
            _ => false,
        }
    }
}

//! The DDPG agent (Lillicrap et al. 2015, Algorithm 1; docs/DESIGN.md §4).

use std::io::{Read, Write};

use rand::Rng;
use rl_core::{Persist, PersistError, UpdateStats};

use crate::actor_critic::{ActorCritic, CRITIC, StateFormat, actor_critic_api};
use crate::error::DdpgError;
use crate::mlp::Mlp;
use crate::params::DdpgValidParams;
use crate::train::{bellman_targets, concat_columns};

/// Bound of the uniform initialisation of both networks' last layers (Lillicrap et al. 2015, §7).
pub const FINAL_LAYER_BOUND: f32 = 3e-3;

/// The `layout` of DDPG's model files.
const LAYOUT: &str = "{net}.{i}.weight: f32 [out, in] row-major (torch.nn.Linear), {net}.{i}.bias: f32 [out]; \
                      i = 0-based linear layer; net = actor | critic";

/// DDPG's training state: tag `DDPGSTAT`, no counters of its own.
const STATE: StateFormat =
    StateFormat { tag: b"DDPGSTAT", end: b"DDPG-END", name: "ddpg", counters: "ddpg counters" };

/// Deep Deterministic Policy Gradient: actor μ (ReLU hidden layers, tanh output), critic Q on
/// concat(state, action) (ReLU hidden layers, linear scalar output), their targets, Adam, replay
/// and exploration noise.
///
/// One [`rl_core::Agent::update`] = one mini-batch: the critic step on eq. 8 first, then the actor
/// step on eq. 7 through the *updated* critic, then the soft update of both targets. The reported
/// `policy_loss` is −mean Q(s, μ(s)) evaluated with that updated critic and the actor before its
/// step, i.e. exactly the objective whose gradient the actor step follows.
#[derive(Clone, Debug)]
pub struct Ddpg {
    core: ActorCritic<1>,
}

impl Ddpg {
    /// Builds an agent, drawing the initial weights from `rng` (actor first, then critic); the
    /// targets start equal to the online networks.
    ///
    /// # Errors
    /// [`DdpgError::ZeroDim`] for a state or action dimension of 0.
    pub fn new(
        params: DdpgValidParams,
        state_dim: usize,
        action_dim: usize,
        rng: &mut dyn Rng,
    ) -> Result<Self, DdpgError> {
        let bound = |_: &Mlp| FINAL_LAYER_BOUND;
        Ok(Self { core: ActorCritic::new(params, state_dim, action_dim, [&CRITIC], bound, rng)? })
    }

    /// The checked parameters.
    pub fn params(&self) -> &DdpgValidParams {
        &self.core.params
    }

    /// The online critic Q.
    pub fn critic(&self) -> &Mlp {
        &self.core.critics[0].net
    }

    /// The target critic Q'.
    pub fn critic_target(&self) -> &Mlp {
        &self.core.critics[0].target
    }

    /// The critic's optimiser.
    pub fn critic_adam(&self) -> &crate::Adam {
        &self.core.critics[0].adam
    }

    /// One update (see [`Ddpg`]); `Ok(None)` until `warmup_steps` explore actions were taken and
    /// the replay holds at least `batch_size` transitions. No allocation after the first call
    /// (except on the error path).
    ///
    /// # Errors
    /// A non-finite loss (nothing changed), gradient (nothing changed for that network) or weight
    /// after an optimiser step, named by network, layer and tensor.
    pub fn update_step(&mut self, rng: &mut dyn Rng) -> Result<Option<UpdateStats>, DdpgError> {
        let ac = &mut self.core;
        if !ac.sample(rng)? {
            return Ok(None);
        }
        // y = r + γ (1 − terminated) Q'(s', μ'(s')).
        let bs = ac.target_policy();
        let (b, s, a) = (&ac.batch, ac.state_dim, ac.action_dim);
        concat_columns(&b.next_states, s, ac.ws_actor.output(bs), a, bs, ac.ws_critic.input_mut(bs));
        ac.critics[0].target.forward(&mut ac.ws_critic, bs);
        let gamma = ac.params.gamma;
        bellman_targets(&b.rewards, &b.terminated, ac.ws_critic.output(bs), gamma, &mut ac.targets);
        // The critic step on eq. 8, the actor step on eq. 7 and the soft updates.
        ac.train(true).map(Some)
    }
}

actor_critic_api!(Ddpg, algorithm: "ddpg", layout: LAYOUT, nets: "`actor`, `critic`");

impl Persist for Ddpg {
    /// Writes everything needed to continue bit-identically: counters, noise state, the four
    /// networks, both optimisers' moments and step counts, and the filled part of the replay buffer.
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        self.core.save_state(w, &STATE, ())
    }

    /// Restores a state written by [`Persist::save_state`] of an agent with the same dimensions,
    /// hidden sizes, batch size, replay capacity and noise kind (learning rates, γ, τ and σ may
    /// differ: the new values apply from then on). After an error the agent may be partly
    /// overwritten: build a new one.
    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        self.core.load_state(r, &STATE)
    }
}

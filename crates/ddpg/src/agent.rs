//! The DDPG agent (Lillicrap et al. 2015, Algorithm 1; docs/DESIGN.md §4).

use rand::Rng;
use rl_core::{Mode, Real, Transition, UpdateStats};

use crate::adam::Adam;
use crate::error::DdpgError;
use crate::explore::{Explorer, actor_and_critic, check_net};
use crate::mlp::{Mlp, MlpWorkspace};
use crate::params::DdpgValidParams;
use crate::replay::{Batch, ReplayBuffer};
use crate::train::{actor_loss_grad, bellman_targets, concat_columns, critic_loss_grad};

/// Bound of the uniform initialisation of both networks' last layers (Lillicrap et al. 2015, §7).
pub const FINAL_LAYER_BOUND: f32 = 3e-3;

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
    pub(crate) params: DdpgValidParams,
    pub(crate) state_dim: usize,
    pub(crate) action_dim: usize,
    pub(crate) actor: Mlp,
    pub(crate) actor_target: Mlp,
    pub(crate) critic: Mlp,
    pub(crate) critic_target: Mlp,
    pub(crate) actor_adam: Adam,
    pub(crate) critic_adam: Adam,
    pub(crate) replay: ReplayBuffer,
    pub(crate) explorer: Explorer,
    pub(crate) updates: u64,
    ws_actor: MlpWorkspace,
    ws_critic: MlpWorkspace,
    actor_grad: Vec<f32>,
    critic_grad: Vec<f32>,
    dloss_da: Vec<f32>,
    targets: Vec<f32>,
    batch: Batch,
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
        let (mut actor, mut critic) = actor_and_critic(&params.hidden, state_dim, action_dim)?;
        actor.init_uniform(rng, FINAL_LAYER_BOUND);
        critic.init_uniform(rng, FINAL_LAYER_BOUND);
        let (b1, b2, eps) = (params.adam_beta1, params.adam_beta2, params.adam_eps);
        let actor_adam = Adam::new(actor.n_params(), params.actor_lr, b1, b2, eps);
        let critic_adam = Adam::new(critic.n_params(), params.critic_lr, b1, b2, eps);
        let bs = params.batch_size;
        Ok(Self {
            replay: ReplayBuffer::new(params.replay_capacity, state_dim, action_dim)?,
            ws_actor: actor.workspace(bs),
            ws_critic: critic.workspace(bs),
            explorer: Explorer::new(&params.noise, &actor),
            actor_grad: vec![0.0; actor.n_params()],
            critic_grad: vec![0.0; critic.n_params()],
            dloss_da: vec![0.0; action_dim * bs],
            targets: vec![0.0; bs],
            batch: Batch::new(bs, state_dim, action_dim),
            actor_target: actor.clone(),
            critic_target: critic.clone(),
            actor,
            critic,
            actor_adam,
            critic_adam,
            params,
            state_dim,
            action_dim,
            updates: 0,
        })
    }

    /// The checked parameters.
    pub fn params(&self) -> &DdpgValidParams {
        &self.params
    }

    /// The online actor μ.
    pub fn actor(&self) -> &Mlp {
        &self.actor
    }

    /// The online critic Q.
    pub fn critic(&self) -> &Mlp {
        &self.critic
    }

    /// The target actor μ'.
    pub fn actor_target(&self) -> &Mlp {
        &self.actor_target
    }

    /// The target critic Q'.
    pub fn critic_target(&self) -> &Mlp {
        &self.critic_target
    }

    /// The actor's optimiser.
    pub fn actor_adam(&self) -> &Adam {
        &self.actor_adam
    }

    /// The critic's optimiser.
    pub fn critic_adam(&self) -> &Adam {
        &self.critic_adam
    }

    /// The replay buffer.
    pub fn replay(&self) -> &ReplayBuffer {
        &self.replay
    }

    /// Explore actions chosen so far (the first `warmup_steps` are uniform random).
    pub fn explore_steps(&self) -> u64 {
        self.explorer.explore_steps
    }

    /// Updates done so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Action components that μ(s) + noise pushed outside [−1, 1] and that were clipped (docs/DESIGN.md §4).
    pub fn clipped_actions(&self) -> u64 {
        self.explorer.clipped_actions
    }

    /// [`rl_core::Agent::act`] into a caller's buffer (no allocation).
    ///
    /// # Errors
    /// A state or `out` of the wrong length, or a non-finite state value.
    pub fn act_into(
        &mut self,
        state: &[Real],
        mode: Mode,
        rng: &mut dyn Rng,
        out: &mut [Real],
    ) -> Result<(), DdpgError> {
        self.explorer.act(&self.actor, self.params.warmup_steps, state, mode, rng, out)
    }

    /// The greedy actions μ(s) for a batch of states (state_dim × n, column-major) into `out`
    /// (action_dim × n). Allocates a workspace for `n`.
    ///
    /// # Errors
    /// Lengths that do not fit.
    pub fn policy_batch(&self, states: &[Real], out: &mut [Real]) -> Result<(), DdpgError> {
        let n = states.len() / self.state_dim;
        if states.len() != n * self.state_dim || out.len() != n * self.action_dim {
            let expected = n * self.action_dim;
            return Err(rl_core::LengthError { what: "policy_batch out", got: out.len(), expected }.into());
        }
        let mut ws = self.actor.workspace(n);
        ws.input_mut(n).copy_from_slice(states);
        self.actor.forward(&mut ws, n);
        out.copy_from_slice(ws.output(n));
        Ok(())
    }

    /// One update (see [`Ddpg`]); `Ok(None)` until `warmup_steps` explore actions were taken and
    /// the replay holds at least `batch_size` transitions. No allocation after the first call
    /// (except on the error path).
    ///
    /// # Errors
    /// A non-finite loss (nothing changed), gradient (nothing changed for that network) or weight
    /// after an optimiser step, named by network, layer and tensor.
    pub fn update_step(&mut self, rng: &mut dyn Rng) -> Result<Option<UpdateStats>, DdpgError> {
        let bs = self.params.batch_size;
        if self.explorer.explore_steps < self.params.warmup_steps || self.replay.len() < bs {
            return Ok(None);
        }
        self.replay.sample(rng, &mut self.batch)?;
        let (s, a) = (self.state_dim, self.action_dim);
        // y = r + γ (1 − terminated) Q'(s', μ'(s')).
        self.ws_actor.input_mut(bs).copy_from_slice(&self.batch.next_states);
        self.actor_target.forward(&mut self.ws_actor, bs);
        concat_columns(
            &self.batch.next_states,
            s,
            self.ws_actor.output(bs),
            a,
            bs,
            self.ws_critic.input_mut(bs),
        );
        self.critic_target.forward(&mut self.ws_critic, bs);
        bellman_targets(
            &self.batch.rewards,
            &self.batch.terminated,
            self.ws_critic.output(bs),
            self.params.gamma,
            &mut self.targets,
        );
        // Critic step on eq. 8.
        let q_loss = critic_loss_grad(
            &self.critic,
            &mut self.ws_critic,
            &self.batch.states,
            &self.batch.actions,
            &self.targets,
            bs,
            &mut self.critic_grad,
        );
        if !q_loss.is_finite() {
            return Err(DdpgError::NonFiniteLoss { which: "q_loss", value: q_loss, update: self.updates });
        }
        check_net("gradient", "critic", &self.critic, &self.critic_grad, self.updates)?;
        let tau = self.params.tau;
        // Adam step and the soft target update θ' ← τθ + (1 − τ)θ' in one pass.
        if !self.critic_adam.step_and_soft_update(
            self.critic.params_mut(),
            &self.critic_grad,
            self.critic_target.params_mut(),
            tau,
        ) {
            check_net("weight", "critic", &self.critic, self.critic.params(), self.updates)?;
        }
        // Actor step on eq. 7 through the updated critic.
        let policy_loss = actor_loss_grad(
            &self.actor,
            &self.critic,
            &mut self.ws_actor,
            &mut self.ws_critic,
            &self.batch.states,
            bs,
            &mut self.dloss_da,
            &mut self.actor_grad,
        );
        if !policy_loss.is_finite() {
            return Err(DdpgError::NonFiniteLoss {
                which: "policy_loss",
                value: policy_loss,
                update: self.updates,
            });
        }
        check_net("gradient", "actor", &self.actor, &self.actor_grad, self.updates)?;
        if !self.actor_adam.step_and_soft_update(
            self.actor.params_mut(),
            &self.actor_grad,
            self.actor_target.params_mut(),
            tau,
        ) {
            check_net("weight", "actor", &self.actor, self.actor.params(), self.updates)?;
        }
        self.updates += 1;
        Ok(Some(UpdateStats::new(q_loss, Some(policy_loss))))
    }

    /// [`rl_core::Agent::observe`] with this crate's error.
    ///
    /// # Errors
    /// Wrong lengths or non-finite values.
    pub fn observe_transition(&mut self, t: &Transition<'_>) -> Result<(), DdpgError> {
        self.replay.push(t)
    }
}

/// `rl_core::Agent` for `$agent` through its inherent methods (`act_into`, `observe_transition`,
/// `update_step`, `save_model`, `load_model`) and fields (`state_dim`, `action_dim`, `explorer`).
macro_rules! delegate_agent {
    ($agent:ty) => {
        impl rl_core::Agent for $agent {
            fn state_dim(&self) -> usize {
                self.state_dim
            }

            fn action_dim(&self) -> usize {
                self.action_dim
            }

            fn begin_episode(&mut self) {
                self.explorer.noise.reset();
            }

            fn act(
                &mut self,
                state: &[rl_core::Real],
                mode: rl_core::Mode,
                rng: &mut dyn rl_core::Rng,
            ) -> Result<Vec<rl_core::Real>, rl_core::AgentError> {
                let mut out = vec![0.0; self.action_dim];
                self.act_into(state, mode, rng, &mut out)?;
                Ok(out)
            }

            fn observe(&mut self, transition: rl_core::Transition<'_>) -> Result<(), rl_core::AgentError> {
                Ok(self.observe_transition(&transition)?)
            }

            fn update(
                &mut self,
                rng: &mut dyn rl_core::Rng,
            ) -> Result<Option<rl_core::UpdateStats>, rl_core::AgentError> {
                Ok(self.update_step(rng)?)
            }

            fn save(&self, dir: &std::path::Path) -> Result<(), rl_core::AgentError> {
                Ok(self.save_model(dir)?)
            }

            fn load(&mut self, dir: &std::path::Path) -> Result<(), rl_core::AgentError> {
                Ok(self.load_model(dir)?)
            }
        }
    };
}
pub(crate) use delegate_agent;

delegate_agent!(Ddpg);

//! The TD3 agent (Fujimoto et al. 2018, Algorithm 1).

use rand::Rng;
use rl_core::{Mode, Real, Transition, UpdateStats};

use crate::adam::Adam;
use crate::error::DdpgError;
use crate::explore::{Explorer, actor_and_critic, check_net};
use crate::mlp::{Mlp, MlpWorkspace};
use crate::noise::standard_normal;
use crate::replay::{Batch, ReplayBuffer};
use crate::td3::params::Td3ValidParams;
use crate::train::{
    actor_loss_grad, concat_columns, critic_loss_grad, smoothed_target_actions, twin_bellman_targets,
};

/// Twin Delayed DDPG (Fujimoto et al. 2018): DDPG's actor μ with two critics Q1, Q2 (each
/// concat(state, action) → hidden ReLU → linear scalar), their three targets, three Adams, replay
/// and exploration noise.
///
/// One [`rl_core::Agent::update`] = one mini-batch:
/// 1. target actions a' = clip(μ'(s') + clip(ε, −c, c), −1, 1), ε ~ N(0, σ̃²) per component
///    (target policy smoothing);
/// 2. y = r + γ (1 − terminated) min(Q1'(s', a'), Q2'(s', a')) (clipped double-Q);
/// 3. an Adam step of each critic on mean (Q_i(s, a) − y)²;
/// 4. on every `policy_delay`-th update only (the 2nd, 4th, … for 2): an actor step on
///    −mean Q1(s, μ(s)) through the *updated* first critic, then the soft update
///    θ' ← τθ + (1 − τ)θ' of all three targets.
///
/// Initialisation as Fujimoto et al.'s reference code and Stable-Baselines3 (PyTorch's default for
/// `nn.Linear`): every layer's weights and biases U(±1/√fan_in), the output layers included; actor
/// first, then critic 1, then critic 2; targets start equal to the online networks.
#[derive(Clone, Debug)]
pub struct Td3 {
    pub(crate) params: Td3ValidParams,
    pub(crate) state_dim: usize,
    pub(crate) action_dim: usize,
    pub(crate) actor: Mlp,
    pub(crate) actor_target: Mlp,
    pub(crate) critic1: Mlp,
    pub(crate) critic1_target: Mlp,
    pub(crate) critic2: Mlp,
    pub(crate) critic2_target: Mlp,
    pub(crate) actor_adam: Adam,
    pub(crate) critic1_adam: Adam,
    pub(crate) critic2_adam: Adam,
    pub(crate) replay: ReplayBuffer,
    pub(crate) explorer: Explorer,
    pub(crate) updates: u64,
    pub(crate) actor_updates: u64,
    ws_actor: MlpWorkspace,
    ws_critic: MlpWorkspace,
    actor_grad: Vec<f32>,
    critic1_grad: Vec<f32>,
    critic2_grad: Vec<f32>,
    dloss_da: Vec<f32>,
    smoothing: Vec<f32>,
    target_actions: Vec<f32>,
    q1_next: Vec<f32>,
    targets: Vec<f32>,
    batch: Batch,
}

/// PyTorch's `nn.Linear` bound for the output layer of `m`: 1/√(its fan-in).
fn output_bound(m: &Mlp) -> f32 {
    1.0 / (m.sizes()[m.n_layers() - 1] as f32).sqrt()
}

impl Td3 {
    /// Builds an agent, drawing the initial weights from `rng` (actor, critic 1, critic 2); the
    /// targets start equal to the online networks.
    ///
    /// # Errors
    /// [`DdpgError::ZeroDim`] for a state or action dimension of 0.
    pub fn new(
        params: Td3ValidParams,
        state_dim: usize,
        action_dim: usize,
        rng: &mut dyn Rng,
    ) -> Result<Self, DdpgError> {
        let (mut actor, mut critic1) = actor_and_critic(&params.hidden, state_dim, action_dim)?;
        let mut critic2 = critic1.clone();
        for m in [&mut actor, &mut critic1, &mut critic2] {
            let bound = output_bound(m);
            m.init_uniform(rng, bound);
        }
        let (b1, b2, eps) = (params.adam_beta1, params.adam_beta2, params.adam_eps);
        let adam = |m: &Mlp, lr| Adam::new(m.n_params(), lr, b1, b2, eps);
        let bs = params.batch_size;
        Ok(Self {
            replay: ReplayBuffer::new(params.replay_capacity, state_dim, action_dim)?,
            explorer: Explorer::new(&params.noise, &actor),
            ws_actor: actor.workspace(bs),
            ws_critic: critic1.workspace(bs),
            actor_grad: vec![0.0; actor.n_params()],
            critic1_grad: vec![0.0; critic1.n_params()],
            critic2_grad: vec![0.0; critic2.n_params()],
            dloss_da: vec![0.0; action_dim * bs],
            smoothing: vec![0.0; action_dim * bs],
            target_actions: vec![0.0; action_dim * bs],
            q1_next: vec![0.0; bs],
            targets: vec![0.0; bs],
            batch: Batch::new(bs, state_dim, action_dim),
            actor_adam: adam(&actor, params.actor_lr),
            critic1_adam: adam(&critic1, params.critic_lr),
            critic2_adam: adam(&critic2, params.critic_lr),
            actor_target: actor.clone(),
            critic1_target: critic1.clone(),
            critic2_target: critic2.clone(),
            actor,
            critic1,
            critic2,
            params,
            state_dim,
            action_dim,
            updates: 0,
            actor_updates: 0,
        })
    }

    /// The checked parameters.
    pub fn params(&self) -> &Td3ValidParams {
        &self.params
    }

    /// The online actor μ.
    pub fn actor(&self) -> &Mlp {
        &self.actor
    }

    /// The target actor μ'.
    pub fn actor_target(&self) -> &Mlp {
        &self.actor_target
    }

    /// Online critic `i` (1 or 2); the actor is trained through critic 1.
    ///
    /// # Panics
    /// If `i` is not 1 or 2.
    pub fn critic(&self, i: usize) -> &Mlp {
        match i {
            1 => &self.critic1,
            2 => &self.critic2,
            _ => panic!("TD3 has critics 1 and 2, not {i}"),
        }
    }

    /// Target critic `i` (1 or 2).
    ///
    /// # Panics
    /// If `i` is not 1 or 2.
    pub fn critic_target(&self, i: usize) -> &Mlp {
        match i {
            1 => &self.critic1_target,
            2 => &self.critic2_target,
            _ => panic!("TD3 has target critics 1 and 2, not {i}"),
        }
    }

    /// The actor's optimiser.
    pub fn actor_adam(&self) -> &Adam {
        &self.actor_adam
    }

    /// The optimiser of critic `i` (1 or 2).
    ///
    /// # Panics
    /// If `i` is not 1 or 2.
    pub fn critic_adam(&self, i: usize) -> &Adam {
        match i {
            1 => &self.critic1_adam,
            2 => &self.critic2_adam,
            _ => panic!("TD3 has critic optimisers 1 and 2, not {i}"),
        }
    }

    /// The replay buffer.
    pub fn replay(&self) -> &ReplayBuffer {
        &self.replay
    }

    /// Explore actions chosen so far (the first `warmup_steps` are uniform random).
    pub fn explore_steps(&self) -> u64 {
        self.explorer.explore_steps
    }

    /// Updates done so far (each trains both critics).
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Updates that also trained the actor and soft-updated the targets.
    pub fn actor_updates(&self) -> u64 {
        self.actor_updates
    }

    /// Action components that μ(s) + noise pushed outside [−1, 1] and that were clipped.
    pub fn clipped_actions(&self) -> u64 {
        self.explorer.clipped_actions
    }

    /// [`rl_core::Agent::act`] into a caller's buffer (no allocation); the same rule as DDPG's.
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

    /// One update (see [`Td3`]); `Ok(None)` until `warmup_steps` explore actions were taken and
    /// the replay holds at least `batch_size` transitions. Random draws, all from `rng`, in this
    /// order: the batch indices (as [`ReplayBuffer::sample`]), then one standard normal
    /// ([`standard_normal`]) per target-action component, sample by sample. No allocation after
    /// the first call (except on the error path).
    ///
    /// # Errors
    /// A non-finite critic loss (checked for both critics before anything changes), a non-finite
    /// gradient (checked before that network's step) or weight (after it), or a non-finite
    /// policy loss (checked after the critic steps, before the actor's), named by network, layer and
    /// tensor.
    pub fn update_step(&mut self, rng: &mut dyn Rng) -> Result<Option<UpdateStats>, DdpgError> {
        let bs = self.params.batch_size;
        if self.explorer.explore_steps < self.params.warmup_steps || self.replay.len() < bs {
            return Ok(None);
        }
        self.replay.sample(rng, &mut self.batch)?;
        let (s, a) = (self.state_dim, self.action_dim);
        let sigma = self.params.target_noise;
        for e in &mut self.smoothing {
            *e = (sigma * standard_normal(rng)) as f32;
        }
        // a' = clip(μ'(s') + clip(ε, −c, c), −1, 1).
        self.ws_actor.input_mut(bs).copy_from_slice(&self.batch.next_states);
        self.actor_target.forward(&mut self.ws_actor, bs);
        smoothed_target_actions(
            self.ws_actor.output(bs),
            &self.smoothing,
            self.params.target_noise_clip as f32,
            &mut self.target_actions,
        );
        // y = r + γ (1 − terminated) min(Q1'(s', a'), Q2'(s', a')); both target critics read the
        // same input block.
        concat_columns(&self.batch.next_states, s, &self.target_actions, a, bs, self.ws_critic.input_mut(bs));
        self.critic1_target.forward(&mut self.ws_critic, bs);
        self.q1_next.copy_from_slice(self.ws_critic.output(bs));
        self.critic2_target.forward(&mut self.ws_critic, bs);
        twin_bellman_targets(
            &self.batch.rewards,
            &self.batch.terminated,
            &self.q1_next,
            self.ws_critic.output(bs),
            self.params.gamma,
            &mut self.targets,
        );
        let (states, actions, targets) = (&self.batch.states, &self.batch.actions, &self.targets);
        let q_loss = critic_loss_grad(
            &self.critic1,
            &mut self.ws_critic,
            states,
            actions,
            targets,
            bs,
            &mut self.critic1_grad,
        );
        let q2_loss = critic_loss_grad(
            &self.critic2,
            &mut self.ws_critic,
            states,
            actions,
            targets,
            bs,
            &mut self.critic2_grad,
        );
        for (which, value) in [("q_loss", q_loss), ("q2_loss", q2_loss)] {
            if !value.is_finite() {
                return Err(DdpgError::NonFiniteLoss { which, value, update: self.updates });
            }
        }
        let update = self.updates;
        check_net("gradient", "critic1", &self.critic1, &self.critic1_grad, update)?;
        check_net("gradient", "critic2", &self.critic2, &self.critic2_grad, update)?;
        // The actor and the targets follow on every policy_delay-th update (1-based), as
        // `total_it % policy_freq == 0` in Fujimoto et al.'s code.
        let delayed = (self.updates + 1).is_multiple_of(self.params.policy_delay);
        let tau = self.params.tau;
        for (net, mlp, adam, grad, target) in [
            (
                "critic1",
                &mut self.critic1,
                &mut self.critic1_adam,
                &self.critic1_grad,
                &mut self.critic1_target,
            ),
            (
                "critic2",
                &mut self.critic2,
                &mut self.critic2_adam,
                &self.critic2_grad,
                &mut self.critic2_target,
            ),
        ] {
            let finite = if delayed {
                adam.step_and_soft_update(mlp.params_mut(), grad, target.params_mut(), tau)
            } else {
                adam.step(mlp.params_mut(), grad)
            };
            if !finite {
                check_net("weight", net, mlp, mlp.params(), update)?;
            }
        }
        let mut policy_loss = None;
        if delayed {
            let loss = actor_loss_grad(
                &self.actor,
                &self.critic1,
                &mut self.ws_actor,
                &mut self.ws_critic,
                &self.batch.states,
                bs,
                &mut self.dloss_da,
                &mut self.actor_grad,
            );
            if !loss.is_finite() {
                return Err(DdpgError::NonFiniteLoss { which: "policy_loss", value: loss, update });
            }
            check_net("gradient", "actor", &self.actor, &self.actor_grad, update)?;
            if !self.actor_adam.step_and_soft_update(
                self.actor.params_mut(),
                &self.actor_grad,
                self.actor_target.params_mut(),
                tau,
            ) {
                check_net("weight", "actor", &self.actor, self.actor.params(), update)?;
            }
            self.actor_updates += 1;
            policy_loss = Some(loss);
        }
        self.updates += 1;
        let mut stats = UpdateStats::new(q_loss, policy_loss);
        stats.extra.push("q2_loss", q2_loss);
        Ok(Some(stats))
    }

    /// [`rl_core::Agent::observe`] with this crate's error.
    ///
    /// # Errors
    /// Wrong lengths or non-finite values.
    pub fn observe_transition(&mut self, t: &Transition<'_>) -> Result<(), DdpgError> {
        self.replay.push(t)
    }
}

crate::agent::delegate_agent!(Td3);

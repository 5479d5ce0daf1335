//! The TD3 agent (Fujimoto et al. 2018, Algorithm 1).

use rand::Rng;
use rl_core::UpdateStats;

use crate::actor_critic::{ActorCritic, CRITIC1, CRITIC2, actor_critic_api};
use crate::adam::Adam;
use crate::error::DdpgError;
use crate::mlp::Mlp;
use crate::noise::standard_normal;
use crate::params::DdpgValidParams;
use crate::td3::checkpoint::LAYOUT;
use crate::td3::params::Td3ValidParams;
use crate::train::{concat_columns, smoothed_target_actions, twin_bellman_targets};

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
    params: Td3ValidParams,
    pub(crate) core: ActorCritic<2>,
    /// Updates that also trained the actor and soft-updated the targets.
    pub(crate) actor_updates: u64,
    smoothing: Vec<f32>,
    target_actions: Vec<f32>,
    q1_next: Vec<f32>,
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
        let shared = DdpgValidParams::shared_of(&params);
        let critics = [&CRITIC1, &CRITIC2];
        let core = ActorCritic::new(shared, state_dim, action_dim, critics, output_bound, rng)?;
        let n = action_dim * params.batch_size;
        Ok(Self {
            smoothing: vec![0.0; n],
            target_actions: vec![0.0; n],
            q1_next: vec![0.0; params.batch_size],
            params,
            core,
            actor_updates: 0,
        })
    }

    /// The checked parameters.
    pub fn params(&self) -> &Td3ValidParams {
        &self.params
    }

    /// Online critic `i` (1 or 2); the actor is trained through critic 1.
    ///
    /// # Panics
    /// If `i` is not 1 or 2.
    pub fn critic(&self, i: usize) -> &Mlp {
        &self.core.critic(i, "critics").net
    }

    /// Target critic `i` (1 or 2).
    ///
    /// # Panics
    /// If `i` is not 1 or 2.
    pub fn critic_target(&self, i: usize) -> &Mlp {
        &self.core.critic(i, "target critics").target
    }

    /// The optimiser of critic `i` (1 or 2).
    ///
    /// # Panics
    /// If `i` is not 1 or 2.
    pub fn critic_adam(&self, i: usize) -> &Adam {
        &self.core.critic(i, "critic optimisers").adam
    }

    /// Updates that also trained the actor and soft-updated the targets.
    pub fn actor_updates(&self) -> u64 {
        self.actor_updates
    }

    /// One update (see [`Td3`]); `Ok(None)` until `warmup_steps` explore actions were taken and
    /// the replay holds at least `batch_size` transitions. Random draws, all from `rng`, in this
    /// order: the batch indices (as [`crate::ReplayBuffer::sample`]), then one standard normal
    /// ([`standard_normal`]) per target-action component, sample by sample. No allocation after
    /// the first call (except on the error path).
    ///
    /// # Errors
    /// A non-finite critic loss (checked for both critics before anything changes), a non-finite
    /// gradient (checked before that network's step) or weight (after it), or a non-finite
    /// policy loss (checked after the critic steps, before the actor's), named by network, layer and
    /// tensor.
    pub fn update_step(&mut self, rng: &mut dyn Rng) -> Result<Option<UpdateStats>, DdpgError> {
        let ac = &mut self.core;
        if !ac.sample(rng)? {
            return Ok(None);
        }
        let sigma = self.params.target_noise;
        for e in &mut self.smoothing {
            *e = (sigma * standard_normal(rng)) as f32;
        }
        // a' = clip(μ'(s') + clip(ε, −c, c), −1, 1).
        let bs = ac.target_policy();
        let clip = self.params.target_noise_clip as f32;
        smoothed_target_actions(ac.ws_actor.output(bs), &self.smoothing, clip, &mut self.target_actions);
        // y = r + γ (1 − terminated) min(Q1'(s', a'), Q2'(s', a')); both target critics read the
        // same input block.
        let (b, s, a) = (&ac.batch, ac.state_dim, ac.action_dim);
        concat_columns(&b.next_states, s, &self.target_actions, a, bs, ac.ws_critic.input_mut(bs));
        let [critic1, critic2] = &ac.critics;
        critic1.target.forward(&mut ac.ws_critic, bs);
        self.q1_next.copy_from_slice(ac.ws_critic.output(bs));
        critic2.target.forward(&mut ac.ws_critic, bs);
        let (q2_next, gamma) = (ac.ws_critic.output(bs), ac.params.gamma);
        twin_bellman_targets(&b.rewards, &b.terminated, &self.q1_next, q2_next, gamma, &mut ac.targets);
        // Both critics step at every update; the actor and the targets follow on every
        // policy_delay-th update (1-based), as `total_it % policy_freq == 0` in Fujimoto et al.'s
        // code.
        let delayed = (ac.updates + 1).is_multiple_of(self.params.policy_delay);
        let stats = ac.train(delayed)?;
        self.actor_updates += u64::from(delayed);
        Ok(Some(stats))
    }
}

actor_critic_api!(Td3, algorithm: "td3", layout: LAYOUT, nets: "`actor`, `critic1`, `critic2`");

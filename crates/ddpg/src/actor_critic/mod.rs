//! The actor-critic core DDPG and TD3 share: the actor μ with its target and optimiser, `C` critics
//! likewise, the replay ring, the explorer (noise, warm-up, clipping), the update counter, the
//! workspaces, and the update around an algorithm's Bellman targets (docs/DESIGN.md §4).
//!
//! An agent computes its targets y into [`ActorCritic::targets`] from a batch drawn by
//! [`ActorCritic::sample`], then [`ActorCritic::train`] does the rest: the critic steps, and on the
//! updates the agent says, the actor step and the soft updates.

mod api;
mod net;
mod state;

pub(crate) use api::actor_critic_api;
pub(crate) use net::{CRITIC, CRITIC1, CRITIC2, NetNames, TrainedNet};
pub(crate) use state::StateFormat;

use rand::Rng;
use rl_core::UpdateStats;

use crate::error::DdpgError;
use crate::explore::{Explorer, actor_and_critic};
use crate::mlp::{Mlp, MlpWorkspace};
use crate::params::DdpgValidParams;
use crate::replay::{Batch, ReplayBuffer};
use crate::train::{actor_loss_grad, critic_loss_grad};

/// The parts of an actor-critic agent with `C` critics; the actor is trained through the first.
#[derive(Clone, Debug)]
pub(crate) struct ActorCritic<const C: usize> {
    /// The hyper-parameters both agents have (TD3's shared fields).
    pub(crate) params: DdpgValidParams,
    pub(crate) state_dim: usize,
    pub(crate) action_dim: usize,
    pub(crate) actor: TrainedNet,
    pub(crate) critics: [TrainedNet; C],
    pub(crate) replay: ReplayBuffer,
    pub(crate) explorer: Explorer,
    /// Updates done so far.
    pub(crate) updates: u64,
    /// The actor's batch workspace (μ'(s') after [`ActorCritic::target_policy`]).
    pub(crate) ws_actor: MlpWorkspace,
    /// The critics' batch workspace, shared by all critics and their targets.
    pub(crate) ws_critic: MlpWorkspace,
    /// The Bellman targets y of the current update, written by the agent.
    pub(crate) targets: Vec<f32>,
    /// The current mini-batch.
    pub(crate) batch: Batch,
    dloss_da: Vec<f32>,
}

impl<const C: usize> ActorCritic<C> {
    /// Builds the networks and draws their initial weights from `rng`: the actor first, then the
    /// critics in order, each layer U(±1/√fan_in) but the last, U(±`final_bound(net)`); the
    /// targets start equal to the online networks.
    ///
    /// # Errors
    /// [`DdpgError::ZeroDim`] for a state or action dimension of 0.
    pub(crate) fn new(
        params: DdpgValidParams,
        state_dim: usize,
        action_dim: usize,
        critics: [&'static NetNames; C],
        final_bound: fn(&Mlp) -> f32,
        rng: &mut dyn Rng,
    ) -> Result<Self, DdpgError> {
        let (mut actor, critic) = actor_and_critic(&params.hidden, state_dim, action_dim)?;
        actor.init_uniform(rng, final_bound(&actor));
        let critics = critics.map(|names| {
            let mut net = critic.clone();
            net.init_uniform(rng, final_bound(&net));
            TrainedNet::new(names, net, params.critic_lr, &params)
        });
        let bs = params.batch_size;
        Ok(Self {
            replay: ReplayBuffer::new(params.replay_capacity, state_dim, action_dim)?,
            explorer: Explorer::new(&params.noise, &actor),
            ws_actor: actor.workspace(bs),
            ws_critic: critic.workspace(bs),
            dloss_da: vec![0.0; action_dim * bs],
            targets: vec![0.0; bs],
            batch: Batch::new(bs, state_dim, action_dim),
            actor: TrainedNet::new(&net::ACTOR, actor, params.actor_lr, &params),
            critics,
            params,
            state_dim,
            action_dim,
            updates: 0,
        })
    }

    /// The actor, then the critics.
    pub(crate) fn nets(&self) -> impl Iterator<Item = &TrainedNet> {
        std::iter::once(&self.actor).chain(&self.critics)
    }

    /// The actor, then the critics.
    pub(crate) fn nets_mut(&mut self) -> impl Iterator<Item = &mut TrainedNet> {
        std::iter::once(&mut self.actor).chain(&mut self.critics)
    }

    /// Critic `i` counted from 1, as TD3's accessors take it.
    ///
    /// # Panics
    /// If there is no critic `i`; the message says there are critics 1 to `C`, as `what`.
    pub(crate) fn critic(&self, i: usize, what: &str) -> &TrainedNet {
        match i.checked_sub(1).and_then(|k| self.critics.get(k)) {
            Some(c) => c,
            None => panic!("TD3 has {what} 1 and {C}, not {i}"),
        }
    }

    /// Starts an update: `false`, drawing nothing, until `warmup_steps` explore actions were taken
    /// and the replay holds `batch_size` transitions; otherwise a mini-batch is sampled (its
    /// indices drawn from `rng`, as [`ReplayBuffer::sample`]) into [`ActorCritic::batch`].
    ///
    /// # Errors
    /// Those of [`ReplayBuffer::sample`].
    pub(crate) fn sample(&mut self, rng: &mut dyn Rng) -> Result<bool, DdpgError> {
        let bs = self.params.batch_size;
        if self.explorer.explore_steps < self.params.warmup_steps || self.replay.len() < bs {
            return Ok(false);
        }
        self.replay.sample(rng, &mut self.batch)?;
        Ok(true)
    }

    /// μ'(s') of the batch's next states into the actor workspace's output (action_dim × batch);
    /// returns the batch size.
    pub(crate) fn target_policy(&mut self) -> usize {
        let bs = self.params.batch_size;
        self.ws_actor.input_mut(bs).copy_from_slice(&self.batch.next_states);
        self.actor.target.forward(&mut self.ws_actor, bs);
        bs
    }

    /// The rest of an update once [`ActorCritic::targets`] holds y:
    /// 1. each critic's loss mean (Q_i(s, a) − y)² (eq. 8) and gradient; all losses, then all
    ///    gradients are checked before any step;
    /// 2. an Adam step of each critic, fused with the soft update of its target when `delayed`;
    /// 3. when `delayed`, an actor step on −mean Q_1(s, μ(s)) (eq. 7) through the *updated* first
    ///    critic, fused with the soft update of the actor's target.
    ///
    /// The update counter counts up. The stats hold the first critic's loss as `q_loss`, the
    /// policy loss when the actor stepped, and the other critics' losses as extras ("q2_loss").
    ///
    /// # Errors
    /// A non-finite loss (a critic's: nothing changed; the policy loss: the critics stepped), or a
    /// non-finite gradient (that network and those after it did not step) or weight after a step,
    /// named by network, layer and tensor.
    pub(crate) fn train(&mut self, delayed: bool) -> Result<UpdateStats, DdpgError> {
        let bs = self.params.batch_size;
        let update = self.updates;
        let (states, actions, targets) = (&self.batch.states, &self.batch.actions, &self.targets);
        let mut q_losses = [0.0; C];
        for (c, loss) in self.critics.iter_mut().zip(&mut q_losses) {
            *loss = critic_loss_grad(&c.net, &mut self.ws_critic, states, actions, targets, bs, &mut c.grad);
        }
        for (c, &value) in self.critics.iter().zip(&q_losses) {
            if !value.is_finite() {
                return Err(DdpgError::NonFiniteLoss { which: c.names.loss, value, update });
            }
        }
        for c in &self.critics {
            c.check_grad(update)?;
        }
        let tau = self.params.tau;
        for c in &mut self.critics {
            c.step(delayed.then_some(tau), update)?;
        }
        let policy_loss = if delayed {
            let loss = actor_loss_grad(
                &self.actor.net,
                &self.critics[0].net,
                &mut self.ws_actor,
                &mut self.ws_critic,
                &self.batch.states,
                bs,
                &mut self.dloss_da,
                &mut self.actor.grad,
            );
            if !loss.is_finite() {
                return Err(DdpgError::NonFiniteLoss { which: self.actor.names.loss, value: loss, update });
            }
            self.actor.check_grad(update)?;
            self.actor.step(Some(tau), update)?;
            Some(loss)
        } else {
            None
        };
        self.updates += 1;
        let mut stats = UpdateStats::new(q_losses[0], policy_loss);
        for (c, &q) in self.critics.iter().zip(&q_losses).skip(1) {
            stats.extra.push(c.names.loss, q);
        }
        Ok(stats)
    }
}

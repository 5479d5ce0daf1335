//! The agent trait.

use std::path::Path;

use crate::{AgentError, Persist, Real, Rng};

/// How an agent chooses its action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Mode {
    /// Training: with exploration noise (or uniform random actions during warm-up).
    Explore,
    /// Evaluation: the deterministic policy.
    Greedy,
}

/// One stored experience (s, a, r, s', terminated); truncation is not stored, so it bootstraps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition<'a> {
    /// State the action was taken in.
    pub state: &'a [Real],
    /// Action taken, in [-1, 1].
    pub action: &'a [Real],
    /// Reward the agent learns from (shaped, for the curiosity arm); f64 like [`crate::Step::reward`],
    /// so rewards have one type from the environment to the agent (which may store it narrower).
    pub reward: f64,
    /// State reached.
    pub next_state: &'a [Real],
    /// The step was a true end (no bootstrapping from `next_state`).
    pub terminated: bool,
}

/// Losses of one update (q_loss eq. 8, policy_loss = −mean Q(s, μ(s)), eq. 7), plus named extras.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateStats {
    /// Mean squared Bellman error of the critic (TD3: of the first critic).
    pub q_loss: f64,
    /// Negative mean critic value of the policy's actions; `None` when this update did not train
    /// the actor (TD3's delayed actor updates).
    pub policy_loss: Option<f64>,
    /// Further named losses of this update (TD3: `q2_loss`), in a fixed order per agent.
    pub extra: ExtraLosses,
}

impl UpdateStats {
    /// Stats with a critic and an actor loss and no extras.
    pub fn new(q_loss: f64, policy_loss: Option<f64>) -> Self {
        Self { q_loss, policy_loss, extra: ExtraLosses::default() }
    }
}

/// The losses of the updates since the last record, summed, and their means.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UpdateSums {
    /// Sum of `q_loss`.
    pub q_sum: f64,
    /// Sum of `policy_loss` over the updates that trained the actor.
    pub p_sum: f64,
    /// Updates summed.
    pub n_updates: u64,
    /// Updates that trained the actor (all of DDPG's; every `policy_delay`-th of TD3's).
    pub n_policy: u64,
    /// The extra losses: name, sum, count.
    pub extra: Vec<(String, f64, u64)>,
}

/// Means of [`UpdateSums`]: `None` where nothing was summed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UpdateMeans {
    /// Mean `q_loss`.
    pub q_loss: Option<f64>,
    /// Mean `policy_loss`.
    pub policy_loss: Option<f64>,
    /// Mean of each extra loss, in the order they first appeared.
    pub extra: Vec<(String, f64)>,
}

impl UpdateSums {
    /// Adds one update's losses.
    pub fn add(&mut self, u: &UpdateStats) {
        self.q_sum += u.q_loss;
        self.n_updates += 1;
        if let Some(p) = u.policy_loss {
            self.p_sum += p;
            self.n_policy += 1;
        }
        for (name, v) in u.extra.iter() {
            match self.extra.iter_mut().find(|e| e.0 == name) {
                Some(e) => (e.1, e.2) = (e.1 + v, e.2 + 1),
                None => self.extra.push((name.to_string(), v, 1)),
            }
        }
    }

    /// The means so far, and a fresh start for the next record.
    pub fn take_means(&mut self) -> UpdateMeans {
        let mean = |s: f64, n: u64| if n == 0 { None } else { Some(s / n as f64) };
        let s = std::mem::take(self);
        UpdateMeans {
            q_loss: mean(s.q_sum, s.n_updates),
            policy_loss: mean(s.p_sum, s.n_policy),
            extra: s.extra.into_iter().map(|(name, sum, n)| (name, sum / n as f64)).collect(),
        }
    }
}

/// Up to [`ExtraLosses::CAPACITY`] named losses, stored inline (an update never allocates).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExtraLosses {
    items: [(&'static str, f64); ExtraLosses::CAPACITY],
    len: usize,
}

impl ExtraLosses {
    /// How many extra losses fit.
    pub const CAPACITY: usize = 4;

    /// Appends `name = value`.
    ///
    /// # Panics
    /// When [`ExtraLosses::CAPACITY`] losses are already stored (a programming error of the agent).
    pub fn push(&mut self, name: &'static str, value: f64) {
        assert!(self.len < Self::CAPACITY, "ExtraLosses holds at most {} losses", Self::CAPACITY);
        self.items[self.len] = (name, value);
        self.len += 1;
    }

    /// The stored `(name, value)` pairs, in the order they were pushed.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        self.items[..self.len].iter().copied()
    }

    /// Number of stored losses.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No losses stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// A learning agent over continuous states and actions in [-1, 1].
pub trait Agent: Persist + Send {
    /// Length of the states it takes.
    fn state_dim(&self) -> usize;
    /// Length of the actions it returns.
    fn action_dim(&self) -> usize;
    /// Called at every episode start: resets per-episode state such as Ornstein-Uhlenbeck noise.
    fn begin_episode(&mut self);
    /// Chooses an action for `state`; randomness comes only from `rng`.
    ///
    /// # Errors
    /// A state of the wrong length or with a non-finite value.
    fn act(&mut self, state: &[Real], mode: Mode, rng: &mut dyn Rng) -> Result<Vec<Real>, AgentError>;
    /// Stores one transition.
    ///
    /// # Errors
    /// Wrong lengths or non-finite values in the transition.
    fn observe(&mut self, transition: Transition<'_>) -> Result<(), AgentError>;
    /// One learning step; `Ok(None)` while warming up.
    ///
    /// # Errors
    /// Non-finite losses, gradients or weights (training never continues on garbage).
    fn update(&mut self, rng: &mut dyn Rng) -> Result<Option<UpdateStats>, AgentError>;
    /// Writes the trained model (for users, not for resuming) into `dir`.
    ///
    /// # Errors
    /// I/O failures.
    fn save(&self, dir: &Path) -> Result<(), AgentError>;
    /// Loads a model written by [`Agent::save`].
    ///
    /// # Errors
    /// I/O failures or a model of another shape or format version.
    fn load(&mut self, dir: &Path) -> Result<(), AgentError>;
}

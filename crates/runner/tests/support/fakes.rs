//! Small fake components with hand-known behaviour, built through the runner's `Factory` traits.
#![allow(dead_code, unreachable_pub)]

use std::io::{Read, Write};
use std::path::Path;
use std::sync::{Arc, Mutex};

use curiosity::{CuriosityParams, PrototypeCuriosity, RewardShaper};
use rl_core::persist::{read_value, write_value};
use rl_core::rng::RlRng;
use rl_core::{
    Agent, AgentError, ClusterError, Clusterer, Env, EnvError, EnvSpec, Mode, Persist, PersistError, Real,
    Resonance, Rng, Step, StepInfo, Transition, UpdateStats,
};

use runner::{EnvFactory, Factory, RunnerError};

/// What the fakes saw.
#[derive(Clone, Default)]
pub struct Log {
    pub transitions: Arc<Mutex<Vec<Tr>>>,
    pub learns: Arc<Mutex<usize>>,
    pub classifies: Arc<Mutex<usize>>,
    /// The match value Grid reports while learning (default 0.5).
    pub match_value: Arc<Mutex<Option<Real>>>,
    /// Recorder behaves like TD3: policy_loss on even updates only, and an extra `q2_loss` = 10k.
    pub delayed: Arc<Mutex<bool>>,
}

/// An owned transition.
#[derive(Clone, Debug, PartialEq)]
pub struct Tr {
    pub state: Vec<Real>,
    pub reward: f64,
    pub next_state: Vec<Real>,
    pub terminated: bool,
}

#[derive(Clone, Copy, PartialEq)]
pub enum Kind {
    Plain,
    Curious,
}

/// Observation x_t = 2t (bounds [0, 10]); collision (reward 0, terminated) at t = 7.
pub struct Line {
    spec: EnvSpec,
    t: u32,
    running: bool,
}

impl Persist for Line {
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        write_value(w, &(self.t, self.running))
    }
    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        (self.t, self.running) = read_value(r, "line")?;
        Ok(())
    }
}

impl Env for Line {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, _seed: Option<u64>) -> Result<Vec<Real>, EnvError> {
        self.t = 0;
        self.running = true;
        Ok(vec![0.0])
    }
    fn step(&mut self, action: &[Real]) -> Result<Step, EnvError> {
        if !self.running {
            return Err(EnvError::NotRunning);
        }
        let mut a = [0.0];
        rl_core::check_action(action, 1, &mut a)?;
        self.t += 1;
        let collision = self.t == 7;
        self.running = !collision;
        Ok(Step {
            obs: vec![2.0 * self.t as Real],
            reward: if collision { 0.0 } else { 1.0 },
            terminated: collision,
            truncated: false,
            info: StepInfo { collision, action_clipped: 0, backend_restart: false },
        })
    }
}

/// Category = floor(4u) (max 3), prototype (c/4, 1 − c/4), match 0.5; categories appear as seen.
pub struct Grid {
    seen: Vec<usize>,
    log: Log,
}

impl Grid {
    fn cat(x: &[Real]) -> usize {
        ((x[0] * 4.0).floor() as usize).min(3)
    }
}

impl Persist for Grid {
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        write_value(w, &self.seen)
    }
    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        self.seen = read_value(r, "grid")?;
        Ok(())
    }
}

impl Clusterer for Grid {
    fn input_dim(&self) -> usize {
        1
    }
    fn state_dim(&self) -> usize {
        2
    }
    fn encode(&self, x: &[Real], out: &mut [Real]) -> Result<(), ClusterError> {
        out[0] = x[0];
        out[1] = 1.0 - x[0];
        Ok(())
    }
    fn learn(&mut self, x: &[Real]) -> Result<Resonance, ClusterError> {
        *self.log.learns.lock().unwrap() += 1;
        let c = Self::cat(x);
        let created = !self.seen.contains(&c);
        if created {
            self.seen.push(c);
        }
        let match_value = self.log.match_value.lock().unwrap().unwrap_or(0.5);
        Ok(Resonance { category: c, match_value, created, resonant: true })
    }
    fn classify(&self, x: &[Real]) -> Result<Resonance, ClusterError> {
        *self.log.classifies.lock().unwrap() += 1;
        Ok(Resonance { category: Self::cat(x), match_value: 0.5, created: false, resonant: true })
    }
    fn write_prototype(&self, category: usize, out: &mut [Real]) -> Result<(), ClusterError> {
        let c = category as Real;
        out[0] = c / 4.0;
        out[1] = 1.0 - c / 4.0;
        Ok(())
    }
    fn n_categories(&self) -> usize {
        self.seen.len()
    }
}

/// Acts with a = 0 (greedy) or a uniform draw (explore); update k ≥ 1 (from the 3rd observe on)
/// reports q_loss = k and policy_loss = −k (`Log::delayed`: −k on even k only, and q2_loss = 10k).
pub struct Recorder {
    dim: usize,
    observed: u64,
    updates: u64,
    log: Log,
}

impl Persist for Recorder {
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        write_value(w, &(self.observed, self.updates))
    }
    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        (self.observed, self.updates) = read_value(r, "recorder")?;
        Ok(())
    }
}

impl Agent for Recorder {
    fn state_dim(&self) -> usize {
        self.dim
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn begin_episode(&mut self) {}
    fn act(&mut self, _s: &[Real], mode: Mode, rng: &mut dyn Rng) -> Result<Vec<Real>, AgentError> {
        Ok(vec![if mode == Mode::Explore { (rng.next_u32() % 100) as Real / 100.0 } else { 0.0 }])
    }
    fn observe(&mut self, t: Transition<'_>) -> Result<(), AgentError> {
        self.observed += 1;
        self.log.transitions.lock().unwrap().push(Tr {
            state: t.state.to_vec(),
            reward: t.reward,
            next_state: t.next_state.to_vec(),
            terminated: t.terminated,
        });
        Ok(())
    }
    fn update(&mut self, _rng: &mut dyn Rng) -> Result<Option<UpdateStats>, AgentError> {
        if self.observed < 3 {
            return Ok(None);
        }
        self.updates += 1;
        let k = self.updates as f64;
        if !*self.log.delayed.lock().unwrap() {
            return Ok(Some(UpdateStats::new(k, Some(-k))));
        }
        let mut u = UpdateStats::new(k, self.updates.is_multiple_of(2).then_some(-k));
        u.extra.push("q2_loss", 10.0 * k);
        Ok(Some(u))
    }
    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        std::fs::write(dir.join("model"), b"x").map_err(|e| AgentError::Backend(Box::new(e)))
    }
    fn load(&mut self, dir: &Path) -> Result<(), AgentError> {
        std::fs::read(dir.join("model")).map(|_| ()).map_err(|e| AgentError::Backend(Box::new(e)))
    }
}

pub struct FakeFactory {
    pub log: Log,
    pub kinds: Vec<Kind>,
}

/// The fake environments: `Line` everywhere, one generalization layout `one`.
pub struct FakeEnvs;

impl EnvFactory for FakeEnvs {
    fn train_env(
        &self,
        _run: &rl_core::experiment::RunContext<'_>,
    ) -> Result<Box<dyn Env>, runner::BuildError> {
        let spec = EnvSpec::new(1, 1, vec![0.0], vec![10.0]).unwrap();
        Ok(Box::new(Line { spec, t: 0, running: false }))
    }
    fn eval_env(
        &self,
        run: &rl_core::experiment::RunContext<'_>,
    ) -> Result<Box<dyn Env>, runner::BuildError> {
        self.train_env(run)
    }
    fn layouts(&self) -> Vec<String> {
        vec!["one".into()]
    }
    fn layout_env(
        &self,
        _layout: &str,
        run: &rl_core::experiment::RunContext<'_>,
    ) -> Result<Box<dyn Env>, runner::BuildError> {
        self.train_env(run)
    }
}

impl Factory for FakeFactory {
    fn env(&self) -> &dyn EnvFactory {
        &FakeEnvs
    }
    fn agent(
        &self,
        _arm: usize,
        state_dim: usize,
        _a: usize,
        _init: &mut RlRng,
    ) -> Result<Box<dyn Agent>, RunnerError> {
        Ok(Box::new(Recorder { dim: state_dim, observed: 0, updates: 0, log: self.log.clone() }))
    }
    fn clusterer(&self, arm: usize, _input_dim: usize) -> Result<Option<Box<dyn Clusterer>>, RunnerError> {
        Ok(match self.kinds[arm] {
            Kind::Plain => None,
            Kind::Curious => Some(Box::new(Grid { seen: Vec::new(), log: self.log.clone() })),
        })
    }
    fn shaper(&self, arm: usize) -> Result<Option<Box<dyn RewardShaper>>, RunnerError> {
        Ok(match self.kinds[arm] {
            Kind::Plain => None,
            Kind::Curious => {
                Some(Box::new(PrototypeCuriosity::new(CuriosityParams::default().check().unwrap())))
            }
        })
    }
}

//! The environment: kinematics, reward eq. 13, termination and truncation, start jitter, Persist.

use std::io::{Read, Write};

use rand::{Rng, SeedableRng};
use rl_core::persist::{read_header, read_value, write_header, write_value};
use rl_core::rng::{RlRng, stream_seed};
use rl_core::{Env, EnvError, EnvSpec, PersistError, Real, Step, StepInfo, check_action};

use crate::Sim2dError;
use crate::config::{Jitter, Physics};
use crate::geometry::{N_RAYS, Pose, START_POSE, World, wrap_angle};
use crate::layout::Layout;

/// Draws before the start jitter gives up finding a collision-free pose.
const JITTER_TRIES: u32 = 1000;
const TAG: &[u8; 8] = b"SIM2D\0\0\0";
const VERSION: u32 = 1;

/// The paper's 2D obstacle world (docs/DESIGN.md §6) as an [`rl_core::Env`].
///
/// Observation: the five sensor readings in [0, 1]; action: one steering value in [-1, 1].
/// Per step: θ ← θ + turn·a, the centre moves `speed` px along θ, then the collision test, then
/// the sensors. Reward 1 per step without collision, 0 for the colliding step, which terminates;
/// `max_steps` steps truncate.
#[derive(Clone, Debug)]
pub struct Sim2d {
    layout: Layout,
    world: World,
    physics: Physics,
    jitter: Jitter,
    spec: EnvSpec,
    rng: RlRng,
    pose: Pose,
    steps: u32,
    running: bool,
    fingerprint: u64,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct State {
    fingerprint: u64,
    pose: Pose,
    steps: u32,
    running: bool,
    rng: RlRng,
}

impl Sim2d {
    /// An environment on `layout`; `jitter` applies at every reset, `rng` is its own stream.
    pub fn new(layout: Layout, physics: Physics, jitter: Jitter, rng: RlRng) -> Self {
        let world = World::new(layout.obstacles());
        let spec =
            EnvSpec { obs_dim: N_RAYS, act_dim: 1, obs_low: vec![0.0; N_RAYS], obs_high: vec![1.0; N_RAYS] };
        let fingerprint = fingerprint(&layout, &physics, &jitter);
        Self {
            layout,
            world,
            physics,
            jitter,
            spec,
            rng,
            pose: START_POSE,
            steps: 0,
            running: false,
            fingerprint,
        }
    }

    /// The layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }
    /// The collision/ray world of the layout.
    pub fn world(&self) -> &World {
        &self.world
    }
    /// The physics.
    pub fn physics(&self) -> Physics {
        self.physics
    }
    /// The start jitter applied at reset.
    pub fn jitter(&self) -> Jitter {
        self.jitter
    }
    /// The current pose.
    pub fn pose(&self) -> Pose {
        self.pose
    }
    /// Steps taken in the current episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }
    /// Whether an episode is running (reset done, no end reached).
    pub fn is_running(&self) -> bool {
        self.running
    }

    /// The five readings at the current pose.
    pub fn observe(&self) -> [Real; N_RAYS] {
        let mut out = [0.0; N_RAYS];
        self.world.readings(&self.pose, self.physics.sensor_range, &mut out);
        out
    }

    /// Starts an episode: with `Some(seed)` the env's stream is re-seeded from `seed` first; the
    /// start pose is the paper's, jittered if configured (jittered draws that collide are redrawn).
    ///
    /// # Errors
    /// [`Sim2dError::NoFreeStart`] if 1,000 jittered draws all collide.
    pub fn reset_pose(&mut self, seed: Option<u64>) -> Result<[Real; N_RAYS], Sim2dError> {
        if let Some(s) = seed {
            self.rng = RlRng::seed_from_u64(stream_seed(s, "sim2d.start"));
        }
        self.running = false;
        self.steps = 0;
        self.pose = if self.jitter.is_none() {
            START_POSE
        } else {
            let mut found = None;
            for _ in 0..JITTER_TRIES {
                let dx = self.jitter.position_px * symmetric(&mut self.rng);
                let dy = self.jitter.position_px * symmetric(&mut self.rng);
                let dt = self.jitter.heading_deg.to_radians() * symmetric(&mut self.rng);
                let p = Pose {
                    x: START_POSE.x + dx,
                    y: START_POSE.y + dy,
                    theta: wrap_angle(START_POSE.theta + dt),
                };
                if !self.world.collides(&p) {
                    found = Some(p);
                    break;
                }
            }
            found.ok_or_else(|| Sim2dError::NoFreeStart {
                layout: self.layout.name().to_string(),
                tries: JITTER_TRIES,
            })?
        };
        self.running = true;
        Ok(self.observe())
    }

    /// One step with an already checked steering value `a` ∈ [-1, 1]; returns (reward, terminated,
    /// truncated).
    fn advance(&mut self, a: Real) -> (f64, bool, bool) {
        let theta = wrap_angle(self.pose.theta + self.physics.turn_rad * f64::from(a));
        let (s, c) = theta.sin_cos();
        self.pose =
            Pose { x: self.pose.x + self.physics.speed * c, y: self.pose.y + self.physics.speed * s, theta };
        self.steps += 1;
        let collision = self.world.collides(&self.pose);
        let truncated = !collision && self.steps >= self.physics.max_steps;
        if collision || truncated {
            self.running = false;
        }
        (if collision { 0.0 } else { 1.0 }, collision, truncated)
    }
}

/// U[-1, 1) from 53 random bits (defined here, so jitter never changes with `rand`).
fn symmetric(rng: &mut dyn Rng) -> f64 {
    2.0 * ((rng.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)) - 1.0
}

fn fingerprint(layout: &Layout, p: &Physics, j: &Jitter) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for r in layout.obstacles() {
        for v in [r.x, r.y, r.w, r.h] {
            eat(u64::from(v.to_bits()));
        }
    }
    eat(u64::from(p.max_steps));
    eat(p.speed.to_bits());
    eat(p.turn_rad.to_bits());
    eat(u64::from(p.sensor_range.to_bits()));
    eat(j.heading_deg.to_bits());
    eat(j.position_px.to_bits());
    h
}

impl Env for Sim2d {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<Real>, EnvError> {
        Ok(self.reset_pose(seed)?.to_vec())
    }

    fn step(&mut self, action: &[Real]) -> Result<Step, EnvError> {
        let mut a = [0.0];
        let clipped = check_action(action, 1, &mut a)?;
        if !self.running {
            return Err(EnvError::NotRunning);
        }
        let (reward, terminated, truncated) = self.advance(a[0]);
        Ok(Step {
            obs: self.observe().to_vec(),
            reward,
            terminated,
            truncated,
            info: StepInfo { collision: terminated, action_clipped: clipped, backend_restart: false },
        })
    }

    /// The car's centre, in pixels.
    fn position(&self) -> Option<[f64; 2]> {
        Some([self.pose.x, self.pose.y])
    }
}

impl rl_core::Persist for Sim2d {
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        write_header(w, TAG, VERSION)?;
        let state = State {
            fingerprint: self.fingerprint,
            pose: self.pose,
            steps: self.steps,
            running: self.running,
            rng: self.rng.clone(),
        };
        write_value(w, &state)
    }

    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        read_header(r, TAG, VERSION, "sim2d")?;
        let state: State = read_value(r, "sim2d")?;
        if state.fingerprint != self.fingerprint {
            return Err(PersistError::Format {
                what: "sim2d",
                detail: format!(
                    "state of another layout/physics/jitter (fingerprint {:016x}, this env {:016x})",
                    state.fingerprint, self.fingerprint
                ),
            });
        }
        self.pose = state.pose;
        self.steps = state.steps;
        self.running = state.running;
        self.rng = state.rng;
        Ok(())
    }
}

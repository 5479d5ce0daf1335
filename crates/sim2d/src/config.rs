//! The environment's configuration: the `[env.sim2d]` TOML section (unchecked) and its checked form.

use rand::SeedableRng;
use rl_core::rng::RlRng;

use crate::layout::{FamilyRef, Layout, LayoutRef};
use crate::{ParamsError, Sim2d};

/// Uniform start jitter: heading ± `heading_deg`, centre x and y each ± `position_px`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Jitter {
    /// Half-width of the heading jitter, degrees, in [0, 180].
    pub heading_deg: f64,
    /// Half-width of the position jitter on each axis, px, in [0, 100].
    pub position_px: f64,
}

impl Default for Jitter {
    /// No jitter: the paper's exact start pose.
    fn default() -> Self {
        Self::NONE
    }
}

impl Jitter {
    /// No jitter.
    pub const NONE: Self = Self { heading_deg: 0.0, position_px: 0.0 };
    /// The evaluation default of docs/DESIGN.md §6: ±30°, ±10 px.
    pub const EVALUATION: Self = Self { heading_deg: 30.0, position_px: 10.0 };

    /// Whether this jitter draws nothing.
    pub fn is_none(&self) -> bool {
        self.heading_deg == 0.0 && self.position_px == 0.0
    }

    fn check(&self, heading: &'static str, position: &'static str) -> Result<(), ParamsError> {
        range(heading, "[0, 180]", self.heading_deg, 0.0, 180.0)?;
        range(position, "[0, 100]", self.position_px, 0.0, 100.0)
    }
}

fn range(
    field: &'static str,
    allowed: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
) -> Result<(), ParamsError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ParamsError::OutOfRange { field, allowed, value })
    }
}

/// Car and episode physics, checked (built by [`Sim2dConfig::check`] or [`Physics::paper`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Physics {
    pub(crate) max_steps: u32,
    pub(crate) speed: f64,
    pub(crate) turn_rad: f64,
    pub(crate) sensor_range: f32,
}

impl Physics {
    /// Table 1 of the paper with docs/DESIGN.md §6: 1,000 steps, 3 px/step, 6°/step, 60 px sensors.
    pub fn paper() -> Self {
        Self { max_steps: 1000, speed: 3.0, turn_rad: 6f64.to_radians(), sensor_range: 60.0 }
    }
    /// Steps before truncation.
    pub fn max_steps(&self) -> u32 {
        self.max_steps
    }
    /// Distance moved per step, px.
    pub fn speed(&self) -> f64 {
        self.speed
    }
    /// Heading change at |a| = 1, radians.
    pub fn turn_rad(&self) -> f64 {
        self.turn_rad
    }
    /// Sensor range, px.
    pub fn sensor_range(&self) -> f32 {
        self.sensor_range
    }
}

impl Default for Physics {
    fn default() -> Self {
        Self::paper()
    }
}

/// The `[env.sim2d]` section: unchecked, defaults = the paper's values.
///
/// ```toml
/// [env.sim2d]
/// layout = "training"              # a name, "FAMILY:k", or an inline table (see LayoutSpec)
/// generalization = "generalization" # a name or a list of names / inline tables
/// max_steps = 1000
/// speed = 3.0
/// turn_deg = 6.0
/// sensor_range = 60.0
/// start_jitter = { heading_deg = 0.0, position_px = 0.0 }  # training episodes
/// eval_jitter = { heading_deg = 30.0, position_px = 10.0 } # evaluation and generalization
/// ```
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sim2dConfig {
    /// The training layout (default `"training"`).
    pub layout: LayoutRef,
    /// The generalization layouts (default `"generalization"`, the 10-member family).
    pub generalization: FamilyRef,
    /// Steps before an episode is truncated (1..=1,000,000; default 1000).
    pub max_steps: u32,
    /// Distance moved per step, px ((0, 100]; default 3).
    pub speed: f64,
    /// Heading change per step at |a| = 1, degrees ((0, 180]; default 6).
    pub turn_deg: f64,
    /// Sensor range, px ((0, 1000]; default 60).
    pub sensor_range: f64,
    /// Start jitter of training episodes (default none: the paper's pose).
    pub start_jitter: Jitter,
    /// Start jitter of evaluation and generalization episodes (default ±30°, ±10 px).
    pub eval_jitter: Jitter,
}

impl Default for Sim2dConfig {
    fn default() -> Self {
        Self {
            layout: LayoutRef::default(),
            generalization: FamilyRef::default(),
            max_steps: 1000,
            speed: 3.0,
            turn_deg: 6.0,
            sensor_range: 60.0,
            start_jitter: Jitter::NONE,
            eval_jitter: Jitter::EVALUATION,
        }
    }
}

impl Sim2dConfig {
    /// Sets the training layout.
    pub fn layout(mut self, layout: LayoutRef) -> Self {
        self.layout = layout;
        self
    }
    /// Sets the generalization layouts.
    pub fn generalization(mut self, g: FamilyRef) -> Self {
        self.generalization = g;
        self
    }
    /// Sets `max_steps`.
    pub fn max_steps(mut self, v: u32) -> Self {
        self.max_steps = v;
        self
    }
    /// Sets `speed`.
    pub fn speed(mut self, v: f64) -> Self {
        self.speed = v;
        self
    }
    /// Sets `turn_deg`.
    pub fn turn_deg(mut self, v: f64) -> Self {
        self.turn_deg = v;
        self
    }
    /// Sets `sensor_range`.
    pub fn sensor_range(mut self, v: f64) -> Self {
        self.sensor_range = v;
        self
    }
    /// Sets the training start jitter.
    pub fn start_jitter(mut self, j: Jitter) -> Self {
        self.start_jitter = j;
        self
    }
    /// Sets the evaluation start jitter.
    pub fn eval_jitter(mut self, j: Jitter) -> Self {
        self.eval_jitter = j;
        self
    }

    /// Checks every field and builds every layout.
    ///
    /// # Errors
    /// [`ParamsError::OutOfRange`] naming the field, range and value, or [`ParamsError::Layout`].
    pub fn check(self) -> Result<ValidSim2dConfig, ParamsError> {
        if !(1..=1_000_000).contains(&self.max_steps) {
            return Err(ParamsError::OutOfRange {
                field: "max_steps",
                allowed: "1..=1000000",
                value: f64::from(self.max_steps),
            });
        }
        let open = |field, allowed, v: f64, hi: f64| {
            if v.is_finite() && v > 0.0 && v <= hi {
                Ok(())
            } else {
                Err(ParamsError::OutOfRange { field, allowed, value: v })
            }
        };
        open("speed", "(0, 100]", self.speed, 100.0)?;
        open("turn_deg", "(0, 180]", self.turn_deg, 180.0)?;
        open("sensor_range", "(0, 1000]", self.sensor_range, 1000.0)?;
        self.start_jitter.check("start_jitter.heading_deg", "start_jitter.position_px")?;
        self.eval_jitter.check("eval_jitter.heading_deg", "eval_jitter.position_px")?;
        let layout =
            self.layout.build("custom").map_err(|source| ParamsError::Layout { field: "layout", source })?;
        let generalization = self
            .generalization
            .build()
            .map_err(|source| ParamsError::Layout { field: "generalization", source })?;
        Ok(ValidSim2dConfig {
            physics: Physics {
                max_steps: self.max_steps,
                speed: self.speed,
                turn_rad: self.turn_deg.to_radians(),
                sensor_range: self.sensor_range as f32,
            },
            start_jitter: self.start_jitter,
            eval_jitter: self.eval_jitter,
            layout,
            generalization,
            config: self,
        })
    }
}

/// A checked [`Sim2dConfig`] with its layouts built: the factory of every environment a run needs.
#[derive(Clone, Debug)]
pub struct ValidSim2dConfig {
    physics: Physics,
    start_jitter: Jitter,
    eval_jitter: Jitter,
    layout: Layout,
    generalization: Vec<Layout>,
    config: Sim2dConfig,
}

impl ValidSim2dConfig {
    /// The checked physics.
    pub fn physics(&self) -> Physics {
        self.physics
    }
    /// The training layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }
    /// The generalization layouts, in order (member k = index k − 1).
    pub fn generalization_layouts(&self) -> &[Layout] {
        &self.generalization
    }
    /// Training start jitter.
    pub fn start_jitter(&self) -> Jitter {
        self.start_jitter
    }
    /// Evaluation start jitter.
    pub fn eval_jitter(&self) -> Jitter {
        self.eval_jitter
    }
    /// The unchecked config this was built from.
    pub fn config(&self) -> &Sim2dConfig {
        &self.config
    }

    /// (a) The training environment: training layout, training jitter; `rng` is its own stream
    /// for `reset(None)` (the runner passes `rl_core::rng::stream(seed, "env")`).
    pub fn training_env(&self, rng: RlRng) -> Sim2d {
        Sim2d::new(self.layout.clone(), self.physics, self.start_jitter, rng)
    }

    /// (b) An evaluation environment on the training layout with the evaluation jitter. Reset it
    /// with `reset(Some(eval_seed + k))` for evaluation episode k.
    pub fn evaluation_env(&self) -> Sim2d {
        self.env_on(&self.layout)
    }

    /// (c) One evaluation-jitter environment per generalization layout, in order; reset each
    /// with `Some(seed)` per episode.
    pub fn generalization_envs(&self) -> Vec<Sim2d> {
        self.generalization.iter().map(|l| self.env_on(l)).collect()
    }

    /// An evaluation-jitter environment on any `layout` (its own stream is fixed: seed 0).
    pub fn env_on(&self, layout: &Layout) -> Sim2d {
        Sim2d::new(layout.clone(), self.physics, self.eval_jitter, RlRng::seed_from_u64(0))
    }
}

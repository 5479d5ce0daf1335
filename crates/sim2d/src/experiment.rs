//! `[env.sim2d]` as a runner's environment section: the experiment's training, evaluation and
//! generalization environments ([`rl_core::experiment::EnvFactory`]) and the `reactive` baseline's
//! scores.

use rl_core::Env;
use rl_core::experiment::{
    BaselineSpec, BuildError, EnvContext, EnvFactory, EnvFacts, FieldError, NamedEnvs, RunContext,
};
use rl_core::rng::stream;

use crate::{Baseline, Layout, ParamsError, Sim2d, Sim2dConfig, ValidSim2dConfig};

/// The environments of a sim2d experiment.
struct Sim2dEnvs {
    cfg: ValidSim2dConfig,
    baseline: Option<(String, Baseline)>,
}

/// Checks `[env.sim2d]` (and `report.baseline`) and returns the experiment's environments.
///
/// # Errors
/// The key at fault and what is wrong.
pub fn build(c: Sim2dConfig, ctx: &EnvContext<'_>) -> Result<Box<dyn EnvFactory>, FieldError> {
    let cfg = c.check().map_err(|e| {
        let (ParamsError::OutOfRange { field, .. } | ParamsError::Layout { field, .. }) = &e;
        FieldError::new(*field, &e)
    })?;
    let baseline = match ctx.baseline {
        Some(b) => {
            Some((b.to_string(), b.parse().map_err(|m: String| FieldError::root("report.baseline", m))?))
        }
        None => None,
    };
    Ok(Box::new(Sim2dEnvs { cfg, baseline }))
}

/// A sim2d environment with the evaluation jitter on `name`: the training or a generalization
/// layout of `cfg`, or any built-in layout name (`generalization-dense:3`).
///
/// # Errors
/// [`BuildError::UnknownLayout`].
pub fn env_named(cfg: &ValidSim2dConfig, name: &str) -> Result<Sim2d, BuildError> {
    let mut all = std::iter::once(cfg.layout()).chain(cfg.generalization_layouts());
    match all.find(|l| l.name() == name) {
        Some(l) => Ok(cfg.env_on(l)),
        None => Layout::named(name).map(|l| cfg.env_on(&l)).map_err(|_| BuildError::UnknownLayout {
            layout: name.to_string(),
            known: std::iter::once(cfg.layout())
                .chain(cfg.generalization_layouts())
                .map(|l| l.name().into())
                .collect(),
        }),
    }
}

impl EnvFactory for Sim2dEnvs {
    fn train_env(&self, _run: &RunContext<'_>) -> Result<Box<dyn Env>, BuildError> {
        // Every training episode is reset with a seed from the run's "env" stream.
        Ok(Box::new(self.cfg.training_env(stream(0, "env.unused"))))
    }

    fn eval_env(&self, _run: &RunContext<'_>) -> Result<Box<dyn Env>, BuildError> {
        Ok(Box::new(self.cfg.evaluation_env()))
    }

    fn layouts(&self) -> Vec<String> {
        self.cfg.generalization_layouts().iter().map(|l| l.name().to_string()).collect()
    }

    fn layout_env(&self, layout: &str, _run: &RunContext<'_>) -> Result<Box<dyn Env>, BuildError> {
        Ok(Box::new(env_named(&self.cfg, layout)?))
    }

    /// A layout, or a whole family (`generalization-dense`).
    fn named_envs(&self, name: &str, _run: &RunContext<'_>) -> Result<NamedEnvs, BuildError> {
        match env_named(&self.cfg, name) {
            Ok(e) => Ok(vec![(name.to_string(), Box::new(e))]),
            Err(first) => {
                let set = crate::layout_set(name).map_err(|_| first)?;
                Ok(set
                    .iter()
                    .map(|l| (l.name().to_string(), Box::new(self.cfg.env_on(l)) as Box<dyn Env>))
                    .collect())
            }
        }
    }

    fn facts(&self, episodes: u32, seed: u64) -> Result<EnvFacts, BuildError> {
        let mut baseline = None;
        if let Some((name, kind)) = &self.baseline {
            let mut per_layout = std::collections::BTreeMap::new();
            for l in self.cfg.generalization_layouts() {
                let s = crate::evaluate_baseline(
                    &self.cfg,
                    *kind,
                    std::slice::from_ref(l),
                    episodes as usize,
                    seed,
                )
                .map_err(|e| BuildError::component("report.baseline", e))?;
                let v: Vec<f64> = s.episodes.iter().map(|e| e.reward).collect();
                per_layout.insert(l.name().to_string(), v.iter().sum::<f64>() / v.len() as f64);
            }
            baseline = Some(BaselineSpec { name: name.clone(), per_layout });
        }
        Ok(EnvFacts { label: "sim2d".into(), baseline })
    }
}

//! `Sim2dCore`: a `sim2d::Sim2d` environment for Python, its frames, and a pure-Rust rollout.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayDyn, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rl_core::rng::stream;
use rl_core::{Env, EnvError, Real};
use sim2d::{N_RAYS, Scene, Sim2d, Sim2dConfig};

/// Seed of the env's own stream (`reset()` without a seed before any seeded reset).
const OWN_STREAM_SEED: u64 = 0;

/// Frames rendered by this process (names the temporary PNG files).
static FRAMES: AtomicU64 = AtomicU64::new(0);

/// Builds the training environment of an `[env.sim2d]` section given as JSON: its `layout`, physics
/// and `start_jitter` (the Python side puts the jitter it wants there); the env's own stream is
/// `rl_core::rng::stream(0, "env")`.
fn build(config_json: &str) -> PyResult<Sim2d> {
    let cfg: Sim2dConfig = serde_json::from_str(config_json)
        .map_err(|e| PyValueError::new_err(format!("invalid Sim2d configuration: {e}")))?;
    let valid =
        cfg.check().map_err(|e| PyValueError::new_err(format!("invalid Sim2d configuration: {e}")))?;
    Ok(valid.training_env(stream(OWN_STREAM_SEED, "env")))
}

fn env_error(e: EnvError) -> PyErr {
    match e {
        EnvError::NotRunning => PyRuntimeError::new_err(
            "step called with no episode running (the episode ended): call reset() first",
        ),
        EnvError::ActionLength { got, expected } => {
            PyValueError::new_err(format!("action has {got} components, expected {expected} (shape (1,))"))
        }
        EnvError::ActionNan { index } => PyValueError::new_err(format!("action[{index}] is NaN")),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

/// The steering value of an action given as a float32/float64 array of one element, a Python or
/// numpy float, or a one-element sequence (converted to `f32` with round-to-nearest, as numpy's
/// `astype(np.float32)`).
fn action_value(a: &Bound<'_, PyAny>) -> PyResult<Vec<Real>> {
    // `to_vec` copies the (tiny) buffer without taking a borrow flag, which costs more than the
    // step itself; non-contiguous arrays fall back to an element-wise read.
    if let Ok(arr) = a.cast::<PyArrayDyn<f32>>() {
        return match arr.to_vec() {
            Ok(v) => Ok(v),
            Err(_) => Ok(strided(arr)?),
        };
    }
    if let Ok(arr) = a.cast::<PyArrayDyn<f64>>() {
        let v = match arr.to_vec() {
            Ok(v) => v,
            Err(_) => strided(arr)?,
        };
        return Ok(v.into_iter().map(|v| v as f32).collect());
    }
    if let Ok(v) = a.extract::<f64>() {
        return Ok(vec![v as f32]);
    }
    if let Ok(v) = a.extract::<Vec<f64>>() {
        return Ok(v.into_iter().map(|v| v as f32).collect());
    }
    Err(PyTypeError::new_err(format!(
        "action must be a float array of shape (1,) or a float, got {}",
        a.get_type().name()?
    )))
}

/// The elements of a non-contiguous array, in logical order.
fn strided<T: numpy::Element + Copy>(arr: &Bound<'_, PyArrayDyn<T>>) -> PyResult<Vec<T>> {
    let view = arr
        .try_readonly()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot read the action array: {e}")))?;
    Ok(view.as_array().iter().copied().collect())
}

/// A `sim2d::Sim2d` (the paper's 2D obstacle world) driven from Python; `artpilot.Sim2dEnv` is the
/// Gymnasium face of it.
#[pyclass(module = "artpilot._native", name = "Sim2dCore")]
#[derive(Clone, Debug)]
pub(crate) struct Sim2dCore {
    env: Sim2d,
    /// Car centres since the last reset (drawn by `render_rgb`).
    trajectory: Vec<(f64, f64)>,
}

#[pymethods]
impl Sim2dCore {
    /// The environment of an `[env.sim2d]` section given as JSON (see [`build`]).
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        Ok(Self { env: build(config_json)?, trajectory: Vec::new() })
    }

    /// Starts an episode: `seed` re-seeds the start jitter's stream, `None` continues it. Returns
    /// the five sensor readings (float32).
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = self.env.reset_pose(seed).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        self.trajectory.clear();
        let p = self.env.pose();
        self.trajectory.push((p.x, p.y));
        Ok(PyArray1::from_slice(py, &obs))
    }

    /// One step: returns `(observation, reward, terminated, truncated, info)` with `info` =
    /// `{"collision", "pose": (x, y, theta), "steps", "action_clipped"}`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool, Bound<'py, PyDict>)> {
        let a = action_value(action)?;
        let s = self.env.step(&a).map_err(env_error)?;
        let p = self.env.pose();
        self.trajectory.push((p.x, p.y));
        let info = PyDict::new(py);
        info.set_item(intern!(py, "collision"), s.info.collision)?;
        info.set_item(intern!(py, "pose"), (p.x, p.y, p.theta))?;
        info.set_item(intern!(py, "steps"), self.env.steps())?;
        info.set_item(intern!(py, "action_clipped"), s.info.action_clipped > 0)?;
        Ok((s.obs.into_pyarray(py), s.reward, s.terminated, s.truncated, info))
    }

    /// The car's pose `(x, y, theta)`: centre in px (y down), heading in radians.
    fn pose(&self) -> (f64, f64, f64) {
        let p = self.env.pose();
        (p.x, p.y, p.theta)
    }

    /// Steps taken in the current episode.
    #[getter]
    fn steps(&self) -> u32 {
        self.env.steps()
    }

    /// Steps before an episode is truncated.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.env.physics().max_steps()
    }

    /// Whether an episode is running.
    #[getter]
    fn running(&self) -> bool {
        self.env.is_running()
    }

    /// The layout's name (`training`, `generalization:3`, `custom`, …).
    #[getter]
    fn layout_name(&self) -> String {
        self.env.layout().name().to_string()
    }

    /// The layout's obstacles as `(x, y, w, h)` rectangles (top-left corner, px; borders not included).
    fn obstacles(&self) -> Vec<(f32, f32, f32, f32)> {
        self.env.layout().obstacles().iter().map(|r| (r.x, r.y, r.w, r.h)).collect()
    }

    /// The current frame drawn by sim2d's renderer (layout, car, rays, this episode's trajectory) as
    /// an RGB array of shape (height, width, 3), uint8.
    fn render_rgb<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let path = frame_path();
        let title = format!("{}  step {}", self.env.layout().name(), self.env.steps());
        let scene = Scene {
            layout: self.env.layout(),
            car: Some(self.env.pose()),
            rays: true,
            sensor_range: self.env.physics().sensor_range(),
            trajectory: &self.trajectory,
            title: Some(title),
        };
        let drawn = sim2d::render_png(&path, &[scene], 1);
        let read = drawn.map_err(|e| PyRuntimeError::new_err(e.to_string())).and_then(|()| {
            image::open(&path)
                .map_err(|e| PyRuntimeError::new_err(format!("reading {}: {e}", path.display())))
        });
        // The file is scratch: remove it whatever happened (it may not exist).
        let _ = std::fs::remove_file(&path);
        let rgb = read?.to_rgb8();
        let (w, h) = (rgb.width() as usize, rgb.height() as usize);
        PyArray1::from_vec(py, rgb.into_raw()).reshape([h, w, 3])
    }

    fn __repr__(&self) -> String {
        format!("Sim2dCore(layout={:?}, steps={})", self.env.layout().name(), self.env.steps())
    }
}

/// A fresh scratch path for one rendered frame.
fn frame_path() -> PathBuf {
    let k = FRAMES.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!("artpilot-frame-{}-{k}.png", std::process::id()))
}

/// Runs the environment of `config_json` in a plain Rust loop through `rl_core::Env`: `reset(Some(seed))`,
/// then one `step` per action (float32), `reset(None)` whenever an episode ends. Returns a dict of
/// arrays: `reset_obs` [resets, 5] (float32), and per step `obs` [n, 5] (float32), `reward` (float64),
/// `terminated`, `truncated`, `collision` (bool) and `pose` [n, 3] (float64).
///
/// The reference for the Python wrapper's step loop (a test compares the two bit for bit).
#[pyfunction]
pub(crate) fn sim2d_rollout<'py>(
    py: Python<'py>,
    config_json: &str,
    seed: u64,
    actions: PyReadonlyArray1<'py, f32>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut env = build(config_json)?;
    let actions = actions.as_array();
    let n = actions.len();
    let mut reset_obs: Vec<Real> = env.reset(Some(seed)).map_err(env_error)?;
    let mut resets = 1;
    let (mut obs, mut reward, mut term, mut trunc, mut coll, mut pose) = (
        Vec::with_capacity(n * N_RAYS),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(3 * n),
    );
    for &a in actions.iter() {
        if !env.is_running() {
            reset_obs.extend(env.reset(None).map_err(env_error)?);
            resets += 1;
        }
        let s = env.step(&[a]).map_err(env_error)?;
        let p = env.pose();
        obs.extend_from_slice(&s.obs);
        reward.push(s.reward);
        term.push(s.terminated);
        trunc.push(s.truncated);
        coll.push(s.info.collision);
        pose.extend_from_slice(&[p.x, p.y, p.theta]);
    }
    let out = PyDict::new(py);
    let matrix = |v: Vec<f32>, rows: usize| -> PyResult<Bound<'py, PyArray2<f32>>> {
        PyArray1::from_vec(py, v).reshape([rows, N_RAYS])
    };
    out.set_item("reset_obs", matrix(reset_obs, resets)?)?;
    out.set_item("obs", matrix(obs, n)?)?;
    out.set_item("reward", reward.into_pyarray(py))?;
    out.set_item("terminated", term.into_pyarray(py))?;
    out.set_item("truncated", trunc.into_pyarray(py))?;
    out.set_item("collision", coll.into_pyarray(py))?;
    out.set_item("pose", PyArray1::from_vec(py, pose).reshape([n, 3])?)?;
    Ok(out)
}

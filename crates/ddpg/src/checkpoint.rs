//! Model files for users (safetensors + JSON metadata); the versions of those and of the whole
//! training state (`Persist`, written by `actor_critic::state`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use safetensors::{Dtype, SafeTensors, tensor::TensorView};
use serde::{Deserialize, Serialize};

use crate::error::DdpgError;
use crate::mlp::{Activation, Mlp};

/// Version of the model files written by [`crate::Ddpg::save_model`] and [`crate::Td3::save_model`].
pub const MODEL_FORMAT_VERSION: u32 = 1;
/// Version of the training state written by [`rl_core::Persist::save_state`] (DDPG and TD3).
pub const STATE_FORMAT_VERSION: u32 = 1;
/// Name of the weights file in a model directory.
pub const WEIGHTS_FILE: &str = "model.safetensors";
/// Name of the metadata file in a model directory.
pub const METADATA_FILE: &str = "model.json";

/// One network's entry in `model.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetMetadata {
    /// Layer widths, input first.
    pub sizes: Vec<usize>,
    /// Activation after each linear layer.
    pub activations: Vec<Activation>,
}

/// The contents of `model.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelMetadata {
    /// [`MODEL_FORMAT_VERSION`].
    pub format_version: u32,
    /// "ddpg" or "td3".
    pub algorithm: String,
    /// State (observation) width.
    pub state_dim: usize,
    /// Action width.
    pub action_dim: usize,
    /// Hidden layer widths of actor and critic.
    pub hidden: Vec<usize>,
    /// The actor μ: state → action.
    pub actor: NetMetadata,
    /// The critic Q: concat(state, action) → value (TD3: each of its two critics).
    pub critic: NetMetadata,
    /// The weights file, next to this one.
    pub weights_file: String,
    /// How tensors are named and laid out.
    pub layout: String,
}

fn le_bytes(v: impl Iterator<Item = f32>) -> Vec<u8> {
    v.flat_map(f32::to_le_bytes).collect()
}

/// The tensors of `m` as (name, shape, little-endian bytes), weights transposed to [out, in] row-major.
fn net_tensors(name: &str, m: &Mlp) -> Vec<(String, Vec<usize>, Vec<u8>)> {
    let mut out = Vec::new();
    for l in 0..m.n_layers() {
        let (inp, o) = (m.sizes()[l], m.sizes()[l + 1]);
        let w = &m.params()[m.weight_range(l)];
        // Ours: (r, c) at r + c·o (column-major); PyTorch: (r, c) at r·inp + c.
        let rows = le_bytes((0..o * inp).map(|k| w[(k / inp) + (k % inp) * o]));
        out.push((format!("{name}.{l}.weight"), vec![o, inp], rows));
        let b = le_bytes(m.params()[m.bias_range(l)].iter().copied());
        out.push((format!("{name}.{l}.bias"), vec![o], b));
    }
    out
}

pub(crate) fn model_err(path: &Path, detail: impl Into<String>) -> DdpgError {
    DdpgError::Model { path: path.to_path_buf(), detail: detail.into() }
}

fn read_net(st: &SafeTensors<'_>, name: &str, m: &mut Mlp, path: &Path) -> Result<(), DdpgError> {
    for l in 0..m.n_layers() {
        let (inp, o) = (m.sizes()[l], m.sizes()[l + 1]);
        for (suffix, shape) in [("weight", vec![o, inp]), ("bias", vec![o])] {
            let key = format!("{name}.{l}.{suffix}");
            let t = st.tensor(&key).map_err(|e| model_err(path, format!("{key}: {e}")))?;
            if t.dtype() != Dtype::F32 || t.shape() != shape.as_slice() {
                return Err(model_err(
                    path,
                    format!("{key} is {:?} {:?}, expected F32 {shape:?}", t.dtype(), t.shape()),
                ));
            }
            let vals: Vec<f32> =
                t.data().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
            if let Some(k) = vals.iter().position(|v| !v.is_finite()) {
                return Err(model_err(path, format!("{key}[{k}] is not finite: {}", vals[k])));
            }
            if suffix == "weight" {
                let r = m.weight_range(l);
                let w = &mut m.params_mut()[r];
                for (k, v) in vals.into_iter().enumerate() {
                    w[(k / inp) + (k % inp) * o] = v;
                }
            } else {
                let r = m.bias_range(l);
                m.params_mut()[r].copy_from_slice(&vals);
            }
        }
    }
    Ok(())
}

/// Writes the networks `nets` (name, network) to `dir/model.safetensors` and `meta` to
/// `dir/model.json`, each atomically with its checksum beside it (`NAME.crc32`), weights first.
pub(crate) fn save_model_files(
    dir: &Path,
    nets: &[(&str, &Mlp)],
    meta: &ModelMetadata,
) -> Result<(), DdpgError> {
    let tensors: Vec<_> = nets.iter().flat_map(|(name, m)| net_tensors(name, m)).collect();
    let views: Vec<(String, TensorView<'_>)> = tensors
        .iter()
        .map(|(n, s, b)| TensorView::new(Dtype::F32, s.clone(), b).map(|v| (n.clone(), v)))
        .collect::<Result<_, _>>()
        .map_err(|e| model_err(dir, e.to_string()))?;
    let info = HashMap::from([("format".to_string(), "pt".to_string())]);
    let bytes = safetensors::serialize(views, Some(info)).map_err(|e| model_err(dir, e.to_string()))?;
    let wpath = dir.join(WEIGHTS_FILE);
    rl_core::io::write_atomic_checked(&wpath, &bytes)
        .map_err(|source| DdpgError::Io { path: wpath, source })?;
    let json = serde_json::to_vec_pretty(meta).map_err(|e| model_err(dir, e.to_string()))?;
    let mpath = dir.join(METADATA_FILE);
    rl_core::io::write_atomic_checked(&mpath, &json)
        .map_err(|source| DdpgError::Io { path: mpath, source })?;
    Ok(())
}

/// What to do about a damaged model file.
const DAMAGED_MODEL: &str = "this model cannot be used: save it again from the trained agent (a run's \
                             best/ and final/ models: train the run again); if you edited the file on \
                             purpose, delete its .crc32 beside it";

/// Reads a model file, checked against its `.crc32` (files saved before checksums are read as
/// they are).
fn read_model_file(path: &Path) -> Result<Vec<u8>, DdpgError> {
    rl_core::io::read_checked(path).map_err(|e| match e.advice(DAMAGED_MODEL) {
        rl_core::io::VerifyError::Damaged(d) => DdpgError::Damaged(d),
        rl_core::io::VerifyError::Io { path, source } => DdpgError::Io { path, source },
        other => model_err(path, other.to_string()),
    })
}

/// Reads a model directory written by [`save_model_files`] for an agent whose own metadata is
/// `mine` (format version, algorithm and network shapes must match) into `nets`, which are changed
/// only if every tensor was read. Each file is checked against its checksum first.
pub(crate) fn load_model_files(
    dir: &Path,
    mine: &ModelMetadata,
    nets: &mut [(&str, &mut Mlp)],
) -> Result<(), DdpgError> {
    let read = |p: PathBuf| read_model_file(&p);
    let mpath = dir.join(METADATA_FILE);
    let meta: ModelMetadata =
        serde_json::from_slice(&read(mpath.clone())?).map_err(|e| model_err(&mpath, e.to_string()))?;
    if meta.format_version != MODEL_FORMAT_VERSION {
        return Err(model_err(
            &mpath,
            format!("format_version {}, expected {MODEL_FORMAT_VERSION}", meta.format_version),
        ));
    }
    if meta.algorithm != mine.algorithm {
        return Err(model_err(
            &mpath,
            format!("algorithm {:?}, this agent is {:?}", meta.algorithm, mine.algorithm),
        ));
    }
    for (what, theirs, ours) in [("actor", &meta.actor, &mine.actor), ("critic", &meta.critic, &mine.critic)]
    {
        if theirs != ours {
            return Err(model_err(&mpath, format!("{what} is {theirs:?}, this agent has {ours:?}")));
        }
    }
    let wpath = dir.join(&meta.weights_file);
    let bytes = read(wpath.clone())?;
    let st = SafeTensors::deserialize(&bytes).map_err(|e| model_err(&wpath, e.to_string()))?;
    let mut loaded: Vec<Mlp> = nets.iter().map(|(_, m)| (**m).clone()).collect();
    for ((name, _), m) in nets.iter().zip(&mut loaded) {
        read_net(&st, name, m, &wpath)?;
    }
    for ((_, m), l) in nets.iter_mut().zip(loaded) {
        **m = l;
    }
    Ok(())
}

pub(crate) fn net_meta(m: &Mlp) -> NetMetadata {
    NetMetadata { sizes: m.sizes().to_vec(), activations: m.activations().to_vec() }
}

/// The metadata of an agent's model files (this version's format and weights file; `layout`
/// describes the tensors).
pub(crate) fn model_metadata(
    algorithm: &str,
    (state_dim, action_dim): (usize, usize),
    hidden: &[usize],
    (actor, critic): (&Mlp, &Mlp),
    layout: &str,
) -> ModelMetadata {
    ModelMetadata {
        format_version: MODEL_FORMAT_VERSION,
        algorithm: algorithm.into(),
        state_dim,
        action_dim,
        hidden: hidden.to_vec(),
        actor: net_meta(actor),
        critic: net_meta(critic),
        weights_file: WEIGHTS_FILE.into(),
        layout: layout.into(),
    }
}

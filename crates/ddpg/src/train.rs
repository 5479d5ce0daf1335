//! The pieces of one DDPG or TD3 update as plain functions, so tests can check each against an
//! independent reference (docs/DESIGN.md §4; Lillicrap et al. 2015, Algorithm 1; Fujimoto et al. 2018).

use crate::mlp::{Mlp, MlpWorkspace};

/// Bellman targets y_b = r_b + γ (1 − terminated_b) q_next_b (terminated stops bootstrapping;
/// a truncated step is stored with terminated = 0 and bootstraps).
pub fn bellman_targets(rewards: &[f32], terminated: &[f32], q_next: &[f32], gamma: f32, out: &mut [f32]) {
    for (((y, &r), &d), &q) in out.iter_mut().zip(rewards).zip(terminated).zip(q_next) {
        *y = r + gamma * (1.0 - d) * q;
    }
}

/// Writes column b of `out` ((s + a) × batch) as concat(states_b, actions_b): the critic's input.
pub fn concat_columns(states: &[f32], s: usize, actions: &[f32], a: usize, batch: usize, out: &mut [f32]) {
    for b in 0..batch {
        let col = &mut out[b * (s + a)..(b + 1) * (s + a)];
        col[..s].copy_from_slice(&states[b * s..(b + 1) * s]);
        col[s..].copy_from_slice(&actions[b * a..(b + 1) * a]);
    }
}

/// The critic loss (eq. 8) q_loss = mean_b (Q(s_b, a_b) − y_b)², returned in f64 (the squares are
/// summed in f64), and its gradient with respect to the critic's parameters written into `grad`.
///
/// # Panics
/// If buffers do not fit the critic and `batch`.
pub fn critic_loss_grad(
    critic: &Mlp,
    ws: &mut MlpWorkspace,
    states: &[f32],
    actions: &[f32],
    targets: &[f32],
    batch: usize,
    grad: &mut [f32],
) -> f64 {
    let s = states.len() / batch;
    let a = actions.len() / batch;
    concat_columns(states, s, actions, a, batch, ws.input_mut(batch));
    critic.forward(ws, batch);
    let mut sum = 0.0f64;
    let scale = 2.0 / batch as f32;
    let q: &[f32] = ws.output(batch);
    for (&q, &y) in q.iter().zip(targets) {
        sum += f64::from(q - y).powi(2);
    }
    // dL/dQ_b = 2 (Q_b − y_b) / B.
    let (q, dq) = ws.output_and_grad_mut(batch);
    for ((d, &q), &y) in dq.iter_mut().zip(q).zip(targets) {
        *d = scale * (q - y);
    }
    critic.backward(ws, batch, Some(grad), None);
    sum / batch as f64
}

/// The actor objective (eq. 7) policy_loss = −mean_b Q(s_b, μ(s_b)), returned in f64, and its
/// gradient with respect to the actor's parameters in `grad`, taken through the critic's action
/// input (dQ/da into `dq_da`, action_dim × batch). The critic is not changed.
///
/// # Panics
/// If buffers do not fit the networks and `batch`.
#[allow(clippy::too_many_arguments)]
pub fn actor_loss_grad(
    actor: &Mlp,
    critic: &Mlp,
    ws_actor: &mut MlpWorkspace,
    ws_critic: &mut MlpWorkspace,
    states: &[f32],
    batch: usize,
    dq_da: &mut [f32],
    grad: &mut [f32],
) -> f64 {
    let (s, a) = (actor.input_dim(), actor.output_dim());
    ws_actor.input_mut(batch).copy_from_slice(&states[..s * batch]);
    actor.forward(ws_actor, batch);
    concat_columns(states, s, ws_actor.output(batch), a, batch, ws_critic.input_mut(batch));
    critic.forward(ws_critic, batch);
    let sum: f64 = ws_critic.output(batch).iter().map(|&q| f64::from(q)).sum();
    ws_critic.output_grad_mut(batch).fill(-1.0 / batch as f32);
    critic.backward(ws_critic, batch, None, Some((s..s + a, &mut dq_da[..a * batch])));
    ws_actor.output_grad_mut(batch).copy_from_slice(&dq_da[..a * batch]);
    actor.backward(ws_actor, batch, Some(grad), None);
    -sum / batch as f64
}

/// TD3's target policy smoothing (Fujimoto et al. 2018): the target actions
/// a'_k = clip(μ'(s')_k + clip(ε_k, −c, c), −1, 1) from the target actor's outputs `mu_next` and the
/// raw N(0, σ̃²) draws `noise` (same layout, action_dim × batch), with c = `clip`.
pub fn smoothed_target_actions(mu_next: &[f32], noise: &[f32], clip: f32, out: &mut [f32]) {
    for ((o, &mu), &e) in out.iter_mut().zip(mu_next).zip(noise) {
        *o = (mu + e.clamp(-clip, clip)).clamp(-1.0, 1.0);
    }
}

/// TD3's clipped double-Q targets y_b = r_b + γ (1 − terminated_b) min(q1_b, q2_b), from both
/// target critics at (s', a'). A NaN in either critic's value gives a NaN target (so the loss check
/// catches it instead of `min` hiding it).
pub fn twin_bellman_targets(
    rewards: &[f32],
    terminated: &[f32],
    q1_next: &[f32],
    q2_next: &[f32],
    gamma: f32,
    out: &mut [f32],
) {
    let pairs = q1_next.iter().zip(q2_next);
    for (((y, &r), &d), (&q1, &q2)) in out.iter_mut().zip(rewards).zip(terminated).zip(pairs) {
        let q = if q1.is_nan() || q2.is_nan() { f32::NAN } else { q1.min(q2) };
        *y = r + gamma * (1.0 - d) * q;
    }
}

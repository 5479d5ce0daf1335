//! Finite-difference checks of the hand-written backward pass against an f64 reference.

#[path = "support/common.rs"]
mod common;

use common::*;
use ddpg::{Activation, Mlp, actor_loss_grad, critic_loss_grad};
use rl_core::rng::stream;

/// Checks dL/dθ and dL/dx for L = Σ c ⊙ output (so dL/doutput = c).
fn check_layers(sizes: &[usize], acts: &[Activation], batch: usize, seed: u64) {
    let mut m = Mlp::new(sizes, acts).unwrap();
    let mut rng = stream(seed, "init");
    m.init_uniform(&mut rng, 0.5);
    let (inp, out) = (m.input_dim(), m.output_dim());
    let x = values(inp * batch, seed + 1);
    let c = values(out * batch, seed + 2);
    let mut ws = m.workspace(batch);
    ws.input_mut(batch).copy_from_slice(&x);
    m.forward(&mut ws, batch);
    // Forward agrees with the reference.
    let p64 = params64(&m);
    for b in 0..batch {
        let x64: Vec<f64> = x[b * inp..(b + 1) * inp].iter().map(|&v| f64::from(v)).collect();
        let y = forward64(&m, &p64, &x64);
        let got: Vec<f32> = ws.output(batch)[b * out..(b + 1) * out].to_vec();
        assert_close("forward", &got, &y, 1e-5);
    }
    ws.output_grad_mut(batch).copy_from_slice(&c);
    let mut grad = vec![f32::NAN; m.n_params()];
    let mut dx = vec![f32::NAN; inp * batch];
    m.backward(&mut ws, batch, Some(&mut grad), Some((0..inp, &mut dx)));
    let loss = |p: &[f64], x: &[f32]| -> f64 {
        let mut s = 0.0;
        for b in 0..batch {
            let x64: Vec<f64> = x[b * inp..(b + 1) * inp].iter().map(|&v| f64::from(v)).collect();
            let y = forward64(&m, p, &x64);
            for o in 0..out {
                s += f64::from(c[o + b * out]) * y[o];
            }
        }
        s
    };
    let mut p = p64.clone();
    let fd: Vec<f64> = (0..p.len()).map(|i| central(&mut p, i, 1e-6, &mut |q| loss(q, &x))).collect();
    assert_close(&format!("dθ {sizes:?} {acts:?}"), &grad, &fd, 1e-4);
    let mut x64: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
    let fdx: Vec<f64> = (0..x64.len())
        .map(|i| {
            central(&mut x64, i, 1e-6, &mut |xv| {
                let mut s = 0.0;
                for b in 0..batch {
                    let y = forward64(&m, &p64, &xv[b * inp..(b + 1) * inp]);
                    for o in 0..out {
                        s += f64::from(c[o + b * out]) * y[o];
                    }
                }
                s
            })
        })
        .collect();
    assert_close(&format!("dx {sizes:?}"), &dx, &fdx, 1e-4);
}

#[test]
fn relu_hidden_layer_wide_and_thin() {
    // 9 outputs: the faer path; 3 outputs: the thin kernels.
    check_layers(&[5, 9], &[Activation::Relu], 7, 1);
    check_layers(&[5, 3], &[Activation::Relu], 7, 2);
}

#[test]
fn tanh_output_layer_wide_and_thin() {
    check_layers(&[6, 8], &[Activation::Tanh], 5, 3);
    check_layers(&[6, 3], &[Activation::Tanh], 5, 4);
    check_layers(&[6, 1], &[Activation::Tanh], 5, 5);
}

#[test]
fn linear_output_layer_wide_and_thin() {
    check_layers(&[4, 7], &[Activation::Linear], 6, 6);
    check_layers(&[4, 1], &[Activation::Linear], 6, 7);
}

#[test]
fn stacked_actor_and_critic_shapes() {
    let (r, t, l) = (Activation::Relu, Activation::Tanh, Activation::Linear);
    check_layers(&[5, 12, 10, 3], &[r, r, t], 9, 8);
    check_layers(&[7, 16, 12, 1], &[r, r, l], 9, 9);
}

fn nets(s: usize, a: usize, seed: u64) -> (Mlp, Mlp) {
    let (r, t, l) = (Activation::Relu, Activation::Tanh, Activation::Linear);
    let mut actor = Mlp::new(&[s, 16, 12, a], &[r, r, t]).unwrap();
    let mut critic = Mlp::new(&[s + a, 16, 12, 1], &[r, r, l]).unwrap();
    let mut rng = stream(seed, "init");
    // Larger final layers than DDPG's 3e-3 so every term of the gradient matters.
    actor.init_uniform(&mut rng, 0.5);
    critic.init_uniform(&mut rng, 0.5);
    (actor, critic)
}

#[test]
fn whole_critic_loss_matches_finite_differences() {
    let (s, a, batch) = (4, 2, 8);
    let (_, critic) = nets(s, a, 11);
    let states = values(s * batch, 12);
    let actions = values(a * batch, 13);
    let targets: Vec<f32> = values(batch, 14).iter().map(|v| 3.0 * v).collect();
    let mut ws = critic.workspace(batch);
    let mut grad = vec![0.0; critic.n_params()];
    let q_loss = critic_loss_grad(&critic, &mut ws, &states, &actions, &targets, batch, &mut grad);
    let loss = |p: &[f64]| -> f64 {
        let mut sum = 0.0;
        for b in 0..batch {
            let mut x: Vec<f64> = states[b * s..(b + 1) * s].iter().map(|&v| f64::from(v)).collect();
            x.extend(actions[b * a..(b + 1) * a].iter().map(|&v| f64::from(v)));
            let q = forward64(&critic, p, &x)[0];
            sum += (q - f64::from(targets[b])).powi(2);
        }
        sum / batch as f64
    };
    let mut p = params64(&critic);
    let want = loss(&p);
    assert!((q_loss - want).abs() <= 1e-5 * want.max(1.0), "q_loss {q_loss} vs {want}");
    let fd: Vec<f64> = (0..p.len()).map(|i| central(&mut p, i, 1e-6, &mut |q| loss(q))).collect();
    assert_close("critic loss gradient", &grad, &fd, 1e-4);
}

#[test]
fn whole_actor_objective_matches_finite_differences() {
    let (s, a, batch) = (4, 2, 8);
    let (actor, critic) = nets(s, a, 21);
    let states = values(s * batch, 22);
    let mut wa = actor.workspace(batch);
    let mut wc = critic.workspace(batch);
    let mut dq_da = vec![0.0; a * batch];
    let mut grad = vec![0.0; actor.n_params()];
    let policy_loss =
        actor_loss_grad(&actor, &critic, &mut wa, &mut wc, &states, batch, &mut dq_da, &mut grad);
    let pc = params64(&critic);
    let objective = |p: &[f64]| -> f64 {
        let mut sum = 0.0;
        for b in 0..batch {
            let x: Vec<f64> = states[b * s..(b + 1) * s].iter().map(|&v| f64::from(v)).collect();
            let mut xa = x.clone();
            xa.extend(forward64(&actor, p, &x));
            sum += forward64(&critic, &pc, &xa)[0];
        }
        -sum / batch as f64
    };
    let mut p = params64(&actor);
    let want = objective(&p);
    assert!((policy_loss - want).abs() <= 1e-5 * want.abs().max(1.0), "policy_loss {policy_loss} vs {want}");
    let fd: Vec<f64> = (0..p.len()).map(|i| central(&mut p, i, 1e-6, &mut |q| objective(q))).collect();
    assert_close("actor objective gradient", &grad, &fd, 1e-4);
}

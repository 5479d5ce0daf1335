//! faer `matmul` at the layer shapes of the DDPG benches (forward, weight gradient, input gradient),
//! timed as the fastest of 20 batches of calls (wall clock), so other load on the machine counts less.
#![allow(clippy::print_stdout, missing_docs)]

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

/// Times `dst (m × n) += op(A) op(B)` with inner dimension k; `ta`/`tb` view A/B transposed.
fn t(name: &str, m: usize, n: usize, k: usize, ta: bool, tb: bool) {
    let a = vec![0.5f32; m * k];
    let b = vec![0.25f32; k * n];
    let mut c = vec![0.0f32; m * n];
    let reps = (2e8 / (2.0 * (m * n * k) as f64)) as usize + 1;
    let run = |c: &mut [f32]| {
        let am = if ta {
            MatRef::from_column_major_slice(&a, k, m).transpose()
        } else {
            MatRef::from_column_major_slice(&a, m, k)
        };
        let bm = if tb {
            MatRef::from_column_major_slice(&b, n, k).transpose()
        } else {
            MatRef::from_column_major_slice(&b, k, n)
        };
        matmul(MatMut::from_column_major_slice_mut(c, m, n), Accum::Add, am, bm, 1.0f32, Par::Seq);
    };
    for _ in 0..10 {
        run(&mut c);
    }
    let reps = reps / 20 + 1;
    let mut dt = f64::INFINITY;
    for _ in 0..20 {
        let t0 = std::time::Instant::now();
        for _ in 0..reps {
            run(&mut c);
            std::hint::black_box(&mut c);
        }
        dt = dt.min(t0.elapsed().as_secs_f64() / reps as f64);
    }
    let gflops = 2.0 * (m * n * k) as f64 / dt / 1e9;
    println!("{name:6} {m}x{n}x{k} ta={ta} tb={tb}: {:.2} us, {gflops:.1} GFLOP/s", dt * 1e6);
}

fn main() {
    t("fwd", 600, 64, 300, false, false);
    t("dW", 600, 300, 64, false, true);
    t("dX", 300, 64, 600, true, false);
    t("fwd0", 300, 64, 32, false, false);
    t("dW0", 300, 32, 64, false, true);
    t("sq", 64, 64, 64, false, false);
    t("sqdW", 64, 64, 64, false, true);
    t("sqdX", 64, 64, 64, true, false);
    t("in0", 64, 64, 11, false, false);
    t("dW0s", 64, 11, 64, false, true);
    // Thin output layers (the hand-written kernels' job in the networks).
    t("thin1", 1, 64, 600, false, false);
    t("thin3", 3, 64, 600, false, false);
    t("thin1s", 1, 64, 64, false, false);
}

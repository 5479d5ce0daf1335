#![allow(clippy::print_stdout, missing_docs)]
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use std::time::Instant;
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
    let t0 = Instant::now();
    for _ in 0..reps {
        run(&mut c);
        std::hint::black_box(&mut c);
    }
    let dt = t0.elapsed().as_secs_f64() / reps as f64;
    println!(
        "{name} {m}x{n}x{k} ta={ta} tb={tb}: {:.2} us, {:.1} GFLOP/s",
        dt * 1e6,
        2.0 * (m * n * k) as f64 / dt / 1e9
    );
}
fn main() {
    for (ta, tb) in [(false, false), (true, false), (false, true)] {
        t("sq", 64, 64, 64, ta, tb);
    }
    t("in", 64, 64, 11, false, false);
    t("dw_in", 64, 11, 64, false, true);
    for (ta, tb) in [(false, false), (true, false), (false, true)] {
        t("big", 600, 64, 300, ta, tb);
    }
    t("big_in", 300, 64, 32, false, false);
    t("big_dw", 300, 32, 64, false, true);
    t("mv", 64, 1, 64, false, false);
    t("mvbig", 600, 1, 300, false, false);
}

//! Unit tests of the kernels: against naive sums and hand values, and every dispatch level
//! against the portable code, bit for bit.

use super::dense::{all_finite_portable, dot, dot_dispatch};
use super::elementwise::soft_update;
use super::*;

#[test]
fn dots_match_naive_sums() {
    let n = 70;
    let a: Vec<f32> = (0..n * 3).map(|i| ((i * 7) % 11) as f32 - 5.0).collect();
    let d: Vec<f32> = (0..n * 2).map(|i| ((i * 5) % 13) as f32 - 6.0).collect();
    let mut out = vec![1.0; 6];
    dots(&a, n, 3, &d, 2, &mut out, true);
    for b in 0..2 {
        for j in 0..3 {
            // Small integers: every order of summation is exact.
            let s: f32 = (0..n).map(|i| a[i + j * n] * d[i + b * n]).sum();
            assert_eq!(out[j + b * 3], 1.0 + s);
        }
    }
}

#[test]
fn avx2_dot_gives_the_bits_of_the_portable_one() {
    for n in [0, 1, 15, 16, 17, 31, 32, 33, 64, 300, 601] {
        let a: Vec<f32> = (0..n).map(|i| ((i as f32) * 0.7313).sin() * 1.37).collect();
        let b: Vec<f32> = (0..n).map(|i| ((i as f32) * 1.913).cos() / 3.1).collect();
        assert_eq!(dot_dispatch(&a, &b).to_bits(), dot(&a, &b).to_bits(), "n = {n}");
    }
}

#[test]
fn two_column_dots_give_the_bits_of_single_dots() {
    for n in [5, 16, 40, 64, 600] {
        let (r, batch) = (3, 5);
        let a: Vec<f32> = (0..n * r).map(|i| ((i as f32) * 0.37).sin()).collect();
        let d: Vec<f32> = (0..n * batch).map(|i| ((i as f32) * 0.91).cos() * 0.7).collect();
        let mut out = vec![0.0; r * batch];
        dots(&a, n, r, &d, batch, &mut out, false);
        for b in 0..batch {
            for j in 0..r {
                let want = dot(&a[j * n..(j + 1) * n], &d[b * n..(b + 1) * n]);
                assert_eq!(out[j + b * r].to_bits(), want.to_bits(), "n {n} b {b} j {j}");
            }
        }
    }
}

#[test]
fn all_finite_finds_nan_and_inf_anywhere() {
    let mut x = vec![1.0f32; 200];
    assert!(all_finite(&x) && all_finite_portable(&x));
    for i in [0, 31, 32, 63, 64, 127, 128, 199] {
        x[i] = f32::INFINITY;
        assert!(!all_finite_portable(&x));
        x[i] = f32::NAN;
        assert!(!all_finite(&x));
        x[i] = f32::NEG_INFINITY;
        assert!(!all_finite(&x));
        x[i] = 1.0;
    }
}

#[test]
fn soft_update_on_known_values() {
    // τ = 0.5: halfway; τ = 1: copy; τ = 0.25: 0.25·4 + 0.75·8 = 7.
    let mut t = [2.0f32, 8.0];
    soft_update(&mut t, &[4.0, 4.0], 0.5);
    assert_eq!(t, [3.0, 6.0]);
    soft_update(&mut t, &[4.0, 0.0], 0.25);
    assert_eq!(t, [3.25, 4.5]);
    soft_update(&mut t, &[-1.0, 9.0], 1.0);
    assert_eq!(t, [-1.0, 9.0]);
}

#[test]
fn thin_kernels_match_naive_products() {
    let (out, inp, batch) = (3, 5, 4);
    let w: Vec<f32> = (0..out * inp).map(|i| i as f32 - 7.0).collect();
    let dz: Vec<f32> = (0..out * batch).map(|i| (i % 5) as f32 - 2.0).collect();
    let x: Vec<f32> = (0..inp * batch).map(|i| (i % 7) as f32 - 3.0).collect();
    let mut gw = vec![0.0; out * inp];
    let mut tmp = vec![0.0; out * inp];
    thin_weight_grad(&dz, &x, out, inp, batch, &mut tmp, &mut gw);
    let mut wt = vec![0.0; out * inp];
    transpose(&w, out, inp, &mut wt);
    let mut dx = vec![0.0; inp * batch];
    thin_input_grad(&wt, &dz, out, inp, batch, &mut dx);
    for o in 0..out {
        for h in 0..inp {
            let s: f32 = (0..batch).map(|b| dz[o + b * out] * x[h + b * inp]).sum();
            assert_eq!(gw[o + h * out], s);
        }
    }
    for b in 0..batch {
        for h in 0..inp {
            let s: f32 = (0..out).map(|o| w[o + h * out] * dz[o + b * out]).sum();
            assert_eq!(dx[h + b * inp], s);
        }
    }
}

/// Deterministic values in (−1.5, 1.5) with some exact zeros and negative zeros (ReLU edges).
fn vals(n: usize, seed: u32) -> Vec<f32> {
    (0..n)
        .map(|i| match (i as u32).wrapping_mul(2_654_435_761).wrapping_add(seed) % 23 {
            0 => 0.0,
            1 => -0.0,
            _ => ((i as f32 + seed as f32) * 0.618_034).sin() * 1.5,
        })
        .collect()
}

/// The levels this CPU can run, lowest first.
fn levels() -> Vec<KernelLevel> {
    [KernelLevel::Portable, KernelLevel::Avx2, KernelLevel::Avx512]
        .into_iter()
        .filter(|&l| l <= detected_kernel_level())
        .collect()
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Runs every kernel on inputs of several sizes (with tails of every length mod 16) and returns
/// the bits of all outputs.
fn all_kernel_outputs() -> Vec<u32> {
    let mut out = Vec::new();
    for n in [1usize, 7, 16, 17, 31, 33, 64, 100, 601] {
        let x = vals(n * 3, 1);
        let w = vals(n * 3, 2);
        let mut d = vec![0.5f32; 3 * 2];
        dots(&w, n, 3, &x[..n * 2], 2, &mut d, true);
        out.extend(bits(&d));
        out.push(dot_dispatch(&w[..n], &x[..n]).to_bits());
        let (o, batch) = (3, 5);
        let dz = vals(o * batch, 3);
        let xin = vals(n * batch, 4);
        let (mut tmp, mut gw) = (vec![0.0; n * o], vec![0.0; n * o]);
        thin_weight_grad(&dz, &xin, o, n, batch, &mut tmp, &mut gw);
        out.extend(bits(&gw));
        let mut wt = vec![0.0; n * o];
        transpose(&w[..n * o], o, n, &mut wt);
        let mut dx = vec![0.0; n * batch];
        thin_input_grad(&wt, &dz, o, n, batch, &mut dx);
        out.extend(bits(&dx));
        let bias = vals(n, 5);
        let mut z = vals(n * 3, 6);
        add_bias(&mut z, &bias);
        out.extend(bits(&z));
        add_bias_relu(&mut z, &bias);
        out.extend(bits(&z));
        let mut g = vals(n * 3, 7);
        relu_backward(&mut g, &z);
        out.extend(bits(&g));
        let a: Vec<f32> = vals(n * 3, 8).iter().map(|v| v.tanh()).collect();
        tanh_backward(&mut g, &a);
        out.extend(bits(&g));
        let mut sums = vec![0.0; n];
        row_sums(&g, n, &mut sums);
        out.extend(bits(&sums));
        let mut p = vals(n, 9);
        let (mut m, mut v) = (vals(n, 10), vals(n, 11).iter().map(|x| x * x).collect::<Vec<_>>());
        let mut target = vals(n, 12);
        for step in 0..3 {
            let grad = vals(n, 13 + step);
            assert!(adam_step_and_soft_update(
                &mut p,
                &grad,
                &mut m,
                &mut v,
                &mut target,
                0.9,
                0.999,
                1e-3,
                1.7,
                1e-8,
                0.005
            ));
            let no_target: &mut [f32] = &mut [];
            assert!(adam_step_and_soft_update(
                &mut p, &grad, &mut m, &mut v, no_target, 0.9, 0.999, 1e-3, 1.7, 1e-8, 0.005
            ));
        }
        out.extend(bits(&p).into_iter().chain(bits(&m)).chain(bits(&v)).chain(bits(&target)));
        soft_update_params(&mut target, &p, 0.3);
        out.extend(bits(&target));
        out.push(u32::from(all_finite(&p)));
        p[n / 2] = f32::NAN;
        out.push(u32::from(all_finite(&p)));
    }
    out
}

#[test]
fn every_level_gives_the_bits_of_the_portable_kernels() {
    let portable = with_kernel_level(KernelLevel::Portable, all_kernel_outputs).unwrap();
    assert!(portable.len() > 10_000);
    for level in levels() {
        let got = with_kernel_level(level, all_kernel_outputs).unwrap();
        assert_eq!(got, portable, "{level:?} vs portable");
    }
    // On this machine's CPU class (the README's figures) the SIMD levels are really exercised.
    eprintln!("levels compared: {:?}", levels());
}

#[test]
fn soft_update_is_the_plain_formula_bit_for_bit() {
    for n in [0usize, 1, 15, 16, 17, 40, 1000] {
        let online = vals(n, 20);
        let start = vals(n, 21);
        for tau in [0.001f32, 0.005, 0.25, 1.0] {
            // θ' ← τθ + (1 − τ)θ', written out in the same order.
            let want: Vec<u32> =
                start.iter().zip(&online).map(|(&t, &o)| (tau * o + (1.0 - tau) * t).to_bits()).collect();
            let mut t = start.clone();
            soft_update(&mut t, &online, tau);
            assert_eq!(bits(&t), want, "inline, n {n}, tau {tau}");
            for level in levels() {
                let mut t = start.clone();
                with_kernel_level(level, || soft_update_params(&mut t, &online, tau)).unwrap();
                assert_eq!(bits(&t), want, "{level:?}, n {n}, tau {tau}");
                // Fused into Adam: the soft update of the freshly stepped parameters.
                let g = vals(n, 22);
                let (mut p1, mut m1, mut v1) = (online.clone(), vec![0.0; n], vec![0.0; n]);
                let (mut p2, mut m2, mut v2) = (p1.clone(), m1.clone(), v1.clone());
                let mut fused = start.clone();
                with_kernel_level(level, || {
                    adam_step_and_soft_update(
                        &mut p1, &g, &mut m1, &mut v1, &mut fused, 0.9, 0.999, 1e-3, 1.0, 1e-8, tau,
                    );
                    adam_step_and_soft_update(
                        &mut p2,
                        &g,
                        &mut m2,
                        &mut v2,
                        &mut [],
                        0.9,
                        0.999,
                        1e-3,
                        1.0,
                        1e-8,
                        tau,
                    );
                })
                .unwrap();
                assert_eq!(bits(&p1), bits(&p2));
                let plain: Vec<u32> =
                    start.iter().zip(&p2).map(|(&t, &o)| (tau * o + (1.0 - tau) * t).to_bits()).collect();
                assert_eq!(bits(&fused), plain, "fused, {level:?}, n {n}, tau {tau}");
            }
        }
    }
}

#[test]
fn forced_levels_apply_to_this_thread_and_are_restored() {
    let detected = detected_kernel_level();
    assert_eq!(kernel_level(), detected);
    with_kernel_level(KernelLevel::Portable, || {
        assert_eq!(kernel_level(), KernelLevel::Portable);
        // Another thread still sees the detected level.
        std::thread::spawn(move || assert_eq!(kernel_level(), detected)).join().unwrap();
        with_kernel_level(detected, || assert_eq!(kernel_level(), detected)).unwrap();
        assert_eq!(kernel_level(), KernelLevel::Portable);
    })
    .unwrap();
    assert_eq!(kernel_level(), detected);
    // Restored after a panic too.
    let r = std::panic::catch_unwind(|| {
        with_kernel_level(KernelLevel::Portable, || panic!("deliberate panic: the level must be restored"))
            .unwrap();
    });
    assert!(r.is_err());
    assert_eq!(kernel_level(), detected);
    // A level above the CPU's is refused, naming both.
    if detected < KernelLevel::Avx512 {
        let e = with_kernel_level(KernelLevel::Avx512, || ()).unwrap_err();
        assert_eq!(e, UnsupportedKernelLevel { requested: KernelLevel::Avx512, available: detected });
    }
}

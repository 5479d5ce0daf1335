//! Kinematics, rewards, episode ends, jitter and determinism of the environment.

use rl_core::rng::stream;
use rl_core::{Env, EnvError, Persist};
use sim2d::{Baseline, BaselinePolicy, Jitter, Layout, Physics, Pose, START_POSE, Sim2d};

fn empty_env(jitter: Jitter) -> Sim2d {
    Sim2d::new(Layout::new("empty", vec![]).unwrap(), Physics::paper(), jitter, stream(1, "env"))
}

// cos 6° and sin 6°, to 16 digits.
const COS6: f64 = 0.994_521_895_368_273_3;
const SIN6: f64 = 0.104_528_463_267_653_47;

#[test]
fn one_step_kinematics_for_a_minus_one_zero_one() {
    for (a, x, y, theta) in [
        (0.0f32, 43.0, 580.0, 0.0),
        (1.0, 40.0 + 3.0 * COS6, 580.0 + 3.0 * SIN6, 6f64.to_radians()),
        (-1.0, 40.0 + 3.0 * COS6, 580.0 - 3.0 * SIN6, -(6f64.to_radians())),
    ] {
        let mut env = empty_env(Jitter::NONE);
        env.reset(None).unwrap();
        let step = env.step(&[a]).unwrap();
        let p = env.pose();
        assert!(
            (p.x - x).abs() < 1e-12 && (p.y - y).abs() < 1e-12 && (p.theta - theta).abs() < 1e-15,
            "a={a}: {p:?}"
        );
        assert_eq!(step.reward, 1.0);
        assert!(!step.terminated && !step.truncated && !step.info.collision);
        assert_eq!(step.info.action_clipped, 0);
        assert_eq!(step.obs.len(), 5);
    }
}

#[test]
fn actions_outside_the_range_are_clipped_and_counted_nan_and_length_are_errors() {
    let mut env = empty_env(Jitter::NONE);
    env.reset(None).unwrap();
    let step = env.step(&[2.5]).unwrap();
    assert_eq!(step.info.action_clipped, 1);
    assert!((env.pose().y - (580.0 + 3.0 * SIN6)).abs() < 1e-12, "clipped to +1");
    assert!(matches!(env.step(&[f32::NAN]), Err(EnvError::ActionNan { index: 0 })));
    assert!(matches!(env.step(&[0.0, 0.0]), Err(EnvError::ActionLength { got: 2, expected: 1 })));
}

#[test]
fn step_before_reset_is_an_error() {
    let mut env = empty_env(Jitter::NONE);
    assert!(matches!(env.step(&[0.0]), Err(EnvError::NotRunning)));
}

/// Driving straight from (40, 580): the front bumper x + 20 reaches the right border x = 600 at
/// step n with 40 + 3n = 580, n = 180 (touching counts).
#[test]
fn a_border_hit_ends_the_episode_with_reward_zero() {
    let mut env = empty_env(Jitter::NONE);
    env.reset(None).unwrap();
    for n in 1..=179 {
        let s = env.step(&[0.0]).unwrap();
        assert!(s.reward == 1.0 && !s.terminated, "step {n}");
    }
    let s = env.step(&[0.0]).unwrap();
    assert_eq!(s.reward, 0.0);
    assert!(s.terminated && !s.truncated && s.info.collision);
    assert_eq!(env.pose().x, 580.0);
    assert!(matches!(env.step(&[0.0]), Err(EnvError::NotRunning)));
}

/// Turning with a = +1 drives into the bottom border; the step it ends on is where a naive
/// corner test (some corner with y ≥ 600) first holds.
#[test]
fn turning_into_the_bottom_border_matches_a_naive_corner_test() {
    let mut env = empty_env(Jitter::NONE);
    env.reset(None).unwrap();
    // Naive replay of the kinematics.
    let mut p = START_POSE;
    let mut expected = 0;
    for n in 1..100 {
        p.theta += 6f64.to_radians();
        p.x += 3.0 * p.theta.cos();
        p.y += 3.0 * p.theta.sin();
        if p.corners().iter().any(|c| c.1 >= 600.0) {
            expected = n;
            break;
        }
    }
    assert!(expected > 0);
    let mut total = 0.0;
    for n in 1.. {
        let s = env.step(&[1.0]).unwrap();
        total += s.reward;
        if s.terminated {
            assert_eq!(n, expected);
            assert_eq!(s.reward, 0.0);
            break;
        }
    }
    assert_eq!(total, f64::from(expected - 1));
}

/// The circle from the start stays clear of every border in an empty field (centre (58, 551.4),
/// radius 28.6 px; the outer corners sweep 43.5 px from it), so the episode runs to the limit.
#[test]
fn one_thousand_steps_truncate_without_terminating() {
    let mut env = empty_env(Jitter::NONE);
    let mut obs = env.reset(None).unwrap();
    let mut policy = BaselinePolicy::new(Baseline::Circle { after: 6 }, 0);
    let mut total = 0.0;
    for n in 1..=1000 {
        let s = env.step(&[policy.act(&obs)]).unwrap();
        total += s.reward;
        obs = s.obs;
        assert_eq!(s.truncated, n == 1000, "step {n}");
        assert!(!s.terminated);
    }
    assert_eq!(total, 1000.0);
    assert!(!env.is_running());
}

fn trajectory(env: &mut Sim2d, seed: Option<u64>, steps: usize) -> Vec<[u64; 3]> {
    let mut obs = env.reset(seed).unwrap();
    let mut policy = BaselinePolicy::new(Baseline::Random, 3);
    let mut out = vec![];
    for _ in 0..steps {
        let s = env.step(&[policy.act(&obs)]).unwrap();
        let p = env.pose();
        out.push([p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()]);
        obs = s.obs;
        if s.terminated || s.truncated {
            break;
        }
    }
    out
}

#[test]
fn same_seed_same_trajectory_bit_for_bit() {
    let layout = Layout::named("training").unwrap();
    let mk = || Sim2d::new(layout.clone(), Physics::paper(), Jitter::EVALUATION, stream(9, "env"));
    let (mut a, mut b) = (mk(), mk());
    for seed in 0..5 {
        assert_eq!(trajectory(&mut a, Some(seed), 300), trajectory(&mut b, Some(seed), 300));
    }
    // reset(None) continues the env's own stream: same stream → same start, next start differs.
    let (mut c, mut d) = (mk(), mk());
    c.reset(None).unwrap();
    d.reset(None).unwrap();
    assert_eq!(c.pose(), d.pose());
    let first = c.pose();
    c.reset(None).unwrap();
    assert_ne!(first, c.pose());
    // A seeded reset differs from another seed.
    a.reset(Some(1)).unwrap();
    let p1 = a.pose();
    a.reset(Some(2)).unwrap();
    assert_ne!(p1, a.pose());
}

#[test]
fn jittered_starts_stay_within_the_bounds_and_are_free() {
    let layout = Layout::named("training").unwrap();
    let mut env = Sim2d::new(layout, Physics::paper(), Jitter::EVALUATION, stream(0, "env"));
    for seed in 0..200 {
        env.reset(Some(seed)).unwrap();
        let p: Pose = env.pose();
        assert!((p.x - 40.0).abs() <= 10.0 && (p.y - 580.0).abs() <= 10.0);
        assert!(p.theta.abs() <= 30f64.to_radians() + 1e-12);
        assert!(!env.world().collides(&p));
    }
}

#[test]
fn persist_resumes_bit_identically() {
    let layout = Layout::named("generalization:2").unwrap();
    let mk = || Sim2d::new(layout.clone(), Physics::paper(), Jitter::EVALUATION, stream(5, "env"));
    let mut a = mk();
    let mut obs = a.reset(None).unwrap();
    let mut policy = BaselinePolicy::new(Baseline::Random, 11);
    for _ in 0..20 {
        obs = a.step(&[policy.act(&obs)]).unwrap().obs;
    }
    let mut bytes = Vec::new();
    a.save_state(&mut bytes).unwrap();
    let mut b = mk();
    b.load_state(&mut bytes.as_slice()).unwrap();
    let mut pb = policy.clone();
    let mut obs_b = obs.clone();
    for _ in 0..200 {
        if !a.is_running() {
            assert!(!b.is_running());
            break;
        }
        let sa = a.step(&[policy.act(&obs)]).unwrap();
        let sb = b.step(&[pb.act(&obs_b)]).unwrap();
        assert_eq!(sa, sb);
        assert_eq!(a.pose(), b.pose());
        obs = sa.obs;
        obs_b = sb.obs;
    }
    // The streams continue identically too.
    a.reset(None).unwrap();
    b.reset(None).unwrap();
    assert_eq!(a.pose(), b.pose());
    // Another layout refuses the state.
    let mut other = Sim2d::new(
        Layout::named("training").unwrap(),
        Physics::paper(),
        Jitter::EVALUATION,
        stream(5, "env"),
    );
    assert!(other.load_state(&mut bytes.as_slice()).is_err());
}

use std::io::{Read, Write};

use super::*;
use crate::persist::*;
use rand::RngExt;

struct Line {
    spec: EnvSpec,
    x: Real,
}
impl Persist for Line {
    fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        write_f32s(w, &[self.x])
    }
    fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        let mut v = [0.0];
        read_f32s_into(r, &mut v, "line")?;
        self.x = v[0];
        Ok(())
    }
}
impl Env for Line {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, _seed: Option<u64>) -> Result<Vec<Real>, EnvError> {
        self.x = 0.0;
        Ok(vec![self.x])
    }
    fn step(&mut self, action: &[Real]) -> Result<Step, EnvError> {
        let mut a = [0.0];
        let clipped = check_action(action, 1, &mut a)?;
        self.x += a[0];
        Ok(Step {
            obs: vec![self.x],
            reward: f64::from(a[0]),
            terminated: self.x.abs() > 5.0,
            truncated: false,
            info: StepInfo { collision: false, action_clipped: clipped, backend_restart: false },
        })
    }
}

struct Constant;
impl Persist for Constant {
    fn save_state(&self, _w: &mut dyn Write) -> Result<(), PersistError> {
        Ok(())
    }
    fn load_state(&mut self, _r: &mut dyn Read) -> Result<(), PersistError> {
        Ok(())
    }
}
impl Agent for Constant {
    fn state_dim(&self) -> usize {
        1
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn begin_episode(&mut self) {}
    fn act(&mut self, _s: &[Real], mode: Mode, rng: &mut dyn Rng) -> Result<Vec<Real>, AgentError> {
        Ok(vec![if mode == Mode::Explore { rng.random::<f32>() } else { 0.5 }])
    }
    fn observe(&mut self, _t: Transition<'_>) -> Result<(), AgentError> {
        Ok(())
    }
    fn update(&mut self, _rng: &mut dyn Rng) -> Result<Option<UpdateStats>, AgentError> {
        Ok(None)
    }
    fn save(&self, _dir: &std::path::Path) -> Result<(), AgentError> {
        Ok(())
    }
    fn load(&mut self, _dir: &std::path::Path) -> Result<(), AgentError> {
        Ok(())
    }
}

struct OneCategory;
impl Persist for OneCategory {
    fn save_state(&self, _w: &mut dyn Write) -> Result<(), PersistError> {
        Ok(())
    }
    fn load_state(&mut self, _r: &mut dyn Read) -> Result<(), PersistError> {
        Ok(())
    }
}
impl Clusterer for OneCategory {
    fn input_dim(&self) -> usize {
        1
    }
    fn state_dim(&self) -> usize {
        2
    }
    fn encode(&self, x: &[Real], out: &mut [Real]) -> Result<(), ClusterError> {
        out[0] = x[0];
        out[1] = 1.0 - x[0];
        Ok(())
    }
    fn learn(&mut self, x: &[Real]) -> Result<Resonance, ClusterError> {
        self.classify(x)
    }
    fn classify(&self, _x: &[Real]) -> Result<Resonance, ClusterError> {
        Ok(Resonance { category: 0, match_value: 1.0, created: false, resonant: true })
    }
    fn write_prototype(&self, category: usize, out: &mut [Real]) -> Result<(), ClusterError> {
        if category != 0 {
            return Err(ClusterError::UnknownCategory { category, count: 1 });
        }
        out.fill(0.5);
        Ok(())
    }
    fn n_categories(&self) -> usize {
        1
    }
}

#[test]
fn traits_are_object_safe_and_send() {
    let spec = EnvSpec::new(1, 1, vec![-5.0], vec![5.0]).unwrap();
    let mut env: Box<dyn Env> = Box::new(Line { spec, x: 0.0 });
    let mut agent: Box<dyn Agent> = Box::new(Constant);
    let mut clusterer: Option<Box<dyn Clusterer>> = Some(Box::new(OneCategory));
    let mut rng = rng::stream(7, "test");
    let obs = env.reset(None).unwrap();
    let a = agent.act(&obs, Mode::Greedy, &mut rng).unwrap();
    let step = env.step(&[3.0]).unwrap();
    assert_eq!(step.obs, vec![1.0]);
    assert_eq!(step.info.action_clipped, 1);
    assert_eq!(a, vec![0.5]);
    let c = clusterer.as_mut().unwrap();
    assert_eq!(c.learn(&[0.3]).unwrap().category, 0);
    fn is_send<T: Send + ?Sized>(_: &T) {}
    is_send(&env);
    is_send(&agent);
}

#[test]
fn check_action_rejects_nan_and_wrong_length() {
    let mut out = [0.0; 2];
    assert!(matches!(check_action(&[0.0], 2, &mut out), Err(EnvError::ActionLength { got: 1, expected: 2 })));
    assert!(matches!(check_action(&[0.0, f32::NAN], 2, &mut out), Err(EnvError::ActionNan { index: 1 })));
    assert_eq!(check_action(&[-1.5, 0.25], 2, &mut out).unwrap(), 1);
    assert_eq!(out, [-1.0, 0.25]);
}

#[test]
fn normalise_maps_bounds_and_counts_clips() {
    let spec = EnvSpec::new(3, 1, vec![0.0, -1.0, 10.0], vec![60.0, 1.0, 20.0]).unwrap();
    let mut out = [0.0; 3];
    // 30/60 = 0.5; (0 - -1)/2 = 0.5; 25 is above 20 → 1, clipped.
    assert_eq!(spec.normalise_into(&[30.0, 0.0, 25.0], &mut out).unwrap(), 1);
    assert_eq!(out, [0.5, 0.5, 1.0]);
    let err = spec.normalise_into(&[30.0, f32::INFINITY, 15.0], &mut out).unwrap_err();
    assert_eq!(
        err,
        SpecError::NonFinite(NonFiniteError { what: "observation", index: 1, value: f64::INFINITY })
    );
}

#[test]
fn spec_rejects_bad_bounds() {
    assert_eq!(
        EnvSpec::new(2, 1, vec![0.0, 1.0], vec![1.0, 1.0]).unwrap_err(),
        SpecError::BadBounds { index: 1, low: 1.0, high: 1.0 }
    );
    assert!(matches!(EnvSpec::new(2, 1, vec![0.0], vec![1.0, 1.0]), Err(SpecError::BoundsLength { .. })));
    assert!(matches!(EnvSpec::new(1, 0, vec![0.0], vec![1.0]), Err(SpecError::ZeroDim { field: "act_dim" })));
}

#[test]
fn persist_helpers_round_trip_exactly() {
    let mut buf = Vec::new();
    write_header(&mut buf, b"TESTTEST", 3).unwrap();
    write_u64(&mut buf, u64::MAX - 1).unwrap();
    let xs = [0.1f32, -0.0, f32::MIN_POSITIVE, 1e-45];
    write_f32s(&mut buf, &xs).unwrap();
    let mut g = rng::stream(1, "x");
    write_value(&mut buf, &g).unwrap();
    let mut r = buf.as_slice();
    read_header(&mut r, b"TESTTEST", 3, "t").unwrap();
    assert_eq!(read_u64(&mut r).unwrap(), u64::MAX - 1);
    let back = read_f32s(&mut r, 10, "xs").unwrap();
    assert_eq!(
        back.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        xs.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    let mut h: rng::RlRng = read_value(&mut r, "rng").unwrap();
    assert_eq!(g.random::<u64>(), h.random::<u64>());
    let mut bad = Vec::new();
    write_header(&mut bad, b"TESTTEST", 2).unwrap();
    assert!(matches!(
        read_header(&mut bad.as_slice(), b"TESTTEST", 3, "t"),
        Err(PersistError::Format { .. })
    ));
}

#[test]
fn streams_are_independent_and_repeatable() {
    let a: u64 = rng::stream(5, "env").random();
    let b: u64 = rng::stream(5, "env").random();
    let c: u64 = rng::stream(5, "ddpg.noise").random();
    let d: u64 = rng::stream(6, "env").random();
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_ne!(a, d);
    // SplitMix64 reference value for input 0 (Vigna's splitmix64.c first output).
    assert_eq!(rng::splitmix64(0), 0xe220_a839_7b1d_cdaf);
}

#[test]
fn atomic_write_replaces_whole_file_or_nothing() {
    let dir = std::env::temp_dir().join(format!("rlcore-atomic-{}", std::process::id()));
    let path = dir.join("f.txt");
    io::write_atomic(&path, b"first").unwrap();
    let failed: Result<(), std::io::Error> = io::write_atomic_with(&path, |w| {
        w.write_all(b"partial")?;
        Err(std::io::Error::other("boom"))
    });
    assert!(failed.is_err());
    assert_eq!(std::fs::read(&path).unwrap(), b"first");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "temp file cleaned up");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn atomic_writes_of_one_path_from_several_threads_never_collide() {
    // Each thread writes whole files of its own byte; with a temporary name shared by the process,
    // one thread's rename takes the other's file away (NotFound) or publishes it half written.
    let dir = std::env::temp_dir().join(format!("rlcore-atomic-threads-{}", std::process::id()));
    let path = dir.join("f.bin");
    std::thread::scope(|s| {
        for t in 0..4u8 {
            let path = &path;
            s.spawn(move || {
                for _ in 0..100 {
                    io::write_atomic(path, &[b'a' + t; 4096]).unwrap();
                }
            });
        }
    });
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes.len(), 4096);
    assert!(bytes.iter().all(|&b| b == bytes[0]), "a whole file of one writer");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "no temporary file left");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn line() -> Line {
    Line { spec: EnvSpec::new(1, 1, vec![-5.0], vec![5.0]).unwrap(), x: 0.0 }
}

#[test]
fn observe_state_normalises_then_takes_the_prototype() {
    use crate::episode::{ComponentError, observe_state};
    let spec = EnvSpec::new(1, 1, vec![0.0], vec![60.0]).unwrap();
    let (mut unit, mut enc, mut out) = ([0.0], [9.0; 2], [0.0]);
    // No clusterer: the state is the observation in [0, 1]; 75 is clipped to 1.
    let r = observe_state(&spec, None, true, &[75.0], &mut unit, &mut enc, &mut out, "t").unwrap();
    assert_eq!((r.0, r.1, out), (1, None, [1.0]));
    let mut c = OneCategory;
    let mut state = [0.0; 2];
    let (clipped, res) =
        observe_state(&spec, Some(&mut c), true, &[15.0], &mut unit, &mut enc, &mut state, "t").unwrap();
    // 15 / 60 = 0.25, complement coded [0.25, 0.75]; the prototype of category 0 is [0.5, 0.5].
    assert_eq!((clipped, res.map(|r| r.category), state, enc), (0, Some(0), [0.5, 0.5], [0.25, 0.75]));
    // Classifying leaves `encoded` as it was.
    enc = [9.0; 2];
    observe_state(&spec, Some(&mut c), false, &[15.0], &mut unit, &mut enc, &mut state, "t").unwrap();
    assert_eq!(enc, [9.0; 2]);
    let e =
        observe_state(&spec, None, true, &[f32::NAN], &mut unit, &mut enc, &mut out, "run 3").unwrap_err();
    assert!(matches!(e, ComponentError::Spec(ref at, _) if at == "run 3"), "{e}");
    assert!(e.to_string().starts_with("run 3: observation: "), "{e}");
}

#[test]
fn greedy_episode_sums_the_external_reward_to_the_end() {
    use crate::episode::{greedy_episode, greedy_episodes};
    // Constant's greedy action is 0.5: x = 0.5 k, and the episode ends when x > 5, at k = 11.
    let (mut env, mut agent) = (line(), Constant);
    let mut seen = Vec::new();
    let o = greedy_episode(&mut env, &mut agent, None, 4, "t", &mut |e: &Line| seen.push(e.x)).unwrap();
    assert_eq!((o.reward, o.steps, o.collided, o.trail), (5.5, 11, false, None));
    let want: Vec<Real> = (0..=11).map(|k| 0.5 * k as Real).collect();
    assert_eq!(seen, want);
    let all = greedy_episodes(&mut env, &mut agent, Some(&mut OneCategory), 3, 10, "t").unwrap();
    assert_eq!(all.iter().map(|o| o.reward).collect::<Vec<_>>(), [5.5; 3]);
}

#[test]
fn update_sums_average_each_loss_over_its_own_updates() {
    let mut sums = UpdateSums::default();
    let mut td3 = UpdateStats::new(1.0, None);
    td3.extra.push("q2_loss", 3.0);
    sums.add(&td3);
    let mut second = UpdateStats::new(2.0, Some(-4.0));
    second.extra.push("q2_loss", 5.0);
    sums.add(&second);
    let m = sums.take_means();
    // q_loss over 2 updates, policy_loss over the 1 that trained the actor, q2_loss over 2.
    assert_eq!(m.q_loss, Some(1.5));
    assert_eq!(m.policy_loss, Some(-4.0));
    assert_eq!(m.extra, [("q2_loss".to_string(), 4.0)]);
    // Taking the means starts the next record afresh.
    assert_eq!(sums, UpdateSums::default());
    assert_eq!(sums.take_means(), UpdateMeans::default());
}

/// A shaper that doubles the external reward and adds the match value: r = 2·r_ext + P_J.
struct Double;
impl Persist for Double {}
impl RewardShaper for Double {
    fn shape(&mut self, input: ShapeInput<'_>) -> Result<Shaped, ShapeError> {
        let p = f64::from(input.resonance.match_value);
        let reward = 2.0 * input.external + p;
        Ok(Shaped { reward, curiosity: p, raw_curiosity: p, eta: 2.0, xi: 1.0 })
    }
}

#[test]
fn the_pipeline_maps_to_the_unit_box_then_the_prototype_and_shapes_the_reward() {
    use crate::train::Pipeline;
    let spec = EnvSpec::new(1, 1, vec![0.0], vec![60.0]).unwrap();
    // No clusterer: the state is the observation in [0, 1]; 15 / 60 = 0.25, 75 is clipped to 1.
    let mut plain = Pipeline::new(spec.clone(), None, Some(Box::new(Double))).unwrap();
    assert_eq!((plain.reset(&[15.0]).unwrap(), plain.state()), (0, &[0.25][..]));
    let seen = plain.step(&[75.0], 3.0).unwrap();
    // Without a clusterer the shaper is not used: the external reward.
    assert_eq!((seen.clipped, seen.reward, seen.resonance, plain.next_state()), (1, 3.0, None, &[1.0][..]));
    plain.advance();
    assert_eq!(plain.state(), [1.0]);
    // OneCategory: the state is its prototype [0.5, 0.5]; Double: 2 · 3 + P_J (1) = 7.
    let mut art = Pipeline::new(spec.clone(), Some(Box::new(OneCategory)), Some(Box::new(Double))).unwrap();
    assert_eq!(art.state_dim(), 2);
    art.reset(&[15.0]).unwrap();
    assert_eq!(art.state(), [0.5, 0.5]);
    let seen = art.step(&[30.0], 3.0).unwrap();
    assert_eq!(
        (seen.reward, seen.shaped.map(|s| s.eta), art.next_state()),
        (7.0, Some(2.0), &[0.5, 0.5][..])
    );
    // A NaN observation names the stage; a clusterer of another input length is refused.
    let e = art.step(&[f32::NAN], 0.0).unwrap_err();
    assert!(e.within("run 1").to_string().starts_with("run 1: observation: "));
    let two = EnvSpec::new(2, 1, vec![0.0; 2], vec![1.0; 2]).unwrap();
    assert!(Pipeline::new(two, Some(Box::new(OneCategory)), None).is_err());
}

/// One observed transition: state, action, reward, next state, terminated.
type Seen = (Vec<Real>, Vec<Real>, f64, Vec<Real>, bool);

/// An agent that acts 2.0 always and keeps every transition it observes.
#[derive(Default)]
struct Recording(Vec<Seen>);
impl Persist for Recording {}
impl Agent for Recording {
    fn state_dim(&self) -> usize {
        1
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn begin_episode(&mut self) {}
    fn act(&mut self, _s: &[Real], _mode: Mode, _rng: &mut dyn Rng) -> Result<Vec<Real>, AgentError> {
        Ok(vec![2.0]) // clipped to 1 by the environment
    }
    fn observe(&mut self, t: Transition<'_>) -> Result<(), AgentError> {
        self.0.push((t.state.to_vec(), t.action.to_vec(), t.reward, t.next_state.to_vec(), t.terminated));
        Ok(())
    }
    fn update(&mut self, _rng: &mut dyn Rng) -> Result<Option<UpdateStats>, AgentError> {
        Ok(Some(UpdateStats::new(1.0, None)))
    }
    fn save(&self, _dir: &std::path::Path) -> Result<(), AgentError> {
        Ok(())
    }
    fn load(&mut self, _dir: &std::path::Path) -> Result<(), AgentError> {
        Ok(())
    }
}

#[test]
fn the_trainer_runs_algorithm_1_step_by_step_and_records_on_schedule() {
    use crate::train::{Flow, Pipeline, Trainer};
    // Line: x ← x + a (a clipped to 1), reward a, terminated when |x| > 5, i.e. at step 6.
    let mut env = line();
    let pipeline = Pipeline::new(env.spec().clone(), None, None).unwrap();
    let (mut t, mut agent) = (Trainer::new(pipeline, 9, "test"), Recording::default());
    let mut records = Vec::new();
    let mut on_record =
        |t: &mut Trainer, _: &mut dyn Agent| -> Result<Flow, crate::episode::ComponentError> {
            records.push((t.counters.step, t.counters.episodes));
            Ok(if t.counters.step >= 8 { Flow::Stop } else { Flow::Continue })
        };
    t.train(&mut env, &mut agent, 20, 4, &mut on_record).unwrap();
    // Records at steps 4 and 8; the callback stopped the loop at 8.
    assert_eq!(records, [(4, 0), (8, 1)]);
    assert_eq!((t.counters.step, t.counters.episodes, t.counters.losses.n_updates), (8, 1, 8));
    // States are (x + 5) / 10 on the spec's [−5, 5]: 0.5, 0.6, …; the 6th step ends the episode.
    let r = &agent.0;
    assert_eq!(r.len(), 8);
    assert_eq!((r[0].0[0], r[0].1[0], r[0].2, r[0].3[0], r[0].4), (0.5, 2.0, 1.0, 0.6, false));
    assert!((r[5].3[0] - 1.0).abs() < 1e-6 && r[5].4, "{:?}", r[5]);
    assert_eq!(r[6].0, [0.5], "a new episode starts from the reset");
    assert_eq!(t.context("act"), "test at step 8: act");
}

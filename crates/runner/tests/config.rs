//! Config loading and checking: defaults, agent tables, and every problem placed at its key's line.

use std::path::{Path, PathBuf};

use runner::{ArmKind, ConfigError, EnvFactory, Overrides, Registry, ValidExperiment, config};
use torcs_link::experiment::TorcsSection;

const BASE: &str = "name = \"t\"\nseeds = [0, 1]\n[train]\nsteps = 100\n[eval]\nevery = 50\n\
                    [env.sim2d]\n[[arms]]\nname = \"DDPG\"\n[[arms]]\nname = \"FART\"\n\
                    clusterer = { fuzzy_art = { vigilance = 0.9 } }\n";

fn parse(text: &str, o: &Overrides) -> Result<ValidExperiment, ConfigError> {
    config::parse(text, Path::new("x.toml"), o, &Registry::default())
}

/// (key, line, column, message) of the error of `text`.
fn err(text: &str, o: &Overrides) -> (String, usize, usize, String) {
    match parse(text, o).unwrap_err() {
        ConfigError::Invalid { key, line, column, message, .. }
        | ConfigError::Parse { key, line, column, message, .. } => (key, line, column, message),
        e => panic!("{e}"),
    }
}

/// `(from, to, key, line, words)`: replacing `from` by `to` in `base` fails at `key` on `line`.
fn cases(base: &str, cases: &[(&str, &str, &str, usize, &str)]) {
    for &(from, to, key, line, words) in cases {
        assert!(base.contains(from), "{from}");
        let (k, l, _, m) = err(&base.replacen(from, to, 1), &Overrides::default());
        assert_eq!((k.as_str(), l), (key, line), "{to}: {m}");
        assert!(m.contains(words), "{to}: {m}");
    }
}

#[test]
fn base_parses_with_defaults() {
    let v = parse(BASE, &Overrides::default()).unwrap();
    let e = v.experiment();
    assert_eq!((e.eval.episodes, e.eval.generalization_episodes), (10, 5));
    assert_eq!(e.output, PathBuf::from("runs"));
    assert_eq!(e.arms[1].kind(), ArmKind::Clustered);
    assert_eq!(e.dir(), PathBuf::from("runs/t"));
    // The resolved experiment: DDPG with every default, tagged; sim2d's defaults filled in.
    let ddpg: ddpg::DdpgParams = v.resolved().agent["ddpg"].clone().try_into().unwrap();
    assert_eq!(ddpg, ddpg::DdpgParams::default());
    assert_eq!(v.resolved().env["sim2d"]["max_steps"].as_integer(), Some(1000));
}

#[test]
fn every_problem_names_its_key_and_line() {
    cases(
        BASE,
        &[
            ("name = \"t\"", "name = \"a/b\"", "name", 1, "not allowed"),
            ("seeds = [0, 1]", "seeds = [0, 0]", "seeds[1]", 2, "twice"),
            ("seeds = [0, 1]", "seeds = []", "seeds", 2, "at least one"),
            ("steps = 100", "steps = 0", "train.steps", 4, "at least 1"),
            ("steps = 100", "stpes = 100", "train.stpes", 4, "unknown field"),
            ("every = 50", "every = 0", "eval.every", 6, "at least 1"),
            ("every = 50", "every = 50\nepisodes = 0", "eval.episodes", 7, "at least 1"),
            ("name = \"FART\"", "name = \"DDPG\"", "arms[1].name", 11, "twice"),
            ("[env.sim2d]", "[env.sim2d]\nmax_steps = 0", "env.sim2d.max_steps", 8, "max_steps"),
            ("[env.sim2d]", "[env.sim2d]\nmax_stps = 5", "env.sim2d.max_stps", 8, "unknown field"),
            ("[env.sim2d]", "[env.sim2d]\nspeed = \"fast\"", "env.sim2d.speed", 8, "invalid type"),
            ("[env.sim2d]", "[report]\nbaseline = \"fancy\"\n[env.sim2d]", "report.baseline", 8, "fancy"),
            ("[env.sim2d]", "[env.carla]", "env.carla", 7, "sim2d, torcs"),
            ("[env.sim2d]", "[env.sim2d]\n[env.torcs]", "env", 7, "exactly one"),
            ("vigilance = 0.9", "vigilance = 1.5", "arms[1].clusterer.fuzzy_art.vigilance", 12, "[0, 1]"),
            (
                "vigilance = 0.9",
                "vigilance = 0.9, choice = 0.0",
                "arms[1].clusterer.fuzzy_art.choice",
                12,
                "> 0",
            ),
            (
                "name = \"DDPG\"",
                "name = \"DDPG\"\ncuriosity = {}",
                "arms[0].curiosity",
                10,
                "needs a clusterer",
            ),
            (
                "clusterer = { fuzzy_art = { vigilance = 0.9 } }",
                "clusterer = { fuzzy_art = { vigilance = 0.9 } }\ncuriosity = { epsilon = 0.0 }",
                "arms[1].curiosity.epsilon",
                13,
                "epsilon",
            ),
        ],
    );
}

#[test]
fn agent_tables_flat_tagged_and_per_arm() {
    // The flat [agent] is DDPG: its keys keep their dotted paths (agent.warmup_steps, agent.noise…).
    let flat = BASE.replace(
        "[[arms]]\nname = \"DDPG\"",
        "[agent]\nhidden = [8]\nwarmup_steps = 5\n[[arms]]\nname = \"DDPG\"",
    );
    let tagged = flat.replace("[agent]", "[agent.ddpg]");
    let (a, b) =
        (parse(&flat, &Overrides::default()).unwrap(), parse(&tagged, &Overrides::default()).unwrap());
    assert_eq!(a.resolved(), b.resolved(), "flat [agent] = [agent.ddpg]");
    let p: ddpg::DdpgParams = a.resolved().agent["ddpg"].clone().try_into().unwrap();
    assert_eq!((p.hidden, p.warmup_steps), (vec![8], 5));
    cases(
        &flat,
        &[
            ("warmup_steps = 5", "warmup_steps = 5\ngamma = 1.5", "agent.gamma", 11, "[0, 1]"),
            ("hidden = [8]", "hidden = [8, 0]", "agent.hidden[1]", 9, "hidden[1]"),
            ("warmup_steps = 5", "warmup_steps = 5\nbatch_size = 0", "agent.batch_size", 11, "batch_size"),
            (
                "warmup_steps = 5",
                "warmup_steps = 5\nnoise = { gaussian = { sigma = -1.0 } }",
                "agent.noise.gaussian.sigma",
                11,
                "sigma",
            ),
            ("warmup_steps = 5", "warmup_stps = 5", "agent.warmup_stps", 10, "unknown field"),
            ("warmup_steps = 5", "warmup_steps = 5\n[agent.td3]", "agent.td3", 11, "selects the agent"),
        ],
    );
    // TD3 by tag, and its own fields.
    let td3 =
        BASE.replace("[[arms]]\nname = \"DDPG\"", "[agent.td3]\npolicy_delay = 3\n[[arms]]\nname = \"DDPG\"");
    let v = parse(&td3, &Overrides::default()).unwrap();
    let p: ddpg::Td3Params = v.resolved().agent["td3"].clone().try_into().unwrap();
    assert_eq!((p.policy_delay, p.target_noise, p.target_noise_clip), (3, 0.2, 0.5));
    cases(
        &td3,
        &[
            ("policy_delay = 3", "policy_delay = 0", "agent.td3.policy_delay", 9, "policy_delay"),
            ("policy_delay = 3", "target_noise = -0.1", "agent.td3.target_noise", 9, "≥ 0"),
            ("policy_delay = 3", "policy_dealy = 3", "agent.td3.policy_dealy", 9, "unknown field"),
        ],
    );
    // An arm's own agent replaces [agent] for that arm only.
    let own = "clusterer = { fuzzy_art = { vigilance = 0.9 } }\nagent = { td3 = { hidden = [16] } }\n";
    let v =
        parse(&BASE.replace("clusterer = { fuzzy_art = { vigilance = 0.9 } }\n", own), &Overrides::default())
            .unwrap();
    let r = v.resolved();
    assert!(r.arms[0].agent.is_none());
    let p: ddpg::Td3Params = r.arms[1].agent.as_ref().unwrap()["td3"].clone().try_into().unwrap();
    assert_eq!(p.hidden, [16]);
    let bad = BASE.replace("clusterer = { fuzzy_art = { vigilance = 0.9 } }\n", &own.replace("[16]", "[0]"));
    let (k, l, _, m) = err(&bad, &Overrides::default());
    assert_eq!((k.as_str(), l), ("arms[1].agent.td3.hidden[0]", 13), "{m}");
}

#[test]
fn columns_point_at_the_key() {
    let (_, line, col, _) = err(&BASE.replace("every = 50", "every = 0"), &Overrides::default());
    assert_eq!((line, col), (6, 1));
    let text = BASE.replace("vigilance = 0.9", "vigilance = 1.5");
    let (_, line, col, _) = err(&text, &Overrides::default());
    assert_eq!((line, col), (12, 29), "the column of `vigilance` in the inline table");
    // A key absent from the file (a default that does not fit): the line of its table.
    let text = BASE.replace("[env.sim2d]", "[agent]\nreplay_capacity = 10\n[env.sim2d]");
    let (k, line, _, m) = err(&text, &Overrides::default());
    assert_eq!((k.as_str(), line), ("agent.batch_size", 7), "{m}");
    assert!(err(&text, &Overrides::default()).3.contains("exceeds replay_capacity"));
}

#[test]
fn overrides_are_validated_too() {
    let (k, _, _, m) = err(BASE, &Overrides { seeds: Some(0), ..Overrides::default() });
    assert_eq!(k, "seeds");
    assert!(m.contains("at least one"));
    let o = Overrides { seeds: Some(1), steps: Some(7), out: Some("o".into()) };
    let v = parse(BASE, &o).unwrap();
    let e = v.experiment();
    assert_eq!((e.seeds.len(), e.train.steps, e.dir()), (1, 7, PathBuf::from("o/t")));
}

const TORCS: &str = "name = \"t\"\nseeds = [0]\n[train]\nsteps = 100\n[env.torcs]\n\
                     test_track = \"ruudskogen-like\"\n[env.torcs.train]\nmax_steps = 50\n\
                     [env.torcs.train.simulator]\ntrack = \"alpine-like\"\n[[arms]]\nname = \"DDPG\"\n";

#[test]
fn torcs_section_parses_with_defaults() {
    let v = parse(TORCS, &Overrides::default()).unwrap();
    let t: TorcsSection = v.experiment().env_section("torcs").unwrap().unwrap();
    assert_eq!((t.train.max_steps, t.test_runs, t.train.port), (50, 10, 3001));
    assert_eq!(t.test_track.map(|t| t.name()), Some("ruudskogen-like"));
    assert!(t.test.is_none());
    assert_eq!(v.envs().layouts().len(), 10);
}

#[test]
fn torcs_problems_name_key_and_line() {
    cases(
        TORCS,
        &[
            ("max_steps = 50", "max_steps = 0", "env.torcs.train.max_steps", 8, "max_steps"),
            ("max_steps = 50", "max_stps = 5", "env.torcs.train.max_stps", 8, "unknown field"),
            (
                "test_track = \"ruudskogen-like\"",
                "test_track = \"ruudskogen-like\"\ntest_runs = 0",
                "env.torcs.test_runs",
                7,
                "1..=1000",
            ),
            (
                "test_track = \"ruudskogen-like\"",
                "test_track = \"monza\"",
                "env.torcs.test_track",
                6,
                "alpine-like",
            ),
            (
                "[env.torcs.train.simulator]\ntrack = \"alpine-like\"\n",
                "",
                "env.torcs.test_track",
                6,
                "needs",
            ),
            (
                "[[arms]]",
                "[env.torcs.test]\nmax_steps = 9\n[[arms]]",
                "env.torcs.test_track",
                6,
                "exclude each other",
            ),
            ("[[arms]]", "[report]\nbaseline = \"reactive\"\n[[arms]]", "report.baseline", 12, "no baseline"),
        ],
    );
    // Neither a test track nor a test table: the section itself.
    let (k, l, _, m) =
        err(&TORCS.replacen("test_track = \"ruudskogen-like\"\n", "", 1), &Overrides::default());
    assert_eq!((k.as_str(), l), ("env.torcs", 5), "{m}");
    assert!(m.contains("name the test environment"), "{m}");
    // A missing required table of the section.
    let (k, _, _, m) = err(
        "name = \"t\"\nseeds = [0]\n[train]\nsteps = 1\n[env.torcs]\n[[arms]]\nname = \"D\"\n",
        &Overrides::default(),
    );
    assert_eq!(k, "env.torcs", "{m}");
    assert!(m.contains("missing field `train`"), "{m}");
}

/// A user's own environment section, registered beside the built-in ones.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
struct Toy {
    length: u32,
}

impl Default for Toy {
    fn default() -> Self {
        Self { length: 3 }
    }
}

#[test]
fn registered_environments_are_checked_and_located_like_built_in_ones() {
    struct NoEnvs;
    impl EnvFactory for NoEnvs {
        fn train_env(
            &self,
            _run: &rl_core::experiment::RunContext<'_>,
        ) -> Result<Box<dyn rl_core::Env>, runner::BuildError> {
            unimplemented!("not built in this test")
        }
        fn eval_env(
            &self,
            _run: &rl_core::experiment::RunContext<'_>,
        ) -> Result<Box<dyn rl_core::Env>, runner::BuildError> {
            unimplemented!("not built in this test")
        }
        fn layouts(&self) -> Vec<String> {
            vec!["toy:1".into()]
        }
        fn layout_env(
            &self,
            _: &str,
            _run: &rl_core::experiment::RunContext<'_>,
        ) -> Result<Box<dyn rl_core::Env>, runner::BuildError> {
            unimplemented!("not built in this test")
        }
    }
    let reg = Registry::default().env("toy", |t: Toy, _ctx: &runner::EnvContext<'_>| {
        if t.length == 0 {
            return Err(runner::FieldError::new("length", "must be at least 1, got 0"));
        }
        Ok(Box::new(NoEnvs) as Box<dyn EnvFactory>)
    });
    assert_eq!(reg.env_tags(), ["sim2d", "torcs", "toy"]);
    let text = BASE.replace("[env.sim2d]", "[env.toy]\nlength = 4");
    let v = config::parse(&text, Path::new("x.toml"), &Overrides::default(), &reg).unwrap();
    assert_eq!(v.envs().layouts(), ["toy:1"]);
    for (to, key, words) in
        [("length = 0", "env.toy.length", "at least 1"), ("lenght = 4", "env.toy.lenght", "unknown")]
    {
        let e =
            config::parse(&text.replace("length = 4", to), Path::new("x.toml"), &Overrides::default(), &reg);
        let msg = e.unwrap_err().to_string();
        assert!(msg.starts_with(&format!("x.toml:8:1: key `{key}`: ")) && msg.contains(words), "{msg}");
    }
    // Without the entry, the tag is unknown.
    assert!(
        parse(&text, &Overrides::default()).unwrap_err().to_string().contains("unknown environment `toy`")
    );
}

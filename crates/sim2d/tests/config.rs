//! The `[env.sim2d]` section: TOML shape, defaults, one test per ParamsError variant.

use rl_core::Env;
use sim2d::{FamilyRef, Jitter, LayoutRef, ParamsError, Sim2dConfig};

#[test]
fn defaults_are_the_paper() {
    let c = Sim2dConfig::default();
    assert_eq!((c.max_steps, c.speed, c.turn_deg, c.sensor_range), (1000, 3.0, 6.0, 60.0));
    assert_eq!(c.start_jitter, Jitter::NONE);
    assert_eq!(c.eval_jitter, Jitter { heading_deg: 30.0, position_px: 10.0 });
    let v = c.check().unwrap();
    assert_eq!(v.layout().name(), "training");
    assert_eq!(v.generalization_layouts().len(), 10);
    assert_eq!(v.generalization_envs().len(), 10);
    let mut e = v.evaluation_env();
    e.reset(Some(3)).unwrap();
    assert_ne!(e.pose(), sim2d::START_POSE);
    let mut t = v.training_env(rl_core::rng::stream(0, "env"));
    t.reset(None).unwrap();
    assert_eq!(t.pose(), sim2d::START_POSE);
}

#[test]
fn toml_shapes_parse() {
    let c: Sim2dConfig = toml::from_str("").unwrap();
    assert_eq!(c, Sim2dConfig::default());
    let c: Sim2dConfig = toml::from_str(
        r#"
        layout = "generalization:4"
        generalization = "generalization-dense"
        max_steps = 500
        start_jitter = { heading_deg = 5.0 }
        "#,
    )
    .unwrap();
    assert_eq!(c.layout, LayoutRef::Name("generalization:4".into()));
    assert_eq!(c.start_jitter, Jitter { heading_deg: 5.0, position_px: 0.0 });
    let v = c.check().unwrap();
    assert_eq!(v.generalization_layouts()[0].name(), "generalization-dense:1");

    let c: Sim2dConfig = toml::from_str(
        r#"
        generalization = ["training", { generator = { seed = 5, count = 3 } }, { rects = [{ x = 300, y = 300, w = 20, h = 20 }] }]
        [layout.generator]
        seed = 7
        count = 12
        side_range = [25.0, 60.0]
        start_clearance = 80.0
        "#,
    )
    .unwrap();
    let v = c.check().unwrap();
    assert_eq!(v.layout().obstacles().len(), 12);
    assert_eq!(v.layout().name(), "custom");
    let g = v.generalization_layouts();
    assert_eq!(g.len(), 3);
    assert_eq!((g[0].name(), g[1].name(), g[2].name()), ("training", "custom:2", "custom:3"));
    assert_eq!(g[2].obstacles().len(), 1);
}

#[test]
fn unknown_fields_are_rejected_at_every_level() {
    for bad in [
        "max_step = 3",
        "start_jitter = { heading = 3.0 }",
        "layout = { generator = { seed = 1, cont = 3 } }",
        "layout = { rects = [{ x = 1, y = 1, w = 2, h = 2, z = 0 }] }",
        "layout = { random = 3 }",
    ] {
        let r: Result<Sim2dConfig, _> = toml::from_str(bad);
        let e = r.expect_err(bad).to_string();
        assert!(!e.is_empty());
    }
    let e = toml::from_str::<Sim2dConfig>("layout = { generator = { seed = 1, cont = 3 } }").unwrap_err();
    assert!(e.to_string().contains("cont"), "{e}");
}

fn out_of_range(c: Sim2dConfig, field: &str) {
    match c.check() {
        Err(ParamsError::OutOfRange { field: f, .. }) => assert_eq!(f, field),
        other => panic!("{field}: {other:?}"),
    }
}

#[test]
fn each_params_error_variant() {
    out_of_range(Sim2dConfig::default().max_steps(0), "max_steps");
    out_of_range(Sim2dConfig::default().speed(0.0), "speed");
    out_of_range(Sim2dConfig::default().speed(f64::NAN), "speed");
    out_of_range(Sim2dConfig::default().turn_deg(181.0), "turn_deg");
    out_of_range(Sim2dConfig::default().sensor_range(-1.0), "sensor_range");
    let j = |h, p| Jitter { heading_deg: h, position_px: p };
    out_of_range(Sim2dConfig::default().start_jitter(j(-1.0, 0.0)), "start_jitter.heading_deg");
    out_of_range(Sim2dConfig::default().start_jitter(j(0.0, 101.0)), "start_jitter.position_px");
    out_of_range(Sim2dConfig::default().eval_jitter(j(f64::INFINITY, 0.0)), "eval_jitter.heading_deg");
    out_of_range(Sim2dConfig::default().eval_jitter(j(0.0, -0.5)), "eval_jitter.position_px");
    let e = Sim2dConfig::default().layout(LayoutRef::Name("generalization:0".into())).check().unwrap_err();
    assert!(matches!(e, ParamsError::Layout { field: "layout", .. }), "{e:?}");
    let e = Sim2dConfig::default().generalization(FamilyRef::List(vec![])).check().unwrap_err();
    assert!(matches!(e, ParamsError::Layout { field: "generalization", .. }), "{e:?}");
    let msg = Sim2dConfig::default().speed(-2.0).check().unwrap_err().to_string();
    assert!(msg.contains("speed") && msg.contains("-2") && msg.contains("(0, 100]"), "{msg}");
}

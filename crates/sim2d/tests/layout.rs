//! Layouts: generator properties, built-ins, names, validation errors, and the calibration rule.

use sim2d::builtin::{GENERALIZATION_DENSE_SEEDS, GENERALIZATION_SEEDS};
use sim2d::{
    GeneratorSpec, Layout, LayoutError, LayoutSpec, Rect, START_POSE, Sim2dConfig, World, circle_calibration,
    layout_family, layout_set,
};

fn all_builtin() -> Vec<Layout> {
    let mut v = layout_set("training").unwrap();
    v.extend(layout_family("generalization").unwrap());
    v.extend(layout_family("generalization-dense").unwrap());
    v
}

#[test]
fn builtins_have_the_documented_sizes_and_names() {
    assert_eq!(layout_set("training").unwrap()[0].obstacles().len(), 15);
    let g = layout_family("generalization").unwrap();
    assert_eq!(g.len(), 10);
    assert!(g.iter().all(|l| l.obstacles().len() == 20));
    assert_eq!(g[2].name(), "generalization:3");
    let d = layout_family("generalization-dense").unwrap();
    assert!(d.len() == 10 && d.iter().all(|l| l.obstacles().len() == 30));
    assert_eq!(GENERALIZATION_SEEDS.len(), 10);
    assert_eq!(GENERALIZATION_DENSE_SEEDS.len(), 10);
    // NAME:k is member k, 1-based.
    assert_eq!(Layout::named("generalization:3").unwrap().obstacles(), g[2].obstacles());
    assert_eq!(layout_set("generalization-dense:10").unwrap()[0].obstacles(), d[9].obstacles());
}

#[test]
fn generated_obstacles_obey_sides_field_and_clearance() {
    for l in all_builtin() {
        for r in l.obstacles() {
            assert!((20.0..=80.0).contains(&r.w) && (20.0..=80.0).contains(&r.h), "{}: {r}", l.name());
            assert!(r.x >= 0.0 && r.y >= 0.0 && r.x + r.w <= 600.0 && r.y + r.h <= 600.0);
            // Closest point of the rectangle to (40, 580), computed here independently.
            let cx = 40f64.clamp(f64::from(r.x), f64::from(r.x + r.w));
            let cy = 580f64.clamp(f64::from(r.y), f64::from(r.y + r.h));
            assert!((cx - 40.0).hypot(cy - 580.0) >= 50.0, "{}: {r}", l.name());
        }
    }
}

#[test]
fn start_pose_is_free_in_every_builtin_layout() {
    for l in all_builtin() {
        assert!(!World::new(l.obstacles()).collides(&START_POSE), "{}", l.name());
    }
}

#[test]
fn generator_is_deterministic_and_seed_dependent() {
    let a = GeneratorSpec::new(42, 15).generate("a").unwrap();
    assert_eq!(a, GeneratorSpec::new(42, 15).generate("b").unwrap());
    assert_ne!(a, GeneratorSpec::new(43, 15).generate("c").unwrap());
}

/// docs/DESIGN.md §6: `circle` stays below 200 for every K in 1..=20 on every built-in layout (both from
/// the exact start pose and as the mean of 10 evaluation-jitter episodes).
#[test]
fn calibration_rule_holds_for_every_builtin_layout() {
    let config = Sim2dConfig::default().check().unwrap();
    for l in all_builtin() {
        let (k, r) = circle_calibration(&config, &l).unwrap();
        assert!(r < 200.0, "{}: circle K={k} scores {r}", l.name());
    }
}

/// The search's second filter (crate README): no built-in layout is impossible — `reactive`
/// averages at least 100 over the 10 evaluation-jitter episodes (seeds 0..10).
#[test]
fn reactive_baseline_survives_on_every_builtin_layout() {
    let config = Sim2dConfig::default().check().unwrap();
    for l in all_builtin() {
        let m = sim2d::evaluate_baseline(&config, sim2d::Baseline::Reactive, std::slice::from_ref(&l), 10, 0)
            .unwrap()
            .mean_reward;
        assert!(m >= 100.0, "{}: reactive {m}", l.name());
    }
}

#[test]
fn layout_errors_name_the_obstacle() {
    let ok = Rect { x: 300.0, y: 300.0, w: 30.0, h: 30.0 };
    let out = Rect { x: 580.0, y: 10.0, w: 30.0, h: 30.0 };
    let e = Layout::new("mine", vec![ok, ok, out]).unwrap_err();
    assert_eq!(e, LayoutError::ObstacleOutsideField { layout: "mine".into(), index: 2, rect: out });
    assert!(e.to_string().contains("obstacle 2"), "{e}");
    // Covers the car at the start pose ([20, 60] x [570, 590]).
    let cover = Rect { x: 50.0, y: 500.0, w: 30.0, h: 75.0 };
    let e = Layout::new("mine", vec![ok, cover]).unwrap_err();
    assert_eq!(e, LayoutError::ObstacleCoversStart { layout: "mine".into(), index: 1, rect: cover });
    let bad = Rect { x: 1.0, y: 1.0, w: f32::NAN, h: 2.0 };
    assert!(matches!(
        Layout::new("m", vec![bad]),
        Err(LayoutError::BadObstacle { index: 0, field: "w", .. })
    ));
    let flat = Rect { x: 1.0, y: 1.0, w: 2.0, h: 0.0 };
    assert!(matches!(
        Layout::new("m", vec![flat]),
        Err(LayoutError::BadObstacle { index: 0, field: "h", .. })
    ));
    // Just clear of the start car: fine.
    assert!(Layout::new("m", vec![Rect { x: 60.5, y: 560.0, w: 10.0, h: 10.0 }]).is_ok());
}

#[test]
fn bad_names_and_member_indices_are_clear_errors() {
    let e = layout_set("generalization:0").unwrap_err();
    assert!(matches!(&e, LayoutError::BadMember { count: 10, .. }), "{e:?}");
    assert!(e.to_string().contains("1..=10"), "{e}");
    assert!(matches!(layout_set("generalization:11"), Err(LayoutError::BadMember { .. })));
    assert!(matches!(layout_set("generalization:x"), Err(LayoutError::BadMember { .. })));
    assert!(matches!(layout_set("training:1"), Err(LayoutError::NotAFamily { .. })));
    assert!(matches!(layout_set("nope"), Err(LayoutError::UnknownName { .. })));
    assert!(matches!(Layout::named("generalization"), Err(LayoutError::IsAFamily { count: 10, .. })));
    assert!(matches!(layout_family("training"), Err(LayoutError::UnknownName { .. })));
}

#[test]
fn generator_parameter_errors() {
    let mut g = GeneratorSpec::new(1, 5);
    g.side_range = [30.0, 20.0];
    assert!(matches!(g.generate("g"), Err(LayoutError::Generator { field: "side_range", .. })));
    g.side_range = [0.0, 20.0];
    assert!(matches!(g.generate("g"), Err(LayoutError::Generator { field: "side_range", .. })));
    let mut g = GeneratorSpec::new(1, 5);
    g.start_clearance = -1.0;
    assert!(matches!(g.generate("g"), Err(LayoutError::Generator { field: "start_clearance", .. })));
    let g = GeneratorSpec::new(1, 10_001);
    assert!(matches!(g.generate("g"), Err(LayoutError::Generator { field: "count", .. })));
    let mut g = GeneratorSpec::new(1, 1);
    g.start_clearance = 900.0;
    assert!(matches!(g.generate("g"), Err(LayoutError::GeneratorExhausted { index: 0, .. })));
    // An inline explicit list is validated like any layout.
    let spec = LayoutSpec::Rects(vec![Rect { x: -1.0, y: 0.0, w: 5.0, h: 5.0 }]);
    assert!(matches!(spec.build("x"), Err(LayoutError::ObstacleOutsideField { index: 0, .. })));
}

#[test]
fn a_list_of_families_adds_every_member_in_order() {
    let cfg: Sim2dConfig =
        toml::from_str("generalization = [\"generalization\", \"generalization-dense:3\", \"training\"]")
            .unwrap();
    let valid = cfg.check().unwrap();
    let names: Vec<String> = valid.generalization_layouts().iter().map(|l| l.name().to_string()).collect();
    let mut want: Vec<String> = (1..=10).map(|k| format!("generalization:{k}")).collect();
    want.push("generalization-dense:3".into());
    want.push("training".into());
    assert_eq!(names, want);
    // The members are the built-in ones, not copies under other names.
    let dense = layout_family("generalization-dense").unwrap();
    assert_eq!(valid.generalization_layouts()[10], dense[2]);
    // A layout twice is an error naming it.
    let twice: Sim2dConfig =
        toml::from_str("generalization = [\"generalization\", \"generalization:4\"]").unwrap();
    let e = twice.check().unwrap_err().to_string();
    assert!(e.contains("\"generalization:4\" appears twice"), "{e}");
}

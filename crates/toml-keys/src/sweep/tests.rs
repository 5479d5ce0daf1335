use toml::{Table, Value};

use super::{Sweep, set};
use crate::locate::line_col;

fn take(text: &str) -> Result<Option<Sweep>, super::SweepError> {
    let mut doc: Table = text.parse().unwrap();
    Sweep::take(&mut doc, text)
}

const GRID: &str = r#"name = "x"
[agent]
warmup_steps = 1000

[sweep.grid]
"agent.noise.gaussian.sigma" = [0.1, 0.2]
"agent.warmup_steps" = [1000, 10000]

[[sweep.points]]
"agent.noise" = { ou = { sigma = 0.2, theta = 0.15 } }

[sweep.select]
metric = "last_k_mean"
k = 5
"#;

#[test]
fn grid_is_the_product_first_key_slowest_then_the_points() {
    let sweep = take(GRID).unwrap().unwrap();
    let names: Vec<String> = sweep.points().unwrap().into_iter().map(|p| p.name).collect();
    assert_eq!(
        names,
        [
            "sigma-0.1_warmup_steps-1000",
            "sigma-0.1_warmup_steps-10000",
            "sigma-0.2_warmup_steps-1000",
            "sigma-0.2_warmup_steps-10000",
            "noise-ou-sigma-0.2-theta-0.15",
        ]
    );
    let (select, _) = sweep.select.unwrap();
    assert_eq!(select["k"].as_integer(), Some(5));
}

#[test]
fn take_removes_the_sweep_and_keeps_the_rest() {
    let mut doc: Table = GRID.parse().unwrap();
    Sweep::take(&mut doc, GRID).unwrap().unwrap();
    assert!(!doc.contains_key("sweep"));
    assert_eq!(doc["agent"]["warmup_steps"].as_integer(), Some(1000));
    let mut plain: Table = "name = \"x\"".parse().unwrap();
    assert_eq!(Sweep::take(&mut plain, "name = \"x\"").unwrap(), None);
}

#[test]
fn settings_know_their_line() {
    let sweep = take(GRID).unwrap().unwrap();
    let p = &sweep.points().unwrap()[3];
    // sigma 0.2 is the second value on line 6; warm-up 10000 the second on line 7.
    let s = &p.settings[0];
    assert_eq!(s.origin, "sweep.grid.\"agent.noise.gaussian.sigma\"[1]");
    assert_eq!(line_col(GRID, s.span.clone().unwrap().start), (6, 38));
    assert_eq!(line_col(GRID, p.settings[1].span.clone().unwrap().start).0, 7);
    let ou = &sweep.points().unwrap()[4].settings[0];
    assert_eq!(ou.origin, "sweep.points[0].\"agent.noise\"");
    assert_eq!(line_col(GRID, ou.span.clone().unwrap().start).0, 10);
}

#[test]
fn unquoted_dotted_grid_keys_are_the_same_keys() {
    let text = "[sweep.grid]\nagent.warmup_steps = [1, 2]\n";
    let sweep = take(text).unwrap().unwrap();
    assert_eq!(sweep.grid[0].0, "agent.warmup_steps");
    assert_eq!(sweep.grid[0].1.len(), 2);
}

#[test]
fn colliding_short_names_fall_back_to_whole_keys() {
    let text = "[[sweep.points]]\n\"a.sigma\" = 1\n[[sweep.points]]\n\"b.sigma\" = 1\n";
    let names: Vec<String> =
        take(text).unwrap().unwrap().points().unwrap().into_iter().map(|p| p.name).collect();
    assert_eq!(names, ["a.sigma-1", "b.sigma-1"]);
}

#[test]
fn a_point_twice_is_an_error() {
    let text = "[sweep.grid]\n\"a.b\" = [1, 2]\n[[sweep.points]]\n\"a.b\" = 2\n";
    let e = take(text).unwrap().unwrap().points().unwrap_err();
    assert!(e.message.contains("points 2 and 3 are the same point (a.b-2)"), "{e}");
}

#[test]
fn malformed_sweeps_name_the_key() {
    let cases = [
        ("[sweep.grid]\n\"a.b\" = 3\n", "sweep.grid.\"a.b\"", "non-empty list"),
        ("[sweep.grid]\n\"a.b\" = []\n", "sweep.grid.\"a.b\"", "non-empty list"),
        ("[sweep]\ngird = 1\n", "sweep.gird", "unknown key"),
        ("sweep = 3\n", "sweep", "must be a table"),
        ("[sweep]\n", "sweep", "no point"),
        ("[[sweep.points]]\n", "sweep.points[0]", "sets no key"),
        ("[[sweep.points]]\nagent.warmup_steps = 1\n", "sweep.points[0].agent", "replace the whole [agent]"),
        ("[sweep]\npoints = 1\n", "sweep.points", "array of tables"),
    ];
    for (text, origin, msg) in cases {
        let e = take(text).unwrap_err();
        assert_eq!(e.origin, origin, "{text}");
        assert!(e.message.contains(msg), "{text}: {e}");
        assert!(e.span.is_some(), "{text}");
    }
}

#[test]
fn set_creates_replaces_and_indexes() {
    let mut doc: Table =
        "[agent]\nnoise = { gaussian = { sigma = 0.1 } }\n[[arms]]\nname = \"a\"\n[[arms]]\nname = \"b\"\n"
            .parse()
            .unwrap();
    set(&mut doc, "agent.noise.gaussian.sigma", Value::Float(0.3)).unwrap();
    assert_eq!(doc["agent"]["noise"]["gaussian"]["sigma"].as_float(), Some(0.3));
    set(&mut doc, "agent.warmup_steps", Value::Integer(7)).unwrap();
    assert_eq!(doc["agent"]["warmup_steps"].as_integer(), Some(7));
    let ou: Table = "ou = { sigma = 0.2 }".parse().unwrap();
    set(&mut doc, "agent.noise", Value::Table(ou)).unwrap();
    assert!(doc["agent"]["noise"].get("gaussian").is_none(), "a table value replaces the table");
    set(&mut doc, "arms[1].clusterer.fuzzy_art.vigilance", Value::Float(0.8)).unwrap();
    assert_eq!(doc["arms"][1]["clusterer"]["fuzzy_art"]["vigilance"].as_float(), Some(0.8));
    set(&mut doc, "new.deep.key", Value::Boolean(true)).unwrap();
    assert_eq!(doc["new"]["deep"]["key"].as_bool(), Some(true));
    set(&mut doc, "top", Value::Integer(1)).unwrap();
    assert_eq!(doc["top"].as_integer(), Some(1));

    assert_eq!(
        set(&mut doc, "arms[5].name", Value::Integer(1)).unwrap_err(),
        "arms: the list has 2 element(s), no [5]"
    );
    assert_eq!(set(&mut doc, "top.x", Value::Integer(1)).unwrap_err(), "top: is an integer, not a table");
    assert_eq!(set(&mut doc, "agent[0]", Value::Integer(1)).unwrap_err(), "agent: is a table, not a list");
    assert!(set(&mut doc, "", Value::Integer(1)).is_err());
    // Errors leave the document as it was.
    assert_eq!(doc["top"].as_integer(), Some(1));
}

const SMALL: &str = r#"x = 0
[sweep.grid]
a = [1, -1]
b = [3, 7]
"#;

/// The points of SMALL, its document without the sweep, and a builder that sums `a` and `b`,
/// refusing a negative `a` and, on a whole point, a sum of 8; `calls` counts (a, b, whole).
fn expand_small(calls: &mut Vec<(i64, i64, bool)>) -> Result<Vec<i64>, super::SweepError> {
    let mut doc: Table = SMALL.parse().unwrap();
    let points = Sweep::take(&mut doc, SMALL).unwrap().unwrap().points().unwrap();
    super::expand(&doc, &points, |_, t, whole| {
        let get = |k: &str| t.get(k).and_then(Value::as_integer).unwrap_or(0);
        calls.push((get("a"), get("b"), whole));
        match (get("a"), get("a") + get("b")) {
            (a, _) if a < 0 => Err("negative".into()),
            (_, 8) if whole => Err("sum 8".into()),
            (_, sum) => Ok(sum),
        }
    })
}

#[test]
fn expand_builds_each_setting_alone_once_then_each_point() {
    let mut calls = Vec::new();
    let e = expand_small(&mut calls).unwrap_err();
    // Point a-1_b-3 (1 + 3 = 4) passes; point a-1_b-7 sums to 8 and fails as a whole, at its first
    // setting; a = 1 was checked alone once only.
    assert_eq!(calls, [(1, 0, false), (0, 3, false), (1, 3, true), (0, 7, false), (1, 7, true)]);
    assert_eq!(e.message, "point a-1_b-7: sum 8");
    assert_eq!(e.origin, "sweep.grid.a[0]");
    assert_eq!(line_col(SMALL, e.span.unwrap().start).0, 3);
}

#[test]
fn expand_names_the_setting_that_fails_alone() {
    let text = SMALL.replace("b = [3, 7]", "b = [3]");
    let mut doc: Table = text.parse().unwrap();
    let points = Sweep::take(&mut doc, &text).unwrap().unwrap().points().unwrap();
    let sums = super::expand(&doc, &points[..1], |_, t, _| {
        let get = |k: &str| t.get(k).and_then(Value::as_integer).unwrap_or(0);
        Ok::<_, String>(get("a") + get("b"))
    })
    .unwrap();
    assert_eq!(sums, [4]);
    let e = super::expand(&doc, &points, |_, t, _| match t.get("a").and_then(Value::as_integer) {
        Some(a) if a < 0 => Err(format!("{a} is negative")),
        _ => Ok(()),
    })
    .unwrap_err();
    assert_eq!((e.origin.as_str(), e.message.as_str()), ("sweep.grid.a[1]", "a = -1: -1 is negative"));
}

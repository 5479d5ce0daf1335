//! Pictures by file extension: the format check that runs before any work, and the atomic write.
#![cfg(feature = "render")]

use sim2d::{ImageFormat, Scene, Sim2dConfig, image_format, render_file};

#[test]
fn the_extension_picks_the_format_and_a_bad_path_is_refused_first() {
    let dir = std::env::temp_dir().join(format!("sim2d-render-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    assert_eq!(image_format(&dir.join("a.SVG")).unwrap(), ImageFormat::Svg);
    assert_eq!(image_format(&dir.join("a.png")).unwrap(), ImageFormat::Png);
    let e = image_format(&dir.join("a.jpg")).unwrap_err().to_string();
    assert!(e.contains("unknown image format .jpg: use .svg or .png"), "{e}");
    assert!(image_format(&dir.join("a")).unwrap_err().to_string().contains("has no extension"));
    let e = image_format(&dir.join("no/such/a.png")).unwrap_err().to_string();
    assert!(e.contains(&format!("the folder {} does not exist", dir.join("no/such").display())), "{e}");

    let cfg = Sim2dConfig::default().check().unwrap();
    let env = cfg.training_env(rl_core::rng::stream(0, "test"));
    let traj = [(300.0, 300.0), (310.0, 305.0)];
    let scene = Scene::of(&env, &traj, "two points".into());
    // The car where the environment has it, its rays at the paper's 60 px sensor range.
    assert_eq!((scene.car, scene.sensor_range), (Some(env.pose()), 60.0));
    for name in ["a.svg", "a.png"] {
        render_file(&dir.join(name), std::slice::from_ref(&scene), 1).unwrap();
    }
    assert!(std::fs::read_to_string(dir.join("a.svg")).unwrap().contains("two points"));
    assert_eq!(&std::fs::read(dir.join("a.png")).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    // Nothing but the two pictures: no temporary file is left behind.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
}

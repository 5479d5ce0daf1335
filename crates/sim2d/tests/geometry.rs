//! Sensor and collision geometry checked against hand calculations.

use sim2d::{Pose, Rect, START_POSE, World};

const R: f32 = 60.0;

fn readings(world: &World, pose: Pose) -> [f32; 5] {
    let mut out = [0.0; 5];
    world.readings(&pose, R, &mut out);
    out
}

fn close(a: f32, b: f64, what: &str) {
    assert!((f64::from(a) - b).abs() < 1e-5, "{what}: got {a}, expected {b}");
}

/// A wall with left face at x = 350 spanning y in [100, 500]; car at (300, 300) facing +x, so
/// the front bumper is at (320, 300), 30 px from the wall.
#[test]
fn five_readings_facing_a_wall_square_on() {
    let world = World::new(&[Rect { x: 350.0, y: 100.0, w: 50.0, h: 400.0 }]);
    let r = readings(&world, Pose { x: 300.0, y: 300.0, theta: 0.0 });
    // −90° and +90°: parallel to the wall, nothing within 60 px.
    close(r[0], 1.0, "-90");
    close(r[4], 1.0, "+90");
    // ±45°: the wall is hit after 30 / cos 45° = 42.4264 px.
    close(r[1], 30.0 * 2f64.sqrt() / 60.0, "-45");
    close(r[3], 30.0 * 2f64.sqrt() / 60.0, "+45");
    // straight ahead: 30 px.
    close(r[2], 0.5, "0");
}

/// Same wall, car at (300, 300) with θ = 30° (turned towards +y): front bumper at
/// (300 + 20 cos 30°, 300 + 20 sin 30°) = (317.3205, 310). A ray at absolute angle φ with
/// cos φ > 0 hits x = 350 after (350 − 317.3205) / cos φ.
#[test]
fn five_readings_facing_a_wall_at_thirty_degrees() {
    let world = World::new(&[Rect { x: 350.0, y: 100.0, w: 50.0, h: 400.0 }]);
    let r = readings(&world, Pose { x: 300.0, y: 300.0, theta: 30f64.to_radians() });
    let gap = 350.0 - 317.320_508_075_688_8;
    // φ = −60°: 32.6795 / 0.5 = 65.36 px > 60 → 1.
    close(r[0], 1.0, "-90 (phi -60)");
    // φ = −15°: 32.6795 / 0.965926 = 33.8323 px.
    close(r[1], gap / 0.965_925_826_289_068_3 / 60.0, "-45 (phi -15)");
    // φ = 30°: 32.6795 / 0.866025 = 37.7350 px.
    close(r[2], gap / 0.866_025_403_784_438_6 / 60.0, "0 (phi 30)");
    // φ = 75°: 126.3 px to the wall, and the bottom border is 290 px down → 1.
    close(r[3], 1.0, "+45 (phi 75)");
    // φ = 120°: away from the wall, nothing within 60 → 1.
    close(r[4], 1.0, "+90 (phi 120)");
}

/// Facing the top border: car at (300, 40), θ = −90°, front bumper (300, 20).
#[test]
fn readings_against_the_top_border() {
    let world = World::new(&[]);
    let r = readings(&world, Pose { x: 300.0, y: 40.0, theta: -90f64.to_radians() });
    close(r[0], 1.0, "-90 (phi -180)");
    close(r[1], 20.0 * 2f64.sqrt() / 60.0, "-45 (phi -135)");
    close(r[2], 20.0 / 60.0, "0 (phi -90)");
    close(r[3], 20.0 * 2f64.sqrt() / 60.0, "+45 (phi -45)");
    close(r[4], 1.0, "+90 (phi 0)");
}

/// θ = 45° at (300, 300): the front-left corner (20 ahead, 10 to the left) is the right-most
/// point, at x = 300 + 20 cos 45° + 10 sin 45° = 300 + 30/√2 = 321.2132, y = 300 + 10/√2 = 307.0711.
#[test]
fn rotated_corner_just_touches_vs_just_misses() {
    let pose = Pose { x: 300.0, y: 300.0, theta: 45f64.to_radians() };
    let corner_x = 300.0 + 30.0 / 2f64.sqrt();
    let boxed = |left: f64| World::new(&[Rect { x: left as f32, y: 295.0, w: 50.0, h: 25.0 }]);
    assert!(!boxed(corner_x + 0.01).collides(&pose), "0.01 px gap must miss");
    assert!(boxed(corner_x - 0.01).collides(&pose), "0.01 px overlap must hit");
    // θ = 30°: the top-most point is the rear-left corner,
    // y = 300 − 20 sin 30° − 10 cos 30° = 281.3397, x = 300 − 20 cos 30° + 10 sin 30° = 287.6795.
    let pose = Pose { x: 300.0, y: 300.0, theta: 30f64.to_radians() };
    let top = 300.0 - 10.0 - 10.0 * 0.866_025_403_784_438_6;
    let above = |bottom: f64| World::new(&[Rect { x: 270.0, y: 230.0, w: 30.0, h: (bottom - 230.0) as f32 }]);
    assert!(!above(top - 0.01).collides(&pose));
    assert!(above(top + 0.01).collides(&pose));
    let corners = pose.corners();
    assert!((corners[3].0 - 287.679_491_924_311_2).abs() < 1e-9 && (corners[3].1 - top).abs() < 1e-9);
}

#[test]
fn borders_are_obstacles_and_touching_counts() {
    let world = World::new(&[]);
    assert!(!world.collides(&START_POSE));
    // Front bumper exactly on the right border x = 600.
    assert!(world.collides(&Pose { x: 580.0, y: 300.0, theta: 0.0 }));
    assert!(!world.collides(&Pose { x: 579.9, y: 300.0, theta: 0.0 }));
    // Side exactly on the bottom border: y + 10 = 600.
    assert!(world.collides(&Pose { x: 300.0, y: 590.0, theta: 0.0 }));
    assert!(!world.collides(&Pose { x: 300.0, y: 589.9, theta: 0.0 }));
    // Wholly outside.
    assert!(world.collides(&Pose { x: -50.0, y: 300.0, theta: 1.0 }));
}

#[test]
fn ray_starting_inside_an_obstacle_reads_zero() {
    let world = World::new(&[Rect { x: 310.0, y: 290.0, w: 20.0, h: 20.0 }]);
    let r = readings(&world, Pose { x: 300.0, y: 300.0, theta: 0.0 });
    assert_eq!(r, [0.0; 5]);
}

/// The one-query sensor path equals five BVH ray casts, bit for bit, over many poses and layouts
/// (including a 400-obstacle one that takes the fallback path).
#[test]
fn fast_readings_equal_bvh_ray_casts() {
    let mut layouts: Vec<Vec<Rect>> = vec![vec![]];
    for (seed, count) in [(1u64, 15usize), (2, 30), (3, 400)] {
        let mut g = sim2d::GeneratorSpec::new(seed, count);
        g.start_clearance = 0.0;
        layouts.push(g.generate("x").unwrap());
    }
    for rects in layouts {
        let world = World::new(&rects);
        let mut state = 12345u64;
        let mut u = || {
            state = rl_core::rng::splitmix64(state);
            (state >> 11) as f64 / 9_007_199_254_740_992.0
        };
        for _ in 0..2000 {
            let pose = Pose { x: -20.0 + 640.0 * u(), y: -20.0 + 640.0 * u(), theta: 7.0 * u() - 3.5 };
            let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
            world.readings(&pose, R, &mut a);
            world.readings_by_bvh(&pose, R, &mut b);
            assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "{pose:?}");
        }
    }
}

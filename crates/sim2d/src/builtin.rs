//! The built-in layouts and families. Their seeds were chosen once by the calibration search
//! (crate README, `examples/calibrate.rs`) and are fixed forever: changing one changes every
//! published number.

use crate::layout::{GeneratorSpec, LayoutSpec};

/// Seed of the `training` layout (15 obstacles).
pub const TRAINING_SEED: u64 = 1056;
/// Seeds of the `generalization` family (10 layouts × 20 obstacles), member k = index k − 1.
pub const GENERALIZATION_SEEDS: [u64; 10] = [2019, 2026, 2033, 2035, 2036, 2054, 2060, 2072, 2090, 2104];
/// Seeds of the `generalization-dense` family (10 layouts × 30 obstacles).
pub const GENERALIZATION_DENSE_SEEDS: [u64; 10] =
    [3005, 3020, 3031, 3036, 3084, 3085, 3087, 3096, 3110, 3111];

/// Obstacles in `training`.
pub const TRAINING_COUNT: usize = 15;
/// Obstacles in each `generalization` member.
pub const GENERALIZATION_COUNT: usize = 20;
/// Obstacles in each `generalization-dense` member.
pub const GENERALIZATION_DENSE_COUNT: usize = 30;

/// Names of the built-in single layouts.
pub const SINGLE_NAMES: [&str; 1] = ["training"];
/// Names of the built-in families.
pub const FAMILY_NAMES: [&str; 2] = ["generalization", "generalization-dense"];

/// The spec of a built-in single layout.
pub(crate) fn single(name: &str) -> Option<LayoutSpec> {
    match name {
        "training" => Some(LayoutSpec::Generator(GeneratorSpec::new(TRAINING_SEED, TRAINING_COUNT))),
        _ => None,
    }
}

/// The member specs of a built-in family.
pub(crate) fn family(name: &str) -> Option<Vec<LayoutSpec>> {
    let (seeds, count) = match name {
        "generalization" => (GENERALIZATION_SEEDS, GENERALIZATION_COUNT),
        "generalization-dense" => (GENERALIZATION_DENSE_SEEDS, GENERALIZATION_DENSE_COUNT),
        _ => return None,
    };
    Some(seeds.iter().map(|&s| LayoutSpec::Generator(GeneratorSpec::new(s, count))).collect())
}

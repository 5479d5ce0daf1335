//! Layouts as data: seeded generators and explicit rectangle lists, the built-in layouts and
//! families, and `NAME:k` names.

use rand::Rng;
use rl_core::rng::stream;

use crate::geometry::{FIELD_SIZE, Rect, START_POSE};
use crate::{LayoutError, builtin};

/// Parameters of the seeded rejection generator (docs/DESIGN.md §6).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneratorSpec {
    /// Seed of the generator's own stream (`rl_core::rng::stream(seed, "sim2d.layout")`).
    pub seed: u64,
    /// Number of obstacles (default 15, at most 10,000).
    #[serde(default = "default_count")]
    pub count: usize,
    /// Inclusive range of both sides, px (default [20, 80]).
    #[serde(default = "default_side_range")]
    pub side_range: [f32; 2],
    /// Minimum distance from the start centre (40, 580) to every point of every obstacle, px
    /// (default 50).
    #[serde(default = "default_clearance")]
    pub start_clearance: f32,
}

fn default_count() -> usize {
    15
}
fn default_side_range() -> [f32; 2] {
    [20.0, 80.0]
}
fn default_clearance() -> f32 {
    50.0
}

impl GeneratorSpec {
    /// A generator with the default count, sides and clearance.
    pub fn new(seed: u64, count: usize) -> Self {
        Self { seed, count, side_range: default_side_range(), start_clearance: default_clearance() }
    }
}

/// Attempts per obstacle before the generator gives up.
const MAX_ATTEMPTS: u32 = 100_000;

/// A uniform draw in [0, 1) with 24 random bits, defined here so layouts never change with `rand`.
fn unit_f32(rng: &mut dyn Rng) -> f32 {
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
}

impl GeneratorSpec {
    /// Generates the obstacles: for each one in turn, sides `w, h` = U[lo, hi] and top-left corner
    /// `x` = U[0, 600 − w), `y` = U[0, 600 − h), drawn until every point of the rectangle is at
    /// least `start_clearance` from the start centre.
    ///
    /// # Errors
    /// Parameters out of range, or no valid place found ([`LayoutError::GeneratorExhausted`]).
    pub fn generate(&self, layout: &str) -> Result<Vec<Rect>, LayoutError> {
        let gen_err = |field, allowed, value: f64| LayoutError::Generator {
            layout: layout.to_string(),
            field,
            allowed,
            value,
        };
        if self.count > 10_000 {
            return Err(gen_err("count", "0..=10000", self.count as f64));
        }
        let [lo, hi] = self.side_range;
        for v in [lo, hi] {
            if !(v.is_finite() && v > 0.0 && v <= FIELD_SIZE) {
                return Err(gen_err("side_range", "0 < lo <= hi <= 600", f64::from(v)));
            }
        }
        if lo > hi {
            return Err(gen_err("side_range", "0 < lo <= hi <= 600", f64::from(lo)));
        }
        let c = self.start_clearance;
        if !(c.is_finite() && c >= 0.0) {
            return Err(gen_err("start_clearance", ">= 0, finite", f64::from(c)));
        }
        let mut rng = stream(self.seed, "sim2d.layout");
        let mut rects = Vec::with_capacity(self.count);
        for index in 0..self.count {
            let mut placed = false;
            for _ in 0..MAX_ATTEMPTS {
                let w = lo + (hi - lo) * unit_f32(&mut rng);
                let h = lo + (hi - lo) * unit_f32(&mut rng);
                let x = (FIELD_SIZE - w) * unit_f32(&mut rng);
                let y = (FIELD_SIZE - h) * unit_f32(&mut rng);
                let r = Rect { x, y, w, h };
                if r.distance_to(START_POSE.x, START_POSE.y) >= f64::from(c) && inside_field(&r) {
                    rects.push(r);
                    placed = true;
                    break;
                }
            }
            if !placed {
                return Err(LayoutError::GeneratorExhausted {
                    layout: layout.to_string(),
                    index,
                    attempts: MAX_ATTEMPTS,
                });
            }
        }
        Ok(rects)
    }
}

fn inside_field(r: &Rect) -> bool {
    r.x >= 0.0 && r.y >= 0.0 && r.x + r.w <= FIELD_SIZE && r.y + r.h <= FIELD_SIZE
}

/// A layout described as data: `{ generator = { seed, count, side_range, start_clearance } }` or
/// `{ rects = [{ x, y, w, h }, …] }` (externally tagged).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum LayoutSpec {
    /// Generated from a seed.
    Generator(GeneratorSpec),
    /// An explicit list of rectangles.
    Rects(Vec<Rect>),
}

impl LayoutSpec {
    /// Builds and validates the layout, naming it `name`.
    ///
    /// # Errors
    /// See [`Layout::new`] and [`GeneratorSpec::generate`].
    pub fn build(&self, name: &str) -> Result<Layout, LayoutError> {
        let rects = match self {
            Self::Generator(g) => g.generate(name)?,
            Self::Rects(r) => r.clone(),
        };
        Layout::new(name, rects)
    }
}

/// A validated layout: a name and its obstacles, every one finite, with positive sides, wholly
/// inside the field and clear of the car at the start pose.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Layout {
    name: String,
    obstacles: Vec<Rect>,
}

impl Layout {
    /// Validates `obstacles` as a layout called `name`.
    ///
    /// # Errors
    /// [`LayoutError::BadObstacle`], [`LayoutError::ObstacleOutsideField`] or
    /// [`LayoutError::ObstacleCoversStart`] naming the first bad obstacle (0-based index).
    pub fn new(name: &str, obstacles: Vec<Rect>) -> Result<Self, LayoutError> {
        // The car at the start pose occupies [20, 60] x [570, 590].
        let car = Rect { x: 20.0, y: 570.0, w: 40.0, h: 20.0 };
        for (index, r) in obstacles.iter().enumerate() {
            for (field, value) in [("x", r.x), ("y", r.y), ("w", r.w), ("h", r.h)] {
                let bad = !value.is_finite() || ((field == "w" || field == "h") && value <= 0.0);
                if bad {
                    return Err(LayoutError::BadObstacle { layout: name.to_string(), index, field, value });
                }
            }
            if !inside_field(r) {
                return Err(LayoutError::ObstacleOutsideField { layout: name.to_string(), index, rect: *r });
            }
            let overlap =
                r.x <= car.x + car.w && car.x <= r.x + r.w && r.y <= car.y + car.h && car.y <= r.y + r.h;
            if overlap {
                return Err(LayoutError::ObstacleCoversStart { layout: name.to_string(), index, rect: *r });
            }
        }
        Ok(Self { name: name.to_string(), obstacles })
    }

    /// The layout's name (`training`, `generalization:3`, `custom`, …).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The obstacles (borders not included).
    pub fn obstacles(&self) -> &[Rect] {
        &self.obstacles
    }

    /// The built-in layout or family member called `name` (`training`, `generalization:3`, …).
    ///
    /// # Errors
    /// An unknown name, a family name without `:k`, or a bad member index.
    pub fn named(name: &str) -> Result<Self, LayoutError> {
        if let Some(specs) = builtin::family(name) {
            return Err(LayoutError::IsAFamily { name: name.to_string(), count: specs.len() });
        }
        let mut v = layout_set(name)?;
        Ok(v.remove(0))
    }
}

/// The members of a built-in family (`generalization`, `generalization-dense`), in order; member
/// `k` (1-based) is named `FAMILY:k`.
///
/// # Errors
/// [`LayoutError::UnknownName`] for a name that is not a family.
pub fn layout_family(name: &str) -> Result<Vec<Layout>, LayoutError> {
    let Some(specs) = builtin::family(name) else {
        return Err(LayoutError::UnknownName { name: name.to_string() });
    };
    specs.iter().enumerate().map(|(i, s)| s.build(&format!("{name}:{}", i + 1))).collect()
}

/// Resolves a layout name to the layouts it stands for: a single built-in layout (`training`) →
/// one layout; a family (`generalization`) → all its members; `FAMILY:k` → member k (1-based).
///
/// # Errors
/// An unknown name, `NAME:k` on a single layout, or `k` outside `1..=members`.
pub fn layout_set(name: &str) -> Result<Vec<Layout>, LayoutError> {
    if let Some(spec) = builtin::single(name) {
        return Ok(vec![spec.build(name)?]);
    }
    if builtin::family(name).is_some() {
        return layout_family(name);
    }
    if let Some((base, k)) = name.rsplit_once(':') {
        if builtin::single(base).is_some() {
            return Err(LayoutError::NotAFamily { name: name.to_string(), base: base.to_string() });
        }
        if let Some(specs) = builtin::family(base) {
            let count = specs.len();
            let bad = || LayoutError::BadMember {
                name: name.to_string(),
                family: base.to_string(),
                k: k.to_string(),
                count,
            };
            let idx: usize = k.trim().parse().map_err(|_| bad())?;
            if idx == 0 || idx > count {
                return Err(bad());
            }
            return Ok(vec![specs[idx - 1].build(name)?]);
        }
    }
    Err(LayoutError::UnknownName { name: name.to_string() })
}

/// A layout in a config: a name (`"training"`, `"generalization:3"`) or an inline [`LayoutSpec`]
/// table. Deserialises from a string or a table.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum LayoutRef {
    /// A built-in name.
    Name(String),
    /// An inline description.
    Spec(LayoutSpec),
}

impl Default for LayoutRef {
    fn default() -> Self {
        Self::Name("training".to_string())
    }
}

impl LayoutRef {
    /// Builds the layout; an inline one is named `inline_name`.
    ///
    /// # Errors
    /// See [`Layout::named`] and [`LayoutSpec::build`].
    pub fn build(&self, inline_name: &str) -> Result<Layout, LayoutError> {
        match self {
            Self::Name(n) => Layout::named(n),
            Self::Spec(s) => s.build(inline_name),
        }
    }
}

/// The layouts of the generalization test in a config: a name (a family, a single layout or
/// `FAMILY:k`) or a list of such names (families add all their members) and inline tables.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum FamilyRef {
    /// A built-in name, resolved by [`layout_set`].
    Name(String),
    /// An explicit list; inline member k (1-based) is named `custom:k`.
    List(Vec<LayoutRef>),
}

impl Default for FamilyRef {
    fn default() -> Self {
        Self::Name("generalization".to_string())
    }
}

impl FamilyRef {
    /// Builds every layout.
    ///
    /// # Errors
    /// An invalid member, or an empty list.
    pub fn build(&self) -> Result<Vec<Layout>, LayoutError> {
        let v = match self {
            Self::Name(n) => layout_set(n)?,
            // A name in the list is anything `layout_set` takes: a family adds all its members.
            Self::List(l) => {
                let mut v = Vec::new();
                for (i, r) in l.iter().enumerate() {
                    match r {
                        LayoutRef::Name(n) => v.extend(layout_set(n)?),
                        LayoutRef::Spec(s) => v.push(s.build(&format!("custom:{}", i + 1))?),
                    }
                }
                v
            }
        };
        if let Some(dup) = v.iter().enumerate().find(|(i, l)| v[..*i].iter().any(|m| m.name() == l.name())) {
            return Err(LayoutError::Duplicate { name: dup.1.name().to_string() });
        }
        if v.is_empty() {
            return Err(LayoutError::EmptyFamily { name: "generalization".to_string() });
        }
        Ok(v)
    }
}

mod de {
    //! String-or-table deserialisation that keeps `deny_unknown_fields` errors precise.
    use std::fmt;

    use serde::de::{self, MapAccess, SeqAccess, Visitor};
    use serde::{Deserialize, Deserializer};

    use super::{FamilyRef, LayoutRef, LayoutSpec};

    struct RefVisitor;
    impl<'de> Visitor<'de> for RefVisitor {
        type Value = LayoutRef;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a layout name or a table { generator = {...} } / { rects = [...] }")
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<LayoutRef, E> {
            Ok(LayoutRef::Name(v.to_string()))
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<LayoutRef, A::Error> {
            LayoutSpec::deserialize(de::value::MapAccessDeserializer::new(map)).map(LayoutRef::Spec)
        }
    }
    impl<'de> Deserialize<'de> for LayoutRef {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            d.deserialize_any(RefVisitor)
        }
    }

    struct FamilyVisitor;
    impl<'de> Visitor<'de> for FamilyVisitor {
        type Value = FamilyRef;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a layout or family name, or a list of layout names and tables")
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<FamilyRef, E> {
            Ok(FamilyRef::Name(v.to_string()))
        }
        fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<FamilyRef, A::Error> {
            Vec::<LayoutRef>::deserialize(de::value::SeqAccessDeserializer::new(seq)).map(FamilyRef::List)
        }
    }
    impl<'de> Deserialize<'de> for FamilyRef {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            d.deserialize_any(FamilyVisitor)
        }
    }
}

//! The field, the car and the exact geometric queries (parry2d behind this crate's own types).

use parry2d::bounding_volume::Aabb;
use parry2d::math::{Pose as PPose, Rot2, Vector};
use parry2d::partitioning::{Bvh, BvhBuildStrategy};
use parry2d::query::details::intersection_test_cuboid_cuboid;
use parry2d::query::{Ray, RayCast};
use parry2d::shape::Cuboid;
use rl_core::Real;

/// Side of the square field in px (origin top-left, x right, y down).
pub const FIELD_SIZE: f32 = 600.0;
/// Length of the car along its heading, px.
pub const CAR_LENGTH: f64 = 40.0;
/// Width of the car, px.
pub const CAR_WIDTH: f64 = 20.0;
/// The paper's start pose: centre (40, 580), heading θ = 0 (pointing +x).
pub const START_POSE: Pose = Pose { x: 40.0, y: 580.0, theta: 0.0 };
/// Sensor directions relative to the heading, degrees (negative = the car's left, towards −y when θ = 0).
pub const RAY_OFFSETS_DEG: [f64; 5] = [-90.0, -45.0, 0.0, 45.0, 90.0];
/// Number of sensor rays (= observation length).
pub const N_RAYS: usize = 5;

/// Thickness of the four border obstacles laid outside the field.
const BORDER: f32 = 100.0;
/// Candidate boxes kept on the stack by the sensor broad phase.
const MAX_CANDIDATES: usize = 64;

/// A car pose: centre `(x, y)` in px and heading `theta` in radians.
///
/// θ = 0 points +x; with y pointing down the screen, increasing θ turns from +x towards +y, i.e.
/// clockwise on screen. The heading direction is `(cos θ, sin θ)`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    /// Centre x, px.
    pub x: f64,
    /// Centre y, px (down).
    pub y: f64,
    /// Heading, radians, kept in (−π, π].
    pub theta: f64,
}

impl Pose {
    /// Middle of the front bumper, where the sensor rays start.
    pub fn front(&self) -> (f64, f64) {
        let (s, c) = self.theta.sin_cos();
        (self.x + 0.5 * CAR_LENGTH * c, self.y + 0.5 * CAR_LENGTH * s)
    }

    /// The four corners: front-left, front-right, rear-right, rear-left (left = −90° side).
    pub fn corners(&self) -> [(f64, f64); 4] {
        let (s, c) = self.theta.sin_cos();
        let (hl, hw) = (0.5 * CAR_LENGTH, 0.5 * CAR_WIDTH);
        // forward = (c, s); right (+90°) = (−s, c).
        let p = |f: f64, r: f64| (self.x + f * c - r * s, self.y + f * s + r * c);
        [p(hl, -hw), p(hl, hw), p(-hl, hw), p(-hl, -hw)]
    }
}

/// Wraps an angle into (−π, π].
pub(crate) fn wrap_angle(mut a: f64) -> f64 {
    use std::f64::consts::PI;
    while a > PI {
        a -= 2.0 * PI;
    }
    while a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// An axis-aligned obstacle: top-left corner `(x, y)`, width `w`, height `h`, in px.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rect {
    /// Left edge.
    pub x: f32,
    /// Top edge.
    pub y: f32,
    /// Width (along x).
    pub w: f32,
    /// Height (along y).
    pub h: f32,
}

impl std::fmt::Display for Rect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{{x = {}, y = {}, w = {}, h = {}}}", self.x, self.y, self.w, self.h)
    }
}

impl Rect {
    /// Distance from the point `(px, py)` to the closest point of the rectangle (0 inside).
    pub fn distance_to(&self, px: f64, py: f64) -> f64 {
        let (x0, y0) = (f64::from(self.x), f64::from(self.y));
        let (x1, y1) = (x0 + f64::from(self.w), y0 + f64::from(self.h));
        let dx = (x0 - px).max(px - x1).max(0.0);
        let dy = (y0 - py).max(py - y1).max(0.0);
        dx.hypot(dy)
    }

    fn aabb(&self) -> Aabb {
        Aabb::new(Vector::new(self.x, self.y), Vector::new(self.x + self.w, self.y + self.h))
    }
}

/// The obstacles of a layout plus the four borders, with a BVH broad phase, answering the car's
/// exact collision and ray queries.
#[derive(Clone)]
pub struct World {
    boxes: Vec<Aabb>,
    bvh: Bvh,
    n_obstacles: usize,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World").field("n_obstacles", &self.n_obstacles).finish_non_exhaustive()
    }
}

impl World {
    /// Builds the world of `obstacles` (no validity checks: see [`crate::Layout`]).
    pub fn new(obstacles: &[Rect]) -> Self {
        let s = FIELD_SIZE;
        let b = BORDER;
        let mut boxes: Vec<Aabb> = obstacles.iter().map(Rect::aabb).collect();
        // The four borders: solid slabs just outside the field.
        boxes.push(Aabb::new(Vector::new(-b, -b), Vector::new(0.0, s + b))); // left
        boxes.push(Aabb::new(Vector::new(s, -b), Vector::new(s + b, s + b))); // right
        boxes.push(Aabb::new(Vector::new(0.0, -b), Vector::new(s, 0.0))); // top
        boxes.push(Aabb::new(Vector::new(0.0, s), Vector::new(s, s + b))); // bottom
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes);
        Self { boxes, bvh, n_obstacles: obstacles.len() }
    }

    /// Number of obstacles (borders not counted).
    pub fn n_obstacles(&self) -> usize {
        self.n_obstacles
    }

    /// Whether the car at `pose` touches or overlaps an obstacle or a border (closed sets: touching
    /// counts). Exact rotated-rectangle test (separating axes) after a BVH broad phase.
    pub fn collides(&self, pose: &Pose) -> bool {
        let (s, c) = pose.theta.sin_cos();
        let (s32, c32) = (s as f32, c as f32);
        let centre = Vector::new(pose.x as f32, pose.y as f32);
        let car = Cuboid::new(Vector::new((0.5 * CAR_LENGTH) as f32, (0.5 * CAR_WIDTH) as f32));
        let car_pose = PPose::from_parts(centre, Rot2::from_cos_sin_unchecked(c32, s32));
        let inv = car_pose.inverse();
        let ext = Vector::new(
            (0.5 * CAR_LENGTH * c.abs() + 0.5 * CAR_WIDTH * s.abs()) as f32,
            (0.5 * CAR_LENGTH * s.abs() + 0.5 * CAR_WIDTH * c.abs()) as f32,
        );
        // Slightly inflated so rounding in the broad phase never drops a touching candidate.
        let query = Aabb::from_half_extents(centre, ext + Vector::splat(1e-3));
        for id in self.bvh.intersect_aabb(&query) {
            let b = &self.boxes[id as usize];
            let obstacle = Cuboid::new(b.half_extents());
            let pos12 = inv * PPose::from_translation(b.center());
            if intersection_test_cuboid_cuboid(&pos12, &car, &obstacle) {
                return true;
            }
        }
        false
    }

    /// Distance from `(ox, oy)` along the unit direction at angle `angle` (radians) to the first
    /// obstacle or border, if one is within `range`. A start inside an obstacle gives 0.
    pub fn ray_distance(&self, ox: f64, oy: f64, angle: f64, range: f32) -> Option<f32> {
        let (s, c) = angle.sin_cos();
        let ray = Ray::new(Vector::new(ox as f32, oy as f32), Vector::new(c as f32, s as f32));
        self.bvh
            .cast_ray(&ray, range, |id, best| self.boxes[id as usize].cast_local_ray(&ray, best, true))
            .map(|(_, t)| t)
    }

    /// The five sensor readings of the car at `pose`: distance / `range` in [0, 1], 1 = nothing
    /// within `range`; rays start at the middle of the front bumper, at θ + [`RAY_OFFSETS_DEG`].
    ///
    /// One BVH query with the square of side 2·`range` around the bumper finds the candidate
    /// boxes (every ray stays inside it); each ray is then cast exactly against those candidates.
    /// The result equals five separate BVH ray casts ([`World::ray_distance`]).
    pub fn readings(&self, pose: &Pose, range: f32, out: &mut [Real; N_RAYS]) {
        let (fx, fy) = pose.front();
        let origin = Vector::new(fx as f32, fy as f32);
        let query = Aabb::from_half_extents(origin, Vector::splat(range + 1e-3));
        let mut ids = [0u32; MAX_CANDIDATES];
        let mut n = 0;
        for id in self.bvh.intersect_aabb(&query) {
            if n == MAX_CANDIDATES {
                // Very crowded: fall back to one BVH traversal per ray.
                return self.readings_by_bvh(pose, range, out);
            }
            ids[n] = id;
            n += 1;
        }
        let ids = &ids[..n];
        for (o, off) in out.iter_mut().zip(RAY_OFFSETS_DEG) {
            let (s, c) = (pose.theta + off.to_radians()).sin_cos();
            let ray = Ray::new(origin, Vector::new(c as f32, s as f32));
            let mut best = range;
            let mut hit = false;
            for &id in ids {
                if let Some(t) = self.boxes[id as usize].cast_local_ray(&ray, best, true)
                    && t < best
                {
                    best = t;
                    hit = true;
                }
            }
            *o = if hit { (best / range).clamp(0.0, 1.0) } else { 1.0 };
        }
    }

    /// [`World::readings`] by five BVH ray casts (the reference the fast path is tested against).
    pub fn readings_by_bvh(&self, pose: &Pose, range: f32, out: &mut [Real; N_RAYS]) {
        let (fx, fy) = pose.front();
        for (o, off) in out.iter_mut().zip(RAY_OFFSETS_DEG) {
            let angle = pose.theta + off.to_radians();
            *o = match self.ray_distance(fx, fy, angle, range) {
                Some(t) => (t / range).clamp(0.0, 1.0),
                None => 1.0,
            };
        }
    }
}

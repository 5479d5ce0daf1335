//! Closed tracks of the loopback simulator: a centre line sampled densely, two edges, projection of
//! a point onto the track and ray casts to the edges (the track-edge sensors).

use serde::{Deserialize, Serialize};

/// The track shapes of the simulator (inspired by, not copies of, the TORCS tracks they are named after).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrackShape {
    /// A stadium oval: two 350 m straights, 90 m radius bends, 12 m wide (1,265 m).
    Oval,
    /// A winding closed road, 11 m wide, tightest bend ≈ 24 m radius (≈ 2,140 m): for training.
    AlpineLike,
    /// A different winding road, 12 m wide, tightest bend ≈ 35 m radius (≈ 1,810 m): for testing.
    RuudskogenLike,
}

impl TrackShape {
    /// The kebab-case name used in configs and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Oval => "oval",
            Self::AlpineLike => "alpine-like",
            Self::RuudskogenLike => "ruudskogen-like",
        }
    }

    /// Parses [`TrackShape::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        [Self::Oval, Self::AlpineLike, Self::RuudskogenLike].into_iter().find(|t| t.name() == s)
    }
}

type P = [f64; 2];

fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1]]
}
fn dot(a: P, b: P) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
fn cross(a: P, b: P) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Where a point lies relative to the track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Index of the nearest centre-line segment.
    pub segment: usize,
    /// Arc length from the start line (m, in [0, length)).
    pub s: f64,
    /// Signed lateral offset from the centre line (m, positive = left).
    pub lateral: f64,
    /// Heading of the track axis there (rad, counter-clockwise from +x).
    pub heading: f64,
}

/// A closed track of constant width, driven counter-clockwise.
#[derive(Clone, Debug)]
pub struct Track {
    center: Vec<P>,
    cum: Vec<f64>,
    left: Vec<P>,
    right: Vec<P>,
    mids: Vec<P>,
    half_width: f64,
    length: f64,
}

fn polar(radius: f64, terms: &[(f64, f64, f64)], n: usize) -> Vec<P> {
    (0..n)
        .map(|i| {
            let phi = std::f64::consts::TAU * i as f64 / n as f64;
            let r = radius * (1.0 + terms.iter().map(|&(a, k, p)| a * (k * phi + p).sin()).sum::<f64>());
            [r * phi.cos(), r * phi.sin()]
        })
        .collect()
}

fn stadium(straight: f64, radius: f64, ds: f64) -> Vec<P> {
    let length = 2.0 * straight + std::f64::consts::TAU * radius;
    let n = (length / ds).round() as usize;
    (0..n)
        .map(|i| {
            // Start in the middle of the bottom straight, heading +x.
            let mut u = (i as f64 * length / n as f64 + straight / 2.0) % length;
            let half = straight / 2.0;
            if u < straight {
                return [u - half, -radius];
            }
            u -= straight;
            let arc = std::f64::consts::PI * radius;
            if u < arc {
                let a = -std::f64::consts::FRAC_PI_2 + u / radius;
                return [half + radius * a.cos(), radius * a.sin()];
            }
            u -= arc;
            if u < straight {
                return [half - u, radius];
            }
            u -= straight;
            let a = std::f64::consts::FRAC_PI_2 + u / radius;
            [-half + radius * a.cos(), radius * a.sin()]
        })
        .collect()
}

impl Track {
    /// Builds the track of `shape`.
    pub fn new(shape: TrackShape) -> Self {
        match shape {
            TrackShape::Oval => Self::from_center(stadium(350.0, 90.0, 1.0), 6.0),
            TrackShape::AlpineLike => Self::from_center(
                polar(300.0, &[(0.16, 3.0, 0.0), (0.09, 5.0, 0.7), (0.05, 8.0, 1.9)], 2400),
                5.5,
            ),
            TrackShape::RuudskogenLike => Self::from_center(
                polar(260.0, &[(0.22, 2.0, 0.3), (0.08, 4.0, 1.0), (0.06, 7.0, 2.0)], 2000),
                6.0,
            ),
        }
    }

    fn from_center(center: Vec<P>, half_width: f64) -> Self {
        let n = center.len();
        let mut cum = Vec::with_capacity(n + 1);
        cum.push(0.0);
        for i in 0..n {
            let d = sub(center[(i + 1) % n], center[i]);
            cum.push(cum[i] + dot(d, d).sqrt());
        }
        let length = cum[n];
        let mut left = Vec::with_capacity(n);
        let mut right = Vec::with_capacity(n);
        for i in 0..n {
            let t = sub(center[(i + 1) % n], center[(i + n - 1) % n]);
            let norm = dot(t, t).sqrt();
            let nl = [-t[1] / norm, t[0] / norm];
            left.push([center[i][0] + half_width * nl[0], center[i][1] + half_width * nl[1]]);
            right.push([center[i][0] - half_width * nl[0], center[i][1] - half_width * nl[1]]);
        }
        let mut mids = Vec::with_capacity(2 * n);
        for edge in [&left, &right] {
            for i in 0..n {
                let a = edge[i];
                let b = edge[(i + 1) % n];
                mids.push([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]);
            }
        }
        Self { center, cum, left, right, mids, half_width, length }
    }

    /// Half the track width (m).
    pub fn half_width(&self) -> f64 {
        self.half_width
    }

    /// Length of the centre line (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Position and heading of the centre line at arc length 0.
    pub fn start(&self) -> (P, f64) {
        let d = sub(self.center[1], self.center[0]);
        (self.center[0], d[1].atan2(d[0]))
    }

    fn project_on(&self, p: P, i: usize) -> (f64, Projection) {
        let n = self.center.len();
        let a = self.center[i];
        let b = self.center[(i + 1) % n];
        let ab = sub(b, a);
        let len2 = dot(ab, ab);
        let t = (dot(sub(p, a), ab) / len2).clamp(0.0, 1.0);
        let q = [a[0] + t * ab[0], a[1] + t * ab[1]];
        let d = sub(p, q);
        let len = len2.sqrt();
        let lateral = cross(ab, sub(p, a)) / len;
        let s = (self.cum[i] + t * len) % self.length;
        (dot(d, d), Projection { segment: i, s, lateral, heading: ab[1].atan2(ab[0]) })
    }

    /// Projects `p` onto the centre line, searching `window` segments either side of `hint`
    /// (`None`: all segments).
    pub fn project(&self, p: P, hint: Option<usize>, window: usize) -> Projection {
        let n = self.center.len();
        let mut best: Option<(f64, Projection)> = None;
        let mut consider = |i: usize| {
            let c = self.project_on(p, i);
            if best.as_ref().is_none_or(|b| c.0 < b.0) {
                best = Some(c);
            }
        };
        match hint {
            Some(h) if 2 * window + 1 < n => {
                for k in 0..=2 * window {
                    consider((h + n + k - window) % n);
                }
            }
            _ => (0..n).for_each(&mut consider),
        }
        best.map_or(Projection { segment: 0, s: 0.0, lateral: 0.0, heading: 0.0 }, |b| b.1)
    }

    /// Collects into `out` the edge segments whose midpoint is within `range` m of `p` (broad phase
    /// for [`Track::ray`]); indices < n are left-edge segments, the rest right-edge ones.
    pub fn nearby_edges(&self, p: P, range: f64, out: &mut Vec<usize>) {
        out.clear();
        let r2 = range * range;
        for (i, m) in self.mids.iter().enumerate() {
            let d = sub(*m, p);
            if dot(d, d) <= r2 {
                out.push(i);
            }
        }
    }

    /// Distance from `p` along `dir` (unit vector) to the first edge among `candidates`, capped at `max`.
    pub fn ray(&self, p: P, dir: P, max: f64, candidates: &[usize]) -> f64 {
        let n = self.center.len();
        let mut best = max;
        for &c in candidates {
            let (edge, i) = if c < n { (&self.left, c) } else { (&self.right, c - n) };
            let a = edge[i];
            let b = edge[(i + 1) % n];
            let e = sub(b, a);
            let denom = cross(dir, e);
            if denom.abs() < 1e-12 {
                continue;
            }
            let ap = sub(a, p);
            let t = cross(ap, e) / denom;
            let u = cross(ap, dir) / denom;
            if t >= 0.0 && t < best && (0.0..=1.0).contains(&u) {
                best = t;
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oval_geometry_by_hand() {
        let t = Track::new(TrackShape::Oval);
        let expected = 700.0 + std::f64::consts::TAU * 90.0;
        assert!((t.length() - expected).abs() < 0.05, "{} vs {expected}", t.length());
        let (p, h) = t.start();
        assert!(p[0].abs() < 1e-9 && (p[1] + 90.0).abs() < 1e-9 && h.abs() < 1e-9);
        // 2 m left of the start line on the straight: lateral +2, sensors at ±90° see 4 m and 8 m.
        let q = [10.0, -88.0];
        let pr = t.project(q, None, 0);
        assert!((pr.lateral - 2.0).abs() < 1e-9 && (pr.s - 10.0).abs() < 1e-6);
        let mut cand = Vec::new();
        t.nearby_edges(q, 201.0, &mut cand);
        assert!((t.ray(q, [0.0, 1.0], 200.0, &cand) - 4.0).abs() < 1e-9);
        assert!((t.ray(q, [0.0, -1.0], 200.0, &cand) - 8.0).abs() < 1e-9);
        // Straight ahead the straight ends 165 m on; the bend's outer edge (radius 96) is hit at
        // x = 175 + sqrt(96² − 88²) = 175 + 38.37 = 213.37 m, i.e. 203.37 m away: capped at 200.
        assert_eq!(t.ray(q, [1.0, 0.0], 200.0, &cand), 200.0);
    }

    #[test]
    fn shapes_are_closed_and_clear() {
        for shape in [TrackShape::Oval, TrackShape::AlpineLike, TrackShape::RuudskogenLike] {
            let t = Track::new(shape);
            assert_eq!(TrackShape::from_name(shape.name()), Some(shape));
            let n = t.center.len();
            let gap = sub(t.center[0], t.center[n - 1]);
            assert!(dot(gap, gap).sqrt() < 2.0, "{shape:?}");
            assert!(t.length() > 1000.0);
        }
    }
}

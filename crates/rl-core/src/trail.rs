//! How far an episode went: path length, farthest distance from the start and grid cells
//! visited, from the environment's positions.

/// Side length of the grid cells counted by [`TrailMetrics::cells_visited`] (world units; px).
pub const TRAIL_CELL: f64 = 20.0;

/// How far an episode went, from the environment's [`crate::Env::position`] after the reset and after
/// every step: tells navigating from circling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrailMetrics {
    /// Sum of the straight segments between consecutive positions.
    pub path_length: f64,
    /// Largest straight-line distance from the position after the reset.
    pub max_distance: f64,
    /// Distinct [`TRAIL_CELL`]-sized grid cells (cell `⌊x/20⌋, ⌊y/20⌋`) the positions fell in.
    pub cells_visited: u64,
}

/// Accumulates [`TrailMetrics`] one position at a time.
#[derive(Debug, Default)]
pub struct Trail {
    start: Option<[f64; 2]>,
    last: [f64; 2],
    path_length: f64,
    max_distance: f64,
    cells: std::collections::HashSet<(i64, i64)>,
}

impl Trail {
    /// Adds the position after a reset or a step (`None`: the environment reports none).
    pub fn push(&mut self, p: Option<[f64; 2]>) {
        let Some(p) = p else { return };
        match self.start {
            None => self.start = Some(p),
            Some(s) => {
                self.path_length += (p[0] - self.last[0]).hypot(p[1] - self.last[1]);
                self.max_distance = self.max_distance.max((p[0] - s[0]).hypot(p[1] - s[1]));
            }
        }
        // Rounding towards −∞ of a finite position (saturating for absurd coordinates).
        #[allow(clippy::cast_possible_truncation)]
        self.cells.insert(((p[0] / TRAIL_CELL).floor() as i64, (p[1] / TRAIL_CELL).floor() as i64));
        self.last = p;
    }

    /// The metrics so far (`None` before any position).
    pub fn metrics(&self) -> Option<TrailMetrics> {
        self.start.map(|_| TrailMetrics {
            path_length: self.path_length,
            max_distance: self.max_distance,
            cells_visited: self.cells.len() as u64,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::Trail;

    #[test]
    fn trail_metrics_by_hand() {
        let mut t = Trail::default();
        assert_eq!(t.metrics(), None);
        t.push(None);
        assert_eq!(t.metrics(), None, "an environment without positions has no trail");
        for p in [[1.0, 1.0], [4.0, 5.0], [4.0, 5.0], [7.0, 9.0], [-1.0, 1.0]] {
            t.push(Some(p));
        }
        let m = t.metrics().unwrap();
        // 5 + 0 + 5 + √(8² + 8²); the farthest point from (1, 1) is (7, 9), at 10; the cells are
        // (0, 0) for the first four and (−1, 0) for the last.
        assert!((m.path_length - (10.0 + 128f64.sqrt())).abs() < 1e-12, "{}", m.path_length);
        assert!((m.max_distance - 10.0).abs() < 1e-12);
        assert_eq!(m.cells_visited, 2);
    }
}

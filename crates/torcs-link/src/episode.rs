//! Pure episode logic of docs/DESIGN.md §7: observation, action mapping, automatic gear, reward eq. 15 and
//! the terminations.

use rl_core::Real;
use serde::{Deserialize, Serialize};

use crate::action::Action;
use crate::sensors::Sensors;

/// Length of an observation.
pub const OBS_DIM: usize = 29;
/// Length of an action (steer, accel, brake).
pub const ACT_DIM: usize = 3;

/// Declared bounds of each observation feature (see the crate README for where they come from):
/// angle/π ∈ [−1, 1]; track/200 ∈ [−0.005, 1] (−1 m off track); trackPos ∈ [−1.1, 1.1] (an episode
/// ends at |trackPos| > 1, the last observation may be a little past it); speedX/300, speedY/300,
/// speedZ/300 ∈ [−1, 1]; wheelSpinVel/100 ∈ [−0.5, 3] (71.6 rad/s at 84 km/h, so ~2.6 at 300 km/h;
/// small negative values when rolling back); rpm/10000 ∈ [0, 1.1] (the transcripts peak at 9,672).
pub fn obs_bounds() -> (Vec<Real>, Vec<Real>) {
    let mut low = Vec::with_capacity(OBS_DIM);
    let mut high = Vec::with_capacity(OBS_DIM);
    low.push(-1.0);
    high.push(1.0);
    for _ in 0..19 {
        low.push(-0.005);
        high.push(1.0);
    }
    low.push(-1.1);
    high.push(1.1);
    for _ in 0..3 {
        low.push(-1.0);
        high.push(1.0);
    }
    for _ in 0..4 {
        low.push(-0.5);
        high.push(3.0);
    }
    low.push(0.0);
    high.push(1.1);
    (low, high)
}

/// Writes the 29 observation features of `s` into `out`: angle/π, track/200 ×19, trackPos,
/// speedX/300, speedY/300, speedZ/300, wheelSpinVel/100 ×4, rpm/10000.
///
/// # Panics
/// If `out.len() != 29` (a caller bug; the environment always passes 29).
pub fn write_observation(s: &Sensors, out: &mut [Real]) {
    assert_eq!(out.len(), OBS_DIM, "observation buffer");
    out[0] = s.angle / std::f32::consts::PI;
    for (o, t) in out[1..20].iter_mut().zip(&s.track) {
        *o = t / 200.0;
    }
    out[20] = s.track_pos;
    out[21] = s.speed_x / 300.0;
    out[22] = s.speed_y / 300.0;
    out[23] = s.speed_z / 300.0;
    for (o, w) in out[24..28].iter_mut().zip(&s.wheel_spin_vel) {
        *o = w / 100.0;
    }
    out[28] = s.rpm / 10_000.0;
}

/// Upshift rpm per gear 1…6 (0 = never), from the SCR championship's `SimpleDriver`.
pub const GEAR_UP: [f32; 6] = [5000.0, 6000.0, 6000.0, 6500.0, 7000.0, 0.0];
/// Downshift rpm per gear 1…6, from the same driver.
pub const GEAR_DOWN: [f32; 6] = [0.0, 2500.0, 3000.0, 3000.0, 3500.0, 3500.0];

/// The automatic gearbox: neutral or reverse → 1; up at [`GEAR_UP`], down at [`GEAR_DOWN`].
pub fn auto_gear(gear: i32, rpm: f32) -> i32 {
    if gear < 1 {
        return 1;
    }
    let g = gear.min(6);
    let i = (g - 1) as usize;
    if g < 6 && rpm >= GEAR_UP[i] {
        g + 1
    } else if g > 1 && rpm <= GEAR_DOWN[i] {
        g - 1
    } else {
        g
    }
}

/// Maps an agent action in [−1, 1]³ to SCR controls: steer = a0, accel = (a1+1)/2,
/// brake = (a2+1)/2, gear from [`auto_gear`] on the previous sensors.
pub fn map_action(a: &[Real; ACT_DIM], prev: &Sensors) -> Action {
    Action {
        steer: a[0],
        accel: (a[1] + 1.0) / 2.0,
        brake: (a[2] + 1.0) / 2.0,
        gear: auto_gear(prev.gear, prev.rpm),
        clutch: 0.0,
        focus: 0,
        meta: false,
    }
}

/// Reward eq. 15 (speeds in km/h): Vx cos θ − Vy sin θ − Vx |trackPos|.
pub fn reward_eq15(s: &Sensors) -> f64 {
    let vx = f64::from(s.speed_x);
    let vy = f64::from(s.speed_y);
    let th = f64::from(s.angle);
    vx * th.cos() - vy * th.sin() - vx * f64::from(s.track_pos).abs()
}

/// Why an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum EpisodeEnd {
    /// Damage increased (hit a wall or a car): terminated.
    Collision,
    /// |trackPos| > 1: terminated.
    OffTrack,
    /// cos(angle) < 0: terminated.
    TurnedAround,
    /// Less than `stuck_distance_m` raced in the last `stuck_steps` steps: terminated.
    Stuck,
    /// `max_steps` reached: truncated.
    MaxSteps,
    /// The server sent `***shutdown***` (or restarted on its own): truncated.
    Shutdown,
    /// The server died, hung or vanished mid-episode: truncated (`StepInfo::backend_restart`).
    ServerFailure,
}

impl EpisodeEnd {
    /// `true` for the true ends (reward −1, no bootstrapping, `StepInfo::collision`).
    pub fn is_terminal(self) -> bool {
        !matches!(self, Self::MaxSteps | Self::Shutdown | Self::ServerFailure)
    }
}

/// The result of one step of the episode logic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// Reward: eq. 15, or −1 on a terminal end.
    pub reward: f64,
    /// Why the episode ended, if it did.
    pub end: Option<EpisodeEnd>,
}

/// Tracks one episode: step count, damage, and the distance-raced window of the stuck test.
#[derive(Clone, Debug)]
pub struct EpisodeTracker {
    max_steps: u64,
    stuck_steps: usize,
    stuck_distance: f32,
    steps: u64,
    damage: f32,
    window: Vec<f32>,
}

impl EpisodeTracker {
    /// A tracker for episodes of at most `max_steps`, stuck when less than `stuck_distance` m were
    /// raced in the last `stuck_steps` steps.
    pub fn new(max_steps: u64, stuck_steps: u32, stuck_distance: f32) -> Self {
        let stuck_steps = stuck_steps as usize;
        Self {
            max_steps,
            stuck_steps,
            stuck_distance,
            steps: 0,
            damage: 0.0,
            window: vec![0.0; stuck_steps + 1],
        }
    }

    /// Steps taken in the episode.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Starts an episode at the sensors received after the reset.
    pub fn start(&mut self, first: &Sensors) {
        self.steps = 0;
        self.damage = first.damage;
        self.window.fill(first.dist_raced);
    }

    /// One step to sensors `s`: terminal checks in the order collision, off track, turned around,
    /// stuck (reward −1), else reward eq. 15 and truncation at `max_steps`.
    pub fn step(&mut self, s: &Sensors) -> Outcome {
        self.steps += 1;
        let n = self.window.len();
        let slot = (self.steps % n as u64) as usize;
        self.window[slot] = s.dist_raced;
        let collision = s.damage > self.damage;
        self.damage = s.damage;
        let end = if collision {
            Some(EpisodeEnd::Collision)
        } else if s.track_pos.abs() > 1.0 {
            Some(EpisodeEnd::OffTrack)
        } else if s.angle.cos() < 0.0 {
            Some(EpisodeEnd::TurnedAround)
        } else if self.steps >= self.stuck_steps as u64 && {
            // Distance raced `stuck_steps` steps ago sits in the slot after the current one.
            let past = self.window[(slot + 1) % n];
            s.dist_raced - past < self.stuck_distance
        } {
            Some(EpisodeEnd::Stuck)
        } else {
            None
        };
        match end {
            Some(e) => Outcome { reward: -1.0, end: Some(e) },
            None => Outcome {
                reward: reward_eq15(s),
                end: (self.steps >= self.max_steps).then_some(EpisodeEnd::MaxSteps),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sensors(speed_x: f32, speed_y: f32, angle: f32, track_pos: f32) -> Sensors {
        Sensors { speed_x, speed_y, angle, track_pos, ..Sensors::default() }
    }

    #[test]
    fn reward_is_eq15_by_hand() {
        // 100 cos 0.1 − 10 sin 0.1 − 100·0.5 = 99.500417 − 0.998334 − 50 = 48.502083
        let r = reward_eq15(&sensors(100.0, 10.0, 0.1, -0.5));
        assert!((r - 48.502_083).abs() < 1e-4, "{r}");
        assert_eq!(reward_eq15(&sensors(0.0, 0.0, 0.0, 0.9)), 0.0);
    }

    #[test]
    fn terminations_give_minus_one_in_order() {
        let mut t = EpisodeTracker::new(100, 2000, 10.0);
        t.start(&Sensors::default());
        let mut s = sensors(50.0, 0.0, 0.0, 0.2);
        s.damage = 3.0;
        s.track_pos = 1.5; // both collision and off track: collision is reported
        assert_eq!(t.step(&s), Outcome { reward: -1.0, end: Some(EpisodeEnd::Collision) });
        // Same damage again is no collision; off track is.
        assert_eq!(t.step(&s).end, Some(EpisodeEnd::OffTrack));
        let mut u = sensors(50.0, 0.0, 1.6, 0.0); // cos 1.6 = −0.029 < 0
        u.damage = 3.0;
        assert_eq!(t.step(&u).end, Some(EpisodeEnd::TurnedAround));
        u.angle = 1.5; // cos 1.5 = 0.0707 > 0
        assert_eq!(t.step(&u).end, None);
    }

    #[test]
    fn stuck_after_window_without_ten_metres() {
        let mut t = EpisodeTracker::new(10_000, 5, 10.0);
        let mut s = sensors(10.0, 0.0, 0.0, 0.0);
        s.dist_raced = 100.0;
        t.start(&s);
        // 2 m per step: after 5 steps 10 m raced, not < 10: not stuck.
        for k in 1..=5 {
            s.dist_raced = 100.0 + 2.0 * k as f32;
            assert_eq!(t.step(&s).end, None, "step {k}");
        }
        // From now on 1 m per step: at step 6 the window is 112..106 = 6+... compute by hand:
        // step 6: 111 − (dist at step 1 = 102) = 9 < 10 → stuck.
        s.dist_raced = 111.0;
        assert_eq!(t.step(&s).end, Some(EpisodeEnd::Stuck));
    }

    #[test]
    fn truncates_at_max_steps_with_the_step_reward() {
        let mut t = EpisodeTracker::new(2, 2000, 10.0);
        t.start(&Sensors::default());
        let s = sensors(30.0, 0.0, 0.0, 0.0);
        assert_eq!(t.step(&s), Outcome { reward: 30.0, end: None });
        assert_eq!(t.step(&s), Outcome { reward: 30.0, end: Some(EpisodeEnd::MaxSteps) });
    }

    #[test]
    fn gearbox_follows_the_simple_driver_table() {
        assert_eq!(auto_gear(0, 900.0), 1);
        assert_eq!(auto_gear(-1, 3000.0), 1);
        assert_eq!(auto_gear(1, 4999.0), 1);
        assert_eq!(auto_gear(1, 5000.0), 2);
        assert_eq!(auto_gear(2, 2500.0), 1);
        assert_eq!(auto_gear(2, 2501.0), 2);
        assert_eq!(auto_gear(5, 7000.0), 6);
        assert_eq!(auto_gear(6, 9999.0), 6);
        assert_eq!(auto_gear(6, 3500.0), 5);
    }

    #[test]
    fn action_mapping_and_observation_scaling() {
        let prev = Sensors { gear: 1, rpm: 5200.0, ..Sensors::default() };
        let a = map_action(&[0.25, 0.0, -1.0], &prev);
        assert_eq!((a.steer, a.accel, a.brake, a.gear), (0.25, 0.5, 0.0, 2));
        let mut s = Sensors {
            angle: std::f32::consts::FRAC_PI_2,
            track_pos: -0.4,
            rpm: 5000.0,
            ..Sensors::default()
        };
        s.track = [-1.0; 19];
        s.speed_x = 150.0;
        s.wheel_spin_vel = [71.6; 4];
        let mut o = [0.0; OBS_DIM];
        write_observation(&s, &mut o);
        assert_eq!(o[0], 0.5);
        assert_eq!(o[1], -0.005);
        assert_eq!(o[20], -0.4);
        assert_eq!(o[21], 0.5);
        assert!((o[24] - 0.716).abs() < 1e-6);
        assert_eq!(o[28], 0.5);
        let (lo, hi) = obs_bounds();
        for i in 0..OBS_DIM {
            assert!(lo[i] <= o[i] && o[i] <= hi[i], "feature {i}");
        }
    }
}

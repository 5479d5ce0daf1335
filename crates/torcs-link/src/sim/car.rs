//! The simulator's car: a kinematic bicycle with a power-limited drive, a 6-gear box, a grip limit
//! on lateral acceleration, walls 3 m beyond the track edges, and SCR sensors.

use crate::action::Action;
use crate::sensors::{Sensors, TRACK_SENSORS};
use crate::sim::track::Track;

/// Race time per step (s): TORCS 1.3.7 sends one message per 0.02 s.
pub const DT: f64 = 0.02;
const WHEELBASE: f64 = 2.6;
const STEER_LOCK: f64 = 0.366;
const WHEEL_RADIUS: f64 = 0.3256;
/// Total drive ratio (engine / wheel) per gear 1…6; reverse uses the first.
const RATIOS: [f64; 6] = [14.4, 9.8, 7.3, 5.9, 5.0, 4.3];
const IDLE_RPM: f64 = 942.478;
const MAX_RPM: f64 = 10_000.0;
const MAX_DRIVE: f64 = 6.0; // m/s² in first gear
const POWER_PER_MASS: f64 = 260.0; // W/kg
const BRAKE: f64 = 12.0; // m/s² at full brake
const DRAG: f64 = 0.0005; // 1/m
const ROLLING: f64 = 0.15; // m/s²
const GRIP: f64 = 12.0; // m/s² lateral
const WALL: f64 = 3.0; // m beyond the edge
const SENSOR_RANGE: f64 = 200.0;

/// The car's state on a track.
#[derive(Clone, Debug)]
pub struct Car {
    pos: [f64; 2],
    yaw: f64,
    v: f64,
    vy: f64,
    gear: i32,
    rpm: f64,
    damage: f64,
    dist_raced: f64,
    s: f64,
    segment: usize,
    lap_time: f64,
    last_lap: f64,
    laps: u32,
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let mut x = a % t;
    if x > std::f64::consts::PI {
        x -= t;
    } else if x < -std::f64::consts::PI {
        x += t;
    }
    x
}

impl Car {
    /// A car at rest at the start line, `lateral` m left of the axis, `yaw_offset` rad off it.
    pub fn new(track: &Track, lateral: f64, yaw_offset: f64) -> Self {
        let (p, h) = track.start();
        let pos = [p[0] - lateral * h.sin(), p[1] + lateral * h.cos()];
        let pr = track.project(pos, None, 0);
        Self {
            pos,
            yaw: h + yaw_offset,
            v: 0.0,
            vy: 0.0,
            gear: 0,
            rpm: IDLE_RPM,
            damage: 0.0,
            dist_raced: 0.0,
            s: pr.s,
            segment: pr.segment,
            lap_time: 0.0,
            last_lap: 0.0,
            laps: 0,
        }
    }

    /// Advances one step of [`DT`] under `controls`.
    pub fn advance(&mut self, track: &Track, c: &Action) {
        let accel = f64::from(c.accel).clamp(0.0, 1.0);
        let brake = f64::from(c.brake).clamp(0.0, 1.0);
        let steer = f64::from(c.steer).clamp(-1.0, 1.0);
        self.gear = c.gear.clamp(-1, 6);
        let ratio = if self.gear == 0 { 0.0 } else { RATIOS[(self.gear.unsigned_abs() as usize).max(1) - 1] };
        let wheel = self.v / WHEEL_RADIUS;
        let rpm = (wheel.abs() * ratio * 60.0 / std::f64::consts::TAU).max(IDLE_RPM);
        let limited = rpm >= MAX_RPM;
        let mut a = 0.0;
        if self.gear != 0 && !limited {
            let drive = (MAX_DRIVE * ratio / RATIOS[0]).min(POWER_PER_MASS / self.v.abs().max(1.0));
            a += accel * drive * if self.gear < 0 { -1.0 } else { 1.0 };
        }
        a -= DRAG * self.v * self.v.abs();
        // Brakes and rolling resistance oppose motion and never reverse it.
        let resist = brake * BRAKE + ROLLING;
        self.v += a * DT;
        if self.v > 0.0 {
            self.v = (self.v - resist * DT).max(0.0);
        } else if self.v < 0.0 {
            self.v = (self.v + resist * DT).min(0.0);
        }
        // Steering: kinematic yaw rate, capped by grip; the excess shows as lateral slip.
        let wanted = self.v / WHEELBASE * (steer * STEER_LOCK).tan();
        let cap = GRIP / self.v.abs().max(0.1);
        let yaw_rate = wanted.clamp(-cap, cap);
        self.vy = 0.8 * self.vy + 0.2 * (-(wanted - yaw_rate) * WHEELBASE * 0.5).clamp(-10.0, 10.0);
        self.yaw = wrap(self.yaw + yaw_rate * DT);
        let (sy, cy) = self.yaw.sin_cos();
        self.pos[0] += (self.v * cy - self.vy * sy) * DT;
        self.pos[1] += (self.v * sy + self.vy * cy) * DT;
        // Where are we now?
        let pr = track.project(self.pos, Some(self.segment), 40);
        let limit = track.half_width() + WALL;
        if pr.lateral.abs() > limit {
            // Hit the wall: damage grows with the speed, the car is put back at the wall and slowed.
            self.damage += (self.v.abs() * 3.6).round().max(1.0);
            let back = pr.lateral - limit * pr.lateral.signum();
            let (sh, ch) = pr.heading.sin_cos();
            self.pos[0] += back * sh;
            self.pos[1] -= back * ch;
            self.v *= 0.3;
            self.vy = 0.0;
        }
        let pr = track.project(self.pos, Some(pr.segment), 40);
        let len = track.length();
        let mut ds = pr.s - self.s;
        if ds > len / 2.0 {
            ds -= len;
        } else if ds < -len / 2.0 {
            ds += len;
        }
        self.lap_time += DT;
        self.dist_raced += ds;
        if self.dist_raced >= (self.laps + 1) as f64 * len {
            self.laps += 1;
            self.last_lap = self.lap_time;
            self.lap_time = 0.0;
        }
        self.s = pr.s;
        self.segment = pr.segment;
        let wheel = self.v / WHEEL_RADIUS;
        self.rpm = (wheel.abs() * ratio * 60.0 / std::f64::consts::TAU).clamp(IDLE_RPM, MAX_RPM * 1.02);
    }

    /// The SCR sensors of the current state, with the given track-sensor angles (degrees).
    pub fn sensors(&self, track: &Track, angles: &[f32; TRACK_SENSORS], scratch: &mut Vec<usize>) -> Sensors {
        let pr = track.project(self.pos, Some(self.segment), 40);
        let track_pos = pr.lateral / track.half_width();
        let mut s = Sensors {
            angle: wrap(pr.heading - self.yaw) as f32,
            cur_lap_time: self.lap_time as f32,
            damage: self.damage as f32,
            dist_from_start: pr.s as f32,
            dist_raced: self.dist_raced as f32,
            fuel: 94.0,
            gear: self.gear,
            last_lap_time: self.last_lap as f32,
            race_pos: 1,
            rpm: self.rpm as f32,
            speed_x: (self.v * 3.6) as f32,
            speed_y: (self.vy * 3.6) as f32,
            speed_z: 0.0,
            track_pos: track_pos as f32,
            wheel_spin_vel: [(self.v / WHEEL_RADIUS) as f32; 4],
            z: 0.345_258,
            ..Sensors::default()
        };
        if track_pos.abs() > 1.0 {
            s.track = [-1.0; TRACK_SENSORS];
        } else {
            track.nearby_edges(self.pos, SENSOR_RANGE + 5.0, scratch);
            for (out, &deg) in s.track.iter_mut().zip(angles) {
                // Negative angles look left (as in the transcripts: −90° sees the nearer left edge).
                let dir = self.yaw - f64::from(deg).to_radians();
                *out = track.ray(self.pos, [dir.cos(), dir.sin()], SENSOR_RANGE, scratch) as f32;
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::action::DEFAULT_ANGLES;
    use crate::sim::track::TrackShape;

    #[test]
    fn start_on_the_oval_reads_like_the_real_first_message() {
        // The transcript's car stands 2 m left of the axis of a 12 m wide straight: trackPos
        // 0.333334, −90° sees 3.99999 m, +90° sees 8.00001 m, straight ahead 200. So does ours.
        let t = Track::new(TrackShape::Oval);
        let car = Car::new(&t, 2.0, 0.0);
        let s = car.sensors(&t, &DEFAULT_ANGLES, &mut Vec::new());
        assert!((s.track_pos - 1.0 / 3.0).abs() < 1e-6);
        assert!((s.track[0] - 4.0).abs() < 1e-4 && (s.track[18] - 8.0).abs() < 1e-4, "{:?}", s.track);
        assert_eq!(s.track[9], 200.0);
        // −45° (left-forward) hits the left edge 4 m away laterally: 4 / sin 45° = 5.65685 m.
        assert!((s.track[3] - 5.656_85).abs() < 1e-3, "{}", s.track[3]);
        assert_eq!((s.gear, s.speed_x, s.angle), (0, 0.0, 0.0));
        assert_eq!(s.rpm, 942.478);
    }

    #[test]
    fn first_gear_acceleration_by_hand() {
        // Full throttle in first from rest: a = 6 − drag·v² (tiny) − rolling 0.15 ≈ 5.85 m/s²,
        // so after 10 steps (0.2 s) v ≈ 1.17 m/s and x ≈ Σ v_k·dt = 0.02·5.85·0.02·55 = 0.1287 m.
        let t = Track::new(TrackShape::Oval);
        let mut car = Car::new(&t, 0.0, 0.0);
        let a = Action { accel: 1.0, gear: 1, ..Action::default() };
        for _ in 0..10 {
            car.advance(&t, &a);
        }
        assert!((car.v - 1.17).abs() < 1e-3, "{}", car.v);
        assert!((car.dist_raced - 0.1287).abs() < 1e-3, "{}", car.dist_raced);
    }

    #[test]
    fn walls_cause_damage() {
        let t = Track::new(TrackShape::Oval);
        let mut car = Car::new(&t, 0.0, 0.6);
        let a = Action { accel: 1.0, gear: 1, ..Action::default() };
        for _ in 0..400 {
            car.advance(&t, &a);
        }
        let s = car.sensors(&t, &DEFAULT_ANGLES, &mut Vec::new());
        assert!(s.damage > 0.0);
        assert!(s.track_pos.abs() > 1.0 && s.track == [-1.0; TRACK_SENSORS]);
    }
}

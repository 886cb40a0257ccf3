//! A joint-space move through points in turn, as a controller that blends its waypoints
//! moves: the timing of every arm move of the UGV.

/// Time a path move takes to reach its joint speed from rest, and to stop from it: the
/// joints accelerate at the speed over this.
pub const ARM_RAMP_SECS: f64 = 0.25;
/// How long a change of direction at a point of a path move may take: the joints may turn a
/// corner no faster than the acceleration changes their speed in this time.
pub const ARM_BLEND_SECS: f64 = 0.1;

/// A move through joint-space points in turn, as a controller that blends its waypoints moves:
/// every joint starts and stops together, the joints go straight (in joint space) from point
/// to point, the speed ramps up and down at a bounded acceleration, runs on at the joint speed
/// through points where the path goes on nearly straight (the steps of a Cartesian line), slows
/// where it bends, and stops where it turns back by more than a right angle.
#[derive(Debug, Clone, PartialEq)]
pub struct PathMove {
    /// The points, the first where the move started.
    points: Vec<[f64; 6]>,
    /// Each leg's length, the largest single-joint travel from one point to the next: at a
    /// path speed of 1 rad/s no joint turns faster than 1 rad/s.
    lengths: Vec<f64>,
    /// The fastest the move may pass each point (zero at the last).
    pass_rad_s: Vec<f64>,
    /// The fastest the move may run along each leg: the joint speed, or less where what the
    /// arm holds would move faster than its limit ([`PathMove::capped`]).
    cap_rad_s: Vec<f64>,
    /// The joint speed the move keeps to.
    pub max_speed_rad_s: f64,
    accel_rad_s2: f64,
    leg: usize,
    along: f64,
    speed: f64,
}

impl PathMove {
    /// A move at up to `max_speed_rad_s`, ramping in [`ARM_RAMP_SECS`].
    pub fn new(from: [f64; 6], points: impl IntoIterator<Item = [f64; 6]>, max_speed_rad_s: f64) -> Self {
        Self::capped(
            from,
            points,
            max_speed_rad_s,
            max_speed_rad_s / ARM_RAMP_SECS,
            |_, _| f64::INFINITY,
        )
    }

    /// A move at up to `max_speed_rad_s` with the joints accelerating at `accel_rad_s2`, each
    /// leg from `a` to `b` run no faster than `leg_cap_rad_s(a, b)`: a controller's tool speed
    /// limit, which slows the legs where the held brick swings far and not the others.
    pub fn capped(
        from: [f64; 6],
        points: impl IntoIterator<Item = [f64; 6]>,
        max_speed_rad_s: f64,
        accel_rad_s2: f64,
        leg_cap_rad_s: impl Fn(&[f64; 6], &[f64; 6]) -> f64,
    ) -> Self {
        let mut all = vec![from];
        for q in points {
            // A point where the path already is adds no leg.
            if largest_travel(all.last().unwrap_or(&from), &q) > 1e-12 {
                all.push(q);
            }
        }
        let lengths: Vec<f64> = all.windows(2).map(|w| largest_travel(&w[0], &w[1])).collect();
        let accel = accel_rad_s2;
        let cap: Vec<f64> = all
            .windows(2)
            .map(|w| leg_cap_rad_s(&w[0], &w[1]).min(max_speed_rad_s))
            .collect();
        let direction = |i: usize| -> [f64; 6] {
            let d: [f64; 6] = std::array::from_fn(|j| all[i + 1][j] - all[i][j]);
            let n = d.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-12);
            d.map(|x| x / n)
        };
        let mut pass = vec![0.0; all.len()];
        for (i, p) in pass
            .iter_mut()
            .enumerate()
            .take(all.len().saturating_sub(1))
            .skip(1)
        {
            let (a, b) = (direction(i - 1), direction(i));
            let cos: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            *p = if cos <= 0.0 {
                0.0
            } else {
                // The change of the joints' velocity, per unit speed, is |b - a|.
                let change = (2.0 - 2.0 * cos).max(0.0).sqrt();
                (accel * ARM_BLEND_SECS / change.max(1e-12)).min(max_speed_rad_s)
            };
            *p = p.min(cap[i - 1]).min(cap[i]);
        }
        Self {
            points: all,
            lengths,
            pass_rad_s: pass,
            cap_rad_s: cap,
            max_speed_rad_s,
            accel_rad_s2: accel,
            leg: 0,
            along: 0.0,
            speed: 0.0,
        }
    }

    pub fn done(&self) -> bool {
        self.leg >= self.lengths.len()
    }

    /// Where the move ends.
    pub fn end(&self) -> [f64; 6] {
        self.points.last().copied().unwrap_or([0.0; 6])
    }

    /// The joints now.
    pub fn at(&self) -> [f64; 6] {
        if self.done() {
            return self.end();
        }
        let (a, b) = (&self.points[self.leg], &self.points[self.leg + 1]);
        let t = self.along / self.lengths[self.leg];
        std::array::from_fn(|j| a[j] + (b[j] - a[j]) * t)
    }

    /// Advances the move by `dt`.
    pub fn step(&mut self, dt: f64) {
        if self.done() {
            return;
        }
        // The fastest it may go now and still slow to each point ahead in time for it.
        let mut allowed = self.max_speed_rad_s.min(self.cap_rad_s[self.leg]);
        let mut ahead = self.lengths[self.leg] - self.along;
        for k in self.leg + 1..self.points.len() {
            let pass = self.pass_rad_s[k];
            allowed = allowed.min((pass * pass + 2.0 * self.accel_rad_s2 * ahead).sqrt());
            if (2.0 * self.accel_rad_s2 * ahead).sqrt() >= self.max_speed_rad_s || k >= self.lengths.len() {
                break;
            }
            ahead += self.lengths[k];
        }
        self.speed = (self.speed + self.accel_rad_s2 * dt).min(allowed);
        // A step that would reach a point where the move stops ends there (the move then
        // sets off again from rest, or is done).
        let mut travel = self.speed * dt;
        while travel > 0.0 && !self.done() {
            let left = self.lengths[self.leg] - self.along;
            if travel < left {
                self.along += travel;
                break;
            }
            travel -= left;
            self.leg += 1;
            self.along = 0.0;
            if self.pass_rad_s[self.leg] == 0.0 {
                self.speed = 0.0;
                break;
            }
        }
        if self.done() {
            self.speed = 0.0;
        }
    }
}

/// The largest single-joint difference between two sets of joints.
pub(crate) fn largest_travel(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (y - x).abs()).fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steps `m` to its end; returns the time it took and its fastest joint speed.
    fn run_to_end(m: &mut PathMove, dt: f64) -> (f64, f64) {
        let (mut t, mut peak, mut q) = (0.0, 0.0_f64, m.at());
        while !m.done() {
            m.step(dt);
            t += dt;
            let now = m.at();
            peak = peak.max(largest_travel(&q, &now) / dt);
            q = now;
        }
        (t, peak)
    }

    #[test]
    fn a_path_move_runs_through_a_line_of_steps_and_stops_where_it_turns_back() {
        let v = 1.0;
        // Forty collinear steps of 0.05 rad: one ramp up, the joint speed, one ramp down.
        let line: Vec<[f64; 6]> = (1..=40)
            .map(|k| [0.05 * f64::from(k), 0.0, 0.0, 0.0, 0.0, 0.0])
            .collect();
        let mut m = PathMove::new([0.0; 6], line.clone(), v);
        let (t, peak) = run_to_end(&mut m, 0.005);
        let ideal = 2.0 / v + ARM_RAMP_SECS;
        assert!(
            (t - ideal).abs() < 0.05,
            "{t:.3} s for 2 rad at {v} rad/s, {ideal:.3} s ideal"
        );
        assert!(peak <= v * 1.001, "{peak} rad/s over {v}");
        assert_eq!(m.at(), line[39]);
        // Stopping and starting at every step (as separate moves) would take half as long again.
        let mut apart = 0.0;
        let mut from = [0.0; 6];
        for q in &line {
            let (t, _) = run_to_end(&mut PathMove::new(from, [*q], v), 0.005);
            apart += t;
            from = *q;
        }
        assert!(apart > 1.5 * t, "apart {apart:.2} s, through {t:.2} s");
        // Out and back: the move stops at the far point before it turns.
        let out_back = [[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0; 6]];
        let mut m = PathMove::new([0.0; 6], out_back, v);
        let mut slowest_at_far: f64 = f64::INFINITY;
        let mut q = m.at();
        while !m.done() {
            m.step(0.005);
            let now = m.at();
            if (now[0] - 1.0).abs() < 0.02 {
                slowest_at_far = slowest_at_far.min(largest_travel(&q, &now) / 0.005);
            }
            q = now;
        }
        assert!(
            slowest_at_far < 0.2,
            "passes the turning point at {slowest_at_far:.2} rad/s"
        );
        // A bend: slower through the corner than on the straight, but it does not stop.
        let bend = [[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [2.0, 0.6, 0.0, 0.0, 0.0, 0.0]];
        let m = PathMove::new([0.0; 6], bend, v);
        assert!(m.pass_rad_s[1] > 0.0 && m.pass_rad_s[1] < v, "{:?}", m.pass_rad_s);
    }
}

//! The seed's PD laws: u = kp e + kd (e - e_previous), the difference taken per camera frame.

use mason_planner::mission::PdGains;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pd {
    pub gains: PdGains,
    last: Option<f64>,
}

impl Pd {
    pub fn new(gains: PdGains) -> Self {
        Self { gains, last: None }
    }

    /// One frame's output for error `e`.
    pub fn update(&mut self, e: f64) -> f64 {
        let de = self.last.map_or(0.0, |l| e - l);
        self.last = Some(e);
        self.gains.kp * e + self.gains.kd * de
    }

    /// Forget the last error (the target was lost or changed).
    pub fn reset(&mut self) {
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportional_then_derivative_per_frame() {
        let mut pd = Pd::new(PdGains { kp: 0.5, kd: 2.0 });
        assert_eq!(pd.update(10.0), 5.0);
        // e fell by 4: kp 6 * 0.5 + kd (-4) * 2.
        assert_eq!(pd.update(6.0), 3.0 - 8.0);
        pd.reset();
        assert_eq!(pd.update(6.0), 3.0);
    }
}

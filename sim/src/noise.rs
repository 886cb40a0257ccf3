//! Noise drawn from the world's one generator: Gaussian samples (Box-Muller) and a first-order
//! Gauss-Markov drift for GPS-like position errors.

use glam::DVec3;
use mason_planner::rng::RunRng;
use rand::Rng;

/// A standard normal sample.
pub fn gaussian(rng: &mut RunRng) -> f64 {
    // 1 - u keeps the logarithm finite.
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A slowly wandering error with a stationary standard deviation per axis, as a GPS fix drifts.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Drift {
    pub error_m: DVec3,
}

/// Correlation time of the GPS drift.
pub const GPS_CORRELATION_SECS: f64 = 60.0;

impl Drift {
    pub fn step(&mut self, rng: &mut RunRng, sigma_m: DVec3, dt_secs: f64) {
        let a = (-dt_secs / GPS_CORRELATION_SECS).exp();
        let k = (1.0 - a * a).sqrt();
        let n = DVec3::new(gaussian(rng), gaussian(rng), gaussian(rng));
        self.error_m = self.error_m * a + sigma_m * n * k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::rng::subsystem_rng;

    #[test]
    fn gaussian_has_unit_variance_and_zero_mean() {
        let mut rng = subsystem_rng(1, "test");
        let xs: Vec<f64> = (0..20_000).map(|_| gaussian(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(mean.abs() < 0.03, "{mean}");
        assert!((var - 1.0).abs() < 0.05, "{var}");
    }

    #[test]
    fn drift_settles_at_its_sigma() {
        let mut rng = subsystem_rng(2, "test");
        let mut d = Drift::default();
        let sigma = DVec3::new(0.05, 0.05, 0.08);
        let mut sum = DVec3::ZERO;
        let n = 200_000;
        for _ in 0..n {
            d.step(&mut rng, sigma, 0.05);
            sum += d.error_m * d.error_m;
        }
        let rms = (sum / n as f64).powf(0.5);
        assert!((rms.x / 0.05 - 1.0).abs() < 0.15, "{rms}");
        assert!((rms.z / 0.08 - 1.0).abs() < 0.15, "{rms}");
    }
}

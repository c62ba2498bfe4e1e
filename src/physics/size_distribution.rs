//! Particle size distributions: what a blend's sizing is specified by (by volume, as a sieve
//! or a laser analyser reports it), and how the insertion draws particles from it (by count).
//!
//! A distribution is given by volume: q3(D), the fraction of the solid volume in particles of
//! diameter D. The insertion creates particles one by one, so it draws from the count
//! distribution q0(D) ~ q3(D) / D^3, which puts the requested volume into each size:
//! - discrete: number fractions n_k ~ phi_k / d_k^3;
//! - log-normal by volume (ln D normal with median ln D50 and standard deviation ln sigma_g),
//!   truncated to [d_min, d_max]: its count distribution is log-normal with the median
//!   D50 exp(-3 ln^2 sigma_g) (Hatch and Choate 1929) and the same sigma_g, truncated at the
//!   same bounds, drawn by inverting its normal CDF.
//!
//! The percentiles (D10, D50, D90) are by volume throughout: of a distribution, and of a set of
//! particles ([`volume_percentiles`]).

use rand::Rng;
use statrs::distribution::{ContinuousCDF, Normal};
use std::f64::consts::PI;

/// A size distribution by volume.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum SizeDistribution {
    /// Every particle of one diameter, m.
    Monodisperse { diameter: f64 },
    /// Diameters (m, increasing) with their volume fractions (summing to 1).
    Discrete {
        diameters: Vec<f64>,
        volume_fractions: Vec<f64>,
    },
    /// Log-normal by volume: median `d50` (m), geometric standard deviation `geometric_sd`
    /// (> 1), truncated to [`d_min`, `d_max`] (m).
    LogNormal {
        d50: f64,
        geometric_sd: f64,
        d_min: f64,
        d_max: f64,
    },
    /// A blend of components: each part's fraction of the solid volume (summing to 1) and its
    /// own distribution (not itself a mixture). A particle's part is drawn by count
    /// ([`SizeDistribution::sample_part`]).
    Mixture { parts: Vec<(f64, SizeDistribution)> },
}

fn standard_normal() -> Normal {
    Normal::standard()
}

impl SizeDistribution {
    /// A discrete distribution, sorted by diameter, its fractions normalised to sum to 1.
    pub fn discrete(diameters: &[f64], volume_fractions: &[f64]) -> SizeDistribution {
        let mut rows: Vec<(f64, f64)> = diameters
            .iter()
            .copied()
            .zip(volume_fractions.iter().copied())
            .collect();
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        let total: f64 = rows.iter().map(|r| r.1).sum();
        SizeDistribution::Discrete {
            diameters: rows.iter().map(|r| r.0).collect(),
            volume_fractions: rows.iter().map(|r| r.1 / total).collect(),
        }
    }

    /// Every diameter times `f` (a size degradation); the distribution itself for f = 1.
    pub fn scaled(self, f: f64) -> SizeDistribution {
        if f == 1.0 {
            return self;
        }
        match self {
            SizeDistribution::Monodisperse { diameter } => SizeDistribution::Monodisperse {
                diameter: diameter * f,
            },
            SizeDistribution::Discrete {
                diameters,
                volume_fractions,
            } => SizeDistribution::Discrete {
                diameters: diameters.iter().map(|d| d * f).collect(),
                volume_fractions,
            },
            SizeDistribution::LogNormal {
                d50,
                geometric_sd,
                d_min,
                d_max,
            } => SizeDistribution::LogNormal {
                d50: d50 * f,
                geometric_sd,
                d_min: d_min * f,
                d_max: d_max * f,
            },
            SizeDistribution::Mixture { parts } => SizeDistribution::Mixture {
                parts: parts.into_iter().map(|(w, p)| (w, p.scaled(f))).collect(),
            },
        }
    }

    pub fn is_monodisperse(&self) -> bool {
        matches!(self, SizeDistribution::Monodisperse { .. })
    }

    /// The smallest diameter a particle can have, m.
    pub fn smallest(&self) -> f64 {
        match self {
            SizeDistribution::Monodisperse { diameter } => *diameter,
            SizeDistribution::Discrete { diameters, .. } => diameters[0],
            SizeDistribution::LogNormal { d_min, .. } => *d_min,
            SizeDistribution::Mixture { parts } => parts
                .iter()
                .map(|(_, p)| p.smallest())
                .fold(f64::INFINITY, f64::min),
        }
    }

    /// The largest diameter a particle can have, m.
    pub fn largest(&self) -> f64 {
        match self {
            SizeDistribution::Monodisperse { diameter } => *diameter,
            SizeDistribution::Discrete { diameters, .. } => diameters[diameters.len() - 1],
            SizeDistribution::LogNormal { d_max, .. } => *d_max,
            SizeDistribution::Mixture { parts } => {
                parts.iter().map(|(_, p)| p.largest()).fold(0.0, f64::max)
            }
        }
    }

    /// ln-space parameters of the truncated log-normal: (mu, s, alpha, beta) with the bounds
    /// as standard scores of the volume distribution.
    fn log_params(d50: f64, geometric_sd: f64, d_min: f64, d_max: f64) -> (f64, f64, f64, f64) {
        let (mu, s) = (d50.ln(), geometric_sd.ln());
        (mu, s, (d_min.ln() - mu) / s, (d_max.ln() - mu) / s)
    }

    /// The fraction of the solid volume in particles of diameter at most `d`.
    pub fn volume_cdf(&self, d: f64) -> f64 {
        match self {
            SizeDistribution::Monodisperse { diameter } => f64::from(d >= *diameter),
            SizeDistribution::Discrete {
                diameters,
                volume_fractions,
            } => diameters
                .iter()
                .zip(volume_fractions)
                .filter(|(dk, _)| **dk <= d)
                .map(|(_, f)| f)
                .sum::<f64>()
                .min(1.0),
            SizeDistribution::LogNormal {
                d50,
                geometric_sd,
                d_min,
                d_max,
            } => truncated_cdf(d, (*d50, *geometric_sd, *d_min, *d_max), 0.0),
            SizeDistribution::Mixture { parts } => parts
                .iter()
                .map(|(f, p)| f * p.volume_cdf(d))
                .sum::<f64>()
                .min(1.0),
        }
    }

    /// The diameter under which the fraction `q` of the solid volume lies (D10: q = 0.1), m.
    /// For a discrete distribution, the smallest diameter whose cumulative fraction reaches q.
    pub fn volume_percentile(&self, q: f64) -> f64 {
        match self {
            SizeDistribution::Monodisperse { diameter } => *diameter,
            SizeDistribution::Discrete {
                diameters,
                volume_fractions,
            } => {
                let mut cum = 0.0;
                for (d, f) in diameters.iter().zip(volume_fractions) {
                    cum += f;
                    if cum >= q * (1.0 - 1e-12) {
                        return *d;
                    }
                }
                diameters[diameters.len() - 1]
            }
            SizeDistribution::LogNormal {
                d50,
                geometric_sd,
                d_min,
                d_max,
            } => {
                let (mu, s, a, b) = Self::log_params(*d50, *geometric_sd, *d_min, *d_max);
                let n = standard_normal();
                let (fa, fb) = (n.cdf(a), n.cdf(b));
                let z = n.inverse_cdf(fa + q.clamp(0.0, 1.0) * (fb - fa));
                (mu + s * z).exp().clamp(*d_min, *d_max)
            }
            SizeDistribution::Mixture { .. } => {
                // The smallest d with volume_cdf(d) >= q, by bisection in ln d: the mixture's
                // CDF is a sum of steps and smooth parts with no closed inverse.
                let q = q.clamp(0.0, 1.0) * (1.0 - 1e-12);
                let (mut lo, mut hi) = (self.smallest().ln(), self.largest().ln());
                if self.volume_cdf(self.smallest()) >= q {
                    return self.smallest();
                }
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    if self.volume_cdf(mid.exp()) >= q {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                hi.exp()
            }
        }
    }

    /// E3[D^-k] (the mean of D^-k by volume), for k = 1 (Sauter) and 3 (count).
    fn volume_mean_inverse_power(&self, k: i32) -> f64 {
        match self {
            SizeDistribution::Monodisperse { diameter } => diameter.powi(-k),
            SizeDistribution::Discrete {
                diameters,
                volume_fractions,
            } => diameters
                .iter()
                .zip(volume_fractions)
                .map(|(d, f)| f * d.powi(-k))
                .sum(),
            SizeDistribution::LogNormal {
                d50,
                geometric_sd,
                d_min,
                d_max,
            } => {
                // E3[exp(-k x)] over the truncated normal: exp(-k mu + k^2 s^2 / 2) times the
                // ratio of the shifted normal's mass in the bounds to the original's.
                let (mu, s, a, b) = Self::log_params(*d50, *geometric_sd, *d_min, *d_max);
                let n = standard_normal();
                let kf = f64::from(k);
                let shift = kf * s;
                let inside = n.cdf(b) - n.cdf(a);
                let shifted = n.cdf(b + shift) - n.cdf(a + shift);
                (-kf * mu + 0.5 * kf * kf * s * s).exp() * shifted / inside
            }
            SizeDistribution::Mixture { parts } => parts
                .iter()
                .map(|(f, p)| f * p.volume_mean_inverse_power(k))
                .sum(),
        }
    }

    /// The mean volume of one particle (by count), m3: the solid volume per particle created.
    pub fn mean_particle_volume(&self) -> f64 {
        match self {
            // The one definition of a sphere's volume, bit for bit for a monodisperse case.
            SizeDistribution::Monodisperse { diameter } => super::sphere_volume(0.5 * diameter),
            _ => PI / 6.0 / self.volume_mean_inverse_power(3),
        }
    }

    /// The Sauter mean diameter d32 = 1 / E3[1/D] (the diameter of equal specific surface:
    /// Ergun's diameter for a mixture), m.
    pub fn sauter_diameter(&self) -> f64 {
        if let SizeDistribution::Monodisperse { diameter } = self {
            // 1 / (1 / d) is not always d in floating point.
            return *diameter;
        }
        1.0 / self.volume_mean_inverse_power(1)
    }

    /// The fraction of the particles (by count) of diameter at most `d`.
    pub fn count_cdf(&self, d: f64) -> f64 {
        match self {
            SizeDistribution::Monodisperse { diameter } => f64::from(d >= *diameter),
            SizeDistribution::Discrete {
                diameters,
                volume_fractions,
            } => {
                let total = count_total(diameters, volume_fractions);
                diameters
                    .iter()
                    .zip(volume_fractions)
                    .filter(|(dk, _)| **dk <= d)
                    .map(|(dk, f)| count_weight(*dk, *f) / total)
                    .sum::<f64>()
                    .min(1.0)
            }
            SizeDistribution::LogNormal {
                d50,
                geometric_sd,
                d_min,
                d_max,
            } => {
                // The count distribution: mean shifted by -3 s^2, i.e. scores shifted by +3 s.
                let s = geometric_sd.ln();
                truncated_cdf(d, (*d50, *geometric_sd, *d_min, *d_max), 3.0 * s)
            }
            SizeDistribution::Mixture { parts } => {
                // Each part's share of the count is f E3[D^-3] of it.
                let total = self.volume_mean_inverse_power(3);
                parts
                    .iter()
                    .map(|(f, p)| part_count_weight(*f, p) * p.count_cdf(d) / total)
                    .sum::<f64>()
                    .min(1.0)
            }
        }
    }

    /// Draw one particle's diameter from the count distribution, m. A monodisperse
    /// distribution draws nothing from `rng` (its runs keep their random stream).
    pub fn sample<R: Rng>(&self, rng: &mut R) -> f64 {
        self.sample_part(rng).1
    }

    /// Draw one particle: its part of a mixture (0 for the other kinds) and its diameter, m.
    /// A mixture draws its part by count (each part's count weight f E3[D^-3]), then the
    /// diameter from that part.
    pub fn sample_part<R: Rng>(&self, rng: &mut R) -> (usize, f64) {
        if let SizeDistribution::Mixture { parts } = self {
            let mut u = rng.gen::<f64>() * self.volume_mean_inverse_power(3);
            for (k, (f, p)) in parts.iter().enumerate() {
                let w = part_count_weight(*f, p);
                if u < w || k + 1 == parts.len() {
                    return (k, p.sample(rng));
                }
                u -= w;
            }
        }
        (0, self.sample_single(rng))
    }

    /// Each part's share of the particles by count (a mixture's; one part otherwise).
    pub fn count_shares(&self) -> Vec<f64> {
        match self {
            SizeDistribution::Mixture { parts } => {
                let total = self.volume_mean_inverse_power(3);
                parts
                    .iter()
                    .map(|(f, p)| part_count_weight(*f, p) / total)
                    .collect()
            }
            _ => vec![1.0],
        }
    }

    fn sample_single<R: Rng>(&self, rng: &mut R) -> f64 {
        match self {
            SizeDistribution::Mixture { .. } => unreachable!("a mixture samples by part"),
            SizeDistribution::Monodisperse { diameter } => *diameter,
            SizeDistribution::Discrete {
                diameters,
                volume_fractions,
            } => {
                // No allocation: one draw per particle inserted.
                let mut u = rng.gen::<f64>() * count_total(diameters, volume_fractions);
                for (d, f) in diameters.iter().zip(volume_fractions) {
                    let w = count_weight(*d, *f);
                    if u < w {
                        return *d;
                    }
                    u -= w;
                }
                diameters[diameters.len() - 1]
            }
            SizeDistribution::LogNormal {
                d50,
                geometric_sd,
                d_min,
                d_max,
            } => {
                let (mu, s, a, b) = Self::log_params(*d50, *geometric_sd, *d_min, *d_max);
                let n = standard_normal();
                let (fa, fb) = (n.cdf(a + 3.0 * s), n.cdf(b + 3.0 * s));
                let u = fa + rng.gen::<f64>() * (fb - fa);
                // Back from the count distribution's score to ln D.
                let z = n.inverse_cdf(u) - 3.0 * s;
                (mu + s * z).exp().clamp(*d_min, *d_max)
            }
        }
    }

    /// The fraction of the volume distribution's untruncated mass inside [d_min, d_max] (1 for
    /// the other kinds): a truncation that keeps almost nothing is a mistyped bound.
    pub fn mass_inside_bounds(&self) -> f64 {
        match self {
            SizeDistribution::LogNormal {
                d50,
                geometric_sd,
                d_min,
                d_max,
            } => {
                let (_, _, a, b) = Self::log_params(*d50, *geometric_sd, *d_min, *d_max);
                let n = standard_normal();
                n.cdf(b) - n.cdf(a)
            }
            SizeDistribution::Mixture { parts } => parts
                .iter()
                .map(|(_, p)| p.mass_inside_bounds())
                .fold(1.0, f64::min),
            _ => 1.0,
        }
    }
}

/// The count weight of a mixture's part of volume share `f`: f E3[D^-3] of its distribution
/// (the part's particles per unit solid volume, times pi/6).
fn part_count_weight(f: f64, p: &SizeDistribution) -> f64 {
    f * p.volume_mean_inverse_power(3)
}

/// The count weight phi_k / d_k^3 of one size of a discrete distribution.
fn count_weight(d: f64, volume_fraction: f64) -> f64 {
    volume_fraction / d.powi(3)
}

/// The sum of a discrete distribution's count weights.
fn count_total(diameters: &[f64], volume_fractions: &[f64]) -> f64 {
    diameters
        .iter()
        .zip(volume_fractions)
        .map(|(d, f)| count_weight(*d, *f))
        .sum()
}

/// The CDF at `d` of the log-normal (d50, geometric_sd, d_min, d_max) truncated to its bounds,
/// its standard scores shifted by `shift` (0: by volume; 3 ln sigma_g: by count).
fn truncated_cdf(
    d: f64,
    (d50, geometric_sd, d_min, d_max): (f64, f64, f64, f64),
    shift: f64,
) -> f64 {
    if d < d_min {
        return 0.0;
    }
    if d >= d_max {
        return 1.0;
    }
    let (mu, s, a, b) = SizeDistribution::log_params(d50, geometric_sd, d_min, d_max);
    let n = standard_normal();
    let (fa, fb) = (n.cdf(a + shift), n.cdf(b + shift));
    ((n.cdf((d.ln() - mu) / s + shift) - fa) / (fb - fa)).clamp(0.0, 1.0)
}

/// D10, D50 and D90 by volume of a set of particles (diameters, m): the diameter under which
/// 10, 50 and 90 % of their volume lies (the smallest diameter whose cumulative volume reaches
/// the fraction). None for an empty set.
pub fn volume_percentiles(diameters: &[f64]) -> Option<[f64; 3]> {
    if diameters.is_empty() {
        return None;
    }
    let mut d: Vec<f64> = diameters.to_vec();
    d.sort_by(f64::total_cmp);
    let total: f64 = d.iter().map(|x| x.powi(3)).sum();
    let mut out = [d[d.len() - 1]; 3];
    let mut cum = 0.0;
    let mut next = 0;
    let targets = [0.1, 0.5, 0.9];
    for x in &d {
        cum += x.powi(3);
        while next < 3 && cum >= targets[next] * total * (1.0 - 1e-12) {
            out[next] = *x;
            next += 1;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn lognormal() -> SizeDistribution {
        SizeDistribution::LogNormal {
            d50: 0.3e-3,
            geometric_sd: 1.5,
            d_min: 0.1e-3,
            d_max: 0.9e-3,
        }
    }

    /// Kolmogorov-Smirnov statistic of the volume-weighted empirical CDF of `draw` against
    /// the distribution's `volume_cdf`, and the effective sample size of the weights
    /// (sum w)^2 / sum w^2 that sets its critical value.
    fn ks_by_volume(dist: &SizeDistribution, draw: &[f64]) -> (f64, f64) {
        let mut d = draw.to_vec();
        d.sort_by(f64::total_cmp);
        let w: Vec<f64> = d.iter().map(|x| x.powi(3)).collect();
        let total: f64 = w.iter().sum();
        let n_eff = total * total / w.iter().map(|x| x * x).sum::<f64>();
        let (mut cum, mut stat) = (0.0, 0.0f64);
        for (x, wi) in d.iter().zip(&w) {
            let f = dist.volume_cdf(*x);
            stat = stat.max((f - cum / total).abs());
            cum += wi;
            stat = stat.max((f - cum / total).abs());
        }
        (stat, n_eff)
    }

    #[test]
    fn lognormal_draw_reproduces_the_volume_distribution_ks() {
        let dist = lognormal();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let draw: Vec<f64> = (0..200_000).map(|_| dist.sample(&mut rng)).collect();
        let (stat, n_eff) = ks_by_volume(&dist, &draw);
        // The 0.1 % critical value of the one-sample KS test, 1.95 / sqrt(n).
        let critical = 1.95 / n_eff.sqrt();
        assert!(
            stat < critical,
            "KS {stat:.4} >= {critical:.4} (n_eff {n_eff:.0})"
        );
        // A draw by count from the volume distribution itself (the mistake this guards
        // against) puts far too much volume in the large sizes: the same test rejects it.
        let wrong = SizeDistribution::LogNormal {
            d50: 0.3e-3 * (3.0 * 1.5f64.ln().powi(2)).exp(),
            geometric_sd: 1.5,
            d_min: 0.1e-3,
            d_max: 0.9e-3,
        };
        let draw: Vec<f64> = (0..200_000).map(|_| wrong.sample(&mut rng)).collect();
        let (stat, n_eff) = ks_by_volume(&dist, &draw);
        assert!(stat > 5.0 * 1.95 / n_eff.sqrt(), "KS {stat:.4}");
    }

    #[test]
    fn discrete_draw_puts_the_requested_volume_in_each_size_chi_square() {
        let dist = SizeDistribution::discrete(&[0.4e-3, 0.1e-3, 0.2e-3], &[0.5, 0.2, 0.3]);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 100_000;
        let draw: Vec<f64> = (0..n).map(|_| dist.sample(&mut rng)).collect();
        // Chi-square on the counts against the count fractions phi_k / d_k^3 (normalised).
        let SizeDistribution::Discrete {
            diameters,
            volume_fractions,
        } = &dist
        else {
            unreachable!()
        };
        let w: Vec<f64> = diameters
            .iter()
            .zip(volume_fractions)
            .map(|(d, f)| f / d.powi(3))
            .collect();
        let total: f64 = w.iter().sum();
        let mut chi2 = 0.0;
        for (d, wk) in diameters.iter().zip(&w) {
            let observed = draw.iter().filter(|x| *x == d).count() as f64;
            let expected = n as f64 * wk / total;
            chi2 += (observed - expected).powi(2) / expected;
        }
        // Two degrees of freedom: 13.8 at the 0.1 % level.
        assert!(chi2 < 13.8, "chi-square {chi2:.2}");
        // And by volume, the fractions within 2 %.
        let vol: f64 = draw.iter().map(|x| x.powi(3)).sum();
        for (d, f) in diameters.iter().zip(volume_fractions) {
            let v: f64 = draw.iter().filter(|x| *x == d).map(|x| x.powi(3)).sum();
            assert!((v / vol - f).abs() < 0.02 * f, "{d}: {} vs {f}", v / vol);
        }
    }

    #[test]
    fn percentiles_invert_the_cdf_and_the_mean_volume_matches_a_draw() {
        let dist = lognormal();
        for q in [0.1, 0.5, 0.9] {
            let d = dist.volume_percentile(q);
            assert!((dist.volume_cdf(d) - q).abs() < 1e-9, "q {q}");
        }
        // Untruncated, D50 is the median exactly; the truncation here is nearly symmetric.
        assert!((dist.volume_percentile(0.5) / 0.3e-3 - 1.0).abs() < 0.01);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let n = 200_000;
        let mean: f64 = (0..n)
            .map(|_| PI / 6.0 * dist.sample(&mut rng).powi(3))
            .sum::<f64>()
            / n as f64;
        // The sample mean of a volume with coefficient of variation under 3: within 1.5 %.
        assert!(
            (mean / dist.mean_particle_volume() - 1.0).abs() < 0.015,
            "{mean:e} vs {:e}",
            dist.mean_particle_volume()
        );
        // A narrow distribution tends to the monodisperse one.
        let narrow = SizeDistribution::LogNormal {
            d50: 0.3e-3,
            geometric_sd: 1.0001,
            d_min: 0.29e-3,
            d_max: 0.31e-3,
        };
        let mono = SizeDistribution::Monodisperse { diameter: 0.3e-3 };
        assert!((narrow.mean_particle_volume() / mono.mean_particle_volume() - 1.0).abs() < 1e-3);
        assert!((narrow.sauter_diameter() / 0.3e-3 - 1.0).abs() < 1e-3);
    }

    #[test]
    fn discrete_sauter_and_mean_volume_by_hand() {
        // 50/50 by volume of 0.1 and 0.2 mm: 1/d32 = 0.5/0.1 + 0.5/0.2 (per mm) = 7.5.
        let dist = SizeDistribution::discrete(&[0.1e-3, 0.2e-3], &[0.5, 0.5]);
        assert!((dist.sauter_diameter() * 7.5 / 1e-3 - 1.0).abs() < 1e-12);
        let v1 = PI / 6.0 * (0.1e-3f64).powi(3);
        let v2 = PI / 6.0 * (0.2e-3f64).powi(3);
        // Equal volumes: n1 = V / v1, n2 = V / v2, mean = 2 V / (V/v1 + V/v2).
        let by_hand = 2.0 / (1.0 / v1 + 1.0 / v2);
        assert!((dist.mean_particle_volume() / by_hand - 1.0).abs() < 1e-12);
        assert_eq!(dist.volume_percentile(0.1), 0.1e-3);
        assert_eq!(dist.volume_percentile(0.5), 0.1e-3);
        assert_eq!(dist.volume_percentile(0.9), 0.2e-3);
        assert!((dist.count_cdf(0.1e-3) - 8.0 / 9.0).abs() < 1e-12);
    }

    #[test]
    fn percentiles_of_a_set_are_by_volume() {
        // Eight particles of 1 and one of 2 (volume 8): half the volume in each size.
        let mut d = vec![1.0; 8];
        d.push(2.0);
        assert_eq!(volume_percentiles(&d), Some([1.0, 1.0, 2.0]));
        assert_eq!(volume_percentiles(&[]), None);
        assert_eq!(volume_percentiles(&[0.3]), Some([0.3; 3]));
    }

    #[test]
    fn monodisperse_draws_nothing_from_the_stream() {
        let mono = SizeDistribution::Monodisperse { diameter: 0.33e-3 };
        let mut a = ChaCha8Rng::seed_from_u64(1);
        let b = a.clone();
        assert_eq!(mono.sample(&mut a), 0.33e-3);
        assert_eq!(a, b);
        assert_eq!(
            mono.mean_particle_volume(),
            super::super::sphere_volume(0.165e-3)
        );
    }
}

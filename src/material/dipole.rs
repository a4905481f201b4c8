//! The dipole diffusion approximation of Jensen, Marschner, Levoy and
//! Hanrahan (2001): the radial diffuse reflectance R_d(r) of a
//! semi-infinite medium under a smooth boundary of relative index eta, its
//! closed-form total, its closed-form radial CDF (for sampling radii), and
//! the measured coefficients of the paper's table as presets.
//!
//! Coefficients are given in mm^-1 and converted to scene units by
//! `mm_per_unit`; everything here works in f64 (the tails of R_d span many
//! orders of magnitude) and per colour channel.

use crate::color::Rgb;

/// One row of the measured table: name, sigma_s' and sigma_a (mm^-1, RGB).
pub type Preset = (&'static str, [f64; 3], [f64; 3]);

/// Jensen et al. 2001, the measured table (as pbrt-v3 reproduces it in its
/// SubsurfaceParameterTable), for eta 1.3; docs/references.md lists it.
pub const PRESETS: [Preset; 11] = [
    ("Apple", [2.29, 2.39, 1.97], [0.0030, 0.0034, 0.046]),
    ("Chicken1", [0.15, 0.21, 0.38], [0.015, 0.077, 0.19]),
    ("Chicken2", [0.19, 0.25, 0.32], [0.018, 0.088, 0.20]),
    ("Cream", [7.38, 5.47, 3.15], [0.0002, 0.0028, 0.0163]),
    ("Ketchup", [0.18, 0.07, 0.03], [0.061, 0.97, 1.45]),
    ("Marble", [2.19, 2.62, 3.00], [0.0021, 0.0041, 0.0071]),
    ("Potato", [0.68, 0.70, 0.55], [0.0024, 0.0090, 0.12]),
    ("Skimmilk", [0.70, 1.22, 1.90], [0.0014, 0.0025, 0.0142]),
    ("Skin1", [0.74, 0.88, 1.01], [0.032, 0.17, 0.48]),
    ("Skin2", [1.09, 1.59, 1.79], [0.013, 0.070, 0.145]),
    ("Wholemilk", [2.55, 3.21, 3.77], [0.0011, 0.0024, 0.014]),
];

/// The preset named `name`, case-insensitively.
#[must_use]
pub fn preset(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.0.eq_ignore_ascii_case(name))
}

/// Diffuse Fresnel reflectance F_dr by the polynomial fit quoted by Jensen
/// (within 5e-4 of the exact integral for eta in [1.1, 2]). It is only
/// valid for eta > 1; `None` otherwise (the fit turns negative below 1).
#[must_use]
pub fn diffuse_fresnel(eta: f64) -> Option<f64> {
    (eta > 1.0).then(|| -1.440 / (eta * eta) + 0.710 / eta + 0.668 + 0.0636 * eta)
}

/// One colour channel of the dipole, lengths in scene units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dipole {
    /// Reduced albedo alpha' = sigma_s' / sigma_t'.
    pub alpha: f64,
    /// Effective transport coefficient sqrt(3 sigma_a sigma_t').
    pub sigma_tr: f64,
    /// Depth of the real source, 1 / sigma_t'.
    pub z_r: f64,
    /// Height of the virtual source, z_r (1 + 4A/3).
    pub z_v: f64,
}

impl Dipole {
    /// From sigma_s' and sigma_a in mm^-1, the index ratio `eta` (> 1) and
    /// the millimetres per scene unit.
    ///
    /// # Errors
    /// A message when a coefficient is not finite and positive (a zero
    /// sigma_a would make sigma_tr zero: light would diffuse forever), or
    /// eta is not above 1.
    pub fn new(sigma_s_prime: f64, sigma_a: f64, eta: f64, mm_per_unit: f64) -> Result<Self, String> {
        if !(sigma_s_prime.is_finite() && sigma_s_prime > 0.0 && sigma_a.is_finite() && sigma_a > 0.0) {
            return Err(format!("sigma_s_prime and sigma_a must be positive, not {sigma_s_prime} and {sigma_a}"));
        }
        if !(mm_per_unit.is_finite() && mm_per_unit > 0.0) {
            return Err(format!("mm_per_unit must be positive, not {mm_per_unit}"));
        }
        let f_dr = diffuse_fresnel(eta)
            .ok_or_else(|| format!("eta must exceed 1 (the diffuse Fresnel fit fails below), not {eta}"))?;
        // mm^-1 times mm per unit: per scene unit.
        let (s, a) = (sigma_s_prime * mm_per_unit, sigma_a * mm_per_unit);
        let sigma_t = s + a;
        let big_a = (1.0 + f_dr) / (1.0 - f_dr);
        let z_r = 1.0 / sigma_t;
        Ok(Dipole {
            alpha: s / sigma_t,
            sigma_tr: (3.0 * a * sigma_t).sqrt(),
            z_r,
            z_v: z_r * (1.0 + 4.0 * big_a / 3.0),
        })
    }

    /// R_d(r): diffuse reflectance per unit area at distance r from the
    /// point of incidence.
    #[must_use]
    pub fn rd(&self, r: f64) -> f64 {
        let r2 = r * r;
        let term = |z: f64| {
            let d = (r2 + z * z).sqrt();
            z * (self.sigma_tr * d + 1.0) * (-self.sigma_tr * d).exp() / (d * d * d)
        };
        self.alpha / (4.0 * std::f64::consts::PI) * (term(self.z_r) + term(self.z_v))
    }

    /// The total diffuse reflectance, the integral of 2 pi r R_d(r) over
    /// [0, inf) (each source's term integrates to e^(-sigma_tr z)).
    #[must_use]
    pub fn total(&self) -> f64 {
        0.5 * self.alpha * ((-self.sigma_tr * self.z_r).exp() + (-self.sigma_tr * self.z_v).exp())
    }

    /// The fraction of the total within radius `r`.
    #[must_use]
    pub fn cdf(&self, r: f64) -> f64 {
        let s = self.sigma_tr;
        let part = |z: f64| {
            let d = (r * r + z * z).sqrt();
            (-s * z).exp() - z / d * (-s * d).exp()
        };
        let whole = (-s * self.z_r).exp() + (-s * self.z_v).exp();
        (part(self.z_r) + part(self.z_v)) / whole
    }

    /// Density of [`Self::sample_radius`] in r: 2 pi r R_d(r) / total.
    #[must_use]
    pub fn radius_pdf(&self, r: f64) -> f64 {
        2.0 * std::f64::consts::PI * r * self.rd(r) / self.total()
    }

    /// A radius with density [`Self::radius_pdf`], by inverting the
    /// closed-form CDF (bisection on a bracket that doubles until it holds
    /// `u`; the CDF is smooth and monotone, so 60 halvings reach f64's
    /// resolution).
    #[must_use]
    pub fn sample_radius(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0 - 1e-12);
        let mut hi = self.z_r;
        while self.cdf(hi) < u {
            hi *= 2.0;
        }
        let mut lo = 0.0;
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if self.cdf(mid) < u {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

/// The three channels' dipoles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DipoleRgb(pub [Dipole; 3]);

impl DipoleRgb {
    /// From RGB coefficients in mm^-1.
    ///
    /// # Errors
    /// As [`Dipole::new`], naming the channel.
    pub fn new(sigma_s_prime: [f64; 3], sigma_a: [f64; 3], eta: f64, mm_per_unit: f64) -> Result<Self, String> {
        let mut out = [Dipole { alpha: 0.0, sigma_tr: 0.0, z_r: 0.0, z_v: 0.0 }; 3];
        for c in 0..3 {
            out[c] = Dipole::new(sigma_s_prime[c], sigma_a[c], eta, mm_per_unit)
                .map_err(|e| format!("{} channel: {e}", ["red", "green", "blue"][c]))?;
        }
        Ok(DipoleRgb(out))
    }

    /// R_d(r) per channel, in f32 (the hierarchy's inner loop; f32 keeps
    /// about 1e-6 relative here, far below the hierarchy's own error).
    #[must_use]
    pub fn rd(&self, r: f32) -> Rgb {
        let r2 = r * r;
        let mut out = [0.0f32; 3];
        for (o, d) in out.iter_mut().zip(&self.0) {
            let (s, zr, zv) = (d.sigma_tr as f32, d.z_r as f32, d.z_v as f32);
            let (dr, dv) = ((r2 + zr * zr).sqrt(), (r2 + zv * zv).sqrt());
            let real = zr * (s * dr + 1.0) * (-s * dr).exp() / (dr * dr * dr);
            let virt = zv * (s * dv + 1.0) * (-s * dv).exp() / (dv * dv * dv);
            *o = d.alpha as f32 * std::f32::consts::FRAC_1_PI * 0.25 * (real + virt);
        }
        Rgb::from_array(out)
    }

    /// Total diffuse reflectance per channel.
    #[must_use]
    pub fn total(&self) -> Rgb {
        Rgb::new(self.0[0].total() as f32, self.0[1].total() as f32, self.0[2].total() as f32)
    }

    /// The longest mean free path 1 / sigma_t' over the channels.
    #[must_use]
    pub fn mean_free_path(&self) -> f64 {
        self.0.iter().map(|d| d.z_r).fold(0.0, f64::max)
    }

    /// The shortest mean free path 1 / sigma_t' over the channels: the
    /// finest scale R_d varies on.
    #[must_use]
    pub fn shortest_mean_free_path(&self) -> f64 {
        self.0.iter().map(|d| d.z_r).fold(f64::INFINITY, f64::min)
    }

    /// The longest diffusion length 1 / sigma_tr over the channels: beyond
    /// a few of these R_d is negligible.
    #[must_use]
    pub fn diffusion_length(&self) -> f64 {
        self.0.iter().map(|d| 1.0 / d.sigma_tr).fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Pass, Rng};

    fn all_channels() -> Vec<(String, Dipole)> {
        let mut v = Vec::new();
        for (name, s, a) in PRESETS {
            for c in 0..3 {
                v.push((format!("{name}[{c}]"), Dipole::new(s[c], a[c], 1.3, 1.0).unwrap()));
            }
        }
        v
    }

    /// 10-point Gauss-Legendre on [a, b].
    fn gauss(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        const X: [f64; 5] = [
            0.148_874_338_981_631_2,
            0.433_395_394_129_247_2,
            0.679_409_568_299_024_4,
            0.865_063_366_688_984_5,
            0.973_906_528_517_171_7,
        ];
        const W: [f64; 5] = [
            0.295_524_224_714_752_9,
            0.269_266_719_309_996_4,
            0.219_086_362_515_982_1,
            0.149_451_349_150_580_6,
            0.066_671_344_308_688_1,
        ];
        let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
        X.iter().zip(W).map(|(x, w)| w * (f(m + h * x) + f(m - h * x))).sum::<f64>() * h
    }

    #[test]
    fn the_radial_integral_matches_the_closed_form() {
        for (name, d) in all_channels() {
            let f = |r: f64| 2.0 * std::f64::consts::PI * r * d.rd(r);
            // Geometric intervals from far inside the source depth out to
            // 80 diffusion lengths (e^-80 is far below f64's resolution
            // against the total).
            let (mut a, end) = (0.0, 80.0 / d.sigma_tr + 10.0 * d.z_v);
            let mut b = 1e-3 * d.z_r;
            let mut sum = 0.0;
            while a < end {
                sum += gauss(&f, a, b);
                a = b;
                b = (b * 1.15).min(end).max(a * 1.000_001);
                if a >= end {
                    break;
                }
            }
            let rel = (sum / d.total() - 1.0).abs();
            assert!(rel < 1e-9, "{name}: integral {sum} vs closed form {} ({rel:e})", d.total());
        }
    }

    #[test]
    fn totals_match_the_measured_table() {
        let table: [[f64; 3]; 11] = [
            [0.846, 0.841, 0.528],
            [0.314, 0.156, 0.126],
            [0.321, 0.160, 0.108],
            [0.976, 0.900, 0.725],
            [0.164, 0.006, 0.002],
            [0.867, 0.834, 0.801],
            [0.764, 0.613, 0.213],
            [0.815, 0.813, 0.682],
            [0.436, 0.227, 0.131],
            [0.623, 0.433, 0.343],
            [0.908, 0.881, 0.759],
        ];
        for ((name, s, a), want) in PRESETS.iter().zip(table) {
            for c in 0..3 {
                let d = Dipole::new(s[c], a[c], 1.3, 1.0).unwrap();
                // Printed to three decimals: within half a unit of the last.
                assert!((d.total() - want[c]).abs() <= 5e-4 + 1e-12, "{name}[{c}]: {} vs {}", d.total(), want[c]);
                assert!(d.total() <= d.alpha, "{name}[{c}]: R_d above alpha'");
            }
        }
    }

    #[test]
    fn limits_and_monotonicity() {
        // R_d grows with alpha' (sigma_a falling at fixed sigma_s').
        let mut last = 0.0;
        for a in [1.0, 0.3, 0.1, 0.03, 0.01, 1e-3, 1e-4] {
            let t = Dipole::new(1.0, a, 1.3, 1.0).unwrap().total();
            assert!(t > last, "{t} after {last}");
            last = t;
        }
        // alpha' -> 1: R_d -> alpha' (everything comes back), alpha' -> 0: 0.
        assert!((Dipole::new(1.0, 1e-9, 1.3, 1.0).unwrap().total() - 1.0).abs() < 1e-3);
        assert!(Dipole::new(1e-6, 1.0, 1.3, 1.0).unwrap().total() < 1e-5);
        // eta <= 1 is rejected, not silently wrong.
        assert!(diffuse_fresnel(0.8).is_none() && Dipole::new(1.0, 0.1, 1.0, 1.0).is_err());
        assert!(Dipole::new(1.0, 0.0, 1.3, 1.0).is_err() && Dipole::new(f64::NAN, 0.1, 1.3, 1.0).is_err());
        // Units: at 10 mm per unit, 0.1 unit is 1 mm, and R_d per unit area
        // is 100 times R_d per mm^2.
        let (mm, cm) = (Dipole::new(1.0, 0.1, 1.3, 1.0).unwrap(), Dipole::new(1.0, 0.1, 1.3, 10.0).unwrap());
        assert!((cm.rd(0.1) - 100.0 * mm.rd(1.0)).abs() < 1e-9 * cm.rd(0.1));
        assert!(preset("marble").is_some() && preset("SKIN1").is_some() && preset("jade").is_none());
    }

    /// Upper tail of the chi-square distribution, by the Wilson-Hilferty
    /// cube-root normal approximation (accurate to ~1e-3 relative for the
    /// 40-odd degrees of freedom used here).
    fn chi2_upper_tail(chi2: f64, dof: f64) -> f64 {
        let z = ((chi2 / dof).cbrt() - (1.0 - 2.0 / (9.0 * dof))) / (2.0 / (9.0 * dof)).sqrt();
        0.5 * libm_erfc(z / std::f64::consts::SQRT_2)
    }

    /// erfc by Numerical Recipes' Chebyshev fit (relative error < 1.2e-7).
    fn libm_erfc(x: f64) -> f64 {
        let z = x.abs();
        let t = 1.0 / (1.0 + 0.5 * z);
        // The polynomial in t, by Horner's rule from the highest power (a
        // loop: written out nested, it takes the formatter half a minute).
        const C: [f64; 10] = [
            -1.265_512_23,
            1.000_023_68,
            0.374_091_96,
            0.096_784_18,
            -0.186_288_06,
            0.278_868_07,
            -1.135_203_98,
            1.488_515_87,
            -0.822_152_23,
            0.170_872_77,
        ];
        let poly = C.iter().rev().fold(0.0, |acc, &c| acc * t + c);
        let r = t * (-z * z + poly).exp();
        if x >= 0.0 { r } else { 2.0 - r }
    }

    #[test]
    fn sampled_radii_follow_the_closed_form_cdf() {
        // 40 bins equal in log r between the 1e-3 and 0.999 quantiles'
        // neighbourhood, plus the two tails; expected counts from the
        // closed-form CDF. Bonferroni over the channels tested, at 1e-3.
        let chans = all_channels();
        let n = 50_000;
        for (k, (name, d)) in chans.iter().enumerate().step_by(4) {
            let mut rng = Rng::new(5, Pass::Test, k as u64, 0);
            let (lo, hi) = (d.z_r * 1e-2, 30.0 / d.sigma_tr);
            let nb = 40;
            let edge = |i: usize| lo * (hi / lo).powf(i as f64 / nb as f64);
            let mut obs = vec![0.0f64; nb + 2];
            for _ in 0..n {
                let r = d.sample_radius(f64::from(rng.f32()));
                let bin = if r < lo {
                    0
                } else if r >= hi {
                    nb + 1
                } else {
                    1 + (((r / lo).ln() / (hi / lo).ln() * nb as f64) as usize).min(nb - 1)
                };
                obs[bin] += 1.0;
            }
            let mut cdfs = vec![0.0];
            cdfs.extend((0..=nb).map(|i| d.cdf(edge(i))));
            cdfs.push(1.0);
            let (mut chi2, mut dof) = (0.0, 0.0);
            for b in 0..nb + 2 {
                let e = (cdfs[b + 1] - cdfs[b]) * f64::from(n);
                if e >= 5.0 {
                    chi2 += (obs[b] - e).powi(2) / e;
                    dof += 1.0;
                }
            }
            let p = chi2_upper_tail(chi2, dof - 1.0);
            let tests = chans.len().div_ceil(4);
            assert!(p > 1e-3 / tests as f64, "{name}: chi-square {chi2} on {dof} cells, p = {p}");
        }
    }

    #[test]
    fn importance_sampled_total_matches_the_closed_form() {
        // Radii drawn from an independent proposal, the planar exponential
        // p(x) = s^2 e^(-s r) / (2 pi) per unit area (r ~ Gamma(2, 1/s)),
        // s = sigma_tr: the mean of R_d / p estimates the total, within 5
        // standard errors.
        for (name, d) in all_channels().into_iter().step_by(3) {
            let mut rng = Rng::new(9, Pass::Test, 0, 0);
            let s = d.sigma_tr;
            let n = 200_000;
            let v: Vec<f64> = (0..n)
                .map(|_| {
                    let r = -(f64::from(rng.f32()).max(1e-300).ln() + f64::from(rng.f32()).max(1e-300).ln()) / s;
                    let p = s * s * (-s * r).exp() / (2.0 * std::f64::consts::PI);
                    d.rd(r) / p
                })
                .collect();
            let mean = v.iter().sum::<f64>() / f64::from(n);
            let se = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / f64::from(n - 1) / f64::from(n)).sqrt();
            assert!((mean - d.total()).abs() < 5.0 * se, "{name}: {mean} +- {se} vs {}", d.total());
        }
    }
}

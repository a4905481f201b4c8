//! The checks every reflectance model's tests share: sampling agrees
//! with `eval` and `pdf`, reciprocity, energy conservation (the white
//! furnace), and a chi-square test of the sampled directions against
//! the pdf, Bonferroni-corrected over the suite.
use super::*;
use crate::sampling::{Pass, Rng, uniform_sphere};

/// For random wo and sampled wi: the weight equals eval |cos| / pdf and
/// pdf agrees with `Material::pdf` (non-delta lobes).
pub fn check_sample_consistency(m: &Material, sh: &Shading) {
    let mut rng = Rng::new(11, Pass::Test, 0, 0);
    for _ in 0..2000 {
        let wo = uniform_sphere(rng.vec2());
        let Some(s) = m.sample(sh, wo, rng.vec2(), rng.f32(), Transport::Radiance) else {
            continue;
        };
        assert!((s.wi.length() - 1.0).abs() < 1e-4);
        if s.lobe.is_specular() {
            continue;
        }
        let pdf = m.pdf(sh, wo, s.wi);
        assert!((pdf - s.pdf).abs() <= 1e-4 * pdf.max(1.0), "pdf {pdf} vs {}", s.pdf);
        let expect = m.eval(sh, wo, s.wi) * s.wi.dot(sh.n).abs() / s.pdf;
        assert!((expect - s.weight).abs().max_element() < 1e-4, "{expect} vs {}", s.weight);
    }
}

/// Upper regularised incomplete gamma Q(a, x) (series below a + 1,
/// continued fraction above), for chi-square p-values.
fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let ln_gamma_a = ln_gamma(a);
    if x < a + 1.0 {
        let (mut sum, mut term, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * (-x + a * x.ln() - ln_gamma_a).exp()
    } else {
        // Lentz's method for the continued fraction.
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(f64::from(i)) * (f64::from(i) - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        (-x + a * x.ln() - ln_gamma_a).exp() * h
    }
}

/// ln Gamma(x) by Lanczos' approximation (g = 7, 9 terms).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let x = x - 1.0;
    let t = x + 7.5;
    let s: f64 = G[1..].iter().enumerate().map(|(i, g)| g / (x + i as f64 + 1.0)).sum::<f64>() + G[0];
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

/// Chi-square goodness of fit of `sample` against `pdf` for one wo: the
/// sphere of directions cut into `grid` = (cos theta, phi) cells
/// uniform in cos theta and phi (equal solid angles), the expected
/// count of each from `pdf` integrated by a 12 x 12 midpoint rule,
/// failed samples as a cell of their own, cells expecting fewer than 5
/// merged. Returns the p-value.
pub fn chi_square(m: &Material, sh: &Shading, wo: Vec3, grid: (usize, usize), samples: usize, seed: u64) -> f64 {
    let (nt, np) = grid;
    const SUB: usize = 12;
    let frame = crate::math::Frame::from_normal(sh.n);
    let cell_of = |w: Vec3| {
        let l = frame.to_local(w);
        let t = (((l.z + 1.0) * 0.5 * nt as f32) as usize).min(nt - 1);
        let mut phi = l.y.atan2(l.x);
        if phi < 0.0 {
            phi += 2.0 * std::f32::consts::PI;
        }
        let p = ((phi / (2.0 * std::f32::consts::PI) * np as f32) as usize).min(np - 1);
        t * np + p
    };
    let mut observed = vec![0f64; nt * np + 1];
    let mut rng = Rng::new(seed, Pass::Test, 7, 0);
    for _ in 0..samples {
        match m.sample(sh, wo, rng.vec2(), rng.f32(), Transport::Radiance) {
            Some(s) if !s.lobe.is_specular() => observed[cell_of(s.wi)] += 1.0,
            _ => observed[nt * np] += 1.0,
        }
    }
    let mut expected = vec![0f64; nt * np + 1];
    let cell_area = 2.0 / nt as f64 * 2.0 * std::f64::consts::PI / np as f64;
    for t in 0..nt {
        for p in 0..np {
            let mut sum = 0.0;
            for i in 0..SUB {
                for j in 0..SUB {
                    let z = -1.0 + 2.0 * (t as f32 + (i as f32 + 0.5) / SUB as f32) / nt as f32;
                    let phi = 2.0 * std::f32::consts::PI * (p as f32 + (j as f32 + 0.5) / SUB as f32) / np as f32;
                    let r = (1.0 - z * z).max(0.0).sqrt();
                    let w = frame.to_world(Vec3::new(r * phi.cos(), r * phi.sin(), z));
                    sum += f64::from(m.pdf(sh, wo, w));
                }
            }
            expected[t * np + p] = sum / (SUB * SUB) as f64 * cell_area * samples as f64;
        }
    }
    let inside: f64 = expected[..nt * np].iter().sum();
    expected[nt * np] = (samples as f64 - inside).max(0.0);
    // Merge cells expecting fewer than 5 into one pooled cell.
    let (mut chi2, mut dof, mut pool_o, mut pool_e) = (0.0, 0usize, 0.0, 0.0);
    for (o, e) in observed.iter().zip(&expected) {
        if *e < 5.0 {
            pool_o += o;
            pool_e += e;
        } else {
            chi2 += (o - e).powi(2) / e;
            dof += 1;
        }
    }
    if pool_e >= 5.0 {
        chi2 += (pool_o - pool_e).powi(2) / pool_e;
        dof += 1;
    } else if pool_o > 10.0 {
        return 0.0; // samples where the pdf says there are none
    }
    gamma_q((dof.saturating_sub(1)) as f64 / 2.0, chi2 / 2.0)
}

/// The white furnace: the directional albedo, the mean of the sample
/// weights (failures count 0), is at most 1 within 5 standard errors.
pub fn check_energy(m: &Material, sh: &Shading) {
    let mut rng = Rng::new(13, Pass::Test, 0, 0);
    for k in 0..8 {
        let cos = 0.05 + 0.95 * k as f32 / 7.0;
        let wo = crate::math::Frame::from_normal(sh.n).to_world(Vec3::new((1.0 - cos * cos).sqrt(), 0.0, cos));
        let n = 20_000;
        let v: Vec<f64> = (0..n)
            .map(|_| {
                m.sample(sh, wo, rng.vec2(), rng.f32(), Transport::Radiance)
                    .map_or(0.0, |s| f64::from(s.weight.max_element()))
            })
            .collect();
        let mean = v.iter().sum::<f64>() / f64::from(n);
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / f64::from(n - 1)).sqrt();
        assert!(mean <= 1.0 + 5.0 * sd / f64::from(n).sqrt(), "albedo {mean} at cos {cos}");
    }
}

/// An upper bound on the chi-square tests the whole suite runs (models
/// x parameter sets x directions), for the Bonferroni correction.
pub const CHI_SQUARE_TESTS: usize = 64;

/// The chi-square test over a spread of wo on `grid`, Bonferroni-
/// corrected: each must pass at 1e-3 / [`CHI_SQUARE_TESTS`], so the
/// suite as a whole fails by chance with probability below 1e-3.
pub fn check_chi_square(m: &Material, sh: &Shading, grid: (usize, usize)) {
    for (k, cos) in [0.95f32, 0.7, 0.4, 0.15].iter().enumerate() {
        let wo = crate::math::Frame::from_normal(sh.n).to_world(Vec3::new((1.0 - cos * cos).sqrt(), 0.0, *cos));
        let p = chi_square(m, sh, wo, grid, 200_000, k as u64);
        assert!(p > 1e-3 / CHI_SQUARE_TESTS as f64, "chi-square p = {p} at cos theta_o = {cos}: {m:?}");
    }
}

/// A shading frame off the axes (normal tilted), so no test leans on
/// z being up.
pub fn tilted() -> Shading {
    let n = Vec3::new(0.3, -0.2, 1.0).normalize();
    Shading { n, ng: n }
}

/// Every check of this harness on one model.
pub fn check_all(m: &Material, grid: (usize, usize)) {
    let sh = tilted();
    check_sample_consistency(m, &sh);
    check_reciprocity(m, &sh);
    check_energy(m, &sh);
    check_chi_square(m, &sh, grid);
}

/// Reciprocity: f(wo, wi) = f(wi, wo), to f32 rounding (relative 1e-5:
/// the two orders round the half-vector differently).
pub fn check_reciprocity(m: &Material, sh: &Shading) {
    let mut rng = Rng::new(12, Pass::Test, 0, 0);
    for _ in 0..1000 {
        let (a, b) = (uniform_sphere(rng.vec2()), uniform_sphere(rng.vec2()));
        let (ab, ba) = (m.eval(sh, a, b), m.eval(sh, b, a));
        let scale = ab.abs().max(ba.abs()).max_element();
        assert!((ab - ba).abs().max_element() <= 1e-5 * scale + 1e-7, "f(a, b) = {ab}, f(b, a) = {ba}");
    }
}

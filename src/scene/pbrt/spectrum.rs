//! pbrt's spectra reduced to the linear sRGB this renderer works in.
//! "rgb" values are taken as they are: pbrt-v4 multiplies an
//! illuminant's rgb by its colour space's illuminant and divides by that
//! illuminant's luminance, which gives back the rgb as linear sRGB
//! radiance. A blackbody is normalised to luminance 1 (what pbrt-v4's
//! lights do before their `scale`). Sampled spectra are integrated
//! against the CIE 1931 colour-matching functions, here the multi-lobe
//! Gaussian fits of Wyman, Sloan and Shirley (2013), accurate to about 1 %
//! of their peaks; reflectances are white-balanced from the equal-energy
//! white to D65 so a flat spectrum stays grey.

use glam::DVec3;

/// A spectrum as a pbrt file gives it.
#[derive(Debug, Clone, PartialEq)]
pub enum Spectrum {
    /// Linear sRGB.
    Rgb(DVec3),
    /// A blackbody of this temperature (kelvin).
    Blackbody(f64),
    /// The same value at every wavelength.
    Constant(f64),
    /// A spectrum pbrt knows by name ("metal-Au-eta", "glass-BK7", ...).
    Named(String),
    /// (wavelength in nm, value) pairs, linear between them.
    Samples(Vec<(f64, f64)>),
    /// A texture's name (resolved by the converter).
    Texture(String),
}

/// What a spectrum describes, which decides how samples become RGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Light emitted (no white balance: as pbrt's CIE 1931 sensor sees it).
    Illuminant,
    /// A reflectance or other unitless ratio (white-balanced to D65).
    Unbounded,
}

/// One lobe of the fitted matching functions: a Gaussian with different
/// widths left and right of its centre.
fn lobe(l: f64, mu: f64, left: f64, right: f64) -> f64 {
    let s = if l < mu { left } else { right };
    (-0.5 * ((l - mu) / s).powi(2)).exp()
}

/// The CIE 1931 2-degree colour-matching functions at `l` nm (fitted).
#[must_use]
pub fn cie_xyz(l: f64) -> DVec3 {
    DVec3::new(
        1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7) - 0.065 * lobe(l, 501.1, 20.4, 26.2),
        0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1),
        1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8),
    )
}

/// CIE XYZ to linear sRGB (D65 white).
#[must_use]
pub fn xyz_to_srgb(c: DVec3) -> DVec3 {
    DVec3::new(
        3.240_454_2 * c.x - 1.537_138_5 * c.y - 0.498_531_4 * c.z,
        -0.969_266_0 * c.x + 1.876_010_8 * c.y + 0.041_556_0 * c.z,
        0.055_643_4 * c.x - 0.204_025_9 * c.y + 1.057_225_2 * c.z,
    )
}

/// XYZ of `f` over 360 to 830 nm (1 nm steps), over the integral of y-bar
/// (so a spectrum of 1 has Y = 1).
fn integrate(f: impl Fn(f64) -> f64) -> DVec3 {
    let (mut xyz, mut y) = (DVec3::ZERO, 0.0);
    for l in 360..=830 {
        let l = f64::from(l);
        let cmf = cie_xyz(l);
        xyz += cmf * f(l);
        y += cmf.y;
    }
    xyz / y
}

/// Planck's law at `l` nm and `t` K (unnormalised).
fn planck(l: f64, t: f64) -> f64 {
    let (c, h, kb) = (299_792_458.0, 6.626_070_15e-34, 1.380_649e-23);
    let m = l * 1e-9;
    2.0 * h * c * c / (m.powi(5) * ((h * c / (m * kb * t)).exp() - 1.0))
}

/// Linear sRGB of a blackbody at `t` K, of luminance 1.
#[must_use]
pub fn blackbody_rgb(t: f64) -> DVec3 {
    let xyz = integrate(|l| planck(l, t));
    // Below about 1900 K the colour lies outside sRGB: its negative blue
    // is clipped.
    xyz_to_srgb(xyz / xyz.y).max(DVec3::ZERO)
}

/// A sampled spectrum's value at `l` nm: linear between samples, zero
/// outside them.
#[must_use]
pub fn sample_at(samples: &[(f64, f64)], l: f64) -> f64 {
    let k = samples.partition_point(|s| s.0 <= l);
    if k == 0 || k == samples.len() {
        return if samples.last().is_some_and(|s| s.0 == l) { samples[samples.len() - 1].1 } else { 0.0 };
    }
    let ((l0, v0), (l1, v1)) = (samples[k - 1], samples[k]);
    v0 + (v1 - v0) * (l - l0) / (l1 - l0)
}

/// Linear sRGB of a sampled spectrum (linear between samples, zero
/// outside them).
#[must_use]
pub fn samples_rgb(samples: &[(f64, f64)], kind: Kind) -> DVec3 {
    let mut xyz = integrate(|l| sample_at(samples, l));
    if kind == Kind::Unbounded {
        // From the equal-energy white (1, 1, 1) to D65's.
        xyz *= DVec3::new(0.950_47, 1.0, 1.088_83);
    }
    xyz_to_srgb(xyz).max(DVec3::ZERO)
}

/// The index of refraction at 550 nm of a glass pbrt names (its F5,
/// F10 and F11 are Schott's SF5, SF10 and SF11).
#[must_use]
pub fn named_ior(name: &str) -> Option<f64> {
    Some(match name {
        "glass-BK7" => 1.5185,
        "glass-BAF10" => 1.6731,
        "glass-FK51A" => 1.4878,
        "glass-LASF9" => 1.8558,
        "glass-F5" => 1.6771,
        "glass-F10" => 1.7336,
        "glass-F11" => 1.7911,
        _ => return None,
    })
}

/// Linear sRGB reflectance at normal incidence of a metal pbrt names by
/// its "metal-X-eta" and "metal-X-k" spectra: F0 = ((n - 1)^2 + k^2) /
/// ((n + 1)^2 + k^2) per wavelength from pbrt's tables, integrated under
/// D65 (these agree with the usual published values).
#[must_use]
pub fn metal_f0(metal: &str) -> Option<DVec3> {
    Some(match metal {
        "Cu" => DVec3::new(0.955, 0.638, 0.538),
        "Au" => DVec3::new(1.0, 0.782, 0.343),
        "Ag" => DVec3::new(0.972, 0.960, 0.915),
        "Al" => DVec3::new(0.913, 0.922, 0.924),
        _ => return None,
    })
}

/// The complex index of a metal pbrt names, reduced to linear sRGB's
/// three bands (the values renderers commonly tabulate for the R, G and
/// B primaries; their normal-incidence reflectance agrees with
/// [`metal_f0`] to a few hundredths).
#[must_use]
pub fn metal_index(metal: &str) -> Option<(DVec3, DVec3)> {
    Some(match metal {
        "Cu" => (DVec3::new(0.200, 0.924, 1.102), DVec3::new(3.912, 2.452, 2.142)),
        "Au" => (DVec3::new(0.143, 0.374, 1.442), DVec3::new(3.983, 2.385, 1.603)),
        "Ag" => (DVec3::new(0.155, 0.117, 0.138), DVec3::new(4.828, 3.122, 2.147)),
        "Al" => (DVec3::new(1.657, 0.880, 0.521), DVec3::new(9.224, 6.270, 4.837)),
        _ => return None,
    })
}

/// F0 of a conductor of index `eta` and extinction `k`.
#[must_use]
pub fn conductor_f0(eta: f64, k: f64) -> f64 {
    ((eta - 1.0).powi(2) + k * k) / ((eta + 1.0).powi(2) + k * k)
}

/// Linear sRGB F0 of a conductor whose `eta` and `k` are sampled spectra
/// (each held at its end value past its range): F0 per wavelength, taken
/// to RGB as a reflectance.
#[must_use]
pub fn sampled_conductor_f0(eta: &[(f64, f64)], k: &[(f64, f64)]) -> DVec3 {
    sampled_conductor_reflectance(eta, k, 1.0)
}

/// Linear sRGB reflectance at incidence cosine `cos` of a conductor whose
/// `eta` and `k` are sampled spectra, per wavelength, then as a
/// reflectance spectrum to RGB.
#[must_use]
pub fn sampled_conductor_reflectance(eta: &[(f64, f64)], k: &[(f64, f64)], cos: f32) -> DVec3 {
    let held = |s: &[(f64, f64)], l: f64| match (s.first(), s.last()) {
        (Some(a), _) if l <= a.0 => a.1,
        (_, Some(b)) if l >= b.0 => b.1,
        _ => sample_at(s, l),
    };
    let f: Vec<(f64, f64)> = (360..=830)
        .step_by(5)
        .map(|l| {
            let l = f64::from(l);
            (l, f64::from(crate::material::fresnel::conductor(cos, held(eta, l) as f32, held(k, l) as f32)))
        })
        .collect();
    samples_rgb(&f, Kind::Unbounded)
}

/// An RGB complex index (eta, k) per channel that reflects `f0` at
/// normal incidence and `edge` at incidence cosine 0.2, within the
/// family of Gulbrandsen's mapping (the edge held to what the family
/// reaches).
#[must_use]
pub fn index_fitting(f0: DVec3, edge: DVec3) -> (DVec3, DVec3) {
    let fit = |r: f64, q: f64| {
        let at = |g: f64| {
            let (n, k) = crate::material::index_from_reflectance(r as f32, g as f32);
            (n, k, f64::from(crate::material::fresnel::conductor(0.2, n, k)))
        };
        // The reflectance at cos 0.2 rises with the edge tint g.
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if at(mid).2 < q { lo = mid } else { hi = mid }
        }
        let (n, k, _) = at(0.5 * (lo + hi));
        (f64::from(n), f64::from(k))
    };
    let (x, y, z) = (fit(f0.x, edge.x), fit(f0.y, edge.y), fit(f0.z, edge.z));
    (DVec3::new(x.0, y.0, z.0), DVec3::new(x.1, y.1, z.1))
}

/// The (wavelength, value) pairs of a spectrum file as pbrt reads them:
/// numbers separated by white space, `#` comments to the end of a line,
/// wavelengths increasing.
///
/// # Errors
/// A word that is not a number, an odd count, or wavelengths out of order.
pub fn parse_spd(text: &str) -> Result<Vec<(f64, f64)>, String> {
    let mut values = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        for word in line.split_whitespace() {
            let v: f64 = word.parse().map_err(|_| format!("line {}: \"{word}\" is not a number", n + 1))?;
            if !v.is_finite() {
                return Err(format!("line {}: \"{word}\" is not finite", n + 1));
            }
            values.push(v);
        }
    }
    if values.len() < 2 || values.len() % 2 != 0 {
        return Err(format!("{} numbers are not wavelength-value pairs", values.len()));
    }
    let pairs: Vec<(f64, f64)> = values.chunks_exact(2).map(|c| (c[0], c[1])).collect();
    if pairs.windows(2).any(|w| w[1].0 <= w[0].0) {
        return Err("the wavelengths do not increase".into());
    }
    Ok(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matching_functions_and_white() {
        // The fits peak where the tables do: y-bar 1.0 at 555 nm, x-bar
        // 1.06 at 600 nm, z-bar 1.78 at 445 nm (within 3 %).
        assert!((cie_xyz(555.0).y - 1.0).abs() < 0.03);
        assert!((cie_xyz(600.0).x - 1.0622).abs() < 0.03);
        assert!((cie_xyz(445.0).z - 1.7826).abs() < 0.05);
        // A flat reflectance stays grey; a flat illuminant is the
        // equal-energy white, a little pink in sRGB.
        let grey = samples_rgb(&[(360.0, 0.5), (830.0, 0.5)], Kind::Unbounded);
        assert!((grey - DVec3::splat(0.5)).abs().max_element() < 0.01, "{grey}");
        let e = samples_rgb(&[(360.0, 1.0), (830.0, 1.0)], Kind::Illuminant);
        assert!(e.x > e.z && (e.y - 1.0).abs() < 0.1, "{e}");
    }

    #[test]
    fn spectrum_files_and_sampled_conductors() {
        let pairs = parse_spd("# gold\n400 1.5  # nm, eta\n500 0.9\n\n600 0.25 700 0.16\n").unwrap();
        assert_eq!(pairs, vec![(400.0, 1.5), (500.0, 0.9), (600.0, 0.25), (700.0, 0.16)]);
        assert!(parse_spd("400 1 500").is_err());
        assert!(parse_spd("500 1 400 2").is_err());
        assert!(parse_spd("400 x").is_err());
        // A flat conductor's F0 is the closed form, grey.
        let f0 = sampled_conductor_f0(&[(300.0, 0.2), (900.0, 0.2)], &[(300.0, 3.0), (900.0, 3.0)]);
        let want = conductor_f0(0.2, 3.0);
        assert!((f0 - DVec3::splat(want)).abs().max_element() < 0.01 * want, "{f0} {want}");
        // Gold-like: low eta and rising k toward the red reflect red more
        // than blue.
        let au = sampled_conductor_f0(&[(400.0, 1.5), (550.0, 0.4), (700.0, 0.16)], &[(400.0, 1.9), (700.0, 4.0)]);
        assert!(au.x > au.y && au.y > au.z, "{au}");
    }

    #[test]
    fn metal_indices_agree_with_their_reflectances() {
        for metal in ["Cu", "Au", "Ag", "Al"] {
            let (eta, k) = metal_index(metal).unwrap();
            let f0 = DVec3::new(conductor_f0(eta.x, k.x), conductor_f0(eta.y, k.y), conductor_f0(eta.z, k.z));
            let table = metal_f0(metal).unwrap();
            assert!((f0 - table).abs().max_element() < 0.04, "{metal}: {f0} vs {table}");
        }
        // A fitted index reproduces both reflectances it was fitted to.
        let eta = [(400.0, 1.5), (550.0, 0.4), (700.0, 0.16)];
        let k = [(400.0, 1.9), (700.0, 4.0)];
        let (f0, edge) = (sampled_conductor_f0(&eta, &k), sampled_conductor_reflectance(&eta, &k, 0.2));
        let (n, kk) = index_fitting(f0, edge);
        for c in 0..3 {
            let at = |cos| f64::from(crate::material::fresnel::conductor(cos, n[c] as f32, kk[c] as f32));
            assert!((at(1.0) - f0[c]).abs() < 1e-3 && (at(0.2) - edge[c]).abs() < 0.01, "{c}: {n} {kk}");
        }
    }

    #[test]
    fn blackbodies_run_from_red_to_blue() {
        let (warm, d65, cold) = (blackbody_rgb(2700.0), blackbody_rgb(6504.0), blackbody_rgb(12000.0));
        assert!(warm.x > warm.y && warm.y > warm.z, "{warm}");
        assert!(cold.z > cold.x, "{cold}");
        // Near 6500 K a blackbody is close to D65's white.
        assert!((d65 / d65.y - DVec3::ONE).abs().max_element() < 0.1, "{d65}");
        // Luminance 1 (Y's row of the inverse matrix).
        let y = 0.2126 * d65.x + 0.7152 * d65.y + 0.0722 * d65.z;
        assert!((y - 1.0).abs() < 0.01, "{y}");
    }
}

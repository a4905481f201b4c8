//! Fresnel reflectance of smooth dielectric and conductor interfaces
//! (exact, unpolarised) and Snell refraction.

use crate::math::Vec3;

/// Fraction of unpolarised light reflected at an interface from index
/// `eta_i` into index `eta_t`, for incidence cosine `cos_i` (>= 0). Returns
/// 1 under total internal reflection.
#[must_use]
pub fn dielectric(cos_i: f32, eta_i: f32, eta_t: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin_t = eta_i / eta_t * (1.0 - cos_i * cos_i).max(0.0).sqrt();
    if sin_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin_t * sin_t).max(0.0).sqrt();
    let rs = (eta_i * cos_i - eta_t * cos_t) / (eta_i * cos_i + eta_t * cos_t);
    let rp = (eta_t * cos_i - eta_i * cos_t) / (eta_t * cos_i + eta_i * cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// Schlick's approximation of [`dielectric`] (as smallpt uses it):
/// R0 + (1 - R0) (1 - cos)^5 with R0 = ((eta_t - eta_i) / (eta_t + eta_i))^2
/// and cos the angle's cosine on the side of the lower index (the
/// refracted cosine when leaving the denser side); 1 under total internal
/// reflection.
#[must_use]
pub fn schlick(cos_i: f32, eta_i: f32, eta_t: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let cos = if eta_i <= eta_t {
        cos_i
    } else {
        let sin_t = eta_i / eta_t * (1.0 - cos_i * cos_i).max(0.0).sqrt();
        if sin_t >= 1.0 {
            return 1.0;
        }
        (1.0 - sin_t * sin_t).max(0.0).sqrt()
    };
    let r0 = ((eta_t - eta_i) / (eta_t + eta_i)).powi(2);
    r0 + (1.0 - r0) * (1.0 - cos).powi(5)
}

/// Fraction of unpolarised light a conductor of complex index eta + i k
/// reflects from a medium of index 1 at incidence cosine `cos_i`: the
/// exact Fresnel equations (at k = 0 they are [`dielectric`]'s).
#[must_use]
pub fn conductor(cos_i: f32, eta: f32, k: f32) -> f32 {
    let c = f64::from(cos_i.clamp(0.0, 1.0));
    if c == 0.0 {
        return 1.0;
    }
    let (eta, k) = (f64::from(eta), f64::from(k));
    let (c2, s2) = (c * c, 1.0 - c * c);
    let t0 = eta * eta - k * k - s2;
    let a2b2 = (t0 * t0 + 4.0 * eta * eta * k * k).sqrt();
    let a = (0.5 * (a2b2 + t0)).max(0.0).sqrt();
    let rs = (a2b2 + c2 - 2.0 * a * c) / (a2b2 + c2 + 2.0 * a * c);
    let t1 = c2 * a2b2 + s2 * s2;
    let t2 = 2.0 * a * c * s2;
    let rp = rs * (t1 - t2) / (t1 + t2);
    (0.5 * (rs + rp)) as f32
}

/// Direction refracted from `wo` (pointing away from the surface, on the side
/// of unit normal `n`) with relative index `eta = eta_i / eta_t`; `None` under
/// total internal reflection.
#[must_use]
pub fn refract(wo: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = wo.dot(n);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((-wo * eta + n * (eta * cos_i - cos_t)).normalize())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conductors_meet_their_closed_forms() {
        // Normal incidence: ((eta - 1)^2 + k^2) / ((eta + 1)^2 + k^2);
        // grazing: 1; no extinction: the dielectric's reflectance.
        let (eta, k) = (0.2f32, 3.9f32);
        let f0 = ((eta - 1.0).powi(2) + k * k) / ((eta + 1.0).powi(2) + k * k);
        assert!((conductor(1.0, eta, k) - f0).abs() < 1e-6);
        assert!((conductor(0.0, eta, k) - 1.0).abs() < 1e-6);
        for c in [0.1f32, 0.4, 0.7, 1.0] {
            assert!((conductor(c, 1.5, 0.0) - dielectric(c, 1.0, 1.5)).abs() < 1e-5, "{c}");
        }
        // Metals dip a little below F0 before rising to 1 at grazing.
        assert!(conductor(0.2, eta, k) > f0 * 0.9 && conductor(0.05, eta, k) > conductor(0.5, eta, k));
    }

    #[test]
    fn schlick_meets_the_exact_reflectance_at_its_ends() {
        for (i, t) in [(1.0, 1.5), (1.5, 1.0)] {
            assert!((schlick(1.0, i, t) - dielectric(1.0, i, t)).abs() < 1e-6);
        }
        assert!((schlick(0.0, 1.0, 1.5) - 1.0).abs() < 1e-6);
        // Past the critical angle inside glass: total internal reflection.
        assert_eq!(schlick(0.5, 1.5, 1.0), 1.0);
        // In between it stays within a few hundredths of the exact value.
        for k in 1..20 {
            let c = k as f32 / 20.0;
            assert!((schlick(c, 1.0, 1.5) - dielectric(c, 1.0, 1.5)).abs() < 0.05, "cos {c}");
        }
    }

    #[test]
    fn normal_incidence_and_limits() {
        // ((n - 1) / (n + 1))^2 = 0.04 for glass at normal incidence.
        assert!((dielectric(1.0, 1.0, 1.5) - 0.04).abs() < 1e-6);
        assert!((dielectric(1.0, 1.5, 1.0) - 0.04).abs() < 1e-6);
        assert!((dielectric(0.0, 1.0, 1.5) - 1.0).abs() < 1e-6, "grazing reflects all");
        assert_eq!(dielectric(0.5, 1.5, 1.0), 1.0, "beyond the critical angle (41.8 deg)");
        assert!(dielectric(0.8, 1.0, 1.0).abs() < 1e-7, "index-matched interface is invisible");
        // Brewster's angle: the p-polarised part vanishes, so R = rs^2 / 2.
        let theta_b = 1.5f32.atan();
        let (ci, ct) = (theta_b.cos(), (std::f32::consts::FRAC_PI_2 - theta_b).cos());
        let rs = (ci - 1.5 * ct) / (ci + 1.5 * ct);
        assert!((dielectric(ci, 1.0, 1.5) - 0.5 * rs * rs).abs() < 1e-6);
    }

    #[test]
    fn refraction_obeys_snell() {
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let wt = refract(wo, Vec3::Z, 1.0 / 1.5).unwrap();
        let sin_i = 0.6;
        let sin_t = (1.0 - wt.z * wt.z).sqrt();
        assert!((sin_i - 1.5 * sin_t).abs() < 1e-5 && wt.z < 0.0 && wt.x < 0.0);
        assert!(
            refract(Vec3::new(0.8, 0.0, 0.6), Vec3::Z, 1.5).is_none(),
            "total internal reflection past 41.8 degrees"
        );
    }
}

//! A perfect mirror: a single delta lobe in the reflected direction, scaled
//! by the reflectance.

use super::{BsdfSample, Lobe, Shading};
use crate::color::Rgb;
use crate::math::{Vec3, reflect};

/// A perfect specular reflector.
#[derive(Debug, Clone)]
pub struct Mirror {
    /// Reflectance in [0, 1] per channel.
    pub reflectance: Rgb,
}

impl Mirror {
    pub(super) fn sample(&self, sh: &Shading, wo: Vec3) -> BsdfSample {
        BsdfSample {
            wi: reflect(wo, sh.facing(wo)),
            weight: self.reflectance,
            pdf: 1.0,
            lobe: Lobe::SPECULAR_REFLECTION,
            radiance_scale: 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflects_about_the_normal() {
        let m = Mirror { reflectance: Rgb::splat(0.9) };
        let sh = Shading { n: Vec3::Z, ng: Vec3::Z };
        let s = m.sample(&sh, Vec3::new(0.6, 0.0, 0.8));
        assert!((s.wi - Vec3::new(-0.6, 0.0, 0.8)).length() < 1e-6);
        assert!(s.lobe.is_specular() && s.weight == Rgb::splat(0.9));
    }
}

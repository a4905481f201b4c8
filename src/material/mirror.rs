//! A perfect mirror: a single delta lobe in the reflected direction, scaled
//! by the reflectance.

use super::{BsdfSample, Shading};
use crate::color::Rgb;
use crate::math::Vec3;

/// A perfect specular reflector.
#[derive(Debug, Clone)]
pub struct Mirror {
    /// Reflectance in [0, 1] per channel.
    pub reflectance: Rgb,
}

impl Mirror {
    pub(super) fn sample(&self, sh: &Shading, wo: Vec3) -> BsdfSample {
        BsdfSample::mirror(wo, sh.facing(wo), self.reflectance, 1.0)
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

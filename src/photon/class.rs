//! How photon mapping treats a surface, decided once from the material's
//! lobe flags and roughness: the photon pass stores photons where the
//! gather pass estimates radiance from them, and the gather pass (camera
//! paths and final-gather rays alike) traces through the rest. Every
//! "which path class is this" question of the photon integrator goes
//! through [`surface_class`].

use crate::material::{Lobe, Material};

/// A surface's role in photon mapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceClass {
    /// Every lobe a delta (mirror, smooth glass): traced, never stored on;
    /// emission seen through it has full weight.
    Delta,
    /// A glossy lobe too narrow for the maps' gather disc (see
    /// [`crate::material::SHARP_ROUGHNESS`]): traced like a mirror, with a
    /// shadow ray for direct light; never stored on.
    SharpGlossy,
    /// Translucent (the dipole): photons are stored where they enter, the
    /// Fresnel reflection is traced as a delta, and the diffusion out of it
    /// is added by the translucency hierarchy.
    Translucent,
    /// Diffuse or rough glossy: photons are stored, and radiance is
    /// estimated from them.
    Estimated,
}

impl SurfaceClass {
    /// Whether the photon pass stores photons arriving here.
    #[must_use]
    pub fn stores_photons(self) -> bool {
        matches!(self, SurfaceClass::Estimated | SurfaceClass::Translucent)
    }

    /// Whether a path traced through here samples direct light by shadow
    /// rays (a lobe with a density, not estimated from the maps).
    #[must_use]
    pub fn samples_lights(self) -> bool {
        self == SurfaceClass::SharpGlossy
    }
}

/// The class of `material` (see [`SurfaceClass`]).
#[must_use]
pub fn surface_class(material: &Material) -> SurfaceClass {
    let lobes = material.lobes();
    if material.subsurface().is_some() {
        SurfaceClass::Translucent
    } else if lobes.is_specular() && !lobes.contains(Lobe::DIFFUSE) && !lobes.contains(Lobe::GLOSSY) {
        SurfaceClass::Delta
    } else if material.is_sharp() {
        SurfaceClass::SharpGlossy
    } else {
        SurfaceClass::Estimated
    }
}

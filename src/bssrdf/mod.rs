//! Subsurface scattering by Jensen and Buhler's two-pass hierarchy (2002)
//! over the dipole BSSRDF of [`crate::material::dipole`]: sample points
//! spread over translucent surfaces ([`points`]), their irradiance
//! ([`irradiance`]), the octree that sums their contributions ([`octree`]),
//! and the per-scene whole with the radiance it gives ([`translucency`]).
//! It reads the global photon map, so it sits above the photon layer.

pub mod irradiance;
pub mod octree;
pub mod points;
pub mod translucency;

pub use translucency::Translucency;

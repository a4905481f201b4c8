//! Subsurface scattering: the dipole BSSRDF of Jensen et al. 2001
//! ([`dipole`]) evaluated by Jensen and Buhler's two-pass hierarchy
//! ([`irradiance`]: irradiance sample points on translucent surfaces and
//! the octree that sums their contributions).

pub mod dipole;
pub mod irradiance;

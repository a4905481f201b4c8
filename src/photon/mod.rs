//! Photon mapping: the compact photon record ([`record`]), the photon map
//! with its kd-tree and radiance estimate ([`map`]), precomputed irradiance
//! for final gathering ([`irradiance`]), projection maps that
//! aim caustic photons at specular objects ([`projection`]), how each
//! surface takes part ([`class`]), and the photon pass that fills the maps
//! ([`trace`]).

pub mod class;
pub mod irradiance;
pub mod map;
pub mod projection;
pub mod record;
pub mod trace;
pub mod volume;

pub use class::{SurfaceClass, surface_class};
pub use map::{EstimateParams, Neighbor, Neighbors, PhotonMap};
pub use record::{Photon, PhotonData};
pub use trace::{PhotonMaps, PhotonPassOptions, photon_pass, progressive_pass};
pub use volume::BeamRadii;

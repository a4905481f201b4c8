//! photon-render: a physically based renderer built around photon mapping.
//!
//! Data flows one way: a scene file is parsed and validated into a
//! [`scene::Scene`] (shapes and BVH, materials, lights, camera) and the
//! [`settings::Settings`] of its integrator; [`render::render`] runs the
//! integrator in passes into a [`film::Film`], which resolves to a
//! [`raster::Image`] written as PNG or EXR. The path tracer in
//! [`integrator::path`] is the unbiased reference. docs/architecture.md
//! draws the layers and which module may import which.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod accel;
pub mod bssrdf;
pub mod camera;
pub mod color;
pub mod environment;
pub mod error;
pub mod film;
pub mod imagefile;
pub mod integrator;
pub mod light;
pub mod lightpath;
pub mod material;
pub mod math;
pub mod medium;
pub mod metrics;
pub mod photon;
pub mod pixel_filter;
pub mod plot;
pub mod radiosity;
pub mod raster;
pub mod render;
pub mod report;
pub mod sampler;
pub mod sampling;
pub mod scene;
pub mod sequence;
pub mod settings;
pub mod shape;
pub mod sheet;
pub mod texture;

pub use error::{Error, Result};

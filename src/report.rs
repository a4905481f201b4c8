//! The `--report FILE.json` document: one entry per rendered image with its
//! settings, timings and counters, so runs can be compared and reproduced.

use serde::Serialize;

/// The whole report.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Report {
    /// One entry per image.
    pub images: Vec<ImageReport>,
}

/// One rendered image.
#[derive(Debug, Clone, Serialize)]
pub struct ImageReport {
    /// Scene file.
    pub scene: String,
    /// Integrator name.
    pub integrator: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Passes rendered (one sample per pixel each): `spp`, or fewer after
    /// `--time-limit`, or those of `--pass-range`.
    pub passes: u32,
    /// Seed.
    pub seed: u64,
    /// Worker threads.
    pub threads: usize,
    /// Files written.
    pub outputs: Vec<String>,
    /// Wall-clock seconds per phase.
    pub seconds: Seconds,
    /// Rays traced.
    pub rays: Rays,
    /// Samples dropped for being NaN or infinite.
    pub dropped_samples: u64,
    /// Photon maps.
    pub photons: PhotonMaps,
    /// Subsurface sample points (zero without translucent materials).
    pub subsurface: SubsurfaceReport,
    /// The radiosity solve (zeros for other integrators).
    pub radiosity: RadiosityReport,
}

/// What a radiosity solve did.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RadiosityReport {
    /// Faces (two per patch, one per side).
    pub faces: u64,
    /// Faces shot.
    pub shots: u64,
    /// Shadow rays cast by the solve.
    pub rays: u64,
    /// Unshot power left, over the power emitted.
    pub unshot_fraction: f64,
    /// Faces refined into elements at shadow boundaries.
    pub refined: u64,
    /// Elements they were cut into.
    pub elements: u64,
    /// Seconds solving (0 for a loaded solution).
    pub seconds: f64,
    /// What the solution leaves out: light that reaches diffuse surfaces
    /// through mirrors or glass (empty when the scene has neither).
    pub missing: String,
}

/// The Jensen–Buhler sample points of every translucent material.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct SubsurfaceReport {
    /// Sample points.
    pub points: u64,
    /// Octree nodes.
    pub nodes: u64,
    /// Seconds to spread the points, compute their irradiance and build
    /// the octrees (part of the photon pass).
    pub seconds: f64,
}

/// Wall-clock seconds.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct Seconds {
    /// Loading and building the scene.
    pub load: f64,
    /// The photon pass (0 for the path tracer).
    pub photon_pass: f64,
    /// The camera pass.
    pub render: f64,
    /// Everything, writing included.
    pub total: f64,
}

/// Ray counts.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct Rays {
    /// Primary rays.
    pub camera: u64,
    /// All rays.
    pub total: u64,
}

/// The three photon maps.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct PhotonMaps {
    /// Global map.
    pub global: MapReport,
    /// Caustic map.
    pub caustic: MapReport,
    /// Volume map (multiple scattering in media).
    pub volume: MapReport,
    /// Volume caustic map (L S+ V), filled by the same photons as the
    /// volume map (its `emitted` is theirs).
    pub volume_caustic: MapReport,
}

/// One photon map.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct MapReport {
    /// Photons emitted.
    pub emitted: u64,
    /// Photons stored.
    pub stored: u64,
    /// Bytes of records plus tree.
    pub bytes: u64,
    /// Seconds to build the tree.
    pub build_seconds: f64,
}

//! The JSON report's entry for one image (`--report`): settings, timings,
//! counters and what the integrator prepared.

use photon_render::integrator::Integrator;
use photon_render::photon::PhotonMap;
use photon_render::photon::volume::VolumeMap;
use photon_render::render::Rendered;
use photon_render::report::{ImageReport, MapReport, PhotonMaps, RadiosityReport, Rays, Seconds, SubsurfaceReport};
use photon_render::scene::Scene;
use std::path::{Path, PathBuf};

/// What one image's report entry is made of besides the render.
pub struct ImageFacts<'a> {
    /// The scene file.
    pub scene_file: &'a Path,
    /// Worker threads.
    pub threads: usize,
    /// Where it was written.
    pub outputs: &'a [PathBuf],
    /// Seconds loading the scene (counted with the first image).
    pub load_seconds: f64,
    /// Seconds for the whole image.
    pub total_seconds: f64,
}

/// The report entry of `rendered`, made by `integrator` from `scene`.
pub fn image_report(scene: &Scene, integrator: &Integrator, rendered: &Rendered, facts: &ImageFacts) -> ImageReport {
    let settings = integrator.settings();
    let (photons, subsurface) = match integrator {
        Integrator::Photon(p) => (
            PhotonMaps {
                global: map_report(&p.data.maps.global),
                caustic: map_report(&p.data.maps.caustic),
                volume: volume_report(&p.data.maps.volume),
                volume_caustic: volume_report(&p.data.maps.volume_caustic),
            },
            SubsurfaceReport {
                points: p.data.translucency.trees.iter().map(|t| t.points().len() as u64).sum(),
                nodes: p.data.translucency.trees.iter().map(|t| t.node_count() as u64).sum(),
                seconds: p.data.translucency.seconds,
            },
        ),
        Integrator::Path(_)
        | Integrator::Sppm(_)
        | Integrator::Light(_)
        | Integrator::Bdpt(_)
        | Integrator::Radiosity(_) => (PhotonMaps::default(), SubsurfaceReport::default()),
    };
    ImageReport {
        scene: facts.scene_file.display().to_string(),
        integrator: settings.integrator.name().into(),
        width: scene.image.width,
        height: scene.image.height,
        spp: settings.sampling.spp,
        passes: rendered.passes,
        seed: settings.sampling.seed,
        threads: facts.threads,
        outputs: facts.outputs.iter().map(|p| p.display().to_string()).collect(),
        seconds: Seconds {
            load: facts.load_seconds,
            photon_pass: rendered.prepare_seconds,
            render: rendered.render_seconds,
            total: facts.load_seconds + facts.total_seconds,
        },
        rays: Rays { camera: rendered.stats.rays.camera, total: rendered.stats.rays.total },
        dropped_samples: rendered.stats.dropped_samples,
        photons,
        subsurface,
        radiosity: radiosity_report(scene, integrator),
    }
}

/// The radiosity solve's figures, and what its solution leaves out.
fn radiosity_report(scene: &Scene, integrator: &Integrator) -> RadiosityReport {
    let Integrator::Radiosity(r) = integrator else { return RadiosityReport::default() };
    let Some(s) = &r.solution else { return RadiosityReport::default() };
    RadiosityReport {
        faces: s.patches.faces.len() as u64,
        shots: s.stats.shots,
        rays: s.stats.rays,
        unshot_fraction: s.stats.unshot_fraction,
        refined: s.refinement.faces.len() as u64,
        elements: s.refinement.values.len() as u64,
        seconds: s.stats.seconds,
        missing: radiosity_missing(scene).unwrap_or_default(),
    }
}

/// What a radiosity solution of `scene` leaves out, if anything: light
/// through its mirrors and glass.
pub fn radiosity_missing(scene: &Scene) -> Option<String> {
    let delta = |s: &photon_render::scene::Shape| scene.materials[s.material as usize].is_delta();
    scene.shapes.iter().any(delta).then(|| {
        "light that reaches diffuse surfaces through mirrors or glass (caustics): the solution shoots diffuse to \
         diffuse only"
            .to_string()
    })
}

fn map_report(map: &PhotonMap) -> MapReport {
    MapReport { emitted: map.emitted, stored: map.len() as u64, bytes: map.bytes(), build_seconds: map.build_seconds }
}

fn volume_report(map: &VolumeMap) -> MapReport {
    MapReport { emitted: map.emitted, stored: map.len() as u64, bytes: map.bytes(), build_seconds: map.build_seconds }
}

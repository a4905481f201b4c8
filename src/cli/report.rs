//! The JSON report's entry for one image (`--report`): settings, timings,
//! counters and what the integrator prepared.

use photon_render::integrator::Integrator;
use photon_render::photon::PhotonMap;
use photon_render::photon::volume::VolumeMap;
use photon_render::render::Rendered;
use photon_render::report::{ImageReport, MapReport, PhotonMaps, Rays, Seconds, SubsurfaceReport};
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
        Integrator::Path(_) | Integrator::Sppm(_) | Integrator::Light(_) | Integrator::Bdpt(_) => {
            (PhotonMaps::default(), SubsurfaceReport::default())
        }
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
    }
}

fn map_report(map: &PhotonMap) -> MapReport {
    MapReport { emitted: map.emitted, stored: map.len() as u64, bytes: map.bytes(), build_seconds: map.build_seconds }
}

fn volume_report(map: &VolumeMap) -> MapReport {
    MapReport { emitted: map.emitted, stored: map.len() as u64, bytes: map.bytes(), build_seconds: map.build_seconds }
}

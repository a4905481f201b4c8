//! `photon-render SCENE`: load the scene with the command line's
//! overrides, check every output path before any work, render each image
//! the photon counts ask for (or draw the photons or the cache), write the
//! images, the contact sheets and the JSON report.

use super::args::{Cli, ShownMap};
use super::counts::{ImageRun, PhotonCounts, image_runs, photon_counts};
use super::progress::Bars;
use super::report::{ImageFacts, image_report};
use photon_render::error::{Error, Result};
use photon_render::imagefile::{self, check_writable, write_atomically};
use photon_render::integrator::{Integrator, Progress};
use photon_render::raster::Image;
use photon_render::render::{RenderStats, Rendered, render, show_cache, show_photons};
use photon_render::report::Report;
use photon_render::scene::{self, Overrides, Scene};
use photon_render::settings::{Gather, IntegratorKind, Settings};
use photon_render::sheet::{sheet_size, write_sheet};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Run the render command.
///
/// # Errors
/// A bad flag, scene or output path, or a failure while rendering.
pub fn run(cli: &Cli) -> Result<()> {
    let start = Instant::now();
    let counts = photon_counts(cli)?;
    let scene::Loaded { scene, settings } = load(cli, &counts)?;
    let load_seconds = start.elapsed().as_secs_f64();

    let outputs = if cli.outputs.is_empty() { vec![default_output(&cli.scene)] } else { cli.outputs.clone() };
    let (runs, sheets) = image_runs(&counts, settings.photons.global, settings.photons.caustic, &outputs);
    check_outputs(cli, &scene, &runs, &sheets)?;
    let (pool, threads) = thread_pool(cli)?;

    let mut report = Report::default();
    let mut images = Vec::new();
    for (i, run) in runs.iter().enumerate() {
        let image_start = Instant::now();
        let label = if sheets.is_empty() {
            String::new()
        } else {
            format!(
                "image {}/{} ({} photons)",
                i + 1,
                runs.len(),
                if run.global > 0 { run.global } else { run.caustic }
            )
        };
        let mut run_settings = settings.clone();
        run_settings.photons.global = run.global;
        run_settings.photons.caustic = run.caustic;
        let bars = Bars::new(cli.quiet, &label);
        let (rendered, integrator) = pool.install(|| render_one(cli, &scene, run_settings, &bars))?;
        write_image(cli, &scene, &rendered, &run.outputs)?;
        let facts = ImageFacts {
            scene_file: &cli.scene,
            threads,
            outputs: &run.outputs,
            load_seconds: if i == 0 { load_seconds } else { 0.0 },
            total_seconds: image_start.elapsed().as_secs_f64(),
        };
        report.images.push(image_report(&scene, &integrator, &rendered, &facts));
        images.push((rendered.image, run.label.clone()));
    }
    for sheet in &sheets {
        let labelled: Vec<(&Image, String)> = images.iter().map(|(f, l)| (f, l.clone())).collect();
        write_sheet(sheet, &labelled, scene.image.exposure)?;
    }
    if let Some(path) = &cli.report {
        let json = serde_json::to_vec_pretty(&report)
            .map_err(|e| Error::Output { path: path.clone(), msg: format!("cannot encode report: {e}") })?;
        write_atomically(path, &json)?;
    }
    Ok(())
}

/// The scene and its settings with the command line's overrides; refuses
/// `--show-cache` without a cache; prints the loader's warnings.
fn load(cli: &Cli, counts: &PhotonCounts) -> Result<scene::Loaded> {
    let overrides = Overrides {
        width: cli.width,
        height: cli.height,
        spp: cli.spp,
        integrator: cli.integrator.clone(),
        seed: cli.seed,
        global_photons: counts.global,
        caustic_photons: counts.caustic,
        k: cli.k,
    };
    let loaded = scene::load(&cli.scene, &overrides)?;
    let (scene, settings) = (&loaded.scene, &loaded.settings);
    if cli.show_cache && !(settings.integrator == IntegratorKind::Photon && settings.photons.uses_irradiance_cache()) {
        return Err(Error::Usage(
            "--show-cache: the scene renders without an irradiance cache (it needs integrator = \"photon\", \
             gather = \"final\" and irradiance_cache = true)"
                .into(),
        ));
    }
    for w in &scene.warnings {
        // Warnings are not notes: --quiet does not silence them.
        eprintln!("photon-render: warning: {w}");
    }
    Ok(loaded)
}

/// Write `rendered` to every output, and note dropped samples.
fn write_image(cli: &Cli, scene: &Scene, rendered: &Rendered, outputs: &[PathBuf]) -> Result<()> {
    for out in outputs {
        imagefile::write(&rendered.image, out, scene.image.exposure)?;
    }
    if rendered.stats.dropped_samples > 0 && !cli.quiet {
        eprintln!("photon-render: note: dropped {} NaN or infinite samples", rendered.stats.dropped_samples);
    }
    Ok(())
}

/// The worker pool of `--threads` (default: every core) and its size.
fn thread_pool(cli: &Cli) -> Result<(rayon::ThreadPool, usize)> {
    let threads = cli
        .threads
        .map_or_else(|| std::thread::available_parallelism().map_or(1, std::num::NonZero::get), |t| t as usize);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Usage(format!("--threads: cannot start {threads} threads: {e}")))?;
    Ok((pool, threads))
}

fn default_output(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().map_or_else(|| "render".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from(format!("{stem}.png"))
}

/// Refuse, before any work, outputs that cannot be written, a sheet too
/// large, and a report path that is not a writable .json.
fn check_outputs(cli: &Cli, scene: &Scene, runs: &[ImageRun], sheets: &[PathBuf]) -> Result<()> {
    for out in runs.iter().flat_map(|r| &r.outputs).chain(sheets) {
        check_writable(out)?;
    }
    if let Some(sheet) = sheets.first() {
        sheet_size(runs.len() as u64, scene.image.width, scene.image.height)
            .map_err(|msg| Error::Output { path: sheet.clone(), msg })?;
    }
    if let Some(path) = &cli.report {
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            return Err(Error::Output { path: path.to_path_buf(), msg: "a report must be a .json file".into() });
        }
        // Same check as for images: the folder must take a new file.
        check_writable(&path.with_extension("png"))?;
    }
    Ok(())
}

/// One image: the render, or the picture of the photons or the cache
/// that `--show-photons` or `--show-cache` asks for (after preparing only
/// what it shows). Returns it with the integrator that made it.
fn render_one(
    cli: &Cli,
    scene: &Scene,
    mut settings: Settings,
    progress: &dyn Progress,
) -> Result<(Rendered, Integrator)> {
    match cli.show_photons {
        Some(ShownMap::Global) => settings.photons.caustic = 0,
        Some(ShownMap::Caustic) => {
            settings.photons.global = 0;
            // The caustic map is built for final gathering only.
            settings.photons.gather = Gather::Final;
        }
        Some(ShownMap::Volume) => {
            settings.photons.global = 0;
            settings.photons.caustic = 0;
        }
        None => {}
    }
    if cli.show_photons.is_some() {
        // Photons are shown for any integrator: the photon pass runs as the
        // photon integrator's.
        settings.integrator = IntegratorKind::Photon;
        settings.photons.irradiance_cache = false;
    }
    let mut integrator = Integrator::new(scene, settings)?;
    if cli.show_photons.is_none() && !cli.show_cache {
        let rendered = render(scene, &mut integrator, progress)?;
        return Ok((rendered, integrator));
    }
    let start = Instant::now();
    let prepare_seconds = integrator.prepare(scene, progress)?;
    let Integrator::Photon(p) = &integrator else {
        return Err(Error::Usage("--show-photons and --show-cache need the photon integrator".into()));
    };
    let image = match (cli.show_photons, &p.cache) {
        (Some(ShownMap::Global), _) => show_photons(scene, &p.data.maps.global.photons())?,
        (Some(ShownMap::Caustic), _) => show_photons(scene, &p.data.maps.caustic.photons())?,
        (Some(ShownMap::Volume), _) => {
            let maps = &p.data.maps;
            show_photons(scene, &[maps.volume.photons(), maps.volume_caustic.photons()].concat())?
        }
        (None, Some(cache)) => show_cache(scene, cache)?,
        (None, None) => return Err(Error::Usage("--show-cache: no irradiance cache was built".into())),
    };
    let film = photon_render::film::Film::new(scene.image.width, scene.image.height)?;
    let rendered = Rendered {
        image,
        film,
        stats: RenderStats::default(),
        prepare_seconds,
        render_seconds: start.elapsed().as_secs_f64() - prepare_seconds,
    };
    Ok((rendered, integrator))
}

//! `photon-render SCENE`: load the scene with the command line's
//! overrides, check every output path before any work, render each image
//! the photon counts ask for (or draw the photons or the cache), write the
//! images, the contact sheets and the JSON report.

use super::args::{Cli, ShownMap};
use super::convergence::ConvergenceLog;
use super::counts::{ImageRun, PhotonCounts, image_runs, photon_counts};
use super::progress::Bars;
use super::report::{ImageFacts, image_report};
use photon_render::error::{Error, Result};
use photon_render::film::Film;
use photon_render::imagefile::{self, check_creatable, check_writable, write_atomically};
use photon_render::integrator::Stage;
use photon_render::integrator::bdpt::strategy_of;
use photon_render::integrator::{Integrator, Progress};
use photon_render::metrics;
use photon_render::raster::Image;
use photon_render::render::part::{PartInfo, parse_pass_set, write_part};
use photon_render::render::{Progressive, RenderStats, Rendered, StrategyFilms, show_cache, show_photons, tile_count};
use photon_render::report::Report;
use photon_render::scene::{self, Overrides, Scene};
use photon_render::settings::{Gather, ImageSettings, IntegratorKind, PassSet, RadiusSchedule, Settings};
use photon_render::sheet::{sheet_size, write_rows, write_sheet};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Run the render command.
///
/// # Errors
/// A bad flag, scene or output path, or a failure while rendering.
pub fn run(cli: &Cli) -> Result<()> {
    let start = Instant::now();
    let counts = photon_counts(cli)?;
    let scene::Loaded { scene, settings, source_hash, default_output: asked } = load(cli, &counts)?;
    let load_seconds = start.elapsed().as_secs_f64();

    let outputs = if cli.outputs.is_empty() {
        vec![asked.unwrap_or_else(|| default_output(&cli.scene))]
    } else {
        cli.outputs.clone()
    };
    let (runs, sheets) = image_runs(&counts, settings.photons.global, settings.photons.caustic, &outputs);
    check_outputs(cli, &scene, &runs, &sheets)?;
    let plan = Plan::of(cli, &settings, &scene.image, &runs)?;
    let caustic_only =
        (counts.caustic.is_some() && counts.global.is_none()) || counts.sequence.as_ref().is_some_and(|s| !s.1);
    if settings.integrator == IntegratorKind::Sppm && caustic_only {
        return Err(Error::Usage(
            "--caustic-photons: sppm traces one photon map per pass; set its photons with --photons".into(),
        ));
    }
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
        if settings.integrator == IntegratorKind::Sppm
            && (counts.global.is_some() || counts.sequence.as_ref().is_some_and(|s| s.1))
        {
            // --photons counts a pass's photons.
            run_settings.sppm.photons_per_pass = run.global;
        }
        let bars = Bars::new(cli.quiet, &label);
        let job = Job { scene: &scene, source_hash, outputs: &run.outputs, plan: &plan };
        let (rendered, integrator) = pool.install(|| render_one(cli, &job, run_settings, &bars))?;
        if plan.part.is_none() {
            write_image(cli, &scene, &rendered, &run.outputs)?;
        }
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
        spp: cli.spp.or(cli.passes),
        integrator: cli.integrator.clone(),
        seed: cli.seed,
        global_photons: counts.global,
        caustic_photons: counts.caustic,
        k: cli.k,
        lenient: cli.lenient,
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
fn render_one(cli: &Cli, job: &Job, mut settings: Settings, progress: &dyn Progress) -> Result<(Rendered, Integrator)> {
    let scene = job.scene;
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
    if let Integrator::Radiosity(r) = &mut integrator {
        r.load_from.clone_from(&cli.load_solution);
        r.show_patches = cli.show_patches;
        if let Some(missing) = super::report::radiosity_missing(scene) {
            eprintln!("photon-render: warning: the radiosity solution leaves out {missing}");
        }
    }
    if cli.show_photons.is_none() && !cli.show_cache {
        let prepare_seconds = integrator.prepare(scene, progress)?;
        if let (Integrator::Radiosity(r), Some(path)) = (&integrator, &cli.save_solution)
            && let Some(solution) = &r.solution
        {
            solution.save(path)?;
        }
        let mut rendered = render_progressively(job, &integrator, progress)?;
        rendered.prepare_seconds = prepare_seconds;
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
        passes: 0,
    };
    Ok((rendered, integrator))
}

/// How the passes of each image are run, from the command line.
struct Plan {
    /// The passes to render: all of them, or those of --pass-range.
    passes: Option<PassSet>,
    /// `Some`: write a part of these passes (--pass-range), not an image.
    part: Option<PassSet>,
    /// Stop after the pass that ends past this many seconds.
    time_limit: Option<f64>,
    /// Write every this many passes.
    write_every: Option<u32>,
    /// The reference image and region of the convergence log.
    reference: Option<(Image, Option<metrics::Region>)>,
    /// Where the strategy images go, and the deepest path they show.
    strategies: Option<(PathBuf, u32)>,
}

impl Plan {
    /// The plan the flags ask for, refused in one line when they cannot
    /// work together.
    fn of(cli: &Cli, settings: &Settings, image_size: &ImageSettings, runs: &[ImageRun]) -> Result<Plan> {
        let part = match &cli.pass_range {
            Some(spec) => {
                let mut set = parse_pass_set(spec).map_err(|e| Error::Usage(format!("--pass-range: {e}")))?;
                match cli.pass_stride {
                    Some(_) if spec.contains(':') => {
                        return Err(Error::Usage(
                            "--pass-range A..B:S and --pass-stride both give a stride: give one".into(),
                        ));
                    }
                    Some(s) => set.stride = s,
                    None => {}
                }
                if runs.len() > 1 || runs[0].outputs.len() != 1 || !is_exr(&runs[0].outputs[0]) {
                    return Err(Error::Usage(
                        "--pass-range writes one part: give one -o FILE.exr and no photon-count sequence".into(),
                    ));
                }
                if cli.show_photons.is_some() || cli.show_cache {
                    return Err(Error::Usage(
                        "--pass-range renders passes: it cannot draw photons or the cache".into(),
                    ));
                }
                if settings.integrator == IntegratorKind::Sppm
                    && settings.sppm.radius_schedule == RadiusSchedule::PerPixel
                {
                    return Err(Error::Usage(
                        "--pass-range: radius_schedule = \"per-pixel\" couples the passes through per-pixel \
                         statistics, so they cannot be rendered apart and merged: use radius_schedule = \"global\""
                            .into(),
                    ));
                }
                Some(set)
            }
            None => None,
        };
        if let Some(t) = cli.time_limit
            && !(t.is_finite() && t > 0.0)
        {
            return Err(Error::Usage(format!("--time-limit: must be a positive number of seconds, not {t}")));
        }
        let reference = match &cli.reference {
            Some(path) => {
                let image = imagefile::read(path)?;
                if (image.width, image.height) != (image_size.width, image_size.height) {
                    return Err(Error::Input {
                        path: path.clone(),
                        msg: format!(
                            "a {} x {} reference for a {} x {} render",
                            image.width, image.height, image_size.width, image_size.height
                        ),
                    });
                }
                let region = super::args::region(cli.region.as_deref())?;
                // The metrics refuse a region outside the image: ask them now, not after a pass.
                metrics::compare(&image, &image, region, metrics::LIGHT_THRESHOLD)?;
                Some((image, region))
            }
            None => None,
        };
        if (cli.save_solution.is_some() || cli.load_solution.is_some() || cli.show_patches)
            && settings.integrator != IntegratorKind::Radiosity
        {
            return Err(Error::Usage(format!(
                "--save-solution, --load-solution and --show-patches are the radiosity integrator's; the integrator \
                 is {} (add --integrator radiosity)",
                settings.integrator.name()
            )));
        }
        if let Some(path) = &cli.save_solution {
            check_creatable(path)?;
        }
        let strategies = match &cli.bdpt_strategies {
            Some(dir) => {
                Some((strategy_folder(dir, settings, part.is_some(), runs.len())?, cli.strategy_depth.unwrap_or(5)))
            }
            None => None,
        };
        Ok(Plan { passes: part, part, time_limit: cli.time_limit, write_every: cli.write_every, reference, strategies })
    }
}

/// The folder of `--bdpt-strategies`, refused in one line unless the
/// integrator is bdpt and the render one whole image, and unless the
/// folder exists or can be made in an existing one (it is made when the
/// images are written, after the render).
fn strategy_folder(dir: &Path, settings: &Settings, part: bool, images: usize) -> Result<PathBuf> {
    if settings.integrator != IntegratorKind::Bdpt {
        return Err(Error::Usage(format!(
            "--bdpt-strategies: the strategies are bidirectional path tracing's; the integrator is {} \
             (add --integrator bdpt)",
            settings.integrator.name()
        )));
    }
    if part || images > 1 {
        return Err(Error::Usage(
            "--bdpt-strategies: the strategy images are of one whole render (no --pass-range, no photon-count \
             sequence)"
                .into(),
        ));
    }
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if dir.exists() {
        if !dir.is_dir() {
            return Err(Error::Output { path: dir.to_path_buf(), msg: "is not a folder".into() });
        }
        check_writable(&dir.join("strategies.png"))?;
    } else if !parent.is_dir() {
        return Err(Error::Output { path: dir.to_path_buf(), msg: "its parent folder does not exist".into() });
    } else {
        check_creatable(&parent.join(".photon-render-probe"))?;
    }
    Ok(dir.to_path_buf())
}

/// Write each strategy film of `films` as DIR/s{S}-t{T}.exr and all of
/// them as DIR/strategies.png, a row per path depth.
fn write_strategies(dir: &Path, films: &StrategyFilms, exposure: f32) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Output { path: dir.to_path_buf(), msg: e.to_string() })?;
    let images = films.films.iter().map(Film::resolve).collect::<Result<Vec<_>>>()?;
    let mut rows: Vec<Vec<(&Image, String)>> = vec![Vec::new(); films.depth as usize + 1];
    for (k, image) in images.iter().enumerate() {
        let (s, t) = strategy_of(k);
        imagefile::write(image, &dir.join(format!("s{s}-t{t}.exr")), exposure)?;
        rows[s + t - 2].push((image, format!("s{s},t{t}")));
    }
    write_rows(&dir.join("strategies.png"), &rows, exposure)
}

fn is_exr(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("exr"))
}

/// One image to render: the scene, where the image goes, and the plan.
struct Job<'a> {
    scene: &'a Scene,
    source_hash: u64,
    outputs: &'a [PathBuf],
    plan: &'a Plan,
}

/// Render the plan's passes one by one: stop at the time limit, write the
/// image (or the part) every --write-every passes, log the error against
/// the reference; a part is written at the end with the passes rendered.
fn render_progressively(job: &Job, integrator: &Integrator, progress: &dyn Progress) -> Result<Rendered> {
    let (scene, plan) = (job.scene, job.plan);
    let settings = integrator.settings();
    let passes = plan.passes.unwrap_or_else(|| PassSet::first(integrator.passes()));
    let mut log = match &plan.reference {
        Some((reference, region)) => {
            Some(ConvergenceLog::new(&job.outputs[0], settings.integrator.name(), reference, *region)?)
        }
        None => None,
    };
    let start = Instant::now();
    let mut run = Progressive::new(scene, integrator)?;
    if let Some((_, depth)) = &plan.strategies {
        run = run.with_strategies(*depth)?;
    }
    progress.begin(Stage::Image, tile_count(scene) * u64::from(passes.len()));
    let mut last = passes.start;
    let total = passes.len();
    for (k, index) in passes.indices().enumerate() {
        run.pass(index, progress)?;
        last = index;
        let done = k as u32 + 1;
        let out_of_time = plan.time_limit.is_some_and(|t| start.elapsed().as_secs_f64() >= t);
        let finished = done == total || out_of_time;
        let due = match plan.write_every {
            Some(n) => done.is_multiple_of(n),
            // The log's default points are even on a log axis.
            None => log.is_some() && done.is_power_of_two(),
        };
        // Outputs along the way; the last pass's are written after the loop
        // (the part below, the image by the caller).
        let write_now = due && !finished;
        if let Some(log) = &mut log
            && (due || finished)
        {
            let photons = photons_per_pass(settings) * u64::from(done);
            log.row(done, photons, start.elapsed().as_secs_f64(), &run.image()?)?;
        }
        if write_now {
            match plan.part {
                Some(set) => {
                    let info = PartInfo::new(settings, &scene.image, job.source_hash, PassSet { end: last + 1, ..set });
                    write_part(&job.outputs[0], run.film(), &info)?;
                }
                None => {
                    let image = run.image()?;
                    for out in job.outputs {
                        imagefile::write(&image, out, scene.image.exposure)?;
                    }
                }
            }
        }
        if finished {
            break;
        }
    }
    progress.end();
    if let Some(log) = &log {
        log.finish()?;
    }
    if let (Some((dir, _)), Some(films)) = (&plan.strategies, run.strategies()) {
        write_strategies(dir, films, scene.image.exposure)?;
    }
    if let Some(set) = plan.part {
        // Stopped early, the part holds the passes up to the last one done.
        let set = if run.passes() == total { set } else { PassSet { end: last + 1, ..set } };
        write_part(&job.outputs[0], run.film(), &PartInfo::new(settings, &scene.image, job.source_hash, set))?;
    }
    run.finish()
}

/// Photons one pass emits (progressive photon mapping; 0 otherwise).
fn photons_per_pass(settings: &Settings) -> u64 {
    if settings.integrator == IntegratorKind::Sppm { settings.sppm.photons_per_pass } else { 0 }
}

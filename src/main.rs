//! The `photon-render` command line: parse flags, load the scene, render
//! with a progress bar, write images and the optional JSON report. Exit
//! status 0 on success, 2 for a bad command line, scene or output path (one
//! line on stderr), 1 for any other failure.

use clap::Parser;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use photon_render::error::{Error, Result};
use photon_render::film::{check_writable, write_atomically};
use photon_render::photon::{PhotonMap, PhotonMaps, PhotonPassOptions, photon_pass};
use photon_render::render::{RenderStats, Rendered, render, show_photons, tile_count};
use photon_render::report::{ImageReport, MapReport, PhotonMaps as ReportMaps, Rays, Report, Seconds};
use photon_render::scene::{self, Gather, IntegratorKind, Overrides};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Render a photon-render scene file (SCENE_FORMAT.md v1).
#[derive(Debug, Parser)]
#[command(name = "photon-render", version, about)]
struct Cli {
    /// The scene file (TOML).
    scene: PathBuf,
    /// Output image (.png or .exr); may repeat. Default: SCENE-STEM.png here.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    outputs: Vec<PathBuf>,
    /// Samples per pixel.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    spp: Option<u32>,
    /// Image width in pixels.
    #[arg(long, value_name = "W", value_parser = clap::value_parser!(u32).range(1..))]
    width: Option<u32>,
    /// Image height in pixels.
    #[arg(long, value_name = "H", value_parser = clap::value_parser!(u32).range(1..))]
    height: Option<u32>,
    /// Integrator: photon or path.
    #[arg(long, value_name = "NAME", value_parser = ["photon", "path"])]
    integrator: Option<String>,
    /// Seed of every random stream.
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    threads: Option<u32>,
    /// Photons emitted for both the global and the caustic map.
    #[arg(long, value_name = "N")]
    photons: Option<u64>,
    /// Photons emitted for the global map.
    #[arg(long, value_name = "N")]
    global_photons: Option<u64>,
    /// Photons emitted for the caustic map.
    #[arg(long, value_name = "N")]
    caustic_photons: Option<u64>,
    /// Photons per radiance estimate.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    k: Option<u32>,
    /// Draw this map's photons as dots, as the camera sees them, instead of rendering.
    #[arg(long, value_name = "MAP")]
    show_photons: Option<ShownMap>,
    /// Write a JSON report of settings, timings and counters.
    #[arg(long, value_name = "FILE.json")]
    report: Option<PathBuf>,
    /// No progress bar or notes.
    #[arg(long)]
    quiet: bool,
}

/// A photon map to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ShownMap {
    /// The global map.
    Global,
    /// The caustic map.
    Caustic,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            print!("{e}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            let text = e.to_string();
            let line = text.lines().next().unwrap_or("bad command line").trim_start_matches("error: ");
            eprintln!("photon-render: command line: {line}");
            return ExitCode::from(2);
        }
    };
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("photon-render: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn default_output(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().map_or_else(|| "render".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from(format!("{stem}.png"))
}

fn run(cli: &Cli) -> Result<()> {
    let start = Instant::now();
    let overrides = Overrides {
        width: cli.width,
        height: cli.height,
        spp: cli.spp,
        integrator: cli.integrator.clone(),
        seed: cli.seed,
        global_photons: cli.global_photons.or(cli.photons),
        caustic_photons: cli.caustic_photons.or(cli.photons),
        k: cli.k,
    };
    let scene = scene::load(&cli.scene, &overrides)?;
    let load_seconds = start.elapsed().as_secs_f64();

    let outputs = if cli.outputs.is_empty() { vec![default_output(&cli.scene)] } else { cli.outputs.clone() };
    for out in &outputs {
        check_writable(out)?;
    }
    if let Some(report) = &cli.report {
        check_report_path(report)?;
    }

    let threads = cli
        .threads
        .map_or_else(|| std::thread::available_parallelism().map_or(1, std::num::NonZero::get), |t| t as usize);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Usage(format!("--threads: cannot start {threads} threads: {e}")))?;

    // The maps this run uses: the global map for any photon gather, the
    // caustic map for final gathering; or the one to be drawn.
    let photon_gather = scene.render.integrator == IntegratorKind::Photon;
    let (global, caustic) = match cli.show_photons {
        Some(ShownMap::Global) => (scene.photons.global, 0),
        Some(ShownMap::Caustic) => (0, scene.photons.caustic),
        None if photon_gather && scene.photons.gather == Gather::Direct => (scene.photons.global, 0),
        None if photon_gather => (scene.photons.global, scene.photons.caustic),
        None => (0, 0),
    };
    if photon_gather && scene.photons.gather == Gather::Final && cli.show_photons.is_none() && !cli.quiet {
        eprintln!("photon-render: note: final gathering is not implemented yet; rendering with the path tracer");
    }
    let photon_start = Instant::now();
    let maps = if global + caustic > 0 {
        let bar = progress_bar(global + caustic, "photons", cli.quiet);
        let maps = pool.install(|| photon_pass(&scene, global, caustic, PhotonPassOptions::default(), &|n| bar.inc(n)));
        bar.finish_and_clear();
        maps
    } else {
        PhotonMaps::default()
    };
    let photon_seconds = photon_start.elapsed().as_secs_f64();

    let render_start = Instant::now();
    let rendered = match cli.show_photons {
        Some(which) => {
            let map = if which == ShownMap::Global { &maps.global } else { &maps.caustic };
            let film = pool.install(|| show_photons(&scene, map))?;
            Rendered { film, stats: RenderStats::default() }
        }
        None => {
            let bar = progress_bar(tile_count(&scene), "rendering", cli.quiet);
            let r = pool.install(|| render(&scene, &maps, &|n| bar.inc(n)))?;
            bar.finish_and_clear();
            r
        }
    };
    let render_seconds = render_start.elapsed().as_secs_f64();

    for out in &outputs {
        rendered.film.write(out, scene.render.exposure)?;
    }
    if rendered.stats.dropped_samples > 0 && !cli.quiet {
        eprintln!("photon-render: note: dropped {} NaN or infinite samples", rendered.stats.dropped_samples);
    }

    if let Some(path) = &cli.report {
        let report = Report {
            images: vec![ImageReport {
                scene: cli.scene.display().to_string(),
                integrator: scene.render.integrator.name().into(),
                width: scene.render.width,
                height: scene.render.height,
                spp: scene.render.spp,
                seed: scene.render.seed,
                threads,
                outputs: outputs.iter().map(|p| p.display().to_string()).collect(),
                seconds: Seconds {
                    load: load_seconds,
                    photon_pass: photon_seconds,
                    render: render_seconds,
                    total: start.elapsed().as_secs_f64(),
                },
                rays: Rays { camera: rendered.stats.rays.camera, total: rendered.stats.rays.total },
                dropped_samples: rendered.stats.dropped_samples,
                photons: ReportMaps {
                    global: map_report(&maps.global),
                    caustic: map_report(&maps.caustic),
                    volume: MapReport::default(),
                },
            }],
        };
        let json = serde_json::to_vec_pretty(&report)
            .map_err(|e| Error::Output { path: path.clone(), msg: format!("cannot encode report: {e}") })?;
        write_atomically(path, &json)?;
    }
    Ok(())
}

fn map_report(map: &PhotonMap) -> MapReport {
    MapReport { emitted: map.emitted, stored: map.len() as u64, bytes: map.bytes(), build_seconds: map.build_seconds }
}

fn check_report_path(path: &Path) -> Result<()> {
    if path.extension().and_then(|e| e.to_str()) != Some("json") {
        return Err(Error::Output { path: path.to_path_buf(), msg: "a report must be a .json file".into() });
    }
    // Same check as for images: the folder must take a new file.
    check_writable(&path.with_extension("png"))
}

fn progress_bar(len: u64, what: &'static str, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{msg:>10} [{bar:40}] {percent:>3}% {elapsed_precise} eta {eta}") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what);
    bar
}

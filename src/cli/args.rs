//! The command line's flags (clap), and parsing them into one line of
//! error and exit status 2 when they are wrong.

use clap::Parser;
use photon_render::metrics;
use std::path::PathBuf;
use std::process::ExitCode;

/// Render a photon-render scene file (its format: docs/scene-format.md).
#[derive(Debug, Parser)]
#[command(
    name = "photon-render",
    version,
    about,
    after_help = "Other commands:\n  photon-render compare IMAGE REFERENCE   errors of an image against a reference \
                  (docs/metrics.md)\n  photon-render merge PART... -o OUT      add partial renders (--pass-range) into \
                  one image\n  photon-render convert SCENE.pbrt -o OUT.toml  write a pbrt-v4 scene as a TOML scene\n\nExit status: 0 success; 2 bad command line, scene, output path or input \
                  image; 1 any other failure."
)]
pub struct Cli {
    /// The scene file (TOML, or pbrt-v4 by its .pbrt extension).
    pub scene: PathBuf,
    /// Output image (.png or .exr); may repeat. Default: a pbrt Film's
    /// "filename", else SCENE-STEM.png here.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub outputs: Vec<PathBuf>,
    /// Samples per pixel.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: Option<u32>,
    /// Passes of a progressive render (one camera sample per pixel each,
    /// and one photon pass for sppm): the same as --spp.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "spp")]
    pub passes: Option<u32>,
    /// Stop after the pass that ends past this many seconds of rendering.
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
    /// Write the image (or the part) every N passes, to watch it converge.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub write_every: Option<u32>,
    /// Render only the passes A, A+S, ... below B and write their sums, to
    /// merge with other parts (`photon-render merge`); -o must be one .exr.
    #[arg(long, value_name = "A..B")]
    pub pass_range: Option<String>,
    /// The step S of --pass-range (default 1).
    #[arg(long, value_name = "S", value_parser = clap::value_parser!(u32).range(1..), requires = "pass_range")]
    pub pass_stride: Option<u32>,
    /// Log the error against this image after each written pass, as CSV
    /// and a log-log plot beside the output (docs/metrics.md).
    #[arg(long, value_name = "REF")]
    pub reference: Option<PathBuf>,
    /// With --reference, also log the mean error of this half-open pixel rectangle.
    #[arg(long, value_name = "x0,y0,x1,y1", requires = "reference")]
    pub region: Option<String>,
    /// With integrator bdpt: write each strategy (s, t)'s weighted share of
    /// the image, for path depths up to --strategy-depth, as
    /// DIR/s{S}-t{T}.exr, and all of them as a labelled sheet,
    /// DIR/strategies.png (rows by depth).
    #[arg(long, value_name = "DIR")]
    pub bdpt_strategies: Option<PathBuf>,
    /// The deepest path --bdpt-strategies shows (default 5).
    #[arg(long, value_name = "D", requires = "bdpt_strategies", value_parser = clap::value_parser!(u32).range(0..=12))]
    pub strategy_depth: Option<u32>,
    /// With integrator radiosity: write the solution to FILE after solving.
    #[arg(long, value_name = "FILE")]
    pub save_solution: Option<PathBuf>,
    /// With integrator radiosity: render from the solution in FILE (saved
    /// for a scene differing at most in its camera and image settings) instead of solving.
    #[arg(long, value_name = "FILE", conflicts_with = "save_solution")]
    pub load_solution: Option<PathBuf>,
    /// With integrator radiosity: draw the patches' edges over the solution.
    #[arg(long)]
    pub show_patches: bool,
    /// Image width in pixels.
    #[arg(long, value_name = "W", value_parser = clap::value_parser!(u32).range(1..))]
    pub width: Option<u32>,
    /// Image height in pixels.
    #[arg(long, value_name = "H", value_parser = clap::value_parser!(u32).range(1..))]
    pub height: Option<u32>,
    /// Integrator: photon, path, sppm, light, bdpt or radiosity.
    #[arg(long, value_name = "NAME", value_parser = ["photon", "path", "sppm", "light", "bdpt", "radiosity"])]
    pub integrator: Option<String>,
    /// Seed of every random stream.
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Option<u32>,
    /// Photons emitted for both maps: N, or a sequence A..B (A, 2A, 4A, ...,
    /// B), A..B:S (steps of S) or A,B,C, one image per count plus a sheet.
    #[arg(long, value_name = "N|A..B|A..B:S|A,B,C")]
    pub photons: Option<String>,
    /// Photons emitted for the global map (N or a sequence).
    #[arg(long, value_name = "N|SEQUENCE")]
    pub global_photons: Option<String>,
    /// Photons emitted for the caustic map (N or a sequence).
    #[arg(long, value_name = "N|SEQUENCE")]
    pub caustic_photons: Option<String>,
    /// Photons per radiance estimate.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub k: Option<u32>,
    /// Draw this map's photons as dots, as the camera sees them, instead of rendering.
    #[arg(long, value_name = "MAP")]
    pub show_photons: Option<ShownMap>,
    /// Draw the irradiance cache's records as dots, as the camera sees them, instead of rendering.
    #[arg(long, conflicts_with = "show_photons")]
    pub show_cache: bool,
    /// Write a JSON report of settings, timings and counters.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// No progress bars or notes (warnings still print).
    #[arg(long)]
    pub quiet: bool,
    /// Read a pbrt scene with stated substitutes (one warning per kind) for
    /// what has no equivalent here, instead of refusing it.
    #[arg(long)]
    pub lenient: bool,
}

/// A photon map to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ShownMap {
    /// The global map.
    Global,
    /// The caustic map.
    Caustic,
    /// The volume map and the volume caustic map.
    Volume,
}

/// `photon-render compare`: the errors of an image against a reference,
/// as docs/metrics.md defines them.
#[derive(Debug, Parser)]
#[command(name = "photon-render compare", bin_name = "photon-render compare", version)]
pub struct CompareCli {
    /// The image to measure (.exr, .pfm or .png).
    pub image: PathBuf,
    /// The reference image (.exr, .pfm or .png), of the same size.
    pub reference: PathBuf,
    /// Also give the mean error of this half-open pixel rectangle.
    #[arg(long, value_name = "x0,y0,x1,y1")]
    pub region: Option<String>,
    /// Reference pixels brighter than this (luminance) see a light and are
    /// left out of the per-pixel error.
    #[arg(long, value_name = "Y", default_value_t = metrics::LIGHT_THRESHOLD)]
    pub light_threshold: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `photon-render convert`: a pbrt-v4 scene written as the TOML scene it
/// renders as.
#[derive(Debug, Parser)]
#[command(name = "photon-render convert", bin_name = "photon-render convert", version)]
pub struct ConvertCli {
    /// The pbrt-v4 scene (.pbrt).
    pub scene: PathBuf,
    /// The TOML scene to write (its mesh and data files are named relative
    /// to it, in place).
    #[arg(short = 'o', long = "output", value_name = "OUT", required = true)]
    pub output: PathBuf,
    /// Convert what has no equivalent here into a stated substitute (listed
    /// in the file's head and on stderr) instead of refusing it.
    #[arg(long)]
    pub lenient: bool,
    /// No notes.
    #[arg(long)]
    pub quiet: bool,
}

/// `photon-render merge`: partial renders (`--pass-range`) added into one
/// image.
#[derive(Debug, Parser)]
#[command(name = "photon-render merge", bin_name = "photon-render merge", version)]
pub struct MergeCli {
    /// The parts (.exr files written with --pass-range).
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// The merged image (.png or .exr).
    #[arg(short = 'o', long = "output", value_name = "OUT", required = true)]
    pub output: PathBuf,
    /// No notes.
    #[arg(long)]
    pub quiet: bool,
}

/// The rectangle of a `--region x0,y0,x1,y1` flag, if given.
///
/// # Errors
/// The flag is not four pixel coordinates.
pub fn region(spec: Option<&str>) -> photon_render::error::Result<Option<metrics::Region>> {
    spec.map(metrics::Region::parse)
        .transpose()
        .map_err(|e| photon_render::error::Error::Usage(format!("--region: {e}")))
}

/// Parse the command line as `T`, or say in one line why not: `Err` holds
/// the exit code (0 after --help or --version, 2 for a bad command line).
pub fn parse_args<T: Parser>(args: &[std::ffi::OsString]) -> std::result::Result<T, ExitCode> {
    match T::try_parse_from(args) {
        Ok(cli) => Ok(cli),
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            print!("{e}");
            Err(ExitCode::SUCCESS)
        }
        Err(e) => {
            let text = e.to_string();
            let line = text.lines().next().unwrap_or("bad command line").trim_start_matches("error: ");
            eprintln!("photon-render: command line: {line}");
            Err(ExitCode::from(2))
        }
    }
}

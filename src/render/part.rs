//! Partial renders and their merging. A render split by passes (one camera
//! sample per pixel each, and for progressive photon mapping under the
//! global radius schedule, one photon pass each) is written as parts: the
//! film's unnormalised sums in an EXR ([`Film::write_sums`]) and, in its
//! header, what merging must check ([`PartInfo`]): the scene's
//! fingerprint (its text and every file it names), the settings that
//! shape the image (all but the sample count, which the pass set
//! replaces), and the passes. Merging adds the films in a fixed order (by
//! first pass), so the result does not depend on the order the parts are
//! named in, and equals one render of all their passes up to the rounding
//! of f64 sums.

use crate::error::{Error, Result};
use crate::film::Film;
use crate::settings::{ImageSettings, IntegratorKind, PassSet, RadiusSchedule, Settings};
use std::path::{Path, PathBuf};

/// The header's format tag, changed whenever the metadata's meaning does.
pub const FORMAT: &str = "photon-render part 1";

/// Most passes a part may hold: a render's most samples per pixel (so a
/// damaged header cannot ask the overlap check for billions of indices).
pub const MAX_PASSES: u32 = crate::scene::MAX_SPP;

/// What a part says about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct PartInfo {
    /// The scene's fingerprint ([`crate::scene::Loaded::source_hash`]).
    pub scene_hash: u64,
    /// The settings that shape the image, in a canonical text.
    pub settings: String,
    /// The integrator's name.
    pub integrator: String,
    /// The radius schedule, for progressive photon mapping.
    pub radius_schedule: Option<RadiusSchedule>,
    /// The scene seed.
    pub seed: u64,
    /// The passes it holds.
    pub passes: PassSet,
    /// Photons emitted over its passes (per pass times passes for
    /// progressive photon mapping; the maps every pass shares for the
    /// two-pass integrator).
    pub photons: u64,
    /// Exposure for 8-bit output.
    pub exposure: f32,
}

impl PartInfo {
    /// The part of passes `passes` of a render with `settings` and `image`
    /// of the scene with fingerprint `scene_hash`.
    #[must_use]
    pub fn new(settings: &Settings, image: &ImageSettings, scene_hash: u64, passes: PassSet) -> Self {
        let mut shaping = settings.clone();
        shaping.sampling.spp = 0;
        let photons = match settings.integrator {
            IntegratorKind::Sppm => settings.sppm.photons_per_pass * u64::from(passes.len()),
            IntegratorKind::Photon => settings.photons.global + settings.photons.caustic,
            IntegratorKind::Path | IntegratorKind::Light | IntegratorKind::Bdpt | IntegratorKind::Radiosity => 0,
        };
        PartInfo {
            scene_hash,
            settings: format!("{shaping:?} {image:?}"),
            integrator: settings.integrator.name().into(),
            radius_schedule: (settings.integrator == IntegratorKind::Sppm).then_some(settings.sppm.radius_schedule),
            seed: settings.sampling.seed,
            passes,
            photons,
            exposure: image.exposure,
        }
    }

    fn to_meta(&self) -> Vec<(String, String)> {
        let mut meta = vec![
            ("photonRender.format".to_string(), FORMAT.to_string()),
            ("photonRender.scene".into(), format!("{:016x}", self.scene_hash)),
            ("photonRender.settings".into(), self.settings.clone()),
            ("photonRender.integrator".into(), self.integrator.clone()),
            ("photonRender.seed".into(), self.seed.to_string()),
            ("photonRender.passes".into(), self.passes.to_string()),
            ("photonRender.photons".into(), self.photons.to_string()),
            ("photonRender.exposure".into(), self.exposure.to_string()),
        ];
        if let Some(s) = self.radius_schedule {
            meta.push(("photonRender.radiusSchedule".into(), s.name().into()));
        }
        meta
    }

    fn from_meta(meta: &[(String, String)]) -> std::result::Result<Self, String> {
        let get = |name: &str| {
            meta.iter()
                .find(|(n, _)| n == &format!("photonRender.{name}"))
                .map(|(_, v)| v.as_str())
                .ok_or_else(|| format!("not a partial render: no photonRender.{name} attribute"))
        };
        let format = get("format")?;
        if format != FORMAT {
            return Err(format!("a part of format \"{format}\", not \"{FORMAT}\""));
        }
        let bad = |name: &str, v: &str| format!("photonRender.{name}: unreadable value \"{v}\"");
        let scene = get("scene")?;
        let passes = get("passes")?;
        Ok(PartInfo {
            scene_hash: u64::from_str_radix(scene, 16).map_err(|_| bad("scene", scene))?,
            settings: get("settings")?.to_string(),
            integrator: get("integrator")?.to_string(),
            radius_schedule: match get("radiusSchedule") {
                Ok("global") => Some(RadiusSchedule::Global),
                Ok("per-pixel") => Some(RadiusSchedule::PerPixel),
                Ok(other) => return Err(bad("radiusSchedule", other)),
                Err(_) => None,
            },
            seed: get("seed")?.parse().map_err(|_| bad("seed", get("seed").unwrap_or_default()))?,
            passes: parse_pass_set(passes)
                .ok()
                .filter(|set| set.len() <= MAX_PASSES)
                .ok_or_else(|| bad("passes", passes))?,
            photons: get("photons")?.parse().map_err(|_| bad("photons", get("photons").unwrap_or_default()))?,
            exposure: get("exposure")?.parse().map_err(|_| bad("exposure", get("exposure").unwrap_or_default()))?,
        })
    }
}

/// Parse `A..B` or `A..B:S` (half-open, stride S >= 1).
///
/// # Errors
/// A message saying what is wrong.
pub fn parse_pass_set(text: &str) -> std::result::Result<PassSet, String> {
    let (range, stride) = match text.split_once(':') {
        Some((r, s)) => (r, s.trim().parse::<u32>().map_err(|_| format!("\"{s}\" is not a stride"))?),
        None => (text, 1),
    };
    let (a, b) = range.split_once("..").ok_or_else(|| format!("\"{text}\" is not a range A..B"))?;
    let start = a.trim().parse::<u32>().map_err(|_| format!("\"{a}\" is not a pass index"))?;
    let end = b.trim().parse::<u32>().map_err(|_| format!("\"{b}\" is not a pass index"))?;
    if stride == 0 {
        return Err("the stride must be at least 1".into());
    }
    if end <= start {
        return Err(format!("the range {start}..{end} holds no pass (it is half-open: A..B with A < B)"));
    }
    Ok(PassSet { start, end, stride })
}

/// Write `film`, the sums of the passes `info` names, as a part.
///
/// # Errors
/// The render cannot be split (per-pixel statistics), or the file cannot
/// be written.
pub fn write_part(path: &Path, film: &Film, info: &PartInfo) -> Result<()> {
    if info.radius_schedule == Some(RadiusSchedule::PerPixel) {
        return Err(Error::Usage(per_pixel_message()));
    }
    film.write_sums(path, &info.to_meta())
}

fn per_pixel_message() -> String {
    "radius_schedule = \"per-pixel\" keeps statistics per pixel that couple the passes, so its passes cannot be \
     rendered apart and merged exactly: use radius_schedule = \"global\""
        .into()
}

/// A part read back.
#[derive(Debug, Clone)]
pub struct Part {
    /// Its file.
    pub path: PathBuf,
    /// Its sums.
    pub film: Film,
    /// What it says about itself.
    pub info: PartInfo,
}

/// Read the part at `path`.
///
/// # Errors
/// The file is missing, not an EXR of sums, or has no readable metadata.
pub fn read_part(path: &Path) -> Result<Part> {
    let (film, meta) = Film::read_sums(path)?;
    let info = PartInfo::from_meta(&meta).map_err(|msg| Error::Input { path: path.to_path_buf(), msg })?;
    Ok(Part { path: path.to_path_buf(), film, info })
}

/// Merge `parts` into one film: refuses parts of another scene, other
/// settings or another size than the first, per-pixel statistics, and
/// any pass held by two parts. Returns the film and the passes held.
///
/// # Errors
/// One line naming the part at fault and why.
pub fn merge(mut parts: Vec<Part>) -> Result<(Film, u32)> {
    let Some(first) = parts.first() else { return Err(Error::Usage("merge: no part given".into())) };
    let fail = |p: &Part, msg: String| Error::Input { path: p.path.clone(), msg };
    for p in &parts {
        if p.info.radius_schedule == Some(RadiusSchedule::PerPixel) {
            return Err(fail(p, per_pixel_message()));
        }
        if p.info.scene_hash != first.info.scene_hash {
            return Err(fail(
                p,
                format!(
                    "a render of another scene than {} (or of the same file changed since, or of other meshes \
                     or grids)",
                    first.path.display()
                ),
            ));
        }
        if p.info.settings != first.info.settings {
            return Err(fail(
                p,
                format!(
                    "rendered with other settings than {} (integrator, seed, size or parameters)",
                    first.path.display()
                ),
            ));
        }
        if (p.film.width, p.film.height) != (first.film.width, first.film.height) {
            return Err(fail(
                p,
                format!(
                    "a {} x {} film, not {} x {}",
                    p.film.width, p.film.height, first.film.width, first.film.height
                ),
            ));
        }
    }
    let mut passes: Vec<(u32, usize)> =
        parts.iter().enumerate().flat_map(|(k, p)| p.info.passes.indices().map(move |i| (i, k))).collect();
    passes.sort_unstable();
    if let Some(w) = passes.windows(2).find(|w| w[0].0 == w[1].0) {
        let (a, b) = (&parts[w[0].1], &parts[w[1].1]);
        return Err(fail(
            b,
            format!(
                "holds pass {} that {} holds too (passes {} and {})",
                w[0].0,
                a.path.display(),
                b.info.passes,
                a.info.passes
            ),
        ));
    }
    parts.sort_by_key(|p| (p.info.passes.start, p.info.passes.stride));
    let mut film = parts[0].film.clone();
    for p in &parts[1..] {
        film.merge(&p.film)?;
    }
    Ok((film, passes.len() as u32))
}

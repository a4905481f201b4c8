//! The render settings of a scene file: `[render]` and `[photons]`
//! validated into the image settings the scene keeps and the
//! [`crate::settings::Settings`] its integrator takes, with the command line's overrides
//! applied first (an error about an overridden value names the flag).

use super::desc::{MaxDepthDesc, PhotonsDesc, RadiosityDesc, RenderDesc, SceneDesc, SppmDesc};
use super::validate::{Ctx, Key};
use crate::error::Result;
use crate::math::Vec3;
use crate::pixel_filter::PixelFilter;
use crate::sampler::SamplerKind;
use crate::settings::{
    Filter, Gather, ImageSettings, IntegratorKind, PhotonSettings, RadiositySettings, RadiusSchedule, Sampling,
    SppmSettings, UNLIMITED_DEPTH, VolumeEstimate,
};
use std::collections::BTreeSet;

/// Largest image the renderer agrees to allocate (pixels): 2^28, a 3 GiB film.
pub const MAX_PIXELS: u64 = 1 << 28;

/// Most photons one map may be emitted with: 2^28, whose stored photons
/// (several per emitted one after bounces) stay within this machine's memory.
pub const MAX_PHOTONS: u64 = 1 << 28;

/// Most camera samples per pixel: 2^24, so that sample indices stay exact
/// in f32 and a typo cannot start a render of years.
pub const MAX_SPP: u32 = 1 << 24;

/// Longest `max_depth` given as a count; "unlimited" asks for no bound.
pub const MAX_DEPTH: u32 = 1000;

/// Most photons per radiance estimate (`k`).
pub const MAX_K: u32 = 10_000;

/// Most rays per final-gather point.
pub const MAX_FINAL_GATHER_RAYS: u32 = 65_536;

/// Most shadow rays per camera sample at a gather point.
pub const MAX_DIRECT_SAMPLES: u32 = 1024;

/// Command-line settings that replace the scene file's.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--width`.
    pub width: Option<u32>,
    /// `--height`.
    pub height: Option<u32>,
    /// `--spp`.
    pub spp: Option<u32>,
    /// `--integrator`.
    pub integrator: Option<String>,
    /// `--seed`.
    pub seed: Option<u64>,
    /// `--global-photons`.
    pub global_photons: Option<u64>,
    /// `--caustic-photons`.
    pub caustic_photons: Option<u64>,
    /// `--k`.
    pub k: Option<u32>,
    /// `--lenient`: read a pbrt scene with stated substitutes for what
    /// has no equivalent here, rather than refuse it.
    pub lenient: bool,
}

pub(super) fn apply_overrides(desc: &mut SceneDesc, o: &Overrides) -> BTreeSet<&'static str> {
    let mut keys = BTreeSet::new();
    let mut set = |key: &'static str, present: bool| {
        if present {
            keys.insert(key);
        }
    };
    set("width", o.width.is_some());
    set("height", o.height.is_some());
    set("spp", o.spp.is_some());
    set("integrator", o.integrator.is_some());
    set("seed", o.seed.is_some());
    set("global", o.global_photons.is_some());
    set("caustic", o.caustic_photons.is_some());
    set("k", o.k.is_some());
    let r = &mut desc.render;
    r.width = o.width.unwrap_or(r.width);
    r.height = o.height.unwrap_or(r.height);
    r.spp = o.spp.unwrap_or(r.spp);
    r.seed = o.seed.unwrap_or(r.seed);
    if let Some(i) = &o.integrator {
        r.integrator.clone_from(i);
    }
    let p = &mut desc.photons;
    p.global = o.global_photons.unwrap_or(p.global);
    p.caustic = o.caustic_photons.unwrap_or(p.caustic);
    p.k = o.k.unwrap_or(p.k);
    keys
}

/// A path-length key: a count of scattering events or "unlimited".
fn depth(ctx: &Ctx, at: &[Key], d: &MaxDepthDesc) -> Result<u32> {
    match d {
        MaxDepthDesc::Events(n) => ctx.count(at, *n, 0, MAX_DEPTH),
        MaxDepthDesc::Word(w) if w == "unlimited" => Ok(UNLIMITED_DEPTH),
        MaxDepthDesc::Word(w) => Err(ctx
            .err(at, format!("must be a count of scattering events (0 to {MAX_DEPTH}) or \"unlimited\", not \"{w}\""))),
    }
}

/// What `[render]` says: the image, and the integrator's kind, sampling
/// and `max_depth`.
pub(super) struct RenderParts {
    pub(super) image: ImageSettings,
    pub(super) integrator: IntegratorKind,
    pub(super) sampling: Sampling,
    pub(super) max_depth: u32,
}

pub(super) fn render_settings(ctx: &Ctx, r: &RenderDesc) -> Result<RenderParts> {
    let at = |key| [Key::Name("render"), Key::Name(key)];
    let integrator = ctx.one_of(
        &at("integrator"),
        &r.integrator,
        &[
            ("photon", IntegratorKind::Photon),
            ("path", IntegratorKind::Path),
            ("sppm", IntegratorKind::Sppm),
            ("light", IntegratorKind::Light),
            ("bdpt", IntegratorKind::Bdpt),
            ("radiosity", IntegratorKind::Radiosity),
        ],
        &[],
    )?;
    if r.width == 0 {
        return Err(ctx.err(&at("width"), "must be at least 1"));
    }
    if r.height == 0 {
        return Err(ctx.err(&at("height"), "must be at least 1"));
    }
    let pixels = u64::from(r.width) * u64::from(r.height);
    if pixels > MAX_PIXELS {
        return Err(ctx.err(
            &at("width"),
            format!("image of {} x {} pixels is too large to allocate (limit {MAX_PIXELS} pixels)", r.width, r.height),
        ));
    }
    let spp = ctx.count(&at("spp"), r.spp, 1, MAX_SPP)?;
    let max_depth = depth(ctx, &at("max_depth"), &r.max_depth)?;
    let radius = r.pixel_filter_radius.map(|v| ctx.positive(&at("pixel_filter_radius"), v)).transpose()?;
    let sigma = r.pixel_filter_sigma.map(|v| ctx.positive(&at("pixel_filter_sigma"), v)).transpose()?;
    let filters = [
        ("box", PixelFilter::Box),
        ("tent", PixelFilter::Tent { radius: 1.0 }),
        ("tent-2x2", PixelFilter::Tent2x2),
        ("gaussian", PixelFilter::Gaussian { radius: 1.5, sigma: 0.5 }),
    ];
    let pixel_filter = match ctx.one_of(&at("pixel_filter"), &r.pixel_filter, &filters, &[])? {
        PixelFilter::Tent { .. } => PixelFilter::Tent { radius: radius.unwrap_or(1.0) },
        PixelFilter::Gaussian { .. } => {
            PixelFilter::Gaussian { radius: radius.unwrap_or(1.5), sigma: sigma.unwrap_or(0.5) }
        }
        other => other,
    };
    if radius.is_some() && !matches!(pixel_filter, PixelFilter::Tent { .. } | PixelFilter::Gaussian { .. }) {
        return Err(ctx.err(&at("pixel_filter_radius"), "only the \"tent\" and \"gaussian\" filters take a radius"));
    }
    if sigma.is_some() && !matches!(pixel_filter, PixelFilter::Gaussian { .. }) {
        return Err(ctx.err(&at("pixel_filter_sigma"), "only the \"gaussian\" filter takes a sigma"));
    }
    let sampler = ctx.one_of(
        &at("sampler"),
        &r.sampler,
        &[("sobol", SamplerKind::Sobol), ("independent", SamplerKind::Independent)],
        &[],
    )?;
    Ok(RenderParts {
        image: ImageSettings {
            width: r.width,
            height: r.height,
            exposure: ctx.finite(&at("exposure"), r.exposure)?,
            pixel_filter,
        },
        integrator,
        sampling: Sampling { spp, seed: r.seed, sampler },
        max_depth,
    })
}

/// `[photons]`; `max_depth` is the default of its depth keys.
pub(super) fn photon_settings(
    ctx: &Ctx,
    p: &PhotonsDesc,
    bounds: (Vec3, Vec3),
    max_depth: u32,
) -> Result<PhotonSettings> {
    let at = |key| [Key::Name("photons"), Key::Name(key)];
    let k = ctx.count(&at("k"), p.k, 1, MAX_K)?;
    let volume_caustic = p.volume_caustic.unwrap_or(p.volume);
    for (key, n) in
        [("global", p.global), ("caustic", p.caustic), ("volume", p.volume), ("volume_caustic", volume_caustic)]
    {
        if n > MAX_PHOTONS {
            return Err(ctx.err(&at(key), format!("{n} photons is more than the {MAX_PHOTONS} a map may hold")));
        }
    }
    let max_radius = match p.max_radius {
        Some(r) => ctx.positive(&at("max_radius"), r)?,
        None => 0.02 * (bounds.1 - bounds.0).length(),
    };
    let filter = ctx.one_of(
        &at("filter"),
        &p.filter,
        &[("none", Filter::None), ("cone", Filter::Cone), ("gaussian", Filter::Gaussian)],
        &[],
    )?;
    let gather =
        ctx.one_of(&at("gather"), &p.gather, &[("final", Gather::Final), ("direct", Gather::GlobalEstimate)], &[])?;
    let final_gather_rays = ctx.count(&at("final_gather_rays"), p.final_gather_rays, 1, MAX_FINAL_GATHER_RAYS)?;
    let volume_max_radius = match p.volume_max_radius {
        Some(r) => ctx.positive(&at("volume_max_radius"), r)?,
        None => 0.05 * (bounds.1 - bounds.0).length(),
    };
    let volume_estimate = ctx.one_of(
        &at("volume_estimate"),
        &p.volume_estimate,
        &[("beam", VolumeEstimate::Beam), ("march", VolumeEstimate::March)],
        &[],
    )?;
    let volume_step = match p.volume_step {
        Some(s) => ctx.positive(&at("volume_step"), s)?,
        None => 0.5 * volume_max_radius,
    };
    let depth_or_max = |key, d: &Option<MaxDepthDesc>| d.as_ref().map_or(Ok(max_depth), |d| depth(ctx, &at(key), d));
    Ok(PhotonSettings {
        specular_depth: depth_or_max("specular_depth", &p.specular_depth)?,
        final_gather_depth: depth_or_max("final_gather_depth", &p.final_gather_depth)?,
        global: p.global,
        caustic: p.caustic,
        volume: p.volume,
        volume_caustic,
        k,
        max_radius,
        filter,
        gather,
        final_gather_rays,
        precompute_irradiance: p.precompute_irradiance,
        direct_samples: ctx.count(&at("direct_samples"), p.direct_samples, 1, MAX_DIRECT_SAMPLES)?,
        irradiance_cache: p.irradiance_cache,
        irradiance_cache_accuracy: {
            let a = ctx.finite(&at("irradiance_cache_accuracy"), p.irradiance_cache_accuracy)?;
            if !(0.01..=1.0).contains(&a) {
                return Err(ctx.err(&at("irradiance_cache_accuracy"), format!("must lie in [0.01, 1], not {a}")));
            }
            a
        },
        irradiance_cache_rays: ctx.count(
            &at("irradiance_cache_rays"),
            p.irradiance_cache_rays,
            16,
            MAX_FINAL_GATHER_RAYS,
        )?,
        volume_k: ctx.count(&at("volume_k"), p.volume_k, 1, MAX_K)?,
        volume_max_radius,
        volume_estimate,
        volume_step,
    })
}

/// `[radiosity]`; `bounds` give the default patch size, `seed` the solve's.
pub(super) fn radiosity_settings(
    ctx: &Ctx,
    r: &RadiosityDesc,
    bounds: (Vec3, Vec3),
    seed: u64,
) -> Result<RadiositySettings> {
    let at = |key| [Key::Name("radiosity"), Key::Name(key)];
    let patch_size = match r.patch_size {
        Some(s) => ctx.positive(&at("patch_size"), s)?,
        None => ((bounds.1 - bounds.0).length() / 16.0).max(f32::MIN_POSITIVE),
    };
    if r.max_shots == 0 {
        return Err(ctx.err(&at("max_shots"), "must be at least 1"));
    }
    if !(r.threshold >= 0.0 && r.threshold < 1.0) {
        return Err(ctx.err(&at("threshold"), format!("must lie in [0, 1), not {}", r.threshold)));
    }
    if !(1..=4096).contains(&r.samples) {
        return Err(ctx.err(&at("samples"), format!("must lie in 1 to 4096, not {}", r.samples)));
    }
    if !(1..=16).contains(&r.subdivide) {
        return Err(ctx.err(&at("subdivide"), format!("must lie in 1 to 16, not {}", r.subdivide)));
    }
    if !(r.contrast > 0.0 && r.contrast <= 1.0) {
        return Err(ctx.err(&at("contrast"), format!("must lie in (0, 1], not {}", r.contrast)));
    }
    Ok(RadiositySettings {
        patch_size,
        max_shots: r.max_shots,
        threshold: r.threshold,
        samples: r.samples,
        subdivide: r.subdivide,
        contrast: r.contrast,
        seed,
    })
}

/// `[sppm]`; `bounds` give the default volume radius.
pub(super) fn sppm_settings(ctx: &Ctx, s: &SppmDesc, bounds: (Vec3, Vec3)) -> Result<SppmSettings> {
    let at = |key| [Key::Name("sppm"), Key::Name(key)];
    let volume_photons_per_pass = s.volume_photons_per_pass.unwrap_or(s.photons_per_pass);
    for (key, n) in [("photons_per_pass", s.photons_per_pass), ("volume_photons_per_pass", volume_photons_per_pass)] {
        if n > MAX_PHOTONS {
            return Err(ctx.err(&at(key), format!("{n} photons is more than the {MAX_PHOTONS} a pass may emit")));
        }
    }
    if !(s.alpha > 0.0 && s.alpha < 1.0) {
        return Err(ctx.err(&at("alpha"), format!("must lie strictly between 0 and 1, not {}", s.alpha)));
    }
    let initial_radius = s.initial_radius.map(|r| ctx.positive(&at("initial_radius"), r)).transpose()?;
    let initial_volume_radius = match s.initial_volume_radius {
        Some(r) => ctx.positive(&at("initial_volume_radius"), r)?,
        None => 0.01 * (bounds.1 - bounds.0).length(),
    };
    let radius_schedule = ctx.one_of(
        &at("radius_schedule"),
        &s.radius_schedule,
        &[("global", RadiusSchedule::Global), ("per-pixel", RadiusSchedule::PerPixel)],
        &[],
    )?;
    Ok(SppmSettings {
        photons_per_pass: s.photons_per_pass,
        volume_photons_per_pass,
        alpha: s.alpha,
        initial_radius,
        initial_volume_radius,
        radius_schedule,
    })
}

//! The Fresnel-weighted irradiance at one sample point (pass one of
//! Jensen and Buhler 2002, second half): E = integral of F_t(w) L(w) cos dw,
//! direct light by shadow rays, indirect light from the global photon
//! map's photons that have bounced at least once (the first-hit photons
//! are the direct light the shadow rays already count).

use crate::color::Rgb;
use crate::material::Subsurface;
use crate::photon::{EstimateParams, Neighbors, PhotonMap};
use crate::sampling::Rng;
use crate::scene::{Hit, Scene};

/// Shadow rays per sample point for its direct light.
const SHADOW_RAYS: u32 = 4;

/// Fresnel-weighted irradiance at `hit` (see the module doc).
#[must_use]
pub fn irradiance_at(
    scene: &Scene,
    global: &PhotonMap,
    ss: &Subsurface,
    hit: &Hit,
    params: &EstimateParams,
    rng: &mut Rng,
    scratch: &mut Neighbors,
) -> Rgb {
    let n = hit.shading.n;
    let ctx = scene.light_context();
    let mut direct = Rgb::ZERO;
    for _ in 0..SHADOW_RAYS {
        let (u_pick, u) = (rng.f32(), rng.vec2());
        let Some((i, pick)) = scene.pick_light(u_pick) else { break };
        let Some(ls) = scene.lights[i].sample_li(&ctx, hit.p, u) else { continue };
        let cos = ls.wi.dot(n);
        if cos <= 0.0 || ls.wi.dot(hit.shading.ng) <= 0.0 {
            continue;
        }
        let tr = scene.transmittance_from(hit, ls.wi, ls.dist, rng);
        direct += ls.li * tr * (ss.transmittance(cos) * cos / (pick * ls.pdf));
    }
    let indirect = global.estimate(hit.p, hit.shading.ng, params, scratch, |ph| {
        if ph.bounces() == 0 { Rgb::ZERO } else { Rgb::splat(ss.transmittance(ph.from_dir().dot(n))) }
    });
    direct / SHADOW_RAYS as f32 + indirect
}

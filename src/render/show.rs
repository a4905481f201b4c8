//! Pictures of what an integrator prepared, as the camera sees it: the
//! photons of a map or of the volume maps (Jensen's photon-map picture)
//! and the irradiance cache's records, each a dot on black.

use crate::color::Rgb;
use crate::error::Result;
use crate::integrator::irradiance_cache::IrradianceCache;
use crate::math::Vec3;
use crate::photon::Photon;
use crate::raster::Image;
use crate::scene::{Passed, Scene};
use rayon::prelude::*;

/// Jensen's photon-map picture: each of `photons` the camera can see (a
/// map's, or the volume maps' in their media), as a dot of its colour at
/// full brightness, on black.
///
/// # Errors
/// When the film cannot be allocated.
pub fn show_photons(scene: &Scene, photons: &[Photon]) -> Result<Image> {
    let dots: Vec<(Vec3, Rgb)> = photons.iter().map(|ph| (ph.pos(), ph.flux())).collect();
    draw_dots(scene, &dots)
}

/// The irradiance cache's records as the camera sees them: one dot per
/// visible record, coloured by its irradiance, scaled to a maximum
/// channel of 1 (where records sit, and how densely).
///
/// # Errors
/// The image cannot be allocated.
pub fn show_cache(scene: &Scene, cache: &IrradianceCache) -> Result<Image> {
    let dots: Vec<(Vec3, Rgb)> = cache.records().iter().map(|r| (r.p, r.e)).collect();
    draw_dots(scene, &dots)
}

/// A film black but for a dot at each visible point, in its colour
/// scaled to a maximum channel of 1 (the brightest dot where two land in
/// one pixel).
fn draw_dots(scene: &Scene, points: &[(Vec3, Rgb)]) -> Result<Image> {
    let mut film = Image::new(scene.image.width, scene.image.height)?;
    let eye = scene.camera.position();
    let dots: Vec<Option<(usize, Rgb)>> = points
        .par_iter()
        .map(|&(p, c)| {
            let film_pos = scene.camera.project(p)?;
            let to = p - eye;
            let dist = to.length();
            let ray = crate::math::Ray::new(eye, to / dist);
            // Visible if no surface but null boundaries is hit clearly
            // before the point (media are seen through).
            if let Passed::Surface(h) = scene.pass(ray, None, |_, _, _| true)
                && h.t < dist * (1.0 - 1e-3)
            {
                return None;
            }
            let m = c.max_element();
            let pixel = film_pos.y as usize * scene.image.width as usize + film_pos.x as usize;
            (m > 0.0).then(|| (pixel, c / m))
        })
        .collect();
    for (pixel, c) in dots.into_iter().flatten() {
        film.pixels[pixel] = film.pixels[pixel].max(c);
    }
    Ok(film)
}

//! How long each integrator needs to bring the caustic under
//! cornell-caustics' glass sphere within 5 % of a long path-traced
//! reference (README, "Caustics: photon map against path tracer").
//!
//! cargo run --release --example caustic_convergence [REFERENCE_SPP]
//!
//! The caustic region is the set of pixels (256 x 256) whose camera ray
//! through the pixel centre hits the floor within 0.08 of the caustic's
//! centre, found as the flux-weighted mean position of the caustic photons
//! on the floor. The error is the RMS over the region's pixels of the
//! difference to the reference, relative to the reference's mean there;
//! the reference is the mean of two path-traced halves, whose own variance
//! (a quarter of their squared difference) is subtracted from the squared
//! error, so a finite reference does not inflate the figures. The path
//! tracer runs at 1, 2, 4, ... spp, the photon integrator at its defaults
//! with 1, 2, 4, 8, 16 spp; each row is one full run, photon pass included.

use photon_render::math::{Ray, Vec2, Vec3};
use photon_render::photon::{PhotonPassOptions, photon_pass};
use photon_render::raster::Image;
use photon_render::render::render_scene;
use photon_render::scene::{Loaded, Overrides, load};
use std::path::Path;
use std::time::Instant;

fn scene(o: Overrides) -> Loaded {
    load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-caustics.toml"), &o).unwrap()
}

/// Render as the file says (photon pass included); seconds and image.
fn timed(s: &Loaded) -> (f64, Image) {
    let t = Instant::now();
    let image = render_scene(&s.scene, &s.settings).unwrap_or_else(|e| panic!("{e}")).image;
    (t.elapsed().as_secs_f64(), image)
}

fn value(f: &Image, i: usize) -> f64 {
    f64::from(f.pixels[i].x + f.pixels[i].y + f.pixels[i].z)
}

/// The reference: two independent halves, their mean, and the mean over
/// the region of the mean's per-pixel variance.
struct Reference {
    a: Image,
    b: Image,
    region: Vec<usize>,
}

impl Reference {
    fn at(&self, i: usize) -> f64 {
        0.5 * (value(&self.a, i) + value(&self.b, i))
    }

    fn mean(&self) -> f64 {
        self.region.iter().map(|&i| self.at(i)).sum::<f64>() / self.region.len() as f64
    }

    fn own_variance(&self) -> f64 {
        self.region.iter().map(|&i| 0.25 * (value(&self.a, i) - value(&self.b, i)).powi(2)).sum::<f64>()
            / self.region.len() as f64
    }

    /// Relative RMS error of `f` over the region's pixels, the reference's
    /// own noise removed; and the relative error of the region's mean.
    fn error(&self, f: &Image) -> (f64, f64) {
        let n = self.region.len() as f64;
        let mse = self.region.iter().map(|&i| (value(f, i) - self.at(i)).powi(2)).sum::<f64>() / n;
        let mean = self.region.iter().map(|&i| value(f, i)).sum::<f64>() / n;
        ((mse - self.own_variance()).max(0.0).sqrt() / self.mean(), (mean / self.mean() - 1.0).abs())
    }
}

fn main() {
    let ref_spp: u32 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(2048);
    let Loaded { scene: base, settings, .. } = scene(Overrides::default());
    // The caustic's centre: flux-weighted mean of caustic photons on the floor.
    let maps = photon_pass(&base, &settings, 0, 200_000, PhotonPassOptions::default(), &|_| {})
        .unwrap_or_else(|e| panic!("{e}"));
    let (mut c, mut wsum) = (Vec3::ZERO, 0.0);
    for p in maps.caustic.photons() {
        let (pos, w) = (p.pos(), p.flux().x);
        if pos.y < -0.99 && pos.x > 0.2 {
            c += pos * w;
            wsum += w;
        }
    }
    let center = c / wsum;
    let (w, h) = (base.image.width, base.image.height);
    let region: Vec<usize> = (0..w * h)
        .filter(|&i| {
            let film = Vec2::new((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            let ray: Ray = base.camera.ray(film, Vec2::ZERO);
            base.intersect(&ray).is_some_and(|hit| hit.shape == 0 && (hit.p - center).length() < 0.08)
        })
        .map(|i| i as usize)
        .collect();
    println!("caustic centre {center}, region {} pixels", region.len());

    let path = |spp: u32, seed: u64| {
        scene(Overrides { integrator: Some("path".into()), spp: Some(spp), seed: Some(seed), ..Overrides::default() })
    };
    let (ta, a) = timed(&path(ref_spp / 2, 1001));
    let (tb, b) = timed(&path(ref_spp / 2, 1002));
    let reference = Reference { a, b, region };
    println!(
        "reference: path tracer, 2 x {} spp, {:.1} s, region mean {:.4}, its own relative noise {:.2} %",
        ref_spp / 2,
        ta + tb,
        reference.mean(),
        100.0 * reference.own_variance().sqrt() / reference.mean()
    );

    println!("| integrator | setting | seconds | per-pixel RMS error | error of the region's mean |");
    println!("|---|---|---|---|---|");
    let row = |name: &str, setting: String, secs: f64, (rms, mean): (f64, f64)| {
        println!("| {name} | {setting} | {secs:.2} | {:.1} % | {:.1} % |", 100.0 * rms, 100.0 * mean);
    };
    let mut spp = 1;
    while spp <= ref_spp / 4 {
        let (secs, f) = timed(&path(spp, 1));
        row("path", format!("{spp} spp"), secs, reference.error(&f));
        spp *= 2;
    }
    for spp in [1, 2, 4, 8, 16] {
        let (secs, f) = timed(&scene(Overrides { spp: Some(spp), ..Overrides::default() }));
        row("photon", format!("{spp} spp (defaults otherwise)"), secs, reference.error(&f));
    }
    let more = Overrides { caustic_photons: Some(4_000_000), k: Some(400), ..Overrides::default() };
    let (secs, f) = timed(&scene(more));
    row("photon", "16 spp, 4M caustic photons, k = 400".into(), secs, reference.error(&f));
}

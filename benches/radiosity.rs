//! Radiosity: the full solve of cornell-box at its default patch size,
//! and rendering its image (256², 4 spp) from the solution alone, as a
//! second camera would; the solve's shadow rays per second are printed
//! with it (form-factor visibility rays, the refinement's included).

use criterion::{Criterion, criterion_group, criterion_main};
use photon_render::integrator::{Integrator, Quiet};
use photon_render::radiosity::Solution;
use photon_render::scene::{Overrides, load};
use std::path::Path;
use std::time::Duration;

fn radiosity(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.toml");
    let o = Overrides { integrator: Some("radiosity".into()), spp: Some(4), ..Default::default() };
    let loaded = load(&path, &o).unwrap();
    let (scene, settings) = (&loaded.scene, &loaded.settings);
    let solved = Solution::solve(scene, &settings.radiosity, &|_| {}).unwrap();
    let st = solved.stats;
    println!(
        "cornell-box radiosity: {} faces, {} shots, {} faces refined into {} elements, {} rays in {:.2} s: {:.2} M rays/s",
        solved.patches.faces.len(),
        st.shots,
        st.refined,
        st.elements,
        st.rays,
        st.seconds,
        st.rays as f64 / st.seconds / 1e6
    );
    let mut g = c.benchmark_group("radiosity");
    g.sample_size(10).measurement_time(Duration::from_secs(30));
    g.bench_function("cornell-box solve", |b| b.iter(|| Solution::solve(scene, &settings.radiosity, &|_| {}).unwrap()));
    let mut integrator = Integrator::new(scene, settings.clone()).unwrap();
    if let Integrator::Radiosity(r) = &mut integrator {
        r.solution = Some(solved.clone());
    }
    g.bench_function("cornell-box render from the solution, 256² 4 spp", |b| {
        b.iter(|| photon_render::render::render_prepared(scene, &integrator, &Quiet).unwrap());
    });
    g.finish();
}

criterion_group!(benches, radiosity);
criterion_main!(benches);

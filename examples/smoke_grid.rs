//! Write the density grid of scenes/smoke.toml: a plume of smoke rising
//! from a source near the bottom of the unit box, widening and thinning
//! as it rises, broken up by a few octaves of smooth value noise. 64^3
//! vertices over [0, 1]^3, one float32 channel, Mitsuba's `.vol` layout
//! (the scene places and scales it).
//!
//! Deterministic (a fixed hash, no random state): `cargo run --release
//! --example smoke_grid -- scenes/smoke.vol` rewrites the shipped file
//! bit for bit.

use photon_render::math::Vec3;
use photon_render::medium::DensityGrid;

/// Vertices per axis.
const RES: usize = 64;

/// A hash of a lattice point to [0, 1).
fn hash(x: i32, y: i32, z: i32) -> f32 {
    let mut h = (x as u32).wrapping_mul(0x8da6_b343)
        ^ (y as u32).wrapping_mul(0xd816_3841)
        ^ (z as u32).wrapping_mul(0xcb1a_b31f);
    h ^= h >> 13;
    h = h.wrapping_mul(0x5bd1_e995);
    h ^= h >> 15;
    (h >> 8) as f32 / 16_777_216.0
}

/// Smooth value noise at `p` (trilinear between hashed lattice values,
/// with a smoothstep fade).
fn noise(p: Vec3) -> f32 {
    let i = p.floor();
    let f = p - i;
    let fade = f * f * (Vec3::splat(3.0) - 2.0 * f);
    let (x, y, z) = (i.x as i32, i.y as i32, i.z as i32);
    let mut sum = 0.0;
    for (dx, dy, dz) in [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (0, 0, 1), (1, 0, 1), (0, 1, 1), (1, 1, 1)] {
        let w = (if dx == 1 { fade.x } else { 1.0 - fade.x })
            * (if dy == 1 { fade.y } else { 1.0 - fade.y })
            * (if dz == 1 { fade.z } else { 1.0 - fade.z });
        sum += w * hash(x + dx, y + dy, z + dz);
    }
    sum
}

/// Four octaves of noise, in [0, 1).
fn turbulence(p: Vec3) -> f32 {
    let mut sum = 0.0;
    let mut amplitude = 0.5;
    let mut q = p;
    for _ in 0..4 {
        sum += amplitude * noise(q);
        q *= 2.03;
        amplitude *= 0.5;
    }
    sum / 0.9375
}

/// The plume's density at `p` in the unit box.
fn density(p: Vec3) -> f32 {
    let height = p.y;
    // The axis drifts sideways as the smoke rises.
    let axis = Vec3::new(0.5 + 0.12 * (3.0 * height).sin() * height, height, 0.5 + 0.08 * height);
    let width = 0.06 + 0.22 * height;
    let d = ((p.x - axis.x).powi(2) + (p.z - axis.z).powi(2)).sqrt();
    let warp = turbulence(p * 6.0 + Vec3::new(0.0, -2.0 * height, 0.0));
    let radial = (1.0 - (d / width) * (0.7 + 0.6 * warp)).max(0.0);
    let fade_in = ((height - 0.04) / 0.1).clamp(0.0, 1.0);
    let fade_out = ((0.97 - height) / 0.15).clamp(0.0, 1.0);
    let puffs = 0.4 + 1.2 * turbulence(p * 11.0 + Vec3::splat(7.3));
    (radial * radial * fade_in * fade_out * puffs * (1.2 - 0.6 * height)).max(0.0)
}

fn main() {
    let out = std::env::args().nth(1).unwrap_or_else(|| "scenes/smoke.vol".into());
    let mut data = Vec::with_capacity(RES * RES * RES);
    for z in 0..RES {
        for y in 0..RES {
            for x in 0..RES {
                let p = Vec3::new(x as f32, y as f32, z as f32) / (RES - 1) as f32;
                data.push(density(p));
            }
        }
    }
    let grid = DensityGrid { res: [RES; 3], data, bounds: (Vec3::ZERO, Vec3::ONE) };
    if let Err(e) = std::fs::write(&out, grid.to_vol_bytes()) {
        eprintln!("smoke_grid: {out}: {e}");
        std::process::exit(2);
    }
    let max = grid.data.iter().copied().fold(0.0, f32::max);
    println!("{out}: {RES}^3 densities, max {max:.3}");
}

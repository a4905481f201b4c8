//! The heterogeneous medium: a density grid (one float per lattice vertex,
//! read from Mitsuba's binary `.vol` format and placed in the scene by an
//! affine transform) times absorption and scattering scales, sampled by
//! delta tracking and measured by ratio tracking against majorants from a
//! coarse grid of maxima.
//!
//! The `.vol` layout (little-endian): the bytes `VOL` and the version 3;
//! an int32 encoding (1: float32); int32 resolutions x, y, z; an int32
//! channel count (1 here); six float32s for the box (min x, y, z, then max
//! x, y, z); then x * y * z * channels float32s, x fastest. The samples sit
//! at the lattice's vertices spanning the box, and the density between
//! them is trilinear (as Mitsuba 0.6 reads the format).
//!
//! Chromatic grids (sigma_t differing per channel) are tracked with one
//! grey majorant, the largest channel's, and at each tentative collision
//! the event (scatter, null, absorb) is chosen by the channels' mean
//! coefficients, each channel's weight correcting for it (spectral
//! tracking, Kutz et al. 2017): unbiased per channel, and in a grey medium
//! every weight is 1 (plain delta tracking).

use super::{FreeFlight, HenyeyGreenstein};
use crate::color::Rgb;
use crate::math::{Mat4, Ray, Vec3};
use crate::sampling::Rng;

/// Majorant cells per axis at most (fewer when the grid is coarser).
const MAJORANT_CELLS: usize = 16;

/// Below this transmittance, ratio tracking plays Russian roulette (keeps
/// it with probability 1/2 and doubles it): unbiased, and it spares the
/// tail of a dense medium.
const ROULETTE_BELOW: f32 = 0.05;

/// A density grid as the file holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct DensityGrid {
    /// Vertices per axis.
    pub res: [usize; 3],
    /// Densities, x fastest, then y, then z.
    pub data: Vec<f32>,
    /// The box the vertices span, in the file's coordinates.
    pub bounds: (Vec3, Vec3),
}

impl DensityGrid {
    /// Read a one-channel float32 `.vol` file.
    ///
    /// # Errors
    /// What is wrong with the bytes, in one line.
    pub fn from_vol_bytes(bytes: &[u8]) -> Result<Self, String> {
        if bytes.len() < 48 {
            return Err(format!("a .vol grid needs a 48-byte header; the file has {} bytes", bytes.len()));
        }
        if &bytes[..3] != b"VOL" {
            return Err("not a .vol grid (it does not start with the bytes VOL)".into());
        }
        if bytes[3] != 3 {
            return Err(format!("unsupported .vol version {} (3 is read)", bytes[3]));
        }
        let int = |i: usize| i32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        let float = |i: usize| f32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        let encoding = int(4);
        if encoding != 1 {
            return Err(format!("unsupported .vol encoding {encoding} (1, float32, is read)"));
        }
        let dims = [int(8), int(12), int(16)];
        if dims.iter().any(|&d| d <= 0) {
            return Err(format!("the grid's resolution must be positive on every axis, not {dims:?}"));
        }
        let channels = int(20);
        if channels != 1 {
            return Err(format!("a density grid has 1 channel, this one has {channels}"));
        }
        let lo = Vec3::new(float(24), float(28), float(32));
        let hi = Vec3::new(float(36), float(40), float(44));
        if !(lo.is_finite() && hi.is_finite() && lo.cmplt(hi).all()) {
            return Err(format!("the grid's box must be finite with min < max on every axis, not {lo} to {hi}"));
        }
        let res = dims.map(|d| d as usize);
        let count = res[0].checked_mul(res[1]).and_then(|n| n.checked_mul(res[2]));
        let need = count.and_then(|n| n.checked_mul(4)).and_then(|n| n.checked_add(48));
        let (Some(count), Some(need)) = (count, need) else {
            return Err(format!("the grid's resolution {dims:?} is too large"));
        };
        if bytes.len() != need {
            return Err(format!(
                "a {} x {} x {} grid of 1 channel needs {need} bytes; the file has {}",
                res[0],
                res[1],
                res[2],
                bytes.len()
            ));
        }
        let data: Vec<f32> = (0..count).map(|i| float(48 + 4 * i)).collect();
        if let Some(i) = data.iter().position(|d| !(d.is_finite() && *d >= 0.0)) {
            return Err(format!("density {} at sample {i} must be finite and >= 0", data[i]));
        }
        Ok(DensityGrid { res, data, bounds: (lo, hi) })
    }

    /// The grid as `.vol` bytes (what [`Self::from_vol_bytes`] reads).
    #[must_use]
    pub fn to_vol_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(48 + 4 * self.data.len());
        out.extend_from_slice(b"VOL\x03");
        out.extend_from_slice(&1i32.to_le_bytes());
        for r in self.res {
            out.extend_from_slice(&(r as i32).to_le_bytes());
        }
        out.extend_from_slice(&1i32.to_le_bytes());
        for v in [self.bounds.0, self.bounds.1] {
            for c in v.to_array() {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
        for d in &self.data {
            out.extend_from_slice(&d.to_le_bytes());
        }
        out
    }

    fn at(&self, x: usize, y: usize, z: usize) -> f32 {
        self.data[(z * self.res[1] + y) * self.res[0] + x]
    }

    /// The trilinear density at `u` in the unit cube of the box (0
    /// outside it).
    #[must_use]
    pub fn density(&self, u: Vec3) -> f32 {
        if !(u.cmpge(Vec3::ZERO).all() && u.cmple(Vec3::ONE).all()) {
            return 0.0;
        }
        let mut i0 = [0usize; 3];
        let mut f = [0f32; 3];
        for a in 0..3 {
            let n = self.res[a];
            if n > 1 {
                let x = u[a] * (n - 1) as f32;
                let i = (x as usize).min(n - 2);
                i0[a] = i;
                f[a] = x - i as f32;
            }
        }
        let i1 = [0, 1, 2].map(|a| (i0[a] + 1).min(self.res[a] - 1));
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let plane = |z: usize| {
            let y0 = lerp(self.at(i0[0], i0[1], z), self.at(i1[0], i0[1], z), f[0]);
            let y1 = lerp(self.at(i0[0], i1[1], z), self.at(i1[0], i1[1], z), f[0]);
            lerp(y0, y1, f[1])
        };
        lerp(plane(i0[2]), plane(i1[2]), f[2])
    }

    /// The largest density over the part of the box between unit-cube
    /// coordinates `lo` and `hi` along each axis: the vertices whose
    /// trilinear support touches it.
    fn max_over(&self, lo: [f64; 3], hi: [f64; 3]) -> f32 {
        let range = |a: usize| {
            let n = (self.res[a] - 1) as f64;
            let first = (lo[a] * n).floor().max(0.0) as usize;
            let last = ((hi[a] * n).ceil() as usize).min(self.res[a] - 1);
            first..=last
        };
        let mut m = 0.0f32;
        for z in range(2) {
            for y in range(1) {
                for x in range(0) {
                    m = m.max(self.at(x, y, z));
                }
            }
        }
        m
    }
}

/// A grid medium placed in the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMedium {
    /// The densities.
    pub grid: DensityGrid,
    /// Absorption per scene unit at density 1.
    pub sigma_a: Rgb,
    /// Scattering per scene unit at density 1.
    pub sigma_s: Rgb,
    /// The phase function.
    pub phase: HenyeyGreenstein,
    /// Scene coordinates to the box's unit cube.
    to_unit: Mat4,
    /// Majorant cells per axis.
    cells: [usize; 3],
    /// The largest density in each majorant cell, x fastest.
    majorants: Vec<f32>,
}

impl GridMedium {
    /// The grid placed by `transform` (file coordinates to scene), its
    /// densities scaled by `sigma_a` and `sigma_s`. The transform must be
    /// invertible (the loader checks).
    #[must_use]
    pub fn new(grid: DensityGrid, sigma_a: Rgb, sigma_s: Rgb, phase: HenyeyGreenstein, transform: Mat4) -> Self {
        let (lo, hi) = grid.bounds;
        let box_to_unit = Mat4::from_scale(1.0 / (hi - lo)) * Mat4::from_translation(-lo);
        let to_unit = box_to_unit * transform.inverse();
        let cells = grid.res.map(|n| n.saturating_sub(1).clamp(1, MAJORANT_CELLS));
        let mut majorants = Vec::with_capacity(cells[0] * cells[1] * cells[2]);
        for z in 0..cells[2] {
            for y in 0..cells[1] {
                for x in 0..cells[0] {
                    let c = [x, y, z];
                    let lo = [0, 1, 2].map(|a| c[a] as f64 / cells[a] as f64);
                    let hi = [0, 1, 2].map(|a| (c[a] + 1) as f64 / cells[a] as f64);
                    majorants.push(grid.max_over(lo, hi));
                }
            }
        }
        GridMedium { grid, sigma_a, sigma_s, phase, to_unit, cells, majorants }
    }

    /// The density at scene point `p`.
    #[must_use]
    pub fn density(&self, p: Vec3) -> f32 {
        self.grid.density(self.to_unit.transform_point3(p))
    }

    /// The grey majorant per unit density: the largest channel of sigma_t.
    fn majorant_scale(&self) -> f32 {
        (self.sigma_a + self.sigma_s).max_element()
    }

    /// The stretch of `ray` between its origin and `t_max` inside the
    /// grid's box, if any.
    #[must_use]
    pub fn clip(&self, ray: &Ray, t_max: f32) -> Option<(f32, f32)> {
        let o = self.to_unit.transform_point3(ray.origin);
        let d = self.to_unit.transform_vector3(ray.dir);
        let (mut t0, mut t1) = (0.0f32, t_max);
        for a in 0..3 {
            if d[a] == 0.0 {
                if o[a] < 0.0 || o[a] > 1.0 {
                    return None;
                }
                continue;
            }
            let (ta, tb) = ((0.0 - o[a]) / d[a], (1.0 - o[a]) / d[a]);
            t0 = t0.max(ta.min(tb));
            t1 = t1.min(ta.max(tb));
        }
        (t0 < t1).then_some((t0, t1))
    }

    /// Visit the majorant cells `ray` crosses before `t_max`, in order:
    /// `visit(t_enter, t_exit, largest density)` returns false to stop.
    fn walk_cells(&self, ray: &Ray, t_max: f32, mut visit: impl FnMut(f32, f32, f32) -> bool) {
        let Some((t0, t1)) = self.clip(ray, t_max) else { return };
        let o = self.to_unit.transform_point3(ray.origin);
        // Not normalised: distances along it are the scene ray's.
        let d = self.to_unit.transform_vector3(ray.dir);
        let p = o + d * t0;
        let mut cell = [0i64; 3];
        let mut step = [0i64; 3];
        let mut next = [f32::INFINITY; 3];
        let mut delta = [f32::INFINITY; 3];
        for a in 0..3 {
            let n = self.cells[a] as f32;
            cell[a] = ((p[a] * n).floor() as i64).clamp(0, self.cells[a] as i64 - 1);
            if d[a] > 0.0 {
                step[a] = 1;
                next[a] = t0 + ((cell[a] + 1) as f32 / n - p[a]) / d[a];
                delta[a] = 1.0 / (n * d[a]);
            } else if d[a] < 0.0 {
                step[a] = -1;
                next[a] = t0 + (cell[a] as f32 / n - p[a]) / d[a];
                delta[a] = -1.0 / (n * d[a]);
            }
        }
        let mut t = t0;
        loop {
            let a = if next[0] <= next[1] && next[0] <= next[2] {
                0
            } else if next[1] <= next[2] {
                1
            } else {
                2
            };
            let exit = next[a].min(t1);
            let index = (cell[2] as usize * self.cells[1] + cell[1] as usize) * self.cells[0] + cell[0] as usize;
            if exit > t && !visit(t, exit, self.majorants[index]) {
                return;
            }
            if exit >= t1 {
                return;
            }
            t = exit;
            cell[a] += step[a];
            if cell[a] < 0 || cell[a] >= self.cells[a] as i64 {
                return;
            }
            next[a] += delta[a];
        }
    }

    /// The tentative collisions along `ray` before `t_max`: distances drawn
    /// against each majorant cell's majorant in turn, in order, each passed
    /// to `collide(t, density there, majorant, rng)` until it returns
    /// false. Both trackers below are this walk with a rule per collision.
    fn tentative_collisions(
        &self,
        ray: &Ray,
        t_max: f32,
        rng: &mut Rng,
        mut collide: impl FnMut(f32, f32, f32, &mut Rng) -> bool,
    ) {
        let scale = self.majorant_scale();
        self.walk_cells(ray, t_max, |enter, exit, densest| {
            let m = densest * scale;
            if m <= 0.0 {
                return true;
            }
            let mut t = enter;
            loop {
                t -= (1.0 - rng.f32()).ln() / m;
                if t >= exit {
                    return true;
                }
                if !collide(t, self.density(ray.at(t)), m, rng) {
                    return false;
                }
            }
        });
    }

    /// Delta (spectral) tracking along `ray` up to `t_max`: see the module
    /// doc. An absorption returns weight 0.
    pub fn sample_distance(&self, ray: &Ray, t_max: f32, rng: &mut Rng) -> FreeFlight {
        let sigma_t = self.sigma_a + self.sigma_s;
        let mut weight = Rgb::ONE;
        let mut event = None;
        self.tentative_collisions(ray, t_max, rng, |t, density, m, rng| {
            let ss = self.sigma_s * density;
            let sn = (Rgb::splat(m) - sigma_t * density).max(Rgb::ZERO);
            let (mean_s, mean_n) = (ss.element_sum() / 3.0, sn.element_sum() / 3.0);
            let u = rng.f32() * m;
            if u < mean_s {
                weight *= ss / mean_s;
                event = Some(FreeFlight { t, scattered: true, f: weight, pdf: Rgb::ONE });
                return false;
            }
            if u < mean_s + mean_n {
                weight *= sn / mean_n;
                return true;
            }
            event = Some(FreeFlight { t, scattered: false, f: Rgb::ZERO, pdf: Rgb::ONE });
            false
        });
        event.unwrap_or(FreeFlight { t: t_max, scattered: false, f: weight, pdf: Rgb::ONE })
    }

    /// Ratio tracking along `ray` up to `t_max`: an unbiased estimate of
    /// the transmittance per channel.
    pub fn transmittance(&self, ray: &Ray, t_max: f32, rng: &mut Rng) -> Rgb {
        let sigma_t = self.sigma_a + self.sigma_s;
        let mut tr = Rgb::ONE;
        self.tentative_collisions(ray, t_max, rng, |_, density, m, rng| {
            tr *= (Rgb::ONE - sigma_t * (density / m)).max(Rgb::ZERO);
            if tr.max_element() < ROULETTE_BELOW {
                if rng.f32() < 0.5 {
                    tr = Rgb::ZERO;
                    return false;
                }
                tr *= 2.0;
            }
            true
        });
        tr
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pass;

    fn grid(res: [usize; 3], f: impl Fn(usize, usize, usize) -> f32) -> DensityGrid {
        let mut data = Vec::new();
        for z in 0..res[2] {
            for y in 0..res[1] {
                for x in 0..res[0] {
                    data.push(f(x, y, z));
                }
            }
        }
        DensityGrid { res, data, bounds: (Vec3::splat(-1.0), Vec3::splat(1.0)) }
    }

    fn stats(v: &[f64]) -> (f64, f64) {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
        (mean, (var / v.len() as f64).sqrt())
    }

    #[test]
    fn vol_files_round_trip_and_bad_ones_say_why() {
        let g = grid([3, 4, 5], |x, y, z| (x + 10 * y + 100 * z) as f32);
        let bytes = g.to_vol_bytes();
        assert_eq!(DensityGrid::from_vol_bytes(&bytes).unwrap(), g);
        assert!(DensityGrid::from_vol_bytes(&bytes[..40]).unwrap_err().contains("48-byte header"));
        assert!(DensityGrid::from_vol_bytes(&bytes[..bytes.len() - 4]).unwrap_err().contains("needs 288 bytes"));
        let mut two = bytes.clone();
        two[20] = 2;
        assert!(DensityGrid::from_vol_bytes(&two).unwrap_err().contains("1 channel"));
        let mut neg = bytes.clone();
        neg[48..52].copy_from_slice(&(-1.0f32).to_le_bytes());
        assert!(DensityGrid::from_vol_bytes(&neg).unwrap_err().contains("must be finite and >= 0"));
        assert!(DensityGrid::from_vol_bytes(b"PLY\x03").unwrap_err().contains("48-byte"));
    }

    #[test]
    fn density_is_trilinear_between_vertices() {
        // Linear in x: trilinear interpolation reproduces it exactly.
        let g = grid([5, 2, 3], |x, _, _| x as f32);
        assert!((g.density(Vec3::new(0.3, 0.7, 0.2)) - 1.2).abs() < 1e-5);
        assert_eq!(g.density(Vec3::new(1.0, 1.0, 1.0)), 4.0);
        assert_eq!(g.density(Vec3::new(1.01, 0.5, 0.5)), 0.0);
    }

    /// Delta tracking in a grid of density 1 along the ray (a majorant
    /// twice that, from a bright row of vertices next to it) scatters before L
    /// with the weights of the closed form: sigma_s / sigma_t (1 -
    /// e^(-sigma_t L)) for scatterings, e^(-sigma_t L) for passings, per
    /// channel, chromatic coefficients included; and ratio tracking's mean
    /// is e^(-sigma_t L). Tolerance: 5 standard errors.
    #[test]
    fn delta_and_ratio_tracking_match_a_constant_grid() {
        let g = grid([9, 9, 9], |_, y, _| if y == 5 { 2.0 } else { 1.0 });
        let m = GridMedium::new(
            g,
            Rgb::new(0.3, 0.1, 0.6),
            Rgb::new(0.9, 0.4, 0.2),
            HenyeyGreenstein { g: 0.0 },
            Mat4::IDENTITY,
        );
        let st = m.sigma_a + m.sigma_s;
        // A ray along x through the middle of the box, on the vertex row
        // y = 4 (density exactly 1; the bright row y = 5 is in its cells).
        let ray = Ray::new(Vec3::new(-1.5, 0.0, 0.0), Vec3::X);
        let l = 1.8; // from x = -1.5 to 0.3: 1.3 units inside the box
        let inside = 1.3f64;
        let mut rng = Rng::new(41, Pass::Test, 0, 0);
        let n = 200_000;
        let (mut scat, mut pass, mut ratio) = (vec![Vec::new(); 3], vec![Vec::new(); 3], vec![Vec::new(); 3]);
        for _ in 0..n {
            let f = m.sample_distance(&ray, l, &mut rng);
            let tr = m.transmittance(&ray, l, &mut rng);
            for c in 0..3 {
                scat[c].push(if f.scattered { f64::from(f.weight()[c]) } else { 0.0 });
                pass[c].push(if f.scattered { 0.0 } else { f64::from(f.weight()[c]) });
                ratio[c].push(f64::from(tr[c]));
            }
            if f.scattered {
                assert!(f.t > 0.5 - 1e-4 && f.t < l, "scattered at {} outside the box", f.t);
            }
        }
        for c in 0..3 {
            let (stc, ssc) = (f64::from(st[c]), f64::from(m.sigma_s[c]));
            let expect_pass = (-stc * inside).exp();
            let expect_scat = ssc / stc * (1.0 - expect_pass);
            for (name, v, expect) in [
                ("scattered", &scat[c], expect_scat),
                ("passed", &pass[c], expect_pass),
                ("ratio", &ratio[c], expect_pass),
            ] {
                let (mean, se) = stats(v);
                assert!((mean - expect).abs() < 5.0 * se + 1e-9, "channel {c} {name}: {mean} +- {se} vs {expect}");
            }
        }
    }

    /// The majorant walk covers a transformed grid: a box scaled by 2 and
    /// moved, crossed diagonally, gives the transmittance of the distance
    /// inside it.
    #[test]
    fn transformed_grids_are_crossed_over_their_scene_box() {
        let g = grid([4, 4, 4], |_, _, _| 1.0);
        let transform = Mat4::from_translation(Vec3::new(5.0, 0.0, 0.0)) * Mat4::from_scale(Vec3::splat(2.0));
        let m = GridMedium::new(g, Rgb::splat(0.25), Rgb::ZERO, HenyeyGreenstein { g: 0.0 }, transform);
        assert_eq!(m.density(Vec3::new(6.9, 1.9, -1.9)), 1.0);
        assert_eq!(m.density(Vec3::new(2.9, 0.0, 0.0)), 0.0);
        let ray = Ray::new(Vec3::new(0.0, 0.0, 0.0), Vec3::X);
        let mut rng = Rng::new(42, Pass::Test, 0, 0);
        let n = 100_000;
        let v: Vec<f64> = (0..n).map(|_| f64::from(m.transmittance(&ray, 100.0, &mut rng).x)).collect();
        let (mean, se) = stats(&v);
        let expect = (-0.25f64 * 4.0).exp();
        assert!((mean - expect).abs() < 5.0 * se, "{mean} +- {se} vs {expect}");
    }
}

//! Measured isotropic BRDFs in the MERL binary format (Matusik et al.
//! 2003): three int32 dimensions (theta_h, theta_d, phi_d; 90 x 90 x 180 in
//! the database), then the red, green and blue tables as doubles, scaled by
//! 1/1500, 1.15/1500 and 1.66/1500. theta_h is indexed non-linearly
//! (sqrt(theta_h / (pi/2))), theta_d linearly over [0, pi/2], phi_d over
//! [0, pi) (reciprocity folds it). Negative entries (unmeasured) read as 0.
//! Other dimensions are accepted with the same index mapping, so tests can
//! write small files.
//!
//! Sampling uses a table built at load time: for 16 bins of cos theta_o, a
//! piecewise-constant distribution over (cos theta_i, phi_i - phi_o) in
//! 24 x 48 cells, proportional to the BRDF's luminance times cos theta_i at
//! the cell centres (plus a floor, so every direction can be drawn).

use super::{BsdfSample, Lobe, Shading};
use crate::color::{Rgb, luminance};
use crate::math::{Frame, Vec2, Vec3};
use std::f32::consts::{FRAC_PI_2, PI};

const SCALE: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];
const BINS_O: usize = 16;
const BINS_COS: usize = 24;
const BINS_PHI: usize = 48;

/// A measured BRDF and its sampling table.
#[derive(Debug, Clone)]
pub struct Measured {
    dims: [usize; 3],
    data: Vec<Rgb>,
    /// Per theta_o bin: cumulative cell weights (normalised).
    cdf: Vec<Vec<f32>>,
}

/// Local (z = normal) directions to the table index.
fn index(dims: [usize; 3], wi: Vec3, wo: Vec3) -> Option<usize> {
    let h = (wi + wo).try_normalize()?;
    let theta_h = h.z.clamp(-1.0, 1.0).acos();
    let phi_h = h.y.atan2(h.x);
    // The difference vector: wi in the frame where h is the pole.
    let d = rotate_y(rotate_z(wi, -phi_h), -theta_h);
    let theta_d = d.z.clamp(-1.0, 1.0).acos();
    let mut phi_d = d.y.atan2(d.x);
    if phi_d < 0.0 {
        phi_d += PI;
    }
    let bin = |x: f32, n: usize| ((x * n as f32) as usize).min(n - 1);
    let ih = bin((theta_h / FRAC_PI_2).max(0.0).sqrt(), dims[0]);
    let id = bin(theta_d / FRAC_PI_2, dims[1]);
    let ip = bin(phi_d / PI, dims[2]);
    Some(ip + dims[2] * (id + dims[1] * ih))
}

fn rotate_z(v: Vec3, a: f32) -> Vec3 {
    let (s, c) = a.sin_cos();
    Vec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

fn rotate_y(v: Vec3, a: f32) -> Vec3 {
    let (s, c) = a.sin_cos();
    Vec3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z)
}

/// Encode BRDF `f(wi, wo)` (local directions) as a MERL file of `dims`,
/// sampled at the cells' centres; cells with a direction below the horizon
/// hold -1, as in the database.
#[must_use]
pub fn encode(dims: [usize; 3], f: impl Fn(Vec3, Vec3) -> Rgb) -> Vec<u8> {
    let n = dims[0] * dims[1] * dims[2];
    let mut tables = vec![vec![-1.0f64; n]; 3];
    for ih in 0..dims[0] {
        let t = (ih as f32 + 0.5) / dims[0] as f32;
        let theta_h = t * t * FRAC_PI_2;
        for id in 0..dims[1] {
            let theta_d = (id as f32 + 0.5) / dims[1] as f32 * FRAC_PI_2;
            for ip in 0..dims[2] {
                let phi_d = (ip as f32 + 0.5) / dims[2] as f32 * PI;
                let d = Vec3::new(theta_d.sin() * phi_d.cos(), theta_d.sin() * phi_d.sin(), theta_d.cos());
                let wi = rotate_y(d, theta_h);
                let wo = rotate_y(Vec3::new(-d.x, -d.y, d.z), theta_h);
                if wi.z > 0.0 && wo.z > 0.0 {
                    let v = f(wi, wo);
                    let i = ip + dims[2] * (id + dims[1] * ih);
                    for c in 0..3 {
                        tables[c][i] = f64::from(v[c]) / SCALE[c];
                    }
                }
            }
        }
    }
    let mut bytes = Vec::with_capacity(12 + 24 * n);
    for d in dims {
        bytes.extend_from_slice(&(d as i32).to_le_bytes());
    }
    for t in &tables {
        for v in t {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    bytes
}

impl Measured {
    /// Read a MERL file's bytes.
    ///
    /// # Errors
    /// A message when the header or the size is wrong.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        if bytes.len() < 12 {
            return Err("too short for a MERL header".into());
        }
        let dim = |i: usize| i32::from_le_bytes([bytes[4 * i], bytes[4 * i + 1], bytes[4 * i + 2], bytes[4 * i + 3]]);
        let dims = [dim(0), dim(1), dim(2)];
        if dims.iter().any(|&d| !(1..=1024).contains(&d)) {
            return Err(format!("implausible MERL dimensions {dims:?}"));
        }
        let dims = dims.map(|d| d as usize);
        let n = dims[0] * dims[1] * dims[2];
        if bytes.len() != 12 + 24 * n {
            return Err(format!("a MERL file of {dims:?} has {} bytes, this one {}", 12 + 24 * n, bytes.len()));
        }
        let value = |c: usize, i: usize| {
            let o = 12 + 8 * (c * n + i);
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[o..o + 8]);
            let v = f64::from_le_bytes(b) * SCALE[c];
            if v.is_finite() && v > 0.0 { v as f32 } else { 0.0 }
        };
        let data = (0..n).map(|i| Rgb::new(value(0, i), value(1, i), value(2, i))).collect();
        let mut m = Measured { dims, data, cdf: Vec::new() };
        m.cdf = (0..BINS_O).map(|b| m.build_cdf(b)).collect();
        Ok(m)
    }

    /// The BRDF at local directions (z = normal).
    #[must_use]
    pub fn lookup(&self, wi: Vec3, wo: Vec3) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::ZERO;
        }
        index(self.dims, wi, wo).map_or(Rgb::ZERO, |i| self.data[i])
    }

    /// wo of theta_o bin `b` (at its centre, azimuth 0).
    fn wo_of_bin(b: usize) -> Vec3 {
        let c = (b as f32 + 0.5) / BINS_O as f32;
        Vec3::new((1.0 - c * c).sqrt(), 0.0, c)
    }

    /// Cell (cos theta_i, phi) to a local direction at azimuth offset `phi0`.
    fn cell_dir(cos: f32, phi: f32) -> Vec3 {
        let s = (1.0 - cos * cos).max(0.0).sqrt();
        Vec3::new(s * phi.cos(), s * phi.sin(), cos)
    }

    fn build_cdf(&self, b: usize) -> Vec<f32> {
        let wo = Self::wo_of_bin(b);
        let mut w: Vec<f64> = Vec::with_capacity(BINS_COS * BINS_PHI);
        for ic in 0..BINS_COS {
            let cos = (ic as f32 + 0.5) / BINS_COS as f32;
            for ip in 0..BINS_PHI {
                let phi = (ip as f32 + 0.5) / BINS_PHI as f32 * 2.0 * PI;
                w.push(f64::from(luminance(self.lookup(Self::cell_dir(cos, phi), wo)).max(0.0) * cos));
            }
        }
        // A floor of 5 % of the mean keeps every direction reachable.
        let mean = w.iter().sum::<f64>() / w.len() as f64;
        let floor = if mean > 0.0 { 0.05 * mean } else { 1.0 };
        let total: f64 = w.iter().map(|x| x + floor).sum();
        let mut acc = 0.0;
        w.iter()
            .map(|x| {
                acc += x + floor;
                (acc / total) as f32
            })
            .collect()
    }

    fn bin_of(cos_o: f32) -> usize {
        ((cos_o * BINS_O as f32) as usize).min(BINS_O - 1)
    }

    /// Density (solid angle) of drawing local `wi` for local `wo`.
    fn local_pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let cdf = &self.cdf[Self::bin_of(wo.z)];
        let mut dphi = wi.y.atan2(wi.x) - wo.y.atan2(wo.x);
        if dphi < 0.0 {
            dphi += 2.0 * PI;
        }
        let ic = ((wi.z * BINS_COS as f32) as usize).min(BINS_COS - 1);
        let ip = ((dphi / (2.0 * PI) * BINS_PHI as f32) as usize).min(BINS_PHI - 1);
        let cell = ic * BINS_PHI + ip;
        let p = cdf[cell] - if cell == 0 { 0.0 } else { cdf[cell - 1] };
        // Each cell spans 1/BINS_COS in cos theta and 2 pi / BINS_PHI in phi.
        p * (BINS_COS * BINS_PHI) as f32 / (2.0 * PI)
    }

    fn local(sh: &Shading, wo: Vec3) -> Frame {
        Frame::from_normal(sh.facing(wo))
    }

    pub(super) fn eval(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> Rgb {
        if !sh.same_side(wo, wi) {
            return Rgb::ZERO;
        }
        let f = Self::local(sh, wo);
        self.lookup(f.to_local(wi), f.to_local(wo))
    }

    pub(super) fn pdf(&self, sh: &Shading, wo: Vec3, wi: Vec3) -> f32 {
        if !sh.same_side(wo, wi) {
            return 0.0;
        }
        let f = Self::local(sh, wo);
        self.local_pdf(f.to_local(wi), f.to_local(wo))
    }

    pub(super) fn sample(&self, sh: &Shading, wo: Vec3, u: Vec2, u_cell: f32) -> Option<BsdfSample> {
        let frame = Self::local(sh, wo);
        let wol = frame.to_local(wo);
        if wol.z <= 0.0 {
            return None;
        }
        let cdf = &self.cdf[Self::bin_of(wol.z)];
        let cell = cdf.partition_point(|&c| c <= u_cell).min(cdf.len() - 1);
        let (ic, ip) = (cell / BINS_PHI, cell % BINS_PHI);
        let cos = ((ic as f32 + u.x) / BINS_COS as f32).clamp(1e-6, 1.0);
        let phi = (ip as f32 + u.y) / BINS_PHI as f32 * 2.0 * PI + wol.y.atan2(wol.x);
        let wi = frame.to_world(Self::cell_dir(cos, phi));
        let pdf = self.pdf(sh, wo, wi);
        if pdf <= 0.0 {
            return None;
        }
        let weight = self.eval(sh, wo, wi) * (wi.dot(frame.z).abs() / pdf);
        Some(BsdfSample { wi, weight, pdf, lobe: Lobe::GLOSSY_REFLECTION, radiance_scale: 1.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth analytic BRDF: Lambert plus a Blinn-style lobe in theta_h.
    fn analytic(wi: Vec3, wo: Vec3) -> Rgb {
        let h = (wi + wo).normalize();
        Rgb::new(0.2, 0.3, 0.4) / PI + Rgb::splat(0.3) * h.z.max(0.0).powi(8)
    }

    #[test]
    fn a_written_file_reads_back() {
        let bytes = encode([32, 32, 64], analytic);
        let m = Measured::from_bytes(&bytes).unwrap();
        let mut rng = crate::sampling::Rng::new(0, crate::sampling::Pass::Test, 0, 0);
        for _ in 0..2000 {
            let wi = crate::sampling::cosine_hemisphere(rng.vec2());
            let wo = crate::sampling::cosine_hemisphere(rng.vec2());
            if wi.z < 0.05 || wo.z < 0.05 {
                continue;
            }
            let (got, want) = (m.lookup(wi, wo), analytic(wi, wo));
            // Piecewise-constant cells of this size move the lobe by at
            // most ~15 % of its value at cos^8 theta_h.
            assert!((got - want).abs().max_element() < 0.15 * want.max_element() + 1e-3, "{got} vs {want}");
        }
        assert!(Measured::from_bytes(&bytes[..bytes.len() - 8]).is_err());
        assert!(Measured::from_bytes(&[0; 5]).is_err());
    }

    #[test]
    fn sampling_pdf_reciprocity_and_energy() {
        let m =
            super::super::Material::Measured(Box::new(Measured::from_bytes(&encode([32, 32, 64], analytic)).unwrap()));
        // The test grid matches the sampling table's cells (24 cos bins over
        // the upper hemisphere, 48 in phi, wo at azimuth 0), so the
        // piecewise-constant pdf integrates exactly.
        super::super::test_support::check_all(&m, (2 * BINS_COS, BINS_PHI));
    }
}

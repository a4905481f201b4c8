//! Cutting a scene's diffuse surfaces into patches: quads into grids of
//! parallelograms no wider than the patch size, spheres into zones of
//! equal area (equal steps of cos theta about the world's z axis, equal
//! steps of phi), mesh triangles each into n^2 similar triangles (one n
//! per mesh, so that neighbours' lattice points meet). Each
//! patch has two faces, one per side, each with its own radiosity: a wall
//! lit on one side is dark on the other, and a sphere seen from inside
//! has an inside. Mirrors, glass and null boundaries get no patches (the
//! first two block the shooting, the last is passed). A camera ray's hit
//! finds its face ([`Patches::face_at`]) and where on it, for the
//! display to interpolate (`display.rs`).

use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::material::{Conductor, Material};
use crate::math::{Ray, Vec2, Vec3};
use crate::scene::{Hit, Scene};
use crate::shape::Geometry;
use std::f32::consts::PI;

/// Where a face lies, for sampling points on it.
#[derive(Debug, Clone, Copy)]
pub enum Extent {
    /// The parallelogram o + s u + t v.
    Parallelogram {
        /// Corner.
        o: Vec3,
        /// First edge.
        u: Vec3,
        /// Second edge.
        v: Vec3,
    },
    /// A triangle.
    Triangle([Vec3; 3]),
    /// A sphere's zone: cos theta in [z1, z0], phi in [phi0, phi1].
    Zone {
        /// The sphere's centre.
        center: Vec3,
        /// Its radius.
        radius: f32,
        /// Upper cos theta.
        z0: f32,
        /// Lower cos theta.
        z1: f32,
        /// First phi.
        phi0: f32,
        /// Last phi.
        phi1: f32,
    },
}

/// One side of a patch.
#[derive(Debug, Clone, Copy)]
pub struct Face {
    /// Centre.
    pub center: Vec3,
    /// Unit normal on this side (at the centre).
    pub normal: Vec3,
    /// Area.
    pub area: f32,
    /// Diffuse reflectance.
    pub rho: Rgb,
    /// Exitance it emits (pi times the shape's emitted radiance, on the
    /// emitting side).
    pub emission: Rgb,
    /// The primitive slot its rays leave from.
    pub prim: u32,
    /// The shape it lies on.
    pub shape: u32,
    /// Its corners (the last repeated for a triangle), in order around it.
    pub corners: [Vec3; 4],
    /// Where it lies.
    pub extent: Extent,
}

impl Face {
    /// The point of parameters `u` in [0, 1)^2, uniform over its area.
    #[must_use]
    pub fn point(&self, u: Vec2) -> Vec3 {
        match self.extent {
            Extent::Parallelogram { o, u: eu, v: ev } => o + u.x * eu + u.y * ev,
            Extent::Triangle([a, b, c]) => {
                let t = crate::sampling::uniform_triangle(u);
                a + t.x * (b - a) + t.y * (c - a)
            }
            Extent::Zone { center, radius, z0, z1, phi0, phi1 } => {
                let z = z0 + (z1 - z0) * u.x;
                let phi = phi0 + (phi1 - phi0) * u.y;
                let r = (1.0 - z * z).max(0.0).sqrt();
                center + radius * Vec3::new(r * phi.cos(), r * phi.sin(), z)
            }
        }
    }

    /// Element (`a`, `b`) of the `m` x `m` that cut a parallelogram or a
    /// zone into equal areas (`a` along its first parameter); `None` for
    /// a triangle.
    #[must_use]
    pub fn part(&self, a: u32, b: u32, m: u32) -> Option<Face> {
        let (a0, b0, step) = (a as f32 / m as f32, b as f32 / m as f32, 1.0 / m as f32);
        let extent = match self.extent {
            Extent::Parallelogram { o, u, v } => {
                Extent::Parallelogram { o: o + a0 * u + b0 * v, u: u * step, v: v * step }
            }
            Extent::Zone { center, radius, z0, z1, phi0, phi1 } => Extent::Zone {
                center,
                radius,
                z0: z0 + (z1 - z0) * a0,
                z1: z0 + (z1 - z0) * (a0 + step),
                phi0: phi0 + (phi1 - phi0) * b0,
                phi1: phi0 + (phi1 - phi0) * (b0 + step),
            },
            Extent::Triangle(_) => return None,
        };
        let probe = Face { extent, ..*self };
        let center = probe.point(Vec2::splat(0.5));
        let normal = match extent {
            Extent::Zone { center: c, radius, .. } => (center - c) / radius * self.normal.dot(self.center - c).signum(),
            _ => self.normal,
        };
        let mut corners = [Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y].map(|u| probe.point(u));
        if matches!(extent, Extent::Zone { .. }) {
            corners.swap(1, 3);
        }
        if self.normal.dot((corners[1] - corners[0]).cross(corners[2] - corners[0])) < 0.0 {
            corners.reverse();
        }
        Some(Face { center, normal, area: self.area / (m * m) as f32, corners, ..probe })
    }

    /// A shadow ray leaving its centre along `dir`.
    #[must_use]
    pub fn ray(&self, dir: Vec3) -> Ray {
        Ray { from_prim: self.prim, ..Ray::new(self.center, dir) }
    }
}

/// How one shape's faces are laid out.
#[derive(Debug, Clone)]
enum Layout {
    /// No faces (mirror, glass, null boundary).
    None,
    /// An nu x nv grid of patches (quads over (s, t); spheres over
    /// ((1 - cos theta) / 2, phi / 2 pi), wrapping in phi): front faces from
    /// `first`, back faces after them.
    Grid { nu: u32, nv: u32, first: u32, wrap: bool },
    /// Mesh triangles, each cut into n^2: triangle k's faces start at
    /// `first[k]` (front) and `first[k] + n^2` (back).
    Mesh { n: Vec<u32>, first: Vec<u32> },
}

/// A scene's faces.
#[derive(Debug, Clone)]
pub struct Patches {
    /// Every face.
    pub faces: Vec<Face>,
    /// A fingerprint of the faces' places, sizes and colours (a stored
    /// solution must match it).
    pub fingerprint: u64,
    layouts: Vec<Layout>,
}

/// Most faces a scene may be cut into.
pub const MAX_FACES: usize = 1 << 22;

impl Patches {
    /// Cut `scene` into patches no wider than `size`.
    ///
    /// # Errors
    /// A material radiosity cannot solve (glossy, measured, translucent),
    /// media, or more than [`MAX_FACES`] faces.
    pub fn build(scene: &Scene, size: f32) -> Result<Self> {
        let refuse = |i: usize, what: &str| {
            let (name, at) = &scene.material_names[i];
            Error::Scene {
                file: scene.file.clone(),
                at: *at,
                msg: format!(
                    "materials.{name}.type: the radiosity integrator solves diffuse surfaces and ray-traces mirrors \
                     and glass; \"{what}\" is neither (use integrator = \"path\" or \"photon\")"
                ),
            }
        };
        if !scene.media.is_empty() {
            return Err(Error::Scene {
                file: scene.file.clone(),
                at: None,
                msg: "media: the radiosity integrator does not render participating media".into(),
            });
        }
        let mut faces = Vec::new();
        let mut layouts = Vec::new();
        for (k, (shape, geometry)) in scene.shapes.iter().zip(&scene.geometry).enumerate() {
            let m = shape.material as usize;
            let rho = match &scene.materials[m] {
                Material::Diffuse(d) => scene.mean_albedo(m).unwrap_or(d.albedo),
                // A smooth metal is traced as a mirror is.
                Material::Mirror(_)
                | Material::Dielectric(_)
                | Material::Interface
                | Material::Conductor(Conductor { dist: None, .. }) => {
                    if shape.emission.is_some() {
                        let (name, at) = &scene.material_names[m];
                        return Err(Error::Scene {
                            file: scene.file.clone(),
                            at: *at,
                            msg: format!(
                                "materials.{name}: an emitting mirror or glass has no patches to shoot from in a \
                                 radiosity solution (make the emitter diffuse, or use another integrator)"
                            ),
                        });
                    }
                    layouts.push(Layout::None);
                    continue;
                }
                Material::CookTorrance(_) => return Err(refuse(m, "cook-torrance")),
                Material::Ward(_) => return Err(refuse(m, "ward")),
                Material::Measured(_) => return Err(refuse(m, "measured")),
                Material::Subsurface(_) => return Err(refuse(m, "subsurface")),
                Material::RoughDielectric(_) => return Err(refuse(m, "rough glass")),
                Material::Conductor(_) => return Err(refuse(m, "rough conductor")),
            };
            let emission = shape.emission.unwrap_or(Rgb::ZERO) * PI;
            let slot = |index: u32| scene.accel().slot_of(k as u32, index);
            // Count first, in u64, so a tiny patch size is refused before
            // anything is allocated.
            let count: u64 = match geometry {
                Geometry::Quad(q) => 2 * u64::from(cells(q.u.length(), size)) * u64::from(cells(q.v.length(), size)),
                Geometry::Sphere(s) => 4 * u64::from(zones(s.radius, size)).pow(2),
                Geometry::Mesh(mesh) => 2 * u64::from(mesh_cuts(mesh, size)).pow(2) * mesh.triangles.len() as u64,
            };
            check_size(scene, faces.len() as u64 + count)?;
            let first = faces.len() as u32;
            let mut fronts = Vec::new();
            let layout = match geometry {
                Geometry::Quad(q) => {
                    let nu = cells(q.u.length(), size);
                    let nv = cells(q.v.length(), size);
                    let (du, dv) = (q.u / nu as f32, q.v / nv as f32);
                    for j in 0..nv {
                        for i in 0..nu {
                            let o = q.origin + i as f32 * du + j as f32 * dv;
                            let corners = [o, o + du, o + du + dv, o + dv];
                            fronts.push(Face {
                                center: o + 0.5 * (du + dv),
                                normal: q.normal,
                                area: q.area / (nu * nv) as f32,
                                rho,
                                emission,
                                prim: slot(0),
                                shape: k as u32,
                                corners,
                                extent: Extent::Parallelogram { o, u: du, v: dv },
                            });
                        }
                    }
                    Layout::Grid { nu, nv, first, wrap: false }
                }
                Geometry::Sphere(s) => {
                    let nu = zones(s.radius, size);
                    let nv = 2 * nu;
                    for j in 0..nv {
                        for i in 0..nu {
                            let (z0, z1) = (1.0 - 2.0 * i as f32 / nu as f32, 1.0 - 2.0 * (i + 1) as f32 / nu as f32);
                            let (phi0, phi1) = (2.0 * PI * j as f32 / nv as f32, 2.0 * PI * (j + 1) as f32 / nv as f32);
                            let extent = Extent::Zone { center: s.center, radius: s.radius, z0, z1, phi0, phi1 };
                            let probe = Face {
                                center: s.center,
                                normal: Vec3::Z,
                                area: 4.0 * PI * s.radius * s.radius / (nu * nv) as f32,
                                rho,
                                emission,
                                prim: slot(0),
                                shape: k as u32,
                                corners: [Vec3::ZERO; 4],
                                extent,
                            };
                            let corners = [
                                probe.point(Vec2::new(0.0, 0.0)),
                                probe.point(Vec2::new(0.0, 1.0)),
                                probe.point(Vec2::new(1.0, 1.0)),
                                probe.point(Vec2::new(1.0, 0.0)),
                            ];
                            let center = probe.point(Vec2::splat(0.5));
                            fronts.push(Face { center, normal: (center - s.center) / s.radius, corners, ..probe });
                        }
                    }
                    Layout::Grid { nu, nv, first, wrap: true }
                }
                Geometry::Mesh(mesh) => {
                    let (mut ns, mut firsts) = (Vec::new(), Vec::new());
                    let n = mesh_cuts(mesh, size);
                    for (t, tri) in mesh.triangles.iter().enumerate() {
                        let [a, b, c] = tri.map(|i| mesh.positions[i as usize]);
                        let normal = (b - a).cross(c - a).normalize_or_zero();
                        firsts.push(0);
                        ns.push(n);
                        let at = |i: u32, j: u32| a + (b - a) * (i as f32 / n as f32) + (c - a) * (j as f32 / n as f32);
                        let mut sub = Vec::new();
                        for (i, j, upper) in sub_triangles(n) {
                            let tri = if upper {
                                [at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]
                            } else {
                                [at(i, j), at(i + 1, j), at(i, j + 1)]
                            };
                            let area = 0.5 * (tri[1] - tri[0]).cross(tri[2] - tri[0]).length();
                            sub.push(Face {
                                center: (tri[0] + tri[1] + tri[2]) / 3.0,
                                normal,
                                area,
                                rho,
                                emission,
                                prim: slot(t as u32),
                                shape: k as u32,
                                corners: [tri[0], tri[1], tri[2], tri[2]],
                                extent: Extent::Triangle(tri),
                            });
                        }
                        // Each triangle's back faces follow its front ones.
                        let backs: Vec<Face> = sub.iter().map(|f| back(f, shape.two_sided)).collect();
                        fronts.extend(sub);
                        fronts.extend(backs);
                    }
                    // Recompute the triangles' first faces (front, then back, per triangle).
                    let mut at = first;
                    for (k, n) in ns.iter().enumerate() {
                        firsts[k] = at;
                        at += 2 * n * n;
                    }
                    faces.extend(fronts);
                    layouts.push(Layout::Mesh { n: ns, first: firsts });
                    continue;
                }
            };
            // Grids: every front face, then every back face.
            let backs: Vec<Face> = fronts.iter().map(|f| back(f, shape.two_sided)).collect();
            faces.extend(fronts);
            faces.extend(backs);
            layouts.push(layout);
        }
        // What the solution depends on: the faces, and everything else
        // that lights or blocks them (lights, background, every shape and
        // material, mirrors and glass included).
        let mut hash = 0xcbf2_9ce4_8422_2325u64;
        let mut eat = |bytes: &[u8]| {
            for &byte in bytes {
                hash = (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
            }
        };
        for f in &faces {
            for x in [f.center.x, f.center.y, f.center.z, f.normal.x, f.normal.y, f.normal.z, f.area] {
                eat(&x.to_le_bytes());
            }
            for x in [f.rho.x, f.rho.y, f.rho.z, f.emission.x, f.emission.y, f.emission.z] {
                eat(&x.to_le_bytes());
            }
        }
        eat(format!("{:?} {:?} {:?}", scene.lights, scene.background, scene.materials).as_bytes());
        for (shape, g) in scene.shapes.iter().zip(&scene.geometry) {
            eat(format!("{} {:?} {:?} {}", shape.material, shape.emission, g.bounds(), g.area()).as_bytes());
        }
        Ok(Patches { faces, fingerprint: hash, layouts })
    }

    /// The face a camera ray's `hit` lands on and where on it: for grid
    /// faces its parameters on the shape's grid, for mesh faces its
    /// barycentrics in the face's triangle; `None` for shapes without
    /// faces.
    #[must_use]
    pub fn face_at(&self, scene: &Scene, hit: &Hit) -> Option<(usize, Vec2)> {
        let shape = hit.shape as usize;
        match (&self.layouts[shape], &scene.geometry[shape]) {
            (Layout::Grid { nu, nv, first, .. }, g) => {
                let st = match g {
                    Geometry::Quad(q) => {
                        let d = hit.p - q.origin;
                        let n = q.u.cross(q.v);
                        let den = n.length_squared();
                        Vec2::new(d.cross(q.v).dot(n) / den, q.u.cross(d).dot(n) / den)
                    }
                    Geometry::Sphere(s) => {
                        let d = ((hit.p - s.center) / s.radius).clamp(Vec3::splat(-1.0), Vec3::splat(1.0));
                        Vec2::new((1.0 - d.z) * 0.5, (d.y.atan2(d.x) / (2.0 * PI)).rem_euclid(1.0))
                    }
                    Geometry::Mesh(_) => return None,
                };
                let st = st.clamp(Vec2::ZERO, Vec2::splat(1.0 - f32::EPSILON));
                let (i, j) = ((st.x * *nu as f32) as u32, (st.y * *nv as f32) as u32);
                let side = if hit.front { 0 } else { nu * nv };
                Some(((first + side + j * nu + i) as usize, st))
            }
            (Layout::Mesh { n, first }, Geometry::Mesh(mesh)) => {
                let t = scene.accel().owner(hit.prim).1 as usize;
                let [a, b, c] = mesh.triangles[t].map(|i| mesh.positions[i as usize]);
                let bary = barycentric(hit.p, a, b, c);
                let n_t = n[t];
                let index = sub_triangle_at(n_t, bary) as u32;
                let side = if hit.front { 0 } else { n_t * n_t };
                let face = (first[t] + side + index) as usize;
                let Extent::Triangle([a, b, c]) = self.faces[face].extent else { return None };
                Some((face, barycentric(hit.p, a, b, c)))
            }
            _ => None,
        }
    }

    /// Where grid face `face` lies on its shape's grid; `None` for mesh
    /// faces.
    #[must_use]
    pub fn cell(&self, face: usize) -> Option<Cell> {
        let Layout::Grid { nu, nv, first, wrap } = self.layouts[self.faces[face].shape as usize] else { return None };
        let k = face as u32 - first;
        let back = k >= nu * nv;
        let (base, k) = if back { (first + nu * nv, k - nu * nv) } else { (first, k) };
        Some(Cell { nu, nv, wrap, first, back, base, i: k % nu, j: k / nu })
    }

    /// `values` (one per face) at parameters `st` of `face`: on a grid,
    /// bilinear between the centres of the face and its neighbours on the
    /// same side (clamped at a quad's edges, wrapping around a sphere's
    /// phi); on a mesh, the face's own.
    #[must_use]
    pub fn interpolate(&self, values: &[Rgb], face: usize, st: Vec2) -> Rgb {
        let Some(c) = self.cell(face) else { return values[face] };
        bilinear(c.nu, c.nv, c.wrap, st, |i, j| values[(c.base + j * c.nu + i) as usize])
    }

    /// The faces beside grid face `face` on the same side (up to four;
    /// none for mesh faces).
    #[must_use]
    pub fn neighbours(&self, face: usize) -> Vec<usize> {
        let Some(c) = self.cell(face) else { return Vec::new() };
        let (i, j) = (i64::from(c.i), i64::from(c.j));
        let (nu, nv) = (i64::from(c.nu), i64::from(c.nv));
        [(i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)]
            .into_iter()
            .filter_map(|(i, j)| {
                let j = if c.wrap { j.rem_euclid(nv) } else { j };
                ((0..nu).contains(&i) && (0..nv).contains(&j)).then(|| (i64::from(c.base) + j * nu + i) as usize)
            })
            .filter(|&n| n != face)
            .collect()
    }
}

/// A grid face's place: its shape's grid of `nu` x `nv` faces per side
/// (wrapping in v around a sphere), the side's first face, and the
/// face's column `i` and row `j`.
#[derive(Debug, Clone, Copy)]
pub struct Cell {
    /// Faces along the first parameter.
    pub nu: u32,
    /// Faces along the second.
    pub nv: u32,
    /// Whether the second wraps (a sphere's phi).
    pub wrap: bool,
    /// The shape's first face (its front side's).
    pub first: u32,
    /// Whether the face is on the back side.
    pub back: bool,
    /// The side's first face.
    pub base: u32,
    /// Column.
    pub i: u32,
    /// Row.
    pub j: u32,
}

/// Bilinear interpolation at parameters `st` in [0, 1)^2 of values given
/// at the centres of an `nu` x `nv` grid of cells by `at(i, j)`: clamped
/// at the edges, wrapping in j when `wrap`.
#[must_use]
pub fn bilinear(nu: u32, nv: u32, wrap: bool, st: Vec2, at: impl Fn(u32, u32) -> Rgb) -> Rgb {
    let (nu, nv) = (i64::from(nu), i64::from(nv));
    let x = st.x * nu as f32 - 0.5;
    let y = st.y * nv as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let value = |i: i64, j: i64| {
        let i = i.clamp(0, nu - 1);
        let j = if wrap { j.rem_euclid(nv) } else { j.clamp(0, nv - 1) };
        at(i as u32, j as u32)
    };
    let (i, j) = (x0 as i64, y0 as i64);
    value(i, j) * ((1.0 - fx) * (1.0 - fy))
        + value(i + 1, j) * (fx * (1.0 - fy))
        + value(i, j + 1) * ((1.0 - fx) * fy)
        + value(i + 1, j + 1) * (fx * fy)
}

/// Patches across a length: no wider than `size`, at least one (and at
/// most what a u32 holds; [`MAX_FACES`] refuses far fewer).
fn cells(length: f32, size: f32) -> u32 {
    ((length / size).ceil().min(1e9) as u32).max(1)
}

/// How many times every edge of a mesh's triangles is cut: enough for
/// its longest edge. One count for the whole mesh, so that the lattice
/// points of neighbouring triangles meet along their shared edges (no
/// T-junctions, which would break the shading's continuity there).
fn mesh_cuts(mesh: &crate::shape::Mesh, size: f32) -> u32 {
    let longest = mesh
        .triangles
        .iter()
        .map(|tri| {
            let [a, b, c] = tri.map(|i| mesh.positions[i as usize]);
            (b - a).length().max((c - b).length()).max((a - c).length())
        })
        .fold(0.0, f32::max);
    cells(longest, size)
}

/// Zones in cos theta of a sphere of `radius` (twice as many in phi), for
/// patches of about `size` squared, and at least 4 (32 zones): fewer,
/// and the chord polygons the form factors see fall far short of the
/// zones' area.
fn zones(radius: f32, size: f32) -> u32 {
    let count = (4.0 * PI * radius * radius / (size * size)).min(1e18);
    ((count / 2.0).sqrt().ceil().min(1e9) as u32).max(4)
}

/// The back side of a front face: the same patch, the normal turned,
/// emitting only for a two-sided emitter.
fn back(f: &Face, two_sided: bool) -> Face {
    let mut corners = f.corners;
    // A triangle's three corners turn and its fourth repeats the last
    // again (the form factor reads the first three).
    if matches!(f.extent, Extent::Triangle(_)) {
        corners[..3].reverse();
        corners[3] = corners[2];
    } else {
        corners.reverse();
    }
    let emission = if two_sided { f.emission } else { Rgb::ZERO };
    Face { normal: -f.normal, emission, corners, ..*f }
}

/// The n^2 triangles of a triangle cut n times along each edge: lattice
/// cell (i, j) with i + j < n has a lower triangle, and an upper one when
/// i + j < n - 1.
fn sub_triangles(n: u32) -> impl Iterator<Item = (u32, u32, bool)> {
    (0..n).flat_map(move |j| {
        (0..n - j).flat_map(move |i| {
            let upper = (i + j + 1 < n).then_some((i, j, true));
            std::iter::once((i, j, false)).chain(upper)
        })
    })
}

/// The index, in [`sub_triangles`] order, of the one of the n^2 triangles
/// that holds barycentrics `bary` (along the first edge, along the second).
fn sub_triangle_at(n: u32, bary: Vec2) -> usize {
    let (x, y) = (bary.x * n as f32, bary.y * n as f32);
    let j = (y as u32).min(n - 1);
    // Rounding can put the point a cell past the triangle's edge.
    let i = (x as u32).min(n - 1 - j);
    let upper = i + j + 1 < n && (x - i as f32) + (y - j as f32) >= 1.0;
    // Row j holds 2 (n - j) - 1 triangles; the rows before it j (2n - j).
    (j * (2 * n - j) + 2 * i + u32::from(upper)) as usize
}

/// Barycentric coordinates (along b - a, along c - a) of `p` in triangle
/// (a, b, c).
fn barycentric(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec2 {
    let (e1, e2, d) = (b - a, c - a, p - a);
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (d1, d2) = (d.dot(e1), d.dot(e2));
    let den = d11 * d22 - d12 * d12;
    if den == 0.0 {
        return Vec2::ZERO;
    }
    Vec2::new((d22 * d1 - d12 * d2) / den, (d11 * d2 - d12 * d1) / den).clamp(Vec2::ZERO, Vec2::ONE)
}

fn check_size(scene: &Scene, n: u64) -> Result<()> {
    if n > MAX_FACES as u64 {
        return Err(Error::Scene {
            file: scene.file.clone(),
            at: None,
            msg: format!("radiosity.patch_size: the surfaces would make more than {MAX_FACES} faces; raise it"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// n^2 triangles, and every one's centroid is found in itself.
    #[test]
    fn sub_triangles_tile_the_triangle_and_are_found() {
        for n in 1..6u32 {
            let all: Vec<_> = sub_triangles(n).collect();
            assert_eq!(all.len(), (n * n) as usize);
            for (k, &(i, j, upper)) in all.iter().enumerate() {
                let (i, j) = (i as f32, j as f32);
                let corners = if upper {
                    [(i + 1.0, j), (i + 1.0, j + 1.0), (i, j + 1.0)]
                } else {
                    [(i, j), (i + 1.0, j), (i, j + 1.0)]
                };
                let c = corners.iter().fold(Vec2::ZERO, |a, &(x, y)| a + Vec2::new(x, y)) / (3.0 * n as f32);
                assert_eq!(sub_triangle_at(n, c), k, "n {n}, triangle {k}");
            }
        }
    }
}

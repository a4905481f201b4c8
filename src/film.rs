//! The film a render accumulates into: per pixel, the unnormalised sum of
//! its camera samples' values and the sum of their weights (so passes, and
//! partial renders made on other machines, add by plain addition), plus
//! the splats of light-traced contributions, which land on whatever pixel
//! a light path reaches.
//!
//! Resolving gives pixel = sum / weight + splat / light paths: camera
//! samples are averaged by their weights, and each splat is one light
//! path's contribution, averaged over every light path traced (those that
//! splat nothing included; callers report them with
//! [`Film::add_light_paths`]). Parallel work never touches the film: each
//! work item fills its own [`FilmTile`] or [`Splats`], and the film merges
//! them in work-item order, so the sums are the same bits at any thread
//! count.
//!
//! [`Film::write_sums`] stores the sums, weights and splats in an EXR
//! (f64 values as pairs of f32 channels, exactly), and [`Film::read_sums`]
//! reads them back for merging.

use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::imagefile::write_atomically;
use crate::math::Vec2;
use crate::pixel_filter::PixelFilter;
use crate::raster::Image;
use glam::DVec3;
use std::path::Path;

/// The accumulating film.
#[derive(Debug, Clone, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Sum of camera-sample values per pixel.
    sums: Vec<DVec3>,
    /// Sum of camera-sample weights per pixel.
    weights: Vec<f64>,
    /// Sum of splatted light-path contributions per pixel.
    splats: Vec<DVec3>,
    /// Light paths the splats are averaged over.
    light_paths: f64,
}

/// A rectangle of pixels one work item renders, accumulated the same way.
#[derive(Debug, Clone)]
pub struct FilmTile {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
    sums: Vec<DVec3>,
    weights: Vec<f64>,
}

impl FilmTile {
    /// The tile [x0, x1) x [y0, y1), empty.
    #[must_use]
    pub fn new(x0: u32, y0: u32, x1: u32, y1: u32) -> Self {
        let n = ((x1 - x0) * (y1 - y0)) as usize;
        FilmTile { x0, y0, x1, y1, sums: vec![DVec3::ZERO; n], weights: vec![0.0; n] }
    }

    /// Add a camera sample of value `value` and weight `weight` to pixel
    /// (x, y) of the image (inside the tile).
    pub fn add_sample(&mut self, x: u32, y: u32, value: Rgb, weight: f64) {
        let i = ((y - self.y0) * (self.x1 - self.x0) + (x - self.x0)) as usize;
        self.sums[i] += value.as_dvec3() * weight;
        self.weights[i] += weight;
    }

    /// The pixels it covers, row by row.
    pub fn pixels(&self) -> impl Iterator<Item = (u32, u32)> + use<> {
        let (x0, x1, y0, y1) = (self.x0, self.x1, self.y0, self.y1);
        (y0..y1).flat_map(move |y| (x0..x1).map(move |x| (x, y)))
    }
}

/// Light-traced contributions one work item splats, in the order made.
#[derive(Debug, Clone, Default)]
pub struct Splats {
    list: Vec<(u32, u32, Rgb)>,
}

impl Splats {
    /// Splat `value` (one light path's contribution) onto pixel (x, y).
    pub fn splat(&mut self, x: u32, y: u32, value: Rgb) {
        self.list.push((x, y, value));
    }

    /// Spread `value`, landing at film position `film` (pixels) of a
    /// `width` x `height` film, over the pixels `filter` gives it to, each
    /// its share by the filter's density at its offset from their centre
    /// (the box: the one pixel the point lies in). What lands off the film
    /// is dropped.
    pub fn spread(&mut self, filter: PixelFilter, (width, height): (u32, u32), film: Vec2, value: Rgb) {
        let (w, h) = (i64::from(width), i64::from(height));
        if filter == PixelFilter::Box {
            let (x, y) = (film.x.floor() as i64, film.y.floor() as i64);
            if (0..w).contains(&x) && (0..h).contains(&y) {
                self.splat(x as u32, y as u32, value);
            }
            return;
        }
        let r = filter.radius();
        let (x0, x1) = ((film.x - r - 0.5).floor() as i64, (film.x + r - 0.5).ceil() as i64);
        let (y0, y1) = ((film.y - r - 0.5).floor() as i64, (film.y + r - 0.5).ceil() as i64);
        for y in y0.max(0)..=y1.min(h - 1) {
            for x in x0.max(0)..=x1.min(w - 1) {
                let weight = filter.density(film - Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
                if weight > 0.0 {
                    self.splat(x as u32, y as u32, value * weight);
                }
            }
        }
    }
}

impl Film {
    /// An empty film.
    ///
    /// # Errors
    /// When the memory cannot be had (reported, not aborted on).
    pub fn new(width: u32, height: u32) -> Result<Self> {
        let n = width as usize * height as usize;
        let oom = || Error::OutOfMemory(format!("a film of {width} x {height} pixels"));
        let (mut sums, mut weights, mut splats) = (Vec::new(), Vec::new(), Vec::new());
        sums.try_reserve_exact(n).map_err(|_| oom())?;
        weights.try_reserve_exact(n).map_err(|_| oom())?;
        splats.try_reserve_exact(n).map_err(|_| oom())?;
        sums.resize(n, DVec3::ZERO);
        weights.resize(n, 0.0);
        splats.resize(n, DVec3::ZERO);
        Ok(Film { width, height, sums, weights, splats, light_paths: 0.0 })
    }

    fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// Add a tile's sums and weights.
    pub fn add_tile(&mut self, tile: &FilmTile) {
        for (k, (x, y)) in tile.pixels().enumerate() {
            let i = self.index(x, y);
            self.sums[i] += tile.sums[k];
            self.weights[i] += tile.weights[k];
        }
    }

    /// Add a work item's splats (call in work-item order for the same
    /// bits at any thread count). Splats off the film are dropped.
    pub fn add_splats(&mut self, splats: &Splats) {
        for &(x, y, v) in &splats.list {
            if x < self.width && y < self.height {
                let i = self.index(x, y);
                self.splats[i] += v.as_dvec3();
            }
        }
    }

    /// Count `n` more light paths in the splats' average.
    pub fn add_light_paths(&mut self, n: u64) {
        self.light_paths += n as f64;
    }

    /// Add another film of the same size (a pass, or a partial render).
    ///
    /// # Errors
    /// The sizes differ.
    pub fn merge(&mut self, other: &Film) -> Result<()> {
        if (other.width, other.height) != (self.width, self.height) {
            return Err(Error::Usage(format!(
                "cannot add a {} x {} film to a {} x {} one",
                other.width, other.height, self.width, self.height
            )));
        }
        for i in 0..self.sums.len() {
            self.sums[i] += other.sums[i];
            self.weights[i] += other.weights[i];
            self.splats[i] += other.splats[i];
        }
        self.light_paths += other.light_paths;
        Ok(())
    }

    /// The finished image: sum / weight (0 where no sample landed) plus
    /// splat / light paths.
    ///
    /// # Errors
    /// When the image cannot be allocated.
    pub fn resolve(&self) -> Result<Image> {
        let mut image = Image::new(self.width, self.height)?;
        for (i, p) in image.pixels.iter_mut().enumerate() {
            let camera = if self.weights[i] == 0.0 { DVec3::ZERO } else { self.sums[i] / self.weights[i] };
            *p = if self.light_paths > 0.0 {
                (camera + self.splats[i] / self.light_paths).as_vec3()
            } else {
                camera.as_vec3()
            };
        }
        Ok(image)
    }

    /// Write the unnormalised sums, weights, splats and light-path count
    /// to an EXR, each f64 as a high and a low f32 channel, with the text
    /// attributes `meta` (name, value) in its header.
    ///
    /// # Errors
    /// Encoding fails, or the file cannot be written.
    pub fn write_sums(&self, path: &Path, meta: &[(String, String)]) -> Result<()> {
        use exr::prelude::{
            AnyChannel, AnyChannels, AttributeValue, Encoding, FlatSamples, Layer, LayerAttributes, Text, WritableImage,
        };
        let (w, h) = (self.width as usize, self.height as usize);
        let mut channels = Vec::new();
        let mut pair = |name: &str, values: Vec<f64>| {
            let hi: Vec<f32> = values.iter().map(|&v| v as f32).collect();
            let lo: Vec<f32> = values.iter().zip(&hi).map(|(&v, &x)| (v - f64::from(x)) as f32).collect();
            channels.push(AnyChannel::new(name, FlatSamples::F32(hi)));
            channels.push(AnyChannel::new(format!("{name}.lo").as_str(), FlatSamples::F32(lo)));
        };
        for (c, name) in ["R", "G", "B"].iter().enumerate() {
            pair(&format!("sum.{name}"), self.sums.iter().map(|v| v[c]).collect());
            pair(&format!("splat.{name}"), self.splats.iter().map(|v| v[c]).collect());
        }
        pair("weight", self.weights.clone());
        let mut attributes = LayerAttributes::named("film");
        attributes.other.insert(Text::from("lightPaths"), AttributeValue::F64(self.light_paths));
        for (name, value) in meta {
            attributes.other.insert(Text::from(name.as_str()), AttributeValue::Text(Text::from(value.as_str())));
        }
        let layer =
            Layer::new((w, h), attributes, Encoding::FAST_LOSSLESS, AnyChannels::sort(channels.into_iter().collect()));
        let mut buf = std::io::Cursor::new(Vec::new());
        exr::prelude::Image::from_layer(layer)
            .write()
            .to_buffered(&mut buf)
            .map_err(|e| Error::Output { path: path.to_path_buf(), msg: format!("EXR encoding failed: {e}") })?;
        write_atomically(path, &buf.into_inner())
    }

    /// Read a film written by [`Film::write_sums`], with its text
    /// attributes sorted by name.
    ///
    /// # Errors
    /// The file is missing, or not such a film.
    pub fn read_sums(path: &Path) -> Result<(Film, Vec<(String, String)>)> {
        use exr::prelude::{AttributeValue, FlatSamples, ReadChannels, ReadLayers, Text};
        let fail = |msg: String| Error::Input { path: path.to_path_buf(), msg };
        let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read ({e})")))?;
        let image = exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_buffered(std::io::Cursor::new(bytes))
            .map_err(|e| fail(format!("not a readable EXR file ({e})")))?;
        let layer = &image.layer_data;
        let (w, h) = (layer.size.width(), layer.size.height());
        let channel = |name: &str| -> std::result::Result<Vec<f64>, String> {
            let get = |n: &str| {
                layer.channel_data.list.iter().find(|c| c.name == *n).and_then(|c| match &c.sample_data {
                    FlatSamples::F32(v) => Some(v),
                    _ => None,
                })
            };
            match (get(name), get(&format!("{name}.lo"))) {
                (Some(hi), Some(lo)) => Ok(hi.iter().zip(lo).map(|(&a, &b)| f64::from(a) + f64::from(b)).collect()),
                _ => Err(format!("not a film of sums: no f32 channels {name} and {name}.lo")),
            }
        };
        let light_paths = match layer.attributes.other.get(&Text::from("lightPaths")) {
            Some(AttributeValue::F64(n)) => *n,
            _ => return Err(fail("not a film of sums: no lightPaths attribute".into())),
        };
        let rgb = |prefix: &str| -> std::result::Result<Vec<DVec3>, String> {
            let (r, g, b) =
                (channel(&format!("{prefix}.R"))?, channel(&format!("{prefix}.G"))?, channel(&format!("{prefix}.B"))?);
            Ok((0..r.len()).map(|i| DVec3::new(r[i], g[i], b[i])).collect())
        };
        let (sums, splats, weights) =
            (rgb("sum").map_err(fail)?, rgb("splat").map_err(fail)?, channel("weight").map_err(fail)?);
        let width = u32::try_from(w).map_err(|_| fail(format!("unusable size {w} x {h}")))?;
        let height = u32::try_from(h).map_err(|_| fail(format!("unusable size {w} x {h}")))?;
        let mut meta: Vec<(String, String)> = layer
            .attributes
            .other
            .iter()
            .filter_map(|(name, value)| match value {
                AttributeValue::Text(t) => Some((name.to_string(), t.to_string())),
                _ => None,
            })
            .collect();
        meta.sort();
        Ok((Film { width, height, sums, weights, splats, light_paths }, meta))
    }

    /// The sum of weights at pixel (x, y) (camera samples that landed).
    #[must_use]
    pub fn weight(&self, x: u32, y: u32) -> f64 {
        self.weights[self.index(x, y)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixels_are_weighted_means_plus_splats_per_light_path() {
        let mut film = Film::new(3, 2).unwrap();
        let mut tile = FilmTile::new(1, 0, 3, 2);
        tile.add_sample(1, 0, Rgb::splat(2.0), 1.0);
        tile.add_sample(1, 0, Rgb::splat(4.0), 3.0);
        tile.add_sample(2, 1, Rgb::new(1.0, 2.0, 3.0), 1.0);
        film.add_tile(&tile);
        let mut splats = Splats::default();
        splats.splat(0, 1, Rgb::splat(8.0));
        splats.splat(2, 1, Rgb::splat(4.0));
        splats.splat(7, 7, Rgb::splat(1.0));
        film.add_splats(&splats);
        film.add_light_paths(4);
        let image = film.resolve().unwrap();
        assert_eq!(image.get(1, 0), Rgb::splat(3.5));
        assert_eq!(image.get(0, 1), Rgb::splat(2.0));
        assert_eq!(image.get(2, 1), Rgb::new(2.0, 3.0, 4.0));
        assert_eq!(image.get(0, 0), Rgb::ZERO);
    }

    #[test]
    fn sums_round_trip_exactly_and_merge_by_addition() {
        let mut film = Film::new(2, 2).unwrap();
        let mut tile = FilmTile::new(0, 0, 2, 2);
        tile.add_sample(0, 0, Rgb::new(0.1, 1e-3, 7.0), 1.0);
        tile.add_sample(1, 1, Rgb::splat(1.0 / 3.0), 0.5);
        film.add_tile(&tile);
        film.add_tile(&tile);
        let mut splats = Splats::default();
        splats.splat(1, 0, Rgb::splat(0.7));
        film.add_splats(&splats);
        film.add_light_paths(3);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("part.exr");
        let meta = vec![("a".to_string(), "1..2".to_string())];
        film.write_sums(&path, &meta).unwrap();
        let (back, back_meta) = Film::read_sums(&path).unwrap();
        assert_eq!(back_meta, meta);
        for i in 0..4 {
            assert!((back.sums[i] - film.sums[i]).abs().max_element() <= 1e-14 * film.sums[i].abs().max_element());
            assert!((back.splats[i] - film.splats[i]).abs().max_element() <= 1e-14);
        }
        assert_eq!(back.weights, film.weights);
        assert_eq!(back.light_paths, 3.0);
        let mut twice = back.clone();
        twice.merge(&back).unwrap();
        assert_eq!(twice.resolve().unwrap(), back.resolve().unwrap());
    }
}

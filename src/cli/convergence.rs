//! The convergence log of `--reference`: after each written pass, the
//! errors of the image so far against the reference (docs/metrics.md), as
//! CSV beside the first output (`STEM-convergence.csv`) and as a log-log
//! plot of the relative MSE against seconds (`STEM-convergence.png`),
//! both rewritten at every row so that a running render can be watched.

use photon_render::error::{Error, Result};
use photon_render::imagefile::{check_creatable, write_atomically};
use photon_render::metrics::{self, Region};
use photon_render::plot::{Series, write_log_log};
use photon_render::raster::Image;
use std::path::{Path, PathBuf};

/// One row of the log.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    /// Passes done.
    pub passes: u32,
    /// Photons emitted so far.
    pub photons: u64,
    /// Seconds since the passes began.
    pub seconds: f64,
    /// Mean squared per-pixel relative error.
    pub relative_mse: f64,
    /// Mean 8x8 block error.
    pub block_error: f64,
    /// The region's mean error, with --region.
    pub region_error: Option<f64>,
}

/// The log being written.
pub struct ConvergenceLog<'a> {
    csv: PathBuf,
    png: PathBuf,
    label: String,
    reference: &'a Image,
    region: Option<Region>,
    rows: Vec<Row>,
}

impl<'a> ConvergenceLog<'a> {
    /// A log for the render written to `output` by the integrator named
    /// `label`, against `reference`.
    ///
    /// # Errors
    /// The log's files cannot be created.
    pub fn new(output: &Path, label: &str, reference: &'a Image, region: Option<Region>) -> Result<Self> {
        let stem = output.file_stem().map_or_else(|| "render".into(), |s| s.to_string_lossy().into_owned());
        let csv = output.with_file_name(format!("{stem}-convergence.csv"));
        let png = output.with_file_name(format!("{stem}-convergence.png"));
        check_creatable(&csv)?;
        check_creatable(&png)?;
        Ok(ConvergenceLog { csv, png, label: label.into(), reference, region, rows: Vec::new() })
    }

    /// Add the row of `image` after `passes` passes, and rewrite the file.
    ///
    /// # Errors
    /// The image and the reference differ in size, or the file cannot be written.
    pub fn row(&mut self, passes: u32, photons: u64, seconds: f64, image: &Image) -> Result<()> {
        let e = metrics::compare(image, self.reference, self.region, metrics::LIGHT_THRESHOLD)?;
        self.rows.push(Row {
            passes,
            photons,
            seconds,
            relative_mse: e.pixel_relative_rmse * e.pixel_relative_rmse,
            block_error: e.mean_block_error,
            region_error: e.region_mean_error,
        });
        let mut text = String::from("passes,photons,seconds,relative_mse,mean_block_error,region_mean_error\n");
        for r in &self.rows {
            let region = r.region_error.map_or_else(String::new, |v| format!("{v:.6e}"));
            text += &format!(
                "{},{},{:.3},{:.6e},{:.6e},{region}\n",
                r.passes, r.photons, r.seconds, r.relative_mse, r.block_error
            );
        }
        write_atomically(&self.csv, text.as_bytes())?;
        let points: Vec<(f64, f64)> = self.rows.iter().map(|r| (r.seconds, r.relative_mse)).collect();
        // An error of exactly 0 (the reference is the render itself) has no
        // place on a log axis: the plot waits for a row that does.
        if points.iter().all(|p| p.1 <= 0.0) {
            return Ok(());
        }
        let series = Series { label: self.label.clone(), points };
        write_log_log(&self.png, "error against the reference", "seconds", "relative MSE", &[series])
    }

    /// Finish the log.
    ///
    /// # Errors
    /// No row was written.
    pub fn finish(&self) -> Result<()> {
        if self.rows.is_empty() {
            return Err(Error::Usage("--reference: no pass was rendered".into()));
        }
        Ok(())
    }
}

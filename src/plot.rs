//! Log-log plots of convergence: error against time (or passes) for one
//! or more renders, each series with the slope of its least-squares line
//! in log-log space in the legend. Drawn with plotters into a plain RGB
//! buffer (its bitmap backend, no system library), text in the DejaVu
//! Sans Mono font embedded in the binary (assets/fonts, with its licence),
//! and written as PNG.

use crate::error::{Error, Result};
use crate::imagefile::{encode_png, write_atomically};
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// The plot's size in pixels.
pub const SIZE: (u32, u32) = (720, 480);

/// One curve: its label and its (x, y) points, both positive.
#[derive(Debug, Clone)]
pub struct Series {
    /// What it is (an integrator, a setting).
    pub label: String,
    /// Its points, in order.
    pub points: Vec<(f64, f64)>,
}

/// The slope of the least-squares line through `points` in log-log space
/// (points with a coordinate that is not positive left out); `None` with
/// fewer than two distinct x.
#[must_use]
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> =
        points.iter().filter(|(x, y)| *x > 0.0 && *y > 0.0).map(|(x, y)| (x.ln(), y.ln())).collect();
    let n = logs.len() as f64;
    let mx = logs.iter().map(|p| p.0).sum::<f64>() / n;
    let my = logs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if logs.len() < 2 || sxx <= 0.0 {
        return None;
    }
    Some(logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / sxx)
}

/// A tick label: log-scale ticks sit at one significant digit (1, 2, ...
/// 9 times a power of ten), so that many decimals and no more.
fn tick(v: &f64) -> String {
    let decimals = if *v > 0.0 { (-v.log10().floor()).max(0.0) as usize } else { 0 };
    format!("{v:.decimals$}")
}

/// Register the embedded font with plotters once; false if it failed.
fn font_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| {
        let bytes: &'static [u8] = include_bytes!("../assets/fonts/DejaVuSansMono.ttf");
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
    })
}

/// Write the log-log plot of `series` to `path` (PNG), titled `title`,
/// its axes labelled `x_label` and `y_label`.
///
/// # Errors
/// No series has a positive point, drawing fails, or the file cannot be
/// written.
pub fn write_log_log(path: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series]) -> Result<()> {
    let fail = |msg: String| Error::Output { path: path.to_path_buf(), msg };
    if !font_ready() {
        return Err(fail("the embedded plot font cannot be read".into()));
    }
    let all: Vec<(f64, f64)> =
        series.iter().flat_map(|s| s.points.iter().copied()).filter(|(x, y)| *x > 0.0 && *y > 0.0).collect();
    if all.is_empty() {
        return Err(fail("nothing to plot: no point with positive coordinates".into()));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for &(x, y) in &all {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    // A margin of a fifth of a decade (and a range at all for one point).
    let (x0, x1, y0, y1) = (x0 / 1.6, x1 * 1.6, y0 / 1.6, y1 * 1.6);
    let (w, h) = SIZE;
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let draw = |e: String| fail(format!("cannot draw the plot ({e})"));
        root.fill(&WHITE).map_err(|e| draw(e.to_string()))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| draw(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 13))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()
            .map_err(|e| draw(e.to_string()))?;
        let colours = [RGBColor(200, 40, 40), RGBColor(30, 90, 200), RGBColor(20, 140, 60), RGBColor(150, 60, 170)];
        for (i, s) in series.iter().enumerate() {
            let colour = colours[i % colours.len()];
            let points: Vec<(f64, f64)> = s.points.iter().copied().filter(|(x, y)| *x > 0.0 && *y > 0.0).collect();
            let label = match log_log_slope(&points) {
                Some(k) => format!("{}  (slope {k:.2})", s.label),
                None => s.label.clone(),
            };
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))
                .map_err(|e| draw(e.to_string()))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2)));
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(|e| draw(e.to_string()))?;
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| draw(e.to_string()))?;
        root.present().map_err(|e| draw(e.to_string()))?;
    }
    let png = encode_png(w, h, rgb, path)?;
    write_atomically(path, &png)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slope_of_a_power_law_is_its_exponent() {
        let points: Vec<(f64, f64)> = (1..20).map(|i| (f64::from(i), 3.0 * f64::from(i).powf(-2.0 / 3.0))).collect();
        assert!((log_log_slope(&points).unwrap() + 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(log_log_slope(&[(1.0, 2.0)]), None);
        assert_eq!(log_log_slope(&[(1.0, 2.0), (1.0, 3.0)]), None);
    }

    #[test]
    fn ticks_have_one_significant_digit() {
        assert_eq!(tick(&0.6000000000000001), "0.6");
        assert_eq!(tick(&0.05), "0.05");
        assert_eq!(tick(&20.0), "20");
        assert_eq!(tick(&1.0), "1");
    }

    #[test]
    fn a_plot_is_a_png_with_its_curves_drawn() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plot.png");
        let s = Series { label: "test".into(), points: vec![(1.0, 1.0), (10.0, 0.1), (100.0, 0.01)] };
        write_log_log(&path, "title", "seconds", "error", &[s]).unwrap();
        let image = crate::imagefile::read(&path).unwrap();
        assert_eq!((image.width, image.height), SIZE);
        // The red curve is there (and not only white and black).
        let red = image.pixels.iter().filter(|p| p.x > 0.3 && p.y < 0.1 && p.z < 0.1).count();
        assert!(red > 100, "{red} red pixels");
        assert!(write_log_log(&path, "t", "x", "y", &[Series { label: "none".into(), points: vec![] }]).is_err());
    }
}

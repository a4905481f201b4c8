//! One log-log plot of several convergence logs (the CSV files that
//! `photon-render SCENE --reference REF` writes), on the same axes: an
//! error column against seconds, each log a series with its fitted slope.
//! The README's convergence figures are made with it.
//!
//! cargo run --release --example convergence_plot -- OUT.png TITLE COLUMN LABEL=LOG.csv...
//!
//! COLUMN is relative_mse, mean_block_error or region_mean_error (its
//! absolute value).

use photon_render::plot::{Series, write_log_log};
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 4 {
        eprintln!("usage: convergence_plot OUT.png TITLE COLUMN LABEL=LOG.csv...");
        std::process::exit(2);
    }
    let (out, title, column) = (&args[0], &args[1], &args[2]);
    let mut series = Vec::new();
    for spec in &args[3..] {
        let Some((label, file)) = spec.split_once('=') else {
            eprintln!("convergence_plot: {spec}: expected LABEL=LOG.csv");
            std::process::exit(2);
        };
        let text = std::fs::read_to_string(file).unwrap_or_else(|e| {
            eprintln!("convergence_plot: {file}: {e}");
            std::process::exit(2)
        });
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
        let find = |name: &str| header.iter().position(|h| *h == name);
        let (Some(xs), Some(ys)) = (find("seconds"), find(column)) else {
            eprintln!("convergence_plot: {file}: no seconds or {column} column");
            std::process::exit(2);
        };
        let points = lines
            .filter_map(|l| {
                let v: Vec<&str> = l.split(',').collect();
                Some((v.get(xs)?.parse::<f64>().ok()?, v.get(ys)?.parse::<f64>().ok()?.abs()))
            })
            .collect();
        series.push(Series { label: label.to_string(), points });
    }
    let y_label = column.replace('_', " ");
    if let Err(e) = write_log_log(Path::new(out), title, "seconds", &y_label, &series) {
        eprintln!("convergence_plot: {e}");
        std::process::exit(1);
    }
}

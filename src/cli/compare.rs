//! `photon-render compare IMAGE REFERENCE`: the errors of an image against
//! a reference, as docs/metrics.md defines them.

use super::args::CompareCli;
use photon_render::error::{Error, Result};
use photon_render::imagefile;
use photon_render::metrics;

/// `photon-render compare`.
pub fn compare(cli: &CompareCli) -> Result<()> {
    let region = super::args::region(cli.region.as_deref())?;
    if cli.light_threshold.is_nan() || cli.light_threshold <= 0.0 {
        return Err(Error::Usage(format!("--light-threshold: must be positive, not {}", cli.light_threshold)));
    }
    let image = imagefile::read(&cli.image)?;
    let reference = imagefile::read(&cli.reference)?;
    let e = metrics::compare(&image, &reference, region, cli.light_threshold)?;
    let mut text = String::new();
    if cli.json {
        let json = serde_json::to_string(&e).map_err(|err| Error::Usage(format!("cannot encode JSON: {err}")))?;
        text += &format!("{json}\n");
    } else {
        text += &format!("mean 8x8 block error    {:8.3} %  ({} blocks)\n", 100.0 * e.mean_block_error, e.blocks);
        text += &format!("per-pixel relative RMSE {:8.3} %  ({} pixels)\n", 100.0 * e.pixel_relative_rmse, e.pixels);
        text += &format!("signed mean error       {:8.3} %\n", 100.0 * e.signed_mean_error);
        if let Some(r) = e.region_mean_error {
            text += &format!("region mean error       {:8.3} %\n", 100.0 * r);
        }
        text += &format!("max relative difference {:10.3e}\n", e.max_relative_difference);
    }
    // A reader that stops early (`| head -1`) is not an error.
    match std::io::Write::write_all(&mut std::io::stdout().lock(), text.as_bytes()) {
        Err(err) if err.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(Error::Usage(format!("cannot write to standard output: {err}")))
        }
        _ => Ok(()),
    }
}

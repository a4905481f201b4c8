//! `photon-render merge PART... -o OUT`: partial renders added into one
//! image, after the checks of [`photon_render::render::part::merge`].

use super::args::MergeCli;
use photon_render::error::Result;
use photon_render::imagefile::{self, check_writable};
use photon_render::render::part::{merge as merge_parts, read_part};

/// `photon-render merge`.
pub fn merge(cli: &MergeCli) -> Result<()> {
    check_writable(&cli.output)?;
    let parts = cli.parts.iter().map(|p| read_part(p)).collect::<Result<Vec<_>>>()?;
    let exposure = parts[0].info.exposure;
    let (film, passes) = merge_parts(parts)?;
    imagefile::write(&film.resolve()?, &cli.output, exposure)?;
    if !cli.quiet {
        eprintln!("photon-render: merged {} parts, {passes} passes, into {}", cli.parts.len(), cli.output.display());
    }
    Ok(())
}

//! The photon counts the command line asks for (`--photons`,
//! `--global-photons`, `--caustic-photons`: one count, or a sequence), and
//! the list of images they make: one per count, each with its outputs,
//! plus the contact sheets of a sequence.

use super::args::Cli;
use photon_render::error::{Error, Result};
use photon_render::scene::MAX_PHOTONS;
use photon_render::sequence;
use std::path::PathBuf;

/// Photon counts the command line asks for: fixed per map, or one map (or
/// both) running through a sequence.
pub struct PhotonCounts {
    pub global: Option<u64>,
    pub caustic: Option<u64>,
    /// The sequence, and whether it sets the global and the caustic map.
    pub sequence: Option<(Vec<u64>, bool, bool)>,
}

pub fn photon_counts(cli: &Cli) -> Result<PhotonCounts> {
    let parse = |flag: &str, spec: &Option<String>| -> Result<Option<Vec<u64>>> {
        let Some(spec) = spec.as_deref() else { return Ok(None) };
        let counts = sequence::parse_counts(spec).map_err(|e| Error::Usage(format!("--{flag}: {e}")))?;
        match counts.iter().find(|&&n| n > MAX_PHOTONS) {
            Some(n) => Err(Error::Usage(format!("--{flag}: {n} photons is more than a map may hold"))),
            None => Ok(Some(counts)),
        }
    };
    let both = parse("photons", &cli.photons)?;
    let global = parse("global-photons", &cli.global_photons)?.or_else(|| both.clone());
    let caustic = parse("caustic-photons", &cli.caustic_photons)?.or_else(|| both.clone());
    let single = |v: &Option<Vec<u64>>| v.as_ref().filter(|v| v.len() == 1).map(|v| v[0]);
    let (gs, cs) = (global.as_ref().is_some_and(|v| v.len() > 1), caustic.as_ref().is_some_and(|v| v.len() > 1));
    let sequence = match (gs, cs) {
        (false, false) => None,
        (true, true) if global == caustic => global.clone().map(|v| (v, true, true)),
        (true, true) => return Err(Error::Usage("only one photon-count sequence at a time".into())),
        (true, false) => global.clone().map(|v| (v, true, false)),
        (false, true) => caustic.clone().map(|v| (v, false, true)),
    };
    Ok(PhotonCounts { global: single(&global), caustic: single(&caustic), sequence })
}

/// One image of a run: the photons of each map and where it goes.
pub struct ImageRun {
    /// Photons emitted for the global map.
    pub global: u64,
    /// Photons emitted for the caustic map.
    pub caustic: u64,
    /// The output files.
    pub outputs: Vec<PathBuf>,
    /// Its label on a contact sheet and in the progress bar ("" alone).
    pub label: String,
}

/// The images `counts` asks for, starting from the scene's own photon
/// counts, each written to every output (numbered in a sequence), and the
/// contact sheets of a sequence (one per output folder and stem).
#[must_use]
pub fn image_runs(
    counts: &PhotonCounts,
    global: u64,
    caustic: u64,
    outputs: &[PathBuf],
) -> (Vec<ImageRun>, Vec<PathBuf>) {
    let Some((seq, sets_global, sets_caustic)) = &counts.sequence else {
        return (vec![ImageRun { global, caustic, outputs: outputs.to_vec(), label: String::new() }], Vec::new());
    };
    let runs = seq
        .iter()
        .map(|&n| ImageRun {
            global: if *sets_global { n } else { global },
            caustic: if *sets_caustic { n } else { caustic },
            outputs: outputs.iter().map(|o| sequence::numbered(o, n)).collect(),
            label: n.to_string(),
        })
        .collect();
    let mut sheets: Vec<PathBuf> = outputs.iter().map(|o| sequence::sheet_path(o)).collect();
    sheets.dedup();
    (runs, sheets)
}

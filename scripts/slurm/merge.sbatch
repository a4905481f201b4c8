#!/usr/bin/env bash
# Adds up the parts of a split render into one image (docs/cluster.md).
# scripts/slurm/submit.sh submits it to run once every array task has
# succeeded; it also runs by hand, or as a plain script, on any subset of
# finished parts.
#
# Environment (default in brackets):
#   PHOTON_RENDER  the renderer [photon-render on PATH]
#   OUT_DIR        where the parts are [parts]
#   OUTPUT         the merged image [render.exr]
#SBATCH --job-name=photon-merge
#SBATCH --output=%x-%j.log
set -euo pipefail

refuse() {
    echo "merge.sbatch: $*" >&2
    exit 2
}

render=${PHOTON_RENDER:-photon-render}
out_dir=${OUT_DIR:-parts}
output=${OUTPUT:-render.exr}
command -v "$render" >/dev/null || refuse "PHOTON_RENDER '$render' is not an executable (here: $(pwd))"
shopt -s nullglob
parts=("$out_dir"/part-*.exr)
((${#parts[@]} > 0)) || refuse "no parts to merge: nothing matches $out_dir/part-*.exr (here: $(pwd))"
echo "merge.sbatch: merging ${#parts[@]} parts from $out_dir into $output"
"$render" merge "${parts[@]}" -o "$output"
echo "merge.sbatch: wrote $output"

#!/bin/sh
# Progressive photon mapping against the path tracer, as the README's
# convergence figures and goal table show them:
#
# cornell-caustics, 256^2: a path-traced reference of REF_SPP samples in
# two halves (parts of passes 0..REF_SPP/2 and REF_SPP/2..REF_SPP, whose
# difference measures its noise), merged, unless OUT/reference.exr
# exists; then sppm and the path tracer for 60 s each, their errors
# logged after passes 1, 2, 4, ... with the caustic spot as the region.
# sphere-in-fog, 64^2: the same against tests/data's references.
# Each scene gets log-log plots of the relative MSE and the mean block
# error against seconds, both logs on the same axes, and a flat line at
# the reference's own noise (half the squared difference of its two
# halves for the relative MSE, 1/sqrt(2) of their block error).
#
#   scripts/sppm-convergence.sh [OUT] [REF_SPP]     (defaults: sppm-convergence, 8192)
set -eu
cd "$(dirname "$0")/.."
OUT="${1:-sppm-convergence}"
REF_SPP="${2:-8192}"
SPOT=165,218,200,236
BIN=./target/release/photon-render
PLOT=./target/release/examples/convergence_plot
cargo build --release --quiet --bin photon-render --example convergence_plot
mkdir -p "$OUT"

# The reference's own noise as a log of two rows: $1 the log, $2 and $3
# its two halves.
noise_log() {
    json=$("$BIN" compare "$2" "$3" --json)
    rmse=$(echo "$json" | sed 's/.*"pixel_relative_rmse":\([^,]*\).*/\1/')
    block=$(echo "$json" | sed 's/.*"mean_block_error":\([^,]*\).*/\1/')
    awk -v r="$rmse" -v b="$block" 'BEGIN {
        print "passes,photons,seconds,relative_mse,mean_block_error,region_mean_error"
        for (t = 0; t < 2; t++) printf "0,0,%s,%e,%e,\n", t ? 60 : 0.02, r * r / 2, b / sqrt(2)
    }' > "$1"
}

# $1 scene name, $2 reference, $3 title, $4 the noise log, then flags for
# both renders.
race() {
    name=$1 ref=$2 title=$3 noise=$4
    shift 4
    "$BIN" "scenes/$name.toml" --integrator sppm --passes 100000 --time-limit 60 --reference "$ref" "$@" \
        -o "$OUT/$name-sppm.exr" -o "$OUT/$name-sppm.png" --quiet
    "$BIN" "scenes/$name.toml" --integrator path --spp 100000 --time-limit 60 --reference "$ref" "$@" \
        -o "$OUT/$name-path.exr" -o "$OUT/$name-path.png" --quiet
    for column in relative_mse mean_block_error; do
        "$PLOT" "$OUT/$name-$column.png" "$title" "$column" \
            "sppm=$OUT/$name-sppm-convergence.csv" "path=$OUT/$name-path-convergence.csv" "reference's own=$noise"
    done
    for i in sppm path; do
        echo "$name, $i, last row of the log (passes, photons, seconds, relative MSE, block error, region):"
        tail -1 "$OUT/$name-$i-convergence.csv"
    done
}

if [ ! -f "$OUT/reference.exr" ]; then
    HALF=$((REF_SPP / 2))
    for half in 0 1; do
        "$BIN" scenes/cornell-caustics.toml --integrator path --pass-range "$((half * HALF))..$(((half + 1) * HALF))" \
            -o "$OUT/reference-part-$half.exr" --quiet
        "$BIN" merge "$OUT/reference-part-$half.exr" -o "$OUT/reference-half-$half.exr" --quiet
    done
    "$BIN" merge "$OUT/reference-part-0.exr" "$OUT/reference-part-1.exr" -o "$OUT/reference.exr" --quiet
fi
if [ ! -f "$OUT/reference-half-0.exr" ] || [ ! -f "$OUT/reference-half-1.exr" ]; then
    echo "sppm-convergence: $OUT/reference.exr is there but not its halves (reference-half-0.exr and -1.exr):" \
        "cannot measure its noise" >&2
    exit 2
fi
echo "cornell-caustics: one half of the reference against the other (its own noise):"
"$BIN" compare "$OUT/reference-half-0.exr" "$OUT/reference-half-1.exr" --region "$SPOT"
noise_log "$OUT/cornell-caustics-noise.csv" "$OUT/reference-half-0.exr" "$OUT/reference-half-1.exr"
race cornell-caustics "$OUT/reference.exr" "cornell-caustics 256x256" "$OUT/cornell-caustics-noise.csv" \
    --region "$SPOT"

FOG=tests/data/sphere-in-fog-path-64
echo "sphere-in-fog: one reference against the other (their own noise):"
"$BIN" compare "$FOG-2.exr" "$FOG-1.exr"
noise_log "$OUT/sphere-in-fog-noise.csv" "$FOG-2.exr" "$FOG-1.exr"
race sphere-in-fog "$FOG-1.exr" "sphere-in-fog 64x64" "$OUT/sphere-in-fog-noise.csv" --width 64 --height 64

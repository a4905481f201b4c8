#!/bin/sh
# Progressive photon mapping against the path tracer on cornell-caustics
# (256^2), as the README's convergence figure and goal table show them:
#
# 1. a path-traced reference of REF_SPP samples in two independent halves
#    (parts of passes 0..REF_SPP/2 and REF_SPP/2..REF_SPP), merged, unless
#    OUT/reference.exr exists; the halves' difference measures its noise;
# 2. sppm for at most 60 s, its error logged after passes 1, 2, 4, ...;
# 3. the path tracer for about as long, logged after 1, 2, 4, ... spp;
# 4. one log-log plot of both logs (relative MSE against seconds), and
#    the errors of each final image, spot included.
#
#   scripts/sppm-convergence.sh [OUT] [REF_SPP]     (defaults: sppm-convergence, 8192)
set -eu
cd "$(dirname "$0")/.."
OUT="${1:-sppm-convergence}"
REF_SPP="${2:-8192}"
SCENE=scenes/cornell-caustics.toml
SPOT=165,218,200,236
BIN=./target/release/photon-render
cargo build --release --quiet --bin photon-render --example convergence_plot
mkdir -p "$OUT"
if [ ! -f "$OUT/reference.exr" ]; then
    HALF=$((REF_SPP / 2))
    "$BIN" "$SCENE" --integrator path --pass-range "0..$HALF" -o "$OUT/reference-0.exr" --quiet
    "$BIN" "$SCENE" --integrator path --pass-range "$HALF..$REF_SPP" -o "$OUT/reference-1.exr" --quiet
    "$BIN" merge "$OUT/reference-0.exr" -o "$OUT/reference-half-0.exr" --quiet
    "$BIN" merge "$OUT/reference-1.exr" -o "$OUT/reference-half-1.exr" --quiet
    "$BIN" merge "$OUT/reference-0.exr" "$OUT/reference-1.exr" -o "$OUT/reference.exr" --quiet
fi
echo "the reference's own noise (one half against the other):"
"$BIN" compare "$OUT/reference-half-0.exr" "$OUT/reference-half-1.exr" --region "$SPOT"
"$BIN" "$SCENE" --integrator sppm --passes 100000 --time-limit 60 --reference "$OUT/reference.exr" \
    --region "$SPOT" -o "$OUT/sppm.exr" -o "$OUT/sppm.png" --quiet
"$BIN" "$SCENE" --integrator path --spp 512 --time-limit 60 --reference "$OUT/reference.exr" \
    --region "$SPOT" -o "$OUT/path.exr" -o "$OUT/path.png" --quiet
./target/release/examples/convergence_plot "$OUT/convergence.png" "cornell-caustics 256x256" relative_mse \
    "sppm=$OUT/sppm-convergence.csv" "path=$OUT/path-convergence.csv"
for i in sppm path; do
    echo "$i:"
    tail -1 "$OUT/$i-convergence.csv"
    "$BIN" compare "$OUT/$i.exr" "$OUT/reference.exr" --region "$SPOT"
done

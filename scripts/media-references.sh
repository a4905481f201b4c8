#!/bin/sh
# Render the path-traced references of the media scenes that
# tests/media_vs_path.rs compares the photon integrator with: 64 x 64,
# two independent halves (seeds 1 and 2) of SPP samples each, so the test
# can measure the reference's own noise from their difference. Then run
# that (ignored, long) test.
#
#   scripts/media-references.sh [SPP]      (default 8192)
set -eu
cd "$(dirname "$0")/.."
SPP="${1:-8192}"
cargo build --release --quiet
for scene in sphere-in-fog smoke; do
    for seed in 1 2; do
        ./target/release/photon-render "scenes/$scene.toml" --integrator path --width 64 --height 64 \
            --spp "$SPP" --seed "$seed" --quiet -o "tests/data/$scene-path-64-$seed.exr"
    done
done
cargo test --release --test media_vs_path -- --ignored --nocapture

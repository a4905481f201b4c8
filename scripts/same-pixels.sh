#!/usr/bin/env bash
# Same pixels before and after a change that must not change images.
#
#   scripts/same-pixels.sh BASE [SCENE...]
#
# Builds git revision BASE in a temporary worktree, renders every shipped
# scene (or the SCENEs given) at 64 x 64 with its own settings and seed,
# once with its own integrator and once with the path tracer, by BASE's
# binary and by the working tree's, and compares the decoded pixel values
# (examples/same_pixels.rs): exit status 0 when every image agrees to
# 1e-6 relative. Set BASE_TARGET to reuse a build folder for BASE.
set -euo pipefail
base=${1:?usage: scripts/same-pixels.sh BASE-REVISION [SCENE...]}
shift
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
scenes=("$@")
if [ ${#scenes[@]} -eq 0 ]; then scenes=(scenes/*.toml); fi
work=$(mktemp -d)
trap 'git worktree remove --force "$work/base" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
git worktree add --detach "$work/base" "$base" >/dev/null
base_target=${BASE_TARGET:-$work/base-target}
(cd "$work/base" && CARGO_TARGET_DIR="$base_target" cargo build --release --quiet)
cargo build --release --quiet --bin photon-render --example same_pixels
mkdir -p "$work/before" "$work/after"
status=0
for scene in "${scenes[@]}"; do
    name=$(basename "$scene" .toml)
    for integrator in own path; do
        args=(--width 64 --height 64 --quiet)
        if [ "$integrator" = path ]; then args+=(--integrator path); fi
        # A scene an integrator refuses (exit 2) must be refused by both.
        before=0 after=0
        "$base_target/release/photon-render" "$work/base/$scene" "${args[@]}" -o "$work/before/$name-$integrator.exr" \
            2>/dev/null || before=$?
        target/release/photon-render "$scene" "${args[@]}" -o "$work/after/$name-$integrator.exr" 2>/dev/null || after=$?
        if [ "$before" != 0 ] || [ "$after" != 0 ]; then
            if [ "$before" = "$after" ]; then
                echo "refused  $name-$integrator (exit $before, both)"
            else
                echo "CHANGED  $name-$integrator: exit $before before, $after after"
                status=1
            fi
        fi
    done
done
target/release/examples/same_pixels "$work/before" "$work/after" || status=1
exit $status

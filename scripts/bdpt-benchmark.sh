#!/bin/sh
# Bidirectional path tracing against the path tracer, as the README's
# table shows them: the seconds each takes to bring the mean 8x8 block
# error (docs/metrics.md) under 3 % against a long reference, on
# indirect-room, cornell-box and cornell-caustics at SIZE x SIZE.
#
# Each reference is REF_SPP bidirectional samples in two halves (parts of
# passes 0..REF_SPP/2 and REF_SPP/2..REF_SPP, merged), made unless
# OUT/NAME-reference.exr exists; one half against the other gives its own
# noise, printed with the table. Each race renders pass after pass for at
# most LIMIT seconds, logging the error after every pass; the time to 3 %
# is read off the log, between the two passes around the crossing
# (straight line in log-log). Every race runs RUNS times (the machine is
# shared: the table gives the median).
#
#   scripts/bdpt-benchmark.sh [OUT] [REF_SPP] [SIZE] [LIMIT] [RUNS]
#   (defaults: bdpt-benchmark, 2048, 128, 60, 3)
set -eu
cd "$(dirname "$0")/.."
OUT="${1:-bdpt-benchmark}"
REF_SPP="${2:-2048}"
SIZE="${3:-128}"
LIMIT="${4:-60}"
RUNS="${5:-3}"
BIN=./target/release/photon-render
cargo build --release --quiet --bin photon-render
mkdir -p "$OUT"
FLAGS="--width $SIZE --height $SIZE --quiet"

# The reference of scene $1 and its halves.
reference() {
    name=$1
    [ -f "$OUT/$name-reference.exr" ] && return
    half=$((REF_SPP / 2))
    for h in 0 1; do
        [ -f "$OUT/$name-half-$h.exr" ] && continue
        # shellcheck disable=SC2086
        "$BIN" "scenes/$name.toml" --integrator bdpt $FLAGS --pass-range "$((h * half))..$(((h + 1) * half))" \
            -o "$OUT/$name-part-$h.exr"
        "$BIN" merge "$OUT/$name-part-$h.exr" -o "$OUT/$name-half-$h.exr" --quiet
    done
    "$BIN" merge "$OUT/$name-part-0.exr" "$OUT/$name-part-1.exr" -o "$OUT/$name-reference.exr" --quiet
}

# Seconds scene $1 takes with integrator $2 (seed $3) to reach 3 %, or
# ">T" if its last render, of T seconds, did not.
race() {
    name=$1 integrator=$2 seed=$3
    stem="$OUT/$name-$integrator-$seed"
    spp=1 pt=0 pe=0
    while :; do
        # shellcheck disable=SC2086
        "$BIN" "scenes/$name.toml" --integrator "$integrator" $FLAGS --spp "$spp" --seed "$seed" \
            --report "$stem.json" -o "$stem.exr"
        t=$(tr -d ' \n' < "$stem.json" | sed 's/.*"render":\([0-9.eE+-]*\).*/\1/')
        e=$("$BIN" compare "$stem.exr" "$OUT/$name-reference.exr" --json |
            sed 's/.*"mean_block_error":\([^,]*\).*/\1/')
        echo "$integrator $spp $t $e" >> "$stem.log"
        done=$(awk -v t="$t" -v e="$e" -v pt="$pt" -v pe="$pe" -v limit="$LIMIT" 'BEGIN {
            if (e <= 0.03) {
                if (pt > 0 && pe > 0.03) t = exp(log(pt) + (log(t) - log(pt)) * (log(0.03) - log(pe)) / (log(e) - log(pe)))
                printf "%.3f", t
            } else if (t >= limit) printf ">%.1f", t
        }')
        if [ -n "$done" ]; then
            echo "$done"
            return
        fi
        pt=$t pe=$e spp=$((spp * 2))
    done
}

median() {
    sort -n | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'
}

SCENES="indirect-room cornell-box cornell-caustics"
for name in $SCENES; do
    reference "$name"
done
[ "$RUNS" -gt 0 ] || exit 0
echo "| scene | path (s) | bdpt (s) | path / bdpt | reference's own block error (half its halves' difference) |"
echo "|---|---|---|---|---|"
for name in $SCENES; do
    noise=$("$BIN" compare "$OUT/$name-half-0.exr" "$OUT/$name-half-1.exr" --json |
        sed 's/.*"mean_block_error":\([^,]*\).*/\1/')
    path_times="" bdpt_times=""
    r=1
    while [ "$r" -le "$RUNS" ]; do
        path_times="$path_times $(race "$name" path "$r")"
        bdpt_times="$bdpt_times $(race "$name" bdpt "$r")"
        r=$((r + 1))
    done
    p=$(echo "$path_times" | tr ' ' '\n' | grep . | tr -d '>' | median)
    b=$(echo "$bdpt_times" | tr ' ' '\n' | grep . | tr -d '>' | median)
    case "$path_times" in *">"*) p=">$p" ;; esac
    case "$bdpt_times" in *">"*) b=">$b" ;; esac
    ratio=$(awk -v p="${p#>}" -v b="${b#>}" 'BEGIN { printf "%.2f", p / b }')
    case "$p" in ">"*) ratio=">$ratio" ;; esac
    echo "| $name ${SIZE}x$SIZE | $p ($path_times ) | $b ($bdpt_times ) | $ratio | $(awk -v n="$noise" 'BEGIN { printf "%.2f %%", n * 100 / 2 }') |"
done

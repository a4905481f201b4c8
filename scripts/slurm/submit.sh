#!/usr/bin/env bash
# Submits a split render to Slurm (docs/cluster.md): a job array of TASKS
# tasks, each rendering its interleaved share of PASSES passes
# (render.sbatch), then a merge job (merge.sbatch) that runs once every task
# has succeeded.
#
#   SCENE=scene.toml PASSES=64 TASKS=16 scripts/slurm/submit.sh [SBATCH-OPTION...]
#
# Run it from a folder on storage that every node sees: the jobs start in
# it, and relative paths (SCENE, OUT_DIR, OUTPUT, PHOTON_RENDER) are taken
# from it. SBATCH-OPTIONs go to the array's sbatch (e.g. --cpus-per-task=16,
# --time=1:00:00); options for both jobs are best given as sbatch's own
# environment variables (SBATCH_PARTITION, SBATCH_ACCOUNT, ...).
#
# Environment (default in brackets):
#   SCENE, PASSES, TASKS  required
#   PHOTON_RENDER  the renderer [photon-render on PATH]
#   OUT_DIR        where the parts go [parts]
#   OUTPUT         the merged image [render.exr]
#   RENDER_FLAGS   more photon-render flags, split at spaces [none]
#   ARRAY_LIMIT    at most this many tasks at once [no limit]
#
# Prints the two job ids as array_job_id=N and merge_job_id=N.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

refuse() {
    echo "submit.sh: $*" >&2
    exit 2
}
is_positive() { [[ $1 =~ ^[1-9][0-9]*$ ]]; }

[[ -n ${SCENE:-} ]] || refuse "SCENE is not set (the scene file to render)"
[[ -n ${PASSES:-} ]] || refuse "PASSES is not set (the number of passes of the whole render)"
[[ -n ${TASKS:-} ]] || refuse "TASKS is not set (the number of array tasks)"
is_positive "$PASSES" || refuse "PASSES='$PASSES' is not a positive whole number"
is_positive "$TASKS" || refuse "TASKS='$TASKS' is not a positive whole number"
((TASKS <= PASSES)) || refuse "TASKS=$TASKS is more than PASSES=$PASSES: some tasks would have no pass"
[[ -r $SCENE ]] || refuse "SCENE '$SCENE' is not a readable file (here: $(pwd))"
command -v sbatch >/dev/null || refuse "sbatch is not on PATH"

export SCENE PASSES TASKS
export PHOTON_RENDER=${PHOTON_RENDER:-photon-render}
export OUT_DIR=${OUT_DIR:-parts}
export OUTPUT=${OUTPUT:-render.exr}
export RENDER_FLAGS=${RENDER_FLAGS:-}
command -v "$PHOTON_RENDER" >/dev/null || refuse "PHOTON_RENDER '$PHOTON_RENDER' is not an executable (here: $(pwd))"

array=0-$((TASKS - 1))
if [[ -n ${ARRAY_LIMIT:-} ]]; then
    is_positive "$ARRAY_LIMIT" || refuse "ARRAY_LIMIT='$ARRAY_LIMIT' is not a positive whole number"
    array+=%$ARRAY_LIMIT
fi

# --parsable prints "id" or "id;cluster".
array_job_id=$(sbatch --parsable --export=ALL --array="$array" "$@" "$here/render.sbatch")
array_job_id=${array_job_id%%;*}
merge_job_id=$(sbatch --parsable --export=ALL --dependency="afterok:$array_job_id" \
    --kill-on-invalid-dep=yes "$here/merge.sbatch")
merge_job_id=${merge_job_id%%;*}
echo "array_job_id=$array_job_id"
echo "merge_job_id=$merge_job_id"

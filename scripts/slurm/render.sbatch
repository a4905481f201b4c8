#!/usr/bin/env bash
# One task of a photon-render job array (docs/cluster.md).
#
# Task i of TASKS renders the interleaved passes i, i+TASKS, i+2*TASKS, ...
# of a render of PASSES passes into OUT_DIR/part-i.exr; merge.sbatch then
# adds the parts up. Submit it with scripts/slurm/submit.sh, or by hand:
#
#   SCENE=scene.toml PASSES=64 sbatch --array=0-7 scripts/slurm/render.sbatch
#
# The same script runs as a Kubernetes Indexed Job's container command: it
# takes the task index from SLURM_ARRAY_TASK_ID, or from JOB_COMPLETION_INDEX
# when SLURM_ARRAY_TASK_ID is unset (there TASKS must be given).
#
# Environment (default in brackets):
#   PHOTON_RENDER  the renderer [photon-render on PATH]
#   SCENE          the scene file (required)
#   PASSES         the number of passes of the whole render (required)
#   TASKS          the number of tasks [SLURM_ARRAY_TASK_COUNT]
#   OUT_DIR        where the parts go [parts]
#   RENDER_FLAGS   more photon-render flags, split at spaces [none]
#
# Cores per task: photon-render uses every core it may run on. Ask for
# them at submission (scripts/slurm/submit.sh --cpus-per-task=16) or
# remove one '#' from the line below; where the cluster does not pin tasks
# to their cores, also put --threads N in RENDER_FLAGS.
##SBATCH --cpus-per-task=16
#SBATCH --job-name=photon-render
#SBATCH --output=%x-%A_%a.log
set -euo pipefail

refuse() {
    echo "render.sbatch: $*" >&2
    exit 2
}
is_index() { [[ $1 =~ ^(0|[1-9][0-9]*)$ ]]; }
is_positive() { [[ $1 =~ ^[1-9][0-9]*$ ]]; }

id=${SLURM_ARRAY_TASK_ID:-${JOB_COMPLETION_INDEX:-}}
[[ -n $id ]] || refuse "no task index: run as a Slurm array task (SLURM_ARRAY_TASK_ID) or a Kubernetes Indexed Job (JOB_COMPLETION_INDEX)"
[[ -n ${SCENE:-} ]] || refuse "SCENE is not set (the scene file to render)"
[[ -n ${PASSES:-} ]] || refuse "PASSES is not set (the number of passes of the whole render)"
tasks=${TASKS:-${SLURM_ARRAY_TASK_COUNT:-}}
[[ -n $tasks ]] || refuse "TASKS is not set (the number of tasks), and this is not a Slurm array task"
is_index "$id" || refuse "task index '$id' is not a whole number"
is_positive "$PASSES" || refuse "PASSES='$PASSES' is not a positive whole number"
is_positive "$tasks" || refuse "TASKS='$tasks' is not a positive whole number"
((id < tasks)) || refuse "task index $id is not below TASKS=$tasks (array indices run from 0 to TASKS-1)"
[[ -r $SCENE ]] || refuse "SCENE '$SCENE' is not a readable file (here: $(pwd))"
render=${PHOTON_RENDER:-photon-render}
command -v "$render" >/dev/null || refuse "PHOTON_RENDER '$render' is not an executable (here: $(pwd))"
out_dir=${OUT_DIR:-parts}
read -r -a flags <<<"${RENDER_FLAGS:-}"

if ((id >= PASSES)); then
    echo "render.sbatch: task $id: no pass to render (PASSES=$PASSES, TASKS=$tasks)"
    exit 0
fi
mkdir -p "$out_dir"
part=$out_dir/part-$id.exr
count=$(((PASSES - id + tasks - 1) / tasks))
echo "render.sbatch: task $id of $tasks on $(hostname): $count of $PASSES passes" \
    "($id to $((id + (count - 1) * tasks)) in steps of $tasks) -> $part"
start=$SECONDS
"$render" "$SCENE" --pass-range "$id..$PASSES" --pass-stride "$tasks" -o "$part" --quiet ${flags[@]+"${flags[@]}"}
echo "render.sbatch: task $id done in $((SECONDS - start)) s"

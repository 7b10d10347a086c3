#!/usr/bin/env bash
# One array task of scripts/farm/submit.sh: tile (task % TILES) of frame
# FIRST + task / TILES, rendered by `patchtrace render --tile`.
#
# usage (by sbatch --array): task.sh BIN SCENE WORK EXT TILES FRAMES FPS FIRST [RENDER OPTIONS...]
#SBATCH --job-name=patchtrace
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?task.sh runs as a task of a Slurm job array (see submit.sh)}"
bin="$1" scene="$2" work="$3" ext="$4" tiles="$5" frames="$6" fps="$7" first="$8"
shift 8
task="$SLURM_ARRAY_TASK_ID"
tile=$(( task % tiles ))
args=(--tile "$tile/$tiles" --threads "${SLURM_CPUS_PER_TASK:-1}")
if [ "$frames" -gt 0 ]; then
  frame=$(( first + task / tiles ))
  args+=(--frame "$frame" --fps "$fps")
else
  frame=still
fi
echo "slurm job ${SLURM_ARRAY_JOB_ID}_${task} on ${SLURMD_NODENAME:-?}: frame $frame, tile $tile/$tiles"
"$bin" render "$scene" -o "$work/$frame.tile-$tile.$ext" "${args[@]}" "$@"

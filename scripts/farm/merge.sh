#!/usr/bin/env bash
# The job after the array of scripts/farm/submit.sh: each frame's tiles put
# together by `patchtrace merge`, which refuses missing, overlapping or
# mismatched tiles.
#
# usage (by sbatch): merge.sh BIN WORK EXT TILES FRAMES FIRST OUT
set -euo pipefail
: "${SLURM_JOB_ID:?merge.sh runs as a Slurm job (see submit.sh)}"
bin="$1" work="$2" ext="$3" tiles="$4" frames="$5" first="$6" out="$7"
echo "slurm job $SLURM_JOB_ID on ${SLURMD_NODENAME:-?}: merging"
merge_frame() {  # FRAME-NAME OUTPUT
  local list=() t
  for (( t = 0; t < tiles; t++ )); do list+=("$work/$1.tile-$t.$ext"); done
  "$bin" merge "${list[@]}" -o "$2"
}
if [ "$frames" -gt 0 ]; then
  for (( f = first; f < first + frames; f++ )); do
    # shellcheck disable=SC2059 # OUT is the frame pattern
    merge_frame "$f" "$(printf "$out" "$f")"
  done
else
  merge_frame still "$out"
fi

#!/usr/bin/env bash
# Render a still or an animation on a Slurm cluster with patchtrace: one job
# array task per tile of each frame (`patchtrace render --tile I/N`), then one
# job, dependent on the whole array succeeding, that merges each frame's tiles
# (`patchtrace merge`). Slurm does all the scheduling; see docs/farm.md.
#
# usage: scripts/farm/submit.sh [options] SCENE OUT [-- RENDER OPTIONS...]
#
#   OUT               the image (.png or .exr); with --frames, a printf
#                     pattern with one integer, e.g. frames/orbit-%04d.png
#   --tiles N         tiles per frame (default 1: each task renders a frame)
#   --frames F        render frames FIRST .. FIRST+F-1 (default: a still)
#   --fps R           frames per second of --frames (required with it)
#   --first K         the first frame (default 0)
#   --cpus C          CPUs (and render threads) per task (default 1)
#   --work DIR        where the tiles go (default: OUT's folder/tiles-JOBNAME);
#                     must be on a file system every node sees
#   --name NAME       job name (default patchtrace)
#   --patchtrace BIN  the patchtrace binary on the nodes (default: patchtrace
#                     on PATH)
#   --wait            return only when the merge job has ended; fail unless it
#                     completed (a failed task cancels it)
#
# Everything after `--` goes to every `patchtrace render` (--width, --spp, ...).
# Other sbatch settings (partition, time limit, account) come from sbatch's
# own environment variables (SBATCH_PARTITION, SBATCH_TIMELIMIT, ...).
# Prints the array job's and the merge job's ids.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tiles=1 frames=0 fps="" first=0 cpus=1 work="" name=patchtrace bin=patchtrace wait=()
die() { echo "submit.sh: $*" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --tiles) tiles="$2"; shift 2 ;;
    --frames) frames="$2"; shift 2 ;;
    --fps) fps="$2"; shift 2 ;;
    --first) first="$2"; shift 2 ;;
    --cpus) cpus="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --name) name="$2"; shift 2 ;;
    --patchtrace) bin="$2"; shift 2 ;;
    --wait) wait=(--wait); shift ;;
    --) break ;;
    -*) die "unknown option $1 (see the comment at the top of this script)" ;;
    *) break ;;
  esac
done
[ $# -ge 2 ] || die "expected SCENE OUT (see the comment at the top of this script)"
scene="$1" out="$2"; shift 2
if [ $# -gt 0 ]; then
  [ "$1" = "--" ] || die "render options go after --, found $1"
  shift
fi
for v in tiles frames first cpus; do
  [[ "${!v}" =~ ^[0-9]+$ ]] || die "--$v must be a whole number, not ${!v}"
done
[ "$tiles" -ge 1 ] || die "--tiles must be at least 1"
[ "$cpus" -ge 1 ] || die "--cpus must be at least 1"
if [ "$frames" -gt 0 ]; then
  [ -n "$fps" ] || die "--frames needs --fps"
  # printf fails on a pattern without a number to fill in.
  [ "$(printf "$out" 0)" != "$(printf "$out" 1)" ] \
    || die "with --frames, OUT must hold a printf integer such as %04d, not $out"
else
  [ -z "$fps" ] || die "--fps goes with --frames"
fi
ext="${out##*.}"
case "$ext" in png|exr) ;; *) die "OUT must end in .png or .exr, not $out" ;; esac

# Absolute paths: the jobs may start in another folder.
abs() { (cd "$(dirname "$1")" && echo "$(pwd)/$(basename "$1")"); }
scene="$(abs "$scene")"
out_dir="$(dirname "$out")"
mkdir -p "$out_dir"
out="$(abs "$out")"
[ -n "$work" ] || work="$(dirname "$out")/tiles-$name"
mkdir -p "$work/log"
work="$(cd "$work" && pwd)"
count=$(( tiles * (frames > 0 ? frames : 1) ))

array=$(sbatch --parsable --job-name="$name" --array="0-$((count - 1))" \
  --cpus-per-task="$cpus" --output="$work/log/task-%A_%a.out" \
  "$here/task.sh" "$bin" "$scene" "$work" "$ext" "$tiles" "$frames" "${fps:-0}" "$first" "$@")
array="${array%%;*}"
merge=$(sbatch --parsable --job-name="$name-merge" --dependency="afterok:$array" \
  --kill-on-invalid-dep=yes --output="$work/log/merge-%j.out" "${wait[@]}" \
  "$here/merge.sh" "$bin" "$work" "$ext" "$tiles" "$frames" "$first" "$out")
merge="${merge%%;*}"
echo "array job $array ($count tasks), merge job $merge"
if [ ${#wait[@]} -gt 0 ]; then
  # sbatch --wait reports a job cancelled before it ran (a task failed, so
  # its dependency can never be met) as a success: ask Slurm how it ended.
  state="$(scontrol show job "$merge" 2>/dev/null | grep -o 'JobState=[A-Z_]*' || true)"
  if [ "$state" != "JobState=COMPLETED" ]; then
    echo "submit.sh: the merge job ended ${state:-in an unknown state}; the tasks' logs are in $work/log" >&2
    exit 1
  fi
fi

#!/usr/bin/env bash
# Issue 27, DEV seeds: does the "moved" sequencer (a pause counts only once the subtask's object has
# moved) stop the early switches the pause rule makes on the policy (docs/findings/cook.md section 4)?
# HAND's cook adapters on the benchmark's 3000-step bases (configs/dev_cook_3000.toml: 3 dev cook
# demos, dev trial seeds 10000+), with one cue per sub-trajectory, sequenced by "pause" and by
# "moved" at several moved_frac; the report's chain (each subtask given the one before) and the
# sequencer's switch minus the detector's done step ("early": switched before the subtask was done).
# Run from a clone whose data/play is the benchmark's, with the benchmark's store (it shares the bases):
#   bash experiments/sequencer_moved.sh /path/to/benchmark/store > experiments/sequencer_moved.out
set -euo pipefail
STORE=${1:-.hand/store}
BASES=${BASES:-1}
H=".venv/bin/hand --store $STORE --config configs/dev_cook_3000.toml --set run.bases=$BASES"
echo "# $(date -u +%F), $(git rev-parse --short HEAD), configs/dev_cook_3000.toml, run.bases=$BASES, dev seeds only"
$H sim data > /dev/null
IFS=';' read -r -a arms <<< "${ARMS:-sequence=none;sequence=pause;sequence=moved moved_frac=0.05;sequence=moved moved_frac=0.1}"
for arm in "${arms[@]}"; do
  sets=()
  for kv in $arm; do sets+=(--set "stages.goal_vote.$kv"); done
  echo "## $arm"
  $H "${sets[@]}" report policy --out "${TMPDIR:-/tmp}/sequencer_moved" 2>/dev/null \
    | grep -E "^\| (task|cook) |^- .* cook, each subtask|sequencer switch" || true
done

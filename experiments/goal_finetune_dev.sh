#!/usr/bin/env bash
# Issue 11, dev seeds: HAND's adapters on the goal-cue base, at the default fine-tune steps and fewer
# (fewer steps = a faster `hand adapt`). Base and blind on the same trial seeds. Run from a clone whose
# data/play is the benchmark's, with the benchmark's store (it shares the base and the tokens):
#   bash experiments/goal_finetune_dev.sh /path/to/benchmark/store > experiments/goal_finetune_dev.out
set -euo pipefail
STORE=${1:-.hand/store}
H=".venv/bin/hand --store $STORE --config configs/dev_benchmark.toml --set run.jobs=1"
$H sim data > /dev/null
for steps in ${STEPS:-300 100}; do
  $H --set stages.finetune.steps=$steps run evaluate.base evaluate.blind evaluate.hand > /dev/null
  .venv/bin/python experiments/policy_cells.py --store "$STORE" --config configs/dev_benchmark.toml \
    --set stages.finetune.steps=$steps --nodes evaluate.hand evaluate.base evaluate.blind
done

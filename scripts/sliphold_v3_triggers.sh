#!/usr/bin/env bash
# PredictorTrigger on SlipHold-v3 with the physics-v3 GRUs, under the paper's rule (5 slip
# decisions of one class in a row) and under the confidence threshold each network's model card
# calibrates (predictor_trigger:<c>), the calibrated trigger's warning on the nominal grip's
# episodes (scripts/trigger_lead.py --confidence), then the entries paired episode by episode:
#
#   scripts/sliphold_v3_triggers.sh [entries] [lead] [tables]   (all three by default; WORKERS=2 in the environment)
#
# The entries go to leaderboards/results/SlipHold-v3/ (logged in its COMMAND file). The committed
# no_reaction and predictor_trigger_v2 entries were made on another machine, where the episodes
# do not replay bit for bit (README, SlipHold-v3), so both are run again here (in out/same-machine/,
# their results and episode records then copied to docs/leaderboard/SlipHold-v3-same-machine/) and
# the tables pair the new entries with those.
set -euo pipefail
cd "$(dirname "$0")/.."
TASK=SlipHold-v3
LOG=leaderboards/results/$TASK/COMMAND
source scripts/provenance.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=1
WORKERS=${WORKERS:-2}
SAME=out/same-machine  # a leaderboard root: the specs, and results/ of the re-runs
KEPT=docs/leaderboard/$TASK-same-machine  # where the re-runs' results/ are kept
mkdir -p "$SAME"
ln -sfn "$PWD/leaderboards/specs" "$SAME/specs"
# the thresholds calibrated on each network's training-file validation split to <= 10 % false
# triggers (docs/predictors/v3/<name>/evaluation.json, online.calibration.threshold)
threshold() { python -c "import json, sys; print(json.load(open(sys.argv[1]))['online']['calibration']['threshold'])" \
                "docs/predictors/v3/$1/evaluation.json"; }
board() { timed python -m softgrasp_gym.cli leaderboard run --task "$TASK" --workers "$WORKERS" --no-progress --episode-records "$@"; }
lead() {  # the calibrated trigger's warning on the nominal grip's episodes
  local name=softhand-averta17-$1
  timed python scripts/trigger_lead.py --task "$TASK" --predictor "$name" --confidence "$(threshold "$name")" \
    --out "docs/leaderboard/$TASK-trigger-lead-$1-calibrated.json" > /dev/null
}
NEW=(leaderboards/results:predictor_trigger_v3_gru1 leaderboards/results:predictor_trigger_v3_gru1_calibrated
     leaderboards/results:predictor_trigger_v3_stream_gru1 leaderboards/results:predictor_trigger_v3_stream_gru1_calibrated)
stage() {
  case $1 in
    entries)
      board --root "$SAME" --entry no_reaction --policy no_reaction
      board --root "$SAME" --entry predictor_trigger_v2 --policy predictor_trigger --predictor softhand-averta17-v2-gru1
      for net in v3-gru1 v3-stream-gru1; do
        local name=softhand-averta17-$net entry=predictor_trigger_${net//-/_}
        board --entry "$entry" --policy predictor_trigger --predictor "$name"
        board --entry "${entry}_calibrated" --policy "predictor_trigger:$(threshold "$name")" --predictor "$name"
      done
      mkdir -p "$KEPT/$TASK"
      cp "$SAME/results/$TASK"/{no_reaction,predictor_trigger_v2}.{json,episodes.jsonl} "$KEPT/$TASK/" ;;
    lead)  # one process each, both at once
      lead v3-gru1 & local first=$!
      lead v3-stream-gru1 & local second=$!
      wait "$first"
      wait "$second" ;;
    tables)  # paired against the nominal grip, then against the v2 GRU's trigger
      timed python scripts/paired_entries.py --task "$TASK" --results "$KEPT" \
        --entries no_reaction predictor_trigger_v2 "${NEW[@]}" --out docs/leaderboard/$TASK-triggers.md
      timed python scripts/paired_entries.py --task "$TASK" --results "$KEPT" \
        --entries predictor_trigger_v2 "${NEW[@]}" --out docs/leaderboard/$TASK-triggers-vs-v2.md ;;
    *) echo "unknown stage $1; expected entries, lead or tables" >&2; exit 2 ;;
  esac
}
if [ $# -eq 0 ]; then set -- entries lead tables; fi
for s in "$@"; do stage "$s"; done

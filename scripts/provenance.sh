# Sourced by the scripts that make committed results (scripts/averta_predictors.sh, sliphold_v2_leaderboard.sh,
# scripts/arapi_classifiers.sh): refuse a dirty tree, check that softgrasp_gym is imported
# from this checkout, and log each command with its wall time and commit to $LOG.
# Needs LOG set before sourcing; sets COMMIT.
# Outputs (leaderboards/results, docs: softgrasp_gym.leaderboard.OUTPUT_FOLDERS) may differ, as a
# script run in stages appends to its COMMAND log; changed code or weights may not.
if [ -n "$(git status --porcelain --untracked-files=no -- . ':(top,exclude)leaderboards/results' ':(top,exclude)docs')" ]; then
  echo "refusing to run on a dirty tree (commit first; the commit is recorded in $LOG)" >&2
  exit 1
fi
COMMIT=$(git rev-parse HEAD)
mkdir -p "$(dirname "$LOG")"
note() { printf '%s\n' "$*" >> "$LOG"; }
timed() {  # run a command, log it with its wall time
  local t0=$SECONDS
  "$@"
  note "$(printf '%q ' "$@")  # $((SECONDS - t0)) s, commit $COMMIT, $(date -u +%FT%TZ)"
}
python -c "import softgrasp_gym, sys; sys.exit(0 if softgrasp_gym.__file__.startswith('$PWD/') else 'softgrasp_gym imported from ' + softgrasp_gym.__file__ + ', not this checkout: set PYTHONPATH=$PWD')"

#!/usr/bin/env bash
# Mutation testing (cargo-mutants, from crates.io) of the code whose bugs the suite exists to
# catch: the regime predicates and their priority, the summary record and its column table,
# the analysis (fronts, knees, robust scores, bisection) and the boundary search. cargo-mutants
# tests the mutants in a shuffled order, so a run the budget stops is a random sample of the
# set. Not part of CI: every mutant rebuilds the crate (the `mutants` profile: release with
# incremental rebuilds, ~10-20 s on the 2-core machine instead of release's ~65 s) and reruns
# the tests that exercise these files, so the run is bounded by a time budget:
# FRE_MUTANTS_MINUTES, default 60. Mutants not reached by then are counted as such.
#
#   scripts/mutants.sh                              # the default file set
#   scripts/mutants.sh src/analysis/boundary.rs     # the files a change touched
#   scripts/mutants.sh --rerun-missed               # only the last run's missed mutants, again
#   scripts/mutants.sh --summary                    # rewrite SUMMARY.md from the last runs
#
# A mutant is detected when the tests fail on it ("caught") or hang past cargo-mutants' test
# timeout ("timed out": for example a bisection that never narrows); "missed" means the
# tests pass with the mutant in place. --rerun-missed tests the missed mutants of the last
# full run against today's tests (after tests were added for them) and writes its own table
# beside the first.
#
# Builds in target/mutants (its own target folder: the first run compiles the dependencies
# once) and writes results/mutants/SUMMARY.md (the caught/missed tables and every missed
# mutant) beside cargo-mutants' own lists under results/mutants/mutants.out/ (and rerun/).
set -euo pipefail
cd "$(dirname "$0")/.."
out=results/mutants
count() { [ -f "$1/$2.txt" ] && wc -l < "$1/$2.txt" || echo 0; }
# One run's table: its folder, a heading.
table() {
  local dir=$1 caught missed timeouts unviable tested
  # shellcheck disable=SC1091
  . "$dir/run.env"
  caught=$(count "$dir/mutants.out" caught); missed=$(count "$dir/mutants.out" missed)
  timeouts=$(count "$dir/mutants.out" timeout); unviable=$(count "$dir/mutants.out" unviable)
  tested=$((caught + missed + timeouts))
  echo "\`scripts/mutants.sh $files\` with cargo-mutants $version, $day, $minutes min of a $budget min budget$( [ "$status" -eq 124 ] && echo ', stopped by the budget')."
  echo
  echo "| files | mutants | caught | timed out | missed | unviable (did not build) | not reached |"
  echo "|---|---|---|---|---|---|---|"
  echo "| $files | $total | $caught | $timeouts | $missed | $unviable | $((total - tested - unviable)) |"
  echo
  if [ "$tested" -gt 0 ]; then
    echo "Detected (caught or timed out): $((caught + timeouts)) of $tested mutants built and tested ($(( 100 * (caught + timeouts) / tested )) %)."
    echo
  fi
}
summary() {
  {
    echo "# Mutation testing"
    echo
    echo "## The run"
    echo
    table "$out"
    if [ -f "$out/rerun/run.env" ]; then
      echo "## The missed mutants again, after tests were added for them"
      echo
      table "$out/rerun"
      echo "## Still missed"
      echo
      if [ "$(count "$out/rerun/mutants.out" missed)" -gt 0 ]; then
        sed 's/^/- /' "$out/rerun/mutants.out/missed.txt"
      else
        echo "none"
      fi
    else
      echo "## Missed mutants"
      echo
      if [ "$(count "$out/mutants.out" missed)" -gt 0 ]; then
        sed 's/^/- /' "$out/mutants.out/missed.txt"
      else
        echo "none"
      fi
    fi
  } > "$out/SUMMARY.md"
  cat "$out/SUMMARY.md"
}
if [ "${1:-}" = "--summary" ]; then
  summary
  exit 0
fi
command -v cargo-mutants >/dev/null 2>&1 || cargo install cargo-mutants --locked
rerun=0
if [ "${1:-}" = "--rerun-missed" ]; then
  rerun=1
  shift
fi
files=("$@")
[ ${#files[@]} -gt 0 ] || files=(src/model/regime.rs src/model/record.rs src/model/columns.rs 'src/analysis/*.rs' src/explore/boundaries.rs)
args=()
for f in "${files[@]}"; do args+=(--file "$f"); done
dest=$out
if [ "$rerun" -eq 1 ]; then
  dest=$out/rerun
  # One exact-name filter per missed mutant of the last run.
  while IFS= read -r name; do
    args+=(-F "^$(printf '%s' "$name" | sed 's/[][\.*^$(){}?+|/]/\\&/g')\$")
  done < "$out/mutants.out/missed.txt"
else
  rm -rf "$out/rerun"
fi
mkdir -p "$dest"
budget=${FRE_MUTANTS_MINUTES:-60}
total=$(cargo mutants "${args[@]}" --list 2>/dev/null | wc -l)
start=$(date +%s)
# The test targets go to both the build and the test invocation (--cargo-arg), so a mutant
# builds only the binaries it runs.
tests=()
for t in --lib --test=answers --test=model_invariants --test=record_from_trace --test=regimes --test=sweeps; do
  tests+=("--cargo-arg=$t")
done
set +e
CARGO_TARGET_DIR="$PWD/target/mutants" timeout "${budget}m" cargo mutants "${args[@]}" \
  --profile mutants --jobs 1 --output "$dest" "${tests[@]}"
status=$?
set -e
cat > "$dest/run.env" <<ENV
files='${files[*]}$( [ "$rerun" -eq 1 ] && echo ' --rerun-missed')'
version='$(cargo mutants --version | cut -d' ' -f2)'
day='$(date -u +%Y-%m-%d)'
minutes=$(( ($(date +%s) - start + 59) / 60 ))
budget=$budget
status=$status
total=$total
ENV
summary

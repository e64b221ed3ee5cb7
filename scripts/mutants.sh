#!/usr/bin/env bash
# Mutation testing (cargo-mutants, from crates.io) of the code whose bugs the suite exists to
# catch: the regime predicates and their priority, the summary record and its column table,
# the analysis (fronts, knees, robust scores, bisection) and the boundary search. cargo-mutants
# tests the mutants in source order, so a run the budget stops has not reached the last files;
# `--iterate` continues where it stopped. Not part of CI: every mutant rebuilds the crate (the `mutants` profile: release with
# incremental rebuilds, ~10-20 s on the 2-core machine instead of release's ~65 s) and reruns
# the tests that exercise these files, so the run is bounded by a time budget:
# FRE_MUTANTS_MINUTES, default 60. Mutants not reached by then are counted as such.
#
#   scripts/mutants.sh                              # the default file set
#   scripts/mutants.sh crates/explore/src/analysis/boundary.rs     # the files a change touched
#   scripts/mutants.sh --iterate                    # continue: skip what the last runs caught
#   scripts/mutants.sh --summary                    # rewrite SUMMARY.md from the last runs
#   FRE_MUTANTS_RE='from_totals' FRE_MUTANTS_OUT=results/mutants/from-totals \
#     scripts/mutants.sh crates/model/src/record.rs  # only the mutants whose name matches, elsewhere
#
# A mutant is detected when the tests fail on it ("caught") or hang past cargo-mutants' test
# timeout ("timed out": for example a bisection that never narrows); "missed" means the
# tests pass with the mutant in place. --iterate (cargo-mutants' own, plus the earlier
# timeouts, which are detected already and would each cost a full test timeout again) skips
# the mutants the earlier runs detected or could not build, and tests the rest, the missed
# ones again (against today's tests) and those not reached, within a new budget; the table
# counts all runs together.
#
# Builds in target/mutants (its own target folder: the first run compiles the dependencies
# once) and writes results/mutants/SUMMARY.md (the caught/missed tables and every missed
# mutant) beside cargo-mutants' own lists under results/mutants/mutants.out/.
set -euo pipefail
cd "$(dirname "$0")/.."
# FRE_MUTANTS_OUT: where this run's lists and SUMMARY.md go (a focused run keeps the default
# set's apart); FRE_MUTANTS_RE: test only the mutants whose name matches (cargo-mutants' -F).
out=${FRE_MUTANTS_OUT:-results/mutants}
count() { { cat "$1/$2.txt" "$1/../$2.earlier.txt" 2>/dev/null || true; } | sort -u | grep -c . || true; }
# One run's table: its folder, a heading.
table() {
  local dir=$1 caught missed timeouts unviable tested re= targets= filters=
  # shellcheck disable=SC1091
  . "$dir/run.env"
  caught=$(count "$dir/mutants.out" caught); missed=$(count "$dir/mutants.out" missed)
  timeouts=$(count "$dir/mutants.out" timeout); unviable=$(count "$dir/mutants.out" unviable)
  tested=$((caught + missed + timeouts))
  echo "\`${re:+FRE_MUTANTS_RE='$re' }${targets:+FRE_MUTANTS_TESTS='$targets' }${filters:+FRE_MUTANTS_FILTER='$filters' }scripts/mutants.sh $files\` with cargo-mutants $version, $day, $minutes min of a $budget min budget$( [ "$status" -eq 124 ] && echo ', stopped by the budget')."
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
    table "$out"
    echo "## Missed mutants"
    echo
    if [ "$(count "$out/mutants.out" missed)" -gt 0 ]; then
      sed 's/^/- /' "$out/mutants.out/missed.txt"
    else
      echo "none"
    fi
  } > "$out/SUMMARY.md"
  cat "$out/SUMMARY.md"
}
if [ "${1:-}" = "--summary" ]; then
  summary
  exit 0
fi
command -v cargo-mutants >/dev/null 2>&1 || cargo install cargo-mutants --locked
iterate=()
earlier=0
earlier_budget=0
if [ "${1:-}" = "--iterate" ]; then
  iterate=(--iterate)
  shift
  # shellcheck disable=SC1091
  earlier=$(. "$out/run.env"; echo "$minutes")
  # shellcheck disable=SC1091
  earlier_budget=$(. "$out/run.env"; echo "$budget")
  # What the earlier runs detected or could not build, kept for the table (the timeouts are
  # also excluded below).
  for kind in caught timeout unviable; do
    { cat "$out/mutants.out/$kind.txt" "$out/$kind.earlier.txt" 2>/dev/null || true; } | sort -u > "$out/$kind.earlier.tmp"
    mv "$out/$kind.earlier.tmp" "$out/$kind.earlier.txt"
  done
else
  rm -f "$out"/*.earlier.txt
fi
files=("$@")
[ ${#files[@]} -gt 0 ] || files=(crates/model/src/regime.rs crates/model/src/record.rs crates/model/src/columns.rs 'crates/explore/src/analysis/*.rs' crates/explore/src/decision/scores.rs crates/explore/src/boundaries.rs)
# The files are in the workspace's crates and the tests that reach them in the fre package:
# mutate any crate's files, run every crate's tests named below.
args=(--workspace --test-workspace=true)
for f in "${files[@]}"; do args+=(--file "$f"); done
[ -z "${FRE_MUTANTS_RE:-}" ] || args+=(-F "$FRE_MUTANTS_RE")
mkdir -p "$out"
excludes=()
if [ -f "$out/timeout.earlier.txt" ]; then
  while IFS= read -r name; do
    excludes+=(-E "^$(printf '%s' "$name" | sed 's/[][\.*^$(){}?+|/]/\\&/g')\$")
  done < "$out/timeout.earlier.txt"
fi
budget=${FRE_MUTANTS_MINUTES:-60}
total=$(cargo mutants "${args[@]}" --list 2>/dev/null | wc -l)
start=$(date +%s)
# The test targets go to both the build and the test invocation (--cargo-arg), so a mutant
# builds only the binaries it runs.
# FRE_MUTANTS_TESTS: the test targets (default `--lib --test=model`; the binary-level suites,
# for code reached only through `fre`: `--test=command_line`), FRE_MUTANTS_FILTER: libtest name
# filters for them (space-separated; any one matching runs the test).
read -r -a targets <<< "${FRE_MUTANTS_TESTS:---lib --test=model}"
read -r -a filters <<< "${FRE_MUTANTS_FILTER:-}"
tests=()
for t in "${targets[@]}"; do
  tests+=("--cargo-arg=$t")
done
if [ ${#filters[@]} -gt 0 ]; then
  tests+=("--cargo-test-arg=--")
  for f in "${filters[@]}"; do tests+=("--cargo-test-arg=$f"); done
fi
# cargo-mutants tests its baseline (the unmutated tree) with the mutated crates' tests only,
# which lack the `model` suite, so the script runs the same tests on the unmutated tree itself
# and skips cargo-mutants' baseline; the timeouts it would have derived from it are given.
CARGO_TARGET_DIR="$PWD/target/mutants" cargo test --profile mutants --workspace "${targets[@]}" --quiet ${filters[@]:+-- "${filters[@]}"}
set +e
CARGO_TARGET_DIR="$PWD/target/mutants" timeout "${budget}m" cargo mutants "${args[@]}" \
  --profile mutants --jobs 1 --output "$out" "${iterate[@]}" "${excludes[@]}" "${tests[@]}" \
  --baseline=skip --timeout 300 --build-timeout 900
status=$?
set -e
cat > "$out/run.env" <<ENV
files='${files[*]}'
re='${FRE_MUTANTS_RE:-}'
targets='${FRE_MUTANTS_TESTS:-}'
filters='${FRE_MUTANTS_FILTER:-}'
version='$(cargo mutants --version | cut -d' ' -f2)'
day='$(date -u +%Y-%m-%d)'
minutes=$(( earlier + ($(date +%s) - start + 59) / 60 ))
budget=$(( earlier_budget + budget ))
status=$status
total=$total
ENV
summary

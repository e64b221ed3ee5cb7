#!/usr/bin/env bash
# The portable binary on aarch64, where its vectors are NEON: cross-builds fre and the SIMD
# tests for aarch64, runs them under QEMU's user-mode emulator, and holds the records of four
# sweeps (gains and regime_map, f32 and f64) to this machine's byte for byte. Not part of
# .ci/run: on the 2-core machine the emulated runs take about 7 minutes, and each cold build
# (this machine's, aarch64's) about 6 more.
#
#   scripts/aarch64-check.sh
#
# Needs: rustup target add aarch64-unknown-linux-gnu, and
#   apt-get install gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user
# The test that runs fre as a child process (fre_bench_names_the_path…) is skipped in the
# guest: without binfmt_misc the child cannot be started under the emulator. The bench run
# below checks the same thing by hand.
set -euo pipefail
cd "$(dirname "$0")/.."
target=aarch64-unknown-linux-gnu
for tool in aarch64-linux-gnu-gcc qemu-aarch64 sha256sum python3; do
    command -v "$tool" >/dev/null || { echo "aarch64-check.sh: needs $tool (see the header)" >&2; exit 1; }
done
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=aarch64-linux-gnu-gcc
export CC_aarch64_unknown_linux_gnu=aarch64-linux-gnu-gcc
fre=${CARGO_TARGET_DIR:-target}/release/fre  # where cargo build puts them
arm_fre=${CARGO_TARGET_DIR:-target}/$target/release/fre
cargo build --release --quiet
cargo build --release --quiet --target "$target"
# The test binary's path, from cargo's JSON messages.
tests=$(cargo test --release --no-run --target "$target" --test simd_paths \
    --message-format=json 2>/dev/null |
    python3 -c "import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get('reason') == 'compiler-artifact' and m['target']['name'] == 'simd_paths' and m.get('executable'):
        print(m['executable'])")
emulate() { qemu-aarch64 -L /usr/aarch64-linux-gnu "$@"; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

echo "== the SIMD tests on aarch64"
emulate "$tests" --skip fre_bench_names_the_path --test-threads=2 --nocapture 2>&1 |
    grep -E "records identical|^test |test result|panicked"
echo "== fre bench names the path taken"
emulate "$arm_fre" bench --sizes 40 --cpu f64 --gpu no --out "$tmp/bench" >/dev/null
python3 -c "import json, sys
p = json.load(open('$tmp/bench/bench.json'))['points'][0]
print(f\"path {p['simd']}, {p['batch_lanes']} f64 lanes per batch\")
sys.exit(p['simd'] != 'neon')"

echo "== four sweeps, aarch64 (emulated) against this machine"
status=0
for scenario in gains regime_map; do
    for precision in f32 f64; do
        run=(sweep "scenarios/$scenario.json" --backend cpu --precision "$precision" --quiet)
        "$fre" "${run[@]}" --out "$tmp/host-$scenario-$precision" >/dev/null
        emulate "$arm_fre" "${run[@]}" --out "$tmp/arm-$scenario-$precision" >/dev/null
        host=$(sha256sum <"$tmp/host-$scenario-$precision/records.csv" | cut -c1-16)
        arm=$(sha256sum <"$tmp/arm-$scenario-$precision/records.csv" | cut -c1-16)
        verdict=identical
        [ "$host" = "$arm" ] || { verdict=DIFFERENT; status=1; }
        echo "$scenario $precision: records.csv $host here, $arm on aarch64: $verdict"
    done
done
exit $status

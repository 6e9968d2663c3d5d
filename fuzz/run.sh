#!/usr/bin/env bash
# Fuzz the loaders with cargo-fuzz (libFuzzer), on the stable toolchain (`-s none`: no
# sanitizer, so no nightly flags; Rust's checks, debug assertions and overflow checks are on).
#
#   fuzz/run.sh SECONDS [TARGET...]      every target (scenario urdf touches check_run ippdme_line output_paths sweep)
#
# Each target runs SECONDS on a corpus seeded from the shipped files (scenarios/, urdf/,
# fuzz/seeds/; for the URDF target also tests/data/, inputs that once crashed it) and grown in
# $PCMM_FUZZ_CORPUS (default ~/.cache/pcmm/fuzz-corpus, kept between runs). A crash, a hang
# (10 s on one input), an allocation over 2 GiB or a failed invariant stops the run with
# libFuzzer's report and the input in fuzz/artifacts/<target>/; the script then fails.
# PCMM_FUZZ_MIN_EXECS: fail unless the targets ran at least this many inputs in all.
# PCMM_FUZZ_RUNS: stop each target after this many inputs (or SECONDS, whichever comes first).
# The figures of the run are printed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."

secs="${1:?usage: fuzz/run.sh SECONDS [TARGET...]}"
shift
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scenario urdf touches check_run ippdme_line output_paths sweep)
corpus_root="${PCMM_FUZZ_CORPUS:-$HOME/.cache/pcmm/fuzz-corpus}"
target_dir="${PCMM_FUZZ_TARGET_DIR:-$HOME/.cache/pcmm/fuzz-target}"
min_execs="${PCMM_FUZZ_MIN_EXECS:-0}"
runs=()
[ -z "${PCMM_FUZZ_RUNS:-}" ] || runs=(-runs="$PCMM_FUZZ_RUNS")

if ! command -v cargo-fuzz >/dev/null 2>&1; then
  echo "installing cargo-fuzz 0.13.2"
  cargo install cargo-fuzz --version 0.13.2 --locked
fi
cargo fuzz build -s none --target-dir "$target_dir"

seed() { # seed TARGET FILE [PREFIX-BYTE-IN-OCTAL]
  local dir="$corpus_root/$1" name
  mkdir -p "$dir"
  name="seed-$(basename "$2")${3:+-$3}"
  if [ -n "${3:-}" ]; then
    { printf "\\$3"; cat "$2"; } > "$dir/$name"
  else
    cp "$2" "$dir/$name"
  fi
}
for f in scenarios/*.toml; do seed scenario "$f"; seed check_run "$f"; done
for f in urdf/*.urdf tests/data/*.urdf; do seed urdf "$f"; done
# [sweep] tables: each shipped scenario's, from after its `[sweep]` line (the target adds it).
mkdir -p "$corpus_root/sweep"
for f in scenarios/*.toml; do
  if grep -q '^\[sweep\]$' "$f"; then
    sed -n '/^\[sweep\]$/,$p' "$f" | tail -n +2 > "$corpus_root/sweep/seed-$(basename "$f")"
  fi
done
# I++ DME: every command line of NIST's test-suite files, one per seed.
ipp_seeds="$corpus_root/ippdme_line"
mkdir -p "$ipp_seeds"
for f in tests/data/ippdme/*.prg; do
  n=0
  while IFS= read -r line; do
    n=$((n + 1))
    case "$line" in '\\'* | '') continue ;; esac
    printf '%s' "${line%$'\r'}" > "$ipp_seeds/seed-$(basename "$f")-$n"
  done < "$f"
done
# Output paths: inputs that once failed its invariants.
for f in fuzz/seeds/output_paths-*.bin; do seed output_paths "$f"; done
for f in fuzz/seeds/touches*.csv; do
  seed touches "$f" 001 # 2 spheres, all rows
  seed touches "$f" 201 # 2 spheres, rows of case "6 parameters"
done

total=0
summary=()
for t in "${targets[@]}"; do
  dict=()
  case "$t" in
    scenario | check_run) dict=(-dict=fuzz/dict/scenario.dict) ;;
    urdf) dict=(-dict=fuzz/dict/urdf.dict) ;;
    touches) dict=(-dict=fuzz/dict/touches.dict) ;;
    ippdme_line) dict=(-dict=fuzz/dict/ippdme.dict) ;;
    sweep) dict=(-dict=fuzz/dict/sweep.dict) ;;
  esac
  log="$(mktemp)"
  start=$(date +%s)
  if ! cargo fuzz run -s none --target-dir "$target_dir" "$t" "$corpus_root/$t" -- \
    -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 "${dict[@]}" ${runs[@]+"${runs[@]}"} > "$log" 2>&1; then
    tail -n 60 "$log"
    # The panic itself (libFuzzer's backtrace can push it out of the tail).
    grep -m 3 -A 4 "panicked at" "$log" || true
    echo "fuzz: target $t FAILED (input saved under fuzz/artifacts/$t/)"
    exit 1
  fi
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  execs=${execs:-0}
  total=$((total + execs))
  summary+=("$t: $execs executions in $(( $(date +%s) - start )) s, 0 crashes, corpus $(ls "$corpus_root/$t" | wc -l) inputs")
  echo "fuzz: ${summary[-1]}"
  rm -f "$log"
done
echo "fuzz: $total executions in all (${#summary[@]} target(s))"
if [ "$total" -lt "$min_execs" ]; then
  echo "fuzz: FAILED: fewer than $min_execs executions"
  exit 1
fi

#!/usr/bin/env bash
# scripts/fuzz.sh [TARGET] [SECONDS]
#
# One libFuzzer campaign of SECONDS (default 600) on TARGET (default: every target in turn),
# then `cargo fuzz cmin` of its corpus fuzz/corpus/TARGET (what `cargo test --test
# fuzz_corpus` replays). Installs cargo-fuzz from crates.io if it is missing. Runs on a
# stable toolchain: cargo-fuzz passes nightly-only flags, which RUSTC_BOOTSTRAP=1 allows.
#
# One process, one core (-jobs=1 -workers=1); logs go to target/fuzz-logs/TARGET.log, crash
# and timeout inputs to fuzz/artifacts/TARGET/ (minimize one with
# `RUSTC_BOOTSTRAP=1 cargo fuzz tmin -s none TARGET fuzz/artifacts/TARGET/crash-...`, then copy
# it into fuzz/regressions/TARGET/, which the corpus replay reads and cmin leaves alone).
#
# Sanitizer: none (-s none). The library is safe Rust, so AddressSanitizer finds nothing the
# Rust checks do not, while it slows every execution several-fold; the C code (GMP/MPFR) is
# not instrumented by cargo-fuzz either way. Debug assertions and overflow checks stay on.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

ALL=(read_obj read_off read_ply build_mesh ricci flatten verify landmarks register)
target=${1:-all}
seconds=${2:-600}
case "$seconds" in
  ''|*[!0-9]*) echo "usage: scripts/fuzz.sh [TARGET] [SECONDS]  (SECONDS a whole number)" >&2; exit 2 ;;
esac
if [ "$target" = all ]; then
  targets=("${ALL[@]}")
else
  found=0
  for t in "${ALL[@]}"; do [ "$t" = "$target" ] && found=1; done
  if [ $found = 0 ]; then
    echo "unknown target $target (one of: ${ALL[*]})" >&2
    exit 2
  fi
  targets=("$target")
fi

export RUSTC_BOOTSTRAP=1
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "installing cargo-fuzz from crates.io" >&2
  cargo install cargo-fuzz --locked
fi

logs="$root/target/fuzz-logs"
mkdir -p "$logs"
status=0
for t in "${targets[@]}"; do
  corpus="$root/fuzz/corpus/$t"
  artifacts="$root/fuzz/artifacts/$t"
  mkdir -p "$corpus" "$artifacts"
  # the map and checker inputs are a few hundred bytes; the readers keep libFuzzer's default
  extra=()
  case "$t" in flatten|verify) extra=(-max_len=2048) ;; esac
  echo "== $t: ${seconds}s campaign, log $logs/$t.log" >&2
  before=$(ls "$corpus" | wc -l)
  # libFuzzer's job mode writes fuzz-0.log into the working directory: run from the log folder
  # fuzz/regressions/TARGET (minimized findings, never minimized away) seeds the run read-only
  seeds=()
  [ -d "$root/fuzz/regressions/$t" ] && seeds=("$root/fuzz/regressions/$t")
  if (cd "$logs" && cargo fuzz run --fuzz-dir "$root/fuzz" -s none "$t" "$corpus" "${seeds[@]}" -- \
        -max_total_time="$seconds" -jobs=1 -workers=1 -timeout=10 -rss_limit_mb=2048 \
        "${extra[@]}" >"$logs/$t.run.log" 2>&1); then
    :
  else
    echo "   $t: the campaign stopped with a finding (see $logs/$t.log, $artifacts)" >&2
    status=1
  fi
  [ -f "$logs/fuzz-0.log" ] && mv "$logs/fuzz-0.log" "$logs/$t.log"
  grep -E '^#[0-9]+.*DONE|^Done [0-9]+ runs|stat::number_of_executed_units' "$logs/$t.log" 2>/dev/null | tail -2 >&2 || true
  echo "   minimizing $corpus ($before files before the campaign, $(ls "$corpus" | wc -l) after)" >&2
  # -use_counters=0: keep the smallest set that covers every edge (hit counts are not kept
  # apart), which is what the committed corpus needs: a few hundred small files per target
  (cd "$logs" && cargo fuzz cmin --fuzz-dir "$root/fuzz" -s none "$t" "$corpus" -- -use_counters=0 "${extra[@]}" >"$logs/$t.cmin.log" 2>&1) \
    || { echo "   $t: cmin failed (see $logs/$t.cmin.log)" >&2; status=1; }
  echo "   $t: $(ls "$corpus" | wc -l) files, $(du -sb "$corpus" | cut -f1) bytes after cmin" >&2
  ls "$artifacts" | sed "s|^|   finding: $artifacts/|" >&2 || true
done
echo "replay the corpus with: cargo test --test fuzz_corpus" >&2
exit $status

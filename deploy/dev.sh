#!/usr/bin/env bash
# Developer and CI entry point for STAFF-SC on Debian 12: install what is missing, build, run the
# demo, run every test. Idempotent: each subcommand can be run again at any time.
#
# usage: deploy/dev.sh deps    install the Debian packages that are missing (apt-get only then)
#        deploy/dev.sh build   deps, configure and build build/ (RelWithDebInfo, -Werror, ccache)
#        deploy/dev.sh demo    build, then the demo: simulated stream -> staffd -> quicklook PNG + summary
#        deploy/dev.sh test    build, ctest, ASan+UBSan tests in build-asan/, TSan daemon tests in
#                              build-tsan/, libFuzzer in build-fuzz/
#
# Environment: STAFF_JOBS (parallel build jobs, default: the number of cores),
#              STAFF_FUZZ_SECONDS (seconds per fuzz target, default 60, at least 1; the four targets
#              run two at a time), STAFF_SOAK_SECONDS (soak run in ctest, default 90),
#              STAFF_SOAK_SECONDS_ASAN (the same under ASan, default 30).
set -euo pipefail

# The Debian packages the project needs, in one place: docs/dependencies.md says why each is here.
# Later issues add theirs to this list (and to that page).
PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config
  clang libclang-rt-14-dev clang-format
  libeigen3-dev libfftw3-dev liberfa-dev
  libzmq3-dev cppzmq-dev libprotobuf-dev protobuf-compiler prometheus-cpp-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  prometheus python3-zmq python3-protobuf python3-numpy python3-matplotlib python3-yaml
  libnetcdf-dev libjcdf-java default-jdk-headless python3-xarray python3-netcdf4
  libsystemd-dev
)

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SELF="$ROOT/deploy/dev.sh"
JOBS="${STAFF_JOBS:-$(nproc)}"
FUZZ_SECONDS="${STAFF_FUZZ_SECONDS:-60}"
FUZZ_TARGETS=(fuzz_packet_decoder fuzz_raw_file_reader fuzz_daemon_config fuzz_ingest)
FUZZ_PARALLEL=2  # targets at a time (one per core of the CI machine)

say() { printf '\n== %s\n' "$*"; }
die() {
  printf 'dev.sh: %s\n' "$*" >&2
  exit 1
}

# ---- deps ----------------------------------------------------------------------------------------

missing_packages() {
  local p status
  for p in "${PACKAGES[@]}"; do
    status="$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)"
    [[ "$status" == "install ok installed" ]] || echo "$p"
  done
}

cmd_deps() {
  command -v dpkg-query >/dev/null || die "dpkg-query not found: this script installs Debian 12 packages"
  local missing
  mapfile -t missing < <(missing_packages)
  if ((${#missing[@]} == 0)); then
    echo "deps: all ${#PACKAGES[@]} Debian packages are installed"
    return 0
  fi
  local sudo=()
  if ((EUID != 0)); then
    command -v sudo >/dev/null || die "not root and no sudo: install as root: apt-get install ${missing[*]}"
    sudo=(sudo)
  fi
  say "installing ${#missing[@]} missing Debian packages: ${missing[*]}"
  "${sudo[@]}" apt-get update
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y "${missing[@]}"
  mapfile -t missing < <(missing_packages)
  ((${#missing[@]} == 0)) || die "still missing after apt-get install: ${missing[*]}"
}

# ---- build ---------------------------------------------------------------------------------------

# configure DIR [cmake options...]: Ninja, RelWithDebInfo, ccache when present.
configure() {
  local dir="$1"
  shift
  local launcher=()
  if command -v ccache >/dev/null; then
    launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  fi
  cmake -S "$ROOT" -B "$ROOT/$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "${launcher[@]}" "$@"
}

cmd_build() {
  cmd_deps
  say "configure and build build/"
  configure build -DSTAFF_WERROR=ON
  ninja -C "$ROOT/build" -j"$JOBS"
}

# ---- demo ----------------------------------------------------------------------------------------

cmd_demo() {
  cmd_build
  say "demo: staff sim -> staffd -> staff replay (30x real time) -> staff_quicklook (deploy/demo.py)"
  /usr/bin/python3 "$ROOT/deploy/demo.py" --build "$ROOT/build" --out "$ROOT/build/demo"
}

# ---- test ----------------------------------------------------------------------------------------

# Not under a sanitizer: the two flood tests (tests/reliability/Adversarial_test.cpp) measure RSS
# and latency bounds of the real build, and under TSan one of them ran for 40 minutes here without
# ending; they run in stage_ctest (docs/reliability.md, "Adversarial input").
SANITIZER_EXCLUDED='^Adversarial\.(BadCrcFloodKeepsMemoryBoundedAndValidPacketsFlowing|ValidHbrFloodOfFourSpacecraftStaysBounded)$'

# Stage: the normal build and the whole ctest suite.
stage_ctest() {
  ctest --test-dir "$ROOT/build" --output-on-failure --no-tests=error -j2
}

# Stage: the whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (LeakSanitizer
# at every exit, the staffd child processes included), with a shorter soak run. Not
# deploy_container: it checks that the container ships every shared library the binaries link,
# and a sanitizer build links libasan/libubsan, which the container rightly does not ship.
stage_asan() {
  configure build-asan -DSTAFF_WERROR=ON -DSTAFF_SANITIZE=address,undefined -DSTAFF_BENCH=OFF
  ninja -C "$ROOT/build-asan" -j"$JOBS"
  ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 STAFF_SOAK_SECONDS="${STAFF_SOAK_SECONDS_ASAN:-30}" \
    ctest --test-dir "$ROOT/build-asan" --output-on-failure --no-tests=error -j2 --timeout 1200 \
    -E "^deploy_container$|$SANITIZER_EXCLUDED"
}

# Stage: the daemon integration and reliability tests under ThreadSanitizer (staffd itself is
# built with it: a race reported in the daemon makes it exit 66 and the test fail).
stage_tsan() {
  configure build-tsan -DSTAFF_WERROR=ON -DSTAFF_SANITIZE=thread -DSTAFF_BENCH=OFF
  # Every binary holding daemon or reliability tests: ctest lists only the tests of built binaries.
  ninja -C "$ROOT/build-tsan" -j"$JOBS" daemon_tests reliability_tests adversarial_tests journal_input_tests
  TSAN_OPTIONS="halt_on_error=0:exitcode=66:second_deadlock_stack=1:suppressions=$ROOT/tests/reliability/tsan.supp" \
    ctest --test-dir "$ROOT/build-tsan" -L '^(daemon|reliability)$' --output-on-failure --no-tests=error -j2 \
    --timeout 1200 -E "$SANITIZER_EXCLUDED"
}

# Stage: the libFuzzer targets (clang), FUZZ_PARALLEL at a time, FUZZ_SECONDS each.
stage_fuzz() {
  [[ "$FUZZ_SECONDS" =~ ^[1-9][0-9]*$ ]] || die "STAFF_FUZZ_SECONDS must be a positive integer"
  configure build-fuzz -DSTAFF_FUZZ=ON -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++
  ninja -C "$ROOT/build-fuzz" -j"$JOBS" staff_fuzz
  local dir="$ROOT/build-fuzz" t
  local -A max_len=([fuzz_packet_decoder]=25000 [fuzz_raw_file_reader]=65536 [fuzz_daemon_config]=8192
    [fuzz_ingest]=16384)
  local -a pids=()
  trap 'kill "${pids[@]}" 2>/dev/null || true' INT TERM
  local failed=0 i j rc
  for ((i = 0; i < ${#FUZZ_TARGETS[@]}; i += FUZZ_PARALLEL)); do
    local -a batch=("${FUZZ_TARGETS[@]:i:FUZZ_PARALLEL}")
    pids=()
    for t in "${batch[@]}"; do
      mkdir -p "$dir/corpus/$t" "$dir/artifacts/$t"
      echo "fuzz: $t for ${FUZZ_SECONDS} s (log: build-fuzz/$t.log)"
      "$dir/tests/fuzz/$t" -max_total_time="$FUZZ_SECONDS" -timeout=30 -rss_limit_mb=2048 \
        -max_len="${max_len[$t]}" -print_final_stats=1 -artifact_prefix="$dir/artifacts/$t/" \
        "$dir/corpus/$t" "$dir/tests/fuzz/seeds/$t" >"$dir/$t.log" 2>&1 &
      pids+=($!)
    done
    for j in "${!batch[@]}"; do
      t="${batch[$j]}"
      rc=0
      wait "${pids[$j]}" || rc=$?
      local runs cov
      runs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$dir/$t.log" | tail -1)"
      cov="$(grep -o 'cov: [0-9]* ft: [0-9]*' "$dir/$t.log" | tail -1 || true)"
      if ((rc == 0)); then
        echo "fuzz: $t: no finding, ${runs:-?} executions, ${cov:-no coverage line}"
      else
        failed=1
        echo "fuzz: $t: FINDING (exit $rc); reproducer in build-fuzz/artifacts/$t/, log tail:"
        tail -n 40 "$dir/$t.log"
      fi
    done
  done
  trap - INT TERM
  return "$failed"
}

cmd_test() {
  local start=$SECONDS
  local -a names=("deps + build (build/)" "ctest, whole suite (build/)"
    "ASan+UBSan, whole suite (build-asan/)" "TSan, daemon + reliability tests (build-tsan/)"
    "libFuzzer, ${#FUZZ_TARGETS[@]} targets x ${FUZZ_SECONDS} s (build-fuzz/)")
  local -a stages=(_build _ctest _asan _tsan _fuzz) results=()
  local passed=0 failed=0 i t0
  for i in "${!stages[@]}"; do
    say "${names[$i]}"
    t0=$SECONDS
    # Each stage runs in its own process so that `set -e` holds inside it.
    if "$SELF" "${stages[$i]}"; then
      results+=("$(printf '  %-52s pass  %5d s' "${names[$i]}" $((SECONDS - t0)))")
      passed=$((passed + 1))
    else
      results+=("$(printf '  %-52s FAIL  %5d s' "${names[$i]}" $((SECONDS - t0)))")
      failed=$((failed + 1))
    fi
  done
  say "summary"
  printf '%s\n' "${results[@]}"
  printf '  total elapsed (deps, builds, tests): %d s\n' $((SECONDS - start))
  printf 'stages: %d passed, %d failed\n' "$passed" "$failed"
  ((failed == 0))
}

case "${1:-}" in
  deps) cmd_deps ;;
  build) cmd_build ;;
  demo) cmd_demo ;;
  test) cmd_test ;;
  _build) cmd_build ;;
  _ctest) stage_ctest ;;
  _asan) stage_asan ;;
  _tsan) stage_tsan ;;
  _fuzz) stage_fuzz ;;
  *)
    sed -n '2,14p' "$SELF" | sed 's/^# \{0,1\}//'
    [[ "${1:-}" == "-h" || "${1:-}" == "--help" || "${1:-}" == "help" ]]
    ;;
esac

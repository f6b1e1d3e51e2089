#!/usr/bin/env bash
# Runs every STAFF-SC benchmark with repetitions and prints one table of medians
# (docs/performance.md explains each row and quotes a run of this script).
#
# usage: deploy/bench.sh             build what is missing in build/, run everything, print the table
#
# Environment: STAFF_BENCH_REPS (Google Benchmark's --benchmark_repetitions, default 5),
#              STAFF_BENCH_E2E_REPS (separate staffd runs per end-to-end row, default 3),
#              STAFF_BENCH_STREAM_S (seconds of HBR per spacecraft in the end-to-end stream,
#              default 1800: 4 x 810 000 vector samples), STAFF_BENCH_PACE_S (seconds of the
#              real-time-pace latency run, default 60), STAFF_BENCH_FILTER (regex: only the Google
#              Benchmark rows matching it; the end-to-end rows are skipped unless it matches "e2e").
# Results: build/bench/*.json (Google Benchmark), build/bench/e2e.txt (one key=value line per
# staffd run), build/bench/table.md (the table printed at the end).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$ROOT/build"
OUT="$BUILD/bench"
REPS="${STAFF_BENCH_REPS:-5}"
E2E_REPS="${STAFF_BENCH_E2E_REPS:-3}"
STREAM_S="${STAFF_BENCH_STREAM_S:-1800}"
PACE_S="${STAFF_BENCH_PACE_S:-60}"
FILTER="${STAFF_BENCH_FILTER:-.}"
say() { printf '\n== %s\n' "$*" >&2; }

[[ -f "$BUILD/build.ninja" ]] || "$ROOT/deploy/dev.sh" build
cmake -S "$ROOT" -B "$BUILD" -DSTAFF_BENCH=ON >/dev/null  # the benchmarks are off by default
ninja -C "$BUILD" staff staffd staff_bench_decode staff_bench_calibration staff_bench_frames \
  staff_bench_message staff_bench_pipeline staff_bench_e2e transport_bench >&2
mkdir -p "$OUT/streams"
: >"$OUT/e2e.txt"

say "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
gbench() {  # name binary [extra args]
  local name="$1" bin="$2"
  shift 2
  say "$name (x$REPS)"
  "$bin" --benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true \
    --benchmark_filter="$FILTER" --benchmark_out="$OUT/$name.json" --benchmark_out_format=json "$@" >&2
}
gbench decode "$BUILD/tests/bench/staff_bench_decode"
gbench calibration "$BUILD/tests/bench/staff_bench_calibration"
gbench frames "$BUILD/tests/bench/staff_bench_frames"
gbench message "$BUILD/tests/bench/staff_bench_message"
gbench pipeline "$BUILD/tests/bench/staff_bench_pipeline"
gbench transport "$BUILD/tests/bench/transport_bench"

if [[ "e2e" =~ $FILTER || "$FILTER" == "." ]]; then
  # Four spacecraft at HBR (tests/bench/scenarios/hbr_sustained.textproto), made once per length.
  files=()
  for sc in 1 2 3 4; do
    f="$OUT/streams/hbr${STREAM_S}_sc$sc.dwp"
    if [[ ! -s "$f" ]]; then
      sed -e "s/SPACECRAFT/$sc/" -e "s/DURATION/$STREAM_S/" -e "s/SEED/$((100 + sc))/" \
        "$ROOT/tests/bench/scenarios/hbr_sustained.textproto" >"$OUT/streams/hbr_sc$sc.textproto"
      "$BUILD/services/staff" sim "$OUT/streams/hbr_sc$sc.textproto" --out "$f" --quiet >/dev/null &
    fi
    files+=("$f")
  done
  wait
  # The daemon's own configuration with two changes for a burst test: a subscriber queue large
  # enough for a whole stream published at full speed (ZeroMQ PUB drops silently at the high-water
  # mark when one busy machine delays the subscriber), and the table directory made absolute.
  cfg="$OUT/staffd_bench.textproto"
  sed -e "s|directory: \"transfer-functions\"|directory: \"$ROOT/config/transfer-functions\"|" \
    -e 's|^output {|output {\n  send_high_water_mark: 1000000\n  queue_messages: 100000|' \
    "$ROOT/config/staffd.textproto" >"$cfg"
  e2e() {  # label args...
    local label="$1"
    shift
    say "staffd end to end: $label (x$E2E_REPS)"
    for ((r = 1; r <= E2E_REPS; r++)); do
      line="$("$BUILD/tests/bench/staff_bench_e2e" --staffd "$BUILD/services/staffd" \
        --config "$cfg" "$@")"
      echo "label=$label $line" | tee -a "$OUT/e2e.txt" >&2
    done
  }
  e2e push_ipc --mode push --transport ipc "${files[@]}"
  e2e push_tcp --mode push --transport tcp "${files[@]}"
  e2e replay --mode replay --merged "$OUT/streams/merged_hbr${STREAM_S}.dwp" "${files[@]}"
  e2e pace_1x --mode pace --speed 1 --seconds "$PACE_S" --transport ipc "${files[@]}"
fi

say "medians of $REPS (Google Benchmark) and $E2E_REPS (staffd runs) repetitions"
python3 - "$OUT" <<'EOF' | tee "$OUT/table.md"
import json, os, statistics, sys
out = sys.argv[1]
print("| benchmark | median wall time | median throughput (CPU time) | cv (wall) |")
print("| --- | ---: | ---: | ---: |")
for name in ["decode", "calibration", "frames", "message", "pipeline", "transport"]:
    p = os.path.join(out, name + ".json")
    if not os.path.exists(p):
        continue
    rows = {}
    for b in json.load(open(p))["benchmarks"]:
        if b.get("run_type") != "aggregate":
            continue
        rows.setdefault(b["run_name"], {})[b["aggregate_name"]] = b
    for run, agg in rows.items():
        m = agg.get("median")
        if not m:
            continue
        t = f'{m["real_time"]:.4g} {m["time_unit"]}'
        if "us_per_packet_median" in m:  # BM_LivePacket: one live packet's work, one by one
            thr = f'{m["us_per_packet_median"]:.4g} us/packet (median packet; slowest {m["us_per_packet_max"]:.4g} us)'
        elif "ns_per_sample" in m:  # seconds of CPU per vector sample (a kInvert rate counter)
            v = m["ns_per_sample"]
            thr = f'{1 / v / 1e6:.3g} M samples/s ({v * 1e9:.4g} ns/sample)'
        elif "items_per_second" in m:
            thr = f'{m["items_per_second"] / 1e6:.4g} M items/s'
        elif "bytes_per_second" in m:
            thr = f'{m["bytes_per_second"] / 2**20:.4g} MiB/s'
        else:
            thr = ""
        cv = agg.get("cv", {}).get("real_time")
        print(f"| `{run}` | {t} | {thr} | {'' if cv is None else f'{100 * cv:.1f} %'} |")
# Reference vs streaming (throughput mode) per output sample, from the same run.
p = os.path.join(out, "calibration.json")
if os.path.exists(p):
    med = {b["run_name"]: b for b in json.load(open(p))["benchmarks"]
           if b.get("run_type") == "aggregate" and b["aggregate_name"] == "median"}
    print()
    print("| CAA preset | Nshift | reference (us/sample) | streaming (ns/sample) | speed-up |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for rate, name in ((1, "HBR"), (0, "NBR")):
        for nshift in (2, 1):
            r, st = med.get(f"BM_Reference/{rate}/{nshift}"), med.get(f"BM_Streaming/{rate}/{nshift}/1/0/0")
            if r and st:
                print(f'| {name} | {nshift} | {r["ns_per_sample"] * 1e6:.4g} | {st["ns_per_sample"] * 1e9:.4g} | '
                      f'{r["ns_per_sample"] / st["ns_per_sample"]:.0f}x |')
p = os.path.join(out, "e2e.txt")
if os.path.exists(p) and os.path.getsize(p) > 0:
    runs = {}
    for line in open(p):
        kv = dict(x.split("=", 1) for x in line.split())
        runs.setdefault(kv["label"], []).append(kv)
    print()
    print("| staffd end to end | runs | samples in | in rate (M/s) | out rate (M/s) | steady out (M/s) | latency p50 / p99 (ms) | peak RSS (MiB) | all samples out |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
    med = lambda rs, k: statistics.median(float(r[k]) for r in rs)
    for label, rs in runs.items():
        ok = all(r["sr2_total"] == r["samples_in"] and r["exit"] == "0" for r in rs)
        print(f'| {label} | {len(rs)} | {rs[0]["samples_in"]} | {med(rs, "in_rate") / 1e6:.3g} | {med(rs, "out_rate") / 1e6:.3g} | '
              f'{med(rs, "steady_out_rate") / 1e6:.3g} | {med(rs, "lat_p50_ms"):.3g} / {med(rs, "lat_p99_ms"):.3g} | '
              f'{med(rs, "hwm_kib") / 1024:.1f} | {"yes" if ok else "NO"} |')
EOF

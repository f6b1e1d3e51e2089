#!/bin/sh
# The quicklook's live-daemon test publisher: a real staffd (live, loopback) fed by `staff sim` at
# 25x real time. Runs until SIGTERM (sent by run_quicklook_test.py at the end), then lets staffd
# flush and exit.
# usage: staffd_publisher.sh STAFF STAFFD SOURCE_DIR WORKDIR OUTPUT_ENDPOINT SCENARIO
set -eu
staff=$1 staffd=$2 src=$3 work=$4 endpoint=$5 scenario=$6
in="ipc://$work/staffd-in"
mkdir -p "$work"
"$staffd" --config "$src/config/staffd.textproto" --input "$in" --output "$endpoint" --metrics 127.0.0.1:0 \
  2>"$work/staffd.err" &
pid=$!
trap 'kill -TERM "$pid" 2>/dev/null || true; wait "$pid" || true; exit 0' TERM INT
sleep 2  # staffd binds; the quicklook connects and subscribes
"$staff" sim "$scenario" --to "$in" --speed 25 --quiet
wait "$pid"

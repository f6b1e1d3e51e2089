#!/bin/bash
# Reprocesses one day of a raw packet archive with `staff calibrate`: day = START_DATE +
# JOB_COMPLETION_INDEX (the index Kubernetes gives each pod of an Indexed Job), so a Job with
# completions N covers N consecutive days, each output exactly once (docs/deployment.md).
#
# The kernel needs samples on both sides of every output sample, so the day's file alone would
# give EDGE-flagged, different samples near 00:00 and 24:00. The input is therefore
#   the last OVERLAP_BYTES of the previous day's file + the day's file + the first OVERLAP_BYTES of
#   the next day's file
# (raw packet files are plain concatenations of packets, ICD 1; the cut mid-packet in the
# neighbours is skipped by the reader's resynchronisation), and of the calibrated rows only those
# with day_start <= tt2000_ns < day_end are kept: the days partition time, so every sample is
# written by exactly one index, and a retried index rewrites the same file (atomic rename).
#
# OVERLAP_BYTES must cover, on each side, half a kernel plus one packet at every rate:
#   seconds_r = (Nkern_r/2 + Nshift_r/2 + Npacket_max) / fs_r, Npacket_max = 4096 (ICD 4: n <= 4096)
#   CAA preset: NBR (512 + 1 + 4096) / 25 = 184.4 s; HBR (2048 + 1 + 4096) / 450 = 13.7 s
# at the highest octet rate of that rate: 27 octets per sample (1-sample packets: 6 + 6 primary and
# secondary header, 7 science header, 3 x 2 raw words, 2 CRC), i.e. 675 octets/s NBR, 12150 HBR:
#   NBR 184.4 s x 675 = 124 kB; HBR 13.7 s x 12150 = 166 kB  ->  OVERLAP_BYTES = 262144 (256 KiB)
# A larger Nkern in the configuration needs a larger OVERLAP_BYTES by the same formula.
#
# Environment (defaults in brackets):
#   START_DATE        first day, YYYY-MM-DD (UTC)                  [required]
#   JOB_COMPLETION_INDEX  day offset; or give it as the first argument
#   SPACECRAFT        1..4                                          [1]
#   FRAME             dss|sr2|isr2|gse (gse needs an attitude packet in the input) [sr2]
#   CONFIG            staff calibrate --config                      [/etc/staff/conf.d/staffd.textproto]
#   ARCHIVE_DIR       input files NAME.dwp                          [/archive/raw]
#   OUT_DIR           output NAME-sc{N}-{FRAME}.csv                  [/archive/calibrated]
#   NAME_FORMAT       date(1) format of a day's NAME                [%F]
#   PERIOD_S          length of a "day" in seconds (tests use short periods) [86400]
#   OVERLAP_BYTES     see above                                     [262144]
#   STAFF             the staff program                             [staff on PATH]
set -euo pipefail

die() { echo "reprocess-day: $*" >&2; exit 1; }

index="${JOB_COMPLETION_INDEX:-${1:-}}"
[[ "$index" =~ ^[0-9]+$ ]] || die "no day index: set JOB_COMPLETION_INDEX or give it as the argument"
[[ -n "${START_DATE:-}" ]] || die "START_DATE (YYYY-MM-DD, UTC) is not set"
sc="${SPACECRAFT:-1}"
frame="${FRAME:-sr2}"
config="${CONFIG:-/etc/staff/conf.d/staffd.textproto}"
archive="${ARCHIVE_DIR:-/archive/raw}"
out_dir="${OUT_DIR:-/archive/calibrated}"
name_format="${NAME_FORMAT:-%F}"
period="${PERIOD_S:-86400}"
overlap="${OVERLAP_BYTES:-262144}"
staff="${STAFF:-staff}"
[[ "$sc" =~ ^[1-4]$ ]] || die "SPACECRAFT must be 1..4, got '$sc'"
[[ "$period" =~ ^[1-9][0-9]*$ ]] || die "PERIOD_S must be a positive integer, got '$period'"
[[ "$overlap" =~ ^[0-9]+$ ]] || die "OVERLAP_BYTES must be a non-negative integer, got '$overlap'"

origin="$(date -u -d "$START_DATE 00:00:00 UTC" +%s)" || die "START_DATE '$START_DATE' is not a date"
t0=$((origin + index * period))
t1=$((t0 + period))
name() { date -u -d "@$1" +"$name_format"; }
day="$(name "$t0")"
input="$archive/$day.dwp"
prev="$archive/$(name $((t0 - period))).dwp"
next="$archive/$(name "$t1").dwp"
output="$out_dir/$day-sc$sc-$frame.csv"

# UTC (Unix seconds) -> TT2000 ns: TT2000 0 is 2000-01-01T11:58:55.816 UTC; add the leap seconds
# inserted since 2000 (2006-01-01, 2009-01-01, 2012-07-01, 2015-07-01, 2017-01-01; none since).
tt2000_ns() {
  local u="$1" leaps=0 l
  for l in 1136073600 1230768000 1341100800 1435708800 1483228800; do
    ((u >= l)) && leaps=$((leaps + 1))
  done
  echo $(((u - 946727935) * 1000000000 - 816000000 + leaps * 1000000000))
}
keep_from="$(tt2000_ns "$t0")"
keep_until="$(tt2000_ns "$t1")"
((keep_from > 0)) || die "days before 2000-01-01T12:00 are not supported (TT2000 < 0)"

if [[ ! -f "$input" ]]; then
  echo "reprocess-day: index $index: no input $input: nothing to do"
  exit 0
fi
mkdir -p "$out_dir"
work="$(mktemp -d "${TMPDIR:-/tmp}/reprocess-$day.XXXXXX")"
trap 'rm -rf "$work"' EXIT
{
  [[ -f "$prev" ]] && tail -c "$overlap" "$prev"
  cat "$input"
  [[ -f "$next" ]] && head -c "$overlap" "$next"
  true
} >"$work/input.dwp"
echo "reprocess-day: index $index: $day SC$sc $frame from $(basename "$input")" \
  "(+ $( [[ -f "$prev" ]] && echo "tail of $(basename "$prev")" || echo "no previous day")," \
  "$( [[ -f "$next" ]] && echo "head of $(basename "$next")" || echo "no next day"))"
# --allow-cut-ends: the neighbours' byte ranges begin and end inside packets by construction.
"$staff" calibrate "$work/input.dwp" --config "$config" --sc "$sc" --frame "$frame" --quiet --allow-cut-ends \
  --out "$work/all.csv"
# Keep keep_from <= tt2000_ns < keep_until. The values exceed awk's exact integer range (2^53), so
# they are compared as decimal strings: first by length, then lexically (both are positive).
awk -F, -v a="$keep_from" -v b="$keep_until" '
  function ge(x, y) { return length(x) != length(y) ? length(x) > length(y) : x >= y }
  NR == 1 { print; next }
  ge($1, a) && !ge($1, b) { print; n++ }
  END { printf "%d\n", n > "/dev/stderr" }' "$work/all.csv" >"$work/day.csv" 2>"$work/rows"
mv -f "$work/day.csv" "$output.tmp"
mv -f "$output.tmp" "$output"
echo "reprocess-day: index $index: wrote $(cat "$work/rows") rows to $output"

#!/bin/bash
# Reprocesses one day of a raw packet archive with `staff calibrate` into a netCDF-4 file (or CDF,
# or CSV) per day and spacecraft: day = START_DATE + JOB_COMPLETION_INDEX (the index Kubernetes
# gives each pod of an Indexed Job), so a Job with completions N covers N consecutive days, each
# output exactly once (docs/deployment.md, docs/products.md).
#
# The kernel needs samples on both sides of every output sample, so the day's file alone would
# give EDGE-flagged, different samples near 00:00 and 24:00. The input is therefore
#   the last OVERLAP_BYTES of the previous day's file + the day's file + the first OVERLAP_BYTES of
#   the next day's file
# (raw packet files are plain concatenations of packets, ICD 1; the cut mid-packet in the
# neighbours is skipped by the reader's resynchronisation), and `staff calibrate --from DAY_START
# --until DAY_END` keeps the samples (DC values, spectra) of the day only: the days partition
# time, so every sample is written by exactly one index, and a retried index rewrites the same
# file (written under a temporary name, then renamed). The spectra intervals are aligned in UTC,
# so a day that is a whole number of intervals holds exactly the spectra of one run over all days.
#
# OVERLAP_BYTES must cover, on each side, half a kernel plus one packet at every rate:
#   seconds_r = (Nkern_r/2 + Nshift_r/2 + Npacket_max) / fs_r, Npacket_max = 4096 (ICD 4: n <= 4096)
#   CAA preset: NBR (512 + 1 + 4096) / 25 = 184.4 s; HBR (2048 + 1 + 4096) / 450 = 13.7 s
# at the highest octet rate of that rate: 27 octets per sample (1-sample packets: 6 + 6 primary and
# secondary header, 7 science header, 3 x 2 raw words, 2 CRC), i.e. 675 octets/s NBR, 12150 HBR:
#   NBR 184.4 s x 675 = 124 kB; HBR 13.7 s x 12150 = 166 kB  ->  OVERLAP_BYTES = 262144 (256 KiB)
# per spacecraft in the file: an archive holding several spacecraft's packets needs the sum.
# A larger Nkern in the configuration needs a larger OVERLAP_BYTES by the same formula.
#
# Environment (defaults in brackets):
#   START_DATE        first day, YYYY-MM-DD (UTC)                  [required]
#   JOB_COMPLETION_INDEX  day offset; or give it as the first argument
#   SPACECRAFT        1..4                                          [1]
#   FRAME             dss|sr2|isr2|gse (gse needs an attitude packet in the input) [sr2]
#   FORMAT            nc|cdf|csv                                    [nc]
#   SPECTRA           1: the spectrogram too (nc, cdf)              [0]
#   DEFLATE           compression level 0..9 (nc, cdf)              [0]
#   CONFIG            staff calibrate --config                      [/etc/staff/conf.d/staffd.textproto]
#   ARCHIVE_DIR       input files NAME.dwp                          [/archive/raw]
#   OUT_DIR           output NAME-sc{N}-{FRAME}.{FORMAT}            [/archive/calibrated]
#   NAME_FORMAT       date(1) format of a day's NAME                [%F]
#   PERIOD_S          length of a "day" in seconds (tests use short periods) [86400]
#   OVERLAP_BYTES     see above                                     [262144]
#   STAFF             the staff program                             [staff on PATH]
#   SOURCE_DATE_EPOCH the creation time written into the files (unset: now)
set -euo pipefail

die() { echo "reprocess-day: $*" >&2; exit 1; }

index="${JOB_COMPLETION_INDEX:-${1:-}}"
[[ "$index" =~ ^[0-9]+$ ]] || die "no day index: set JOB_COMPLETION_INDEX or give it as the argument"
[[ -n "${START_DATE:-}" ]] || die "START_DATE (YYYY-MM-DD, UTC) is not set"
sc="${SPACECRAFT:-1}"
frame="${FRAME:-sr2}"
format="${FORMAT:-nc}"
spectra="${SPECTRA:-0}"
deflate="${DEFLATE:-0}"
config="${CONFIG:-/etc/staff/conf.d/staffd.textproto}"
archive="${ARCHIVE_DIR:-/archive/raw}"
out_dir="${OUT_DIR:-/archive/calibrated}"
name_format="${NAME_FORMAT:-%F}"
period="${PERIOD_S:-86400}"
overlap="${OVERLAP_BYTES:-262144}"
staff="${STAFF:-staff}"
# Absolute paths: staff runs inside the work directory below.
abspath() { [[ "$1" == /* ]] && echo "$1" || echo "$PWD/$1"; }
config="$(abspath "$config")"
[[ "$staff" == */* ]] && staff="$(abspath "$staff")"
[[ "$sc" =~ ^[1-4]$ ]] || die "SPACECRAFT must be 1..4, got '$sc'"
[[ "$format" =~ ^(nc|cdf|csv)$ ]] || die "FORMAT must be nc, cdf or csv, got '$format'"
[[ "$spectra" =~ ^[01]$ ]] || die "SPECTRA must be 0 or 1, got '$spectra'"
[[ "$deflate" =~ ^[0-9]$ ]] || die "DEFLATE must be 0..9, got '$deflate'"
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
output="$out_dir/$day-sc$sc-$frame.$format"
# The day as UTC text: staff converts it to TT2000 with the leap seconds (ERFA).
keep_from="$(date -u -d "@$t0" +%Y-%m-%dT%H:%M:%SZ)"
keep_until="$(date -u -d "@$t1" +%Y-%m-%dT%H:%M:%SZ)"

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
extra=()
[[ "$spectra" == 1 && "$format" != csv ]] && extra+=(--spectra)
[[ "$format" != csv ]] && extra+=(--deflate "$deflate")
# --allow-cut-ends: the neighbours' byte ranges begin and end inside packets by construction.
# Relative paths inside the work directory: the file's history attribute is the same on a rerun.
summary="$(cd "$work" && "$staff" calibrate input.dwp --config "$config" --sc "$sc" --frame "$frame" --quiet --allow-cut-ends \
  --from "$keep_from" --until "$keep_until" --input-name "$(basename "$input") (with up to $overlap octets of each neighbouring day)" \
  "${extra[@]}" --out "day.$format" 2>&1 >/dev/null)" || { echo "$summary" >&2; die "staff calibrate failed for $day SC$sc"; }
mv -f "$work/day.$format" "$output.tmp"
mv -f "$output.tmp" "$output"
samples="$(sed -n 's/.*"samples_out":\([0-9]*\).*/\1/p' <<<"$summary" | tail -1)"
echo "reprocess-day: index $index: wrote ${samples:-?} samples ($keep_from .. $keep_until) to $output"

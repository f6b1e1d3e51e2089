#!/bin/sh
# `cmake --install` into a DESTDIR (docs/deployment.md, "Install"): every file in its FHS place,
# the installed unit's paths (ExecStart, --config, Documentation=) exist in the installed tree,
# `systemd-analyze verify` finds nothing in it (skipped without systemd-analyze), an install with
# another --prefix rewrites the unit's paths, and the
# installed programs run: versions with the commit, the installed configuration valid with the
# installed tables, the default --config being CONFDIR/staffd.textproto.
# usage: check_install.sh BUILD_DIR CONFDIR. Exit 0 pass, 1 fail.
set -u
build="$1"
confdir="$2"
tmp="$(mktemp -d /tmp/staff-install.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
root="$tmp/root"
fail=0
ok() { echo "ok   $*"; }
bad() {
  echo "FAIL $*"
  fail=1
}
prefix="$(sed -n 's/^CMAKE_INSTALL_PREFIX:PATH=//p' "$build/CMakeCache.txt")"
if ! DESTDIR="$root" cmake --install "$build" >"$tmp/install.log" 2>&1; then
  bad "cmake --install:"
  cat "$tmp/install.log"
  exit 1
fi
ok "cmake --install, prefix $prefix, $(grep -c 'Installing:' "$tmp/install.log") files into DESTDIR"

for f in "$prefix/bin/staffd" "$prefix/bin/staff" "$prefix/bin/staff-net" "$prefix/bin/staff-quicklook"; do
  if [ -x "$root$f" ]; then ok "$f"; else bad "missing or not executable: $f"; fi
done
for f in "$confdir/staffd.textproto" "$confdir/transfer-functions/sc1_nbr_x.csv" \
  "$confdir/transfer-functions/sc4_hbr_z.csv" "$prefix/share/staff/scenarios/hbr_whistler_burst.textproto" \
  "$prefix/share/doc/staff/README.md" "$prefix/share/doc/staff/operations.md" \
  "$prefix/share/doc/staff/quickstart.md" "$prefix/lib/systemd/system/staffd.service" \
  "$prefix/share/staff/python/staff_quicklook.py" "$prefix/share/staff/python/staffql/render.py" \
  "$prefix/share/staff/python/staff_cdf.py" "$prefix/share/staff/python/staff/v1/messages_pb2.py" \
  "$prefix/share/staff/sensitivity/staff-sc-sensitivity.csv" \
  "$prefix/share/staff/deploy/prometheus/alerts.yml" "$prefix/share/staff/deploy/grafana/staffd-dashboard.json"; do
  if [ -f "$root$f" ]; then ok "$f"; else bad "missing: $f"; fi
done

# The unit's paths are this install's.
unit="$root$prefix/lib/systemd/system/staffd.service"
exec_start="$(sed -n 's/^ExecStart=\([^ ]*\) .*/\1/p' "$unit")"
config="$(sed -n 's/^ExecStart=[^ ]* --config \([^ ]*\).*/\1/p' "$unit")"
doc="$(sed -n 's/^Documentation=file:\(.*\)/\1/p' "$unit")"
pre="$(sed -n 's/^ExecStartPre=\([^ ]*\) --check-config \([^ ]*\).*/\1 \2/p' "$unit")"
[ "$exec_start" = "$prefix/bin/staffd" ] && [ -x "$root$exec_start" ] && ok "unit ExecStart=$exec_start" ||
  bad "unit ExecStart=$exec_start, installed staffd is $prefix/bin/staffd"
[ "$config" = "$confdir/staffd.textproto" ] && [ -f "$root$config" ] && ok "unit --config $config" ||
  bad "unit --config '$config', installed configuration is $confdir/staffd.textproto"
[ "$pre" = "$prefix/bin/staffd $confdir/staffd.textproto" ] && ok "unit ExecStartPre=$pre" || bad "unit ExecStartPre: '$pre'"
[ -n "$doc" ] && [ -f "$root$doc" ] && ok "unit Documentation=file:$doc" || bad "unit Documentation=file:'$doc' not installed"

# systemd-analyze verify on the installed unit, its programs looked up in the DESTDIR (verify
# checks that ExecStart= is executable; --root= would need a whole systemd tree in the DESTDIR).
if command -v systemd-analyze >/dev/null 2>&1; then
  mkdir -p "$tmp/verify"
  sed "s|=$prefix/bin/|=$root$prefix/bin/|g" "$unit" >"$tmp/verify/staffd.service"
  out="$(cd "$tmp/verify" && systemd-analyze verify "$tmp/verify/staffd.service" 2>&1)"
  rc=$?
  if [ "$rc" -ne 0 ] || [ -n "$out" ]; then
    bad "systemd-analyze verify of the installed unit (exit $rc): $out"
  else
    ok "systemd-analyze verify of the installed unit (its staffd in the DESTDIR): no finding"
  fi
else
  echo "note: systemd-analyze not installed (Debian package systemd): installed unit not verified"
fi

# Another prefix at install time: the unit and the quicklook wrapper follow it.
if DESTDIR="$tmp/opt" cmake --install "$build" --prefix /opt/staff-sc >"$tmp/install-opt.log" 2>&1 &&
  grep -q '^ExecStart=/opt/staff-sc/bin/staffd --config ' "$tmp/opt/opt/staff-sc/lib/systemd/system/staffd.service" &&
  grep -q '^Documentation=file:/opt/staff-sc/share/doc/staff/operations.md$' "$tmp/opt/opt/staff-sc/lib/systemd/system/staffd.service" &&
  grep -q 'STAFF_PYTHON_DIR="/opt/staff-sc/share/staff/python"' "$tmp/opt/opt/staff-sc/bin/staff-quicklook"; then
  ok "cmake --install --prefix /opt/staff-sc: the unit and staff-quicklook name /opt/staff-sc"
else
  bad "cmake --install --prefix /opt/staff-sc: $(tail -3 "$tmp/install-opt.log")"
fi

# The installed programs.
v="$("$root$prefix/bin/staffd" --version 2>&1)"
echo "$v" | grep -Eq '^staffd [0-9]+\.[0-9]+\.[0-9]+ \(git ([0-9a-f]{12}(-dirty)?|unknown)\)$' && ok "staffd --version: $v" ||
  bad "staffd --version: '$v'"
v="$("$root$prefix/bin/staff" --version 2>&1)"
echo "$v" | grep -Eq '^staff [0-9]+\.[0-9]+\.[0-9]+ \(git ' && ok "staff --version: $v" || bad "staff --version: '$v'"
"$root$prefix/bin/staff" help >"$tmp/help" 2>&1 && grep -q calibrate "$tmp/help" && ok "staff help" || bad "staff help: $(cat "$tmp/help")"
if "$root$prefix/bin/staffd" --check-config "$root$confdir/staffd.textproto" >"$tmp/check" 2>&1; then
  ok "installed staffd --check-config on the installed configuration and tables"
else
  bad "staffd --check-config of the installed configuration: $(tail -3 "$tmp/check")"
fi
if [ ! -e "$confdir/staffd.textproto" ]; then
  "$root$prefix/bin/staffd" --replay /dev/null >"$tmp/noconf" 2>&1
  rc=$?
  if [ "$rc" -eq 2 ] && grep -q "no --config given, and the default configuration $confdir/staffd.textproto (the installed default) does not exist" "$tmp/noconf"; then
    ok "installed staffd without --config: exit 2, names $confdir/staffd.textproto"
  else
    bad "installed staffd without --config (exit $rc): $(cat "$tmp/noconf")"
  fi
  # With --config given, no default is looked for (staff calibrate once evaluated the default first
  # and refused with "no --config given" although one was).
  "$root$prefix/bin/staff" calibrate /dev/null --config "$root$confdir/staffd.textproto" --out "$tmp/x.csv" >"$tmp/cal" 2>&1
  if ! grep -q "no --config given" "$tmp/cal" && grep -q "no CCSDS packet\|empty" "$tmp/cal"; then
    ok "installed staff calibrate --config: uses it (an empty input refused as such)"
  else
    bad "installed staff calibrate --config: $(cat "$tmp/cal")"
  fi
else
  echo "note: $confdir/staffd.textproto exists on this machine: the no-configuration message is not checked"
fi
if /usr/bin/python3 -c "import sys; sys.path.insert(0, '$root$prefix/share/staff/python'); import staff.v1.messages_pb2, staffql.render, staff_cdf" 2>"$tmp/py"; then
  ok "installed Python modules import (staff.v1.messages_pb2, staffql, staff_cdf)"
else
  bad "installed Python modules: $(cat "$tmp/py")"
fi
grep -q "STAFF_PYTHON_DIR=\"$prefix/share/staff/python\"" "$root$prefix/bin/staff-quicklook" && ok "staff-quicklook names $prefix/share/staff/python" ||
  bad "staff-quicklook: $(cat "$root$prefix/bin/staff-quicklook")"
exit "$fail"

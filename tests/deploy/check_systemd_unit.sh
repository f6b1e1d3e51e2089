#!/bin/sh
# Checks deploy/systemd/staffd.service: `systemd-analyze verify` reports nothing (unknown keys and
# bad values are warnings there, so any output fails), the hardening the deployment promises is
# present, and `systemd-analyze security --offline` rates the exposure at most 2.0 (of 10).
# usage: check_systemd_unit.sh UNIT [STAFFD]; STAFFD: the built daemon, else a stub stands in for
# /usr/local/bin/staffd (verify needs an executable there). Exit 0 pass, 1 fail, 77 skip.
set -u
unit="$1"
staffd="${2:-}"
if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "SKIP: systemd-analyze not installed (Debian package systemd): unit not verified"
  exit 77
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
if [ -z "$staffd" ] || [ ! -x "$staffd" ]; then
  staffd="$tmp/staffd"
  printf '#!/bin/sh\nexit 0\n' >"$staffd"
  chmod +x "$staffd"
  echo "note: no built staffd given: a stub stands in for /usr/local/bin/staffd"
fi
sed "s|/usr/local/bin/staffd|$staffd|g" "$unit" >"$tmp/staffd.service"
fail=0
out="$(cd "$tmp" && systemd-analyze verify "$tmp/staffd.service" 2>&1)"
rc=$?
if [ "$rc" -ne 0 ] || [ -n "$out" ]; then
  echo "FAIL systemd-analyze verify (exit $rc):"
  echo "$out"
  fail=1
else
  echo "ok   systemd-analyze verify: no finding"
fi
for key in 'Type=notify' 'WatchdogSec=' 'User=staff' 'NoNewPrivileges=yes' 'ProtectSystem=strict' 'ProtectHome=yes' 'PrivateTmp=yes' \
  'PrivateDevices=yes' 'RestrictAddressFamilies=AF_INET AF_INET6 AF_UNIX' 'CapabilityBoundingSet=' \
  'SystemCallFilter=@system-service' 'ReadWritePaths=/var/lib/staff' 'MemoryMax=' 'Restart=on-failure' \
  'RestartSec='; do
  if grep -q "^$key" "$unit"; then
    echo "ok   $key"
  else
    echo "FAIL missing: $key"
    fail=1
  fi
done
if systemd-analyze security --help 2>/dev/null | grep -q -- '--offline'; then
  score="$(cd "$tmp" && systemd-analyze security --offline=yes "$tmp/staffd.service" 2>&1 | sed -n 's/.*Overall exposure level for staffd.service: \([0-9.]*\).*/\1/p')"
  if (cd "$tmp" && systemd-analyze security --offline=yes --threshold=20 "$tmp/staffd.service" >/dev/null 2>&1); then
    echo "ok   systemd-analyze security: exposure ${score:-?} <= 2.0"
  else
    echo "FAIL systemd-analyze security: exposure ${score:-?} > 2.0"
    fail=1
  fi
else
  echo "note: this systemd-analyze has no --offline security check"
fi
exit "$fail"

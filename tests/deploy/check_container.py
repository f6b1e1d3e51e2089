#!/usr/bin/python3
"""Checks deploy/container/Dockerfile without Docker (there is no Docker daemon on the
development machine, so the image itself is not built here).

- Multi-stage from Debian 12; the build stage installs the packages with `deploy/dev.sh deps`
  (the one package list) and builds staffd and staff; the runtime stage copies them in.
- The runtime package list covers the shared libraries of the built binaries given as arguments:
  each library's Debian package (dpkg -S) is in RUNTIME_PACKAGES, pulled in by one of them
  (Depends, followed through the installed packages' metadata), or essential/required (present in
  debian:12-slim).
- Runs as a numeric non-root user (the uid the Kubernetes manifests expect), EXPOSEs the ports of
  deploy/container/staffd.textproto, HEALTHCHECKs /healthz on its metrics port, copies config/.
usage: check_container.py BINARY... ; exit 0 pass, 1 fail.
"""

import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.normpath(os.path.join(HERE, "..", ".."))
DOCKERFILE = os.path.join(SRC, "deploy", "container", "Dockerfile")
CONFIG = os.path.join(SRC, "deploy", "container", "staffd.textproto")


class Checks:
    def __init__(self):
        self.passed = self.failed = 0

    def check(self, ok, what):
        print(f"  {'ok  ' if ok else 'FAIL'} {what}")
        self.passed += bool(ok)
        self.failed += not ok
        return ok


def dpkg_owner(path):
    """The package owning a file; tries the path as given and resolved (usrmerge: /lib vs /usr/lib)."""
    candidates = [path, os.path.realpath(path)]
    for p in list(candidates):
        for a, b in (("/usr/lib/", "/lib/"), ("/lib/", "/usr/lib/")):
            if p.startswith(a):
                candidates.append(b + p[len(a):])
    for p in candidates:
        r = subprocess.run(["dpkg", "-S", p], capture_output=True, text=True)
        if r.returncode == 0:
            return r.stdout.split(":", 1)[0].strip()
    return None


def field(package, name):
    r = subprocess.run(["dpkg-query", "-W", "-f=${" + name + "}", package], capture_output=True, text=True)
    return r.stdout if r.returncode == 0 else ""


def closure(packages):
    """The packages and everything they Depend/Pre-Depend on, through installed metadata."""
    seen, todo = set(), list(packages)
    while todo:
        p = todo.pop()
        if p in seen:
            continue
        seen.add(p)
        deps = field(p, "Depends") + "," + field(p, "Pre-Depends")
        for alt in deps.split(","):
            for name in alt.split("|"):
                n = re.sub(r"\(.*?\)|:\w+", "", name).strip()
                if n and field(n, "Status").endswith("installed"):
                    todo.append(n)
                    break
    return seen


def main():
    c = Checks()
    text = open(DOCKERFILE).read()
    stages = re.findall(r"^FROM\s+(\S+)\s+AS\s+(\w+)", text, re.M)
    c.check(len(stages) == 2 and all(img.startswith("debian:12") for img, _ in stages),
            f"two stages from Debian 12: {stages}")
    build, runtime = (text.split("\nFROM ")[1], text.split("\nFROM ")[2]) if text.count("\nFROM ") == 2 else ("", "")
    c.check("deploy/dev.sh deps" in build, "build stage installs deploy/dev.sh's PACKAGES (dev.sh deps)")
    c.check(re.search(r"ninja -C /build staffd staff staff-net", build) is not None,
            "build stage builds staffd, staff and staff-net")
    c.check("COPY --from=build /build/services/staffd /build/services/staff /build/services/staff-net /usr/local/bin/"
            in runtime, "runtime stage copies the binaries (staff-net beside staff: staff runs it)")
    c.check(re.search(r"^COPY config/ /etc/staff/", runtime, re.M) is not None, "config/ copied to /etc/staff")
    user = re.search(r"^USER\s+(\d+)(?::(\d+))?", runtime, re.M)
    c.check(user is not None and int(user.group(1)) != 0, f"runs as numeric non-root user {user.group(0) if user else ''}")
    k8s = open(os.path.join(SRC, "deploy", "kubernetes", "staffd.yaml")).read()
    c.check(user is not None and f"runAsUser: {user.group(1)}" in k8s, "the Kubernetes manifests run as the same uid")

    cfg = open(CONFIG).read()
    ports = {int(p) for p in re.findall(r'(?:endpoint|address):\s*"[^"]*:(\d+)"', cfg)}
    exposed = {int(p) for p in re.findall(r"(\d+)/tcp", " ".join(re.findall(r"^EXPOSE (.*)$", runtime, re.M)))}
    c.check(ports and ports == exposed, f"EXPOSE {sorted(exposed)} = ports of the container configuration {sorted(ports)}")
    metrics_port = re.search(r'address:\s*"[^"]*:(\d+)"', cfg).group(1)
    c.check(re.search(rf"HEALTHCHECK.*\n?.*http://127\.0\.0\.1:{metrics_port}/healthz", runtime) is not None,
            f"HEALTHCHECK on /healthz, port {metrics_port}")

    m = re.search(r'ARG RUNTIME_PACKAGES="([^"]+)"', runtime)
    listed = m.group(1).split() if m else []
    c.check(bool(listed), f"RUNTIME_PACKAGES: {listed}")
    c.check("curl" in listed, "curl for the HEALTHCHECK")
    provided = closure(listed)
    for binary in sys.argv[1:]:
        if not os.path.isfile(binary):
            print(f"  (no {binary}: not built here)")
            continue
        r = subprocess.run(["ldd", binary], capture_output=True, text=True)
        libs = sorted({m.group(1) for m in re.finditer(r"=>\s+(/\S+)", r.stdout)})
        for lib in libs:
            pkg = dpkg_owner(lib)
            if not c.check(pkg is not None, f"{os.path.basename(binary)}: {lib} belongs to a Debian package"):
                continue
            prio = field(pkg, "Priority")
            ok = pkg in provided or field(pkg, "Essential") == "yes" or prio == "required"
            c.check(ok, f"{os.path.basename(binary)}: {os.path.basename(lib)} from {pkg} "
                        f"({'listed or pulled in' if pkg in provided else prio or 'not in the image'})")
    print(f"{c.passed} passed, {c.failed} failed")
    return 1 if c.failed else 0


if __name__ == "__main__":
    sys.exit(main())

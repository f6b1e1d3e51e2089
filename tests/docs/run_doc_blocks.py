#!/usr/bin/python3
"""Runs the runnable command blocks of Markdown documents exactly as printed.

Marking convention (any document; docs/quickstart.md and docs/products.md use it): an HTML comment
on the line right before a fenced code block,

    <!-- runnable: NAME [timeout=SECONDS] -->
    ```sh
    build/services/staff calibrate ...
    ```

It is invisible when the Markdown is rendered. The fence's info string says how the block runs:
`sh`, `bash`, `console` or none: `bash -euo pipefail` with the block as its script; `python`:
`/usr/bin/python3` with the block as its program. Blocks without the comment are never run.
The blocks of one document run in document order, in one sandbox directory that holds a symlink
to every top-level entry of the repository and `build` -> the build directory, so that the
paths printed in the documents (build/services/staff, config/staffd.textproto, ...) work wherever
the build directory is; files a block writes relative to its directory (`run/...`, ipc:// sockets
there) stay in the sandbox. Each block must exit 0 within its timeout (default 120 s). Each runs
in its own process group: what it left running in the background (a daemon after a failed step)
is sent SIGTERM, then SIGKILL, when it ends.

usage: run_doc_blocks.py --source SRC --build BUILD [--only NAME]... DOC.md [DOC.md ...]
exit 0 when every block run passed; prints "N passed, N failed".
"""

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

MARK = re.compile(r"^<!--\s*runnable:\s*(?P<name>[A-Za-z0-9_.-]+)(?P<opts>(\s+[a-z_]+=\S+)*)\s*-->\s*$")
FENCE = re.compile(r"^(?P<fence>```+|~~~+)\s*(?P<info>[A-Za-z0-9_+-]*)")
SHELLS = {"", "sh", "bash", "console", "shell"}


def blocks(path):
    """(name, options, language, code, line) of every marked block of a document."""
    lines = open(path, encoding="utf-8").read().split("\n")
    out = []
    i = 0
    while i < len(lines):
        m = MARK.match(lines[i].strip())
        if not m:
            i += 1
            continue
        opts = dict(o.split("=", 1) for o in m.group("opts").split())
        if i + 1 >= len(lines) or not FENCE.match(lines[i + 1]):
            raise SystemExit(f"{path}:{i + 1}: a runnable mark must be followed by a fenced code block")
        f = FENCE.match(lines[i + 1])
        fence, info = f.group("fence"), f.group("info").lower()
        j = i + 2
        while j < len(lines) and not lines[j].startswith(fence):
            j += 1
        if j >= len(lines):
            raise SystemExit(f"{path}:{i + 2}: unterminated code block")
        out.append((m.group("name"), opts, info, "\n".join(lines[i + 2:j]) + "\n", i + 1))
        i = j + 1
    return out


def sandbox(source, build):
    d = tempfile.mkdtemp(prefix="staff-docs-")
    for entry in os.listdir(source):
        if entry in ("build", ".git"):
            continue
        os.symlink(os.path.join(source, entry), os.path.join(d, entry))
    os.symlink(os.path.abspath(build), os.path.join(d, "build"))
    return d


def run_block(cmd, cwd, timeout):
    """(output, exit status or None on timeout) of the block's shell; then its process group (what
    it left in the background) is ended. Output goes through a file, so that a background program
    holding it open does not keep the block from ending."""
    with tempfile.TemporaryFile(mode="w+") as log:
        p = subprocess.Popen(cmd, cwd=cwd, stdout=log, stderr=subprocess.STDOUT, text=True,
                             start_new_session=True)
        try:
            status = p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            status = None
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(p.pid, sig)
            except ProcessLookupError:
                break
            time.sleep(0.5)
        p.wait()
        log.seek(0)
        return log.read(), status


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--source", required=True)
    ap.add_argument("--build", required=True)
    ap.add_argument("--only", action="append", default=None, help="run only the block NAME (repeatable)")
    ap.add_argument("docs", nargs="+")
    a = ap.parse_args()
    passed = failed = 0
    for doc in a.docs:
        found = blocks(doc)
        if a.only is not None:
            unknown = set(a.only) - {b[0] for b in found}
            for name in sorted(unknown):
                print(f"FAIL {doc}: no runnable block named {name}")
            failed += len(unknown)
            found = [b for b in found if b[0] in a.only]
        if not found:
            if a.only is None:
                print(f"FAIL {doc}: no runnable block")
                failed += 1
            continue
        root = sandbox(a.source, a.build)
        try:
            for name, opts, lang, code, line in found:
                if lang in SHELLS:
                    cmd = ["bash", "-euo", "pipefail", "-c", code]
                elif lang in ("python", "python3", "py"):
                    cmd = ["/usr/bin/python3", "-c", code]
                else:
                    print(f"FAIL {doc}:{line} {name}: cannot run a '{lang}' block")
                    failed += 1
                    continue
                timeout = float(opts.get("timeout", 120))
                print(f"== {doc}:{line} {name}", flush=True)
                out, status = run_block(cmd, root, timeout)
                sys.stdout.write(out or "")
                ok = status == 0
                why = f"exit {status}" if status is not None else f"no end within {timeout:g} s"
                print(f"{'ok  ' if ok else 'FAIL'} {doc}:{line} {name}" + ("" if ok else f": {why}"), flush=True)
                passed += ok
                failed += not ok
        finally:
            shutil.rmtree(root, ignore_errors=True)
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

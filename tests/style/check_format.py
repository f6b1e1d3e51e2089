#!/usr/bin/env python3
"""Checks that every C++ source of the project is formatted by clang-format with .clang-format.

Usage: check_format.py SOURCE_DIR [--clang-format PATH] [--fix]

Lists each file whose formatting differs and the command that fixes it; exit 1 if any differs.
The files are the C++ sources and headers under src/, services/ and tests/ (build trees and
tests/data excluded), so a file added without formatting fails here, not in review.
"""
import argparse
import pathlib
import re
import subprocess
import sys

ROOTS = ("src", "services", "tests")
SUFFIXES = {".cpp", ".hpp", ".h", ".cc"}
EXCLUDED_PARTS = {"data", "seeds", "corpus"}


def sources(top: pathlib.Path) -> list[pathlib.Path]:
    found = []
    for root in ROOTS:
        for path in sorted((top / root).rglob("*")):
            rel = path.relative_to(top)
            if path.suffix in SUFFIXES and path.is_file() and not EXCLUDED_PARTS & set(rel.parts):
                found.append(path)
    return found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("source_dir", type=pathlib.Path)
    parser.add_argument("--clang-format", default="clang-format")
    parser.add_argument("--fix", action="store_true", help="format the files in place")
    args = parser.parse_args()
    top = args.source_dir.resolve()
    if not (top / ".clang-format").is_file():
        print(f"check_format: no .clang-format in {top}", file=sys.stderr)
        return 2
    files = sources(top)
    if not files:
        print(f"check_format: no C++ source under {top}/{{{','.join(ROOTS)}}}", file=sys.stderr)
        return 2
    if args.fix:
        subprocess.run([args.clang_format, "-i", "--style=file", *map(str, files)], check=True)
        print(f"check_format: formatted {len(files)} files")
        return 0
    # One clang-format process for the whole tree: --dry-run reports each violation as
    # "FILE:LINE:COL: warning: ..." on stderr (one process per file took 40 s here, this 4 s).
    run = subprocess.run([args.clang_format, "--dry-run", "--style=file", *map(str, files)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if run.returncode != 0:
        print(run.stderr, file=sys.stderr)
        return 2
    pattern = re.compile(r"^(.+?):\d+:\d+: (?:warning|error): ")
    reported = {m.group(1) for m in map(pattern.match, run.stderr.splitlines()) if m}
    differing = [p.relative_to(top) for p in files if str(p) in reported]
    if reported and not differing:
        print(run.stderr, file=sys.stderr)
        return 2
    if differing:
        print(f"check_format: {len(differing)} of {len(files)} files are not formatted "
              f"by {args.clang_format} with .clang-format:")
        for rel in differing:
            print(f"  {rel}")
        print(f"fix: {args.clang_format} -i --style=file " + " ".join(map(str, differing[:8]))
              + (" ..." if len(differing) > 8 else ""))
        print(f" or: {sys.argv[0]} {top} --fix")
        return 1
    print(f"check_format: {len(files)} files formatted")
    return 0


if __name__ == "__main__":
    sys.exit(main())

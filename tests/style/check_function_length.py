#!/usr/bin/env python3
"""Lists functions longer than a limit that have no comment saying why they are long.

Usage: check_function_length.py SOURCE_DIR [--limit 80] [--roots src services]

A function body is counted from the line of its opening brace to the line of its closing
brace (namespaces, classes, structs and unions are scopes, not functions; lambdas count in the
function that holds them). A function over the limit passes when the comment block right above
its signature says why it is long: a comment line with the word "long", or a length ("About 110
lines, on purpose: ..."), in it, e.g. "// Long: one registration per metric, in exposition order."
Exit 1 with the list when one fails. The parser is a brace matcher that skips comments, string
and character literals and raw strings; it is meant for this code base's style (.clang-format),
not for every C++ program.
"""
import argparse
import pathlib
import re
import sys

SUFFIXES = {".cpp", ".hpp", ".h", ".cc"}
SCOPE = re.compile(r"^\s*(?:template\s*<.*>\s*)?(?:namespace\b|extern\s+\"C\"|"
                   r"(?:class|struct|union)\b(?!.*\()|enum\b)")
REASON = re.compile(r"\blong\b|\b\d+ lines\b", re.IGNORECASE)


def strip_code(text: str) -> list[str]:
    """The lines of text with comments and literals blanked (line structure kept)."""
    out, i, n = [], 0, len(text)
    buf = []
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            buf.append("\n" * text.count("\n", i, j))
            i = j
        elif c == "R" and text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            k = text.find("(", i + 2)
            delim = text[i + 2:k]
            j = text.find(")" + delim + '"', k)
            j = n if j < 0 else j + len(delim) + 2
            buf.append('""' + "\n" * text.count("\n", i, j))
            i = j
        elif c in "\"'":
            if c == "'" and i > 0 and text[i - 1].isalnum():  # digit separator 1'000
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            buf.append(c + c)
            i = j + 1
        else:
            buf.append(c)
            i += 1
    out = "".join(buf).split("\n")
    return out


def signature_start(raw: list[str], code: list[str], brace_line: int) -> int:
    """First line of the declaration that opens at brace_line."""
    i = brace_line
    while i > 0:
        prev = code[i - 1].strip()
        if not prev or prev.endswith((";", "}", "{")) or prev.startswith("#") or prev.endswith(":") and not prev.endswith("::"):
            break
        i -= 1
    return i


def has_reason(raw: list[str], start: int) -> bool:
    i = start - 1
    while i >= 0 and raw[i].strip().startswith(("//", "/*", "*")):
        if REASON.search(raw[i]):
            return True
        i -= 1
    return False


def long_functions(path: pathlib.Path, limit: int):
    raw = path.read_text(encoding="utf-8", errors="replace").split("\n")
    code = strip_code("\n".join(raw))
    stack = []  # (kind, line)
    for ln, line in enumerate(code):
        for ch in line:
            if ch == "{":
                start = signature_start(raw, code, ln) if "{" == line.strip()[:1] else ln
                header = " ".join(code[start:ln + 1])
                if SCOPE.match(header) or SCOPE.match(line):
                    stack.append(("scope", ln, ln))
                elif all(kind == "scope" for kind, _, _ in stack):
                    stack.append(("function", ln, signature_start(raw, code, ln)))
                else:
                    stack.append(("block", ln, ln))
            elif ch == "}" and stack:
                kind, open_line, sig = stack.pop()
                if kind == "function" and ln - open_line > limit and not has_reason(raw, sig):
                    yield sig + 1, ln - open_line, raw[sig].strip()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("source_dir", type=pathlib.Path)
    parser.add_argument("--limit", type=int, default=80)
    parser.add_argument("--roots", nargs="+", default=["src", "services"])
    args = parser.parse_args()
    top = args.source_dir.resolve()
    failures, count = [], 0
    for root in args.roots:
        for path in sorted((top / root).rglob("*")):
            if path.suffix in SUFFIXES and path.is_file():
                count += 1
                for line, length, text in long_functions(path, args.limit):
                    failures.append(f"{path.relative_to(top)}:{line}: {length} lines: {text[:80]}")
    if failures:
        print(f"check_function_length: {len(failures)} functions over {args.limit} lines without "
              f"a comment saying why (a comment line above the signature with the word 'long' or 'N lines'):")
        print("\n".join("  " + f for f in failures))
        return 1
    print(f"check_function_length: {count} files, no function over {args.limit} lines without a reason")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""The library layering of docs/architecture.md, checked on the CMake target graph.

usage: check_layers.py GRAPH.dot          (written by `cmake --graphviz=GRAPH.dot`)
       check_layers.py --list GRAPH.dot   the direct dependencies of each layer's libraries
                                          (docs/architecture.md, "Libraries", is this list)

Checks, over the link closure (every edge, public or private: a static library's private
dependencies are linked into whatever uses it):
  1. each staff_* library depends only on libraries of strictly lower layers (LAYERS below);
  2. the numerics libraries reach neither ZeroMQ, prometheus-cpp, civetweb nor Protobuf;
  3. staff_config reaches neither ZeroMQ, prometheus-cpp nor civetweb (Protobuf is its job);
  4. the executables of NO_NETWORK (the batch `staff` tool) reach neither ZeroMQ nor
     prometheus-cpp nor civetweb.
Exit status 0 when all hold; otherwise every violation is printed, one a line.
"""
import re
import sys

# Lowest first. A library may use only those of earlier layers (docs/architecture.md, "Libraries").
LAYERS = [
    ["staff_core"],
    ["staff_telemetry"],
    ["staff_calibration", "staff_frames"],
    ["staff_pipeline", "staff_monitors"],
    ["staff_simulation", "staff_products", "staff_monitor_stage"],
    ["staff_proto"],
    ["staff_config"],
    ["staff_ops"],
    ["staff_net"],
    ["staff_journal"],
    ["staff_daemon"],
]
NUMERICS = ["staff_core", "staff_telemetry", "staff_calibration", "staff_frames", "staff_pipeline",
            "staff_simulation", "staff_products", "staff_monitors", "staff_monitor_stage"]
NO_NETWORK = ["staff"]
# Targets that are not libraries of src/: executables, services/ wiring, test and build helpers.
OUTSIDE_LAYERS = re.compile(r"staff|staffd|staff-net|staff_warnings|staff_cli_\w+|staff_test_support|staff_bench_\w+|staff_make_sensitivity_table|staff_monitors_reference")
NETWORK = re.compile(r"zmq|prometheus|civetweb", re.I)
PROTOBUF = re.compile(r"protobuf|staff_proto", re.I)


def parse(path):
    """Returns {target name: set of direct dependency names}. An edge to an executable (shape
    egg) is a build-order dependency (add_dependencies: staff needs staff-net beside it), not a
    link, and is left out."""
    names, shapes, edges = {}, {}, []
    node = re.compile(r'^\s*"(node\d+)"\s*\[\s*label\s*=\s*"([^"]+)",\s*shape\s*=\s*(\w+)')
    edge = re.compile(r'^\s*"(node\d+)"\s*->\s*"(node\d+)"')
    with open(path, encoding="utf-8") as f:
        for line in f:
            if m := node.match(line):
                names[m.group(1)] = m.group(2).split("\\n")[0]  # label "staff_core\n(staff::core)"
                shapes[m.group(1)] = m.group(3)
            elif m := edge.match(line):
                edges.append((m.group(1), m.group(2)))
    deps = {n: set() for n in names.values()}
    for a, b in edges:
        if shapes[b] != "egg":
            deps[names[a]].add(names[b])
    return deps


def closure(deps, start):
    seen, todo = set(), [start]
    while todo:
        for d in deps.get(todo.pop(), ()):
            if d not in seen:
                seen.add(d)
                todo.append(d)
    return seen


def listing(deps):
    for libs in reversed(LAYERS):
        for lib in libs:
            uses = sorted(d for d in deps.get(lib, ()) if d != "staff_warnings")
            print(f"{lib:18} -> {', '.join(uses)}")


def main():
    if sys.argv[1] == "--list":
        listing(parse(sys.argv[2]))
        return 0
    deps = parse(sys.argv[1])
    layer = {lib: i for i, libs in enumerate(LAYERS) for lib in libs}
    problems = []
    for lib in layer:
        if lib not in deps:
            problems.append(f"{lib}: not in the graph (renamed? update LAYERS here and the doc)")
    for lib in sorted(d for d in deps if d.startswith("staff_") and d in layer):
        for d in sorted(closure(deps, lib)):
            if d in layer and layer[d] >= layer[lib]:
                problems.append(f"{lib} depends on {d}: not a lower layer")
    for d in sorted(deps):
        if re.fullmatch(r"staff_[a-z_]+", d) and d not in layer and not OUTSIDE_LAYERS.fullmatch(d):
            problems.append(f"{d}: a staff_ target in neither LAYERS nor OUTSIDE_LAYERS")
    for lib in NUMERICS:
        for d in sorted(closure(deps, lib)):
            if NETWORK.search(d) or PROTOBUF.search(d):
                problems.append(f"{lib} (numerics) reaches {d}")
    for d in sorted(closure(deps, "staff_config")):
        if NETWORK.search(d):
            problems.append(f"staff_config reaches {d}")
    for exe in NO_NETWORK:
        if exe not in deps:
            problems.append(f"{exe}: not in the graph")
        for d in sorted(closure(deps, exe)):
            if NETWORK.search(d):
                problems.append(f"{exe} (batch executable) reaches {d}")
    for p in problems:
        print(p)
    if not problems:
        print(f"layering holds: {len(layer)} libraries in {len(LAYERS)} layers; numerics and "
              f"staff_config link no network library; {', '.join(NO_NETWORK)} links none")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""Checks deploy/grafana/staffd-dashboard.json and the PromQL of deploy/prometheus/alerts.yml
against the metrics staffd exports.

- The dashboard is valid JSON with the fields Grafana needs (uid, title, schemaVersion, panels),
  unique panel ids, grid positions inside the 24-column grid and not overlapping, every query
  panel on the ${datasource} variable.
- Every metric name in every PromQL expression (panel targets, template variable queries, alert
  rules) is one that src/ops/Metrics.cpp registers (parsed from its BuildCounter /
  BuildGauge / BuildHistogram calls; histograms only with _bucket, _sum or _count) or Prometheus's
  own `up`; and every exported metric appears in the dashboard.
- Every alert has a runbook_url naming a section (heading anchor) of docs/operations.md, and nothing
  links the missing docs/operations-deploy.md.
- With promtool, every dashboard expression (Grafana variables substituted) parses as PromQL: they
  are written into a temporary rule file as recording rules and `promtool check rules` runs on it.

Exit 0 pass, 1 fail. The alert part is skipped, with a message, without python3-yaml.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.normpath(os.path.join(HERE, "..", ".."))
DASHBOARD = os.path.join(SRC, "deploy", "grafana", "staffd-dashboard.json")
ALERTS = os.path.join(SRC, "deploy", "prometheus", "alerts.yml")
METRICS_CPP = os.path.join(SRC, "src", "ops", "Metrics.cpp")
# The science monitors' series, registered in the same registry (docs/science-monitors.md).
MONITOR_METRICS_CPP = os.path.join(SRC, "src", "daemon", "MonitorMetrics.cpp")

PROMQL_WORDS = {"by", "without", "on", "ignoring", "group_left", "group_right", "bool", "and", "or", "unless",
                "offset", "inf", "nan", "atan2", "le"}
GRAFANA_VARS = {"$__rate_interval": "1m", "$__interval": "1m", "$__range": "1h", "$instance": ".*", "$sc": ".*"}


def exported_metrics():
    """{name: kind} from Metrics.cpp's (and MonitorMetrics.cpp's) prometheus::Build<Kind>().Name("...")
    calls."""
    text = open(METRICS_CPP).read() + open(MONITOR_METRICS_CPP).read()
    found = {m.group(2): m.group(1).lower()
             for m in re.finditer(r'Build(Counter|Gauge|Histogram)\(\)\s*\.Name\("([a-z_:][a-z0-9_:]*)"\)', text)}
    if len(found) < 10:
        raise SystemExit(f"FAIL: parsed only {len(found)} metric names from {METRICS_CPP}: has its form changed?")
    return found


def allowed_names(exported):
    names = {"up"}
    for name, kind in exported.items():
        if kind == "histogram":
            names |= {name + "_bucket", name + "_sum", name + "_count"}
        else:
            names.add(name)
    return names


def metric_names(expr):
    """Metric names used in a PromQL expression (a lexer-level reading, enough for our queries)."""
    e = re.sub(r'"(\\.|[^"\\])*"|\'(\\.|[^\'\\])*\'|`[^`]*`', '""', expr)      # string literals
    e = re.sub(r"\{[^}]*\}", " ", e)                                            # label matchers
    e = re.sub(r"\[[^\]]*\]", " ", e)                                           # ranges, subqueries
    e = re.sub(r"\b(by|without|on|ignoring|group_left|group_right)\s*\([^)]*\)", " ", e)  # label lists
    e = re.sub(r"\$\{[^}]*\}|\$\w+", " ", e)                                   # Grafana variables
    names = set()
    for m in re.finditer(r"(?<![\w.$])([a-zA-Z_:][a-zA-Z0-9_:]*)(\s*\()?", e):
        word, call = m.group(1), m.group(2)
        if call or word in PROMQL_WORDS:
            continue
        names.add(word)
    return names


def operations_anchors():
    """The GitHub anchors of docs/operations.md's headings (lower case, spaces to '-', other
    punctuation dropped)."""
    anchors = set()
    for line in open(os.path.join(SRC, "docs", "operations.md")):
        m = re.match(r"#+ (.*)", line)
        if m:
            anchors.add(re.sub(r"[^a-z0-9 _-]", "", m.group(1).strip().lower()).replace(" ", "-"))
    return anchors


def walk_panels(panels):
    for p in panels:
        yield p
        yield from walk_panels(p.get("panels", []))


class Checks:
    def __init__(self):
        self.passed = self.failed = 0

    def check(self, ok, what):
        print(f"  {'ok  ' if ok else 'FAIL'} {what}")
        self.passed += bool(ok)
        self.failed += not ok
        return ok


def main():
    c = Checks()
    exported = exported_metrics()
    allowed = allowed_names(exported)
    print(f"exported by Metrics.cpp: {', '.join(sorted(exported))}")

    # ---- the dashboard ---------------------------------------------------------------------
    try:
        dash = json.load(open(DASHBOARD))
        c.check(True, f"{os.path.relpath(DASHBOARD, SRC)} is valid JSON")
    except ValueError as e:
        c.check(False, f"{DASHBOARD} is not valid JSON: {e}")
        print(f"{c.passed} passed, {c.failed} failed")
        return 1
    c.check(all(isinstance(dash.get(k), t) and dash.get(k) for k, t in
                (("uid", str), ("title", str), ("schemaVersion", int), ("panels", list))),
            "uid, title, schemaVersion and panels present")
    panels = list(walk_panels(dash["panels"]))
    ids = [p.get("id") for p in panels]
    c.check(len(ids) == len(set(ids)) and all(isinstance(i, int) for i in ids), f"{len(ids)} unique integer panel ids")
    rects, bad_grid = [], []
    for p in panels:
        g = p.get("gridPos", {})
        if not all(isinstance(g.get(k), int) for k in "hwxy") or g["x"] < 0 or g["x"] + g["w"] > 24 or g["h"] <= 0:
            bad_grid.append(p.get("title"))
            continue
        rects.append((p.get("title"), g["x"], g["y"], g["x"] + g["w"], g["y"] + g["h"]))
    c.check(not bad_grid, f"grid positions inside the 24-column grid {bad_grid or ''}")
    overlaps = [(a[0], b[0]) for i, a in enumerate(rects) for b in rects[i + 1:]
                if a[1] < b[3] and b[1] < a[3] and a[2] < b[4] and b[2] < a[4]]
    c.check(not overlaps, f"no overlapping panels {overlaps or ''}")
    variables = {v["name"]: v for v in dash.get("templating", {}).get("list", [])}
    c.check(variables.get("datasource", {}).get("type") == "datasource"
            and variables["datasource"].get("query") == "prometheus", "a Prometheus datasource variable")

    exprs = []  # (where, expr)
    for p in panels:
        if p.get("type") == "row":
            continue
        targets = p.get("targets", [])
        if not c.check(bool(targets), f"panel '{p.get('title')}' has queries"):
            continue
        uses_var = all(t.get("datasource", p.get("datasource", {})).get("uid") == "${datasource}" for t in targets)
        c.check(uses_var, f"panel '{p.get('title')}' queries the ${{datasource}} variable")
        for t in targets:
            exprs.append((f"panel '{p.get('title')}' {t.get('refId')}", t.get("expr", "")))
    for name, v in variables.items():
        if v.get("type") == "query":
            q = v.get("query", {})
            q = q.get("query", "") if isinstance(q, dict) else q
            m = re.fullmatch(r"\s*label_values\((.*),\s*\w+\)\s*", q)
            c.check(bool(m), f"variable ${name} is label_values(...): {q}")
            if m:
                exprs.append((f"variable ${name}", m.group(1)))

    used = set()
    for where, expr in exprs:
        names = metric_names(expr)
        used |= names
        unknown = sorted(names - allowed)
        c.check(names and not unknown, f"{where}: metrics {sorted(names)}" + (f" UNKNOWN {unknown}" if unknown else ""))
    base = {re.sub(r"_(bucket|sum|count)$", "", n) if re.sub(r"_(bucket|sum|count)$", "", n) in exported
            and exported[re.sub(r"_(bucket|sum|count)$", "", n)] == "histogram" else n for n in used}
    missing = sorted(set(exported) - base)
    c.check(not missing, "every exported metric is on the dashboard" + (f"; missing {missing}" if missing else ""))

    promtool = shutil.which("promtool")
    if promtool:
        rules = {"groups": [{"name": "dashboard", "rules": []}]}
        for i, (where, expr) in enumerate(exprs):
            e = expr
            for var, value in GRAFANA_VARS.items():
                e = e.replace(var, value)
            rules["groups"][0]["rules"].append({"record": f"dashboard:expr_{i}", "expr": e})
        with tempfile.NamedTemporaryFile("w", suffix=".yml", delete=False) as f:
            json.dump(rules, f)  # JSON is YAML
            path = f.name
        r = subprocess.run([promtool, "check", "rules", path], capture_output=True, text=True)
        os.unlink(path)
        c.check(r.returncode == 0, f"promtool parses all {len(exprs)} dashboard expressions"
                + ("" if r.returncode == 0 else ":\n" + r.stdout + r.stderr))
    else:
        print("  (promtool not installed: dashboard PromQL syntax not checked)")

    # ---- the alert rules -------------------------------------------------------------------
    try:
        import yaml
    except ImportError:
        print("  SKIP alert rule metric names: python3-yaml is not installed")
        yaml = None
    if yaml:
        doc = yaml.safe_load(open(ALERTS))
        anchors = operations_anchors()
        rules = [r for g in doc.get("groups", []) for r in g.get("rules", [])]
        c.check(len(rules) >= 6, f"{len(rules)} alert rules")
        for r in rules:
            names = metric_names(r["expr"])
            unknown = sorted(names - allowed)
            c.check(names and not unknown, f"alert {r.get('alert')}: metrics {sorted(names)}"
                    + (f" UNKNOWN {unknown}" if unknown else ""))
            c.check(r.get("labels", {}).get("severity") in ("page", "ticket"), f"alert {r.get('alert')}: severity")
            url = r.get("annotations", {}).get("runbook_url", "")
            doc_path, _, anchor = url.partition("#")
            c.check(doc_path == "docs/operations.md" and anchor in anchors,
                    f"alert {r.get('alert')}: runbook_url {url!r} is a section of docs/operations.md")
        c.check("operations-deploy" not in open(ALERTS).read() + open(DASHBOARD).read(),
                "no link to the missing docs/operations-deploy.md")

    # The name reader itself: a wrong name must be caught.
    probe = metric_names('sum by (sc) (rate(staff_packets_recieved_total{sc=~"$sc"}[$__rate_interval])) / 2')
    c.check(probe == {"staff_packets_recieved_total"}, f"the name reader finds a misspelt metric: {probe}")
    print(f"{c.passed} passed, {c.failed} failed")
    return 1 if c.failed else 0


if __name__ == "__main__":
    sys.exit(main())

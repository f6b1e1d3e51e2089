#!/usr/bin/python3
"""Checks deploy/kubernetes without a cluster: every YAML file parses (python3-yaml), and the
objects agree with each other and with the configurations they mount.

- kustomization.yaml: every resource and generated-ConfigMap file exists.
- One Deployment per spacecraft 1..4: one replica, Recreate, selector = template labels, the
  Prometheus scrape annotations on the metrics port, liveness /healthz and readiness /readyz on
  that port, CPU and memory requests and limits, non-root with no privilege escalation; its
  ConfigMap is generated from a configuration that enables exactly that spacecraft and listens on
  the container ports (parsed with the generated config_pb2 when available).
- One Service per Deployment selecting its pods, target ports named in the container.
- The reprocessing Job: Indexed, restartPolicy Never, its ConfigMap generated, its command
  installed by the Dockerfile.
- prometheus-kubernetes.yml keeps the pods the annotations mark and names the job staffd.
- With kubectl on the machine, `kubectl kustomize` renders the whole directory and the ConfigMap
  references come out rewritten to the hashed names.
Exit 0 pass, 1 fail, 77 skip (python3-yaml missing).
"""

import os
import re
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.normpath(os.path.join(HERE, "..", ".."))
K8S = os.path.join(SRC, "deploy", "kubernetes")

try:
    import yaml
except ImportError:
    print("SKIP: python3-yaml is not installed: Kubernetes YAML not checked")
    sys.exit(77)


class Checks:
    def __init__(self):
        self.passed = self.failed = 0

    def check(self, ok, what):
        print(f"  {'ok  ' if ok else 'FAIL'} {what}")
        self.passed += bool(ok)
        self.failed += not ok
        return ok


def load_config(path):
    """The textproto as a StaffdConfig, or None when the generated module is not importable."""
    sys.path.insert(0, os.environ.get("STAFF_PYTHON_DIR", os.path.join(SRC, "build", "python")))
    try:
        from google.protobuf import text_format
        from staff.v1 import config_pb2
    except ImportError:
        return None
    return text_format.Parse(open(path).read(), config_pb2.StaffdConfig())


def port_of(endpoint_or_address):
    m = re.search(r":(\d+)$", endpoint_or_address)
    return int(m.group(1)) if m else None


def main():
    c = Checks()
    docs = {}
    for root, _, files in os.walk(os.path.join(SRC, "deploy")):
        for f in sorted(files):
            if f.endswith((".yaml", ".yml")):
                path = os.path.join(root, f)
                try:
                    docs[os.path.relpath(path, K8S)] = [d for d in yaml.safe_load_all(open(path)) if d is not None]
                    c.check(True, f"{os.path.relpath(path, SRC)} parses as YAML")
                except yaml.YAMLError as e:
                    c.check(False, f"{os.path.relpath(path, SRC)}: {e}")
    kust = docs["kustomization.yaml"][0]
    for r in kust["resources"]:
        c.check(os.path.isfile(os.path.join(K8S, r)), f"kustomization resource {r} exists")
    generated = {}
    for g in kust["configMapGenerator"]:
        files = dict(f.split("=", 1) for f in g["files"])
        for key, rel in files.items():
            c.check(os.path.isfile(os.path.join(K8S, rel)), f"ConfigMap {g['name']} file {rel} exists")
        generated[g["name"]] = files
    objects = [o for r in kust["resources"] for o in docs[r]]
    by_kind = {}
    for o in objects:
        by_kind.setdefault(o["kind"], []).append(o)

    deployments = by_kind.get("Deployment", [])
    c.check(len(deployments) == 4, f"{len(deployments)} Deployments (one per spacecraft)")
    seen_sc = set()
    for d in deployments:
        name = d["metadata"]["name"]
        spec, tpl = d["spec"], d["spec"]["template"]
        pod = tpl["spec"]
        labels = tpl["metadata"]["labels"]
        sc = int(labels.get("staff-sc/spacecraft", 0))
        seen_sc.add(sc)
        c.check(spec.get("replicas") == 1 and spec.get("strategy", {}).get("type") == "Recreate",
                f"{name}: one replica, Recreate")
        c.check(all(labels.get(k) == v for k, v in spec["selector"]["matchLabels"].items()),
                f"{name}: selector matches the pod labels")
        (ctr,) = pod["containers"]
        ports = {p["name"]: p["containerPort"] for p in ctr["ports"]}
        ann = tpl["metadata"].get("annotations", {})
        c.check(ann.get("prometheus.io/scrape") == "true" and ann.get("prometheus.io/path") == "/metrics"
                and int(ann.get("prometheus.io/port", 0)) == ports.get("metrics"),
                f"{name}: scrape annotations on the metrics port {ports.get('metrics')}")
        for probe, path in (("livenessProbe", "/healthz"), ("readinessProbe", "/readyz")):
            g = ctr.get(probe, {}).get("httpGet", {})
            c.check(g.get("path") == path and g.get("port") in ("metrics", ports.get("metrics")),
                    f"{name}: {probe} GET {path} on the metrics port")
        res = ctr.get("resources", {})
        c.check(all(res.get(k, {}).get(r) for k in ("requests", "limits") for r in ("cpu", "memory")),
                f"{name}: cpu and memory requests and limits")
        sec, psec = ctr.get("securityContext", {}), pod.get("securityContext", {})
        c.check(psec.get("runAsNonRoot") is True and psec.get("runAsUser", 0) > 0
                and sec.get("allowPrivilegeEscalation") is False and sec.get("capabilities", {}).get("drop") == ["ALL"],
                f"{name}: non-root, no privilege escalation, capabilities dropped")
        vols = {v["name"]: v for v in pod["volumes"]}
        mounts = {m["name"]: m["mountPath"] for m in ctr["volumeMounts"]}
        cm = vols.get("config", {}).get("configMap", {}).get("name")
        c.check(cm in generated, f"{name}: ConfigMap {cm} is generated by kustomization.yaml")
        args = ctr.get("args", [])
        cfg_path = args[args.index("--config") + 1] if "--config" in args else ""
        c.check(os.path.dirname(cfg_path) == mounts.get("config") and os.path.basename(cfg_path) in generated.get(cm, {}),
                f"{name}: --config {cfg_path} is the mounted ConfigMap file")
        if cm in generated:
            cfg = load_config(os.path.join(K8S, generated[cm]["staffd.textproto"]))
            if cfg is None:
                print(f"  (config_pb2 not importable: {name}'s configuration not parsed)")
            else:
                c.check([s.id for s in cfg.spacecraft] == [sc], f"{name}: its configuration enables spacecraft {sc} only")
                c.check(port_of(cfg.inputs[0].endpoint) == ports.get("packets-in")
                        and port_of(cfg.output.endpoint) == ports.get("topics-out")
                        and port_of(cfg.metrics.address) == ports.get("metrics"),
                        f"{name}: configuration ports = container ports {ports}")
                c.check(all(e.startswith("tcp://0.0.0.0:") for e in (cfg.inputs[0].endpoint, cfg.output.endpoint))
                        and cfg.metrics.address.startswith("0.0.0.0:"),
                        f"{name}: sockets bound on the pod's interfaces (probes reach them)")
    c.check(seen_sc == {1, 2, 3, 4}, f"spacecraft of the Deployments: {sorted(seen_sc)}")

    services = by_kind.get("Service", [])
    c.check(len(services) == len(deployments), f"{len(services)} Services")
    for s in services:
        sel = s["spec"]["selector"]
        match = [d for d in deployments if all(d["spec"]["template"]["metadata"]["labels"].get(k) == v for k, v in sel.items())]
        c.check(len(match) == 1, f"Service {s['metadata']['name']} selects exactly one Deployment's pods")
        if match:
            names = {p["name"] for p in match[0]["spec"]["template"]["spec"]["containers"][0]["ports"]}
            c.check(all(p["targetPort"] in names for p in s["spec"]["ports"]),
                    f"Service {s['metadata']['name']} target ports exist")

    jobs = by_kind.get("Job", [])
    c.check(len(jobs) == 1, f"{len(jobs)} Job")
    for j in jobs:
        spec, pod = j["spec"], j["spec"]["template"]["spec"]
        c.check(spec.get("completionMode") == "Indexed" and spec.get("completions", 0) >= 1,
                f"Job {j['metadata']['name']}: Indexed, {spec.get('completions')} completions")
        c.check(pod.get("restartPolicy") == "Never", "Job pods: restartPolicy Never")
        cmd = pod["containers"][0]["command"][0]
        dockerfile = open(os.path.join(SRC, "deploy", "container", "Dockerfile")).read()
        c.check(re.search(r"COPY\s+deploy/kubernetes/reprocess-day\.sh\s+" + re.escape(cmd), dockerfile) is not None,
                f"Job command {cmd} is installed by the Dockerfile")
        env = {e["name"]: e.get("value") for e in pod["containers"][0]["env"]}
        c.check(re.fullmatch(r"\d{4}-\d\d-\d\d", env.get("START_DATE", "")) is not None, "Job START_DATE is a date")
        cm = next(v["configMap"]["name"] for v in pod["volumes"] if "configMap" in v)
        c.check(cm in generated, f"Job ConfigMap {cm} is generated")

    prom = docs["prometheus-kubernetes.yml"][0]
    (job,) = prom["scrape_configs"]
    relabel = job["relabel_configs"]
    c.check(job["job_name"] == "staffd", "Kubernetes scrape job named staffd (the alerts select job=\"staffd\")")
    c.check(any(r.get("action") == "keep" and "__meta_kubernetes_pod_annotation_prometheus_io_scrape" in r["source_labels"]
                for r in relabel), "scrape job keeps the annotated pods")
    rules = os.path.normpath(os.path.join(K8S, prom["rule_files"][0]))
    c.check(os.path.isfile(rules), f"its rule file {os.path.relpath(rules, SRC)} exists")
    promtool = shutil.which("promtool")
    if promtool:
        r = subprocess.run([promtool, "check", "config", os.path.join(K8S, "prometheus-kubernetes.yml")],
                           capture_output=True, text=True)
        if "kubernetes_sd_configs not found" in r.stdout + r.stderr:
            print("  (this promtool is built without Kubernetes service discovery, as Debian's is: "
                  "prometheus-kubernetes.yml not checked by promtool)")
        else:
            c.check(r.returncode == 0, "promtool check config prometheus-kubernetes.yml" + ("" if r.returncode == 0 else
                                                                                           ":\n" + r.stdout + r.stderr))

    kubectl = shutil.which("kubectl")
    if kubectl:
        r = subprocess.run([kubectl, "kustomize", K8S], capture_output=True, text=True, timeout=120)
        if c.check(r.returncode == 0, "kubectl kustomize renders deploy/kubernetes" + ("" if r.returncode == 0 else ": " + r.stderr)):
            rendered = list(yaml.safe_load_all(r.stdout))
            cms = {o["metadata"]["name"] for o in rendered if o and o["kind"] == "ConfigMap"}
            refs = {v["configMap"]["name"] for o in rendered if o and o["kind"] in ("Deployment", "Job")
                    for v in o["spec"]["template"]["spec"]["volumes"] if "configMap" in v}
            c.check(refs and refs <= cms and all(re.search(r"-[a-z0-9]{10}$", n) for n in refs),
                    f"rendered ConfigMap references point at the hashed ConfigMaps: {sorted(refs)}")
    else:
        print("  (kubectl not installed: kustomize rendering not checked)")
    print(f"{c.passed} passed, {c.failed} failed")
    return 1 if c.failed else 0


if __name__ == "__main__":
    sys.exit(main())

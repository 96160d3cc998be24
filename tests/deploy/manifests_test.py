#!/usr/bin/env python3
"""Checks deploy/: the Kubernetes manifests, the compose file, Envoy's
config, the Dockerfile and the systemd unit parse, agree with each other on
ports, probes, volumes and names, and name only flags perceptd has; then
starts perceptd with the Deployment's arguments (paths and ports moved to a
temporary directory and loopback) to prove it accepts them.

Usage: manifests_test.py PERCEPTD_BINARY   (ctest passes it)
Prints 'N passed, N failed'; exit status 1 on any failure.
"""
import os
import re
import shlex
import signal
import subprocess
import sys
import tempfile

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEPLOY = os.path.join(ROOT, "deploy")
results = []


def check(name, ok, detail=""):
    results.append(ok)
    print(("ok   " if ok else "FAIL ") + name + ("" if ok else f": {detail}"))


def load_all(path):
    with open(path) as f:
        return [d for d in yaml.safe_load_all(f) if d]


def flag_values(args):
    """{'--listen': '0.0.0.0:50051', ...} from --k=v or --k v lists."""
    values, i = {}, 0
    while i < len(args):
        a = args[i]
        if a.startswith("--") and "=" in a:
            k, v = a.split("=", 1)
            values[k] = v
        elif a.startswith("--") and i + 1 < len(args) and not args[i + 1].startswith("--"):
            values[a] = args[i + 1]
            i += 1
        elif a.startswith("--"):
            values[a] = ""
        i += 1
    return values


def port_of(address):
    return int(address.rsplit(":", 1)[1])


def perceptd_flags(binary):
    out = subprocess.run([binary, "--help"], capture_output=True, text=True, check=True).stdout
    return set(re.findall(r"(--[a-z][a-z0-9-]*)", out))


def check_k8s(known):
    docs = load_all(os.path.join(DEPLOY, "k8s", "perceptd.yaml"))
    by_kind = {}
    for d in docs:
        by_kind.setdefault(d["kind"], []).append(d)
    deployment = by_kind["Deployment"][0]
    pod = deployment["spec"]["template"]
    container = pod["spec"]["containers"][0]
    flags = flag_values(container["args"])
    check("k8s: every perceptd argument is a perceptd flag", set(flags) <= known,
          set(flags) - known)
    grpc_port, metrics_port = port_of(flags["--listen"]), port_of(flags["--metrics-listen"])
    ports = {p["name"]: p["containerPort"] for p in container["ports"]}
    check("k8s: containerPort grpc is --listen's port", ports.get("grpc") == grpc_port, ports)
    check("k8s: containerPort metrics is --metrics-listen's port",
          ports.get("metrics") == metrics_port, ports)
    for probe in ("livenessProbe", "readinessProbe", "startupProbe"):
        spec = container[probe].get("grpc", {})
        check(f"k8s: {probe} is a native gRPC probe on the gRPC port",
              spec.get("port") == grpc_port, container[probe])
    check("k8s: readiness asks for service percept.v1.Perception",
          container["readinessProbe"]["grpc"].get("service") == "percept.v1.Perception")
    annotations = pod["metadata"]["annotations"]
    check("k8s: Prometheus scrapes the metrics port /metrics",
          annotations.get("prometheus.io/port") == str(metrics_port)
          and annotations.get("prometheus.io/path") == "/metrics", annotations)
    mounts = {m["name"]: m["mountPath"] for m in container["volumeMounts"]}
    volumes = {v["name"]: v for v in pod["spec"]["volumes"]}
    check("k8s: the model store is mounted at --model-store",
          mounts.get("models") == flags["--model-store"], mounts)
    claim = volumes["models"]["persistentVolumeClaim"]["claimName"]
    pvcs = {p["metadata"]["name"]: p for p in by_kind["PersistentVolumeClaim"]}
    check("k8s: the store's claim is ReadWriteMany",
          "ReadWriteMany" in pvcs.get(claim, {}).get("spec", {}).get("accessModes", []))
    check("k8s: jobs dir is a per-pod volume", mounts.get("jobs") == flags["--jobs-dir"]
          and "emptyDir" in volumes["jobs"])
    check("k8s: replicas share the store: --store-poll-s > 0",
          int(flags.get("--store-poll-s", "0")) > 0)
    grace = float(flags.get("--shutdown-grace-s", "10"))
    check("k8s: termination grace exceeds --shutdown-grace-s",
          pod["spec"]["terminationGracePeriodSeconds"] > grace)
    labels = deployment["spec"]["selector"]["matchLabels"]
    services = {s["metadata"]["name"]: s for s in by_kind["Service"]}
    for name, service in services.items():
        check(f"k8s: Service {name} selects the Deployment's pods",
              service["spec"]["selector"] == labels)
        for p in service["spec"]["ports"]:
            check(f"k8s: Service {name} port {p['name']} targets a container port",
                  p["targetPort"] in ports)
    check("k8s: a headless Service for per-call round robin",
          any(s["spec"].get("clusterIP") == "None" for s in services.values()))
    hpa = by_kind["HorizontalPodAutoscaler"][0]["spec"]
    check("k8s: the HPA scales the Deployment",
          hpa["scaleTargetRef"]["name"] == deployment["metadata"]["name"]
          and hpa["minReplicas"] <= deployment["spec"]["replicas"] <= hpa["maxReplicas"])
    job = load_all(os.path.join(DEPLOY, "k8s", "training-job.yaml"))[0]
    job_args = flag_values(job["spec"]["template"]["spec"]["containers"][0]["args"])
    host, port = job_args["--server"].rsplit(":", 1)
    check("k8s: the training Job talks to the ClusterIP Service's gRPC port",
          host in services and services[host]["spec"].get("clusterIP") != "None"
          and int(port) in [p["port"] for p in services[host]["spec"]["ports"]])
    return container["args"]


def check_compose(known):
    compose = load_all(os.path.join(DEPLOY, "compose.yaml"))[0]
    replicas = [n for n in compose["services"] if n.startswith("perceptd")]
    check("compose: three perceptd replicas", len(replicas) == 3, replicas)
    listen_ports = set()
    for name in replicas:
        flags = flag_values(compose["services"][name]["command"])
        check(f"compose: {name} flags are perceptd flags", set(flags) <= known, set(flags) - known)
        listen_ports.add(port_of(flags["--listen"]))
        volumes = compose["services"][name]["volumes"]
        check(f"compose: {name} shares the model store volume",
              any(v.split(":")[0] == "models" and v.split(":")[1] == flags["--model-store"]
                  for v in volumes), volumes)
    envoy = load_all(os.path.join(DEPLOY, "compose", "envoy.yaml"))[0]
    cluster = envoy["static_resources"]["clusters"][0]
    endpoints = [e["endpoint"]["address"]["socket_address"]
                 for e in cluster["load_assignment"]["endpoints"][0]["lb_endpoints"]]
    check("envoy: one endpoint per replica, at its --listen port",
          sorted(e["address"] for e in endpoints) == sorted(replicas)
          and {e["port_value"] for e in endpoints} == listen_ports, endpoints)
    check("envoy: gRPC health checks on percept.v1.Perception",
          cluster["health_checks"][0]["grpc_health_check"]["service_name"]
          == "percept.v1.Perception")
    check("envoy: HTTP/2 upstreams, round robin",
          cluster["lb_policy"] == "ROUND_ROBIN" and "http2_protocol_options" in str(cluster))


def check_dockerfile_and_unit(known):
    with open(os.path.join(DEPLOY, "Dockerfile")) as f:
        text = f.read()
    cmd = re.search(r"^CMD (\[.*?\])\s*$", text.replace("\\\n", " "), re.M | re.S)
    args = yaml.safe_load(cmd.group(1))
    flags = flag_values(args)
    check("Dockerfile: CMD flags are perceptd flags", set(flags) <= known, set(flags) - known)
    exposed = {int(p) for p in re.findall(r"^EXPOSE (.*)$", text, re.M)[0].split()}
    check("Dockerfile: EXPOSE matches --listen and --metrics-listen",
          exposed == {port_of(flags["--listen"]), port_of(flags["--metrics-listen"])}, exposed)
    check("Dockerfile: Debian 12 base", all(line.split()[1].startswith("debian:12")
                                             for line in re.findall(r"^FROM .*$", text, re.M)))
    with open(os.path.join(DEPLOY, "perceptd.service")) as f:
        unit = f.read().replace("\\\n", " ")
    exec_start = shlex.split(re.search(r"^ExecStart=(.*)$", unit, re.M).group(1))
    flags = flag_values(exec_start[1:])
    check("systemd: ExecStart flags are perceptd flags", set(flags) <= known, set(flags) - known)
    check("systemd: SIGTERM with a stop timeout above the grace",
          "KillSignal=SIGTERM" in unit and float(re.search(r"TimeoutStopSec=(\d+)", unit).group(1))
          > float(flags.get("--shutdown-grace-s", "10")))


def check_starts(binary, k8s_args):
    """perceptd accepts the Deployment's arguments (moved to loopback/tmp)."""
    with tempfile.TemporaryDirectory() as tmp:
        moved = {"--listen": "127.0.0.1:0", "--metrics-listen": "127.0.0.1:0",
                 "--model-store": os.path.join(tmp, "models"),
                 "--jobs-dir": os.path.join(tmp, "jobs"), "--data-root": tmp}
        args = [f"{k}={moved[k]}" if k in moved else (f"{k}={v}" if v else k)
                for k, v in flag_values(k8s_args).items()]
        proc = subprocess.Popen([binary, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
        try:
            line = proc.stdout.readline()
            check("perceptd starts with the Deployment's arguments",
                  line.startswith("perceptd listening on 127.0.0.1:"), line or proc.stderr.read())
            proc.send_signal(signal.SIGTERM)
            check("perceptd stops cleanly on SIGTERM", proc.wait(timeout=30) == 0)
        finally:
            if proc.poll() is None:
                proc.kill()


def main():
    binary = sys.argv[1]
    known = perceptd_flags(binary)
    check("perceptd --help lists its flags", "--listen" in known and "--store-poll-s" in known)
    k8s_args = check_k8s(known)
    check_compose(known)
    check_dockerfile_and_unit(known)
    check_starts(binary, k8s_args)
    passed, failed = results.count(True), results.count(False)
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

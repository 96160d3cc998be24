"""The service section: docs/benchmarks/service.sh's runs -> markdown."""
import argparse
import json

from common import medians, provenance

SIZES = (10000, 100000, 1000000)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--service")
    ap.add_argument("--load-test")
    ap.add_argument("--large")
    ap.add_argument("--load", default="?")
    a = ap.parse_args()
    runs = medians(a.service)
    load = json.load(open(a.load_test))
    large = json.load(open(a.large))
    out = [
        "## The service: transport, load and large clouds (issue 10)",
        "",
        provenance("docs/benchmarks/service.sh", a.load),
        "",
        "Label by a pointwise model on the Oakland scan `oakland_part3_ao` cut to 10 k points, "
        "whole (~100 k) and repeated side by side to 1 M, in-process, through perceptd (the "
        "server library on 127.0.0.1:0, the cloud inline over a loopback TCP channel) and the "
        "transport floor (the same request bytes to an echo service answering with as many "
        "bytes as the Label response; serialization and parsing included, no work); "
        "`tests/bench/label_rpc_bench.cc` built as `percept_bench_service`, medians of 3:",
        "",
        "| points | in-process ms | through perceptd ms | transport floor ms | "
        "perceptd / in-process | perceptd p/s |",
        "|---|---|---|---|---|---|",
    ]
    for n in SIZES:
        inproc = runs[f"service/in_process/{n}"]["real_time"]
        served = runs[f"service/through_perceptd/{n}"]
        floor = runs[f"service/transport_floor/{n}"]["real_time"]
        out.append(f"| {n} | {inproc:.1f} | {served['real_time']:.1f} | {floor:.1f} | "
                   f"**{served['real_time'] / inproc:.3f}x** | "
                   f"{served['items_per_second'] / 1e3:.0f} k |")
    out += [
        "",
        "Deadlines (`service/deadline_to_free`): a Label of 1 M points through perceptd given "
        "a deadline; the time from the client's DEADLINE_EXCEEDED until the server's call has "
        "finished (its work stopped at the next cancellation check and unwound), 3 calls per "
        "repetition, medians of 3 repetitions; the heap in use (mallinfo2) before the first and "
        "after the last call:",
        "",
        "| deadline ms | deadline to freed ms | slowest ms | heap before MB | heap after MB |",
        "|---|---|---|---|---|",
    ]
    deadlines = {int(name.split("/")[3]): run for name, run in runs.items()
                 if name.startswith("service/deadline_to_free/")}
    for deadline, run in sorted(deadlines.items()):
        out.append(f"| {deadline} | {run['real_time']:.0f} | {run['slowest_ms']:.0f} | "
                   f"{run['heap_before_mb']:.0f} | {run['heap_after_mb']:.0f} |")
    out += [
        "",
        f"Load (`percept_load`: {load['clients']} clients, one channel each, labeling "
        f"{load['points']}-point clouds back to back for {load['seconds']:.0f} s against a "
        "perceptd process with 2 workers): "
        f"{load['requests']} requests, **{load['errors']} errors**, "
        f"{load['throughput_per_s']:.1f} requests/s, p50 **{load['p50_ms']:.0f} ms**, "
        f"p99 **{load['p99_ms']:.0f} ms**; resident memory {load['rss_after_warmup_mb']:.0f} MB "
        f"after the warm-up, {load['rss_end_mb']:.0f} MB at the end "
        f"(growth {load['rss_growth_mb']:.1f} MB; the test fails above "
        f"{load['rss_bound_mb']:.0f} MB).",
        "",
        f"Large cloud (`percept_large_cloud`): {large['points']} points "
        f"({large['cloud_mb']:.0f} MB) uploaded in 4 MiB chunks in {large['upload_s']:.1f} s and "
        f"labeled by upload_id in {large['label_s']:.1f} s; perceptd's peak resident memory "
        f"**{large['peak_rss_mb']:.0f} MB** ({large['peak_over_cloud']:.1f}x the cloud; "
        f"{large['idle_rss_mb']:.0f} MB idle).",
    ]
    print("\n".join(out))


if __name__ == "__main__":
    main()

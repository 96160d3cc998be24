"""The pointwise section: docs/benchmarks/pointwise.sh's runs -> markdown."""
import argparse
import json

from common import class_table, confusion_table, medians, provenance


def rate_rows(runs):
    return [f"| `{name}` | {r['points']:.0f} | {r['real_time']:.1f} | "
            f"{r['items_per_second'] / 1e3:.0f} k |" for name, r in runs.items()]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pointwise")
    ap.add_argument("--label-rpc")
    ap.add_argument("--eval")
    ap.add_argument("--train-ms", type=float)
    ap.add_argument("--load", default="?")
    a = ap.parse_args()
    pw, rpc, ev = medians(a.pointwise), medians(a.label_rpc), json.load(open(a.eval))
    head = "| benchmark | points | ms (median of 3) | points/s |\n|---|---|---|---|"
    inproc, served = rpc["label/in_process"], rpc["label/through_perceptd"]
    out = [
        "## Pointwise labeling (foundation issue)",
        "",
        provenance("docs/benchmarks/pointwise.sh", a.load),
        "",
        "One Oakland scan (`oakland_part3_ao`), in-process "
        "(`tests/bench/pointwise_bench.cc`):",
        "",
        head,
        *rate_rows(pw),
        "",
        "In-process against through perceptd, in one run "
        "(`tests/bench/label_rpc_bench.cc`: the server library on 127.0.0.1:0, a loopback "
        "TCP channel, the whole cloud inline; run with glibc's heap trimming off, since "
        "glibc otherwise returns the main thread's heap after every Label and a main-thread "
        "caller pays about 100 ms of page faults per 100 k points that perceptd's worker "
        "threads never pay — the pointwise table above shows that cost in `pointwise/label`):",
        "",
        head,
        *rate_rows(rpc),
        "",
        f"Through perceptd / in-process: **{served['real_time'] / inproc['real_time']:.3f}x** "
        "the time per Label.",
        "",
        "### Pointwise accuracy on unseen Oakland scans, through perceptd",
        "",
        "Trained with `percept train --kind pointwise` on `oakland_part3_{aj,ak,al,am,an}` "
        f"(5-class map `data/label_maps/oakland5.txt`, default parameters; "
        f"{a.train_ms / 1e3:.1f} s end to end including upload), scored with "
        "`percept eval` on `oakland_part3_{ao,ap}`, which the model never saw:",
        "",
        f"overall accuracy **{ev['overall_accuracy']:.3f}**, macro F1 **{ev['macro_f1']:.3f}**, "
        f"{sum(f['points'] for f in ev['files'])} points in {ev['seconds']['total']:.1f} s.",
        "",
        *class_table(ev),
        "",
        "Confusion (rows = truth, columns = prediction):",
        "",
        *confusion_table(ev),
    ]
    print("\n".join(out))


if __name__ == "__main__":
    main()

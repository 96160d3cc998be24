"""The amn section: docs/benchmarks/amn.sh's runs -> markdown."""
import argparse
import json

from common import class_table, provenance, runs

RARE = ("wire", "pole")


def score_row(label, model, report):
    f1 = {name: report["per_class"][name]["f1"] for name in report["class_names"]}
    return (f"| {label} | {model} | {report['overall_accuracy']:.3f} | {report['macro_f1']:.3f} | "
            + " | ".join(f"{f1[name]:.3f}" for name in report["class_names"]) + " |")


def accuracy_section(cv):
    names = cv["pooled"]["amn"]["class_names"]
    head = ["| validation files | model | overall | macro F1 | " +
            " | ".join(f"F1 {n}" for n in names) + " |",
            "|---" * (4 + len(names)) + "|"]
    rows = []
    for split in cv["splits"]:
        files = "+".join(split["split"]["validate"])
        for model in ("amn", "pointwise", "forest_only"):
            rows.append(score_row(files, model.replace("_", " "), split[model]))
    for model in ("amn", "pointwise", "forest_only"):
        rows.append(score_row("**pooled**", f"**{model.replace('_', ' ')}**", cv["pooled"][model]))
    amn, pw = cv["pooled"]["amn"], cv["pooled"]["pointwise"]
    better = [n for n in RARE if amn["per_class"][n]["f1"] > pw["per_class"][n]["f1"]]
    verdict = (f"Pooled over the three splits the amn beats pointwise in overall accuracy "
               f"({amn['overall_accuracy']:.3f} vs {pw['overall_accuracy']:.3f}), macro F1 "
               f"({amn['macro_f1']:.3f} vs {pw['macro_f1']:.3f}); of the two rarest classes "
               f"({' and '.join(RARE)}) it is ahead in "
               f"{' and '.join(better) if better else 'neither'}: " +
               ", ".join(f"{n} {amn['per_class'][n]['f1']:.3f} vs {pw['per_class'][n]['f1']:.3f}"
                         for n in RARE) + ".")
    split_losses = [f"{'+'.join(s['split']['validate'])}: {n} "
                    f"{s['amn']['per_class'][n]['f1']:.3f} vs {s['pointwise']['per_class'][n]['f1']:.3f}"
                    for s in cv["splits"] for n in RARE
                    if s["amn"]["per_class"][n]["f1"] <= s["pointwise"]["per_class"][n]["f1"]]
    if split_losses:
        verdict += " Splits where pointwise is ahead on a rare class: " + "; ".join(split_losses) + "."
    return [
        "### Accuracy on unseen Oakland scans: amn against pointwise",
        "",
        "`tests/bench/amn_eval.cc --cross-validate`: three fixed splits of the seven part-3 files "
        "(train on five, score the other two; every validation pair has wire and pole points), "
        "both kinds with their defaults, trained on the same files; *forest only* is the amn's "
        "node classifier without edges (an ablation); *pooled* sums the three validation "
        "confusions.",
        "",
        *head, *rows,
        "",
        verdict,
        "",
        "Pooled per class, amn:",
        "",
        *class_table(amn),
    ]


def served_section(ev, train_ms):
    return [
        "### Through perceptd",
        "",
        "`percept train --kind amn` on `oakland_part3_{aj,ak,al,am,an}` "
        f"({train_ms / 1e3:.1f} s end to end including upload and validation), "
        "`percept eval --json` on `{ao,ap}`:",
        "",
        f"overall accuracy **{ev['overall_accuracy']:.3f}**, macro F1 **{ev['macro_f1']:.3f}**; "
        f"`seconds.train` {ev['seconds']['train']:.1f}, `seconds.infer` "
        f"{ev['seconds']['infer']:.2f} for {sum(f['points'] for f in ev['files'])} points, "
        f"`reduction_ratio` {ev['reduction_ratio']:.4f}.",
    ]


def reduction_section(variants):
    rows = []
    for label, report in variants:
        t = report["amn"]["training"]
        rows.append(f"| {label} | {t['input_points']} | {t['network_nodes']} | "
                    f"{report['amn']['reduction_ratio']:.4f} | {report['amn']['seconds']['train']:.1f} | "
                    f"{t['oracle_rounds']} | {report['amn']['overall_accuracy']:.3f} | "
                    f"{report['amn']['macro_f1']:.3f} |")
    return [
        "### Training-set reduction (section 2.2)",
        "",
        "The same split (train aj..an, score ao+ap), amn defaults except the reduction "
        "(the paper: 36,191 → 3,944 points, ratio 0.109). *pure subtrees* merges every kd-subtree "
        "whose labels agree into its mean point (max_merge = 0 is the paper's parameter-free "
        "variant, 256 the default cap); *depth* cuts the tree at d_max = 14; *none* learns on "
        "every labeled point.",
        "",
        "| reduction | labeled points | network nodes | ratio | train s | oracle rounds | overall | macro F1 |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
    ]


def speed_section(bench):
    learn = [(n, r) for n, r in bench.items() if n.startswith("BM_AmnLearn")]
    label = bench.get("BM_AmnLabel")
    infer = [(n, r) for n, r in bench.items() if n.startswith("BM_AmnInference")]
    peer = bench.get("BM_PeerFacadeVsRest")
    out = ["### Speed", "", "`tests/bench/amn_bench.cc`. Learning on all seven part-3 files:", "",
           "| benchmark | labeled points | nodes | ratio | oracle rounds | s | CPU s |",
           "|---|---|---|---|---|---|---|"]
    for name, r in learn:
        out.append(f"| `{name}` | {r['input_points']:.0f} | {r['network_nodes']:.0f} | "
                   f"{r['reduction_ratio']:.4f} | {r['oracle_rounds']:.0f} | {r['real_time']:.1f} | "
                   f"{r['process_cpu_ms'] / 1e3:.1f} |")
    out += ["", "Labeling (features + inference) and inference alone (graph, node classifier, "
            "cuts) on precomputed features:", "",
            "| benchmark | points | ms | points/s |", "|---|---|---|---|"]
    for name, r in ([("BM_AmnLabel", label)] if label else []) + infer:
        out.append(f"| `{name}` | {r['points']:.0f} | {r['real_time']:.0f} | "
                   f"{r['items_per_second'] / 1e3:.0f} k |")
    if peer:
        out += ["", "Peer on the two-class subproblem facade vs rest (same networks, "
                "`BM_PeerFacadeVsRest`): core/learn's max-margin learner against dlib's "
                "`structural_graph_labeling_trainer`:", "",
                "| learner | accuracy | facade F1 | training s |", "|---|---|---|---|",
                f"| percept (core/learn) | {peer['percept_accuracy']:.3f} | "
                f"{peer['percept_facade_f1']:.3f} | {peer['percept_seconds']:.2f} |",
                f"| dlib | {peer['dlib_accuracy']:.3f} | {peer['dlib_facade_f1']:.3f} | "
                f"{peer['dlib_seconds']:.2f} |", "",
                f"dlib / percept training time: **{peer['time_ratio_dlib_over_percept']:.1f}x**."]
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cross-validate")
    ap.add_argument("--eval")
    ap.add_argument("--train-ms", type=float)
    ap.add_argument("--reduction", nargs="+", help="LABEL=FILE of percept_amn_eval runs")
    ap.add_argument("--bench")
    ap.add_argument("--load", default="?")
    a = ap.parse_args()
    variants = [(item.split("=", 1)[0], json.load(open(item.split("=", 1)[1])))
                for item in a.reduction]
    out = ["## AMN labeling (issue 4)", "", provenance("docs/benchmarks/amn.sh", a.load), "",
           *accuracy_section(json.load(open(a.cross_validate))), "",
           *served_section(json.load(open(a.eval)), a.train_ms), "",
           *reduction_section(variants), "",
           *speed_section(runs(a.bench))]
    print("\n".join(out))


if __name__ == "__main__":
    main()

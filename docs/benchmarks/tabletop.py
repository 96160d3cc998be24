"""The tabletop section: docs/benchmarks/tabletop.sh's runs -> markdown."""
import argparse
import json

from common import provenance, runs

PAPER = {"full model": (163, 0.54, 0.69), "no relations between components": (143, 0.48, None),
         "no 2D data": (151, 0.50, None), "no 3D data": (62, 0.21, None),
         "decision tree": (148, 0.49, None)}


def table_one(rows):
    out = ["| model | correct | number | overall | objects (classes 1-6) | paper overall |",
           "|---|---|---|---|---|---|"]
    for r in rows:
        n = sum(r["per_class"][c]["support"] for c in r["class_names"])
        correct = sum(r["confusion"][k][k] for k in range(len(r["class_names"])))
        paper = PAPER.get(r["name"], (None, None, None))
        out.append(f"| {r['name']} | {correct} | {n} | {r['overall_accuracy']:.3f} | "
                   f"{r['objects_accuracy']:.3f} | {paper[1]:.2f} |")
    return out


def per_class(r):
    out = ["| class | correct | number | ratio |", "|---|---|---|---|"]
    for k, name in enumerate(r["class_names"]):
        n = r["per_class"][name]["support"]
        out.append(f"| {k + 1} - {name} | {r['confusion'][k][k]} | {n} | "
                   f"{r['confusion'][k][k] / n if n else 0:.2f} |")
    return out


def confusion(r):
    names = r["class_names"]
    out = ["| ground truth \\ categorization | " + " | ".join(names) + " |",
           "|---" * (len(names) + 1) + "|"]
    for name, row in zip(names, r["confusion"]):
        out.append(f"| {name} | " + " | ".join(str(v) for v in row) + " |")
    return out


def segmentation(seg):
    out = ["| category | objects | found (IoU >= 0.5) | merged | partial | missed | scored points |",
           "|---|---|---|---|---|---|---|"]
    for name, o in seg.items():
        out.append(f"| {name} | {o['objects']} | {o['found']} | {o['merged']} | {o['partial']} | "
                   f"{o['missed']} | {o['mean_points']} |")
    return out


def main():
    p = argparse.ArgumentParser()
    for flag in ("--eval", "--bench", "--rpc", "--train-ms", "--load"):
        p.add_argument(flag, required=True)
    a = p.parse_args()
    ev = json.load(open(a.eval))
    rpc = json.load(open(a.rpc))
    bench = runs(a.bench)
    full = ev["rows"][0]
    lines = ["## Tabletop (BLN)", "", provenance("docs/benchmarks/tabletop.sh", a.load), ""]
    lines += ["### Table I on simulated composite-sensor table settings", "",
              f"`tests/bench/tabletop_eval.cc`: {ev['train_scenes']} training scenes (core/sim "
              f"`tabletop`, TOF with amplitude and confidence, registered colour and thermal "
              f"cameras; seeds 1-{ev['train_scenes']}, 8 objects) give {ev['train_objects']} "
              f"object candidates; {ev['test_scenes']} cluttered test scenes (seeds from 100001, "
              f"12 objects, touching probability 0.4) give {ev['test_objects']}. A candidate's "
              "truth is the category of the instance it overlaps with IoU >= 0.5, else "
              "ambiguous; points the simulator marks as off their surface (flying pixels, "
              "glass returns displaced below the table, specular strays) count on neither "
              "side of the IoU. All rows share one feature extraction; *no 3D data* keeps the 2D "
              "and thermal fragments only; the decision tree is cv::ml::DTrees on the same "
              "features. Paper column: Table I of the bln paper (its own scenes).", ""]
    lines += table_one(ev["rows"]) + [""]
    if ev.get("test_segmentation"):
        lines += ["How the test scenes' objects were segmented (the candidates of the rows "
                  "above): found = a candidate with IoU >= 0.5; merged = one candidate holds "
                  "most of its points with other objects; partial = its largest share in any "
                  "candidate is under half; missed = in no candidate; scored points = mean "
                  "per object. Glass passes most of the TOF light and returns the rest "
                  "weakly or displaced below the table, with low confidence; glasses, glass "
                  "bottles and silverware (low-confidence metal, within the table plane's "
                  "noise) are found as low-confidence regions of the TOF image and by "
                  "range-compensated amplitude region growing. A glass keeps few scored "
                  "points (its surface returns), so touching neighbours easily break the "
                  "IoU:", ""]
        lines += segmentation(ev["test_segmentation"]) + [""]
    lines += ["Full model per class (Table I, top) and its confusion matrix (Table II):", ""]
    lines += per_class(full) + [""] + confusion(full) + [""]
    s = ev["seconds"]
    lines += [f"Training on the simulated set: features {s['train_features']:.1f} s + EM "
              f"discretization and counting {s['train_bln']:.1f} s = {s['train_total']:.1f} s "
              f"(the paper: about 10 minutes). Features per test scene: "
              f"{s['test_features_per_scene'] * 1000:.0f} ms.", ""]
    if ev.get("mosd"):
        m = ev["mosd"]
        so, sp = m["segmentation"]["objects"], m["segmentation"]["parts"]
        bc = m["boxes_vs_cylinders"]
        lines += ["### Real data: mOSD (Kinect, geometry and colour only)", "",
                  "| measurement | result |", "|---|---|",
                  f"| segmentation, objects (parts merged), IoU >= 0.5 | precision "
                  f"{so['precision']:.3f}, recall {so['recall']:.3f} ({so['matched']} of "
                  f"{so['objects']} objects, {so['candidates']} candidates) |",
                  f"| segmentation, separately labeled parts | precision {sp['precision']:.3f}, "
                  f"recall {sp['recall']:.3f} |",
                  f"| boxes (learn0-8) vs cylinders (learn33-40), train even / test odd files | "
                  f"{bc['correct']} of {bc['scored']} = {bc['accuracy']:.3f} |",
                  f"| segmentation per scene (640 x 480) | "
                  f"{m['segmentation']['seconds_per_scene'] * 1000:.0f} ms |", ""]
    lines += ["### End to end through perceptd", "",
              f"`percept train --kind bln` on 20 simulated `cloud.pcd` captures (no images: the "
              f"cloud's rgb and temperature fields) took {int(a.train_ms) / 1000:.1f} s; "
              f"`percept eval tabletop` on 5 cluttered captures: overall "
              f"{rpc['overall_accuracy']:.3f}, objects {rpc['objects_accuracy']:.3f} "
              f"({rpc['objects']['correct']} of {rpc['objects']['number']}).", ""]
    lines += ["### Benchmarks", "", "| benchmark | wall | CPU |", "|---|---|---|"]
    for name, r in bench.items():
        unit = r.get("time_unit", "ns")
        lines.append(f"| {name} | {r['real_time']:.1f} {unit} | {r['cpu_time']:.1f} {unit} |")
    print("\n".join(lines))


if __name__ == "__main__":
    main()

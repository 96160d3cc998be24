"""The completion section: docs/benchmarks/completion.sh's run -> markdown."""
import argparse
import json

from common import provenance


def labeling(lab):
    out = ["| class | precision | recall | F1 | points |", "|---|---|---|---|---|"]
    for name, c in lab["per_class"].items():
        if c["support"] == 0:
            continue
        out.append(f"| {name} | {c['precision']:.3f} | {c['recall']:.3f} | {c['f1']:.3f} | "
                   f"{c['support']} |")
    return out


def windows(ws):
    out = ["| seed | kind | occluded | completeness: seen / completed / interpolated | "
           "accuracy: completed / interpolated | Chamfer (m): seen / completed / interpolated |",
           "|---|---|---|---|---|---|"]
    for w in ws:
        out.append(f"| {w['seed']} | {w['kind']} | {w['occlusion']:.2f} | "
                   f"{w['completeness_observed']:.2f} / {w['completeness']:.2f} / "
                   f"{w['completeness_interpolated']:.2f} | {w['accuracy']:.2f} / "
                   f"{w['accuracy_interpolated']:.2f} | {w['chamfer_observed']:.3f} / "
                   f"{w['chamfer_completed']:.3f} / {w['chamfer_interpolated']:.3f} |")
    return out


def stages(scenes):
    names = sorted({k for s in scenes for k in s["stages"]})
    out = ["| seed | points | label (s) | complete (s) | " + " | ".join(names) + " |",
           "|---" * (4 + len(names)) + "|"]
    for s in scenes:
        out.append(f"| {s['seed']} | {s['points']} | {s['label_seconds']:.2f} | "
                   f"{s['complete_seconds']:.2f} | " +
                   " | ".join(f"{s['stages'].get(n, 0):.2f}" for n in names) + " |")
    return out


def sweep(paths):
    out = ["| subclass_threshold | adjusted Rand index | windows | completeness | accuracy |",
           "|---|---|---|---|---|"]
    rows = []
    for path in paths:
        d = json.load(open(path))
        t = path.rsplit("_", 1)[1][:-len(".json")]
        rows.append((float(t), d))
    for t, d in sorted(rows, key=lambda r: r[0]):
        out.append(f"| {t:g} | {d['subclass_adjusted_rand']:.3f} | {d['windows_matched']} | "
                   f"{d['mean_completeness']:.3f} | {d['mean_accuracy']:.3f} |")
    return out


def bench(path, load):
    b = json.load(open(path))["benchmarks"][0]
    stages = ["label_s", "entities_s", "subclasses_s", "matching_s", "meshes_s"]
    out = [f"`percept_bench_completion` (BM_LabelAndComplete, {b['iterations']} iterations, "
           f"load average {load} when it started, {b['load_1min']:.1f} when it ended): label + "
           f"complete one simulated facade of **{int(b['points'])} points** (70 m wide, four "
           "floors, five trees; the amn trained on two other seeds).", "",
           "| wall (s) | process CPU (s) | " + " | ".join(s[:-2] + " (s)" for s in stages) + " |",
           "|---" * (2 + len(stages)) + "|",
           f"| {b['real_time'] / 1e3:.2f} | {b['process_cpu_ms'] / 1e3:.2f} | " +
           " | ".join(f"{b[s]:.2f}" for s in stages) + " |", "",
           "Stage times are wall seconds inside the iteration; the labeling runs on both cores, "
           "so on this shared machine its wall time depends on the load. Target: under 3 s."]
    return out


def oakland(path):
    r = json.load(open(path))
    per_class = {}
    for p in r["prototypes"]:
        per_class.setdefault(p["class"], []).append(p["entities"])
    text = "; ".join(f"{c}: {sum(v)} entities in {len(v)} sub-classes"
                     for c, v in per_class.items())
    return [f"Smoke test on the real Oakland scan `{r['file']}` ({r['points']} points, its own "
            f"labels, classes {r['classes']}; `percept_completion_oakland`): {text}; "
            f"{r['seconds']:.2f} s. Top: the scan as labeled; bottom: the completed scene (kept "
            "points and every entity's placed prototype mesh, sampled).", "",
            "![Oakland completion smoke test](images/completion_oakland.png)"]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--eval", required=True)
    p.add_argument("--load", required=True)
    p.add_argument("--dev", nargs="*", default=[])
    p.add_argument("--bench")
    p.add_argument("--bench-load", default="?")
    p.add_argument("--oakland")
    a = p.parse_args()
    ev = json.load(open(a.eval))
    lines = ["## Occlusion completion (amn paper, section 3)", "",
             provenance("docs/benchmarks/completion.sh", a.load), "",
             "`tests/bench/completion_eval.cc`: core/sim facades with occluding trees scanned by "
             "the tilting laser (LMS200 class, 0.25 degree steps, about 5 cm point spacing on "
             f"the walls). An amn (adaptive reduction, ratio {ev['reduction_ratio']:.3f}) is "
             f"trained on seeds {ev['train_seeds']} in {ev['seconds']['train']:.1f} s and labels "
             f"seeds {ev['test_seeds']}; the windows are completed from those labels. Ground "
             "truth per window: its points in a second scan of the scene without the trees and "
             "its true surfaces (the scene's meshes).", "",
             f"Labeling, wall / window / gutter accuracy: "
             f"**{ev['wall_window_gutter_accuracy']:.3f}** (the paper: 0.938); all classes:", ""]
    lines += labeling(ev["labeling"]) + [""]
    lines += [f"Windows occluded by 20-60 % ({len(ev['occluded_windows'])}): completeness = share "
              "of the unoccluded scan's returns from the window's surfaces within 3 cm of the "
              "result (its mixed pixels - ranges blended across a depth edge, in the air inside "
              f"the niche, {ev.get('mean_mixed_pixel_share', 0) * 100:.0f} % of a window's "
              "returns - are no surface and are left out; against all returns: completed "
              f"{ev.get('mean_completeness_all_returns', 0):.3f}), accuracy = "
              "share of the result within 3 cm of the true surface; *completed* is the placed "
              "prototype mesh, *interpolated* the baseline (hole filling by linear interpolation "
              f"of the window's entity on {ev['baseline_cell'] * 100:.0f} cm cells, "
              "core/completion/hole_filling.h), *seen* the occluded scan itself.", ""]
    lines += windows(ev["occluded_windows"]) + [""]
    ws = ev["occluded_windows"]

    def mean(key):
        return sum(w[key] for w in ws) / len(ws) if ws else 0.0

    lines += [f"Means: completeness seen {ev['mean_completeness_observed']:.3f}, completed "
              f"{ev['mean_completeness']:.3f}, interpolated "
              f"{ev['mean_completeness_interpolated']:.3f}; accuracy completed "
              f"{ev['mean_accuracy']:.3f}, interpolated {ev['mean_accuracy_interpolated']:.3f} "
              "(targets 0.95). Sub-classes against the true window kinds: adjusted Rand index "
              f"{ev['subclass_adjusted_rand']:.3f} over {ev['windows_matched']} matched windows "
              "(target 0.9; sub-classes are found per scene, so the true kinds are keyed per "
              "scene as well). Mean Chamfer distance (m): seen "
              f"{mean('chamfer_observed'):.3f}, completed {mean('chamfer_completed'):.3f}, "
              f"interpolated {mean('chamfer_interpolated'):.3f}. Diagnostic, the same "
              "sub-classes and meshing with the true entity poses: completeness "
              f"{ev.get('mean_completeness_true_pose', 0):.3f}, accuracy "
              f"{ev.get('mean_accuracy_true_pose', 0):.3f}.", ""]
    if a.dev:
        lines += ["Sub-class threshold on the development seeds 1-6 (amn trained on 1-3; the test "
                  "seeds 101-106 are not used to choose it; the default is 0.25). The features "
                  "(core/completion/shape.h) are logarithms of the in-plane sizes and the edge "
                  "ratio, so the threshold is relative: 0.25 joins entities whose sizes differ "
                  "by up to about 28 %, for windows and buildings alike. The amn's training, and "
                  "so every figure here, is the same for any thread count.", ""]
        lines += sweep(a.dev) + [""]
    lines += ["Time per test scene (labeling = amn features + inference; completion stages):", ""]
    lines += stages(ev["scenes"])
    if a.bench:
        lines += [""] + bench(a.bench, a.bench_load)
    if a.oakland:
        lines += [""] + oakland(a.oakland)
    print("\n".join(lines))


if __name__ == "__main__":
    main()

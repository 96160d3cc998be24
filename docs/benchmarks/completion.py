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


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--eval", required=True)
    p.add_argument("--load", required=True)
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
              "of the unoccluded scan's window points within 3 cm of the result, accuracy = "
              "share of the result within 3 cm of the true surface; *completed* is the placed "
              "prototype mesh, *interpolated* the baseline (hole filling by linear interpolation "
              f"of the window's entity on {ev['baseline_cell'] * 100:.0f} cm cells, "
              "core/completion/hole_filling.h), *seen* the occluded scan itself.", ""]
    lines += windows(ev["occluded_windows"]) + [""]
    lines += [f"Means: completeness seen {ev['mean_completeness_observed']:.3f}, completed "
              f"{ev['mean_completeness']:.3f}, interpolated "
              f"{ev['mean_completeness_interpolated']:.3f}; accuracy completed "
              f"{ev['mean_accuracy']:.3f}, interpolated {ev['mean_accuracy_interpolated']:.3f} "
              "(targets 0.95). Sub-classes against the true window kinds: adjusted Rand index "
              f"{ev['subclass_adjusted_rand']:.3f} over {ev['windows_matched']} matched windows "
              "(target 0.9).", ""]
    lines += ["Time per test scene (labeling = amn features + inference; completion stages):", ""]
    lines += stages(ev["scenes"])
    print("\n".join(lines))


if __name__ == "__main__":
    main()

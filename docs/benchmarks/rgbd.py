"""The rgbd section: docs/benchmarks/rgbd.sh's runs -> markdown."""
import argparse
import json

from common import provenance, runs

# Table I of the paper (percent): precision walls, ground, objects; recall; overall.
PAPER = [("Baseline (paper)", 93.3, 97.8, 65.0, 87.7, 91.2, 98.1, 94.9),
         ("MRF strong regul. (paper)", 96.4, 89.5, 46.8, 77.6, 79.5, 41.6, 76.0),
         ("MRF weak regul. (paper)", 94.7, 89.4, 88.1, 82.8, 80.4, 23.5, 77.86),
         ("MRF no regul. (paper)", 94.7, 88.8, 64.8, 81.1, 78.5, 32.1, 76.8)]
CLASSES = ("wall", "ground", "object")


def table(rows, paper=()):
    out = ["| algorithm | P walls | P ground | P objects | R walls | R ground | R objects | overall |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        cells = [100 * r["precision"][c] for c in CLASSES] + [100 * r["recall"][c] for c in CLASSES]
        out.append(f"| {r['name']} | " + " | ".join(f"{v:.1f}" for v in cells) +
                   f" | **{100 * r['overall']:.1f}** |")
    for p in paper:
        out.append(f"| *{p[0]}* | " + " | ".join(f"*{v:.1f}*" for v in p[1:7]) + f" | *{p[7]:.1f}* |")
    return out


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--eval", required=True, nargs="+")
    for flag in ("--bench", "--load"):
        p.add_argument(flag, required=True)
    a = p.parse_args()
    ev = {}
    for path in a.eval:
        ev.update(json.load(open(path)))
    bench = runs(a.bench)
    lines = ["## RGB-D semantic segmentation (rgbd-mrf paper)", "",
             provenance("docs/benchmarks/rgbd.sh", a.load), ""]
    s = ev["sim"]
    lines += [f"### Table I on simulated rooms ({s['frames']} frames, seeds {s['first_seed']}..)", "",
              "Pixel-wise precision (P) and recall (R) in percent and the overall pixel accuracy; "
              "pixels without depth are not scored, `unknown` MRF pixels count as wrong. "
              f"MRF rows: {s['folds']}-fold cross-validation (each fold labeled by a model trained "
              "on the other frames); the geometric baseline needs no training. Furniture counts as "
              "object (the paper's database labels desks and shelves as objects). Rows starting "
              "with + are the paper's default MRF (regularization 0.2) with one improvement of "
              "section V; `MRF, all improvements` has all of them and learned weights; `MRF, all + "
              "baseline cue` adds ours: the geometric baseline's label of each region as one more "
              "unary word (-log P(baseline label | class)); `MRF, all + cue + refinement` moves "
              "the operating point towards object recall: 32 nats off the object cost of every "
              "region the baseline calls object (option object_bias; the smallest of 4, 8, 16, "
              "32, 64 that reached the baseline's object recall on the validation seeds) and "
              "the pixels the baseline calls object inside a ground region more than 2 cm above "
              "the ground, or inside a wall region more than 10 cm off its wall plane, made "
              "object (option refine_from_baseline: superpixels straddling an object's foot or "
              "its outline against a wall). Options were chosen on the validation "
              "seeds 800001.. (`percept eval rgbd --validation`), never on these. The paper's "
              "figures (its own CAROTTE database) in italics.", ""]
    lines += table(s["rows"], PAPER) + [""]
    lines += ["Object recall and overall accuracy to two more digits (the acceptance compares the "
              "improved MRF with the baseline on both): " +
              "; ".join(f"{r['name']} {100 * r['recall']['object']:.2f} / {100 * r['overall']:.2f}"
                        for r in s["rows"] if r["name"].startswith(("Baseline", "MRF, all"))) + ".",
              ""]
    m = ev.get("mosd")
    if m:
        lines += [f"### mOSD ({m['frames']} real Kinect tabletop scenes; table = ground)", "",
                  "No walls in these scenes. Baseline: the ground plane estimated per frame "
                  f"(RANSAC, normal near the camera's up); MRF: {m['folds']}-fold cross-validation "
                  "over the scenes.", ""]
        lines += table(m["rows"]) + [""]
    context = json.load(open(a.bench)).get("context", {})
    bench_load = (f"these benchmarks ran at {context['date'][:16].replace('T', ' ')} UTC with "
                  "load average " + " ".join(f"{x:.2f}" for x in context["load_avg"])
                  if "load_avg" in context else "the load average of this run is in the header")
    lines += ["### Time per 640 x 480 frame", "",
              "One simulated room (seed 700001; Google Benchmark, mean of its iterations; MRF "
              "trained on the 8 rooms 710001..710008). Wall ms is real time, CPU ms the CPU time "
              "of the whole process (all threads: SIFT runs beside FPFH, the outlier removal "
              "beside the normals, SLIC's loops on both cores), so CPU ms can exceed wall ms on "
              "a quiet machine and wall ms inflates on a loaded one; "
              f"{bench_load}. Stage columns (ms, wall) are the methods' own timers. "
              "Targets: MRF < 500 ms, baseline < 300 ms wall on this 2-core machine; rerun alone "
              "with `build/tests/bench/percept_bench_rgbd` (about a minute).", "",
              "| benchmark | wall ms | CPU ms | hole filling | SLIC | features | words | energy | LP inference | LP nodes |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    geometric = []
    for name, r in bench.items():
        ms = r["real_time"] if r["time_unit"] == "ms" else r["real_time"] / 1e6
        cpu = r["cpu_time"] if r["time_unit"] == "ms" else r["cpu_time"] / 1e6
        short = name.replace("/process_time/real_time", "")
        if "voxels_s" in r:
            geometric.append((short, ms, cpu, r))
            continue
        stages = ["holes_s", "slic_s", "features_s", "words_s", "energy_s", "inference_s"]
        cells = [f"{1000 * r[k]:.0f}" if k in r else "" for k in stages]
        cells.append(f"{r['lp_nodes']:.0f}" if "lp_nodes" in r else "")
        lines.append(f"| {short} | {ms:.0f} | {cpu:.0f} | " + " | ".join(cells) + " |")
    if geometric:
        lines += ["", "Geometric baseline stages (ms, wall; `outliers` runs the statistical "
                  "outlier removal and the integral-image normals side by side):", "",
                  "| benchmark | wall ms | CPU ms | voxels | outliers + normals | ground | walls | objects | pixels |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for short, ms, cpu, r in geometric:
            stages = ["voxels_s", "outliers_s", "ground_s", "walls_s", "objects_s", "pixels_s"]
            cells = [f"{1000 * r[k]:.0f}" if k in r else "" for k in stages]
            lines.append(f"| {short} | {ms:.0f} | {cpu:.0f} | " + " | ".join(cells) + " |")
    lines += ["", "### Pictures", "",
              "Colour, geometric baseline, MRF (wall blue, ground green, object red, unknown grey, "
              "no depth black). Real frames without labels; the MRF of these is trained on "
              "simulated rooms.", ""]
    for name in ("NYU", "SUN", "TUM", "OpenCV", "office1", "five_people",
                 "region_growing_rgb_tutorial", "mosd"):
        lines.append(f"![{name}](images/rgbd_{name}.png)")
    print("\n".join(lines))


if __name__ == "__main__":
    main()

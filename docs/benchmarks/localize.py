"""The localize section: docs/benchmarks/localize.sh's runs -> markdown."""
import argparse
import json
import statistics

from common import provenance

PAPER = {"chair": (15, "0.767 (0.867 / 0.767)", "12 (47 / 33)", "1.9 s"),
         "kurt": (19, "0.912 (0.912 / 0.947)", "0 (5 / 7)", "1.7 s"),
         "volksbot": (13, "0.844 (0.844 / 0.851)", "5 (42 / 23)", "2.3 s"),
         "person": (8, "0.961 (0.963 / 0.961)", "1 (13 / 17)", "1.6 s")}


def table_one(e):
    t = e["timing_ms"]
    out = [f"Table I: {e['test_images']} test images rendered from {e['test_scans']} simulated scans "
           f"(training: {e['train_scans']} other scans). Detection rate = hits / valid truth boxes. "
           + settings(e),
           "",
           "| object | stages (refl. / depth) | truth boxes | detection rate (refl. / depth) | "
           "false alarms (refl. / depth) | paper: stages, rate, false alarms, time |",
           "|---|---|---|---|---|---|"]
    for r in e["table"]:
        p = PAPER.get(r["class"], ("", "", "", ""))
        out.append(f"| {r['class']} | {r['stages_reflectance']} / {r['stages_depth']} | {r['truth']} | "
                   f"{r['detection_rate']:.3f} ({r['detection_rate_reflectance']:.3f} / "
                   f"{r['detection_rate_depth']:.3f}) | {r['false_alarms']} "
                   f"({r['false_alarms_reflectance']} / {r['false_alarms_depth']}) | "
                   f"{p[0]}, {p[1]}, {p[2]}, {p[3]} |")
    out += ["", f"Time per scan (render, detect all four classes in four views, ray cast, match, "
            f"evaluate): median {t['median_total']:.0f} ms, max {t['max_total']:.0f} ms; mean per "
            f"stage: render {t['render']:.1f}, detect {t['detect']:.1f}, ray cast {t['raycast']:.1f}, "
            f"match {t['match']:.1f}, evaluate {t['evaluate']:.1f} ms."]
    return out


def settings(e):
    joint = ("per window, paired with a similar window of the other cascade" if e.get("joint_similar")
             else "per window") if e.get("joint_per_window") else "serial (detections of both overlap)"
    search = "every position of every scale" if e.get("dense") else "cv::CascadeClassifier's positions"
    return (f"Detection settings: {e['grouping']} grouping, min_neighbors {e['min_neighbors']}, "
            f"joint cascade {joint}, {search}.")


def training(e):
    out = [f"Training: {e['train_seconds']:.0f} s for all eight cascades (two threads).", "",
           "| cascade | positives | stages | trees per stage | seconds per stage | total s | stop |",
           "|---|---|---|---|---|---|---|"]
    for c in e["training"]:
        trees = " ".join(str(s["trees"]) for s in c["stages"])
        secs = " ".join(f"{s['seconds']:.0f}" for s in c["stages"])
        out.append(f"| {c['cascade']} | {c['positives']} | {len(c['stages'])} | {trees} | {secs} | "
                   f"{c['seconds']:.0f} | {c['stop']} |")
    return out


def poses(e):
    out = ["| class | localized joint detections | matched to an object | within 2 cm and 2 deg | "
           "median translation error (cm) | median rotation error (deg) | median D (cm) correct / wrong |",
           "|---|---|---|---|---|---|---|"]
    for name in ["chair", "kurt", "volksbot", "person"]:
        rows = [p for p in e["poses"] if p["class"] == name]
        m = [p for p in rows if p["matched"]]
        ok = [p for p in m if p["translation_error"] <= 0.02 and p["rotation_error_symmetric_deg"] <= 2]
        wrong = [p for p in rows if p not in ok]
        med = lambda xs: f"{statistics.median(xs):.1f}" if xs else "-"
        out.append(f"| {name} | {len(rows)} | {len(m)} | {len(ok)} | "
                   f"{med([100 * p['translation_error'] for p in m])} | "
                   f"{med([p['rotation_error_symmetric_deg'] for p in m])} | "
                   f"{med([100 * p['d'] for p in ok])} / {med([100 * p['d'] for p in wrong])} |")
    tb = e.get("truth_box_poses", [])
    if tb:
        ok = [p for p in tb if p["translation_error"] <= 0.02 and p["rotation_error_symmetric_deg"] <= 2]
        out += ["", f"From the truth boxes instead of detections: {len(ok)} of {len(tb)} poses within "
                "2 cm and 2 deg (person: rotation modulo the half turn its simulated body is symmetric under)."]
    return out


def versus(e):
    out = ["| cascade (depth) | images | identical detections | ours ms/image | cv::CascadeClassifier ms/image |",
           "|---|---|---|---|---|"]
    for v in e.get("detector_vs_opencv", []):
        out.append(f"| {v['cascade']} | {v['images']} | {v['identical_images']} | "
                   f"{v['ours_ms_per_image']:.2f} | {v['opencv_ms_per_image']:.2f} |")
    return out


def real(r):
    i, d = r["icp"], r.get("d", {})
    return [f"3DTK scan001.3d onto scan000.3d ({r['scan001_points']} / {r['scan000_points']} points, "
            f"{r['voxel_m'] * 100:.0f} cm voxels), initial pose from the .pose files "
            f"(core/cloud's 3DTK reader, angles in degrees): converged {i['converged']} after {i['iterations']} iterations, "
            f"{i['seconds']:.1f} s; correction {i['correction_translation_m'] * 100:.1f} cm / "
            f"{i['correction_rotation_deg']:.2f} deg; {i['fitness'] * 100:.0f} % of the points paired "
            f"within {i.get('final_limit_m', 0) * 100:.0f} cm, rms {i['rms_m'] * 100:.1f} cm. D over the overlap (250 neural-gas samples "
            f"each): {d.get('before_m', 0) * 100:.0f} cm before, {d.get('after_m', 0) * 100:.0f} cm after."]


def server(s, seconds, sim_scans):
    out = [f"A `cascade` model trained by perceptd from {sim_scans} scans it simulated (`percept train "
           f"--kind cascade --param sim_scans={sim_scans} --param stages=18 --param features_per_stage=3000`, "
           f"{float(seconds):.0f} s including the job's overhead), scored by `percept eval localize` on "
           f"{s['scans']} captures of the test seeds ({s['images']} images; every view's detection counts).",
           "",
           "| object | stages (refl. / depth) | truth boxes | detection rate (refl. / depth) | "
           "false alarms (refl. / depth) | localized, within 2 cm and 2 deg |",
           "|---|---|---|---|---|---|"]
    for r in s["table"]:
        out.append(f"| {r['class']} | {r['stages_reflectance']} / {r['stages_depth']} | {r['truth']} | "
                   f"{r['detection_rate']:.3f} ({r['detection_rate_reflectance']:.3f} / "
                   f"{r['detection_rate_depth']:.3f}) | {r['false_alarms']} "
                   f"({r['false_alarms_reflectance']} / {r['false_alarms_depth']}) | "
                   f"{r['within_2cm_2deg']} of {r['localized_matched']} |")
    dist = lambda d: (f"{d['n']}, median {100 * d['median']:.1f} cm (p10 {100 * d['p10']:.1f}, "
                      f"p90 {100 * d['p90']:.1f})") if d["n"] else "none"
    t = s["seconds_per_scan"]
    out += ["", f"D of correct matches (within 2 cm and 2 deg): {dist(s['d_correct'])}; of the others: "
            f"{dist(s['d_wrong'])}; P(D of a correct match < D of a wrong one) = {s['d_separation_auc']:.3f}. "
            f"Time per scan in the server: median {1000 * t['median']:.0f} ms, max {1000 * t['max']:.0f} ms."]
    return out


def gas(g):
    times = {b["name"].split("/")[1]: b["real_time"] for b in g["benchmarks"]}
    return ["Neural gas alone (BM_NeuralGas, the paper's parameters: 250 samples, t_max 10000; two runs "
            "per localized detection, one for the data, one for the model's visible side): "
            + ", ".join("%.1f ms for %s points" % (t, n) for n, t in times.items()) + ", one thread."]


def main():
    a = argparse.ArgumentParser()
    a.add_argument("--eval")
    a.add_argument("--real")
    a.add_argument("--load")
    a.add_argument("--recall", help="the same cascades with the detection settings for recall")
    a.add_argument("--server")
    a.add_argument("--gas", help="percept_bench_localize's BM_NeuralGas, JSON")
    a.add_argument("--server-train-seconds", default="0")
    a.add_argument("--server-sim-scans", default="0")
    args = a.parse_args()
    e = json.load(open(args.eval))
    lines = ["## Object localization in laser scans (cascade paper)", "",
             provenance("docs/benchmarks/localize.sh", args.load), ""]
    lines += table_one(e) + [""] + training(e) + ["", "### Poses and match quality", ""] + poses(e)
    if args.gas:
        lines += [""] + gas(json.load(open(args.gas)))
    if args.recall:
        r = json.load(open(args.recall))
        r["train_scans"] = e["train_scans"]  # The recall run loads the cascades trained above.
        lines += ["", "### The same cascades, detection settings for recall", "",
                  "Windows at every position of every scale and the joint cascade per window "
                  "(a window of one cascade counts when the other accepts a similar window), "
                  "windows grouped by modes (from the window with the largest summed area of similar windows "
                  "down, each takes its similar windows not yet taken; no chains of overlaps) and kept "
                  "above more windows: more objects found, "
                  "at several times the detection work. Chosen on the validation scans 2001-2060.", ""]
        lines += table_one(r) + [""] + poses(r)
    lines += ["", "### Our detector and cv::CascadeClassifier on the same cascades", ""] + versus(e)
    lines += ["", "### Real data", ""] + real(json.load(open(args.real)))
    if args.server:
        lines += ["", "### Through perceptd", ""] + server(json.load(open(args.server)),
                                                         args.server_train_seconds, args.server_sim_scans)
    print("\n".join(lines))


if __name__ == "__main__":
    main()

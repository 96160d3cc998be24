"""Formats percept_kitchen_eval's JSON as the kitchen section of BENCHMARKS.md."""
import argparse
import json


def table(name, t, labels):
    rows = [f"| {name} | precision | recall | F1 | items |", "|---|---|---|---|---|"]
    for label in labels:
        c = t["per_class"].get(label)
        if c:
            rows.append(f"| {label} | {c['precision']:.2f} | {c['recall']:.2f} | {c['f1']:.2f} | {c['support']} |")
    rows.append(f"| macro | {t['macro_precision']:.2f} | {t['macro_recall']:.2f} | {t['macro_f1_mean']:.2f} | |")
    rows.append(f"| **item accuracy** | **{t['item_accuracy']:.3f}** | | | {t['items']} |")
    return "\n".join(rows)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--eval", required=True)
    p.add_argument("--load", required=True)
    a = p.parse_args()
    j = json.load(open(a.eval))
    t, tr = j["test"], j["training"]
    print("## kitchen: semantic 3D object maps (kitchen CRF paper)\n")
    print(f"Load average (1, 5, 15 min) before / after: {a.load}; 2 cores shared.\n")
    print(f"Simulated kitchens (core/sim kitchen family, {tr['scans']} training seeds 1.., "
          f"{t['scans']} test seeds 1001..; about 1.1 M points each from several registered "
          f"laser scans, core/kitchen/sim_kitchens.h). Items are grown regions, truth the "
          f"majority class of their points (core/kitchen/evaluation.h; the same numbers print "
          f"with `percept eval kitchen`). Training: {tr['regions']} regions, "
          f"{tr['seconds']:.1f} s (simulation included).\n")
    print("Table IV (paper: item accuracy 0.97 / 0.98 / 0.91):\n")
    print(table("horizontal", t["horizontal"], ["floor", "table", "ceiling"]) + "\n")
    print(table("vertical", t["vertical"], ["wall", "furniture"]) + "\n")
    print(table("furniture", t["furniture"], ["cupboard", "drawer", "appliance", "side"]) + "\n")
    f, h = t["fixtures"], t["hinges"]
    print(f"Fixtures (match within 5 cm): precision {f['precision']:.2f}, recall {f['recall']:.2f} "
          f"({f['found']} found, {f['truth']} visible); handles {f['handle_precision']:.2f} / "
          f"{f['handle_recall']:.2f}, knobs {f['knob_precision']:.2f} / {f['knob_recall']:.2f}.\n")
    print(f"Hinges: {h['scored']} of {h['doors']} visible doors got a door region with a hinge; "
          f"of all visible doors side right {h['side_right']:.2f}, axis within 3 cm "
          f"{h['axis_within_3cm']:.2f} (a door without a hinge counts as wrong); of those with a "
          f"hinge {h['side_right_of_scored']:.2f} / {h['axis_within_3cm_of_scored']:.2f} "
          f"(mean axis error {100 * h['mean_axis_error_m']:.1f} cm). The face rectangle comes "
          f"from four oriented lines on the edge evidence (section V-A).\n")
    print(f"Whole map per test kitchen: {t['mean_map_seconds']:.2f} s (mean).\n")
    s = j.get("speed")
    if s:
        print(f"Planar decomposition of one {s['points']}-point kitchen scan, side by side: multi-LoD "
              f"(octree, localized sampling, PCL RMSAC) {s['multi_lod_seconds']:.2f} s, "
              f"{s['multi_lod_planes']} planes; plain PCL RANSAC on all points "
              f"{s['ransac_seconds']:.2f} s, {s['ransac_planes']} planes; **{s['speedup']:.1f}x**. "
              f"Planes with >= 5000 points: {s['lod_planes_in_ransac']['matched']} of "
              f"{s['lod_planes_in_ransac']['compared']} multi-LoD planes are RANSAC planes, "
              f"{s['ransac_planes_in_lod']['matched']} of {s['ransac_planes_in_lod']['compared']} "
              f"RANSAC planes multi-LoD ones (5 degrees, 3 cm). Whole map of that scan: "
              f"{s['map_seconds']:.2f} s ({', '.join(f'{k} {v:.2f} s' for k, v in s['map_stages'].items())}).\n")
    for r in j.get("real", []):
        name = r["file"].split("/")[-1]
        if "error" in r:
            print(f"- {name}: error {r['error']}")
            continue
        lh = r.get("largest_horizontal")
        lhs = f"largest horizontal region: {lh['label'] or 'unlabeled'} ({lh['points']} points)" if lh else "no horizontal region"
        print(f"- {name} ({r['points']} points, spacing {100 * r['spacing_m']:.1f} cm, "
              f"{r['seconds']:.2f} s): world frame {r['world_frame']}; regions {r['regions']}, "
              f"points {r['region_points']}; {lhs}"
              + (f"; warnings: {'; '.join(r['warnings'])}" if r["warnings"] else ""))
    print("\nReal scans are put in the world frame by core/kitchen/world_frame.h (assumption: "
          "the sensor stands above the largest set of parallel planes - floor, table - unless "
          "the scan is already about Z up); scans with a point spacing above 1 cm get scaled "
          "plane and leaf thresholds and no gap stoppers (MapOptions::sparse_spacing).\n")
    print("![kitchen map](images/kitchen_map.png)\n![kitchen truth](images/kitchen_truth.png)\n"
          "![tabletop scan](images/kitchen_real_table.png)\n"
          "![room scan 1](images/kitchen_real_room_scan1.png)\n"
          "![room scan 2](images/kitchen_real_room_scan2.png)\n")


if __name__ == "__main__":
    main()

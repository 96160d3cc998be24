"""The sim section: docs/benchmarks/sim.sh's runs -> markdown."""
import argparse
import json

from common import medians, provenance, runs


def throughput(bench):
    rows = ["| benchmark | rays | wall ms (median of 5) | process CPU ms | rays/s wall | "
            "rays/s at process CPU / cores used |", "|---|---|---|---|---|---|"]
    for name, r in bench.items():
        if "items_per_second" not in r:
            continue
        rays = r["items_per_second"] * r["real_time"] / 1e3
        cpu = r["process_cpu_ms"]
        cores = 1 if name == "BM_CastRays/1" else 2
        rows.append(f"| `{name}` | {rays / 1e3:.0f} k | {r['real_time']:.1f} | {cpu:.1f} | "
                    f"{r['items_per_second'] / 1e6:.1f} M | {rays / (cpu / cores / 1e3) / 1e6:.1f} M |")
    return rows


def builds(bench):
    rows = ["| scene family | triangles | build + BVH ms (median of 5) |", "|---|---|---|"]
    for name, r in bench.items():
        if name.startswith("BM_BuildScene/"):
            rows.append(f"| {name.split('/')[1]} | {r['triangles']:.0f} | {r['real_time']:.1f} |")
    return rows


def noise(stats):
    rows = ["| sensor, target | measured sigma | documented model | ratio |", "|---|---|---|---|"]
    laser = stats["BM_NoiseLaser"]
    rows.append(f"| laser, wall at 5 m | {laser['sigma_mm']:.2f} mm | range_sigma "
                f"{laser['option_sigma_mm']:.1f} mm | {laser['sigma_mm'] / laser['option_sigma_mm']:.3f} |")
    for (d, rho) in [(10, 80), (20, 50), (30, 20)]:
        r = stats[f"BM_NoiseTof/{d}/{rho}"]
        rows.append(f"| tof, wall at {d / 10:.0f} m, reflectance {rho / 100:.1f} | "
                    f"{r['sigma_mm']:.2f} mm | sigma_reference x reference_amplitude / amplitude | "
                    f"{r['sigma_over_model']:.3f} |")
    for (z, q) in [(10, 0), (20, 0), (35, 0), (20, 8), (35, 8)]:
        r = stats[f"BM_NoiseKinect/{z}/{q}"]
        what = "quantized to 1/8 px" if q else "no quantization"
        rows.append(f"| kinect, wall at {z / 10:.1f} m, {what} | {r['sigma_mm']:.2f} mm | "
                    f"1.425e-3 z^2 = {r['model_sigma_mm']:.2f} mm | "
                    f"{r['sigma_mm'] / r['model_sigma_mm']:.3f} |")
    return rows


ARTIFACTS = {1: "mixed / flying pixel", 2: "glass, displaced", 3: "glass surface",
             4: "specular stray", 5: "shadow hole", 6: "glass hole", 7: "dark hole",
             8: "specular hole"}


def artefacts(stats):
    rows = ["| family, sensor | valid points | " + " | ".join(ARTIFACTS.values()) + " |",
            "|---" * (len(ARTIFACTS) + 2) + "|"]
    for name, r in stats.items():
        if not name.startswith("BM_Artefacts/"):
            continue
        cells = [f"{100 * r.get(f'artifact_{k}_share', 0):.2f} %" for k in ARTIFACTS]
        rows.append(f"| {name.split('/')[1].replace('_', ', ')} | {100 * r['valid_share']:.1f} % | "
                    + " | ".join(cells) + " |")
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench")
    ap.add_argument("--stats")
    ap.add_argument("--load", default="?")
    ap.add_argument("--captures", nargs="*", default=[])
    a = ap.parse_args()
    bench, stats = medians(a.bench), runs(a.stats)
    scan = bench["BM_LaserScan1M/facade"]
    out = [
        "## Virtual sensors and scenes (issue 3)",
        "",
        provenance("docs/benchmarks/sim.sh", a.load),
        "",
        "Throughput (`tests/bench/sim_bench.cc`, both cores). `BM_CastRays` is bare Embree "
        "(`RayCaster::CastAll`, 1 M coherent rays over the facade, 1 or 2 threads); the others "
        "include the sensor models: `BM_LaserScan1M` is the 1 M-ray tilting-laser scan (1001 "
        "beams x 1000 scan lines) with range noise, reflectance, mixed pixels and glass, "
        "`BM_TofFrame/1` a TOF frame with its registered colour and thermal cameras "
        "(`/0` without), `BM_KinectFrame` a Kinect frame with projector shadows and the "
        "colour image. The last column is what the process CPU time gives on otherwise "
        "idle cores (one for `BM_CastRays/1`, two for the rest); the wall-clock columns carry "
        "the load of the other work on this machine.",
        "",
        *throughput(bench),
        "",
        f"The 1 M-ray scan with noise and artefacts: {scan['real_time']:.0f} ms wall in this run, "
        f"{scan['process_cpu_ms']:.0f} ms of CPU over both cores "
        f"(so about {scan['process_cpu_ms'] / 2:.0f} ms on two idle cores; the target is 300 ms).",
        "",
        *builds(bench),
        "",
        "Noise on a plane against the documented options (`BM_Noise*`; TOF errors divided "
        "per pixel by the sigma the amplitude model predicts, so 1.000 is exactly as documented; "
        "Kinect with 1/8-pixel disparity steps adds the quantization error):",
        "",
        *noise(stats),
        "",
        "Artefacts over seeds 1-5 of the library scenes at default options (share of all "
        "beams or pixels; `BM_Artefacts`):",
        "",
        *artefacts(stats),
        "",
        "One capture per family (seed 1; the lasers at 0.25 degree steps), drawn by "
        "`percept render` with `data/label_maps/sim_<family>.txt`:",
        "",
        "| family | sensor | objects | points | rays | `percept sim` wall ms |",
        "|---|---|---|---|---|---|",
    ]
    pictures = []
    for c in a.captures:
        family, sensor, path, ms = c.split(":")
        gt = json.load(open(path))
        out.append(f"| {family} | {sensor} | {len(gt['objects'])} | {gt['points']} | {gt['rays']} | "
                   f"{ms} |")
        pictures += ["", f"![{family}, {sensor}](images/sim_{family}_{sensor}.png)", "",
                     f"*{family}, {sensor}, seed 1 (`percept sim {family} --sensor {sensor} "
                     f"--seed 1`).*"]
    print("\n".join(out + pictures))


if __name__ == "__main__":
    main()

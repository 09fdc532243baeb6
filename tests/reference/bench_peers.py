#!/usr/bin/env python3
"""Times vkwave against CPU peers on this machine, in alternating runs.

1. Path tracing: the built-in Cornell box (the scene compare_mitsuba.py
   builds from `vkwave scenes --dump cornell`) at --size x --size, --spp
   samples, vkwave --max-depth D = Mitsuba max_depth D + 1, rendered by
   vkwave's path tracer and by Mitsuba 3 (default variant llvm_ad_rgb, its
   fast CPU backend with Embree inside). Rounds alternate vkwave and Mitsuba;
   each Mitsuba render is timed warm (its kernels cached by the warm-up), and
   vkwave both as its GPU time (the sample passes, from timestamps) and as the
   whole process (start, pipeline creation, upload, render, write).
2. Traversal: `vkwave bench --traversal-only` writes the very rays it traced
   (camera rays at pixel centres, one diffuse bounce from each camera hit)
   with its Mrays/s; Embree (Python embreex, which bundles Embree 4, through
   rtcIntersect1 / rtcOccluded1 per ray) traces the same rays against the same
   triangles. Spheres (the heavy scene has five) are tessellated for Embree;
   the hit agreement is printed as a check.

Prints Markdown tables and writes bench_peers.json next to this script.

    python3 -m venv /tmp/mi && /tmp/mi/bin/pip install mitsuba numpy embreex
    apt-get install libllvm19      # Dr.Jit's LLVM backend needs LLVM >= 16
    cargo build --release && /tmp/mi/bin/python tests/reference/bench_peers.py
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)


def vkwave_render(vk, out, size, spp, depth, arch):
    t0 = time.time()
    p = subprocess.run([vk, "render", "cornell", "--integrator", "path", "--arch", arch,
                        "--spp", str(spp), "--width", str(size), "--height", str(size),
                        "--max-depth", str(depth), "--seed", "1", "-o", out],
                       check=True, capture_output=True, text=True)
    wall = time.time() - t0
    m = re.search(r"GPU ([0-9.]+) ms", p.stderr)
    if not m:
        sys.exit(f"no GPU time in vkwave's output: {p.stderr}")
    return float(m.group(1)) / 1e3, wall


def path_tracing(args, mi, scene, work):
    from compare_mitsuba import mitsuba_scene
    d = mitsuba_scene(scene, args.size, args.spp, args.max_depth, work)
    msc = mi.load_dict(d)

    def mitsuba_render(seed):
        t0 = time.time()
        img = mi.render(msc, spp=args.spp, seed=seed)
        arr = np.array(img)  # forces evaluation
        return time.time() - t0, arr

    t_warm, _ = mitsuba_render(0)  # JIT compile + first render
    vk_out = os.path.join(work, "vk.exr")
    vkwave_render(args.vkwave, vk_out, args.size, args.spp, args.max_depth, args.arch)  # warm-up
    rows = {"mitsuba": [], "vkwave_gpu": [], "vkwave_wall": []}
    for k in range(args.rounds):
        t, _ = mitsuba_render(k + 1)
        rows["mitsuba"].append(t)
        g, w = vkwave_render(args.vkwave, vk_out, args.size, args.spp, args.max_depth, args.arch)
        rows["vkwave_gpu"].append(g)
        rows["vkwave_wall"].append(w)
        print(f"round {k + 1}: mitsuba {t:.2f} s, vkwave GPU {g:.2f} s, process {w:.2f} s",
              file=sys.stderr)
    med = {k: statistics.median(v) for k, v in rows.items()}
    return {"size": args.size, "spp": args.spp, "max_depth": args.max_depth, "arch": args.arch,
            "mitsuba_variant": mi.variant(), "mitsuba_first_s": t_warm, "runs": rows,
            "median": med,
            "ratio_gpu": med["vkwave_gpu"] / med["mitsuba"],
            "ratio_wall": med["vkwave_wall"] / med["mitsuba"]}


def icosphere(center, radius, level=2):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    v = [np.array(p, dtype=np.float64) / np.linalg.norm(p) for p in v]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
         (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    tris = [(v[a], v[b], v[c]) for a, b, c in f]
    for _ in range(level):
        out = []
        for a, b, c in tris:
            ab, bc, ca = [(p + q) / np.linalg.norm(p + q) for p, q in ((a, b), (b, c), (c, a))]
            out += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        tris = out
    c = np.array(center)
    return [[c + radius * p for p in tri] for tri in tris]


def embree_scene(scene):
    from embreex import rtcore_scene as rtcs
    from embreex.mesh_construction import TriangleMesh
    tris = [t for m in scene["materials"] for t in m["triangles"]]
    for s in scene["spheres"]:
        tris += icosphere(s["center"], s["radius"])
    es = rtcs.EmbreeScene()
    TriangleMesh(es, np.array(tris, dtype=np.float32))
    return es, len(tris)


def embree_trace(es, rays, query, threads):
    """Median-free single timing of one pass over `rays` on `threads` threads."""
    o = np.ascontiguousarray(rays[:, 0:3])
    d = np.ascontiguousarray(rays[:, 4:7])
    parts = np.array_split(np.arange(len(rays)), threads)
    results = [None] * threads

    def work(k):
        idx = parts[k]
        results[k] = es.run(o[idx], d[idx], query=query)

    t0 = time.time()
    ts = [threading.Thread(target=work, args=(k,)) for k in range(threads)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    dt = time.time() - t0
    return dt, np.concatenate([np.asarray(r).reshape(-1) for r in results])


def traversal(args, work):
    scenes = args.scenes.split(",")
    rounds = []
    for k in range(args.rounds):
        out = os.path.join(work, f"bench{k}")
        subprocess.run([args.vkwave, "bench", "--traversal-only", "--scenes", ",".join(scenes),
                        "--size", str(args.size), "--runs", "3", "-o", out],
                       check=True, capture_output=True)
        with open(os.path.join(out, "bench.json")) as f:
            rounds.append((out, json.load(f)))
    table = []
    for name in scenes:
        dump = subprocess.run([args.vkwave, "scenes", "--dump", name], check=True,
                              capture_output=True, text=True).stdout
        es, ntri = embree_scene(json.loads(dump))
        for rayset, query, label in [("camera", "INTERSECT", "camera"),
                                     ("diffuse", "INTERSECT", "diffuse"),
                                     ("diffuse", "OCCLUDED", "diffuse any-hit")]:
            out = rounds[-1][0]
            rays = np.fromfile(os.path.join(out, f"rays-{name}-{rayset}.bin"), dtype=np.float32).reshape(-1, 8)
            vk = [next(t for t in j["traversal"] if t["scene"] == name and t["rays"] == label)
                  for _, j in rounds]
            embree_trace(es, rays, query, 2)  # warm-up: Embree builds its BVH on first use
            emb = {}
            for threads in (1, 2):
                times = []
                for _ in range(args.rounds):
                    dt, res = embree_trace(es, rays, query, threads)
                    times.append(dt)
                emb[threads] = len(rays) / statistics.median(times) / 1e6
            row = {"scene": name, "rays": label, "count": len(rays), "embree_triangles": ntri,
                   "vkwave_mrays": statistics.median(t["mrays"] for t in vk),
                   "embree_1t_mrays": emb[1], "embree_2t_mrays": emb[2]}
            row["ratio"] = row["vkwave_mrays"] / max(emb[1], emb[2])
            if query == "INTERSECT":
                row["embree_hit_fraction"] = float(np.mean(res >= 0))
            table.append(row)
            print(f"{name} {label}: vkwave {row['vkwave_mrays']:.2f}, embree 1t {emb[1]:.2f}, "
                  f"2t {emb[2]:.2f} Mrays/s", file=sys.stderr)
    return table


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vkwave", default=os.path.join(ROOT, "target", "release", "vkwave"))
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--max-depth", type=int, default=8)
    ap.add_argument("--arch", default="wavefront")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--scenes", default="cornell,heavy", help="scenes for the traversal comparison")
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--skip-mitsuba", action="store_true")
    ap.add_argument("--skip-embree", action="store_true")
    args = ap.parse_args()
    info = subprocess.run([args.vkwave, "info"], check=True, capture_output=True, text=True).stdout
    device = next((l for l in info.splitlines() if l.startswith("*")), info.splitlines()[0])
    print(f"vkwave device: {device}", file=sys.stderr)
    result = {"vkwave_device": device}
    with tempfile.TemporaryDirectory() as work:
        if not args.skip_mitsuba:
            import mitsuba as mi
            mi.set_variant(args.variant)
            dump = subprocess.run([args.vkwave, "scenes", "--dump", "cornell"], check=True,
                                  capture_output=True, text=True).stdout
            result["path"] = path_tracing(args, mi, json.loads(dump), work)
        if not args.skip_embree:
            result["traversal"] = traversal(args, work)
    with open(os.path.join(HERE, "bench_peers.json"), "w") as f:
        json.dump(result, f, indent=2)
    print(f"vkwave device: {device}\n")
    if "path" in result:
        p = result["path"]
        m = p["median"]
        print(f"Path-traced Cornell box, {p['size']}x{p['size']}, {p['spp']} spp, max depth {p['max_depth']} "
              f"(vkwave {p['arch']}; Mitsuba 3 {p['mitsuba_variant']}), median of {args.rounds} alternating rounds:\n")
        print("| renderer | seconds | vkwave / Mitsuba |\n|---|---:|---:|")
        print(f"| Mitsuba 3 {p['mitsuba_variant']} (warm) | {m['mitsuba']:.2f} | |")
        print(f"| vkwave, GPU time | {m['vkwave_gpu']:.2f} | {p['ratio_gpu']:.2f} |")
        print(f"| vkwave, whole process | {m['vkwave_wall']:.2f} | {p['ratio_wall']:.2f} |\n")
    if "traversal" in result:
        print("Closest / any hit on the same rays (Mrays/s; Embree 4 through embreex, one call per ray):\n")
        print("| scene | rays | count | vkwave | Embree 1 thread | Embree 2 threads | vkwave / best Embree |")
        print("|---|---|---:|---:|---:|---:|---:|")
        for r in result["traversal"]:
            print(f"| {r['scene']} | {r['rays']} | {r['count']} | {r['vkwave_mrays']:.2f} | "
                  f"{r['embree_1t_mrays']:.2f} | {r['embree_2t_mrays']:.2f} | {r['ratio']:.2f} |")


if __name__ == "__main__":
    main()

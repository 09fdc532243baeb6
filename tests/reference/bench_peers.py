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
   with its Mrays/s; native Embree 3 (Debian's libembree-dev, called from
   the C++ harness embree_native.cpp, which this script compiles: the
   strongest form of the peer) traces the same rays against the same
   triangles, with rtcIntersect1 / rtcOccluded1 per ray on 1 and 2 threads
   and the 8- and 16-wide packet calls on 2. `--embreex` adds Embree 4
   through Python's embreex (one call per ray from a C loop), which
   measured 1.2-2x below native. Spheres (the heavy scene has five) are
   tessellated for Embree; the hit fraction is printed as a check.

Prints Markdown tables and writes bench_peers.json next to this script.

    python3 -m venv /tmp/mi && /tmp/mi/bin/pip install mitsuba numpy embreex
    apt-get install libllvm19      # Dr.Jit's LLVM backend needs LLVM >= 16
    apt-get install g++ libembree-dev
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


def scene_triangles(scene):
    """The scene's triangles (its spheres tessellated), float32 (n, 3, 3)."""
    tris = [t for m in scene["materials"] for t in m["triangles"]]
    for s in scene["spheres"]:
        tris += icosphere(s["center"], s["radius"])
    return np.array(tris, dtype=np.float32)


def build_native_embree(work):
    """Compiles embree_native.cpp against libembree3; its path."""
    exe = os.path.join(work, "embree_native")
    subprocess.run(["g++", "-O3", "-march=native", "-std=c++17",
                    os.path.join(HERE, "embree_native.cpp"), "-lembree3", "-lpthread", "-o", exe],
                   check=True)
    return exe


def native_embree(exe, tris_path, rays_path, query, threads, width, rounds):
    """Median Mrays/s (and hit fraction) of the native harness."""
    out = subprocess.run([exe, tris_path, rays_path, query, str(threads), str(width), str(rounds)],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def embreex_trace(tris, rays, query, threads):
    """One timed pass of Embree 4 through embreex over `rays` on `threads` threads."""
    from embreex import rtcore_scene as rtcs
    from embreex.mesh_construction import TriangleMesh
    es = rtcs.EmbreeScene()
    TriangleMesh(es, tris)
    o = np.ascontiguousarray(rays[:, 0:3])
    d = np.ascontiguousarray(rays[:, 4:7])
    parts = np.array_split(np.arange(len(rays)), threads)

    def run():
        def work(k):
            es.run(o[parts[k]], d[parts[k]], query=query)
        t0 = time.time()
        ts = [threading.Thread(target=work, args=(k,)) for k in range(threads)]
        for t in ts:
            t.start()
        for t in ts:
            t.join()
        return time.time() - t0

    run()  # Embree builds its BVH on first use
    return len(rays) / statistics.median(run() for _ in range(3)) / 1e6


def traversal(args, work):
    scenes = args.scenes.split(",")
    exe = build_native_embree(work)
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
        tris = scene_triangles(json.loads(dump))
        tris_path = os.path.join(work, f"tris-{name}.bin")
        tris.tofile(tris_path)
        for rayset, query, label in [("camera", "closest", "camera"),
                                     ("diffuse", "closest", "diffuse"),
                                     ("diffuse", "occluded", "diffuse any-hit")]:
            rays_path = os.path.join(rounds[-1][0], f"rays-{name}-{rayset}.bin")
            vk = [next(t for t in j["traversal"] if t["scene"] == name and t["rays"] == label)
                  for _, j in rounds]
            row = {"scene": name, "rays": label, "embree_triangles": len(tris),
                   "vkwave_mrays": statistics.median(t["mrays"] for t in vk)}
            for threads, width in [(1, 1), (2, 1), (2, 8), (2, 16)]:
                r = native_embree(exe, tris_path, rays_path, query, threads, width, 5)
                row[f"embree_{threads}t_w{width}_mrays"] = r["mrays"]
                row["count"] = r["rays"]
                row["embree_hit_fraction"] = r["hit_fraction"]
            row["ratio_rtc1"] = row["vkwave_mrays"] / row["embree_2t_w1_mrays"]
            row["ratio_best"] = row["vkwave_mrays"] / max(row[f"embree_2t_w{w}_mrays"] for w in (1, 8, 16))
            if args.embreex:
                rays = np.fromfile(rays_path, dtype=np.float32).reshape(-1, 8)
                row["embreex_2t_mrays"] = embreex_trace(tris.reshape(-1, 3, 3), rays,
                                                        "INTERSECT" if query == "closest" else "OCCLUDED", 2)
            table.append(row)
            print(f"{name} {label}: vkwave {row['vkwave_mrays']:.2f}, native Embree rtcIntersect1 "
                  f"1t {row['embree_1t_w1_mrays']:.2f}, 2t {row['embree_2t_w1_mrays']:.2f} Mrays/s",
                  file=sys.stderr)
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
    ap.add_argument("--embreex", action="store_true",
                    help="also time Embree 4 through Python's embreex (the weaker form)")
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
        print("Closest / any hit on the same rays (Mrays/s): vkwave's trace kernel against native "
              "Embree 3 (C++; rtcIntersect1 / rtcOccluded1 per ray, then the 8- and 16-wide "
              "packet calls on consecutive rays):\n")
        extra = " Embree 4 via embreex, 2 threads |" if args.embreex else ""
        print("| scene | rays | count | vkwave | rtc1 1 thread | rtc1 2 threads | rtc8 2 threads | "
              "rtc16 2 threads |" + extra + " vkwave / rtc1 | vkwave / best |")
        print("|---|---|---:|---:|---:|---:|---:|---:|" + ("---:|" if args.embreex else "") + "---:|---:|")
        for r in result["traversal"]:
            ex = f" {r['embreex_2t_mrays']:.2f} |" if args.embreex else ""
            print(f"| {r['scene']} | {r['rays']} | {r['count']} | {r['vkwave_mrays']:.2f} | "
                  f"{r['embree_1t_w1_mrays']:.2f} | {r['embree_2t_w1_mrays']:.2f} | "
                  f"{r['embree_2t_w8_mrays']:.2f} | {r['embree_2t_w16_mrays']:.2f} |{ex} "
                  f"{r['ratio_rtc1']:.2f} | {r['ratio_best']:.2f} |")


if __name__ == "__main__":
    main()

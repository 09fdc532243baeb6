#!/usr/bin/env python3
"""Training data for the neural denoiser (docs/denoising.md, "The network").

Writes random rooms as TOML scenes (walls of random colour, 2-7 objects:
spheres, boxes, cylinders, cones, ellipsoids; Lambertian, rough and smooth
metal, glossy plastic, glass, procedural marble; a ceiling area light with
sometimes a small emitter, a point or a spot light besides) and renders each
with `vkwave render --integrator path --aov` at one of several sizes: a
high-sample target and noisy inputs at random spp (1..64). None of the
evaluation scenes (the built-ins, tests/scenes/*) is among them.

    python3 tests/denoiser/generate.py --out /tmp/denoise-data --scenes 40

Each sample is <out>/<scene>_<spp>.exr with its AOVs (<stem>.albedo.exr,
.normal.exr, .depth.exr, .moments.exr), and <out>/<scene>_ref.exr. The run
is deterministic for a --seed (scene layout and render seeds).
"""

import argparse
import os
import random
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def colour(rng, lo=0.05, hi=0.9):
    return [round(rng.uniform(lo, hi), 3) for _ in range(3)]


def vec(v):
    return "[" + ", ".join(f"{x:.4f}" for x in v) + "]"


def material(rng, name):
    kind = rng.choices(["diffuse", "plastic", "metal", "mirror", "glass", "marble"],
                       [4, 3, 2, 1, 1.5, 1.5])[0]
    lines = [f"[materials.{name}]", f"base_color = {vec(colour(rng))}"]
    if kind == "diffuse":
        lines.append("specular = 0.0")
    elif kind == "plastic":
        lines.append(f"roughness = {rng.uniform(0.1, 0.7):.3f}")
    elif kind == "metal":
        lines += ["metallic = 1.0", f"roughness = {rng.uniform(0.15, 0.6):.3f}"]
    elif kind == "mirror":
        lines[1] = f"base_color = {vec(colour(rng, 0.7, 0.98))}"
        lines += ["metallic = 1.0", "roughness = 0.0"]
    elif kind == "glass":
        lines[1] = f"base_color = {vec(colour(rng, 0.8, 1.0))}"
        lines += ["transmission = 1.0", f"ior = {rng.uniform(1.3, 1.7):.3f}",
                  f"roughness = {rng.choice([0.0, 0.0, rng.uniform(0.05, 0.3)]):.3f}"]
    else:
        lines += [f"marble_octaves = {rng.randint(3, 10)}",
                  f"roughness = {rng.uniform(0.4, 1.0):.3f}"]
    return "\n".join(lines)


def room(rng):
    """A TOML scene: a box room (half extents w, h, d) open behind the camera."""
    w, h, d = rng.uniform(1.5, 3.5), rng.uniform(2.0, 3.5), rng.uniform(2.0, 4.0)
    out = []
    cam = [rng.uniform(-0.6, 0.6) * w, rng.uniform(0.3, 0.8) * h, d * rng.uniform(0.9, 1.6)]
    target = [rng.uniform(-0.3, 0.3) * w, rng.uniform(0.2, 0.5) * h, rng.uniform(-0.5, 0.2) * d]
    out.append(f"[camera]\nposition = {vec(cam)}\nlook_at = {vec(target)}\n"
               f"fov = {rng.uniform(35, 65):.1f}\n")
    walls = ["floor", "ceiling", "back", "left", "right"]
    for wname in walls:
        c = colour(rng, 0.1, 0.85) if rng.random() < 0.6 else [rng.uniform(0.3, 0.8)] * 3
        extra = ""
        if wname == "floor" and rng.random() < 0.35:
            extra = f"\nmarble_octaves = {rng.randint(2, 8)}"
        out.append(f"[materials.{wname}]\nbase_color = {vec(c)}\nspecular = 0.0{extra}\n")
    objs = rng.randint(2, 7)
    for i in range(objs):
        out.append(material(rng, f"m{i}") + "\n")
    # Walls: infinite planes facing in.
    for wname, point, normal in [
        ("floor", [0, 0, 0], [0, 1, 0]), ("ceiling", [0, h, 0], [0, -1, 0]),
        ("back", [0, 0, -d], [0, 0, 1]), ("left", [-w, 0, 0], [1, 0, 0]),
        ("right", [w, 0, 0], [-1, 0, 0]),
    ]:
        out.append(f"[[objects]]\ntype = \"plane\"\npoint = {vec(point)}\n"
                   f"normal = {vec(normal)}\nmaterial = \"{wname}\"\n")
    for i in range(objs):
        kind = rng.choice(["sphere", "sphere", "box", "cylinder", "cone", "ellipsoid"])
        s = rng.uniform(0.25, 0.8)
        x, z = rng.uniform(-0.8, 0.8) * w, rng.uniform(-0.9, 0.4) * d
        m = f"material = \"m{i}\""
        if kind == "sphere":
            y = s if rng.random() < 0.8 else rng.uniform(s, h - s)
            out.append(f"[[objects]]\ntype = \"sphere\"\ncenter = {vec([x, y, z])}\nradius = {s:.3f}\n{m}\n")
        elif kind == "box":
            size = [rng.uniform(0.3, 1.4) for _ in range(3)]
            out.append(f"[[objects]]\ntype = \"box\"\ncenter = {vec([x, size[1] / 2, z])}\n"
                       f"size = {vec(size)}\nrotate = {vec([0, rng.uniform(0, 90), 0])}\n{m}\n")
        elif kind in ("cylinder", "cone"):
            hh = rng.uniform(0.4, 1.6)
            out.append(f"[[objects]]\ntype = \"{kind}\"\ncenter = {vec([x, hh / 2, z])}\n"
                       f"radius = {s:.3f}\nheight = {hh:.3f}\n{m}\n")
        else:
            radii = [rng.uniform(0.2, 0.7) for _ in range(3)]
            out.append(f"[[objects]]\ntype = \"ellipsoid\"\ncenter = {vec([x, radii[1], z])}\n"
                       f"radii = {vec(radii)}\n{m}\n")
    # The ceiling light: a quad of random size, facing down.
    lw, ld = rng.uniform(0.2, 0.8) * w, rng.uniform(0.2, 0.8) * d
    lx, lz = rng.uniform(-0.5, 0.5) * w, rng.uniform(-0.6, 0.3) * d
    warm = [1.0, rng.uniform(0.7, 1.0), rng.uniform(0.4, 1.0)]
    power = rng.uniform(3.0, 20.0) / (lw * ld)
    out.append(f"[[lights]]\ntype = \"quad\"\ncorner = {vec([lx - lw / 2, h - 0.01, lz - ld / 2])}\n"
               f"edge_u = {vec([lw, 0, 0])}\nedge_v = {vec([0, 0, ld])}\n"
               f"radiance = {vec([c * power for c in warm])}\ndouble_sided = false\n")
    r = rng.random()
    if r < 0.25:
        p = [rng.uniform(-0.7, 0.7) * w, rng.uniform(0.5, 0.9) * h, rng.uniform(-0.7, 0.5) * d]
        out.append(f"[[lights]]\ntype = \"point\"\nposition = {vec(p)}\n"
                   f"intensity = {vec([rng.uniform(2, 12)] * 3)}\n")
    elif r < 0.4:
        p = [rng.uniform(-0.7, 0.7) * w, h * 0.9, rng.uniform(-0.5, 0.5) * d]
        out.append(f"[[lights]]\ntype = \"spot\"\nposition = {vec(p)}\n"
                   f"direction = {vec([rng.uniform(-0.5, 0.5), -1, rng.uniform(-0.5, 0.5)])}\n"
                   f"intensity = {vec(colour(rng, 10, 40))}\ninner_angle = 15\nouter_angle = 30\n")
    elif r < 0.55:
        c = [rng.uniform(-0.7, 0.7) * w, rng.uniform(0.3, 0.8) * h, rng.uniform(-0.8, 0.0) * d]
        out.append(f"[[lights]]\ntype = \"sphere\"\ncenter = {vec(c)}\nradius = {rng.uniform(0.05, 0.2):.3f}\n"
                   f"radiance = {vec(colour(rng, 2, 15))}\n")
    return "\n".join(out)


def render(vkwave, scene, out, size, spp, seed):
    subprocess.run([vkwave, "render", scene, "-o", out, "--integrator", "path",
                    "--width", str(size), "--height", str(size), "--spp", str(spp),
                    "--seed", str(seed), "--aov", "--max-depth", "8"],
                   check=True, capture_output=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--scenes", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--ref-spp", type=int, default=512)
    ap.add_argument("--sizes", default="96,128,160,192")
    ap.add_argument("--noisy-per-scene", type=int, default=3)
    ap.add_argument("--vkwave", default=os.path.join(ROOT, "target", "release", "vkwave"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rng = random.Random(args.seed)
    sizes = [int(s) for s in args.sizes.split(",")]
    t0 = time.time()
    for i in range(args.scenes):
        name = f"room{args.seed}_{i:03d}"
        scene = os.path.join(args.out, name + ".toml")
        with open(scene, "w") as f:
            f.write(room(rng))
        size = rng.choice(sizes)
        ref = os.path.join(args.out, name + "_ref.exr")
        if not os.path.exists(ref):
            render(args.vkwave, scene, ref, size, args.ref_spp, 1000 + i)
        for k in range(args.noisy_per_scene):
            spp = rng.choice([1, 2, 4, 8, 16, 16, 32, 64])
            out = os.path.join(args.out, f"{name}_{spp}.exr")
            if not os.path.exists(out):
                render(args.vkwave, scene, out, size, spp, 2000 + 10 * i + k)
        print(f"{name}: {size}x{size} ({time.time() - t0:.0f} s)", file=sys.stderr)


if __name__ == "__main__":
    main()

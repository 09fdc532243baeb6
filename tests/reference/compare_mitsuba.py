#!/usr/bin/env python3
"""Compares vkwave's path tracer with Mitsuba 3 on a built-in scene.

The scene comes from `vkwave scenes --dump SCENE` (the same triangles,
spheres, camera and materials), so both renderers see one scene: `cornell`
(Lambertian; the default) or `cornell-glass` (Lambertian walls, a perfect
mirror sphere and a smooth glass sphere). Materials must be Lambertian, a
white perfect mirror (metallic 1, roughness 0: vkwave's Fresnel is then 1 at
every angle, Mitsuba's `conductor` with material "none") or smooth clear
glass (transmission 1, roughness 0: both use the exact dielectric Fresnel
and Snell's law, Mitsuba's `dielectric`); base colour textures (nearest or
bilinear, one wrap mode, no transform) and point lights are exported too, as
in `tests/scenes/textured_lambert.toml`. Mitsuba renders a high-sample
reference once (kept as <scene>_mitsuba_<size>.exr next to this script); vkwave then renders at 16, 64, 256 and 1024 spp, and the
relative RMSE against the reference, sqrt(mean((x - ref)^2)) / mean(ref) over
all pixels and channels, and the same after Reinhard's x / (1 + x) (so that one
hot pixel does not decide the comparison) are printed and written to
compare_mitsuba.json.
An unbiased renderer's error falls as 1/sqrt(spp) until the reference's own
noise floor: each 4x more samples should halve it.

    python3 -m venv /tmp/mi && /tmp/mi/bin/pip install mitsuba numpy
    cargo build --release
    /tmp/mi/bin/python tests/reference/compare_mitsuba.py [--scene cornell-glass]
    /tmp/mi/bin/python tests/reference/compare_mitsuba.py --scene tests/scenes/textured_lambert.toml

Fog (`--fog SIGMA_T [--fog-albedo A] [--fog-g G]`, grey numbers): both
renderers fill the scene with the same homogeneous medium, vkwave with its
`--fog` options, Mitsuba with a `homogeneous` medium (Henyey-Greenstein
phase) attached to the sensor and its `volpath` integrator (surfaces carry
no media of their own, so every ray stays in it). The reference and the
JSON then carry `-fog` in their names:

    /tmp/mi/bin/python tests/reference/compare_mitsuba.py --fog 0.0015 --fog-albedo 0.8 --fog-g 0.5

A fog in a box (`--fog-bounds X0,Y0,Z0,X1,Y1,Z1`), homogeneous or with a
density grid (`--fog-grid FILE.vol`, which scales SIGMA_T over the box):
Mitsuba gets a cube of that box with a `null` BSDF and the medium inside
(`homogeneous`, or `heterogeneous` with a `gridvolume` of the same file
stretched over the box), the camera outside it. The names carry `-fogbox`
or `-<grid file's stem>`:

    /tmp/mi/bin/python tests/reference/compare_mitsuba.py --fog 1.5 --fog-albedo 0.8 --fog-g 0.3 \
        --fog-bounds 1.2,0.3,1.5,4.2,3.3,4.5
    /tmp/mi/bin/python tests/reference/compare_mitsuba.py --fog 8 --fog-albedo 0.9 --fog-g 0.3 \
        --fog-bounds 1.0,0.05,1.0,4.5,3.55,4.5 --fog-grid tests/scenes/smoke.vol

Caustic photons (`--caustics PHOTONS`): vkwave renders with that many
photons a pass (docs/caustics.md); the reference is the same path-traced
one, and the JSON's name ends in `-caustics`:

    /tmp/mi/bin/python tests/reference/compare_mitsuba.py --scene cornell-glass --caustics 8192

Depth: vkwave's --max-depth D traces D path segments and samples a light at
each vertex, so its longest path has D + 1 segments: Mitsuba's max_depth D + 1.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import mitsuba as mi

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def write_ply(path, triangles, uvs=None):
    with open(path, "w") as f:
        n = len(triangles)
        f.write("ply\nformat ascii 1.0\n")
        f.write(f"element vertex {3 * n}\nproperty float x\nproperty float y\nproperty float z\n")
        if uvs is not None:
            f.write("property float u\nproperty float v\n")
        f.write(f"element face {n}\nproperty list uchar int vertex_indices\nend_header\n")
        for k, t in enumerate(triangles):
            for j, p in enumerate(t):
                uv = ""
                if uvs is not None:
                    # As glTF has it: v = 0 is the image's top row for
                    # Mitsuba's bitmap too (checked: flipping v moves every
                    # texel of the textured scene, relative RMSE 1.56 at
                    # 256 spp against 0.040 unflipped).
                    uv = f" {uvs[k][j][0]:.9g} {uvs[k][j][1]:.9g}"
                f.write(f"{p[0]:.9g} {p[1]:.9g} {p[2]:.9g}{uv}\n")
        for i in range(n):
            f.write(f"3 {3 * i} {3 * i + 1} {3 * i + 2}\n")


def mitsuba_scene(scene, size, spp, max_depth, workdir, fog=None):
    cam = scene["camera"]
    d = {
        "type": "scene",
        "integrator": {"type": "volpath" if fog or any(m.get("medium") for m in scene["materials"])
                       else "path", "max_depth": max_depth + 1},
        "sensor": {
            "type": "perspective",
            "fov_axis": "y",
            "fov": cam["yfov_degrees"],
            "to_world": mi.ScalarTransform4f().look_at(
                origin=cam["eye"], target=cam["target"], up=cam["up"]),
            "film": {"type": "hdrfilm", "width": size, "height": size,
                     "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": spp},
        },
    }
    if fog and fog.get("bounds"):
        lo, hi = np.array(fog["bounds"][:3]), np.array(fog["bounds"][3:])
        if np.all(np.array(cam["eye"]) > lo) and np.all(np.array(cam["eye"]) < hi):
            sys.exit("a camera inside the fog's box is not exported")
        medium = {
            "type": "homogeneous",
            "sigma_t": fog["sigma_t"],
            "albedo": {"type": "rgb", "value": [fog["albedo"]] * 3},
            "phase": {"type": "hg", "g": fog["g"]},
        }
        if fog.get("grid"):
            # The grid's unit cube stretched over the box, as vkwave has it.
            medium["type"] = "heterogeneous"
            medium["sigma_t"] = {
                "type": "gridvolume", "filename": fog["grid"],
                "to_world": mi.ScalarTransform4f().translate(lo.tolist()).scale((hi - lo).tolist()),
            }
            medium["scale"] = fog["sigma_t"]
        # Mitsuba 3.9.1's volpath loses light in its next-event estimation
        # from a medium inside a null-BSDF shape: the built-in Cornell box
        # with this cube of haze (sigma_t 1.5, albedo 0.8) under its light
        # renders 0.1688 with the medium's emitter sampling and 0.1859
        # without (64 x 64, 2048 spp, depth 8; volpathmis 0.1699 and
        # 0.1859), and with black walls at depth 1 (single scattering
        # alone) 0.1008 against 0.1043, where an independent numerical
        # integral gives 0.1032. So the reference samples no emitters from
        # the medium (unbiased, noisier): phase-sampled paths find the light.
        medium["sample_emitters"] = False
        d["fogbox"] = {
            "type": "cube", "bsdf": {"type": "null"}, "interior": medium,
            "to_world": mi.ScalarTransform4f().translate(((lo + hi) / 2).tolist()).scale(((hi - lo) / 2).tolist()),
        }
    elif fog:
        d["sensor"]["medium"] = {
            "type": "homogeneous",
            "sigma_t": fog["sigma_t"],
            "albedo": {"type": "rgb", "value": [fog["albedo"]] * 3},
            "phase": {"type": "hg", "g": fog["g"]},
        }
    if any(scene["background"]):
        d["env"] = {"type": "constant", "radiance": {"type": "rgb", "value": scene["background"]}}
    bsdfs = [bsdf(m, scene["images"], workdir) for m in scene["materials"]]
    for i, m in enumerate(scene["materials"]):
        if not m["triangles"]:
            continue
        path = os.path.join(workdir, f"m{i}.ply")
        write_ply(path, m["triangles"], m["uvs"] if m["base_color_texture"] else None)
        shape = {"type": "ply", "filename": path, "face_normals": True, "bsdf": bsdfs[i]}
        if m.get("medium"):
            sys.exit(f"material '{m['name']}': a mesh with a medium inside is not exported (spheres are)")
        if any(m["emission"]):
            if m["double_sided"]:
                sys.exit("double-sided emitters are not exported")
            shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": m["emission"]}}
        d[f"mesh{i}"] = shape
    for k, sp in enumerate(scene["spheres"]):
        m = scene["materials"][sp["material"]]
        if any(m["emission"]):
            sys.exit("emissive spheres are not exported")
        d[f"sphere{k}"] = {"type": "sphere", "center": sp["center"], "radius": sp["radius"],
                           "bsdf": bsdfs[sp["material"]]}
        if m.get("medium"):
            # A solid dielectric's interior: absorbing (albedo 0) or scattering.
            med = m["medium"]
            # (Mitsuba's rgb values are in [0, 1]: the largest goes to scale.)
            top = max(max(med["sigma_t"]), 1e-12)
            d[f"sphere{k}"]["interior"] = {
                "type": "homogeneous",
                "scale": top,
                "sigma_t": {"type": "rgb", "value": [c / top for c in med["sigma_t"]]},
                "albedo": {"type": "rgb", "value": med["albedo"]},
                "phase": {"type": "hg", "g": med["g"]},
            }
    for k, l in enumerate(scene["lights"]):
        if l["type"] != "point":
            sys.exit("only point lights are exported")
        d[f"light{k}"] = {"type": "point", "position": l["position"],
                          "intensity": {"type": "rgb", "value": l["intensity"]}}
    if scene["unexported_shapes"]:
        sys.exit("analytic shapes and planes are not exported")
    return d


def texture(t, images, workdir):
    """A base colour texture as a Mitsuba bitmap (sRGB, as glTF stores it)."""
    import base64
    if t["transform"] != [[1, 0, 0], [0, 1, 0]] or t["tex_coord"] != 0:
        sys.exit("texture transforms and second uv sets are not exported")
    wraps = set(t["wrap"])
    if len(wraps) != 1:
        sys.exit("a texture with two wrap modes is not exported")
    wrap = {"repeat": "repeat", "clamp": "clamp", "mirror": "mirror"}[wraps.pop()]
    img = images[t["image"]]
    px = np.frombuffer(base64.b64decode(img["rgba8_base64"]), dtype=np.uint8)
    path = os.path.join(workdir, f"image{t['image']}.png")
    rgb = px.reshape(img["height"], img["width"], 4)[..., :3].copy()
    mi.Bitmap(rgb, pixel_format=mi.Bitmap.PixelFormat.RGB).write(path)
    return {"type": "bitmap", "filename": path, "raw": False, "wrap_mode": wrap,
            "filter_type": "nearest" if t["nearest"] else "bilinear"}


def bsdf(m, images, workdir):
    """The Mitsuba BSDF of a vkwave material this script can compare."""
    if m["other_textures"]:
        sys.exit(f"material '{m['name']}' has textures other than the base colour")
    white = all(abs(c - 1.0) < 1e-6 for c in m["base_color"])
    if m["metallic"] == 1 and m["roughness"] == 0 and white and not m["transmission"]:
        return {"type": "conductor", "material": "none"}
    if m["transmission"] == 1 and m["roughness"] == 0 and white and not m["metallic"]:
        return {"type": "dielectric", "int_ior": m["ior"], "ext_ior": 1.0}
    if m["metallic"] or m["transmission"] or m["specular"] or m.get("diffuse_transmission"):
        sys.exit(f"material '{m['name']}' is neither Lambertian, a white perfect mirror nor clear glass")
    if m["base_color_texture"]:
        if any(abs(c - 1.0) > 1e-6 for c in m["base_color"]):
            sys.exit(f"material '{m['name']}': a texture times a colour is not exported")
        return {"type": "diffuse", "reflectance": texture(m["base_color_texture"], images, workdir)}
    return {"type": "diffuse", "reflectance": {"type": "rgb", "value": m["base_color"]}}


def rel_rmse(img, ref):
    return float(np.sqrt(np.mean((img - ref) ** 2)) / np.mean(ref))


def tonemapped_rel_rmse(img, ref):
    """The same after Reinhard's x / (1 + x) per channel, as a display
    compresses highlights: one firefly or a sub-pixel glint, which can
    decide the HDR figure alone, counts at most as a white pixel."""
    return rel_rmse(img / (1.0 + img), ref / (1.0 + ref))


def read_exr(path):
    return np.array(mi.Bitmap(path), dtype=np.float64)[..., :3]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vkwave", default=os.path.join(ROOT, "target", "release", "vkwave"))
    ap.add_argument("--scene", default="cornell")
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--ref-spp", type=int, default=16384)
    ap.add_argument("--spp", default="16,64,256,1024")
    ap.add_argument("--max-depth", type=int, default=8)
    ap.add_argument("--arch", default="wavefront")
    ap.add_argument("--variant", default="scalar_rgb",
                    help="Mitsuba variant (default scalar_rgb; llvm_ad_rgb is faster where its LLVM works)")
    ap.add_argument("--fog", type=float, help="fill the scene with a homogeneous medium of this extinction per unit")
    ap.add_argument("--fog-albedo", type=float, default=1.0)
    ap.add_argument("--fog-g", type=float, default=0.0)
    ap.add_argument("--fog-bounds", help="with --fog: the box it fills, X0,Y0,Z0,X1,Y1,Z1")
    ap.add_argument("--fog-grid", help="with --fog and --fog-bounds: a density grid (.vol) over the box")
    ap.add_argument("--caustics", type=int, metavar="PHOTONS",
                    help="vkwave renders with caustic photons (--caustics PHOTONS); the reference is the same")
    args = ap.parse_args()
    fog = None
    fog_args = []
    if args.fog is not None:
        fog = {"sigma_t": args.fog, "albedo": args.fog_albedo, "g": args.fog_g}
        fog_args = ["--fog", str(args.fog), "--fog-albedo", str(args.fog_albedo), "--fog-g", str(args.fog_g)]
        if args.fog_bounds:
            fog["bounds"] = [float(v) for v in args.fog_bounds.split(",")]
            fog_args.append(f"--fog-bounds={args.fog_bounds}")
        if args.fog_grid:
            if not args.fog_bounds:
                sys.exit("--fog-grid needs --fog-bounds")
            fog["grid"] = os.path.abspath(args.fog_grid)
            fog_args += ["--fog-grid", fog["grid"]]
    elif args.fog_bounds or args.fog_grid:
        sys.exit("--fog-bounds and --fog-grid need --fog")
    photon_args = ["--caustics", str(args.caustics)] if args.caustics else []

    mi.set_variant(args.variant)
    print(f"mitsuba {mi.__version__}, variant {mi.variant()}", file=sys.stderr)

    dump = subprocess.run([args.vkwave, "scenes", "--dump", args.scene], check=True,
                          capture_output=True, text=True).stdout
    scene = json.loads(dump)
    stem = os.path.splitext(os.path.basename(args.scene))[0]
    if fog and fog.get("grid"):
        stem += "-" + os.path.splitext(os.path.basename(fog["grid"]))[0]
    elif fog and fog.get("bounds"):
        stem += "-fogbox"
    elif fog:
        stem += "-fog"
    ref_path = os.path.join(HERE, f"{stem}_mitsuba_{args.size}.exr")
    with tempfile.TemporaryDirectory() as work:
        if not os.path.exists(ref_path):
            t0 = time.time()
            # Render the reference in independent chunks and average them.
            chunk = min(args.ref_spp, 1024)
            acc = None
            for k in range(args.ref_spp // chunk):
                d = mitsuba_scene(scene, args.size, chunk, args.max_depth, work, fog)
                d["sensor"]["sampler"]["seed"] = k
                img = np.array(mi.render(mi.load_dict(d), spp=chunk, seed=k), dtype=np.float64)
                acc = img if acc is None else acc + img
                print(f"reference: {(k + 1) * chunk} spp, {time.time() - t0:.0f} s", file=sys.stderr)
            ref = acc / (args.ref_spp // chunk)
            mi.Bitmap(ref.astype(np.float32)).write(ref_path)
            print(f"wrote {ref_path} ({args.ref_spp} spp, {time.time() - t0:.0f} s)", file=sys.stderr)
        ref = read_exr(ref_path)
        rows = []
        for spp in [int(s) for s in args.spp.split(",")]:
            out = os.path.join(work, f"vk{spp}.exr")
            t0 = time.time()
            subprocess.run([args.vkwave, "render", args.scene, "--integrator", "path", "--arch", args.arch,
                            "--spp", str(spp), "--width", str(args.size), "--height", str(args.size),
                            "--max-depth", str(args.max_depth), "--seed", "1", "-o", out] + fog_args + photon_args,
                           check=True, capture_output=True)
            img = read_exr(out)
            e = rel_rmse(img, ref)
            tm = tonemapped_rel_rmse(img, ref)
            rows.append({"spp": spp, "rel_rmse": e, "rel_rmse_tonemapped": tm,
                         "seconds": time.time() - t0, "mean": img.mean(axis=(0, 1)).tolist()})
            print(f"{spp:5d} spp: relative RMSE {e:.4f} (tonemapped {tm:.4f})", file=sys.stderr)
    result = {
        "reference": {"renderer": f"Mitsuba {mi.__version__} ({mi.variant()})", "spp": args.ref_spp,
                      "size": args.size, "mean": ref.mean(axis=(0, 1)).tolist()},
        "max_depth": args.max_depth,
        "arch": args.arch,
        "fog": dict(fog, grid=os.path.relpath(fog["grid"], ROOT)) if fog and fog.get("grid") else fog,
        "caustics": args.caustics,
        "rows": rows,
    }
    name = "compare_mitsuba.json" if stem == "cornell" else f"compare_mitsuba_{stem}.json"
    if args.size != 128:
        name = name.replace(".json", f"_{args.size}.json")
    if args.caustics:
        name = name.replace(".json", "-caustics.json")
    with open(os.path.join(HERE, name), "w") as f:
        json.dump(result, f, indent=2)
    print("| spp | relative RMSE | ratio to previous | tonemapped relative RMSE |\n|---:|---:|---:|---:|")
    prev = None
    for r in rows:
        ratio = f"{prev / r['rel_rmse']:.2f}x" if prev else ""
        print(f"| {r['spp']} | {r['rel_rmse']:.4f} | {ratio} | {r['rel_rmse_tonemapped']:.4f} |")
        prev = r["rel_rmse"]


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Writes tests/scenes/animated.gltf, a one-second animation of our own
making for --frame / --frames (python3 tests/scenes/make_animated_gltf.py >
tests/scenes/animated.gltf):

- a grey floor and a point light (KHR_lights_punctual) that steps up at 0.5 s;
- a red cube sliding along x from -1.5 to 1.5 (translation, LINEAR);
- a blue cube turning a quarter turn about y (rotation, LINEAR: slerp) and
  doubling in size at 0.5 s (scale, STEP);
- a green quad whose one morph target lifts its far edge (weights, LINEAR);
- the camera dollying in along z (translation, CUBICSPLINE, eased)."""
import base64
import json
import math
import struct
import sys

buf = bytearray()
views, accessors = [], []


def add(fmt, rows, ty, minmax=False):
    data = b"".join(struct.pack("<" + fmt, *r) if isinstance(r, (list, tuple)) else struct.pack("<" + fmt, r) for r in rows)
    while len(buf) % 4:
        buf.append(0)
    views.append({"buffer": 0, "byteOffset": len(buf), "byteLength": len(data)})
    buf.extend(data)
    acc = {"bufferView": len(views) - 1, "componentType": 5126, "count": len(rows), "type": ty}
    if minmax:
        cols = list(zip(*rows)) if isinstance(rows[0], (list, tuple)) else [rows]
        acc["min"] = [min(c) for c in cols]
        acc["max"] = [max(c) for c in cols]
    accessors.append(acc)
    return len(accessors) - 1


def box(h):
    pos, nrm = [], []
    for axis in range(3):
        for sgn in (-1, 1):
            n = [0, 0, 0]
            n[axis] = sgn
            a, b = (axis + 1) % 3, (axis + 2) % 3
            quad = []
            for u, v in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = [0, 0, 0]
                p[axis] = sgn * h
                p[a] = u * h
                p[b] = v * h
                quad.append(p)
            tris = [quad[0], quad[1], quad[2], quad[0], quad[2], quad[3]]
            e1 = [tris[1][i] - tris[0][i] for i in range(3)]
            e2 = [tris[2][i] - tris[0][i] for i in range(3)]
            c = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
            if sum(c[i] * n[i] for i in range(3)) < 0:
                tris = [tris[0], tris[2], tris[1], tris[3], tris[5], tris[4]]
            pos += tris
            nrm += [n] * 6
    return pos, nrm


def mesh(pos, nrm, material, targets=None, weights=None):
    prim = {"attributes": {"POSITION": add("3f", pos, "VEC3", True), "NORMAL": add("3f", nrm, "VEC3")},
            "material": material}
    m = {"primitives": [prim]}
    if targets:
        prim["targets"] = [{"POSITION": add("3f", t, "VEC3", True)} for t in targets]
        m["weights"] = weights
    return m


floor = [[-4, 0, -4], [4, 0, 4], [4, 0, -4], [-4, 0, -4], [-4, 0, 4], [4, 0, 4]]
quad = [[-0.6, 0, -0.6], [0.6, 0, 0.6], [0.6, 0, -0.6], [-0.6, 0, -0.6], [-0.6, 0, 0.6], [0.6, 0, 0.6]]
lift = [[0, 0, 0] if p[2] > 0 else [0, 0.8, 0] for p in quad]
cube = box(0.4)
meshes = [
    mesh(floor, [[0, 1, 0]] * 6, 0),
    mesh(cube[0], cube[1], 1),
    mesh(cube[0], cube[1], 2),
    mesh(quad, [[0, 1, 0]] * 6, 3, [lift], [0.0]),
]
materials = [
    {"name": name, "pbrMetallicRoughness": {"baseColorFactor": c + [1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}}
    for name, c in (("floor", [0.7, 0.7, 0.7]), ("red", [0.8, 0.1, 0.1]), ("blue", [0.1, 0.2, 0.8]), ("green", [0.1, 0.7, 0.2]))
]
nodes = [
    {"name": "floor", "mesh": 0},
    {"name": "red cube", "mesh": 1, "translation": [-1.5, 0.4, 0.0]},
    {"name": "blue cube", "mesh": 2, "translation": [0.0, 0.4, -1.5]},
    {"name": "green quad", "mesh": 3, "translation": [0.0, 0.01, 1.5]},
    {"name": "camera", "camera": 0, "translation": [0.0, 2.5, 8.0],
     "rotation": [-math.sin(math.radians(10)), 0.0, 0.0, math.cos(math.radians(10))]},
    {"name": "light", "extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [1.0, 4.0, 2.0]},
]
t2 = add("f", [0.0, 1.0], "SCALAR", True)
ts = add("f", [0.0, 0.5], "SCALAR", True)
half = math.sqrt(0.5)
samplers = [
    {"input": t2, "output": add("3f", [[-1.5, 0.4, 0.0], [1.5, 0.4, 0.0]], "VEC3"), "interpolation": "LINEAR"},
    {"input": t2, "output": add("4f", [[0, 0, 0, 1], [0, half, 0, half]], "VEC4"), "interpolation": "LINEAR"},
    {"input": ts, "output": add("3f", [[1, 1, 1], [2, 2, 2]], "VEC3"), "interpolation": "STEP"},
    {"input": t2, "output": add("f", [0.0, 1.0], "SCALAR"), "interpolation": "LINEAR"},
    # in-tangent, value, out-tangent per key: flat tangents ease in and out.
    {"input": t2, "output": add("3f", [[0, 0, 0], [0.0, 2.5, 8.0], [0, 0, 0],
                                       [0, 0, 0], [0.0, 2.0, 6.0], [0, 0, 0]], "VEC3"),
     "interpolation": "CUBICSPLINE"},
    {"input": ts, "output": add("3f", [[1.0, 4.0, 2.0], [1.0, 6.0, 2.0]], "VEC3"), "interpolation": "STEP"},
]
channels = [
    {"sampler": 0, "target": {"node": 1, "path": "translation"}},
    {"sampler": 1, "target": {"node": 2, "path": "rotation"}},
    {"sampler": 2, "target": {"node": 2, "path": "scale"}},
    {"sampler": 3, "target": {"node": 3, "path": "weights"}},
    {"sampler": 4, "target": {"node": 4, "path": "translation"}},
    {"sampler": 5, "target": {"node": 5, "path": "translation"}},
]
doc = {
    "asset": {"version": "2.0", "generator": "vkwave tests/scenes/make_animated_gltf.py"},
    "extensionsUsed": ["KHR_lights_punctual"],
    "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "color": [1, 1, 1], "intensity": 12000.0}]}},
    "scene": 0,
    "scenes": [{"nodes": list(range(len(nodes)))}],
    "nodes": nodes,
    "meshes": meshes,
    "materials": materials,
    "cameras": [{"type": "perspective", "perspective": {"yfov": math.radians(40), "aspectRatio": 1.5, "znear": 0.01}}],
    "animations": [{"name": "move", "samplers": samplers, "channels": channels}],
    "accessors": accessors,
    "bufferViews": views,
    "buffers": [{"byteLength": len(buf), "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(buf)).decode()}],
}
json.dump(doc, sys.stdout, indent=1)
print()

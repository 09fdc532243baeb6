#!/usr/bin/env python3
"""Writes tests/scenes/cornell.gltf, the built-in Cornell box as an external
glTF file (the radiosity tests check it against the path tracer, as they do
the built-in one):

    vkwave scenes --dump cornell | python3 tests/scenes/make_cornell_gltf.py > tests/scenes/cornell.gltf

One mesh per material, flat normals, pure Lambert materials
(KHR_materials_specular with specularFactor 0), the light's radiance as
emissiveFactor x KHR_materials_emissive_strength, the dump's camera."""
import base64
import json
import math
import struct
import sys

scene = json.load(sys.stdin)
buf = bytearray()
accessors, views, meshes, materials, nodes = [], [], [], [], []


def add(data, count, ty, lo=None, hi=None):
    views.append({"buffer": 0, "byteOffset": len(buf), "byteLength": len(data)})
    buf.extend(data)
    acc = {"bufferView": len(views) - 1, "componentType": 5126, "count": count, "type": ty}
    if lo is not None:
        acc["min"], acc["max"] = lo, hi
    accessors.append(acc)
    return len(accessors) - 1


for m in scene["materials"]:
    tris = m["triangles"]
    if not tris:
        continue
    pos, nrm = [], []
    for a, b, c in tris:
        e1 = [b[i] - a[i] for i in range(3)]
        e2 = [c[i] - a[i] for i in range(3)]
        n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
        ln = math.sqrt(sum(x * x for x in n)) or 1.0
        n = [x / ln for x in n]
        for p in (a, b, c):
            pos.append(p)
            nrm.append(n)
    lo = [min(p[i] for p in pos) for i in range(3)]
    hi = [max(p[i] for p in pos) for i in range(3)]
    pa = add(b"".join(struct.pack("<3f", *p) for p in pos), len(pos), "VEC3", lo, hi)
    na = add(b"".join(struct.pack("<3f", *n) for n in nrm), len(nrm), "VEC3")
    mat = {
        "name": m["name"],
        "pbrMetallicRoughness": {
            "baseColorFactor": m["base_color"] + [m["alpha"]],
            "metallicFactor": m["metallic"],
            "roughnessFactor": m["roughness"],
        },
        "doubleSided": m["double_sided"],
        "extensions": {"KHR_materials_specular": {"specularFactor": m["specular"]}},
    }
    strength = max(m["emission"])
    if strength > 0:
        mat["emissiveFactor"] = [x / strength for x in m["emission"]]
        mat["extensions"]["KHR_materials_emissive_strength"] = {"emissiveStrength": strength}
    materials.append(mat)
    meshes.append({"name": m["name"], "primitives": [{"attributes": {"POSITION": pa, "NORMAL": na},
                                                      "material": len(materials) - 1}]})
    nodes.append({"name": m["name"], "mesh": len(meshes) - 1})

cam = scene["camera"]
eye, target = cam["eye"], cam["target"]
# The camera looks down its -z: the dump's camera looks down +z (yaw 180).
assert abs(target[0] - eye[0]) < 1e-6 and abs(target[1] - eye[1]) < 1e-6 and target[2] > eye[2]
nodes.append({"name": "camera", "camera": 0, "translation": eye, "rotation": [0.0, 1.0, 0.0, 0.0]})
doc = {
    "asset": {"version": "2.0", "generator": "vkwave tests/scenes/make_cornell_gltf.py"},
    "extensionsUsed": ["KHR_materials_specular", "KHR_materials_emissive_strength"],
    "scene": 0,
    "scenes": [{"nodes": list(range(len(nodes)))}],
    "nodes": nodes,
    "meshes": meshes,
    "materials": materials,
    "cameras": [{"type": "perspective", "perspective": {
        "yfov": math.radians(cam["yfov_degrees"]), "aspectRatio": cam["aspect"], "znear": 0.01}}],
    "accessors": accessors,
    "bufferViews": views,
    "buffers": [{"byteLength": len(buf),
                 "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(buf)).decode()}],
}
json.dump(doc, sys.stdout, indent=1)
print()

#!/usr/bin/env python3
"""Writes the hand-made fuzz seeds: tiny glTF meshes (fuzz/data, fuzz/corpus/gltf_fuzz),
a 4x4 PNG texture (fuzz/data) and a scenario naming every kind of file
(fuzz/corpus/scenario_fuzz). The other seeds are copies: scenarios/*.yaml,
golden/*.json, scenarios/data/*.yaml, and `procamsim make-hand --segments 6`
as .glb and .gltf (fuzz/data/hand.glb is the .glb); see fuzz/README.md."""
import base64, json, os, struct, zlib

ROOT = os.path.dirname(os.path.abspath(__file__))


def png(w, h, rgb):
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    raw = b"".join(b"\0" + bytes(rgb) * w for _ in range(h))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def pad4(b, fill=b"\0"):
    return b + fill * (-len(b) % 4)


def triangle(textured=False):
    pos = struct.pack("<9f", 0, 0, 0, 0.1, 0, 0, 0, 0.1, 0)
    idx = pad4(struct.pack("<3H", 0, 1, 2))
    buf = pos + idx
    g = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "translation": [0, 0, 0.01], "scale": [1, 1, 1]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [0.1, 0.1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
        "buffers": [{"byteLength": len(buf)}],
    }
    if textured:
        g["meshes"][0]["primitives"][0]["material"] = 0
        g["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
        g["textures"] = [{"source": 0}]
        g["images"] = [{"uri": "data:image/png;base64," + base64.b64encode(png(2, 2, [200, 100, 50])).decode()}]
    return g, buf


def skinned():
    # Two joints (root, tip), one triangle: vertex 2 follows the tip.
    pos = struct.pack("<9f", 0, 0, 0, 0.02, 0, 0, 0, 0.05, 0)
    joints = struct.pack("<12B", 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0)
    weights = struct.pack("<12f", 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0)
    ibm = struct.pack("<16f", *[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]) + \
        struct.pack("<16f", *[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.04, 0, 1])
    idx = pad4(struct.pack("<3H", 0, 1, 2))
    views, buf = [], b""
    for part, length in ((pos, 36), (joints, 12), (weights, 48), (ibm, 128), (idx, 6)):
        views.append({"buffer": 0, "byteOffset": len(buf), "byteLength": length})
        buf += pad4(part)
    g = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"name": "mesh", "mesh": 0, "skin": 0},
                  {"name": "wrist", "children": [2]},
                  {"name": "index_mcp", "translation": [0, 0.04, 0], "rotation": [0, 0, 0, 1]}],
        "skins": [{"joints": [1, 2], "inverseBindMatrices": 3}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "JOINTS_0": 1, "WEIGHTS_0": 2}, "indices": 4}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [0.02, 0.05, 0]},
            {"bufferView": 1, "componentType": 5121, "count": 3, "type": "VEC4"},
            {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC4"},
            {"bufferView": 3, "componentType": 5126, "count": 2, "type": "MAT4"},
            {"bufferView": 4, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
        "bufferViews": views,
        "buffers": [{"byteLength": len(buf)}],
    }
    return g, buf


def as_gltf(g, buf):
    g = json.loads(json.dumps(g))
    g["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(buf).decode()
    return json.dumps(g, separators=(",", ":")).encode()


def as_glb(g, buf):
    j = pad4(json.dumps(g, separators=(",", ":")).encode(), b" ")
    b = pad4(buf)
    body = struct.pack("<II", len(j), 0x4E4F534A) + j + struct.pack("<II", len(b), 0x004E4942) + b
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def write(rel, data):
    path = os.path.join(ROOT, rel)
    with open(path, "wb") as f:
        f.write(data)


tri = triangle()
write("data/mesh.gltf", as_gltf(*tri))
write("data/texture.png", png(4, 4, [180, 180, 170]))
write("corpus/gltf_fuzz/triangle.gltf", as_gltf(*tri))
write("corpus/gltf_fuzz/triangle.glb", as_glb(*tri))
write("corpus/gltf_fuzz/triangle_textured.gltf", as_gltf(*triangle(textured=True)))
write("corpus/gltf_fuzz/triangle_textured.glb", as_glb(*triangle(textured=True)))
write("corpus/gltf_fuzz/skinned_two_joints.gltf", as_gltf(*skinned()))
write("corpus/gltf_fuzz/skinned_two_joints.glb", as_glb(*skinned()))
write("corpus/scenario_fuzz/files.yaml", b"""\
name: fuzz_files
description: every kind of file a scenario names (data/ is beside the fuzzed file)
experiment: poi_click
seed: 7
world:
  objects:
    - {type: plane, id: 1, size_m: [1.6, 1.2], texture: data/texture.png, albedo: [0.7, 0.7, 0.7]}
    - {type: box, id: 2, size_m: [0.30, 0.20, 0.02], position_m: [0.02, 0.01, 0.01], texture: data/texture.png}
    - {type: mesh, id: 3, file: data/mesh.gltf, scale: 0.5, position_m: [0.2, 0, 0]}
    - {type: disk, id: 4, diameter_m: 0.03, thickness_m: 0.005, segments: 16}
    - {type: sphere, id: 5, radius_m: 0.02, position_m: [-0.2, 0, 0.02], ir_reflectivity: 0.5}
    - {type: cylinder, id: 6, radius_m: 0.02, height_m: 0.04, rotation_deg: [0, 0, 30]}
rig:
  depth_camera: {model: ideal, width: 64, height: 48, fx: 60, position_m: [0, 0, 1.0], look_at_m: [0, 0, 0], up_m: [0, 1, 0]}
  projector: {position_m: [0.12, 0.05, 1.05], look_at_m: [0.02, 0, 0], fx: 1100, fy: 1100, distortion: [0.01, 0, 0, 0, 0]}
trials:
  plate_object_id: 2
  plate_rotation_deg: {normal: {mean: 0, std: 10}}
  hand_scale: {uniform: [0.9, 1.1]}
  touch_trials: 2
  hover_trials: 1
  near_miss_trials: 1
  drag_trials: 1
  calibration_dlt: data/poi_rig_dlt_coplanar.yaml
  hand_gltf: data/hand.glb
  start_pose: fist
  targets: in_turn
  extra_min_pixels: [85]
""")

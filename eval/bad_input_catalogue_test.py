#!/usr/bin/env python3
"""ctest eval/bad_input_catalogue: procamsim given bad input, case by case.

Each case runs the real binary in a fresh directory and must give exit code 2,
exactly one line on stderr that reads like a compiler diagnostic ("FILE:LINE:COL:
error: ..." where the fault is in a file, "procamsim: error: ..." / "--opt:
error: ..." / "PATH: error: ..." otherwise), and leave the directory listing
(names, sizes, modification times) exactly as it was. Two controls first show
that the harness can see success and a written output.

Usage: bad_input_catalogue_test.py PROCAMSIM_BINARY
Prints one line per failing case and "N passed, M failed".
"""
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

REPO = os.environ.get("PROCAMSIM_REPO", os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

SMALL = """name: small
description: small depth scenario
experiment: depth_accuracy
seed: 5
world:
  objects:
    - {type: box, id: 1, size_m: [3, 3, 0.03], position_m: [0, 0, -0.015]}
    - {type: box, id: 2, size_m: [0.1, 0.1, 0.1], position_m: [-0.1, 0, 0.05]}
rig:
  depth_camera: {model: kinect_v1, noise: nguyen2012, position_m: [0, 0, 1], look_at_m: [0, 0, 0]}
trials:
  heights_m: [0.9]
  frames_per_height: 1
"""

POI = """name: poi
experiment: poi_click
seed: 41
world:
  objects:
    - {type: box, id: 1, size_m: [1.6, 1.2, 0.03], position_m: [0, 0, -0.015]}
    - {type: box, id: 2, size_m: [0.30, 0.20, 0.02], position_m: [0.02, 0.01, 0.01]}
rig:
  depth_camera: {model: kinect_v1, position_m: [0, 0, 1.0], look_at_m: [0, 0, 0]}
  projector: {position_m: [0.12, 0.05, 1.05], look_at_m: [0.02, 0, 0], fx: 1100, fy: 1100}
trials:
  plate_object_id: 2
  touch_trials: 1
  hover_trials: 0
  near_miss_trials: 0
"""

GRAY = """name: gray
experiment: calib_procam_graycode
world:
  objects: []
rig:
  projector: {position_m: [0, 0, 1.2], look_at_m: [0, 0, 0]}
  rgb_camera: {position_m: [0.15, 0.02, 1.2], look_at_m: [0.05, 0, 0]}
trials:
  views: 10
  repetitions: 1
  window_half_px: 12
"""

ARUCO = """name: aruco
experiment: aruco_homography
seed: 3
world:
  objects:
    - {type: box, id: 1, size_m: [2, 2, 0.03], position_m: [0, 0, -0.015]}
rig:
  projector: {position_m: [0, 0, 1.2], look_at_m: [0, 0, 0]}
  rgb_camera: {position_m: [0.15, -0.25, 1.1], look_at_m: [0, 0, 0], fx: 600}
trials:
  grid: [8, 6]
"""

TABLE = """name: table
experiment: tabletop_highlight
seed: 2
world:
  objects:
    - {type: box, id: 1, size_m: [1.4, 1.0, 0.03], position_m: [0, 0, -0.015]}
rig:
  depth_camera: {model: kinect_v1, position_m: [0, -0.35, 0.95], look_at_m: [0, 0, 0]}
  projector: {position_m: [0.12, -0.3, 1.0], look_at_m: [0, 0, 0]}
trials:
  scenes: 1
  frames_per_scene: 2
  layout: {objects: [1, 3], region_m: [-0.3, -0.2, 0.3, 0.2]}
"""

HMAP = """name: hmap
experiment: tabletop_heightmap
seed: 2
world:
  objects:
    - {type: box, id: 1, size_m: [1.4, 1.0, 0.03], position_m: [0, 0, -0.015]}
    - {type: plane, id: 2, size_m: [0.297, 0.21], position_m: [-0.19, 0, 0.0002], texture: m.png}
rig:
  depth_camera: {model: kinect_v1, position_m: [0, 0, 1.0], look_at_m: [0, 0, 0]}
  rgb_camera: {position_m: [0.025, 0, 1.0], look_at_m: [0.025, 0, 0], fx: 525}
trials:
  marker_object_id: 2
  camera_heights_m: [0.8]
  scenes_per_height: 1
  frames_per_scene: 2
  layout: {objects: [1, 3], region_m: [0.0, -0.24, 0.33, 0.24]}
"""


FINGERS = """name: fingers
experiment: tabletop_fingertips
seed: 2
world:
  objects:
    - {type: box, id: 1, size_m: [1.4, 1.0, 0.03], position_m: [0, 0, -0.015]}
rig:
  depth_camera: {model: kinect_v1, position_m: [0, 0, 0.9], look_at_m: [0, 0, 0]}
  rgb_camera: {position_m: [0.025, 0, 0.9], look_at_m: [0.025, 0, 0], fx: 525}
trials:
  trials: 4
"""


def hmap(old=None, new=None, extra=""):
    text = HMAP if old is None else sub(HMAP, old, new)
    return {"s.yaml": text + extra, "m.png": black_png(64, 45)}


DLT_HEAD = "%YAML:1.0\n---\ncamera_to_projector_dlt: !!opencv-matrix\n   rows: 3\n   cols: 4\n   dt: d\n   data: [ "


def dlt(values):
    return DLT_HEAD + ", ".join(values) + " ]\n"


def chunk(kind, body):
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


def png(width, height, data=b""):
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(data)) + chunk(b"IEND", b"")


MARKER = "This directory was written by procamsim; procamsim may replace it. Its files:\nmetrics.json\n"


def many_objects(n, extra=""):
    body = "".join("    - {type: cylinder, id: %d, radius_m: 0.01, height_m: 0.01, position_m: [0, 0, 0.5]%s}\n" % (i + 3, extra)
                   for i in range(n))
    return sub(SMALL, "    - {type: box, id: 2", body + "    - {type: box, id: 2")


def black_png(width, height):
    """A valid all-black RGB PNG, compressed as it is made (a few hundred kB even when huge)."""
    z = zlib.compressobj(9)
    row = b"\0" * (1 + 3 * width)
    data = b"".join(z.compress(row) for _ in range(height)) + z.flush()
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", data) + chunk(b"IEND", b"")


def sub(text, old, new):
    assert old in text, (old, text)
    return text.replace(old, new, 1)


def alias_bomb():
    lines = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    for i in range(1, 8):
        lines.append("a%d: &a%d [%s]" % (i, i, ", ".join(["*a%d" % (i - 1)] * 10)))
    return SMALL + "\n".join(lines) + "\n"


# name, files {relative path: str | bytes}, args (S = s.yaml), kind of first line expected:
#   "file" -> "<s.yaml>:L:C: error:" (or "<file>:...") ; "any" -> "...: error: ..." ; and a substring.
CASES = [
    # YAML structure
    ("complex key at top level", {"s.yaml": "[1, 2]: 3\n" + SMALL}, None, "file", "complex keys"),
    ("complex key nested", {"s.yaml": sub(SMALL, "  heights_m:", "  {a: 1}: 2\n  heights_m:")}, None, "file", "complex keys"),
    ("duplicate top-level key", {"s.yaml": SMALL + "seed: 6\n"}, None, "file", "duplicate key 'seed'"),
    ("duplicate nested key", {"s.yaml": sub(SMALL, "frames_per_height: 1", "frames_per_height: 1\n  frames_per_height: 2")}, None, "file", "duplicate key"),
    ("duplicate flow key", {"s.yaml": sub(SMALL, "{model: kinect_v1,", "{model: kinect_v1, model: ideal,")}, None, "file", "duplicate key 'model'"),
    ("two documents", {"s.yaml": SMALL + "---\n" + SMALL}, None, "file", "second YAML document"),
    ("empty file", {"s.yaml": ""}, None, "file", "expected a YAML map"),
    ("top-level list", {"s.yaml": "- 1\n- 2\n"}, None, "file", "expected a YAML map"),
    ("unclosed bracket", {"s.yaml": sub(SMALL, "heights_m: [0.9]", "heights_m: [0.9")}, None, "file", "YAML syntax error"),
    ("tab indentation", {"s.yaml": sub(SMALL, "  heights_m:", "\theights_m:")}, None, "file", "YAML syntax error"),
    ("alias bomb", {"s.yaml": alias_bomb()}, None, "file", "too many YAML nodes"),
    ("deep nesting", {"s.yaml": "a: " + "[" * 20000 + "]" * 20000 + "\n"}, None, "file", "error"),
    ("file over 16 MiB", {"s.yaml": SMALL + "#" * (17 << 20) + "\n"}, None, "any", "larger than 16 MiB"),
    ("binary garbage", {"s.yaml": bytes(range(256)) * 8}, None, "any", "error"),
    ("missing scenario file", {}, ["run", "nothere.yaml", "--out", "o"], "any", "no such scenario file"),
    ("scenario is a directory", {"d/x": "x"}, ["run", "d", "--out", "o"], "any", "no such scenario file"),
    # keys and values
    ("unknown top-level key", {"s.yaml": SMALL + "seeed: 3\n"}, None, "file", "did you mean 'seed'"),
    ("unknown trials key", {"s.yaml": sub(SMALL, "frames_per_height", "frames_per_hieght")}, None, "file", "did you mean 'frames_per_height'"),
    ("unknown experiment", {"s.yaml": sub(SMALL, "experiment: depth_accuracy", "experiment: depth_acuracy")}, None, "file", "unknown experiment 'depth_acuracy' (did you mean 'depth_accuracy'? known: depth_accuracy, "),
    ("missing experiment", {"s.yaml": sub(SMALL, "experiment: depth_accuracy\n", "")}, None, "file", "missing required key 'experiment'"),
    ("missing name", {"s.yaml": sub(SMALL, "name: small\n", "")}, None, "file", "missing required key 'name'"),
    ("name with a slash", {"s.yaml": sub(SMALL, "name: small", "name: ../evil")}, None, "file", "letters, digits"),
    ("seed negative", {"s.yaml": sub(SMALL, "seed: 5", "seed: -1")}, None, "file", "expected an integer in [0"),
    ("seed fractional", {"s.yaml": sub(SMALL, "seed: 5", "seed: 1.5")}, None, "file", "expected an integer"),
    ("seed 2^64", {"s.yaml": sub(SMALL, "seed: 5", "seed: 18446744073709551616")}, None, "file", "expected an integer"),
    ("heights_m not a list", {"s.yaml": sub(SMALL, "heights_m: [0.9]", "heights_m: 0.9")}, None, "file", "expected a list of numbers"),
    ("heights_m negative", {"s.yaml": sub(SMALL, "heights_m: [0.9]", "heights_m: [-0.9]")}, None, "file", "(0, 100] metres"),
    ("heights_m huge", {"s.yaml": sub(SMALL, "heights_m: [0.9]", "heights_m: [1e308]")}, None, "file", "(0, 100] metres"),
    ("heights_m nan", {"s.yaml": sub(SMALL, "heights_m: [0.9]", "heights_m: [.nan]")}, None, "file", "finite number"),
    ("heights_m inf", {"s.yaml": sub(SMALL, "heights_m: [0.9]", "heights_m: [.inf]")}, None, "file", "finite number"),
    ("frames_per_height zero", {"s.yaml": sub(SMALL, "frames_per_height: 1", "frames_per_height: 0")}, None, "file", "expected an integer in [1"),
    ("frames_per_height word", {"s.yaml": sub(SMALL, "frames_per_height: 1", "frames_per_height: one")}, None, "file", "expected an integer"),
    ("fx 1e-300", {"s.yaml": sub(SMALL, "{model: kinect_v1,", "{model: kinect_v1, fx: 1e-300,")}, None, "file", "'fx'"),
    ("fx negative", {"s.yaml": sub(SMALL, "{model: kinect_v1,", "{model: kinect_v1, fx: -580,")}, None, "file", "'fx'"),
    ("cx 1e300", {"s.yaml": sub(SMALL, "{model: kinect_v1,", "{model: kinect_v1, cx: 1e300,")}, None, "file", "'cx'"),
    ("width zero", {"s.yaml": sub(SMALL, "{model: kinect_v1,", "{model: kinect_v1, width: 0,")}, None, "file", "'width'"),
    ("width fractional", {"s.yaml": sub(SMALL, "{model: kinect_v1,", "{model: kinect_v1, width: 640.5,")}, None, "file", "expected an integer"),
    ("16384x16384 depth camera", {"s.yaml": sub(SMALL, "{model: kinect_v1,", "{model: kinect_v1, width: 16384, height: 16384, fx: 9000,")}, None, "file", "GiB per frame"),
    ("16384x16384 rgb camera", {"s.yaml": sub(ARUCO, "fx: 600}", "fx: 9000, width: 16384, height: 16384}")}, None, "file", "GiB per frame"),
    ("distortion four values", {"s.yaml": sub(SMALL, "{model: kinect_v1,", "{model: kinect_v1, distortion: [0, 0, 0, 0],")}, None, "file", "expected at least 5 numbers"),
    ("distortion k1 1e6", {"s.yaml": sub(SMALL, "{model: kinect_v1,", "{model: kinect_v1, distortion: [1e6, 0, 0, 0, 0],")}, None, "file", "within +-100"),
    ("sensor at 1e18 m", {"s.yaml": sub(SMALL, "position_m: [0, 0, 1],", "position_m: [0, 0, 1e18],")}, None, "file", "within +-1000 m"),
    ("projector at 1e18 m", {"s.yaml": sub(POI, "{position_m: [0.12, 0.05, 1.05]", "{position_m: [0.12, 0.05, 1e18]")}, None, "file", "within +-1000 m"),
    ("look_at equals position", {"s.yaml": sub(SMALL, "look_at_m: [0, 0, 0]}", "look_at_m: [0, 0, 1]}")}, None, "file", "must differ from position_m"),
    ("up parallel to view", {"s.yaml": sub(SMALL, "look_at_m: [0, 0, 0]}", "look_at_m: [0, 0, 0], up_m: [0, 0, 1]}")}, None, "file", "parallel to the viewing direction"),
    ("up zero", {"s.yaml": sub(SMALL, "look_at_m: [0, 0, 0]}", "look_at_m: [0, 0, 0], up_m: [0, 0, 0]}")}, None, "file", "non-zero"),
    ("object type typo", {"s.yaml": sub(SMALL, "{type: box, id: 2", "{type: bx, id: 2")}, None, "file", "did you mean 'box'"),
    ("object id zero", {"s.yaml": sub(SMALL, "id: 2,", "id: 0,")}, None, "file", "'id'"),
    ("object id reserved for experiments", {"s.yaml": sub(SMALL, "id: 2,", "id: 60003,")}, None, "file", "[1, 59999]"),
    ("object id twice", {"s.yaml": sub(SMALL, "id: 2,", "id: 1,")}, None, "file", "id used twice"),
    ("box size negative", {"s.yaml": sub(SMALL, "size_m: [0.1, 0.1, 0.1]", "size_m: [0.1, -0.1, 0.1]")}, None, "file", "positive sizes"),
    ("object at 1e18 m", {"s.yaml": sub(SMALL, "position_m: [-0.1, 0, 0.05]", "position_m: [-0.1, 0, 1e18]")}, None, "file", "within +-1000 m"),
    ("plane with one size", {"s.yaml": sub(SMALL, "{type: box, id: 2, size_m: [0.1, 0.1, 0.1]", "{type: plane, id: 2, size_m: [0.1]")}, None, "file", "size_m"),
    ("albedo above one", {"s.yaml": sub(SMALL, "id: 2,", "id: 2, albedo: [2, 0, 0],")}, None, "file", "[0, 1]"),
    ("texture missing", {"s.yaml": sub(SMALL, "id: 2,", "id: 2, texture: nothere.png,")}, None, "file", "no such file"),
    ("texture a directory", {"s.yaml": sub(SMALL, "id: 2,", "id: 2, texture: d,"), "d/x": "x"}, None, "file", "is not a file"),
    ("texture corrupt", {"s.yaml": sub(SMALL, "id: 2,", "id: 2, texture: t.png,"), "t.png": b"\x89PNG\r\n\x1a\nnot really"}, None, "file", "cannot read image"),
    ("texture truncated", {"s.yaml": sub(SMALL, "id: 2,", "id: 2, texture: t.png,"), "t.png": png(64, 64, b"\0" * 100)[:60]}, None, "file", "cannot read image"),
    ("texture header 100000x100000", {"s.yaml": sub(SMALL, "id: 2,", "id: 2, texture: t.png,"), "t.png": png(100000, 100000, b"\0" * 1000)}, None, "file", "t.png"),
    ("texture decompression bomb 16000x16000", {"s.yaml": sub(SMALL, "id: 2,", "id: 2, texture: t.png,"), "t.png": png(16000, 16000, b"\0" * 4000)}, None, "file", "limited to 8192x8192"),
    ("texture on a sphere", {"s.yaml": sub(SMALL, "{type: box, id: 2, size_m: [0.1, 0.1, 0.1]", "{type: sphere, id: 2, texture: t.png")}, None, "file", "only planes and boxes"),
    ("mesh missing", {"s.yaml": sub(SMALL, "{type: box, id: 2, size_m: [0.1, 0.1, 0.1]", "{type: mesh, id: 2, file: nothere.glb")}, None, "file", "cannot load mesh"),
    ("mesh corrupt glb", {"s.yaml": sub(SMALL, "{type: box, id: 2, size_m: [0.1, 0.1, 0.1]", "{type: mesh, id: 2, file: m.glb"), "m.glb": b"glTF\x02\x00\x00\x00garbage"}, None, "file", "cannot load mesh"),
    ("mesh json garbage", {"s.yaml": sub(SMALL, "{type: box, id: 2, size_m: [0.1, 0.1, 0.1]", "{type: mesh, id: 2, file: m.gltf"), "m.gltf": "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [{\"primitives\": [{\"attributes\": {\"POSITION\": 7}}]}]}"}, None, "file", "cannot load mesh"),
    ("depth model typo", {"s.yaml": sub(SMALL, "model: kinect_v1", "model: kinect_v3")}, None, "file", "did you mean 'kinect_v1'"),
    ("ideal model with noise", {"s.yaml": sub(SMALL, "model: kinect_v1", "model: ideal")}, None, "file", "the ideal model has no noise"),
    ("max range below min range", {"s.yaml": sub(SMALL, "{model: kinect_v1,", "{model: kinect_v1, min_range_m: 2, max_range_m: 1,")}, None, "file", "max_range_m"),
    ("no depth camera for depth_accuracy", {"s.yaml": sub(SMALL, "  depth_camera: {model: kinect_v1, noise: nguyen2012,", "  projector: {")}, None, "file", "needs rig.depth_camera"),
    ("frontal plane out of range", {"s.yaml": SMALL + "  frontal_plane_distances_m: [1e300]\n"}, None, "file", "(0, 100] metres"),
    ("calibration_dlt with nan", {"s.yaml": POI + "  calibration_dlt: d.yaml\n", "d.yaml": dlt([".nan"] + ["0.1"] * 11)}, None, "file", "non-finite"),
    ("calibration_dlt all zeros", {"s.yaml": POI + "  calibration_dlt: d.yaml\n", "d.yaml": dlt(["0"] * 12)}, None, "file", "degenerate"),
    ("calibration_dlt rank 2", {"s.yaml": POI + "  calibration_dlt: d.yaml\n", "d.yaml": dlt(["1", "0", "0", "0", "2", "0", "0", "0", "0", "0", "0", "1"])}, None, "file", "degenerate"),
    ("calibration_dlt missing", {"s.yaml": POI + "  calibration_dlt: d.yaml\n"}, None, "file", "cannot read"),
    ("detector typo", {"s.yaml": POI + "  detectors: [poi, wilsn2010]\n"}, None, "file", "did you mean 'wilson2010'"),
    ("detector label typo", {"s.yaml": POI + "  detectors: [{wilson2010: {}, lable: w}]\n"}, None, "file", "did you mean 'label'"),
    ("detector duplicate label", {"s.yaml": POI + "  detectors: [poi, poi]\n"}, None, "file", "a second detector labelled 'poi'"),
    ("detector bad label", {"s.yaml": POI + "  detectors: [{poi: {}, label: a.b}]\n"}, None, "file", "must be 1-64 of a-z"),
    ("detector option out of range", {"s.yaml": POI + "  detectors: [{wilson2010: {near_mm: 1}}]\n"}, None, "file", "'near_mm'"),
    ("too many detectors", {"s.yaml": POI + "  detectors: [" + ", ".join("{poi: {}, label: p%d}" % i for i in range(65)) + "]\n"}, None, "file", "at most 64 detectors"),
    ("extra_min_pixels without poi first", {"s.yaml": POI + "  extra_min_pixels: [85]\n  detectors: [wilson2010]\n"}, None, "file", "applies to the poi detector"),
    ("external without command", {"s.yaml": POI + "  detectors: [{external: {}}]\n"}, None, "file", "command"),
    ("score missing events", {"s.yaml": POI}, ["score", "s.yaml", "--events", "nothere.jsonl"], "any", "no such file"),
    ("score garbage events", {"s.yaml": POI, "e.jsonl": "hello\n"}, ["score", "s.yaml", "--events", "e.jsonl"], "any", "expected one JSON object per line"),
    ("calibration_dlt corrupt", {"s.yaml": POI + "  calibration_dlt: d.yaml\n", "d.yaml": "%YAML:1.0\n---\nfoo: [1, 2\n"}, None, "file", "cannot read"),
    ("calibration_dlt wrong shape", {"s.yaml": POI + "  calibration_dlt: d.yaml\n", "d.yaml": DLT_HEAD.replace("rows: 3", "rows: 2").replace("cols: 4", "cols: 2") + "1, 2, 3, 4 ]\n"}, None, "file", "cannot read"),
    ("hand_gltf missing", {"s.yaml": POI + "  hand_gltf: h.glb\n"}, None, "file", "cannot load skinned hand"),
    ("hand_gltf not a hand", {"s.yaml": POI + "  hand_gltf: h.glb\n", "h.glb": b"glTF\x02\x00\x00\x00\x14\x00\x00\x00"}, None, "file", "hand_gltf"),
    ("poi with no trials", {"s.yaml": sub(POI, "touch_trials: 1", "touch_trials: 0")}, None, "file", "at least one trial"),
    ("poi near miss at the contact threshold", {"s.yaml": sub(POI, "  near_miss_trials: 0", "  near_miss_trials: 1\n  near_miss_height_m: 0.005\n  contact_threshold_mm: 5")}, None, "file", "a near miss must stay above the contact threshold"),
    ("poi near miss on the plate", {"s.yaml": sub(POI, "  near_miss_trials: 0", "  near_miss_trials: 1\n  near_miss_height_m: {uniform: [0, 0.002]}")}, None, "file", "a near miss must stay above the contact threshold (contact_threshold_mm 1); its lowest height is 0 mm"),
    ("poi hover below the contact threshold", {"s.yaml": sub(POI, "  hover_trials: 0", "  hover_trials: 1\n  hover_height_m: 0.005\n  near_miss_height_m: 0.03\n  contact_threshold_mm: 20")}, None, "file", "a hover must stay above the contact threshold"),
    ("poi latency bound negative", {"s.yaml": POI + "  latency_bound_ms: -1\n"}, None, "file", "latency_bound_ms"),
    ("poi latency queue 0", {"s.yaml": POI + "  latency: {queue_frames: 0}\n"}, None, "file", "queue_frames"),
    ("poi latency measured with processing_ms", {"s.yaml": POI + "  latency: {processing: measured, processing_ms: 5}\n"}, None, "file", "applies to processing: modelled"),
    ("poi latency processing typo", {"s.yaml": POI + "  latency: {processing: fast}\n"}, None, "file", "modelled"),
    ("projector lag negative", {"s.yaml": sub(POI, "fx: 1100, fy: 1100}", "fx: 1100, fy: 1100, input_lag_ms: -3}")}, None, "file", "input_lag_ms"),
    ("projector scanout typo", {"s.yaml": sub(POI, "fx: 1100, fy: 1100}", "fx: 1100, fy: 1100, scanout: progresive}")}, None, "file", "progressive"),
    ("observer with auto exposure", {"s.yaml": sub(POI, "trials:\n", "  rgb_camera: {fps: 120, position_m: [-0.35, -0.45, 0.75], look_at_m: [0.02, 0.01, 0.02]}\ntrials:\n")}, None, "file", "fixed exposure"),
    ("observer slower than the projector", {"s.yaml": sub(POI, "trials:\n", "  rgb_camera: {fps: 30, auto_exposure: false, exposure_s: 0.004, position_m: [-0.35, -0.45, 0.75], look_at_m: [0.02, 0.01, 0.02]}\ntrials:\n")}, None, "file", "refresh rate"),
    ("observer exposure longer than a frame", {"s.yaml": sub(POI, "trials:\n", "  rgb_camera: {fps: 120, auto_exposure: false, exposure_s: 0.1, position_m: [-0.35, -0.45, 0.75], look_at_m: [0.02, 0.01, 0.02]}\ntrials:\n")}, None, "file", "frame period"),
    ("observer looking away", {"s.yaml": sub(POI, "trials:\n", "  rgb_camera: {fps: 120, auto_exposure: false, exposure_s: 0.004, position_m: [-0.35, -0.45, 0.75], look_at_m: [-1, -2, 1.5]}\ntrials:\n")}, None, "file", "latency observer"),
    ("observer ambient without observer", {"s.yaml": POI + "  observer_ambient: office\n"}, None, "file", "no rgb_camera"),
    ("user retap inside contact", {"s.yaml": POI + "  user: {retap_height_m: 0.0005}\n"}, None, "file", "retap_height_m"),
    ("user retap below a raised threshold", {"s.yaml": POI + "  contact_threshold_mm: 40\n  hover_height_m: {uniform: [0.05, 0.15]}\n  near_miss_height_m: {uniform: [0.045, 0.048]}\n"}, None, "file", "retap_height_m"),
    ("user keys without reacting", {"s.yaml": POI + "  user: {reacts: false, attempts: 5}\n"}, None, "file", "reacts: true"),
    ("user reaction 20 ms", {"s.yaml": POI + "  user: {reaction_ms: 20}\n"}, None, "file", "[100, 1000]"),
    ("user attempts 0", {"s.yaml": POI + "  user: {attempts: 0}\n"}, None, "file", "attempts"),
    ("poi plate not a box", {"s.yaml": sub(POI, "plate_object_id: 2", "plate_object_id: 7")}, None, "file", "no box"),
    ("uniform reversed", {"s.yaml": POI + "  hand_scale: {uniform: [1.2, 0.8]}\n"}, None, "file", "low <= high"),
    ("unknown distribution", {"s.yaml": POI + "  hand_scale: {gauss: [1, 0.1]}\n"}, None, "file", "expected a number, {uniform"),
    ("distribution out of range", {"s.yaml": POI + "  hand_scale: {uniform: [0.8, 9]}\n"}, None, "file", "expected values in [0.3, 2.5]"),
    ("aruco grid 1e9", {"s.yaml": sub(ARUCO, "grid: [8, 6]", "grid: [1e9, 6]")}, None, "file", "[1, 1000]"),
    ("offplane height 1e308", {"s.yaml": ARUCO + "  offplane_heights_mm: [1e308]\n"}, None, "file", "(0, 1000] millimetres"),
    ("rgb samples 100", {"s.yaml": sub(ARUCO, "fx: 600}", "fx: 600, samples_per_axis: 100}")}, None, "file", "'samples_per_axis'"),
    # command line
    ("--seed -1", {"s.yaml": SMALL}, ["run", "s.yaml", "--out", "o", "--seed", "-1"], "any", "[0, 9223372036854775807]"),
    ("--seed 2^64", {"s.yaml": SMALL}, ["run", "s.yaml", "--out", "o", "--seed", "18446744073709551616"], "any", "[0, 9223372036854775807]"),
    ("--seed word", {"s.yaml": SMALL}, ["run", "s.yaml", "--out", "o", "--seed", "abc"], "any", "--seed"),
    ("render --frames -1", {"s.yaml": SMALL}, ["render", "s.yaml", "--out", "o", "--frames", "-1"], "any", "[0, 9999999]"),
    ("--threads 0", {"s.yaml": SMALL}, ["--threads", "0", "run", "s.yaml", "--out", "o"], "any", "--threads"),
    ("unknown command", {"s.yaml": SMALL}, ["rnu", "s.yaml"], "any", "did you mean 'run'"),
    ("unknown command after a global flag", {"s.yaml": SMALL}, ["--threads", "1", "rendr", "s.yaml"], "any", "did you mean 'render'"),
    ("run without --out", {"s.yaml": SMALL}, ["run", "s.yaml"], "any", "--out is required"),
    ("unknown option", {"s.yaml": SMALL}, ["run", "s.yaml", "--out", "o", "--bogus"], "any", "error"),
    # outputs that are not procamsim's
    ("--out .", {"s.yaml": SMALL}, ["run", "s.yaml", "--out", "."], "any", "current directory"),
    ("--out ..", {"s.yaml": SMALL}, ["run", "s.yaml", "--out", ".."], "any", "current directory"),
    ("--out the scenario file", {"s.yaml": SMALL}, ["run", "s.yaml", "--out", "s.yaml"], "any", "input of this run"),
    ("--out the scenario's directory", {"in/s.yaml": SMALL}, ["run", "in/s.yaml", "--out", "in"], "any", "input of this run"),
    ("--out an existing file", {"s.yaml": SMALL, "f.txt": "user data"}, ["run", "s.yaml", "--out", "f.txt"], "any", "not a directory"),
    ("--out a foreign directory", {"s.yaml": SMALL, "mine/a.txt": "user data"}, ["run", "s.yaml", "--out", "mine"], "any", "did not write"),
    ("--out /", {"s.yaml": SMALL}, ["run", "s.yaml", "--out", "/"], "any", "root directory"),
    ("--out unwritable", {"s.yaml": SMALL}, ["run", "s.yaml", "--out", "/proc/procamsim_x"], "any", "cannot write here"),
    ("--out under a file", {"s.yaml": SMALL, "f.txt": "user data"}, ["run", "s.yaml", "--out", "f.txt/o"], "any", "cannot write here"),
    ("render --out .", {"s.yaml": SMALL}, ["render", "s.yaml", "--out", "."], "any", "current directory"),
    ("render --out a foreign directory", {"s.yaml": SMALL, "mine/a.txt": "user data"}, ["render", "s.yaml", "--out", "mine"], "any", "did not write"),
    ("regress --junit unwritable", {"sc/small.yaml": SMALL, "g/small.json": '{"scenario": "small", "metrics": {"min_valid_fraction": {"value": 1, "tol_abs": 1}}}'}, ["regress", "--golden", "g", "--scenarios", "sc", "--junit", "/proc/x/j.xml"], "any", "refusing to write"),
    ("regress --junit foreign file", {"sc/small.yaml": SMALL, "g/small.json": '{"scenario": "small", "metrics": {"min_valid_fraction": {"value": 1, "tol_abs": 1}}}', "j.xml": "<mine/>"}, ["regress", "--golden", "g", "--scenarios", "sc", "--junit", "j.xml"], "any", "not written by procamsim"),
    ("regress golden not JSON", {"sc/small.yaml": SMALL, "g/small.json": "{not json"}, ["regress", "--golden", "g", "--scenarios", "sc"], "any", "not valid JSON"),
    ("regress golden without scenario", {"sc/small.yaml": SMALL, "g/other.json": '{"scenario": "other", "metrics": {"x": {"value": 1, "tol_abs": 1}}}'}, ["regress", "--golden", "g", "--scenarios", "sc"], "any", "no "),
    ("regress golden bad tolerance", {"sc/small.yaml": SMALL, "g/small.json": '{"scenario": "small", "metrics": {"x": {"value": 1, "tol_abs": -1}}}'}, ["regress", "--golden", "g", "--scenarios", "sc"], "any", "tol_abs"),
    ("--out holds the run's calibration_dlt", {"s.yaml": POI + "  calibration_dlt: cal/dlt.yaml\n", "cal/.procamsim-output": MARKER, "cal/metrics.json": "{}", "cal/dlt.yaml": dlt(["1", "0", "0", "0", "0", "1", "0", "0", "0", "0", "0", "1"])}, ["run", "s.yaml", "--out", "cal"], "any", "input of this run"),
    ("--out holds the run's texture", {"s.yaml": sub(SMALL, "id: 2,", "id: 2, texture: o/t.png,"), "o/.procamsim-output": MARKER, "o/metrics.json": "{}", "o/t.png": png(4, 4, b"\0" * 52)}, None, "any", "input of this run"),
    ("--out procamsim's output with a user file added", {"s.yaml": SMALL, "o/.procamsim-output": MARKER, "o/metrics.json": "{}", "o/notes.txt": "user data"}, None, "any", "holds 'notes.txt'"),
    ("texture 8193 pixels wide", {"s.yaml": sub(SMALL, "id: 2,", "id: 2, texture: t.png,"), "t.png": png(8193, 2, b"\0" * 100)}, None, "file", "limited to 8192x8192"),
    ("heights naming the same metric", {"s.yaml": sub(SMALL, "heights_m: [0.9]", "heights_m: [0.9, 0.9]")}, None, "file", "would both name metrics"),
    ("ambient level 300000 lx", {"s.yaml": ARUCO.replace("experiment: aruco_homography", "experiment: aruco_ambient").replace("  grid: [8, 6]\n", "  ambient_levels: [office, 300000]\n")}, None, "file", "[0, 200000] lux"),
    ("ambient level 7000 twice", {"s.yaml": ARUCO.replace("experiment: aruco_homography", "experiment: aruco_ambient").replace("  grid: [8, 6]\n", "  ambient_levels: [7000, 7000.0]\n")}, None, "file", "given twice"),
    ("ambient level typo", {"s.yaml": ARUCO.replace("experiment: aruco_homography", "experiment: aruco_ambient").replace("  grid: [8, 6]\n", "  ambient_levels: [ofice]\n")}, None, "file", "did you mean 'office'"),
    ("sun trials without world.sun", {"s.yaml": ARUCO.replace("experiment: aruco_homography", "experiment: aruco_ambient").replace("  grid: [8, 6]\n", "  ambient_levels: [office]\n  sun: {trials: 2}\n")}, None, "file", "needs world.sun"),
    ("sun behind its window", {"s.yaml": ARUCO.replace("rig:\n", "  sun: {azimuth_deg: 0, window: {centre_m: [-1.5, 0, 0.7], facing_deg: 0}}\nrig:\n", 1)}, None, "file", "behind this window"),
    ("sun illuminance 1e6", {"s.yaml": ARUCO.replace("rig:\n", "  sun: {illuminance_lux: 1e6}\nrig:\n", 1)}, None, "file", "'illuminance_lux'"),
    ("sun unknown key", {"s.yaml": ARUCO.replace("rig:\n", "  sun: {elevation: 30}\nrig:\n", 1)}, None, "file", "unknown key"),
    ("lamp without a position", {"s.yaml": ARUCO.replace("rig:\n", "  lamps: [{intensity_cd: 100}]\nrig:\n", 1)}, None, "file", "position_m"),
    ("lamp intensity negative", {"s.yaml": ARUCO.replace("rig:\n", "  lamps: [{position_m: [0, 0, 1], intensity_cd: -1}]\nrig:\n", 1)}, None, "file", "'intensity_cd'"),
    ("17 lamps", {"s.yaml": ARUCO.replace("rig:\n", "  lamps: [" + ", ".join(["{position_m: [0, 0, 1]}"] * 17) + "]\nrig:\n", 1)}, None, "file", "at most 16 lamps"),
    ("distortion p1 0.5 cannot be undistorted", {"s.yaml": ARUCO.replace("fx: 600}", "fx: 600, distortion: [0, 0, 0.5, 0, 0]}")}, None, "file", "cannot be undistorted"),
    ("thin_prism 0.5 cannot be undistorted", {"s.yaml": ARUCO.replace("fx: 600}", "fx: 600, thin_prism: [0.5, 0, 0, 0]}")}, None, "file", "cannot be undistorted"),
    ("projector tangential 1", {"s.yaml": ARUCO.replace("look_at_m: [0, 0, 0]}\n  rgb", "look_at_m: [0, 0, 0], distortion: [0, 0, 1, 0, 0]}\n  rgb")}, None, "file", "cannot be undistorted"),
    ("sun trials behind the window", {"s.yaml": ARUCO.replace("experiment: aruco_homography", "experiment: aruco_ambient").replace("rig:\n", "  sun: {azimuth_deg: 180, window: {centre_m: [-1.5, 0, 0.7], facing_deg: 0}}\nrig:\n", 1).replace("  grid: [8, 6]\n", "  ambient_levels: [office]\n  sun: {trials: 1, azimuth_deg: 0}\n")}, None, "file", "in front of the window"),
    ("sun trials spanning the wall", {"s.yaml": ARUCO.replace("experiment: aruco_homography", "experiment: aruco_ambient").replace("rig:\n", "  sun: {azimuth_deg: 180, window: {centre_m: [-1.5, 0, 0.7], facing_deg: 0}}\nrig:\n", 1).replace("  grid: [8, 6]\n", "  ambient_levels: [office]\n  sun: {trials: 1, azimuth_deg: {uniform: [60, 300]}}\n")}, None, "file", "in front of the window"),
    ("sun trials with a dark sun", {"s.yaml": ARUCO.replace("experiment: aruco_homography", "experiment: aruco_ambient").replace("rig:\n", "  sun: {illuminance_lux: 0}\nrig:\n", 1).replace("  grid: [8, 6]\n", "  ambient_levels: [office]\n  sun: {trials: 1}\n")}, None, "file", "illuminance_lux above 0"),
    ("one level under two names", {"s.yaml": ARUCO.replace("experiment: aruco_homography", "experiment: aruco_ambient").replace("  grid: [8, 6]\n", "  ambient_levels: [office, 400]\n")}, None, "file", "given twice"),
    ("30001 ambient levels", {"s.yaml": ARUCO.replace("experiment: aruco_homography", "experiment: aruco_ambient").replace("  grid: [8, 6]\n", "  ambient_levels: [" + ", ".join(str(i) for i in range(30001)) + "]\n")}, None, "file", "at most 20000 levels"),
    ("sun in a depth-only scenario", {"s.yaml": sub(SMALL, "rig:\n", "  sun: {}\nrig:\n")}, None, "file", "no rgb_camera"),
    ("specular 2", {"s.yaml": ARUCO.replace("position_m: [0, 0, -0.015]}", "position_m: [0, 0, -0.015], specular: 2}")}, None, "file", "'specular'"),
    ("ae_metering typo", {"s.yaml": ARUCO.replace("fx: 600}", "fx: 600, ae_metering: average}")}, None, "file", "ae_metering"),
    ("rolling_shutter above a frame", {"s.yaml": ARUCO.replace("fx: 600}", "fx: 600, rolling_shutter: 1.5}")}, None, "file", "rolling_shutter"),
    ("rolling_shutter negative", {"s.yaml": ARUCO.replace("fx: 600}", "fx: 600, rolling_shutter: -0.1}")}, None, "file", "rolling_shutter"),
    ("rolling_shutter not a number", {"s.yaml": ARUCO.replace("fx: 600}", "fx: 600, rolling_shutter: fast}")}, None, "file", "rolling_shutter"),
    ("spot beam too wide", {"s.yaml": ARUCO.replace("rig:\n", "  lamps: [{position_m: [0.5, 0.3, 1.5], beam_deg: 200}]\nrig:\n")}, None, "file", "beam_deg"),
    ("spot aimed at itself", {"s.yaml": ARUCO.replace("rig:\n", "  lamps: [{position_m: [0.5, 0.3, 1.5], beam_deg: 40, aim_m: [0.5, 0.3, 1.5]}]\nrig:\n")}, None, "file", "aim_m"),
    ("spot aim without a beam", {"s.yaml": ARUCO.replace("rig:\n", "  lamps: [{position_m: [0.5, 0.3, 1.5], aim_m: [0, 0, 0]}]\nrig:\n")}, None, "file", "beam_deg"),
    ("motion_blur not a bool", {"s.yaml": ARUCO.replace("fx: 600}", "fx: 600, motion_blur: 2}")}, None, "file", "motion_blur"),
    ("thin_prism three values", {"s.yaml": ARUCO.replace("fx: 600}", "fx: 600, thin_prism: [0, 0, 0]}")}, None, "file", "thin_prism"),
    ("thin_prism s1 5", {"s.yaml": ARUCO.replace("fx: 600}", "fx: 600, thin_prism: [5, 0, 0, 0]}")}, None, "file", "within +-1"),
    ("ambient level twice", {"s.yaml": ARUCO.replace("experiment: aruco_homography", "experiment: aruco_ambient").replace("  grid: [8, 6]\n", "  ambient_levels: [office, office]\n")}, None, "file", "given twice"),
    ("regress golden duplicate key", {"sc/small.yaml": SMALL, "g/small.json": '{"scenario": "small", "metrics": {"worst_mean_abs_error_mm": {"value": 1, "tol_abs": 1}, "worst_mean_abs_error_mm": {"value": 2, "tol_abs": 1}}}'}, ["regress", "--golden", "g", "--scenarios", "sc"], "any", "duplicate key"),
    ("regress golden with no metrics", {"sc/small.yaml": SMALL, "g/small.json": '{"scenario": "small", "metrics": {}}'}, ["regress", "--golden", "g", "--scenarios", "sc"], "any", "no metrics"),
    ("recursive alias", {"s.yaml": "a: &a [*a]\n" + SMALL}, None, "file", "nested more than 200 levels"),
    ("normal without std", {"s.yaml": POI + "  hand_scale: {normal: {mean: 1}}\n"}, None, "file", "needs its std"),
    ("empty name", {"s.yaml": sub(SMALL, "name: small", "name: ''")}, None, "file", "must not be empty"),
    ("key with a newline", {"s.yaml": SMALL + '"bad\\nkey": 1\n'}, None, "file", "unknown key"),
    ("fps 4.9e-324", {"s.yaml": sub(SMALL, "{model: kinect_v1,", "{model: kinect_v1, fps: 4.9e-324,")}, None, "file", "'fps'"),
    ("mesh vertex at 1e20 m", {"s.yaml": sub(SMALL, "{type: box, id: 2, size_m: [0.1, 0.1, 0.1]", "{type: mesh, id: 2, file: m.gltf"), "m.gltf": '{"asset": {"version": "2.0"}, "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,' + __import__("base64").b64encode(struct.pack("<9f", -1e20, -1e20, 0.05, 1e20, -1e20, 0.05, 0, 1e20, 0.05)).decode() + '"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [-1e20, -1e20, 0.05], "max": [1e20, 1e20, 0.05]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0}'}, None, "file", "beyond +-1000 m"),
    ("10001 objects", {"s.yaml": many_objects(10001)}, None, "file", "more than 10000 objects"),
    ("1300 cylinders of 4096 segments", {"s.yaml": many_objects(1300, ", segments: 4096")}, None, "file", "triangles, over the budget"),
    ("ten 8192x8192 textures", dict([("s.yaml", many_objects(10).replace("{type: cylinder,", "{type: plane, size_m: [0.1, 0.1], texture: t.png,").replace(" radius_m: 0.01, height_m: 0.01,", ""))] + [("t.png", black_png(8192, 8192))]), None, "file", "more than 8192 x 8192 texels together"),
    ("a user's .o.old-DIGITS kept on bad input", {"s.yaml": "name: [\n", ".o.old-20240101/my.txt": "backup"}, None, "file", "YAML syntax error"),
    ("regress two goldens, one scenario", {"sc/small.yaml": SMALL, "g/a.json": '{"scenario": "small", "metrics": {"min_valid_fraction": {"value": 1, "tol_abs": 1}}}', "g/b.json": '{"scenario": "small", "metrics": {"min_valid_fraction": {"value": 1, "tol_abs": 1}}}'}, ["regress", "--golden", "g", "--scenarios", "sc"], "any", "one golden per scenario"),
    ("regress --junit a file that quotes procamsim's XML", {"sc/small.yaml": SMALL, "g/small.json": '{"scenario": "small", "metrics": {"min_valid_fraction": {"value": 1, "tol_abs": 1}}}', "notes.md": '# CI log\n<testsuites name="procamsim regress" tests="1">\n'}, ["regress", "--golden", "g", "--scenarios", "sc", "--junit", "notes.md"], "any", "not written by procamsim"),
    ("make-hand over a glTF that mentions procamsim", {"scan.gltf": '{"asset": {"version": "2.0", "generator": "Blender", "copyright": "scanned for procamsim tests"}, "scenes": []}'}, ["make-hand", "--out", "scan.gltf"], "any", "not written by procamsim"),
    ("ArUco markers larger than the projector", {"s.yaml": sub(ARUCO, "{position_m: [0, 0, 1.2], look_at_m: [0, 0, 0]}", "{position_m: [0, 0, 1.2], look_at_m: [0, 0, 0], width: 300, height: 200, fx: 300}")}, None, "file", "do not fit"),
    ("mesh JSON 100000 levels deep", {"s.yaml": sub(SMALL, "{type: box, id: 2, size_m: [0.1, 0.1, 0.1]", "{type: mesh, id: 2, file: m.gltf"), "m.gltf": '{"asset": {"version": "2.0"}, "extras": ' + "[" * 100000 + "]" * 100000 + "}"}, None, "file", "nested more than 64 levels"),
    ("mesh nodes sharing children (2^40 instances)", {"s.yaml": sub(SMALL, "{type: box, id: 2, size_m: [0.1, 0.1, 0.1]", "{type: mesh, id: 2, file: m.gltf"), "m.gltf": '{"asset": {"version": "2.0"}, "nodes": [' + ", ".join('{"children": [%d, %d]}' % (k + 1, k + 1) for k in range(40)) + ', {}], "scenes": [{"nodes": [0]}], "scene": 0}'}, None, "file", "more than 100000 node instances"),
    ("mesh buffer that is a directory", {"s.yaml": sub(SMALL, "{type: box, id: 2, size_m: [0.1, 0.1, 0.1]", "{type: mesh, id: 2, file: m.gltf"), "m.gltf": '{"asset": {"version": "2.0"}, "buffers": [{"byteLength": 36, "uri": "buf"}]}', "buf/x": "x"}, None, "file", "cannot load mesh"),
    ("list missing directory", {}, ["list", "--scenarios", "nothere"], "any", "no such directory"),
    ("make-hand 100000 segments", {}, ["make-hand", "--out", "h.glb", "--segments", "100000"], "any", "[6, 256]"),
    ("make-hand wrong extension", {}, ["make-hand", "--out", "h.obj"], "any", ".glb or .gltf"),
    ("make-hand over a foreign file", {"h.glb": "user data"}, ["make-hand", "--out", "h.glb"], "any", "not written by procamsim"),
    ("make-hand into a directory", {"h.glb/x": "user data"}, ["make-hand", "--out", "h.glb"], "any", "not a regular file"),
    ("make-hand scale 5", {}, ["make-hand", "--out", "h.glb", "--scale", "5"], "any", "scale"),
    # calib_procam_graycode: what can never calibrate, and sizes, refused before any frame
    ("board bow 100 mm", {"s.yaml": GRAY + "  board_bow_mm: [100, 0]\n"}, None, "file", "quarter of the board"),
    ("board bow one value", {"s.yaml": GRAY + "  board_bow_mm: [1]\n"}, None, "file", "board_bow_mm"),
    ("board print scale 1.5", {"s.yaml": GRAY + "  board_print_scale: [1.5, 1]\n"}, None, "file", "[0.9, 1.1]"),
    ("hand_held_mm 100", {"s.yaml": GRAY + "  hand_held_mm: 100\n"}, None, "file", "'hand_held_mm'"),
    ("graycode views below the calibration's minimum", {"s.yaml": sub(GRAY, "views: 10", "views: 3")}, None, "file", "[4, 1000]"),
    ("graycode window too small to fit", {"s.yaml": sub(GRAY, "window_half_px: 12", "window_half_px: 2")}, None, "file", "[3, 200]"),
    ("graycode views x repetitions", {"s.yaml": sub(sub(GRAY, "views: 10", "views: 1000"), "repetitions: 1", "repetitions: 11")}, None, "file", "at most 10000 board poses"),
    ("graycode frames of a huge projector", {"s.yaml": sub(GRAY, "look_at_m: [0, 0, 0]}", "look_at_m: [0, 0, 0], width: 8000, height: 8000, fx: 8000}")}, None, "any", "over the 2 GiB budget"),
    ("projector lens samples out of range", {"s.yaml": sub(GRAY, "look_at_m: [0, 0, 0]}", "look_at_m: [0, 0, 0], lens_samples_per_axis: 9}")}, None, "file", "lens_samples_per_axis"),
    # tabletop_highlight
    ("tabletop region off the table", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]", "region_m: [-0.3, -0.2, 0.9, 0.2]")}, None, "file", "must lie on the table"),
    ("tabletop region min above max", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]", "region_m: [0.3, -0.2, -0.3, 0.2]")}, None, "file", "min < max"),
    ("tabletop objects reversed", {"s.yaml": sub(TABLE, "objects: [1, 3]", "objects: [3, 1]")}, None, "file", "0 <= min <= max <= 64"),
    ("tabletop objects fractional", {"s.yaml": sub(TABLE, "objects: [1, 3]", "objects: [1, 2.5]")}, None, "file", "whole numbers"),
    ("tabletop change chances over 1", {"s.yaml": TABLE + "  changes: {move: 0.6, add: 0.3, remove: 0.3}\n"}, None, "file", "at most 1"),
    ("tabletop unknown detector key", {"s.yaml": TABLE + "  detector: {cluster_tolerance: 15}\n"}, None, "file", "cluster_tolerance_mm"),
    ("tabletop cluster tolerance 0", {"s.yaml": TABLE + "  detector: {cluster_tolerance_mm: 0}\n"}, None, "file", "cluster_tolerance_mm"),
    ("tabletop min height above max", {"s.yaml": TABLE + "  detector: {min_height_mm: 500, max_height_mm: 100}\n"}, None, "file", "min_height_mm"),
    ("tabletop can radius range reversed", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]}", "region_m: [-0.3, -0.2, 0.3, 0.2], can_radius_m: [0.05, 0.02]}")}, None, "file", "lo <= hi"),
    ("tabletop no table object", {"s.yaml": TABLE + "  table_object_id: 7\n"}, None, "file", "no object in world.objects"),
    ("tabletop world id among the objects' ids", {"s.yaml": sub(TABLE, "position_m: [0, 0, -0.015]}", "position_m: [0, 0, -0.015]}\n    - {type: box, id: 101, size_m: [0.1, 0.1, 0.1], position_m: [0.5, 0.4, 0.05]}")}, None, "file", "range the table's objects take"),
    ("tabletop frames over the limit", {"s.yaml": sub(sub(TABLE, "scenes: 1", "scenes: 10000"), "frames_per_scene: 2", "frames_per_scene: 1000")}, None, "file", "more than 200000 frames"),
    ("tabletop without a projector", {"s.yaml": sub(TABLE, "  projector: {position_m: [0.12, -0.3, 1.0], look_at_m: [0, 0, 0]}\n", "")}, None, "file", "projector"),
    ("tabletop calibration shift negative", {"s.yaml": TABLE + "  calibration_error: {pixel_shift_px: -1}\n"}, None, "file", "pixel_shift_px"),
    ("tabletop table is a sphere", {"s.yaml": sub(TABLE, "{type: box, id: 1, size_m: [1.4, 1.0, 0.03], position_m: [0, 0, -0.015]}", "{type: sphere, id: 1, radius_m: 0.8, position_m: [0, 0, -0.8]}")}, None, "file", "flat box or plane"),
    ("tabletop table tilted", {"s.yaml": sub(TABLE, "position_m: [0, 0, -0.015]}", "position_m: [0, 0, -0.015], rotation_deg: [60, 0, 0]}")}, None, "file", "flat box or plane"),
    ("tabletop region off a turned table", {"s.yaml": sub(sub(TABLE, "size_m: [1.4, 1.0, 0.03], position_m: [0, 0, -0.015]}", "size_m: [0.2, 0.2, 0.03], position_m: [0, 0, -0.015], rotation_deg: [0, 0, 45]}"), "region_m: [-0.3, -0.2, 0.3, 0.2]", "region_m: [-0.14, -0.14, 0.14, 0.14]")}, None, "file", "is off it"),
    ("tabletop region too small for any object", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]", "region_m: [0, 0, 0.001, 0.001]")}, None, "file", "no object fits"),
    ("tabletop depth camera over the memory budget", {"s.yaml": sub(TABLE, "{model: kinect_v1, position_m: [0, -0.35, 0.95]", "{model: kinect_v1, width: 8000, height: 8000, fx: 6600, fy: 6600, cx: 4000, cy: 4000, position_m: [0, -0.35, 0.95]")}, None, "file", "4 GiB budget"),
    ("tabletop calibration and calibration_error both", {"s.yaml": sub(TABLE, "  projector:", "  rgb_camera: {position_m: [0.025, -0.35, 0.95], look_at_m: [0, 0, 0]}\n  projector:") + "  calibration: {procedure: calib_procam}\n  calibration_error: {pixel_shift_px: 1}\n"}, None, "file", "not both"),
    ("tabletop calibration without an rgb camera", {"s.yaml": TABLE + "  calibration: {procedure: calib_procam}\n"}, None, "file", "needs rig.rgb_camera"),
    ("tabletop calibration procedure unknown", {"s.yaml": sub(TABLE, "  projector:", "  rgb_camera: {position_m: [0.025, -0.35, 0.95], look_at_m: [0, 0, 0]}\n  projector:") + "  calibration: {procedure: zhang}\n"}, None, "file", "expected calib_procam"),
    ("tabletop calibration without a procedure", {"s.yaml": sub(TABLE, "  projector:", "  rgb_camera: {position_m: [0.025, -0.35, 0.95], look_at_m: [0, 0, 0]}\n  projector:") + "  calibration: {views: 8}\n"}, None, "file", "procedure"),
    ("tabletop calibration repeated", {"s.yaml": sub(TABLE, "  projector:", "  rgb_camera: {position_m: [0.025, -0.35, 0.95], look_at_m: [0, 0, 0]}\n  projector:") + "  calibration: {procedure: calib_procam, repetitions: 3}\n"}, None, "file", "repetitions must be 1"),
    ("tabletop calibration with too few views", {"s.yaml": sub(TABLE, "  projector:", "  rgb_camera: {position_m: [0.025, -0.35, 0.95], look_at_m: [0, 0, 0]}\n  projector:") + "  calibration: {procedure: calib_procam, views: 2}\n"}, None, "file", "views"),
    ("tabletop calibration key misspelt", {"s.yaml": sub(TABLE, "  projector:", "  rgb_camera: {position_m: [0.025, -0.35, 0.95], look_at_m: [0, 0, 0]}\n  projector:") + "  calibration: {procedure: calib_procam, view: 8}\n"}, None, "file", "view"),
    ("tabletop calibration boards under the table", {"s.yaml": sub(TABLE, "  projector:", "  rgb_camera: {position_m: [0.025, -0.35, 0.95], look_at_m: [0, 0, 0]}\n  projector:") + "  calibration: {procedure: calib_procam, views: 4, min_distance_m: 1.3, max_distance_m: 1.5}\n"}, None, "any", "trials.calibration failed"),
    ("tabletop hands chance over 1", {"s.yaml": TABLE + "  hands: {chance: 1.5}\n"}, None, "file", "chance"),
    ("tabletop hands heights reversed", {"s.yaml": TABLE + "  hands: {chance: 0.5, height_m: [0.3, 0.1]}\n"}, None, "file", "lo <= hi"),
    ("tabletop hands key misspelt", {"s.yaml": TABLE + "  hands: {chanse: 0.5}\n"}, None, "file", "chanse"),
    ("tabletop hands skin albedo over 1", {"s.yaml": TABLE + "  hands: {chance: 0.5, skin_albedo: [2, 0.4, 0.3]}\n"}, None, "file", "skin_albedo"),
    ("tabletop hands not a map", {"s.yaml": TABLE + "  hands: 0.5\n"}, None, "file", "hands"),
    ("tabletop layout mesh missing", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]}", "region_m: [-0.3, -0.2, 0.3, 0.2], meshes: [{file: nope.gltf}]}")}, None, "file", "cannot load mesh"),
    ("tabletop layout mesh corrupt", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]}", "region_m: [-0.3, -0.2, 0.3, 0.2], meshes: [{file: m.gltf}]}"), "m.gltf": "{not gltf"}, None, "file", "cannot load mesh"),
    ("tabletop layout mesh scaled to 5 m", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]}", "region_m: [-0.3, -0.2, 0.3, 0.2], meshes: [{file: %s, scale: 60}]}" % os.path.join(REPO, "scenarios/data/mug.gltf"))}, None, "file", "5 mm to 2 m"),
    ("tabletop layout mesh key misspelt", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]}", "region_m: [-0.3, -0.2, 0.3, 0.2], meshes: [{file: %s, scal: 2}]}" % os.path.join(REPO, "scenarios/data/mug.gltf"))}, None, "file", "scal"),
    ("tabletop layout mesh fraction without meshes", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]}", "region_m: [-0.3, -0.2, 0.3, 0.2], mesh_fraction: 0.3}")}, None, "file", "needs meshes"),
    ("tabletop layout meshes not a list", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]}", "region_m: [-0.3, -0.2, 0.3, 0.2], meshes: mug.gltf}")}, None, "file", "meshes"),
    ("tabletop hands above the depth camera's range", {"s.yaml": TABLE + "  hands: {chance: 0.5, height_m: [1.5, 2]}\n"}, None, "file", "near limit"),
    ("tabletop objects taller than the camera", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]}", "region_m: [-0.3, -0.2, 0.3, 0.2], box_height_m: [1.8, 1.9]}")}, None, "file", "would reach the depth camera"),
    ("tabletop layout mesh wider than the region", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]}", "region_m: [-0.3, -0.2, 0.3, 0.2], meshes: [{file: %s, scale: 6}]}" % os.path.join(REPO, "scenarios/data/mug.gltf"))}, None, "file", "could never be placed"),
    ("tabletop layout mesh is a directory", {"s.yaml": sub(TABLE, "region_m: [-0.3, -0.2, 0.3, 0.2]}", "region_m: [-0.3, -0.2, 0.3, 0.2], meshes: [{file: %s}]}" % os.path.join(REPO, "scenarios/data"))}, None, "file", "is a directory"),
    # tabletop_heightmap
    ("heightmap without camera heights", hmap("  camera_heights_m: [0.8]\n", ""), None, "file", "camera_heights_m"),
    ("heightmap camera height 0", hmap("camera_heights_m: [0.8]", "camera_heights_m: [0]"), None, "file", "(0.1, 20]"),
    ("heightmap camera heights naming one metric twice", hmap("camera_heights_m: [0.8]", "camera_heights_m: [0.8, 0.8]"), None, "file", "camera_heights_m"),
    ("heightmap marker is the table", hmap("marker_object_id: 2", "marker_object_id: 1"), None, "file", "not the table"),
    ("heightmap no marker object", hmap("marker_object_id: 2", "marker_object_id: 9"), None, "file", "no object in world.objects"),
    ("heightmap marker without texture", hmap(", texture: m.png}", "}"), None, "file", "with a texture"),
    ("heightmap marker is a box", hmap("{type: plane, id: 2, size_m: [0.297, 0.21]", "{type: box, id: 2, size_m: [0.297, 0.21, 0.001]"), None, "file", "flat plane"),
    ("heightmap marker tilted", hmap("position_m: [-0.19, 0, 0.0002], texture", "position_m: [-0.19, 0, 0.0002], rotation_deg: [20, 0, 0], texture"), None, "file", "level"),
    ("heightmap marker floating", hmap("position_m: [-0.19, 0, 0.0002]", "position_m: [-0.19, 0, 0.05]"), None, "file", "0.05 to 5 mm above"),
    ("heightmap marker under the table top", hmap("position_m: [-0.19, 0, 0.0002]", "position_m: [-0.19, 0, -0.001]"), None, "file", "0.05 to 5 mm above"),
    ("heightmap marker off the table", hmap("position_m: [-0.19, 0, 0.0002]", "position_m: [-0.65, 0, 0.0002]"), None, "file", "within the table's top"),
    ("heightmap objects' region over the marker", hmap("region_m: [0.0, -0.24, 0.33, 0.24]", "region_m: [-0.2, -0.24, 0.33, 0.24]"), None, "file", "overlaps the marker"),
    ("heightmap without an rgb camera", hmap("  rgb_camera: {position_m: [0.025, 0, 1.0], look_at_m: [0.025, 0, 0], fx: 525}\n", ""), None, "file", "rgb_camera"),
    ("heightmap corner depth unknown", hmap(extra="  registration: {corner_depth: median}\n"), None, "file", "pixel"),
    ("heightmap ratio 1", hmap(extra="  registration: {ratio: 1}\n"), None, "file", "ratio"),
    ("heightmap min inliers 3", hmap(extra="  registration: {min_inliers: 3}\n"), None, "file", "min_inliers"),
    ("heightmap unknown registration key", hmap(extra="  registration: {features: 100}\n"), None, "file", "features"),
    ("heightmap map wider than the depth image", hmap(extra="  heightmap: {width: 1000, height: 120}\n"), None, "file", "more cells than the depth image"),
    ("heightmap inpaint radius 0", hmap(extra="  heightmap: {inpaint_radius_px: 0}\n"), None, "file", "inpaint_radius_px"),
    ("heightmap inpaint not a bool", hmap(extra="  heightmap: {inpaint: maybe}\n"), None, "file", "inpaint"),
    ("heightmap colour calibration rotation 90", hmap(extra="  colour_calibration_error: {rotation_deg: 90}\n"), None, "file", "rotation_deg"),
    ("heightmap frames over the limit", {"s.yaml": sub(sub(HMAP, "scenes_per_height: 1", "scenes_per_height: 1000"), "frames_per_scene: 2", "frames_per_scene: 1000"), "m.png": black_png(64, 45)}, None, "file", "more than 100000 frames"),
    ("heightmap rgb camera over the memory budget", hmap("look_at_m: [0.025, 0, 0], fx: 525}", "look_at_m: [0.025, 0, 0], width: 16000, height: 16000, fx: 8000}"), None, "file", "4 GiB budget"),
    ("heightmap marker never registered", hmap(), None, "file", "registered in no scene"),
    # tabletop_fingertips
    ("fingertips no trials", {"s.yaml": sub(FINGERS, "trials: 4", "trials: 0")}, None, "file", "trials"),
    ("fingertips pinch fraction 2", {"s.yaml": FINGERS + "  pinch_fraction: 2\n"}, None, "file", "pinch_fraction"),
    ("fingertips open weight above 1", {"s.yaml": FINGERS + "  open_weight: {uniform: [0.5, 1.5]}\n"}, None, "file", "open_weight"),
    ("fingertips tip height negative", {"s.yaml": FINGERS + "  hand: {tip_height_m: -0.1}\n"}, None, "file", "tip_height_m"),
    ("fingertips skin albedo over 1", {"s.yaml": FINGERS + "  hand: {skin_albedo: [1.5, 0.4, 0.3]}\n"}, None, "file", "albedos are in [0, 1]"),
    ("fingertips unknown hand key", {"s.yaml": FINGERS + "  hand: {height_m: 0.1}\n"}, None, "file", "height_m"),
    ("fingertips cap albedo two values", {"s.yaml": FINGERS + "  caps: {thumb_albedo: [0.1, 0.5]}\n"}, None, "file", "thumb_albedo"),
    ("fingertips cap thickness 20 mm", {"s.yaml": FINGERS + "  caps: {thickness_mm: 20}\n"}, None, "file", "thickness_mm"),
    ("fingertips cap from the tip", {"s.yaml": FINGERS + "  caps: {from_fraction: 1}\n"}, None, "file", "from_fraction"),
    ("fingertips hsv five values", {"s.yaml": FINGERS + "  detector: {thumb_hsv: [50, 80, 30, 80, 255]}\n"}, None, "file", "thumb_hsv"),
    ("fingertips hsv hue over 180", {"s.yaml": FINGERS + "  detector: {index_hsv: [100, 80, 30, 200, 255, 255]}\n"}, None, "file", "hue in 0..180"),
    ("fingertips hsv reversed", {"s.yaml": FINGERS + "  detector: {thumb_hsv: [80, 80, 30, 50, 255, 255]}\n"}, None, "file", "lo <= hi"),
    ("fingertips pinch threshold 0", {"s.yaml": FINGERS + "  detector: {pinch_threshold_mm: 0}\n"}, None, "file", "pinch_threshold_mm"),
    ("fingertips centre unknown", {"s.yaml": FINGERS + "  detector: {centre: mode}\n"}, None, "file", "median"),
    ("fingertips unknown detector key", {"s.yaml": FINGERS + "  detector: {threshold_mm: 30}\n"}, None, "file", "threshold_mm"),
    ("fingertips without an rgb camera", {"s.yaml": sub(FINGERS, "  rgb_camera: {position_m: [0.025, 0, 0.9], look_at_m: [0.025, 0, 0], fx: 525}\n", "")}, None, "file", "rgb_camera"),
    ("fingertips rgb camera over the memory budget", {"s.yaml": sub(FINGERS, "look_at_m: [0.025, 0, 0], fx: 525}", "look_at_m: [0.025, 0, 0], width: 16000, height: 16000, fx: 8000}")}, None, "file", "4 GiB budget"),
    ("fingertips hands out of view", {"s.yaml": FINGERS + "  hand: {x_m: 30}\n"}, None, "file", "no cap was visible"),
    ("fingertips only pinches", {"s.yaml": FINGERS + "  pinch_fraction: 1\n"}, None, "file", "no open-hand trial"),
    ("heightmap marker on the table's very surface", hmap("position_m: [-0.19, 0, 0.0002]", "position_m: [-0.19, 0, 0]"), None, "file", "0.05 to 5 mm above"),
    ("heightmap camera below a raised table", {"s.yaml": sub(sub(HMAP, "position_m: [0, 0, -0.015]}", "position_m: [0, 0, 1.985]}"), "0.0002]", "2.0002]"), "m.png": black_png(64, 45)}, None, "file", "not above the table's top"),
    ("heightmap height beyond the depth camera's range", hmap("camera_heights_m: [0.8]", "camera_heights_m: [0.8, 5]"), None, "file", "outside the depth camera's range"),
    ("heightmap min inliers over max features", hmap(extra="  registration: {max_features: 8, min_inliers: 9}\n"), None, "file", "cannot exceed max_features"),
    ("heightmap rgb camera 5700x5700", hmap("look_at_m: [0.025, 0, 0], fx: 525}", "look_at_m: [0.025, 0, 0], width: 5700, height: 5700, fx: 4600}"), None, "file", "4 GiB budget"),
    ("fingertips table tilted", {"s.yaml": sub(FINGERS, "position_m: [0, 0, -0.015]}", "position_m: [0, 0, -0.015], rotation_deg: [30, 0, 0]}")}, None, "file", "flat box or plane"),
    ("fingertips table is a sphere", {"s.yaml": sub(FINGERS, "{type: box, id: 1, size_m: [1.4, 1.0, 0.03], position_m: [0, 0, -0.015]}", "{type: sphere, id: 1, radius_m: 0.5, position_m: [0, 0, -0.5]}")}, None, "file", "flat box or plane"),
    ("fingertips cameras inside the table", {"s.yaml": sub(FINGERS, "position_m: [0, 0, -0.015]}", "position_m: [0, 0, 0.885]}")}, None, "file", "min_range_m"),
    ("fingertips hand up at the cameras", {"s.yaml": FINGERS + "  hand: {tip_height_m: 0.9}\n"}, None, "file", "tip_height_m reaches"),
    ("fingertips cap thickness 0", {"s.yaml": FINGERS + "  caps: {thickness_mm: 0}\n"}, None, "file", "thickness_mm"),
]


# Sweeps over POI (p.yaml); the sweep file is s.yaml.
SWEEP = """name: w
base: p.yaml
set:
  trials.detectors: [{poi: {}}]
"""


def sweep_case(body, extra=None):
    files = {"p.yaml": POI, "s.yaml": SWEEP + body}
    files.update(extra or {})
    return files


G100 = "grid:\n  trials.detectors[0].poi.min_pixels: [100]\n"
SWEEP_RUN = ["sweep", "s.yaml", "--out", "o"]
CASES += [
    ("sweep unknown key", sweep_case(G100 + "seeed: [1]\n"), SWEEP_RUN, "file", "seeed"),
    ("sweep grid and points", sweep_case(G100 + "points:\n  - trials.detectors[0].poi.min_pixels: 100\n"), SWEEP_RUN, "file", "exactly one of grid:, grids:, points: or random:"),
    ("sweep grids not a list", sweep_case("grids: {a: 1}\n"), SWEEP_RUN, "file", "expected a list of 1-100 parts"),
    ("sweep grids part unknown key", sweep_case("grids:\n  - name: a\n    grd:\n      trials.detectors[0].poi.min_pixels: [100]\n"), SWEEP_RUN, "file", "did you mean 'grid'"),
    ("sweep grids part without a name", sweep_case("grids:\n  - grid:\n      trials.detectors[0].poi.min_pixels: [100]\n"), SWEEP_RUN, "file", "a part needs name:"),
    ("sweep grids part named twice", sweep_case("grids:\n  - name: a\n    grid:\n      trials.detectors[0].poi.min_pixels: [100]\n  - name: a\n    grid:\n      trials.detectors[0].poi.min_pixels: [200]\n"), SWEEP_RUN, "file", "named twice"),
    ("sweep grids bad value names the part", sweep_case("grids:\n  - name: a\n    grid:\n      trials.detectors[0].poi.min_pixels: [lots]\n"), SWEEP_RUN, "file", "point 0 (part a"),
    ("sweep no points", sweep_case(""), SWEEP_RUN, "file", "exactly one of grid:, grids:, points: or random:"),
    ("sweep empty path segment", sweep_case("grid:\n  trials..min_pixels: [100]\n"), SWEEP_RUN, "file", "an empty key"),
    ("sweep list index past the end", sweep_case("grid:\n  trials.detectors[3].poi.min_pixels: [100]\n"), SWEEP_RUN, "file", "no trials.detectors[3]"),
    ("sweep value of the wrong type", sweep_case("grid:\n  trials.detectors[0].poi.min_pixels: [100, lots]\n"), SWEEP_RUN, "file", "point 1"),
    ("sweep value out of range", sweep_case("grid:\n  trials.detectors[0].poi.band_low_mm: [30]\n"), SWEEP_RUN, "file", "point 0"),
    ("sweep steps zero", sweep_case("grid:\n  trials.detectors[0].poi.min_pixels: {from: 1, to: 2, steps: 0}\n"), SWEEP_RUN, "file", "steps"),
    ("sweep grid too large", sweep_case("grid:\n  trials.detectors[0].poi.min_pixels: {from: 1, to: 200, steps: 200}\n  trials.detectors[0].poi.band_low_mm: {from: 1, to: 4, steps: 100}\n"), SWEEP_RUN, "file", "more than 10000 points"),
    ("sweep missing base", {"s.yaml": SWEEP.replace("p.yaml", "nothere.yaml") + G100}, SWEEP_RUN, "file", "no such scenario file"),
    ("sweep negative seed", sweep_case(G100 + "seeds: [-1]\n"), SWEEP_RUN, "file", "seeds"),
    ("sweep seed twice", sweep_case(G100 + "seeds: [4, 4]\n"), SWEEP_RUN, "file", "given twice"),
    ("sweep parameter also in set", sweep_case("grid:\n  trials.detectors: [[poi]]\n"), SWEEP_RUN, "file", "also in set"),
    ("sweep unknown draw", sweep_case("random:\n  samples: 3\n  parameters:\n    trials.detectors[0].poi.min_pixels: {gaussian: [1, 2]}\n"), SWEEP_RUN, "file", "unknown draw 'gaussian'"),
    ("sweep maximize and minimize", sweep_case(G100 + "objective: {maximize: click_tpr, minimize: click_tnr}\n"), SWEEP_RUN, "file", "one of maximize"),
    ("sweep over the seed", sweep_case("grid:\n  seed: [1, 2]\n"), SWEEP_RUN, "file", "seeds: or repeats:"),
    ("sweep shard K over N", sweep_case(G100), SWEEP_RUN + ["--shard", "3/2"], "any", "1 <= K <= N"),
    ("sweep shard not a fraction", sweep_case(G100), SWEEP_RUN + ["--shard", "two"], "any", "expected K/N"),
    ("sweep into a foreign directory", sweep_case(G100, {"o/mine.txt": "user data"}), SWEEP_RUN, "any", "procamsim did not write"),
    ("sweep without --out", sweep_case(G100), ["sweep", "s.yaml"], "any", "--check"),
    ("merge a non-sweep directory", {"o/mine.txt": "x"}, ["merge", "o", "--out", "m"], "any", "not a sweep directory"),
    # The frame cache: a directory procamsim made, an empty or a new one.
    ("frame cache a file", {"p.yaml": POI, "c": "user data"}, ["run", "p.yaml", "--out", "o", "--frame-cache", "c"], "any", "not a directory"),
    ("frame cache a foreign directory", {"p.yaml": POI, "c/mine.txt": "user data"}, ["run", "p.yaml", "--out", "o", "--frame-cache", "c"], "any", "no .procamsim-frame-cache marker"),
    ("frame cache inside the output", {"p.yaml": POI}, ["run", "p.yaml", "--out", "o", "--frame-cache", "o/c"], "any", "lies inside the output"),
    ("frame cache holding the output", {"p.yaml": POI}, ["run", "p.yaml", "--out", "c/o", "--frame-cache", "c"], "any", "lies inside the output"),
    ("frame cache through a missing folder", {"p.yaml": POI, "c/mine.txt": "user data"}, ["run", "p.yaml", "--out", "o", "--frame-cache", "c/missing/.."], "any", "no .procamsim-frame-cache marker"),
    ("frame cache inside the output with a slash", {"p.yaml": POI}, ["run", "p.yaml", "--out", "o/", "--frame-cache", "o/c"], "any", "lies inside the output"),
    ("frame cache holding the output via ..", {"p.yaml": POI}, ["run", "p.yaml", "--out", "o", "--frame-cache", "o/.."], "any", "lies inside the output"),
    ("sweep frame cache with --out a file", sweep_case(G100, {"o": "user data"}), SWEEP_RUN + ["--frame-cache", "c"], "any", "not a directory"),
    ("frame cache looks like an option", {"p.yaml": POI}, ["run", "p.yaml", "--out", "o", "--frame-cache", "-x"], "any", "looks like an option"),
    ("sweep frame cache a foreign directory", sweep_case(G100, {"c/mine.txt": "user data"}), SWEEP_RUN + ["--frame-cache", "c"], "any", "no .procamsim-frame-cache marker"),
]


def listing(root):
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = os.path.join(dirpath, name)
            st = os.lstat(p)
            out[os.path.relpath(p, root)] = (st.st_size if not os.path.isdir(p) else -1, st.st_mtime_ns)
    return out


def run(binary, cwd, args):
    return subprocess.run([binary, "--no-progress"] + args, cwd=cwd, capture_output=True, timeout=120)


def write_files(root, files):
    for rel, content in files.items():
        path = os.path.join(root, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "wb") as f:
            f.write(content.encode() if isinstance(content, str) else content)


def main():
    if len(sys.argv) != 2:
        print("usage: bad_input_catalogue_test.py PROCAMSIM_BINARY", file=sys.stderr)
        return 2
    binary = os.path.abspath(sys.argv[1])
    passed = failed = 0
    base = tempfile.mkdtemp(prefix="procamsim_catalogue_")
    try:
        # Controls: the harness sees a good run and the output it writes.
        ok = os.path.join(base, "control")
        os.makedirs(ok)
        write_files(ok, {"s.yaml": SMALL})
        r = run(binary, ok, ["run", "s.yaml", "--out", "o"])
        if r.returncode == 0 and os.path.isfile(os.path.join(ok, "o", "metrics.json")):
            passed += 1
        else:
            failed += 1
            print("FAIL control run: rc=%d stderr=%r" % (r.returncode, r.stderr[-300:]))
        r = run(binary, ok, ["run", "s.yaml", "--out", "o"])  # replacing its own output is fine
        passed, failed = (passed + 1, failed) if r.returncode == 0 else (passed, failed + 1)

        for i, (name, files, args, kind, expect) in enumerate(CASES):
            root = os.path.join(base, "case%03d" % i)
            os.makedirs(root)
            write_files(root, files)
            if args is None:
                args = ["run", "s.yaml", "--out", "o"]
            before = listing(root)
            try:
                r = run(binary, root, args)
            except subprocess.TimeoutExpired:
                failed += 1
                print("FAIL %s: timed out" % name)
                continue
            err = r.stderr.decode(errors="replace")
            lines = err.splitlines()
            problems = []
            if r.returncode != 2:
                problems.append("exit code %d (expected 2)" % r.returncode)
            if len(lines) != 1 or not err.endswith("\n"):
                problems.append("%d stderr lines (expected 1)" % len(lines))
            first = lines[0] if lines else ""
            if kind == "file" and not re.match(r"^[^ ]+\.(yaml|png|glb|gltf):\d+:\d+: error: ", first) and \
                    not re.match(r"^[^ ]+: error: ", first):
                problems.append("not a file:line:col diagnostic")
            if kind == "file" and "s.yaml" not in first:
                problems.append("does not name the scenario file")
            if kind == "any" and ": error: " not in first:
                problems.append("no ': error: '")
            if expect not in first:
                problems.append("does not say %r" % expect)
            after = listing(root)
            if after != before:
                changed = sorted(set(after.items()) ^ set(before.items()))
                problems.append("directory changed: %s" % changed[:4])
            if problems:
                failed += 1
                print("FAIL %s: %s; stderr=%r" % (name, "; ".join(problems), err[:400]))
            else:
                passed += 1
    finally:
        shutil.rmtree(base, ignore_errors=True)
    print("bad-input catalogue: %d cases (+2 controls)" % len(CASES))
    print("%d passed, %d failed" % (passed, failed))
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""A do-nothing external detector (docs/protocol.md): reads every message and
frame, answers no events. BM_ExternalDetectorRoundTrip measures procamsim's
side of the protocol with it."""
import json
import sys

inp, out = sys.stdin.buffer, sys.stdout.buffer
while True:
    line = inp.readline()
    if not line:
        break
    m = json.loads(line)
    if "bytes" in m:
        inp.read(m["bytes"])
    if m["type"] == "setup_done":
        out.write(b'{"type": "ready"}\n')
        out.flush()
    elif m["type"] == "frame":
        out.write(('{"type": "events", "trial": %d, "index": %d, "events": []}\n' % (m["trial"], m["index"])).encode())
        out.flush()

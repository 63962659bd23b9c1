#!/usr/bin/python3
"""Wilson's ITS 2010 depth-threshold touch detector as an external procamsim
detector, in numpy + OpenCV: the protocol of docs/protocol.md on stdin/stdout.

The same algorithm as procamsim's built-in `wilson2010` (core/touch/wilson_touch),
written again from its description, so that the two can be compared on the
same frames. Options come as arguments: --near-mm, --far-margin-mm,
--smooth-px, --min-blob-px, --press-frames, --release-frames.

Its own table plane is a least-squares fit (the built-in uses RANSAC), and it
maps camera pixels to the projector through the hello's per-height
homographies (the built-in calls the app's mapping directly): the two agree
to within the tolerances eval/external_detector_test.py states, not bit for bit.
Diagnostics go to stderr (procamsim keeps it as <label>.stderr); stdout is the protocol.
"""
import argparse
import json
import sys

import cv2
import numpy as np


def log(*args):
    print("detector.py:", *args, file=sys.stderr, flush=True)


class Channel:
    """JSON lines and raw payloads over binary stdin/stdout."""

    def __init__(self):
        self.inp = sys.stdin.buffer
        self.out = sys.stdout.buffer

    def read(self):
        line = self.inp.readline()
        if not line:
            return None
        return json.loads(line)

    def payload(self, n):
        data = self.inp.read(n)
        if len(data) != n:
            raise EOFError("short payload")
        return data

    def send(self, obj):
        self.out.write((json.dumps(obj) + "\n").encode())
        self.out.flush()


def fit_plane(depth_mm, K):
    """Least-squares plane n.X = d (camera frame, metres) through the valid pixels, n away from the camera."""
    h, w = depth_mm.shape
    v, u = np.mgrid[0:h:4, 0:w:4]
    z = depth_mm[::4, ::4].astype(np.float64) / 1000.0
    ok = z > 0
    x = (u[ok] - K["cx"]) / K["fx"] * z[ok]
    y = (v[ok] - K["cy"]) / K["fy"] * z[ok]
    P = np.stack([x, y, z[ok]], axis=1)
    c = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - c, full_matrices=False)
    n = vt[2]
    if n @ c < 0:
        n = -n
    return n, float(n @ c)


class Wilson:
    def __init__(self, hello, args):
        self.args = args
        d = hello["depth"]
        self.K = d
        self.w, self.h = d["width"], d["height"]
        self.buttons = hello["menu"]["buttons"]
        M = np.array(hello["menu_to_projector"], dtype=np.float64)
        self.proj_to_menu = cv2.invertAffineTransform(M)
        self.homographies = [(e["height_mm"], np.array(e["camera_to_projector"], dtype=np.float64))
                             for e in hello["camera_to_projector_at_height"]]
        self.empty = None
        self.surface = []

    def frame(self, data):
        return np.frombuffer(data, dtype="<u2").reshape(self.h, self.w)

    def finish_setup(self):
        a = self.args
        n, dist = fit_plane(self.empty, self.K)
        stack = np.stack(self.surface, axis=0).astype(np.int32)
        count = (stack > 0).sum(axis=0)
        srt = np.sort(np.where(stack > 0, stack, 1 << 20), axis=0)
        # The upper median of the valid samples, and the nearest one.
        idx = (count // 2).clip(0, len(self.surface) - 1)
        surface = np.take_along_axis(srt, idx[None], axis=0)[0].astype(np.float64)
        nearest = srt[0].astype(np.float64)
        known = (2 * count >= len(self.surface)) & (count > 0)
        v, u = np.mgrid[0:self.h, 0:self.w]
        rx = (u - self.K["cx"]) / self.K["fx"]
        ry = (v - self.K["cy"]) / self.K["fy"]
        cos_ray = np.maximum(0.2, np.abs(n[0] * rx + n[1] * ry + n[2]))
        z = surface / 1000.0
        self.height_mm = np.where(known, 1000.0 * (dist - (n[0] * rx + n[1] * ry + n[2]) * z), 0.0)
        self.far = np.where(known, nearest - a.far_margin_mm / cos_ray, 0.0)
        self.near = np.where(known, surface - a.near_mm / cos_ray, 0.0)

    def begin_trial(self):
        self.pressed, self.streak_button, self.streak, self.absent = -1, -1, 0, 0

    def to_projector(self, x, y, h_mm):
        hs = self.homographies
        def apply(H):
            p = H @ np.array([x, y, 1.0])
            return p[:2] / p[2]
        if h_mm <= hs[0][0]:
            return apply(hs[0][1])
        for (h0, H0), (h1, H1) in zip(hs, hs[1:]):
            if h_mm <= h1:
                t = (h_mm - h0) / (h1 - h0)
                return (1 - t) * apply(H0) + t * apply(H1)
        return apply(hs[-1][1])

    def button_at(self, mx, my):
        x, y = int(mx), int(my)  # truncation, as procamsim's MenuLayout::ButtonAt
        for i, (bx, by, bw, bh) in enumerate(self.buttons):
            if bx <= x < bx + bw and by <= y < by + bh:
                return i
        return -1

    def process(self, d):
        a = self.args
        df = d.astype(np.float64)
        touch = ((d > 0) & (self.far > 0) & (df > self.near) & (df < self.far)).astype(np.uint8) * 255
        if a.smooth_px > 1:
            touch = cv2.medianBlur(touch, a.smooth_px)
        n, labels, stats, centroids = cv2.connectedComponentsWithStats(touch, connectivity=8)
        candidate, menu_px = -1, None
        if n > 1:
            areas = stats[1:, cv2.CC_STAT_AREA]
            best = int(np.argmax(areas)) + 1
            if stats[best, cv2.CC_STAT_AREA] >= a.min_blob_px:
                cx, cy = centroids[best]
                u = min(max(int(round(cx)), 0), self.w - 1)
                v = min(max(int(round(cy)), 0), self.h - 1)
                q = self.to_projector(cx, cy, self.height_mm[v, u])
                A = self.proj_to_menu
                menu_px = [float(A[0, 0] * q[0] + A[0, 1] * q[1] + A[0, 2]), float(A[1, 0] * q[0] + A[1, 1] * q[1] + A[1, 2])]
                candidate = self.button_at(*menu_px)
        # Debounce, as procamsim's ButtonDebouncer.
        events = []
        c = candidate
        if c >= 0 and c == self.streak_button:
            self.streak += 1
        else:
            self.streak_button, self.streak = c, (1 if c >= 0 else 0)
        if self.pressed >= 0:
            self.absent = 0 if c == self.pressed else self.absent + 1
            if self.absent >= a.release_frames:
                events.append({"kind": "up", "button": self.pressed})
                self.pressed, self.absent = -1, 0
        if self.pressed < 0 and c >= 0 and self.streak >= a.press_frames:
            events.append({"kind": "down", "button": c, "menu_px": menu_px})
            self.pressed, self.absent = c, 0
        return events


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--near-mm", type=float, default=20)
    p.add_argument("--far-margin-mm", type=float, default=2)
    p.add_argument("--smooth-px", type=int, default=3)
    p.add_argument("--min-blob-px", type=int, default=15)
    p.add_argument("--press-frames", type=int, default=2)
    p.add_argument("--release-frames", type=int, default=2)
    args = p.parse_args()
    ch = Channel()
    hello = ch.read()
    if not hello or hello.get("type") != "hello" or hello.get("protocol") != 1:
        ch.send({"type": "error", "message": "expected a protocol 1 hello"})
        return 1
    det = Wilson(hello, args)
    trial = -1
    while True:
        msg = ch.read()
        if msg is None:
            log("stdin closed; %d surface frames, last trial %d" % (len(det.surface), trial))
            return 0
        t = msg.get("type")
        if t == "setup":
            f = det.frame(ch.payload(msg["bytes"]))
            if msg["kind"] == "empty":
                det.empty = f
            else:
                det.surface.append(f)
        elif t == "setup_done":
            det.finish_setup()
            ch.send({"type": "ready"})
        elif t == "trial":
            trial = msg["trial"]
            det.begin_trial()
        elif t == "frame":
            events = det.process(det.frame(ch.payload(msg["bytes"])))
            ch.send({"type": "events", "trial": msg["trial"], "index": msg["index"], "events": events})
        else:
            ch.send({"type": "error", "message": "unknown message type %r" % t})
            return 1


if __name__ == "__main__":
    sys.exit(main())

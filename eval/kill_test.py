#!/usr/bin/env python3
"""ctest eval/kill_test: `run` and `render` killed with SIGKILL at random moments.

A complete output exists first. Each round starts the command over it and kills
it after a random delay (some rounds pause inside the commit step through the
test hook PROCAMSIM_TEST_COMMIT_PAUSE_MS and are killed there; two pause, through
PROCAMSIM_TEST_REMOVE_PAUSE_MS, while the replaced result is being removed, and
are killed there). After each kill:
the previous result is never lost (the target is complete, or it is missing and
a complete aside copy ".NAME.old-PID" is there for the next run to restore) and
never half-written. Then the command runs again unkilled: its output must be
byte-identical to the reference and no partial or aside sibling may remain.

Usage: kill_test.py PROCAMSIM_BINARY [ROUNDS] [SEED]
"""
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

SCENARIO = """name: killed
experiment: depth_accuracy
seed: 9
world:
  objects:
    - {type: box, id: 1, size_m: [3, 3, 0.03], position_m: [0, 0, -0.015]}
    - {type: box, id: 2, size_m: [0.1, 0.1, 0.1], position_m: [-0.1, 0, 0.05]}
rig:
  depth_camera: {model: kinect_v1, noise: nguyen2012, position_m: [0, 0, 1], look_at_m: [0, 0, 0]}
trials:
  heights_m: [0.8, 0.9, 1.0, 1.1]
  frames_per_height: 6
"""

PAUSE_MS = 600


def snapshot(d):
    """{relative path: bytes} of a directory, or None if it does not exist."""
    if not os.path.isdir(d):
        return None
    out = {}
    for dirpath, _, files in os.walk(d):
        for f in files:
            p = os.path.join(dirpath, f)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, d)] = fh.read()
    return out


def comparable(snap):
    # timing.json holds wall-clock figures: compare only that it is there and whole.
    return {k: (v if k != "timing.json" else v.endswith(b"}\n")) for k, v in snap.items()}


def siblings(root, name):
    return sorted(e for e in os.listdir(root) if e.startswith("." + name + "."))


def main():
    binary = os.path.abspath(sys.argv[1])
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 20
    rng = random.Random(int(sys.argv[3]) if len(sys.argv) > 3 else 12345)
    root = tempfile.mkdtemp(prefix="procamsim_kill_")
    failures = []
    stats = {"killed_working": 0, "killed_in_commit": 0, "killed_in_removal": 0, "finished_before_kill": 0, "aside_left": 0}
    try:
        with open(os.path.join(root, "s.yaml"), "w") as f:
            f.write(SCENARIO)
        cmds = {
            "run": (["run", "s.yaml", "--out", "o_run", "--threads", "2"], "o_run"),
            "render": (["render", "s.yaml", "--out", "o_render", "--threads", "2"], "o_render"),
        }
        reference, duration = {}, {}
        for kind, (args, target) in cmds.items():
            t0 = time.monotonic()
            r = subprocess.run([binary, "--no-progress"] + args, cwd=root, capture_output=True)
            duration[kind] = time.monotonic() - t0
            if r.returncode != 0:
                print("FAIL reference %s: %r" % (kind, r.stderr))
                return 1
            reference[kind] = comparable(snapshot(os.path.join(root, target)))
        for i in range(rounds):
            kind = "run" if i % 2 == 0 else "render"
            args, target = cmds[kind]
            in_commit = i % 3 == 0
            in_removal = i % 3 == 1 and i % 4 == 1  # while the previous result is removed
            env = dict(os.environ)
            if in_commit:
                env["PROCAMSIM_TEST_COMMIT_PAUSE_MS"] = str(PAUSE_MS)
                delay = duration[kind] + PAUSE_MS / 2000.0 + rng.uniform(-0.05, 0.1)
            elif in_removal:
                env["PROCAMSIM_TEST_REMOVE_PAUSE_MS"] = str(PAUSE_MS)
                delay = duration[kind] + PAUSE_MS / 2000.0 + rng.uniform(-0.05, 0.1)
            else:
                delay = rng.uniform(0, duration[kind] * 1.1)
            p = subprocess.Popen([binary, "--no-progress"] + args, cwd=root, env=env, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
            time.sleep(delay)
            if p.poll() is None:
                p.send_signal(signal.SIGKILL)
                stats["killed_in_commit" if in_commit else "killed_in_removal" if in_removal
                      else "killed_working"] += 1
            else:
                stats["finished_before_kill"] += 1
            p.wait()
            where = "round %d (%s, kill after %.3f s%s)" % (i, kind, delay, ", in commit" if in_commit else
                                                             ", removing the previous result" if in_removal else "")
            # The previous result: complete at the target, or complete aside for the next run.
            snap = snapshot(os.path.join(root, target))
            if snap is None:
                asides = [s for s in siblings(root, target) if ".old-" in s]
                stats["aside_left"] += 1
                if len(asides) != 1 or comparable(snapshot(os.path.join(root, asides[0]))) != reference[kind]:
                    failures.append("%s: previous result lost (siblings %s)" % (where, siblings(root, target)))
            elif comparable(snap) != reference[kind]:
                failures.append("%s: target is not a complete result" % where)
            # The rerun restores / replaces and cleans up.
            r = subprocess.run([binary, "--no-progress"] + args, cwd=root, capture_output=True)
            snap = snapshot(os.path.join(root, target))
            if r.returncode != 0 or snap is None or comparable(snap) != reference[kind]:
                failures.append("%s: rerun rc=%d, output %s" % (where, r.returncode,
                                                                "missing" if snap is None else "differs"))
            if siblings(root, target):
                failures.append("%s: siblings left after the rerun: %s" % (where, siblings(root, target)))
    finally:
        shutil.rmtree(root, ignore_errors=True)
    for f in failures:
        print("FAIL " + f)
    print("kill test: %d rounds; killed while working %d, inside the commit %d, removing the previous result %d, "
          "finished before the kill %d; target missing with the aside copy kept %d" % (rounds, stats["killed_working"], stats["killed_in_commit"],
                                                        stats["killed_in_removal"],
                                                        stats["finished_before_kill"], stats["aside_left"]))
    print("%d passed, %d failed" % (rounds - len(set(f.split(":")[0] for f in failures)),
                                    len(set(f.split(":")[0] for f in failures))))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""ctest eval/sweep_kill_test: a sweep killed (SIGKILL) after its first unit, then
run again with the same arguments: the second run skips the finished units,
every file the killed one left is whole (each unit file parses; partials are
hidden names of the dead process, removed by the next run), and the results
equal those of an uninterrupted run byte for byte.

Usage: sweep_kill_test.py PROCAMSIM_BINARY
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    binary = os.path.abspath(sys.argv[1])
    t = tempfile.mkdtemp(prefix="procamsim_sweep_kill_")
    try:
        sweep = os.path.join(t, "s.yaml")
        with open(sweep, "w") as f:
            # Users who react: one unit per point, 3 units.
            f.write("name: k\nbase: %s\nset:\n  trials.touch_trials: 2\n  trials.hover_trials: 1\n"
                    "  trials.near_miss_trials: 1\n  trials.drag_trials: 0\n"
                    "grid:\n  trials.min_pixels: [100, 150, 200]\n"
                    % os.path.join(REPO, "scenarios", "poi_click_paper.yaml"))
        out = os.path.join(t, "o")
        cmd = [binary, "--no-progress", "sweep", sweep, "--out", out, "--threads", "1"]
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        first = os.path.join(out, "units", "u000000.json")
        deadline = time.time() + 300
        while not os.path.exists(first) and p.poll() is None and time.time() < deadline:
            time.sleep(0.02)
        if p.poll() is not None:
            print("FAIL: the sweep ended before it could be killed (rc=%d)" % p.returncode)
            return 1
        p.send_signal(signal.SIGKILL)
        p.wait()
        problems = []
        for root, _, files in os.walk(out):
            for name in files:
                path = os.path.join(root, name)
                if re.match(r"^\..*\.partial-\d+$", name):
                    continue  # a write the kill interrupted: hidden, not a result
                if name.endswith(".json"):
                    try:
                        json.load(open(path))
                    except ValueError as e:
                        problems.append("%s does not parse: %s" % (path, e))
        if os.path.exists(os.path.join(out, "results.csv")):
            problems.append("results.csv written by a sweep killed before its end")
        r = subprocess.run(cmd, capture_output=True, text=True)
        m = re.search(r"ran (\d+) units?, (\d+) already done", r.stdout)
        if r.returncode != 0 or not m:
            problems.append("the second run failed: rc=%d %r" % (r.returncode, r.stderr[-300:]))
        elif int(m.group(2)) < 1 or int(m.group(1)) + int(m.group(2)) != 3:
            problems.append("the second run did not skip the finished unit: %r" % r.stdout)
        for root, _, files in os.walk(out):
            for name in files:
                if ".partial-" in name:
                    problems.append("a partial is left after the second run: " + name)
        clean = os.path.join(t, "clean")
        r2 = subprocess.run(cmd[:-4] + ["--out", clean, "--threads", "2"], capture_output=True, text=True)
        if r2.returncode != 0:
            problems.append("the clean run failed: %r" % r2.stderr[-300:])
        for f in ["results.csv", "summary.json", "units/u000000.json", "units/u000001.json", "units/u000002.json"]:
            a, b = os.path.join(out, f), os.path.join(clean, f)
            if not os.path.exists(a) or open(a, "rb").read() != open(b, "rb").read():
                problems.append(f + " differs from an uninterrupted run")
        for p_ in problems:
            print("FAIL: " + p_)
        if not problems:
            print("killed after unit 0, resumed (%s), results byte-identical to an uninterrupted run" % m.group(0))
        return 1 if problems else 0
    finally:
        shutil.rmtree(t, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Measure the seed-to-seed noise of every golden case and derive its thresholds.

Kept for old instructions: it runs `orbitrace golden measure`, which does the work in C++ with the
check's own comparison code and writes only manifests that `orbitrace golden check` accepts (this
script's own arithmetic once wrote fail_percent 200 for cases without a pixel_threshold).
Without --write it passes --dry-run: the table is printed and the manifest left alone.

Usage: tools/measure_golden_noise.py [--orbitrace build/orbitrace] [--dir tests/golden]
                                     [--seeds 1 2] [--margin 2] [--min-fail-percent 0.5] [--write]
"""
import argparse
import os
import subprocess
import sys


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--orbitrace", default=os.path.join(root, "build", "orbitrace"))
    ap.add_argument("--dir", default=os.path.join(root, "tests", "golden"))
    ap.add_argument("--seeds", type=int, nargs=2, default=[1, 2])
    ap.add_argument("--margin", type=float, default=2.0)
    ap.add_argument("--min-fail-percent", type=float, default=0.5)
    ap.add_argument("--write", action="store_true", help="update golden.json")
    args = ap.parse_args()
    cmd = [args.orbitrace, "golden", "measure", args.dir, "--seeds", str(args.seeds[0]), str(args.seeds[1]),
           "--margin", str(args.margin), "--min-fail-percent", str(args.min_fail_percent)]
    if not args.write:
        cmd.append("--dry-run")
    sys.exit(subprocess.run(cmd).returncode)


if __name__ == "__main__":
    main()

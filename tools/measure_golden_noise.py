#!/usr/bin/env python3
"""Measure the seed-to-seed noise of every golden case and derive its thresholds.

Renders every case twice, with seeds A and B (`orbitrace golden update --references TMP --seed A`,
then `orbitrace golden check --references TMP --seed B`), so the numbers come from the same
comparison code as the check itself. For each case:

    threshold    = margin x the largest metric value over its frames
    fail_percent = max(margin x the largest outlier percentage, --min-fail-percent)

Prints a Markdown table. With --write it also stores the measurement as each case's "noise"
field, sets threshold / fail_percent in the manifest and writes NOISE.md next to it. It never
touches the reference images: that is `orbitrace golden update`'s job.

Usage: tools/measure_golden_noise.py [--orbitrace build-gold/orbitrace] [--dir tests/golden]
                                     [--seeds 1 2] [--margin 2] [--write]
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile

LINE = re.compile(r"^(PASS|FAIL) (\S+)\s+frame (\d+)\s+(\w+)(?:/\d+)? (\S+) \(<= \S+\).*?outliers (\S+)% ")


def round_up(x, digits=2):
    """x rounded up to `digits` significant figures (thresholds read better that way)."""
    if x <= 0:
        return 0.0
    scale = 10 ** (digits - 1 - math.floor(math.log10(x)))
    return math.ceil(x * scale - 1e-9) / scale


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--orbitrace", default=os.path.join(root, "build-gold", "orbitrace"))
    ap.add_argument("--dir", default=os.path.join(root, "tests", "golden"))
    ap.add_argument("--seeds", type=int, nargs=2, default=[1, 2])
    ap.add_argument("--margin", type=float, default=2.0)
    ap.add_argument("--min-fail-percent", type=float, default=0.5,
                    help="floor for fail_percent: outlier counts of a few pixels vary a lot between seeds")
    ap.add_argument("--write", action="store_true", help="update golden.json and write NOISE.md")
    args = ap.parse_args()

    manifest_file = os.path.join(args.dir, "golden.json")
    with open(manifest_file) as f:
        manifest = json.load(f)
    seed_a, seed_b = args.seeds
    with tempfile.TemporaryDirectory(prefix="orbitrace_noise_") as tmp:
        subprocess.run([args.orbitrace, "golden", "update", args.dir, "--references", tmp,
                        "--seed", str(seed_a), "-q"], check=True, stdout=subprocess.DEVNULL)
        run = subprocess.run([args.orbitrace, "golden", "check", args.dir, "--references", tmp,
                              "--seed", str(seed_b), "--out-dir", os.path.join(tmp, "failures")],
                             stdout=subprocess.PIPE, text=True)
        if run.returncode not in (0, 1):
            sys.exit("golden check failed with exit code %d" % run.returncode)
    measured = {}  # case -> frame -> (metric, value, percent_over)
    for line in run.stdout.splitlines():
        m = LINE.match(line)
        if m:
            measured.setdefault(m.group(2), {})[int(m.group(3))] = (m.group(4), float(m.group(5)), float(m.group(6)))

    rows = ["| case | frame | metric | seed %d vs %d | outliers %% | threshold | fail_percent |" % (seed_a, seed_b),
            "|---|---|---|---|---|---|---|"]
    for case in manifest["cases"]:
        frames = case.get("frames", [0])
        values = [measured[case["name"]][f][1] for f in frames]
        percent = [measured[case["name"]][f][2] for f in frames]
        threshold = round_up(args.margin * max(values))
        fail_percent = round_up(max(args.margin * max(percent), args.min_fail_percent))
        for f, v, p in zip(frames, values, percent):
            rows.append("| %s | %d | %s | %.4g | %.3g | %.3g | %.3g |" % (case["name"], f, case["metric"], v, p,
                                                                        threshold, fail_percent))
        if args.write:
            case["threshold"] = threshold
            case["fail_percent"] = fail_percent
            case["noise"] = {"seeds": [seed_a, seed_b], "margin": args.margin, "value": values,
                             "percent_over": percent}
    table = "\n".join(rows)
    print(table)
    if args.write:
        with open(manifest_file, "w") as f:
            f.write(json.dumps(manifest, indent=2) + "\n")
        with open(os.path.join(args.dir, "NOISE.md"), "w") as f:
            f.write("# Golden thresholds from measured noise\n\n"
                    "Written by `tools/measure_golden_noise.py --write`. Every case was rendered with seeds %d and %d;\n"
                    "the table gives the case's metric between the two renders (RGB, the same code as\n"
                    "`orbitrace golden check`) and the share of pixels with a channel differing by more than the\n"
                    "case's pixel_threshold. threshold = %.3g x the largest value of the case;\n"
                    "fail_percent = max(%.3g x the largest outlier share, %.3g%%), because outlier counts of a few\n"
                    "pixels vary a lot from seed to seed.\n\n%s\n" % (seed_a, seed_b, args.margin, args.margin,
                                                                  args.min_fail_percent, table))


if __name__ == "__main__":
    main()

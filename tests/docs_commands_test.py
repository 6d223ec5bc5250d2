#!/usr/bin/env python3
"""Every command in README.md and docs/*.md runs as written (issue 20).

In a scratch folder holding copies of scenes/ and camera_paths/ and build/orbitrace (a link to the
binary under test):
- every ```sh block is run with `bash -e` (except the README's golden steps, which
  tests/cli/readme_golden_steps_test.cpp runs);
- every other `build/orbitrace render ...` line of a code block whose scene exists is run as
  written plus `--dry-run` (every flag and file checked, the scene loaded, nothing rendered);
  `build/orbitrace path|frames|info ...` lines whose files exist run as written; lines naming
  placeholders (SCENE.gltf, model.glb) are synopses and are counted, not run;
- every script a code block starts (`bash tools/x.sh`, `tools/farm/submit.sh ...`) exists and
  passes `bash -n`.
Usage: docs_commands_test.py SOURCE_DIR ORBITRACE_BINARY
"""
import glob
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile


def code_blocks(text):
    """(language, lines) of fenced and 4-space-indented blocks."""
    blocks = []
    for m in re.finditer(r"^```(\w*)\n(.*?)^```", text, re.S | re.M):
        blocks.append((m.group(1), m.group(2), m.start()))
    for m in re.finditer(r"(?:^|\n)\n((?:    \S.*\n)+)", text):
        blocks.append(("indented", "".join(l[4:] + "\n" for l in m.group(1).splitlines()), m.start()))
    return blocks


def commands(body):
    """Logical lines: backslash continuations joined, comments dropped."""
    out, cur = [], ""
    for line in body.splitlines():
        if line.rstrip().endswith("\\"):
            cur += line.rstrip()[:-1] + " "
            continue
        cur += line
        cmd = re.sub(r"\s+#\s.*$", "", cur).strip()
        cur = ""
        if cmd and not cmd.startswith("#"):
            out.append(cmd)
    return out


def main():
    src, binary = sys.argv[1], os.path.abspath(sys.argv[2])
    scratch = tempfile.mkdtemp(prefix="orbitrace_docs_")
    for d in ("scenes", "camera_paths"):
        shutil.copytree(os.path.join(src, d), os.path.join(scratch, d))
    os.makedirs(os.path.join(scratch, "build"))
    os.symlink(binary, os.path.join(scratch, "build", "orbitrace"))
    failures, ran, dry, synopses, scripts = [], 0, 0, 0, 0

    def run(cmd, where):
        p = subprocess.run(["bash", "-e", "-c", cmd], cwd=scratch, capture_output=True, text=True, timeout=300)
        if p.returncode != 0:
            failures.append(f"{where}: exit {p.returncode}: {cmd}\n{p.stderr[-2000:]}")

    docs = [os.path.join(src, "README.md")] + sorted(glob.glob(os.path.join(src, "docs", "*.md")))
    for doc in docs:
        text = open(doc, encoding="utf-8").read()
        rel = os.path.relpath(doc, src)
        golden = [(m.start(), m.end()) for m in re.finditer(r"<!-- golden-steps -->.*?<!-- /golden-steps -->", text, re.S)]
        for lang, body, pos in code_blocks(text):
            line_no = text.count("\n", 0, pos) + 1
            where = f"{rel}:{line_no}"
            if lang in ("sh", "bash"):
                if any(a <= pos < b for a, b in golden):
                    continue
                run(body, where)
                ran += 1
                continue
            if lang not in ("", "indented", "text"):
                continue
            for cmd in commands(body):
                words = shlex.split(cmd, posix=True) if cmd.count("'") % 2 == 0 else []
                if not words:
                    continue
                if words[0] in ("bash", "sh") and len(words) > 1 and words[1].startswith("tools/") or \
                        words[0].startswith("tools/") or words[0].startswith("bench/"):
                    script = words[1] if words[0] in ("bash", "sh") else words[0]
                    path = os.path.join(src, script)
                    if not os.path.isfile(path):
                        failures.append(f"{where}: {script} does not exist: {cmd}")
                    elif subprocess.run(["bash", "-n", path]).returncode != 0:
                        failures.append(f"{where}: {script} does not parse")
                    scripts += 1
                    continue
                if words[0] != "build/orbitrace" or len(words) < 3:
                    continue
                sub, first = words[1], words[2]
                if sub in ("render", "path", "frames", "info") and "[" not in cmd and "|" not in cmd.replace("'", ""):
                    if not os.path.exists(os.path.join(scratch, first)):
                        synopses += 1
                        continue
                    run(cmd + (" --dry-run" if sub == "render" else ""), where)
                    dry += sub == "render"
                    ran += sub != "render"
                else:
                    synopses += 1
    print(f"docs_commands_test: {ran} blocks/commands run, {dry} renders checked with --dry-run, "
          f"{scripts} scripts checked, {synopses} synopses or placeholders skipped")
    if ran < 1 or dry < 3:
        failures.append("too few commands found: the extraction is broken")
    if failures:
        print("\n".join(failures))
        print(f"kept for inspection: {scratch}")
        return 1
    shutil.rmtree(scratch)
    return 0


if __name__ == "__main__":
    sys.exit(main())

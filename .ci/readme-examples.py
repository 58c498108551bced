#!/usr/bin/env python3
"""Runs every `smcbench …` command of the README as written, in one scratch directory, in
order, with the binary of the given directory (CI: the one `cargo test` built) on PATH; fails
on the first non-zero exit.

Skipped: synopsis lines (with [options], placeholders such as FILE or DIR, alternatives `a|b`,
ellipses), lines of job scripts (with `$VAR` or globs), commands the README itself marks
as failing (an "exit 2" example in the same line), and lines marked `# not in CI` (long
measurements the README reports). Afterwards, every output must be under smcbench-out/."""
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
text = open(os.path.join(root, "README.md"), encoding="utf-8").read()

commands = []
# fenced sh blocks, with backslash continuations joined
for block in re.findall(r"```sh\n(.*?)```", text, re.S):
    joined = re.sub(r"\\\n\s*", " ", block)
    for line in joined.splitlines():
        if "# not in CI" in line:
            continue  # a long measurement the README reports (e.g. the 10⁶-run sweep)
        line = line.split(" #", 1)[0].strip() if " #" in line else line.strip()
        if line.startswith(("smcbench ", "smcbench-rt ")):
            commands.append(line)
# inline code in prose
for m in re.findall(r"`(smcbench [^`]+)`", text):
    # `smcbench sweep` alone names a command in prose; examples have arguments
    if len(m.split()) > 2:
        commands.append(" ".join(m.split()))

PLACEHOLDER = re.compile(r"\b(FILE|DIR|KEY|SPEC|N|B|J|MU|G|U|T|I/N|D/U|K)\b")


def runnable(cmd):
    if any(c in cmd for c in "[]…|$*<>"):
        return False
    if PLACEHOLDER.search(cmd.replace("--set", "")):
        return False
    return True


seen, todo = set(), []
for c in commands:
    if c not in seen and runnable(c):
        seen.add(c)
        todo.append(c)

binary_dir = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "target", "release"))
env = dict(os.environ, PATH=binary_dir + os.pathsep + os.environ["PATH"])
scratch = tempfile.mkdtemp(prefix="readme-examples-")
# files the README's commands refer to
for name in ("scenarios", "testdata"):
    os.symlink(os.path.join(root, name), os.path.join(scratch, name))
# the firmware builds (`smcbench pil --firmware target/firmware/…`: examples/firmware/pil.sh
# built them before this step)
os.mkdir(os.path.join(scratch, "target"))
os.symlink(os.path.join(root, "target", "firmware"), os.path.join(scratch, "target", "firmware"))
with open(os.path.join(scratch, "beta2.toml"), "w") as f:
    f.write("[controller]\nbeta2 = 0.2\n[sensor]\nnoise_std = 1e-5\n")

failed = 0
background = []
for cmd in todo:
    start = time.time()
    if cmd.endswith(" &"):
        # a server the next commands talk to (the twin): started, given a moment to listen,
        # and joined at the end
        background.append((cmd, subprocess.Popen(shlex.split(cmd[:-2]), cwd=scratch, env=env,
                                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE)))
        time.sleep(1.0)
        print(f"{'started':>16}  {0.0:6.1f} s  {cmd}")
        continue
    p = subprocess.run(shlex.split(cmd), cwd=scratch, env=env, capture_output=True, timeout=600)
    took = time.time() - start
    status = "ok" if p.returncode == 0 else f"FAILED (exit {p.returncode})"
    print(f"{status:>16}  {took:6.1f} s  {cmd}")
    if p.returncode != 0:
        failed += 1
        sys.stderr.write(p.stderr.decode(errors="replace")[-2000:])
for cmd, p in background:
    try:
        out, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
    status = "ok" if p.returncode == 0 else f"FAILED (exit {p.returncode})"
    print(f"{status:>16}  {'(bg)':>6}    {cmd}")
    if p.returncode != 0:
        failed += 1
        sys.stderr.write(err.decode(errors="replace")[-2000:])
print(f"readme-examples: {len(todo) - failed} passed, {failed} failed")
# every output of the README's commands is under the one ignored folder smcbench-out/ (a
# user's checkout stays clean): nothing else may appear beside what was put there above
stray = sorted(set(os.listdir(scratch)) - {"scenarios", "testdata", "target", "beta2.toml", "smcbench-out"})
if stray:
    print(f"readme-examples: outputs outside smcbench-out/: {', '.join(stray)}")
    failed += 1
sys.exit(1 if failed else 0)

#!/usr/bin/env python3
"""The README's Python section as a new user runs it: its install line exactly as written
(with the venv's `pip` and `python` first on PATH), its `python -c` line (checked against
the value its comment gives), then every ```python block of the whole README (the Python
section's and those of other sections, e.g. a user plant's) as a script of its own in a
scratch directory (with testdata/ linked in, as from the checkout's root), with nothing
installed but what that line installed.

    python3 python/readme-blocks.py VENV

VENV is a fresh virtual environment (python/run-tests.sh makes it). A block that says it
needs a SLURM cluster is the one not run (there is none here); every other block must exit 0.
"""

import os
import pathlib
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]


def readme():
    return (ROOT / "README.md").read_text(encoding="utf-8")


def section():
    text = readme()
    start = text.index("## From Python")
    return text[start : text.index("\n## ", start + 1)]


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    venv = pathlib.Path(sys.argv[1]).resolve()
    env = dict(os.environ, PATH=f"{venv / 'bin'}{os.pathsep}{os.environ['PATH']}")
    env.pop("PYTHONPATH", None)
    text = section()
    shell = "\n".join(re.findall(r"```sh\n(.*?)```", text, re.S)).splitlines()
    installs = [line for line in shell if line.startswith("pip install")]
    checks = [line for line in shell if line.startswith("python -c")]
    blocks = re.findall(r"```python\n(.*?)```", readme(), re.S)
    if len(installs) != 1 or len(checks) != 1 or len(blocks) < 2:
        sys.exit(f"README's Python section: want one install line, one `python -c` line and "
                 f"the Python blocks; found {len(installs)}, {len(checks)}, {len(blocks)}")

    # the line as written, comment and all, by the shell a user types it into
    print(f"== {installs[0]}", flush=True)
    subprocess.run(["bash", "-c", installs[0]], cwd=ROOT, env=env, check=True, timeout=1200)

    line = checks[0]
    want = re.search(r"#\s*(\S+)", line.split(")\"", 1)[1]).group(1).rstrip(",")
    print(f"== {line.split('#')[0].strip()}   (want {want})", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        got = subprocess.run(["bash", "-c", line], cwd=tmp, env=env, check=True, timeout=300,
                             capture_output=True, text=True).stdout.strip()
    if got != want:
        sys.exit(f"README's `python -c` line printed {got!r}, its comment says {want!r}")

    ran = 0
    for i, code in enumerate(blocks, 1):
        first = code.splitlines()[0]
        if "needs a SLURM cluster" in first:
            print(f"== block {i}: not run ({first.lstrip('# ')})", flush=True)
            continue
        with tempfile.TemporaryDirectory() as tmp:
            # the files the README's paths name, as from the checkout's root
            os.symlink(ROOT / "testdata", pathlib.Path(tmp) / "testdata")
            script = pathlib.Path(tmp) / f"readme_block_{i}.py"
            script.write_text(code, encoding="utf-8")
            print(f"== block {i}: {venv / 'bin' / 'python'} {script.name}", flush=True)
            r = subprocess.run([str(venv / "bin" / "python"), script.name], cwd=tmp, env=env,
                               timeout=900)
            if r.returncode != 0:
                sys.exit(f"README's Python block {i} exited with {r.returncode}:\n{code}")
            ran += 1
    print(f"== the README's install line, its check and {ran} of {len(blocks)} Python blocks ran")


if __name__ == "__main__":
    main()

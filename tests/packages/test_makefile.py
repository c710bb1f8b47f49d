"""The Makefile's Python probe: quiet on a machine with pyenv shims (a shim of a version
that is not selected prints "command not found" on stderr and fails), run once, and it
still selects the first Python >= 3.10."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHIM = """#!/bin/sh
echo {name} >> "{log}"
echo "pyenv: {name}: command not found" >&2
echo "The \\`{name}' command exists in these Python versions:" >&2
exit 127
"""
PRINT = "print-python: ; @echo [$(PYTHON)] [$(PYTHON)]"


def _fake_path(tmp_path: Path, failing: list[str], real: list[str]) -> tuple[dict, Path]:
    bin_dir, log = tmp_path / "bin", tmp_path / "calls.log"
    bin_dir.mkdir()
    for name in failing:
        (bin_dir / name).write_text(SHIM.format(name=name, log=log))
        (bin_dir / name).chmod(0o755)
    for name in real:  # a working interpreter (this one, >= 3.10) under that name
        (bin_dir / name).write_text(f'#!/bin/sh\necho {name} >> "{log}"\n'
                                    f'exec "{sys.executable}" "$@"\n')
        (bin_dir / name).chmod(0o755)
    env = {k: v for k, v in os.environ.items() if not k.startswith("MAKE") and k != "PYTHON"}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env['PATH']}"
    return env, log


def _probe(env: dict) -> subprocess.CompletedProcess:
    return subprocess.run(["make", "-s", "--no-print-directory", f"--eval={PRINT}",
                           "print-python"], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=60, check=False)


pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="needs GNU make")


def test_pyenv_shims_are_probed_quietly_and_once(tmp_path):
    env, log = _fake_path(tmp_path, ["python3.13", "python3.12"], ["python3.11"])
    out = _probe(env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[python3.11] [python3.11]"  # the first that works
    assert out.stderr == ""  # no "command not found" lines
    # one probe for two uses: each shim ran once, the probe stopped at the first hit
    assert log.read_text().split() == ["python3.13", "python3.12", "python3.11"]


def test_no_python_at_all_selects_nothing_quietly(tmp_path):
    names = ["python3.13", "python3.12", "python3.11", "python3.10", "python3"]
    env, log = _fake_path(tmp_path, names, [])
    out = _probe(env)
    assert (out.returncode, out.stdout.strip(), out.stderr) == (0, "[] []", "")
    assert log.read_text().split() == names


def test_python_given_skips_the_probe(tmp_path):
    env, log = _fake_path(tmp_path, ["python3.13"], [])
    env["PYTHON"] = sys.executable
    out = _probe(env)
    assert out.stdout.strip() == f"[{sys.executable}] [{sys.executable}]"
    assert not log.exists()

"""``pcpg lifecycle NODE TRANSITION`` against the node executables (separate processes):
the README's lifecycle commands run as written (two managed nodes started unconfigured,
configured, activated, one deactivated, both shut down and their processes gone), and
the exit codes: 1 for a transition refused or failed (a bad parameter fails configure,
named in the node's log), 2 for no such node."""

from __future__ import annotations

import os
import re
import subprocess

import pytest

from .conftest import CONFIG, ROOT, executable

pytestmark = pytest.mark.ros

TIMEOUT = 240.0  # a whole script under a loaded machine: node starts, ~10 service calls


def readme_lifecycle_block() -> str:
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```bash\n(.*?)```", text, re.S)
    found = [b for b in blocks if "pcpg lifecycle" in b and "autostart:=false" in b]
    assert len(found) == 1, "one README bash block with the lifecycle commands"
    return found[0]


def test_the_readme_lifecycle_commands_run_as_written(ros_env):
    script = readme_lifecycle_block()
    assert ".venv/bin/" in script and "autostart:=false" in script
    if not (ROOT / ".venv" / "bin" / "pcpg").exists():
        pytest.fail("the README's .venv/bin/pcpg is not installed (make venv)")
    done = subprocess.run(["bash", "-c", script], cwd=ROOT, env=ros_env, capture_output=True,
                          text=True, timeout=TIMEOUT, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    assert lines == [
        "/car1/pcpg_predictor: configure done; state inactive",
        "/car1/pcpg_predictor: activate done; state active",
        "/car1/pcpg_corrector: configure done; state inactive",
        "/car1/pcpg_corrector: activate done; state active",
        "/car1/pcpg_corrector: deactivate done; state inactive",
        "/car1/pcpg_corrector: inactive",
        "/car1/pcpg_predictor: shutdown done; state finalized",
        "/car1/pcpg_corrector: shutdown done; state finalized",
    ], done.stdout
    # the nodes' own logs: remapped inputs subscribed at activate, gone at deactivate
    assert done.stderr.count("Configured (inactive)") == 2, done.stderr
    assert "Predictor ready" in done.stderr and "Corrector ready" in done.stderr
    assert "Deactivated: no planning, nothing published." in done.stderr
    assert done.stderr.count("Shut down from") == 2, done.stderr


def test_exit_codes_refused_failed_and_missing(ros_env, processes):
    ns = f"/lc_{os.getpid()}"
    node = f"{ns}/pcpg_corrector"
    proc = subprocess.Popen(
        [executable("pcpg-corrector"), "--ros-args", "--params-file", str(CONFIG),
         "-r", f"__ns:={ns}", "-p", "autostart:=false", "-p", "method:=magic"],
        env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    processes.append(proc)
    pcpg = executable("pcpg")

    def lifecycle(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([pcpg, "lifecycle", *args], env=ros_env, capture_output=True,
                              text=True, timeout=120, check=False)

    refused = lifecycle(node, "activate")  # not from unconfigured
    assert refused.returncode == 1, refused.stdout + refused.stderr
    assert refused.stdout.strip() == (f"{node}: activate refused or failed; state "
                                      "unconfigured (the node's log says why).")
    failed = lifecycle(node, "configure")  # the bad method
    assert failed.returncode == 1, failed.stdout + failed.stderr
    assert "state unconfigured" in failed.stdout
    assert lifecycle(node, "get").stdout.strip() == f"{node}: unconfigured"
    down = lifecycle(node, "shutdown")
    assert down.returncode == 0 and "state finalized" in down.stdout, down.stdout
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, out
    assert "configure failed: Parameter 'method' = 'magic' is not allowed" in out, out
    assert "Traceback" not in out
    missing = lifecycle(f"{ns}/nobody", "get", "--timeout", "1")
    assert missing.returncode == 2
    assert f"no answer from {ns}/nobody/get_state within 1 s" in missing.stderr

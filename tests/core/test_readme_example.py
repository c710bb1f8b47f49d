"""The README's "Use as a library" example runs as written, and drives its ego safely.

The first ``python`` block of that section is executed from the checkout's root, exactly
as a reader would paste it; the test then reads its ``decisions`` and the world it
stepped, so the README cannot drift from the API.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
from pathlib import Path

import numpy as np

from pcpg_sim.core.geometry import rect_corners, rects_overlap

ROOT = Path(__file__).resolve().parents[2]


def readme_example() -> str:
    """The first python block after the heading "## Use as a library"."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Use as a library\n"):]
    match = re.search(r"```python\n(.*?)```", section, re.S)
    assert match is not None, "no python block in the README's 'Use as a library'"
    return match.group(1)


def run_example() -> tuple[dict[str, object], str]:
    scope: dict[str, object] = {"__name__": "__readme__"}
    out = io.StringIO()
    here = os.getcwd()
    os.chdir(ROOT)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(readme_example(), "README.md", "exec"), scope)
    finally:
        os.chdir(here)
    return scope, out.getvalue()


def test_the_readme_example_drives_20_ticks_without_a_collision() -> None:
    scope, printed = run_example()
    decisions = scope["decisions"]
    assert isinstance(decisions, list) and len(decisions) == 20
    commands = np.array([d.command for d in decisions])
    assert commands.shape == (20, 2) and np.all(np.isfinite(commands))
    config = scope["config"]
    assert np.all(np.abs(commands) <= config.accel_max + 1e-9)  # type: ignore[attr-defined]
    assert not any(d.diagnostics.fallback for d in decisions)
    assert all(d.diagnostics.players == 3 for d in decisions)  # ego + 2 cars
    # one printed line per tick with its command, then the smallest gap
    lines = printed.strip().splitlines()
    assert len(lines) == 21 and all("command=(" in line for line in lines[:20])
    for line, c in zip(lines, commands):
        assert f"({c[0]:+.2f}, {c[1]:+.2f})" in line
    # no collision: every box gap the example measured is positive, and no two oriented
    # rectangles (each along its velocity) of the world it stepped overlap at any tick
    gaps = scope["gaps"]
    assert isinstance(gaps, list) and len(gaps) == 40 and min(gaps) > 0.0
    assert math.isclose(float(lines[-1].split()[3]), min(gaps), abs_tol=5e-3)
    world, size = scope["world"], scope["size"]
    assert isinstance(world, list) and len(world) == 21
    for snapshot in world:
        boxes = {k: rect_corners(p, math.atan2(v[1], v[0]), *size[k])  # type: ignore[index]
                 for k, (p, v) in snapshot.items()}
        for k in ("lead", "oncoming"):
            assert not rects_overlap(boxes["ego"], boxes[k])


def test_the_readme_example_uses_what_it_sets() -> None:
    """The per-agent settings and the overrides of the example are in force."""
    scope, _ = run_example()
    planner, config = scope["planner"], scope["config"]
    got = (config.k1, config.time_budget, config.footprint_circles)  # type: ignore[attr-defined]
    assert got == (2.5, 1.0, 3)
    beliefs = planner.beliefs  # type: ignore[attr-defined]
    assert beliefs.settings["lead"].desired_speed == 4.5
    assert beliefs.settings["lead"].theta == 2.0
    assert beliefs.settings["oncoming"].model.value == "path"
    assert planner.max_others == 4  # type: ignore[attr-defined]
    last = scope["decisions"][-1]  # type: ignore[index]
    assert last.ego_action.shape == (2,)  # the ego planar among a path car
    assert last.corrected.ids == ("ego", "lead", "oncoming")

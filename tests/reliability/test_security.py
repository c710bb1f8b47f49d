"""Security: YAML only through the safe loader, no eval/exec/pickle of anything (bags and
topics included) in the sources, and DDS kept to this machine in tests and CI."""

from __future__ import annotations

import ast
import os
import re

import pytest

from .conftest import ROOT

SOURCES = sorted((ROOT / "src").rglob("*.py"))
FORBIDDEN_CALLS = {"eval", "exec", "compile", "__import__"}
FORBIDDEN_MODULES = {"pickle", "cPickle", "dill", "marshal", "shelve", "jsonpickle"}
YAML_SAFE = {"safe_load", "safe_load_all", "safe_dump", "safe_dump_all", "dump", "YAMLError"}


def _calls(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            yield node


def test_the_sources_were_found():
    assert len(SOURCES) > 30


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_unsafe_loading(path):
    tree = ast.parse(path.read_text("utf8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import | ast.ImportFrom):
            names = [a.name for a in node.names] + [getattr(node, "module", None) or ""]
            assert not {n.split(".")[0] for n in names} & FORBIDDEN_MODULES, path
    for call in _calls(tree):
        func = call.func
        if isinstance(func, ast.Name):
            assert func.id not in FORBIDDEN_CALLS, f"{path}:{call.lineno}: {func.id}()"
        if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name) \
                and func.value.id == "yaml":
            assert func.attr in YAML_SAFE, f"{path}:{call.lineno}: yaml.{func.attr}()"


def test_dds_stays_on_this_machine_in_tests_and_ci():
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"  # tests/conftest.py
    assert 0 <= int(os.environ["ROS_DOMAIN_ID"]) <= 101  # one per xdist worker
    assert re.search(r"^export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST$",
                     (ROOT / ".ci" / "run").read_text(), re.M)
    assert re.search(r"^export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST$",
                     (ROOT / "Makefile").read_text(), re.M)
    conftest = (ROOT / "tests" / "conftest.py").read_text()
    assert 'os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"' in conftest

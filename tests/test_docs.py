"""Docs that are derived from the code stay derived."""
from __future__ import annotations

import runpy

import pytest
from conftest import REPO

pytestmark = pytest.mark.light  # in-process only (conftest: may run beside solo tests)


def test_the_parameter_reference_is_what_the_node_tables_say():
    render = runpy.run_path(str(REPO / "scripts" / "param_table.py"))["render"]
    assert (REPO / "docs" / "parameters.md").read_text() == render(), \
        "docs/parameters.md is stale: python scripts/param_table.py > docs/parameters.md"


def test_the_foxglove_layout_is_json_and_names_only_topics_the_stack_publishes():
    import json
    import re
    layout = json.loads((REPO / "docs" / "foxglove_layout.json").read_text())
    text = json.dumps(layout["configById"])
    topics = set(re.findall(r'"(/[a-z_/]+)(?:\.|")', text))
    known = {"/sim_bridge/arena", "/sim_bridge/markers", "/sensors", "/motors",
             "/homeokinetic/errors", "/homeokinetic/guidance"}
    assert topics and topics <= known, topics - known

    def panels(node):
        return [node] if isinstance(node, str) else panels(node["first"]) + panels(
            node["second"])
    assert set(panels(layout["layout"])) == set(layout["configById"])
    # Foxglove's keys: a panel's title is foxglovePanelTitle; plots on receive time (headers
    # carry sim time, a bag's log time is the wall clock: header stamps showed nothing)
    plots = [c for k, c in layout["configById"].items() if k.startswith("Plot!")]
    assert plots and all("foxglovePanelTitle" in c and "title" not in c for c in plots)
    assert {p["timestampMethod"] for c in plots for p in c["paths"]} == {"receiveTime"}


def test_every_test_the_docs_name_exists():
    """A doc that names `test_file.py::test_name` (or a test after a file named earlier in
    its cell) names a test that is there: a renamed test makes the docs stale."""
    import re
    tests = {}
    for path in (REPO / "tests").glob("test_*.py"):
        tests[path.name] = set(re.findall(r"^def (test_\w+)", path.read_text(), re.M))
    every = set().union(*tests.values())
    missing = []
    for doc in [REPO / "README.md", *(REPO / "docs").glob("*.md")]:
        text = doc.read_text()
        for file, name in re.findall(r"(test_\w+\.py)::(test_\w+)", text):
            if name not in tests.get(file, ()):
                missing.append(f"{doc.name}: {file}::{name}")
        for name in re.findall(r"`(test_\w+)`", text):
            if name not in every:
                missing.append(f"{doc.name}: {name}")
    assert not missing, missing


def test_every_file_the_docs_link_to_exists():
    """Relative links and images in README.md and docs/*.md point at files that are there
    (figures and tables are regenerated and renamed; a stale link is a broken page)."""
    import re
    missing = []
    for doc in [REPO / "README.md", *(REPO / "docs").glob("*.md")]:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", doc.read_text()):
            if "://" in target:
                continue
            if not (doc.parent / target).exists():
                missing.append(f"{doc.name}: {target}")
    assert not missing, missing


def test_the_claims_table_is_what_the_committed_sweep_data_gives():
    """docs/results.md's claims table is scripts/claims.py's verdicts over the sweep data
    in docs/results/<engine>/ (a changed sweep or predicate makes it stale)."""
    import runpy
    claims = runpy.run_path(str(REPO / "scripts" / "claims.py"))
    assert claims["current"]() == claims["render"](), \
        "docs/results.md claims table is stale: python scripts/claims.py"

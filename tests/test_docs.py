"""Docs that are derived from the code stay derived."""
from __future__ import annotations

import runpy

from conftest import REPO


def test_the_parameter_reference_is_what_the_node_tables_say():
    render = runpy.run_path(str(REPO / "scripts" / "param_table.py"))["render"]
    assert (REPO / "docs" / "parameters.md").read_text() == render(), \
        "docs/parameters.md is stale: python scripts/param_table.py > docs/parameters.md"

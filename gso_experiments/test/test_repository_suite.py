"""`colcon test --packages-select gso_experiments`: the repository's test suite, run from
here (the tests live in the repository's tests/, shared by the four packages). The fast
part by default; GSO_COLCON_TEST_ALL=1 runs every test, node processes included."""
import os
import subprocess
import sys
from pathlib import Path


def test_the_repository_test_suite_passes():
    repo = Path(__file__).resolve().parents[2]  # (through colcon's symlinks to the source)
    marker = [] if os.environ.get("GSO_COLCON_TEST_ALL") else ["-m", "not ros"]
    res = subprocess.run([sys.executable, "-m", "pytest", "-q", str(repo / "tests"), *marker,
                          "-p", "no:cacheprovider"], cwd=repo, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]

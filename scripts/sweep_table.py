"""Markdown table of a sweep: mean ± std (population, as sweep.json) over the seeds, per
gamma, of chosen columns.

    python scripts/sweep_table.py out/repro/reward_speed mean_abs_v mean_abs_omega_z \
        spin_share axis_changes

(The tables in docs/results.md are made with it from each sweep's runs.csv.)
"""
import csv
import statistics
import sys
from pathlib import Path


def table(sweep_dir: Path, columns: list[str]) -> str:
    with open(sweep_dir / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    missing = [c for c in columns if rows and c not in rows[0]]
    if missing:
        raise SystemExit(f"{sweep_dir}/runs.csv has no column {missing}")
    gammas = sorted({float(r["gamma"]) for r in rows})
    stats = {c: {g: [float(r[c]) for r in rows if float(r["gamma"]) == g and r[c] != ""]
                 for g in gammas} for c in columns}
    lines = ["| γ | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
    for g in gammas:
        cells = []
        for c in columns:
            largest = max(abs(statistics.fmean(v)) for v in stats[c].values() if v)
            digits = 0 if largest >= 20 else 3 if largest < 1 else 2  # one format a column
            values = stats[c][g]
            # std over the seeds as sweep.json gives it (population: numpy's default)
            cells.append(f"{statistics.fmean(values):.{digits}f} ± "
                         f"{statistics.pstdev(values):.{digits}f}")
        lines.append(f"| {g:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    print(table(Path(sys.argv[1]), sys.argv[2:]))

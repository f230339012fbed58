"""Markdown table of a sweep: mean ± std over the seeds, per gamma, of chosen measures, as
the sweep's own aggregate (`sweep.json`, per_gamma) gives them.

    python scripts/sweep_table.py out/repro/reward_speed mean_abs_v mean_abs_omega_z \
        spin_share axis_changes

(The tables in docs/results.md are made with it.)
"""
import json
import sys
from pathlib import Path


def table(sweep_dir: Path, columns: list[str]) -> str:
    per_gamma = json.loads((sweep_dir / "sweep.json").read_text())["per_gamma"]
    gammas = sorted(per_gamma, key=float)
    missing = [c for c in columns if not any(c in per_gamma[g] for g in gammas)]
    if missing:
        raise SystemExit(f"{sweep_dir}/sweep.json has no measure {missing}")
    digits = {}  # one format a column
    for c in columns:
        largest = max(abs(per_gamma[g][c]["mean"]) for g in gammas if c in per_gamma[g])
        digits[c] = 0 if largest >= 20 else 3 if largest < 1 else 2
    lines = ["| γ | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
    for g in gammas:
        cells = [f"{per_gamma[g][c]['mean']:.{digits[c]}f} ± {per_gamma[g][c]['std']:.{digits[c]}f}"
                 if c in per_gamma[g] else "-" for c in columns]
        lines.append(f"| {float(g):g} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    print(table(Path(sys.argv[1]), sys.argv[2:]))

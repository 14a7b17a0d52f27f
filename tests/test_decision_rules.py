"""scripts/decision_rules.py: the committed rules.md is what it writes from the committed runs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "decision_rules.py"


def test_rules_md_is_what_the_script_writes_from_the_committed_runs():
    res = subprocess.run([sys.executable, str(SCRIPT)], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    assert res.stdout == (ROOT / "results" / "decision" / "rules.md").read_text()
    # 30 runs per rule, arena and optimiser, and the 32 rows of the rule's effect
    assert "30 to 30" in res.stdout
    effect = res.stdout.split("## What the fixed rule changes")[1]
    assert sum(line.startswith("| map") for line in effect.splitlines()) == 32
    assert all(line.endswith("| 30 |") for line in effect.splitlines() if line.startswith("| map"))


def test_a_folder_without_runs_csv_is_one_line_and_exit_2(tmp_path):
    res = subprocess.run([sys.executable, str(SCRIPT), "--fixed", str(tmp_path)], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.strip().splitlines() == [
        f"error: {tmp_path}: holds no runs.csv (write it with python -m experiments report "
        f"{tmp_path})"]


def test_sweeps_with_other_seeds_are_one_line_and_exit_2(tmp_path):
    import pandas as pd

    runs = pd.read_csv(ROOT / "results" / "decision" / "fixed" / "runs.csv")
    (tmp_path / "fixed").mkdir()
    runs[runs["seed"] != 7].to_csv(tmp_path / "fixed" / "runs.csv", index=False)
    res = subprocess.run([sys.executable, str(SCRIPT), "--fixed", str(tmp_path / "fixed")],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and res.stdout == "", res.stderr[-2000:]
    [line] = res.stderr.strip().splitlines()
    assert line.startswith("error: map1 mopso: the two sweeps hold other seeds (front rule: [0, ")
    fixed_seeds = line.split("fixed rule: ")[1]
    assert ", 6, 8," in fixed_seeds and ", 7," not in fixed_seeds

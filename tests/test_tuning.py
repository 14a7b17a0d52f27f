"""The tuner: the protocol's checks, same trials twice, a restart that continues exactly."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("optuna")

from experiments.tuning.instances import Instance, run_overrides  # noqa: E402
from experiments.tuning.outputs import best_so_far, tuned_yaml  # noqa: E402
from experiments.tuning.protocol import TuningError, load_protocol, load_space  # noqa: E402
from experiments.tuning.score import instance_score  # noqa: E402
from experiments.tuning.study import TRIALS, tune  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _tiny(out: Path, trials: int) -> dict:
    return load_protocol(["algorithm=mopso", f"trials={trials}", "startup_trials=1",
                          "budget_evaluations=200", "planner.distance=euclidean",
                          "train.generator_seeds=[100]", "train.run_seeds=[0]", "jobs=1",
                          f"out={out}", "config_dir=null"])


def test_same_trials_twice_and_a_restart_continues_exactly(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    rows_a = tune(_tiny(a, 2), "mopso", a)
    rows_b = tune(_tiny(b, 2), "mopso", b)
    assert rows_a == rows_b
    assert (a / "mopso" / TRIALS).read_bytes() == (b / "mopso" / TRIALS).read_bytes()
    assert rows_a[0]["params"] != rows_a[1]["params"]
    # a's two trials are replayed (not planned again) and a third added: as if run at once
    tune(_tiny(a, 3), "mopso", a)
    c = tmp_path / "c"
    tune(_tiny(c, 3), "mopso", c)
    assert (a / "mopso" / TRIALS).read_bytes() == (c / "mopso" / TRIALS).read_bytes()
    # another protocol in the same folder is refused
    with pytest.raises(TuningError, match="another protocol"):
        tune(load_protocol(["algorithm=mopso", "trials=1", "sampler_seed=5",
                            "budget_evaluations=200", "planner.distance=euclidean",
                            "train.generator_seeds=[100]", "train.run_seeds=[0]", "jobs=1"]),
             "mopso", a)


def test_the_score_and_the_failure_penalty():
    ref = {"status": "reached", "total_energy_J": 100.0, "total_time_s": 10.0}
    run = {"status": "reached", "total_energy_J": 90.0, "total_time_s": 12.0}
    assert instance_score(run, ref, 2.0) == pytest.approx(0.5 * (0.9 + 1.2))
    assert instance_score({**run, "status": "stuck"}, ref, 2.0) == 2.0
    big = {"status": "max_steps", "total_energy_J": 500.0, "total_time_s": 10.0}
    assert instance_score(big, ref, 2.0) == pytest.approx(3.0)
    assert best_so_far([3.0, 1.0, 2.0, 0.5]) == [3.0, 1.0, 1.0, 0.5]


def test_every_optimiser_has_a_space_and_the_same_protocol():
    protocol = load_protocol(["algorithm=nsga2"])
    for name in ("mopso", "nsga2", "smsemoa"):
        assert load_space(name)
    inst = Instance("generated", 100, 1)
    ov = run_overrides(protocol, "nsga2", inst, ["algorithm.pop_size=50"])
    assert ov[:4] == ["algorithm=nsga2", "arena=generated", "seed=1",
                      "arena.generator_seed=100"]
    assert f"budget.evaluations={protocol['budget_evaluations']}" in ov
    assert not set(protocol["train"]["generator_seeds"]) & set(protocol["test"]["generator_seeds"])
    assert not {"map1", "map2"} - set(protocol["test"]["arenas"])


def test_the_tuned_config_inherits_and_names_itself():
    protocol = load_protocol(["algorithm=nsga2"])
    rows = [{"number": 0, "value": 1.1, "failed": 0,
             "params": {"pop_size": 50, "crossover.eta": 3.5}},
            {"number": 1, "value": 0.9, "failed": 0,
             "params": {"pop_size": 100, "crossover.eta": 7.25}}]
    text = tuned_yaml("nsga2", "NSGA-II", protocol, rows)
    assert "  - nsga2\n" in text and "name: nsga2_optuna\n" in text
    assert "pop_size: 100\ncrossover:\n  eta: 7.25\n" in text
    assert "trial 1 of 2" in text


@pytest.mark.parametrize("args, expected", [
    (["colour=red"], "colour=red: unknown key"),
    (["algorithm=nsga2", "trials=0"], "trials=0: must be a positive integer"),
    (["algorithm=simplex"], "algorithm=simplex: no search space"),
    ([], "algorithm=None: missing"),
    (["algorithm=mopso", "test.generator_seeds=[100]"], "must not be training arenas"),
])
def test_bad_tuning_input_is_one_line_exit_2(tmp_path, args, expected):
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    res = subprocess.run([sys.executable, "-m", "experiments", "tune", *args,
                          f"out={tmp_path}", "config_dir=null"], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and expected in lines[0], \
        res.stderr


def test_tuned_against_tuned_pairs_by_instance_and_summary_rewrites_test_md(tmp_path):
    from experiments.tuning.outputs import paired_lines, read_test, write_test

    rows = []
    for i in range(8):
        inst = f"generated20{i % 4}/seed{i // 4}" if i < 6 else f"map1/seed{i}"
        for config, score in (("nsga2", 1.0), ("mopso", 0.98 - 0.001 * i),
                              ("nsga2_optuna", 1.0), ("mopso_optuna", 1.0 + 0.001 * (i - 3.5))):
            rows.append({"algorithm": config.split("_")[0], "config": config,
                         "instance": inst, "status": "reached", "steps": 9,
                         "total_energy_J": 30000.0, "total_time_s": 400.0, "score": score})
    lines = paired_lines(rows)
    cells = [ln[2:-2].split(" | ") for ln in lines if ln.startswith("| ") and "---" not in ln]
    table = {tuple(c[:3]): c for c in cells[1:]}
    assert len(table) == 6  # 2 pairs (default, tuned) x generated, hand-made, all
    default = table[("mopso", "nsga2", "all")]
    assert default[3:5] == ["8", "8"]  # 8 pairs, MOPSO lower in all 8
    assert default[5].startswith("-2.35 %")  # the Walsh averages' median of -2.0 .. -2.7
    assert default[-1] == "A lower"  # exact p = 2 / 2**8, Holm over 6 rows: 0.047
    assert table[("mopso", "nsga2", "generated")][-1] == "inconclusive"  # 2/64 x 5 = 0.16
    assert table[("mopso_optuna", "nsga2_optuna", "all")][-1] == "equivalent"
    assert ("mopso", "smsemoa", "all") not in table  # no SMS-EMOA rows: no pair
    write_test(tmp_path, rows)
    before = (tmp_path / "test.md").read_text()
    (tmp_path / "test.md").unlink()
    res = subprocess.run([sys.executable, "-m", "experiments", "tune", "action=summary",
                          f"out={tmp_path}", "config_dir=null"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "test.md").read_text() == before
    assert read_test(tmp_path)[0]["score"] == 1.0
    empty = tmp_path / "empty"
    empty.mkdir()
    res = subprocess.run([sys.executable, "-m", "experiments", "tune", "action=summary",
                          f"out={empty}", "config_dir=null"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "test.csv" in res.stderr


@pytest.mark.parametrize("override, line", [
    ("out={file}", "out={file}: is a file, not a folder"),
    ("out={file}/sub", "out={file}/sub: cannot be created (Not a directory)"),
    ("config_dir=/proc/boxpush_tuned", "config_dir=/proc/boxpush_tuned: cannot be created ("),
    ("reference_algorithm=pso", "reference_algorithm=pso: unknown algorithm (available: mopso,"),
    ("test.arenas=[map1,map9]", "test.arenas=map9: unknown arena (available: generated,"),
    ("planner.max_steps=1000000000", "planner.max_steps=1000000000: must be at most "
                                     "100,000"),
    ("planner.distance=warp", "planner.distance=warp: must be one of euclidean, geodesic, "),
])
def test_a_bad_protocol_value_is_one_line_before_any_run(override, line, tmp_path):
    """Values the tuner's runs or its writes would only fail on later, in worker processes
    (a traceback each), are refused when the protocol is read."""
    afile = tmp_path / "afile"
    afile.write_text("")
    override, line = (x.replace("{file}", str(afile)) for x in (override, line))
    with pytest.raises(TuningError) as info:
        load_protocol(["algorithm=mopso", f"out={tmp_path / 'out'}", override])
    assert info.value.line().startswith(line), info.value.line()

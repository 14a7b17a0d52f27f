"""The command line: range rewriting, subcommand dispatch, one-line errors for bad input."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from experiments import cli
from experiments.launch import prevalidate as pv
from experiments.launch.messages import UsageError
from experiments.launch.ranges import rewrite_ranges

ROOT = Path(__file__).resolve().parents[1]


def _python_m(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    return subprocess.run([sys.executable, "-m", "experiments", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("arg, expected", [
    ("seed=0..9", "seed=range(0,10)"),
    ("seed=3..3", "seed=range(3,4)"),
    ("x.y=-2..1", "x.y=range(-2,2)"),
    ("seed=7", "seed=7"),
    ("seed=range(0,3)", "seed=range(0,3)"),
    ("hydra.sweep.dir=../out", "hydra.sweep.dir=../out"),
    ("hydra.run.dir=..", "hydra.run.dir=.."),
    ("-m", "-m"),
    ("--cfg", "--cfg"),
])
def test_rewrite_ranges(arg, expected):
    assert rewrite_ranges([arg]) == [expected]


@pytest.mark.parametrize("arg", ["seed=5..2", "seed=0..", "seed=..3", "seed=a..3",
                                 "seed=0...3", "seed=1.5..3", "seed=0..4,7"])
def test_malformed_range_is_a_usage_error(arg):
    with pytest.raises(UsageError, match="malformed range"):
        rewrite_ranges(["-m", arg])


def test_sweep_jobs_follow_the_config_params():
    jobs = pv.sweep_jobs(["seed=range(0,3)"], {"arena": "map1,map2", "algorithm": "mopso,nsga2"})
    assert len(jobs) == 12
    assert jobs[0] == ["arena=map1", "algorithm=mopso", "seed=0"]
    # a command-line value replaces the config's sweep of that key
    jobs = pv.sweep_jobs(["arena=map1", "seed=range(0,2)"], {"arena": "map1,map2",
                                                              "algorithm": "mopso,nsga2"})
    assert {tuple(j) for j in jobs} == {("arena=map1", f"algorithm={a}", f"seed={s}")
                                        for a in ("mopso", "nsga2") for s in (0, 1)}
    assert len(jobs) == 4


def test_help_lists_the_subcommands(capsys):
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "run " in out and "report " in out and "seed=0..9" in out
    assert cli.main([]) == 2


def test_unknown_subcommand(capsys):
    assert cli.main(["plot"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "plot" in err and "run, report" in err


# Every kind of bad input of the issue, checked in-process (the same code path as the
# command: the run is refused before the Hydra app starts). key: what the line must start with.
BAD = [
    (["arena=map9"], "error: arena=map9: unknown (available: generated, large, map1, map2,"),
    (["algorithm=pso"], "error: algorithm=pso: unknown (available: mopso, mopso_dynamic, "
                        "mopso_optuna, mopso_tuned, nsga2, nsga2_optuna, smsemoa, "
                        "smsemoa_optuna)"),
    (["seed=abc"], "error: seed=abc: must be an integer"),
    (["model.mass_kg=heavy"], "error: model.mass_kg=heavy: must be a number"),
    # an element of a list of numbers: OmegaConf's message spans four lines
    (["arena.start=[true,2,0]"], "error: arena.start[0]=True: must be a number"),
    (["arena.bounds=[0,0,x,12]"], "error: arena.bounds[2]='x': must be a number"),
    (["model.mas_kg=1"], "error: model.mas_kg=1: unknown key (allowed under model: "),
    (["+model.mas_kg=1"], "error: +model.mas_kg=1: cannot add keys"),
    (["~seed"], "error: ~seed: cannot delete keys"),
    (["model.mass_kg=-1"], "error: model.mass_kg=-1.0: must be > 0"),
    (["model.f_trans_min_n=-2"], "error: model.f_trans_min_n=-2.0: must be > 0"),
    (["model.f_rot_min_n=50", "model.f_rot_max_n=10"],
     "error: model.f_rot_min_n=50.0: lower bound must not exceed upper bound "
     "model.f_rot_max_n=10.0"),
    (["budget.evaluations=0"], "error: budget.evaluations=0: must be a positive integer"),
    (["planner.max_steps=1000000000"], "error: planner.max_steps=1000000000: must be at most "
                                       "100,000"),
    (["budget.evaluations=-10"], "error: budget.evaluations=-10: must be a positive integer"),
    (["-m", "seed=5..2"], "error: seed=5..2: malformed range"),
    (["-m", "seed=0..x"], "error: seed=0..x: malformed range"),
    (["arena.start=[7.0,4.0,0.0]"], "error: arena.start=[7.0, 4.0, 0.0]: inside an obstacle"),
    (["arena.goal=[12.0,7.0]"], "error: arena.goal=[12.0, 7.0]: inside an obstacle"),
    (["seed=0,1"], "error: seed=0,1: a sweep needs -m"),
    (["-m", "arena=map1", "algorithm=nsga2", "seed=0,x"], "error: seed=x: must be"),
    (["algorithm=nsga2", "algorithm.w=0.3"], "error: algorithm.w=0.3: unknown key"),
    (["budget.evaluations=550"], "error: budget.evaluations=550: must be a multiple of "
                                 "algorithm.pop_size=100"),
    (["model.min_clearance_m=0"], "error: model.min_clearance_m=0.0: must be > 0"),
    (["arena.start=[0.7,5.0,0.0]"], "error: arena.start=[0.7, 5.0, 0.0]: the box and robots "
                                    "need clearance >= model.min_clearance_m=0.05 m there"),
    (["model.f_rot_max_n=-5"], "error: model.f_rot_max_n=-5.0: must be > 0"),
    (["-m", "seed=0..99999999"], "error: seed=0..99999999: range too large"),
    (["seed=1..3"], "error: seed=1..3: a sweep needs -m (python -m experiments run -m seed=1..3)"),
    (["-m", "seed=0,1", "report.confirmatory.metrics=[energy]"],
     "error: report.confirmatory.metrics='energy': must be among total_energy_J, "),
    (["report.equivalence_margin=0"], "error: report.equivalence_margin=0.0: must be a number "
                                      "between 0 and 1"),
    (["report.confirmatory.metrics=energy"], "error: report.confirmatory.metrics=energy: "),
    # budget.equal_cpu (conf/equal_cpu.csv): an unknown level, an algorithm the table lacks,
    # a level without the overlay that sets its budget
    (["+experiment=equal_cpu", "budget.equal_cpu=bogus"], "error: budget.equal_cpu='bogus': "
                                                          "must be one of "),
    (["+experiment=equal_cpu", "algorithm=mopso_dynamic"], "error: algorithm.name='mopso_dynamic"
                                                           "': has no equal-CPU budget at "),
    (["budget.equal_cpu=nsga2@10000", "algorithm=mopso"], "error: budget.evaluations=10000: "
                                                          "must be "),
]


@pytest.mark.parametrize("args, line", BAD)
def test_bad_input_is_one_line_exit_2(args, line, tmp_path, capsys):
    out = tmp_path / "out"
    code = cli.main(["run", *args, f"hydra.run.dir={out}", f"hydra.sweep.dir={out}"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith(line), err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("args, key", [
    (["model.mass_kg=-1"], "model.mass_kg=-1.0"),
    (["-m", "seed=5..2"], "seed=5..2"),
    (["seed=abc"], "seed=abc"),
])
def test_bad_input_subprocess(args, key, tmp_path):
    """The real command: exit 2, one line naming the key, no traceback, no summary.json."""
    out = tmp_path / "out"
    res = _python_m("run", *args, f"hydra.run.dir={out}", f"hydra.sweep.dir={out}",
                    cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {key}:"), res.stderr
    assert "Traceback" not in res.stderr
    assert not list(tmp_path.rglob("summary.json"))


def test_hydra_flags_pass_through(tmp_path):
    res = _python_m("run", "--cfg", "job", "seed=3", "algorithm=nsga2", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "name: nsga2" in res.stdout and "mass_kg: 40.0" in res.stdout
    assert "seed: 3" in res.stdout
    res = _python_m("run", "--help", cwd=tmp_path)
    arenas = "arena: generated, large, map1, map2, passage, slalom, utrap"
    assert res.returncode == 0 and arenas in res.stdout, res.stdout
    assert not list(tmp_path.rglob("summary.json"))


def test_report_of_a_missing_directory(tmp_path, capsys):
    assert cli.main(["report", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no such directory" in err

"""The same-state ``fronts`` benchmark: states, indicators (hand-worked), the command."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import shapely
from shapely.geometry import Point, Polygon

from boxpush import ModelParams, choose, load_arena
from boxpush.kinematics import body_points, to_world
from experiments import cli
from experiments.fronts import report as fronts_report
from experiments.fronts.app import CPU_FILE, FRONTS_FILE, JOB_FILE, checkpoint_grid
from experiments.fronts.quality import REF_POINT, nondominated
from experiments.fronts.regret import regret_parts
from experiments.fronts.report import write_front_quality
from experiments.fronts.states import GAP_M, N_LINE, arena_states

# ----------------------------------------------------------------------------- states


def _footprint(pose, model):
    """The box polygon and the two robot discs at ``pose`` as one shapely geometry."""
    body, radii = body_points(model)
    pts = to_world(np.asarray(pose), body)
    box = Polygon(pts[:4])
    robots = [Point(*pts[k]).buffer(radii[k], quad_segs=64) for k in (4, 5)]
    return shapely.union_all([box, *robots])


@pytest.mark.parametrize("name", ["map1", "map2"])
def test_states_are_free_deterministic_and_next_to_obstacles(name):
    arena, model = load_arena(name), ModelParams()
    states = arena_states(arena, model)
    assert states == arena_states(arena, model)  # a fixed set
    assert [s.index for s in states] == list(range(len(states)))
    kinds = [s.kind for s in states]
    assert kinds[0] == "line" and states[0].pose == tuple(arena.start)
    assert 1 <= kinds.count("line") <= N_LINE and kinds.count("obstacle") >= 2
    xmin, ymin, xmax, ymax = arena.bounds
    walls = Polygon([(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)]).exterior
    obstacles = [Polygon(o) for o in arena.obstacles]
    for s in states:
        fp = _footprint(s.pose, model)
        room = min([fp.distance(walls)] + [fp.distance(o) for o in obstacles])
        assert room >= 2 * model.min_clearance_m - 1e-6, s  # independent check (shapely)
        assert math.dist(s.pose[:2], arena.goal) > model.epsilon_m
        if s.kind == "obstacle":
            k = int(s.note.split()[-1])
            # GAP_M from its own obstacle, to the resolution of the ray search (0.02 m)
            assert GAP_M - 1e-6 <= fp.distance(obstacles[k]) <= GAP_M + 0.03, s


def test_checkpoint_grid():
    assert checkpoint_grid(10_000, 100, 10) == [100, 1000, 2000, 3000, 4000, 5000, 6000, 7000,
                                                8000, 9000, 10000]
    assert checkpoint_grid(200, 100, 4) == [50, 100, 150, 200]


# ----------------------------------------------------------------------------- indicators


def test_nondominated_against_brute_force():
    rng = np.random.default_rng(3)
    F = np.round(rng.random((200, 2)), 1)  # many ties and duplicates
    got = nondominated(F)
    brute = {tuple(p) for p in F
             if not any(np.all(q <= p) and np.any(q < p) for q in F)}
    assert {tuple(p) for p in got} == brute and len(got) == len(brute)


def _fake_job(sweep: Path, algorithm: str, seed: int, fronts: dict[int, list], budget=100,
              null_move: list[float] | None = None, config: dict | None = None):
    """A complete job directory whose final fronts (per state) are given in raw units
    (``null_move``: every state's, as fronts_job.json records it; None: not recorded)."""
    name = f"toy_{algorithm}_e{budget}_euclidean_seed{seed}"
    d = sweep / name
    d.mkdir(parents=True)
    rows = [{"state": s, "checkpoint": budget, "n_eval": budget, "f1_s": f1, "f2_J": f2}
            for s, pts in fronts.items() for f1, f2 in pts]
    pd.DataFrame(rows, columns=["state", "checkpoint", "n_eval", "f1_s", "f2_J"]).to_csv(
        d / FRONTS_FILE, index=False)
    pd.DataFrame([{"state": s, "checkpoint": budget, "n_eval": budget, "cpu_s": 0.5}
                  for s in fronts]).to_csv(d / CPU_FILE, index=False)
    job = {"name": name, "arena": "toy", "algorithm": algorithm, "label": algorithm,
           "seed": seed, "budget.evaluations": budget, "planner.distance": "euclidean",
           "checkpoints": [budget],
           "states": [{"index": s, "kind": "line", "pose": [0.0, 0.0, 0.0], "note": "t",
                       **({} if null_move is None else {"null_move": null_move})}
                      for s in fronts],
           "config_hash": "x", "config": config or {}}
    (d / JOB_FILE).write_text(json.dumps(job))


def test_front_quality_hand_worked(tmp_path):
    # state 0, raw fronts (time s, energy J). The union's non-dominated set, the reference
    # front, is {(10, 200), (15, 150), (20, 100)} ((20, 190) is dominated): ideal (10, 100),
    # nadir (20, 200); normalised {(0, 1), (.5, .5), (1, 0)}; a = {(0, 1), (1, 0)},
    # b = {(.5, .5), (1, .9)}.
    _fake_job(tmp_path, "a", 0, {0: [(10.0, 200.0), (20.0, 100.0)]})
    _fake_job(tmp_path, "b", 0, {0: [(15.0, 150.0), (20.0, 190.0)]})
    _fake_job(tmp_path, "c", 0, {0: []})  # no feasible point
    write_front_quality(tmp_path, baseline="a")
    q = pd.read_csv(tmp_path / "front_quality.csv").set_index("algorithm")
    # by hand, reference point (1.1, 1.1): HV(ref) = .5 * .1 + .5 * .6 + .1 * 1.1 = 0.46,
    # HV(a) = 1 * .1 + .1 * 1.1 = 0.21, HV(b) = .6 * .6 = 0.36
    assert tuple(REF_POINT) == (1.1, 1.1)
    assert q.loc["a", "hv_norm"] == pytest.approx(0.21 / 0.46)
    assert q.loc["b", "hv_norm"] == pytest.approx(0.36 / 0.46)
    assert q.loc["c", "hv_norm"] == 0.0 and math.isnan(q.loc["c", "igd_plus"])
    # IGD+ (by hand): a misses (.5,.5) by d+ = sqrt(.5^2 + 0) = .5 -> (0 + .5 + 0) / 3
    assert q.loc["a", "igd_plus"] == pytest.approx(0.5 / 3)
    # b: to (0,1): d+ = (.5, 0) -> .5; to (.5,.5): 0; to (1,0): (0, .5) -> .5
    assert q.loc["b", "igd_plus"] == pytest.approx(1.0 / 3)
    states = pd.read_csv(tmp_path / "front_states.csv")
    assert states.loc[0, ["ideal_f1_s", "ideal_f2_J", "nadir_f1_s", "nadir_f2_J"]].tolist() \
        == [10.0, 100.0, 20.0, 200.0]
    assert states.loc[0, "reference_points"] == 3
    md = (tmp_path / "front_quality.md").read_text()
    assert "## Statistics" in md


def test_front_quality_calls_the_report_statistics(tmp_path, monkeypatch):
    calls = {}

    real = fronts_report.compare

    def compare(df, *, metrics, group_keys, baseline, algorithm_col="algorithm",
                higher_is_better=None, family_of=None):
        calls.update(df=df.copy(), metrics=metrics, group_keys=group_keys, baseline=baseline,
                     higher_is_better=higher_is_better, family_of=family_of)
        return real(df, metrics=metrics, group_keys=group_keys, baseline=baseline,
                    algorithm_col=algorithm_col, higher_is_better=higher_is_better,
                    family_of=family_of)

    monkeypatch.setattr(fronts_report, "compare", compare)
    for seed in (0, 1):
        _fake_job(tmp_path, "a", seed, {0: [(10.0, 200.0), (20.0, 100.0)]})
        _fake_job(tmp_path, "b", seed, {0: [(15.0, 150.0)]})
    files = write_front_quality(tmp_path, baseline="a")
    assert (tmp_path / "front_quality_stats.csv") in files
    decision = ["regret", "decision_loss", "front_loss", "regret_fixed"]
    assert calls["metrics"] == ["hv_norm", "igd_plus", *decision] and calls["baseline"] == "a"
    assert calls["group_keys"] == ["arena", "planner.distance", "budget.evaluations"]
    assert calls["higher_is_better"] == {"hv_norm": True, "igd_plus": False,
                                         **dict.fromkeys(decision, False)}
    # the front quality keeps its own Holm family; the decision's is apart
    assert [calls["family_of"]({"metric": m}) for m in ("hv_norm", "igd_plus", *decision)] \
        == ["exploratory"] * 2 + ["exploratory: decision"] * 4
    df = calls["df"]
    assert len(df) == 4 and {"algorithm", "seed", "hv_norm", "igd_plus", *decision} <= set(
        df.columns)
    stats = pd.read_csv(tmp_path / "front_quality_stats.csv")
    assert set(stats["metric"]) == {"hv_norm", "igd_plus", *decision}


# ----------------------------------------------------------------------------- the decision

# Hand-worked (every value a binary fraction, so sums are exact). The reference front R is
# the union {(0, 64), (.5, 38), (1, 36), (4, 32), (8, 0)} of a = {(0, 64), (8, 0)} and
# b = {(.5, 38), (1, 36), (4, 32)}: ideal (0, 0), nadir (8, 64), g = f1 / 8 + f2 / 64,
# g on R = 1, .65625, .6875, 1, 1; the paper's rule on R picks (.5, 38), g = .65625.
# a: its rule ties (0, 64) and (8, 0) (both sum to 1 over a's own extent), the smaller f1
# wins: g = 1 = min_a g, so regret .34375 = decision_loss 0 + front_loss .34375.
# b: over b's extent (span 3.5 s, 6 J) the sums are 1, .81, 1: it picks (1, 36), g = .6875,
# while min_b g = .65625 at (.5, 38): regret .03125 = decision_loss .03125 + front_loss 0.
# The fixed rule with the null move (16, 64): h = f1 / 16 + f2 / 64 = 1, .625, .625, .75, .5
# on R: it picks (8, 0), g = 1, ref_offset_fixed = .65625 - 1 = -.34375. On a it picks
# (8, 0): regret_fixed 0 = 0 + .34375 - .34375; on b it picks (.5, 38) (a tie with (1, 36),
# the smaller f1 wins): regret_fixed = .65625 - 1 = -.34375 = 0 + 0 - .34375.
FRONT_A = [(0.0, 64.0), (8.0, 0.0)]
FRONT_B = [(0.5, 38.0), (1.0, 36.0), (4.0, 32.0)]
HAND = {"a": dict(regret=.34375, decision_loss=0.0, front_loss=.34375, regret_fixed=0.0,
                  decision_loss_fixed=0.0, ref_offset_fixed=-.34375),
        "b": dict(regret=.03125, decision_loss=.03125, front_loss=0.0, regret_fixed=-.34375,
                  decision_loss_fixed=0.0, ref_offset_fixed=-.34375)}


def test_regret_parts_hand_worked():
    R = nondominated(np.array(FRONT_A + FRONT_B))
    assert len(R) == 5
    ideal, scale = R.min(axis=0), R.max(axis=0) - R.min(axis=0)
    for name, front in (("a", FRONT_A), ("b", FRONT_B)):
        got = regret_parts(np.array(front), R, ideal, scale, np.array([16.0, 64.0]))
        assert got == HAND[name], name  # exact: binary fractions
    none = regret_parts(np.zeros((0, 2)), R, ideal, scale, np.array([16.0, 64.0]))
    assert all(math.isnan(v) for v in none.values())
    # no null move recorded: the fixed rule's columns are empty, the paper's are not
    old = regret_parts(np.array(FRONT_B), R, ideal, scale, None)
    assert old["regret"] == .03125 and math.isnan(old["regret_fixed"])


def test_regret_parts_add_up_and_the_paper_rule_on_the_reference_is_its_best():
    rng = np.random.default_rng(7)
    for _ in range(200):
        fronts = [rng.random((rng.integers(1, 12), 2)) * [50.0, 4000.0] + [20.0, 500.0]
                  for _ in range(3)]
        R = nondominated(np.vstack(fronts))
        ideal, nadir = R.min(axis=0), R.max(axis=0)
        scale = np.where(nadir > ideal, nadir - ideal, 1.0)
        g_r = ((R - ideal) / scale).sum(axis=1)
        # the rule's pick on R is R's least g: the part "min_R g - g(pick)" is exactly 0
        assert g_r[choose(R)] == g_r.min()
        fixed = rng.random(2) * [80.0, 8000.0] + 1.0
        for F in fronts:
            p = regret_parts(F, R, ideal, scale, fixed)
            assert p["regret"] == pytest.approx(p["decision_loss"] + p["front_loss"],
                                                rel=0, abs=1e-12)
            assert p["regret_fixed"] == pytest.approx(
                p["decision_loss_fixed"] + p["front_loss"] + p["ref_offset_fixed"],
                rel=0, abs=1e-12)
            # R is made of these fronts: it weakly dominates each, so nothing is negative
            assert p["decision_loss"] >= 0 and p["front_loss"] >= 0 and p["regret"] >= 0
            assert p["decision_loss_fixed"] >= 0 and p["ref_offset_fixed"] <= 0


def test_front_quality_writes_the_regret_per_state_and_per_run(tmp_path):
    for seed in (0, 1):
        _fake_job(tmp_path, "a", seed, {0: FRONT_A}, null_move=[16.0, 64.0])
        _fake_job(tmp_path, "b", seed, {0: FRONT_B}, null_move=[16.0, 64.0])
    # planner.decision_scale replaces the null move: h = f1 / 1 + f2 / 32 = 2, 1.6875, 2.125,
    # 5, 8 on R picks (.5, 38) there and on b's front: regret_fixed 0, ref_offset_fixed 0
    _fake_job(tmp_path, "c", 0, {0: FRONT_B}, null_move=[16.0, 64.0],
              config={"planner": {"decision_scale": [1.0, 32.0]}})
    write_front_quality(tmp_path, baseline="a")
    q = pd.read_csv(tmp_path / "front_quality.csv")
    assert list(q.columns) == [
        "arena", "planner.distance", "budget.evaluations", "algorithm", "seed", "state",
        "n_points", "hv_norm", "igd_plus", "regret", "decision_loss", "front_loss",
        "regret_fixed", "decision_loss_fixed", "ref_offset_fixed", "cpu_s"]
    for name in ("a", "b"):
        rows = q[q["algorithm"] == name]
        for col, want in HAND[name].items():
            assert rows[col].tolist() == [want, want], (name, col)
    c = q[q["algorithm"] == "c"].iloc[0]
    assert (c["regret"], c["regret_fixed"], c["ref_offset_fixed"]) == (.03125, 0.0, 0.0)
    stats = pd.read_csv(tmp_path / "front_quality_stats.csv").set_index(["metric",
                                                                        "algorithm"])
    assert stats.loc[("regret", "b"), "median"] == .03125
    assert stats.loc[("regret", "b"), "median_baseline"] == .34375
    md = (tmp_path / "front_quality.md").read_text()
    assert "## The decision" in md and "regret_fixed_median" in md


def test_eaf_of_two_algorithms_with_the_same_fronts(tmp_path):
    """Two algorithms with the same front in every run (e.g. one seed of one config under
    two names): no EAF rectangle differs, which moocore 0.3 raises on; the figure is drawn."""
    runs = [[[1.0, 9.0], [4.0, 4.0], [9.0, 1.0]]] * 2
    rows = [{"algorithm": alg, "state": 0, "seed": seed, "f1_s": f1, "f2_J": f2}
            for alg in ("a", "b") for seed, front in enumerate(runs) for f1, f2 in front]
    final = pd.DataFrame(rows)
    ref = {"ideal": np.zeros(2), "scale": np.full(2, 10.0),
           "front_n": np.array([[0.1, 0.9], [0.4, 0.4], [0.9, 0.1]])}
    quality = pd.DataFrame({"algorithm": ["a", "b"], "state": [0, 0], "hv_norm": [0.5, 0.4]})
    made, _ = fronts_report._eaf(final, {("map1", "euclidean", 0): ref}, quality, "map1",
                                 "euclidean", "a", "b", tmp_path)
    assert sorted(p.name for p in made) == ["fig_front_eaf_map1_euclidean_a_vs_b.png",
                                            "front_eaf_map1_euclidean_a_vs_b.csv"]
    x = np.array([[f1, f2, k] for k, front in enumerate(runs, 1) for f1, f2 in front]) / [10, 10, 1]
    assert fronts_report.eaf_rectangles(x, x.copy()).shape == (0, 5)
    # different fronts still give rectangles, with the differences' signs
    other = x.copy()
    other[:, :2] += 0.05
    rect = fronts_report.eaf_rectangles(x, other)
    assert len(rect) > 0 and (rect[:, 4] > 0).all()


# ----------------------------------------------------------------------------- the command


def _python_m(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    return subprocess.run([sys.executable, "-m", "experiments", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_fronts_command_writes_the_report_byte_identical_per_seed(tmp_path):
    args = ["fronts", "-m", "seed=0..1", "arena=map1", "algorithm=mopso,nsga2",
            "budget.evaluations=200", "fronts.checkpoints=2", "hydra/launcher=basic"]
    one, two = tmp_path / "one", tmp_path / "two"
    for out in (one, two):
        res = _python_m(*args, f"hydra.sweep.dir={out}", cwd=tmp_path)
        assert res.returncode == 0, res.stderr
        # like run -m: a [k/N] line per job, the report's path last
        counted = sorted(int(m) for m in re.findall(r"^\[(\d)/4\] map1_", res.stdout, re.M))
        assert counted == [1, 2, 3, 4], res.stdout
        assert res.stdout.strip().splitlines()[-1] == f"report: {out / 'front_quality.md'}"
    again = _python_m(*args, f"hydra.sweep.dir={one}", cwd=tmp_path)  # every job complete
    assert again.returncode == 0 and again.stdout.count("skipped (complete)") == 4
    for name in ("front_quality.csv", "front_quality.md", "front_states.csv",
                 "front_anytime.csv", "fig_front_anytime_map1_euclidean.png",
                 "fig_front_eaf_map1_euclidean_mopso_vs_nsga2.png",
                 "front_eaf_map1_euclidean_mopso_vs_nsga2.csv"):
        assert (one / name).is_file(), name
    md = (one / "front_quality.md").read_text()
    # the figures are images; the EAF surfaces behind them are links, not images
    assert "![fig_front_eaf_map1_euclidean_mopso_vs_nsga2](" in md
    assert ".csv)" in md and not re.search(r"!\[[^]]*\]\([^)]*\.csv\)", md)
    a, b = (pd.read_csv(d / "front_quality.csv", dtype=str) for d in (one, two))
    indicators = [c for c in a.columns if not c.startswith("cpu")]
    assert a.columns[-1] == "cpu_s"
    pd.testing.assert_frame_equal(a[indicators], b[indicators])
    assert len(a) == 4 * len(arena_states(load_arena("map1")))
    for job in sorted(p.name for p in one.iterdir() if (p / JOB_FILE).is_file()):
        assert (one / job / FRONTS_FILE).read_bytes() == (two / job / FRONTS_FILE).read_bytes()
    assert {p.name for p in one.iterdir() if p.is_dir() and not p.name.startswith(".")} == {
        f"map1_{a}_e200_euclidean_seed{s}" for a in ("mopso", "nsga2") for s in (0, 1)}
    # normalised HV is in [0, 1] (the reference front is the union of these very fronts)
    hv = a["hv_norm"].astype(float)
    assert hv.between(0, 1 + 1e-12).all() and hv.max() > 0.5


@pytest.mark.parametrize("args, line", [
    (["budget.evaluations=0"], "error: budget.evaluations=0: must be a positive integer"),
    (["algorithm.boundary=wrap"], "error: algorithm.boundary=wrap: must be one of bound, "
                                  "random"),
    (["algorithm=nsga2", "algorithm.crossover.eta=x"],
     "error: algorithm.crossover.eta=x: must be a number"),
    (["fronts.checkpoints=many"], "error: fronts.checkpoints=many: must be an integer"),
])
def test_fronts_bad_input_is_one_line_exit_2(args, line, tmp_path, capsys):
    out = tmp_path / "out"
    code = cli.main(["fronts", *args, f"hydra.run.dir={out}", f"hydra.sweep.dir={out}"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith(line), err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


def test_fronts_bad_input_subprocess(tmp_path):
    out = tmp_path / "out"
    res = _python_m("fronts", "algorithm.n_div=0", f"hydra.run.dir={out}", cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert res.stderr == "error: algorithm.n_div=0: must be > 0\n"
    assert not out.exists()


def test_fronts_with_the_lattice_uses_the_configured_lattice(tmp_path):
    # the benchmark builds the lattice the run config names (here: its cache folder), not a
    # default one
    out, cache = tmp_path / "out", tmp_path / "cache"
    code = cli.main(["fronts", "arena=passage", "algorithm=mopso", "planner.distance=lattice",
                     f"planner.lattice_cache_dir={cache}", "budget.evaluations=200",
                     "fronts.checkpoints=2", f"hydra.run.dir={out}"])
    assert code == 0
    assert (out / JOB_FILE).is_file()
    assert any(p.is_file() for p in cache.rglob("*")), "no lattice in the configured cache"

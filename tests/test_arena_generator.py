"""The seeded arena generator: bit-for-bit determinism, valid arenas, bad parameters, config."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from boxpush import ModelParams
from boxpush.arena_generator import (
    GeneratorParams,
    _polygon_distance,
    certified_reachable,
    generate_arena,
)
from boxpush.errors import ArgumentError, InputError
from boxpush.feasibility import check_start_clearance, goal_unreachable_reason
from experiments.config.generated import generated_geometry, hand_made_form

ROOT = Path(__file__).resolve().parents[1]


def _digest(arena) -> str:
    return hashlib.sha256(json.dumps(arena.geometry(), sort_keys=True).encode()).hexdigest()


def test_same_seed_same_arena_bit_for_bit():
    a, b = generate_arena(7), generate_arena(7)
    assert a.geometry() == b.geometry()
    assert _digest(a) != _digest(generate_arena(8))
    # recorded on x86-64 with the pinned numpy: the same bits on every CPU (float repr exact)
    assert _digest(generate_arena(0)) == (
        "c5aad179a29bd9a9eaf29a92e1468bb689d5686746abfbbd65fe5e36abbe1b1d")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_generated_arenas_are_valid(seed):
    params = GeneratorParams()
    arena = generate_arena(seed, params)
    model = ModelParams()
    assert arena.bounds == (0.0, 0.0, params.width_m, params.height_m)
    assert len(arena.obstacles) == params.obstacles
    start, goal = np.array(arena.start[:2]), np.array(arena.goal)
    for poly in arena.obstacles:
        assert _polygon_distance(start, poly) >= params.clear_m
        assert _polygon_distance(goal, poly) >= params.clear_m
    assert float(arena.point_clearance(start)) > 0 and float(arena.point_clearance(goal)) > 0
    check_start_clearance(arena, model)  # raises if the box does not fit
    assert goal_unreachable_reason(arena, model) is None
    assert certified_reachable(arena, model)
    assert arena.start[0] <= params.band * params.width_m
    assert arena.goal[0] >= (1 - params.band) * params.width_m


def test_other_parameters_change_the_arena():
    params = GeneratorParams(width_m=16.0, height_m=10.0, obstacles=3, vertices_min=4,
                             vertices_max=4)
    arena = generate_arena(1, params)
    assert arena.bounds == (0.0, 0.0, 16.0, 10.0)
    assert [len(o) for o in arena.obstacles] == [4, 4, 4]


@pytest.mark.parametrize("kwargs, name", [
    ({"obstacles": -1}, "obstacles"),
    ({"radius_min_m": 2.0, "radius_max_m": 1.0}, "radius_min_m"),
    ({"vertices_min": 2}, "vertices_min"),
    ({"width_m": 3.0}, "width_m"),
    ({"band": 0.7}, "band"),
    ({"clear_m": float("nan")}, "clear_m"),
    ({"obstacles": 1.5}, "obstacles"),
])
def test_bad_parameters_are_named(kwargs, name):
    with pytest.raises(ArgumentError) as err:
        GeneratorParams(**kwargs)
    assert err.value.name == name


def test_an_impossible_distribution_is_refused_in_one_line():
    with pytest.raises(ArgumentError, match="no arena with a reachable goal") as err:
        generate_arena(0, GeneratorParams(obstacles=1, clear_m=30.0))  # no room for one
    assert err.value.name == "obstacles"
    with pytest.raises(ArgumentError):
        generate_arena(-1)


def test_config_keys_name_the_errors_and_geometry_is_the_generators():
    geo = generated_geometry(3, {})
    assert geo == generate_arena(3).geometry()
    with pytest.raises(InputError) as err:
        generated_geometry(3, {"obstacles": -2})
    assert err.value.key == "arena.generator.obstacles"
    with pytest.raises(InputError) as err:
        generated_geometry(3, {"colour": 1})
    assert err.value.key == "arena.generator.colour"
    node = {"name": "generated", "generator_seed": 3, "generator": {}, **geo}
    assert hand_made_form(node) == {"name": "generated", **geo}
    with pytest.raises(InputError) as err:
        hand_made_form({**node, "start": [1.0, 1.0, 0.0]})
    assert err.value.key == "arena.start"


def _python_m(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    return subprocess.run([sys.executable, "-m", "experiments", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_a_generated_arena_runs_and_its_geometry_lands_in_the_summary(tmp_path):
    out = tmp_path / "run"
    res = _python_m("run", "arena=generated", "arena.generator_seed=2", "budget.evaluations=500",
                    "output.recording=false", f"hydra.run.dir={out}", cwd=ROOT)
    assert res.returncode == 0, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    geo = generate_arena(2).geometry()
    assert summary["arena_geometry"] == geo
    assert {k: summary["config"]["arena"][k] for k in geo} == geo
    assert summary["config"]["arena"]["generator_seed"] == 2


@pytest.mark.parametrize("override, key", [
    ("arena.generator.obstacles=-1", "arena.generator.obstacles=-1: must be >= 0"),
    ("arena.generator_seed=-3", "arena.generator_seed=-3"),
    ("arena.start=[1,1,0]", "arena.start=[1.0, 1.0, 0.0]: a generated arena's geometry"),
])
def test_bad_generator_input_is_one_line_exit_2_and_writes_nothing(tmp_path, override, key):
    out = tmp_path / "run"
    res = _python_m("run", "arena=generated", override, f"hydra.run.dir={out}", cwd=ROOT)
    assert res.returncode == 2
    assert res.stderr.startswith("error: ") and len(res.stderr.strip().splitlines()) == 1, \
        res.stderr
    assert key in res.stderr
    assert not out.exists()

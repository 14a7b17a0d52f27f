"""Arenas load from YAML and bad ones fail with one clear line naming the file and problem."""

import re

import numpy as np
import pytest

from boxpush import ArenaError, arena_from_mapping, available_arenas, load_arena

GOOD = {"bounds": [0, 0, 10, 8], "start": [1.5, 1.5, 0.0], "goal": [8, 6],
        "obstacles": [[[4, 3], [6, 3], [5, 5]]]}


def test_default_arenas_load_and_are_valid():
    assert {"map1", "map2"} <= set(available_arenas())
    for name in ("map1", "map2"):
        a = load_arena(name)
        assert a.name == name and len(a.obstacles) >= 3
        g = a.geometry()
        assert set(g) == {"bounds", "obstacles", "start", "goal"}


def test_user_arena_file_and_clockwise_polygons(tmp_path):
    f = tmp_path / "mine.yaml"
    f.write_text("bounds: [0, 0, 10, 8]\nstart: [1.5, 1.5, 0]\ngoal: [8, 6]\n"
                 "obstacles:\n  - [[4, 3], [5, 5], [6, 3]]\n")  # clockwise
    a = load_arena(f)
    assert a.name == "mine"
    o = a.obstacles[0]
    assert 0.5 * np.sum(o[:, 0] * np.roll(o[:, 1], -1) - np.roll(o[:, 0], -1) * o[:, 1]) > 0


@pytest.mark.parametrize("change, key, rule", [
    ({"obstacles": [[[4, 3], [6, 3], [6, 5], [5, 4], [4, 5]]]}, "arena.obstacles[0]",
     r"not a strictly convex"),
    ({"obstacles": [[[8, 3], [11, 3], [9, 5]]]}, "arena.obstacles[0]", r"lies outside the walls"),
    # a pentagram turns left at every vertex but goes round twice: not convex
    ({"obstacles": [[[5 + np.cos(a), 4 + np.sin(a)] for a in np.arange(5) * 4 * np.pi / 5]]},
     "arena.obstacles[0]", r"not a strictly convex"),
    ({"start": [5, 3.5, 0]}, "arena.start", r"inside an obstacle"),
    ({"goal": [12, 6]}, "arena.goal", r"outside the walls"),
    ({"bounds": [0, 0, -1, 8]}, "arena.bounds", r"positive size"),
    ({"bounds": [0, 0, 10]}, "arena.bounds", r"list of 4"),
    ({"colour": "red"}, "arena.colour", r"unknown key \(allowed: "),
    ({"obstacles": [[[1, 2], [3, 4]]]}, "arena.obstacles[0]", r"must be a list of at least 3"),
    ({"obstacles": [[[1, 2], [3, float("nan")], [2, 5]]]}, "arena.obstacles[0]",
     r"vertex 1 \[3\.0, nan\] is not finite"),
    ({"goal": [8, float("inf")]}, "arena.goal", r"not finite: inf"),
])
def test_bad_arenas_raise_one_line_errors(change, key, rule):
    data = {**GOOD, **change}
    with pytest.raises(ArenaError) as info:
        arena_from_mapping(data, source="bad.yaml")
    err = info.value
    assert (err.key, err.source) == (key, "bad.yaml")
    assert re.search(rule, err.rule), err.rule
    line = str(err)
    assert "\n" not in line and line.startswith(f"{key}=") and line.endswith("(bad.yaml)")


@pytest.mark.parametrize("text, rule", [
    ("", r"the arena file is empty"),
    ("- [0, 0, 10, 8]\n", r"holds a list, not a mapping"),
    ("bounds: [0, 0, 10, 8]\nstart: [1, 1, 0]\n", r"^missing"),
])
def test_bad_arena_files_name_the_file(tmp_path, text, rule):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(ArenaError) as info:
        load_arena(f)
    assert info.value.source == str(f) and re.search(rule, info.value.rule), str(info.value)


def test_unknown_arena_name_lists_available():
    with pytest.raises(ArenaError, match=r"^arena=nowhere: unknown \(available: .*map1"):
        load_arena("nowhere")


def test_invalid_yaml_is_named(tmp_path):
    f = tmp_path / "broken.yaml"
    f.write_text("bounds: [0, 0, 10\n")
    with pytest.raises(ArenaError, match=r"^arena=broken: not valid YAML .*broken\.yaml\)$"):
        load_arena(f)


@pytest.mark.parametrize("seed", range(6))
def test_room_on_grid_equals_the_clearance_everywhere(seed):
    # the windowed test of the reachability check against the plain per-point clearance
    from boxpush.feasibility import room_on_grid
    from random_arenas import random_triangles

    rng = np.random.default_rng(seed)
    obstacles = random_triangles(rng, 40, [1.0, 1.0], [19.0, 11.0], 1.5, 0.05)
    obstacles = [o for o in obstacles if all(0 < x < 20 and 0 < y < 12 for x, y in o)]
    arena = arena_from_mapping({"name": "r", "bounds": [0, 0, 20, 12],
                                "start": [0.5, 0.5, 0.0], "goal": [19.5, 11.5],
                                "obstacles": obstacles}, check_free=False)
    gx = np.sort(rng.uniform(-0.5, 20.5, 157))
    gy = np.linspace(0.0, 12.0, 97)  # nodes on the walls and, by chance, on edges
    clearance = arena.point_clearance(np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1))
    for need in (-0.3, 0.0, 0.05, 0.45, 2.0, float(np.median(clearance))):
        np.testing.assert_array_equal(room_on_grid(arena, gx, gy, need), clearance >= need)

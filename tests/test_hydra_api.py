"""Hydra's private API, used only through experiments.launch.hydra_api: still where it was.

When a Hydra release moves one of these, this file fails first and names the piece.
"""

from __future__ import annotations

import pytest
from hydra.core.override_parser.overrides_parser import OverridesParser

from experiments.launch import hydra_api


@pytest.mark.parametrize("name", sorted(hydra_api.PRIVATE))
def test_each_private_piece_is_where_the_adapter_looks(name):
    assert hydra_api.private(name) is not None, f"{hydra_api.PRIVATE[name]}.{name}"


def test_the_parser_has_every_flag_the_commands_read():
    args = hydra_api.args_parser("python -m experiments run").parse_args(["-m", "seed=1"])
    missing = [f for f in hydra_api.PARSER_FLAGS if not hasattr(args, f)]
    assert not missing, f"Hydra's get_args_parser() no longer sets {missing}"
    assert args.multirun and args.overrides == ["seed=1"]


def test_a_sweep_splits_into_jobs_in_the_basic_sweepers_order():
    parsed = OverridesParser.create().parse_overrides(["arena=map1,map2", "seed=range(0,2)"])
    assert hydra_api.split_sweep(parsed) == [
        ["arena=map1", "seed=0"], ["arena=map1", "seed=1"],
        ["arena=map2", "seed=0"], ["arena=map2", "seed=1"]]


def test_the_resume_sweeper_extends_the_basic_sweeper_hydra_loads():
    from hydra_plugins.boxpush_plugins.resume_sweeper import ResumeSweeper

    assert issubclass(ResumeSweeper, hydra_api.private("BasicSweeper"))


def test_a_moved_piece_is_one_clear_import_error(monkeypatch):
    monkeypatch.setitem(hydra_api.PRIVATE, "get_args_parser", "hydra._internal.gone")
    with pytest.raises(ImportError, match=r"hydra-core .*hydra\._internal\.gone\."
                                          r"get_args_parser is gone"):
        hydra_api.args_parser("x")

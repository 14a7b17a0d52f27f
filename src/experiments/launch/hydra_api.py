"""The one place that uses Hydra's private API (``hydra._internal``): adapt here when it moves.

Hydra has no public way to parse its command line as ``@hydra.main`` does, nor to expand a
sweep's overrides into jobs as its basic sweeper does, nor to subclass that sweeper. Those
three uses live here, each checked by ``tests/test_hydra_api.py``, which names the piece
that moved when a Hydra release breaks one (the project pins hydra-core 1.3.x).
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Sequence
from typing import Any

import hydra

__all__ = ["PARSER_FLAGS", "PRIVATE", "args_parser", "private", "split_sweep"]  # and BasicSweeper

# what is used of hydra._internal: name -> module
PRIVATE = {"get_args_parser": "hydra._internal.utils",
           "BasicSweeper": "hydra._internal.core_plugins.basic_sweeper"}

# the parsed arguments the commands read (a test checks that Hydra's parser has them all)
PARSER_FLAGS = ("help", "hydra_help", "overrides", "cfg", "run", "multirun",
                "shell_completion", "config_path", "config_name", "config_dir",
                "experimental_rerun", "info")


def private(name: str) -> Any:
    """One of Hydra's private objects (PRIVATE), looked up now; an ImportError that names it
    and the Hydra version when a release moved it."""
    module = PRIVATE[name]
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise ImportError(f"hydra-core {hydra.__version__}: {module}.{name} is gone ({exc}); "
                          "adapt experiments/launch/hydra_api.py (tested with 1.3.x)") from exc


def __getattr__(name: str) -> Any:
    # looked up at each import, not once: Hydra's plugin scan re-executes its core plugin
    # modules, and a subclass of a stale BasicSweeper fails in its own __init__ (super())
    if name == "BasicSweeper":
        return private(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def args_parser(prog: str) -> argparse.ArgumentParser:
    """Hydra's own command-line parser (``@hydra.main`` parses with it), named ``prog``."""
    parser = private("get_args_parser")()
    parser.prog = prog
    return parser


def split_sweep(overrides: Sequence[Any]) -> list[list[str]]:
    """The jobs of parsed sweep overrides, in the basic sweeper's order, as override lists."""
    batches = private("BasicSweeper").split_arguments(list(overrides), None)
    return [list(job) for job in batches[0]]

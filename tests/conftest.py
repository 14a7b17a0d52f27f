"""Shared test fixtures: composing the project's Hydra configs the way the commands do."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra

from experiments.config.schema import CONF_DIR


@contextlib.contextmanager
def hydra_config_dir(conf_dir: Path = CONF_DIR) -> Iterator[None]:
    """Hydra initialised on ``conf_dir`` (conf/ by default), its global state cleared before
    and after, so a test never sees another test's Hydra."""
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(conf_dir), version_base="1.3"):
            yield
    finally:
        GlobalHydra.instance().clear()


def compose_config(*overrides: str, config_name: str = "config",
                   conf_dir: Path = CONF_DIR) -> Any:
    """The composed config of ``overrides`` with its hydra node, as a job would get it."""
    with hydra_config_dir(conf_dir):
        return compose(config_name, overrides=list(overrides), return_hydra_config=True)


@pytest.fixture()
def compose_cfg() -> Callable[..., Any]:
    """``compose_cfg(*overrides, config_name="config", conf_dir=CONF_DIR)``: a composed config
    (experiments' conf/ unless ``conf_dir`` is given), with its hydra node."""
    return compose_config


@pytest.fixture()
def hydra_conf() -> Callable[..., Any]:
    """``with hydra_conf(conf_dir=CONF_DIR):`` Hydra initialised on a config folder, for a
    test that composes through the project's own code (experiments.launch.prevalidate)."""
    return hydra_config_dir

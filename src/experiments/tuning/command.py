"""``python -m experiments tune``: tune an optimiser, test the tuned configs, draw the curves."""

from __future__ import annotations

import logging
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from boxpush.errors import InputError

USAGE = """\
usage: python -m experiments tune [key=value ...]   (the keys of conf/tuning/protocol.yaml)

  python -m experiments tune algorithm=nsga2          tune NSGA-II (or finish its trials)
  python -m experiments tune algorithm=mopso trials=4 out=/tmp/t config_dir=null
  python -m experiments tune action=test              default vs tuned on the test instances
  python -m experiments tune action=summary           test.md again from test.csv (no runs)
  python -m experiments tune action=curve             results/tuning/curve.png

The protocol (sampler, trials, budget, training and test instances, score) is the same for
every optimiser; docs/tuning.md describes it.
"""

log = logging.getLogger("experiments.tuning")


def _label(algorithm: str) -> str:
    from experiments.config.algorithms import algorithm_config, algorithm_label

    return algorithm_label(algorithm_config(algorithm))


def _curve(out: Path) -> Path:
    """results/tuning/curve.png of every optimiser tuned into ``out``."""
    from .outputs import write_curve
    from .protocol import space_names

    names = [a for a in space_names() if (out / a).is_dir()]
    return write_curve(out, names, {a: _label(a) for a in names})


def _tune(protocol: dict) -> None:
    from .outputs import SUFFIX, tuned_yaml
    from .study import tune

    out, algorithm = Path(protocol["out"]), str(protocol["algorithm"])
    rows = tune(protocol, algorithm, out)
    text = tuned_yaml(algorithm, _label(algorithm), protocol, rows)
    (out / algorithm / f"{algorithm}{SUFFIX}.yaml").write_text(text)
    if protocol["config_dir"]:
        path = Path(protocol["config_dir"]) / f"{algorithm}{SUFFIX}.yaml"
        path.write_text(text)
        log.info("wrote %s", path)
    _curve(out)


def _test(protocol: dict) -> None:
    from .instances import Runner, run_overrides, test_instances
    from .outputs import SUFFIX, write_test
    from .protocol import space_names
    from .score import instance_score, references

    out = Path(protocol["out"])
    instances = test_instances(protocol)
    rows = []
    with Runner(protocol["jobs"]) as runner:
        refs = references(protocol, instances, runner, out / "test_references.csv",
                          strict=False)
        for algorithm in space_names():
            for config in (algorithm, f"{algorithm}{SUFFIX}"):
                if config != algorithm and not (Path(protocol["config_dir"] or "conf/algorithm")
                                                / f"{config}.yaml").is_file():
                    continue
                if config == protocol["reference_algorithm"]:  # the same runs: not again
                    runs = [refs[i.label] for i in instances]
                else:
                    runs = runner([run_overrides(protocol, config, i) for i in instances])
                for inst, run in zip(instances, runs, strict=True):
                    ref = refs[inst.label]
                    score = (instance_score(run, ref, protocol["failure_score"])
                             if ref["status"] == "reached" else math.nan)
                    rows.append({"algorithm": algorithm, "config": config,
                                 "instance": inst.label, **run, "score": score})
                log.info("tested %s on %d instances", config, len(instances))
    write_test(out, rows)


def main(argv: Sequence[str]) -> int:
    if any(a in ("-h", "--help", "help") for a in argv):
        print(USAGE, end="")
        return 0
    logging.basicConfig(level=logging.INFO, format="[%(asctime)s] %(message)s")
    from .protocol import load_protocol

    try:
        protocol = load_protocol(argv)
        if protocol["action"] == "tune":
            _tune(protocol)
        elif protocol["action"] == "test":
            _test(protocol)
        elif protocol["action"] == "summary":
            from .outputs import read_test, write_test

            out = Path(protocol["out"])
            log.info("wrote %s", write_test(out, read_test(out))[1])
        else:
            log.info("wrote %s", _curve(Path(protocol["out"])))
    except InputError as exc:
        print(f"error: {exc.line()}", file=sys.stderr)
        return 2
    return 0

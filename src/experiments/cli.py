"""``python -m experiments``: dispatch to the run, fronts, report, view and tune commands."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from experiments.launch.messages import UsageError

USAGE = """\
usage: python -m experiments <command> [arguments]

commands:
  run      plan runs with the Hydra app (all of Hydra's options and overrides work)
             python -m experiments run                     one run with the defaults
             python -m experiments run arena=map2 algorithm=nsga2 seed=3
             python -m experiments run -m seed=0..9        the paper's sweep: 2 arenas x
                                                           2 algorithms x 10 seeds = 40 runs
             python -m experiments run --help              config groups and the config
             python -m experiments run --cfg job           print the composed config
  fronts   every optimiser at the same fixed states, front quality (a Hydra app like run)
             python -m experiments fronts -m seed=0..9     map1, map2 x mopso, nsga2
  report   (re)write the report of a sweep directory
             python -m experiments report results/sweeps/2026-01-31_12-00-00
             python -m experiments report DIR --baseline mopso   compare with mopso
  view     open a run, or one arena's runs side by side, in rerun (view --help; --web)
  tune     tune an optimiser by the one protocol of all (Optuna; tune --help)
             python -m experiments tune algorithm=nsga2

A=B..C in a run argument means the integers B to C inclusive (Hydra's range(B,C+1)).
"""


def cmd_run(argv: Sequence[str]) -> int:
    from experiments.launch.sweep import launch
    from experiments.run.app import COMMAND

    return launch(COMMAND, argv)


def cmd_fronts(argv: Sequence[str]) -> int:
    from experiments.fronts.app import COMMAND
    from experiments.launch.sweep import launch

    return launch(COMMAND, argv)


def cmd_report(argv: Sequence[str]) -> int:
    from experiments.report.command import main as report_main

    return report_main(argv)


def cmd_view(argv: Sequence[str]) -> int:
    from experiments.viz.view import main as view_main

    return view_main(argv)


def cmd_tune(argv: Sequence[str]) -> int:
    from experiments.tuning.command import main as tune_main

    return tune_main(argv)


# each command imports its packages when it runs: `--help` and bad input answer at once
COMMANDS = {"run": cmd_run, "report": cmd_report, "view": cmd_view, "fronts": cmd_fronts,
            "tune": cmd_tune}


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch to a subcommand; bad input prints ``error: ...`` on one line, returns 2."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(USAGE, end="")
        return 0 if argv else 2
    command, rest = argv[0], argv[1:]
    if command not in COMMANDS:
        print(f"error: command {command!r}: unknown (available: {', '.join(COMMANDS)}); "
              "see python -m experiments --help", file=sys.stderr)
        return 2
    try:
        return COMMANDS[command](rest)
    except UsageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2

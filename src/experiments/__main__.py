"""Entry point of ``python -m experiments``."""

import atexit
import os
import sys

from experiments.launch.interrupts import held_in_fragile_code, interrupt_of  # stdlib only


def _main() -> int:
    with held_in_fragile_code(ended=False):
        from .cli import main  # imported here: a Ctrl-C while the packages load is caught below

        return main()


INTERRUPTED = 130  # the shell's code for a process ended by Ctrl-C


def _exit_interrupted(code: int = INTERRUPTED) -> None:
    """Exit ``code`` after the exit handlers, for an interrupt (or SIGTERM) no command took
    charge of (while the packages load, mostly). Not sys.exit: a KeyboardInterrupt raised
    in code that C ran through PyRun_* marks the interpreter, which then ends itself by
    SIGINT (exit -2) whatever code sys.exit was given. No pool exists yet at that stage."""
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


if __name__ == "__main__":
    try:
        sys.exit(_main())
    except BrokenPipeError:  # output piped into e.g. `head`: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(1)
    except BaseException as exc:
        # before a command took charge of Ctrl-C: one line (naming the error the interrupt
        # caused, if it was not the KeyboardInterrupt itself)
        signal_exc = interrupt_of(exc)
        if isinstance(exc, SystemExit) or signal_exc is None:
            raise
        caused = "" if exc is signal_exc else f" ({type(exc).__name__})"
        if isinstance(signal_exc, KeyboardInterrupt):
            print(f"interrupted{caused}", file=sys.stderr)
            _exit_interrupted()
        print(f"{signal_exc.reason}{caused}", file=sys.stderr)  # SIGTERM, SIGHUP: Terminated
        _exit_interrupted(signal_exc.exit_code)

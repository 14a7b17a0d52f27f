"""Entry point of ``python -m experiments``."""

import os
import sys


def _main() -> int:
    from .cli import main  # imported here: a Ctrl-C while the packages load is caught below

    return main()


if __name__ == "__main__":
    try:
        sys.exit(_main())
    except KeyboardInterrupt:  # before a command took charge of Ctrl-C: one line
        print("interrupted", file=sys.stderr)
        sys.exit(130)
    except BrokenPipeError:  # output piped into e.g. `head`: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(1)

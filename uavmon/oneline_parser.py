"""The argument parser every uavmon command line uses: usage errors are one line.

argparse prints the whole usage block and then the error; a user (and a script reading
stderr) wants the one line that says what is wrong: `prog: error: what (see prog --help)`,
exit status 2. Sub-command parsers inherit the class, `--help` is unchanged.
"""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

from uavmon.errors import EXIT_BAD_INPUT


class OneLineParser(argparse.ArgumentParser):
    """`argparse.ArgumentParser` whose `error()` prints one line and exits with status 2."""

    def error(self, message: str) -> NoReturn:
        first = " ".join(message.split())
        print(f"{self.prog}: error: {first} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)

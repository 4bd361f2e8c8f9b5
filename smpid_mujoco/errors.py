"""The kinds of failure that a user must be told about plainly, each with its exit code.

- :class:`InputError` (exit 2): bad input. It names the field, option or file and
  what is allowed; nothing has been written.
- :class:`OutputError` (exit 4): an output could not be written (a full disk, an
  I/O error); the file it would have replaced is untouched.
- :class:`Interrupted` (exit 128 + signal): SIGTERM or SIGHUP arrived; like
  Ctrl-C (exit 130), every temporary file is removed and no output is replaced.

A run that diverges is not an exception: its trajectory says when and why
(``meta["diverged"]``) and the CLI exits with 3.
"""

from __future__ import annotations

EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
EXIT_OUTPUT_FAILED = 4


class InputError(Exception):
    """Bad input: names the field and what is allowed. The CLI exits with code 2."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message

    def __reduce__(self):  # rebuilt from its two parts (in another process: a campaign's worker)
        return (type(self), (self.field, self.message))


class OutputError(Exception):
    """An output could not be written; the old file, if any, stays. The CLI exits with code 4."""

    def __init__(self, option: str, message: str):
        super().__init__(f"{option}: {message}")
        self.option = option
        self.message = message

    def __reduce__(self):
        return (type(self), (self.option, self.message))


class Interrupted(BaseException):  # noqa: N818 - like KeyboardInterrupt, it is not an error of the program
    """A termination signal (SIGTERM, SIGHUP) arrived while the command ran."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum

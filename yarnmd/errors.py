"""Errors yarnmd raises on purpose: each one is a single line a user can act on."""

from __future__ import annotations


class YarnmdError(Exception):
    """Base class: the CLI prints ``yarnmd: <message>`` and exits with a non-zero status."""

    exit_status = 1


class ConfigError(YarnmdError, ValueError):
    """A configuration value is not allowed.

    The message names the field (``section.key``), the value given and what is allowed,
    so that ``yarnmd build my.toml`` fails in one line before anything is written.
    """

    exit_status = 2

    def __init__(self, field: str, value: object, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"config: {field} = {value!r}: {allowed}")


class ConfigFileError(YarnmdError, ValueError):
    """A configuration file is missing, unreadable or not TOML."""

    exit_status = 2


class GeometryError(YarnmdError):
    """The yarn cannot be built as asked (for example, fibres that do not pack)."""

    exit_status = 2


class CurveError(YarnmdError, ValueError):
    """A tester's export that cannot be read as asked; the message names the file and what is wrong."""

    exit_status = 2


class UsageError(YarnmdError):
    """A command-line argument is not allowed (for example an output folder that is a file)."""

    exit_status = 2


def os_error_text(exc: OSError) -> str:
    """One line for an OSError: the path(s) it names, quoted, and the cause."""
    cause = exc.strerror or str(exc) or type(exc).__name__
    if exc.filename is None:
        return cause
    where = repr(str(exc.filename))
    if getattr(exc, "filename2", None):
        where += f" -> {str(exc.filename2)!r}"
    return f"{where}: {cause}"

"""Exceptions for users' mistakes.

Every error caused by bad input subclasses a builtin (as python-control does) and names the
offending field, the value and the valid range, so that the CLI can turn it into a one-line
message with exit status 2 and a library user can catch ``ValueError``.
"""

from __future__ import annotations


class InputError(ValueError):
    """An input value is outside what the model accepts.

    Parameters
    ----------
    field:
        Name of the offending input as the user wrote it (a function argument, a YAML path
        or a CLI flag such as ``--radius``).
    message:
        Why the value is rejected, including the value and the valid range.
    """

    def __init__(self, field: str, message: str):
        self.field = field
        self.reason = message
        super().__init__(f"{field}: {message}")

    def renamed(self, field: str) -> "InputError":
        """The same error reported under another name (e.g. the CLI flag of an argument)."""
        return InputError(field, self.reason)


def require_positive(field: str, value: float, unit: str = "") -> float:
    """Return ``float(value)`` or raise :class:`InputError` unless it is finite and > 0."""
    v = float(value)
    if not (v > 0.0) or v != v or v == float("inf"):
        raise InputError(field, f"must be a finite positive number{_u(unit)}, got {value!r}")
    return v


def require_nonnegative(field: str, value: float, unit: str = "") -> float:
    """Return ``float(value)`` or raise :class:`InputError` unless it is finite and >= 0."""
    v = float(value)
    if not (v >= 0.0) or v == float("inf"):
        raise InputError(field, f"must be a finite non-negative number{_u(unit)}, got {value!r}")
    return v


def _u(unit: str) -> str:
    return f" ({unit})" if unit else ""


def read_text_file(path, field: str, what: str = "file") -> str:
    """The text of a user's input file, or :class:`InputError` naming ``field`` when it is
    missing, a directory, unreadable, binary or not UTF-8 (never an OSError traceback)."""
    import os

    p = os.fspath(path)
    if not os.path.exists(p):
        raise InputError(field, f"no such {what}" + ("" if field == p else f": {p}"))
    where = "" if field == p else f"{p} "
    if os.path.isdir(p):
        raise InputError(field, f"{where}is a directory, not a {what}")
    if not os.path.isfile(p):
        raise InputError(field, f"{where}is not a regular file")
    try:
        with open(p, "rb") as f:
            data = f.read()
    except OSError as exc:
        raise InputError(field, f"cannot read {where}({exc.strerror})") from None
    if b"\0" in data:
        raise InputError(field, f"{where}is a binary file, not a text {what}")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(field, f"{where}is not UTF-8 text (byte {exc.start})") from None


#: how :func:`parse_yaml` describes a document nested deeper than PyYAML's parser follows
NESTED_TOO_DEEPLY = "nested too deeply (lists or mappings inside each other, hundreds of levels)"


def parse_yaml(text: str, loader):
    """``yaml.load(text, Loader=loader)`` (a safe loader), raising ``yaml.YAMLError`` for
    every malformed document: also for lists or mappings nested deeper than PyYAML's
    recursive parser can follow (a few hundred levels, hostile input), where PyYAML raises
    RecursionError. libyaml's parser refuses them itself, beyond 1000 levels."""
    import yaml

    try:
        return yaml.load(text, Loader=loader)  # noqa: S506 - callers pass a safe loader
    except RecursionError:
        raise yaml.YAMLError(NESTED_TOO_DEEPLY) from None

# SPDX-License-Identifier: MIT
"""Errors and warnings of mocapkit: the CLI's exit-code classes and diagnostic codes."""


class _Located:
    """The fields of a diagnostic: its code and where it is."""

    def _locate(self, text, code, file, line, column, byte_offset, json_pointer, message):
        self.code = code
        self.file = file
        self.line = line
        self.column = column
        self.byte_offset = byte_offset
        self.json_pointer = json_pointer
        self.message = message if message is not None else text


class Error(_Located, Exception):
    """A mocapkit call failed.

    ``str(error)`` is the line the ``mocap`` CLI prints ("walk.bvh:212:17: error[BVH005]: ...").
    The attributes give its parts: ``code`` ("BVH005"), ``file``, ``line`` and ``column``
    (1-based, None when not a text position), ``byte_offset`` (binary input), ``json_pointer``
    (glTF and JSON files), ``message`` (the bare message) and ``diagnostics`` (every
    diagnostic of the call, as dicts). ``exit_code`` is the CLI's exit code for the same
    failure: the subclass says which.
    """

    exit_code = 3

    def __init__(self, text, *, code=None, file=None, line=None, column=None, byte_offset=None,
                 json_pointer=None, message=None, diagnostics=()):
        super().__init__(text)
        self._locate(text, code, file, line, column, byte_offset, json_pointer, message)
        self.diagnostics = list(diagnostics)


class ValidationError(Error):
    """A conversion refused as lossy under ``strict=True`` (CLI exit code 1)."""

    exit_code = 1


class UsageError(Error, ValueError):
    """An option value that cannot be used (CLI exit code 2)."""

    exit_code = 2


class InputError(Error):
    """A malformed input file, or one over a limit (CLI exit code 3)."""

    exit_code = 3


class FileError(Error, OSError):
    """A file that cannot be opened, read or written (CLI exit code 4)."""

    exit_code = 4

    def __str__(self):
        return str(self.args[0]) if self.args else ""


class MocapWarning(_Located, UserWarning):
    """A diagnostic of severity warning; the same fields as :class:`Error`."""

    def __init__(self, text, *, code=None, file=None, line=None, column=None, byte_offset=None,
                 json_pointer=None, message=None):
        super().__init__(text)
        self._locate(text, code, file, line, column, byte_offset, json_pointer, message)

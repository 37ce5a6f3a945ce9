# SPDX-License-Identifier: MIT
"""Result objects of mocapkit calls and small argument helpers."""

from fractions import Fraction


class DiffResult(dict):
    """The report of :func:`mocapkit.diff`: the fields of ``mocap diff --json``.

    A dict (``result["pass"]``, ``result["max"]["position"]``) whose keys are also attributes
    (``result.max``, ``result.joints``); ``passed`` is ``result["pass"]`` and ``notes`` lists
    what was assumed about units.
    """

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    def __setattr__(self, name, value):
        if name in self:
            self[name] = value
        else:
            object.__setattr__(self, name, value)

    @property
    def passed(self):
        return bool(self["pass"])

    def __bool__(self):
        return self.passed


def rate_value(rate):
    """A frame rate given as int, float, Fraction or text ("30000/1001") as frames per second."""
    if isinstance(rate, str):
        text = rate.strip()
        value = Fraction(text) if "/" in text else float(text)
    else:
        value = rate
    value = float(value)
    if not value > 0 or value == float("inf"):
        from ._errors import UsageError
        raise UsageError(f"rate {rate!r} is not a positive frame rate", code=None, message="not a positive frame rate")
    return value

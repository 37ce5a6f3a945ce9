# SPDX-License-Identifier: MIT
"""Result objects of mocapkit calls."""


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


"""The warnings ailc_mj issues (Python's ``warnings``; ``ailc-mj`` prints each as one
``ailc-mj: warning: ...`` line). Defined apart from what issues them, with no imports, so a
sweep's main process can repeat its workers' warnings without loading numpy or MuJoCo."""

from __future__ import annotations


class MujocoCompileWarning(UserWarning):
    """MuJoCo's compiler warned about an MJCF that it still compiled (one line, naming the file):
    e.g. "armature on a tendon spanning multiple kinematic branches or trees, inertial coupling
    between branches is not modeled". The plant is MuJoCo's model as compiled."""


__all__ = ["MujocoCompileWarning"]

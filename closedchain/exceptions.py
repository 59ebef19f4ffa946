"""Errors raised by closedchain.

Every user mistake raises a subclass of :class:`ClosedChainError`. The exceptions carry
the data needed to act on them (the file, the key, the valid choices) and their ``str``
is a one-line message that the command-line interface prints before exiting with code 2.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple


def _choices(names: Sequence[str], limit: int = 12) -> str:
    names = list(names)
    shown = ", ".join(repr(n) for n in names[:limit])
    if len(names) > limit:
        shown += f", ... ({len(names) - limit} more)"
    return shown or "(none)"


class ClosedChainError(Exception):
    """Root of every error closedchain raises on bad input or an impossible request."""


class SpecError(ClosedChainError):
    """The mechanism spec (TOML) is malformed or inconsistent.

    Attributes:
        file: Path of the spec file.
        key: Dotted key at fault (e.g. ``loops[0].frames``), or ``None`` for the whole file.
        reason: What is wrong.
    """

    def __init__(self, file: str, key: str | None, reason: str) -> None:
        self.file = str(file)
        self.key = key
        self.reason = reason
        where = f"{self.file}: {key}" if key else self.file
        super().__init__(f"{where}: {reason}")


class URDFError(ClosedChainError):
    """The URDF cannot be read or parsed.

    Attributes:
        file: Path of the URDF file.
        reason: What is wrong.
    """

    def __init__(self, file: str, reason: str) -> None:
        self.file = str(file)
        self.reason = reason
        super().__init__(f"{self.file}: {reason}")


class FrameNotFound(SpecError):
    """A loop or end-effector names a frame the URDF does not have.

    Attributes:
        name: The unknown frame name.
        frames: The link / frame names that do exist.
    """

    def __init__(self, file: str, key: str, name: str, frames: Sequence[str]) -> None:
        self.name = name
        self.frames = list(frames)
        super().__init__(file, key, f"no link or frame named {name!r}; known: {_choices(frames)}")


class JointNotFound(ClosedChainError):
    """A joint name is not in the model.

    Attributes:
        name: The unknown joint name.
        joints: The model's joint names.
        where: Where the name came from (a spec key or a command-line option).
    """

    def __init__(self, name: str, joints: Sequence[str], where: str) -> None:
        self.name = name
        self.joints = list(joints)
        self.where = where
        super().__init__(f"{where}: no joint named {name!r}; joints: {_choices(joints, 30)}")


class ConfigurationError(ClosedChainError):
    """A configuration given by the user is malformed (not JSON, missing joints, NaN, ...).

    Attributes:
        where: Where the configuration came from (``--q``, a file, ...).
        reason: What is wrong.
    """

    def __init__(self, where: str, reason: str) -> None:
        self.where = where
        self.reason = reason
        super().__init__(f"{where}: {reason}")


class NotAssembled(ClosedChainError):
    """A configuration does not satisfy the loop-closure equations.

    Attributes:
        residual: Norm of the loop residual reached [m and rad].
        tolerance: The tolerance it had to meet.
        hint: A suggestion for the user.
    """

    def __init__(self, residual: float, tolerance: float, hint: str = "") -> None:
        self.residual = float(residual)
        self.tolerance = float(tolerance)
        msg = (
            f"configuration is not on the loops: residual {self.residual:.3g} [m, rad] "
            f"> tolerance {self.tolerance:.3g}"
        )
        if hint:
            msg += f"; {hint}"
        super().__init__(msg)


class OutsideLimits(ClosedChainError):
    """The loops close only outside the URDF joint limits (at a requested assembly).

    Attributes:
        where: What the request came from (``--q``, ...).
        joints: ``(joint, value, lower, upper)`` for each joint outside its limits [rad, m]
            at the best closed configuration found.
        hint: What to do.
    """

    def __init__(self, where: str, joints: Sequence[tuple[str, float, float, float]],
                 hint: str = "") -> None:
        self.where = where
        self.joints = [tuple(j) for j in joints]
        self.hint = hint
        broken = ", ".join(f"{n}={v:.4g} outside [{lo:.4g}, {hi:.4g}]"
                           for n, v, lo, hi in self.joints)
        msg = f"{where}: the loops close only outside the joint limits ({broken})"
        super().__init__(msg + (f"; {hint}" if hint else ""))


class CannotAssemble(ClosedChainError):
    """The mechanism could not be assembled at all (no sampled configuration closes).

    Attributes:
        name: Mechanism name.
        attempts: How many starting guesses were tried.
        best_residual: The smallest loop residual reached.
    """

    def __init__(self, name: str, attempts: int, best_residual: float, holds: str = ""
                 ) -> None:
        self.name = name
        self.attempts = attempts
        self.best_residual = float(best_residual)
        self.holds = holds
        if holds:
            msg = (f"mechanism {name!r} cannot be assembled with {holds}: no starting guess "
                   "closed the loops with these values held; check that they are reachable")
        else:
            msg = (f"mechanism {name!r} cannot be assembled: none of {attempts} starting "
                   f"guesses closed the loops (best residual {self.best_residual:.3g}); check "
                   "the link lengths and the loop frames")
        super().__init__(msg)


class LoopResidual(NamedTuple):
    """How well one loop closes, for :class:`LoopsDoNotClose`.

    Attributes:
        name: The loop's name.
        type: Its type (``point``, ``weld``, ...).
        alone: The best residual [m, rad] of this loop solved on its own (the others
            ignored).
        together: Its residual at the best assembly of all the loops.
        tolerance: The closure tolerance [m, rad].
        as_point: For a loop that is not a point loop and does not close on its own:
            whether its frames' origins can coincide (it closes as ``type = "point"``);
            ``None`` otherwise.
    """

    name: str
    type: str
    alone: float
    together: float
    tolerance: float
    as_point: bool | None = None

    @property
    def closes_alone(self) -> bool:
        """Whether the loop closes when solved on its own."""
        return self.alone <= self.tolerance


class LoopsDoNotClose(CannotAssemble):
    """The mechanism cannot be assembled, with which loops cannot close and how well each
    closes (:func:`closedchain.diagnose.cannot_assemble`).

    Attributes:
        loops: One :class:`LoopResidual` per loop of the spec, in its order.
    """

    def __init__(self, name: str, attempts: int, best_residual: float,
                 loops: Sequence[LoopResidual]) -> None:
        self.loops = list(loops)
        super().__init__(name, attempts, best_residual)
        bad = [lp for lp in self.loops if not lp.closes_alone]
        parts = []
        for lp in bad:
            text = (f"loop {lp.name} ({lp.type}) does not close: best residual "
                    f"{lp.alone:.3g} [m, rad]")
            if lp.as_point is True:
                text += '; as a point loop it closes — use type = "point"'
            elif lp.as_point is False:
                text += "; its frames' origins do not meet either (as a point loop)"
            parts.append(text)
        if not bad:
            worst = sorted(self.loops, key=lambda lp: -lp.together)
            parts.append("each loop closes on its own but not together with the others; at "
                         "the best assembly: " + ", ".join(
                             f"loop {lp.name} ({lp.type}) residual {lp.together:.3g}"
                             for lp in worst) + " [m, rad]")
        self.args = (f"mechanism {name!r} cannot be assembled: " + "; ".join(parts)
                     + f" ({attempts} starting guesses); check the link lengths and the "
                       "loop frames",)


class StructureError(ClosedChainError):
    """The mechanism has mobility 0: there is no configuration space to map.

    Attributes:
        name: Mechanism name.
    """

    def __init__(self, name: str) -> None:
        self.name = name
        super().__init__(f"mechanism {name!r} has mobility 0 (it is a structure): "
                         "there is nothing to scan")


class OutputError(ClosedChainError):
    """An output folder or file cannot be written.

    Attributes:
        path: The path at fault.
        reason: Why.
    """

    def __init__(self, path: str, reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class ParameterError(ClosedChainError):
    """A design parameter is unknown, malformed or out of its bounds.

    Attributes:
        name: The parameter (or the ``--param`` text).
        reason: What is wrong.
    """

    def __init__(self, name: str, reason: str) -> None:
        self.name = name
        self.reason = reason
        super().__init__(f"parameter {name!r}: {reason}")


class SweepError(ClosedChainError):
    """A sweep cannot run: unreachable scheduler, a store of another sweep, ..."""


class StaleError(ClosedChainError):
    """A derived result (generic ranks, a scan) no longer describes the mechanism: it was
    computed for another :class:`~closedchain.mechanism.Mechanism`, or before
    ``set_parameters`` changed it.

    Attributes:
        what: The result refused.
        reason: Why it is stale.
    """

    def __init__(self, what: str, reason: str) -> None:
        self.what = what
        self.reason = reason
        super().__init__(f"{what} cannot be used: {reason}; compute it again "
                         "(e.g. closedchain.generic_ranks(mech))")


class TooLarge(ClosedChainError):
    """A scan would make the process larger than its memory budget allows, checked as it
    traces, before a cover round's frames and before a detection (the default stack of the
    18-joint Delta, whose ball joint locked in its workspace until 2026-12-23, grew past 5 GB
    without finishing).

    Attributes:
        samples: Samples the scan had traced.
        gib: The process's resident memory then, with what it was about to allocate [GiB].
        budget: The budget [GiB] (environment variable ``CLOSEDCHAIN_TRACE_GB``).
    """

    def __init__(self, samples: int, gib: float, budget: float) -> None:
        self.samples, self.gib, self.budget = samples, gib, budget
        super().__init__(
            f"the scan stopped at {samples:,} traced samples: it would take {gib:.1f} GiB, "
            f"past its budget CLOSEDCHAIN_TRACE_GB={budget:g}; use a coarser --resolution "
            "or hold more coordinates (--hold), or raise the budget if this machine has the "
            "memory")

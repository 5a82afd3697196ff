"""Mounting side: a tyre used on the side opposite to its TYRESIDE is mirrored (spec §1.5).

:class:`MirroredModel` wraps a stepped model (``TransientModel`` interface: ``step_rows`` or
``step``, ``set_params``, ``reset``) and mirrors the wheels flagged in ``mirror`` about the
x_W-z_W plane, E10-E11: the inputs Vy, ψ̇, γ change sign (so α, φt, φ do), the outputs Fy, Mx,
Mz and the echoed slips α, φt, α' change sign back; Fx, Fz, My, κ, Re, Rl are unchanged.  The
mirrored tyre's transient states are those of the measured tyre at the mirrored inputs, so the
mirror is exact for every model, not only in steady state (a mirror image of the whole motion).

Which wheels mirror: :func:`pac2002_ros.model.steady_state.mirrored` (``side`` vs TYRESIDE,
'UNKNOWN' counts as LEFT, a negative USE_MODE also mirrors).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from pac2002_ros.model.steady_state import mirrored
from pac2002_ros.model.transient.base import TireForces, WheelState

SIDES = ('left', 'right')
_IN = tuple(WheelState._fields.index(f) for f in ('Vy', 'yaw_rate', 'gamma'))       # E10
_OUT = tuple(TireForces._fields.index(f)
             for f in ('Fy', 'Mx', 'Mz', 'alpha', 'phit', 'alpha_t'))               # E11

__all__ = ['SIDES', 'MirroredModel', 'mirror_flags']


def mirror_flags(params: Sequence[Any], sides: Sequence[str]) -> tuple[bool, ...]:
    """Per wheel: is the tyre mirrored? ``sides[i]`` '' keeps the file's TYRESIDE (no mirror).

    Parameters
    ----------
    params : sequence of TireParams
        The wheels' tyres.
    sides : sequence of str
        'left', 'right' or '' per wheel.

    Returns
    -------
    tuple of bool
        True where the tyre is used mirrored (spec §1.5).
    """
    return tuple(mirrored(P, s or None, int(P.USE_MODE)) for P, s in
                 zip(params, sides, strict=True))


class MirroredModel:
    """A stepped tyre model whose flagged wheels are mirrored (E10-E11).

    Parameters
    ----------
    model : TransientModel-like
        The wrapped model (its own inputs and outputs are the measured tyre's).
    mirror : sequence of bool
        Per wheel, True to mirror.
    """

    def __init__(self, model: Any, mirror: Sequence[bool]) -> None:
        self.model = model
        self.mirror = tuple(bool(m) for m in mirror)
        self._idx = [i for i, m in enumerate(self.mirror) if m]

    def __getattr__(self, name: str) -> Any:
        return getattr(self.model, name)      # n_wheels, params, t, n_steps, turn_slip, ...

    def _inputs(self, wheel: WheelState) -> WheelState:
        cols = list(wheel)
        for k in _IN:
            col = cols[k]
            if isinstance(col, (int, float, np.floating)):
                col = [float(col)] * len(self.mirror)
            col = list(np.asarray(col, dtype=float).tolist() if not isinstance(col, list)
                       else col)
            for i in self._idx:
                col[i] = -col[i]                                        # E10
            cols[k] = col
        return WheelState(*cols)

    def step_rows(self, dt: float, wheel: WheelState) -> list[tuple[float, ...]]:
        """As the wrapped model's ``step_rows``, mirrored wheels mirrored (E10-E11)."""
        w = self._inputs(wheel) if self._idx else wheel
        fast = getattr(self.model, 'step_rows', None)
        if fast is not None:
            rows = fast(dt, w)
        else:
            rows = list(zip(*(np.asarray(f, dtype=float).tolist()
                              for f in self.model.step(dt, w)), strict=True))
        for i in self._idx:
            r = list(rows[i])
            for k in _OUT:
                r[k] = -r[k]                                            # E11
            rows[i] = tuple(r)
        return rows

    def step(self, dt: float, wheel: WheelState) -> TireForces:
        """As the wrapped model's ``step``: TireForces of (N,) arrays."""
        return TireForces(*np.array(self.step_rows(dt, wheel), dtype=float).T)

    def set_params(self, i: int, params: Any) -> None:
        """Swap the parameters of wheel ``i`` (the side stays)."""
        self.model.set_params(i, params)

    def reset(self, mask: Any = None) -> None:
        """Reset the states of the wheels in ``mask`` (None = all)."""
        self.model.reset(mask)

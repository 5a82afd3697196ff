"""Road-condition transition after a live parameter swap (friction steps, spec §6 T4) [R].

When the parameters of a rolling wheel change at run time (``set_params``: a new LMUX/LMUY,
the node's ``W.mu``, any scaling factor), the tyre does not jump to the new law: the contact
patch rolls onto the new surface and the deformation that carries the force has to build up
again on it.  The stretched string and the contact mass describe that build-up for a change
of *slip* with their relaxation length (the travel over which carcass and tread deformations
settle); a change of the *road* acts through the same deformations, so the law seen by the
model relaxes over the same length:

``F = r·F_old(slips) + (1 - r)·F_new(slips)``,   ``L·dr/ds = -r``,   r(swap) = 1,

with s the travel of the wheel, one weight per direction (``rx`` with the longitudinal length
for Fx, My, Kxk, mux, sigma_kappa; ``ry`` with the lateral one for all other law outputs) and
L the model's relaxation length: sigma_kappa, sigma_alpha for the stretched string (E120,
E121, where the string lumps carcass and tread); sigma_c + Kxk/c_x, sigma_c + |Kya|/c_y for the
contact mass (tread plus carcass, spec §5.2/§6 T4).  In the linear range the friction scale
factors do not change the force (Kya, Kxk do not depend on mu), so the blend acts only where
friction matters, i.e. near saturation, where the contact mass's slip-force feedback vanishes
and the body alone would unload its carcass within one body period (the T4 overshoot).

Numerics: the weight is advanced with its exact exponential over a step, travel ds =
max(|Vx|, VXLOW)·dt (VXLOW: a wheel at standstill completes the transition in ~10·L/VXLOW
instead of never).  Two law evaluations per step while a transition runs; it ends (exactly
the new law, no second evaluation) once both weights are below ``R_END``.  States are kept;
a reset or an airborne wheel ends the transition.  A swap during a transition keeps the
dominant of the two laws as the old one.  Parameter objects are only referenced (the
specialised kernels are shared by objects that differ in scaling factors only).

[R] pinned by test_stretched_string_blend_is_the_exponential_in_travel and
test_t4_mu_step_progressive_spec.
"""

from __future__ import annotations

import math

from pac2002_ros.model.steady_state import Forces

R_END = 1e-6      # transition over when both weights are below this (relative force error)
L_MIN = 1e-4      # relaxation lengths below this: the new law at once [m] (SIGMA_MIN)
_X_FIELDS = ('Fx', 'My', 'Kxk', 'mux', 'sigmax')
_IS_X = tuple(name in _X_FIELDS for name in Forces._fields)


class Transition:
    """Blend of the previous law (wheel constants ``old``) into the current one.

    Attributes
    ----------
    old : WheelConst
        Constants of the previous parameters.
    rx, ry : float
        Weights of the previous law, longitudinal and lateral (1 at the swap -> 0).
    """

    __slots__ = ('old', 'rx', 'ry')

    def __init__(self, old) -> None:
        self.old = old
        self.rx = 1.0
        self.ry = 1.0

    def advance(self, ds: float, Lx: float, Ly: float) -> bool:
        """Relax the weights over the travel ``ds`` [m]; True while the transition runs."""
        self.rx = self.rx * math.exp(-ds / Lx) if Lx >= L_MIN else 0.0   # L·dr/ds = -r, exact
        self.ry = self.ry * math.exp(-ds / Ly) if Ly >= L_MIN else 0.0
        return self.rx >= R_END or self.ry >= R_END

    def blend(self, old_row: tuple, new_row: tuple) -> tuple:
        """r·old + (1 - r)·new, field by field (``rx`` for the longitudinal fields)."""
        rx, ry = self.rx, self.ry
        return tuple(n + (rx if isx else ry) * (o - n)
                     for o, n, isx in zip(old_row, new_row, _IS_X, strict=True))

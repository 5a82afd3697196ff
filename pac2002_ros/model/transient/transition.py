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

The weights live in the wheel's state (:class:`Blend`, a field of every model's state), so
the per-wheel step is a pure function of floats that also compiles (``compiled.py``).

[R] pinned by test_stretched_string_blend_is_the_exponential_in_travel and
test_t4_mu_step_progressive_spec.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from pac2002_ros.model.steady_state import Forces

R_END = 1e-6      # transition over when both weights are below this (relative force error)
L_MIN = 1e-4      # relaxation lengths below this: the new law at once [m] (SIGMA_MIN)
X_FIELDS = ('Fx', 'My', 'Kxk', 'mux', 'sigmax')   # blended with rx (the rest with ry)


class Blend(NamedTuple):
    """Transition weights of one wheel: the previous law's share, longitudinal and lateral.

    ``on`` is 1.0 while a transition runs (then ``rx``, ``ry`` fall from 1 to 0), else 0.0.
    """

    on: float
    rx: float
    ry: float


NO_BLEND = Blend(0.0, 0.0, 0.0)     # no transition: the current law alone
START = Blend(1.0, 1.0, 1.0)        # at the swap: the previous law alone


def advance_blend(tr: Blend, ds: float, Lx: float, Ly: float) -> Blend:
    """Relax the weights over the travel ``ds`` [m] (L·dr/ds = -r, exact); off below R_END."""
    rx = tr.rx * math.exp(-ds / Lx) if Lx >= L_MIN else 0.0
    ry = tr.ry * math.exp(-ds / Ly) if Ly >= L_MIN else 0.0
    on = 1.0 if (rx >= R_END or ry >= R_END) else 0.0
    return Blend(on, rx, ry)


def mix(old: float, new: float, r: float) -> float:
    """r·old + (1 - r)·new: one field of the blended law."""
    return new + r * (old - new)


def blend(o: Forces, n: Forces, tr: Blend) -> Forces:
    """Return the blended law, field by field: ``rx`` for the X_FIELDS, ``ry`` for all others."""
    rx, ry = tr.rx, tr.ry
    return Forces(mix(o.Fx, n.Fx, rx), mix(o.Fy, n.Fy, ry), mix(o.Mz, n.Mz, ry),
                  mix(o.Mx, n.Mx, ry), mix(o.My, n.My, rx), mix(o.Kxk, n.Kxk, rx),
                  mix(o.Kya, n.Kya, ry), mix(o.mux, n.mux, rx), mix(o.muy, n.muy, ry),
                  mix(o.a, n.a, ry), mix(o.sigmax, n.sigmax, rx), mix(o.sigmay, n.sigmay, ry),
                  mix(o.Re, n.Re, ry), mix(o.Rl, n.Rl, ry), mix(o.Mzr, n.Mzr, ry),
                  mix(o.t, n.t, ry), mix(o.Mzphi, n.Mzphi, ry),
                  mix(o.Mzphi_inf, n.Mzphi_inf, ry))


def law_at(law, law_old, P, Po, tr: Blend, Fz: float, kappa: float, alpha: float, gamma: float,
           phit: float, Vx: float, omega: float, phi) -> Forces:
    """Evaluate the law of a wheel, blended with the previous one during a transition.

    ``law(P, ...)`` is the current law, ``law_old(Po, ...)`` the previous one (same call).
    """
    r = law(P, Fz, kappa, alpha, gamma, phit, Vx, omega, phi)
    if tr.on > 0.0:
        r = blend(law_old(Po, Fz, kappa, alpha, gamma, phit, Vx, omega, phi), r, tr)
    return r

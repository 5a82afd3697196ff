"""Shared helpers of the transient-model tests: a linear stand-in law (tyres: ../conftest.py)."""

import math

import pytest

from pac2002_ros.model.steady_state import Forces
from pac2002_ros.model.transient import TireLaw


@pytest.fixture
def linear_law():
    """The LinearLaw class."""
    return LinearLaw


class LinearLaw(TireLaw):
    """Linear tyre: Fx = Kxk·kappa, Fy = Kya·tan(alpha), Mz = -t·Fy; constant lengths.

    Fields follow steady_state.Forces; the rolling radius is constant R0.
    """

    def __init__(self, Kxk=1e5, Kya=-8e4, t=0.02, a=0.08, sigmax=0.8, sigmay=0.6, muy=1.0):
        self.c = dict(Kxk=Kxk, Kya=Kya, t=t, a=a, sigmax=sigmax, sigmay=sigmay, muy=muy)

    def row(self, P, M, Fz, kappa, alpha, gamma, phit, Vx, omega, phi):
        c = self.c
        Fx = c['Kxk'] * kappa
        Fy = c['Kya'] * math.tan(alpha)
        vals = dict(Fx=Fx, Fy=Fy, Mz=-c['t'] * Fy, Mx=0.0, My=0.0, Kxk=c['Kxk'], Kya=c['Kya'],
                    mux=1.0, muy=c['muy'], a=c['a'], sigmax=c['sigmax'], sigmay=c['sigmay'],
                    Re=P.UNLOADED_RADIUS, Rl=P.UNLOADED_RADIUS, Mzr=0.0, t=c['t'], Mzphi=0.0,
                    Mzphi_inf=1.0)
        return tuple(vals[f] for f in Forces._fields)

    def radius(self, P, Fz, omega, dpi):
        return P.UNLOADED_RADIUS, P.UNLOADED_RADIUS

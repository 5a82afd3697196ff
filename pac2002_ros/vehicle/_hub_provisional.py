"""PROVISIONAL stand-in for model/hub.py (issue 10, branch i10) until it lands; to be deleted.

Wheel pose and body twist -> road-plane wheel state -> transient model -> wrench at the wheel
centre in the fixed frame (road z = 0, normal +z).  No side mirroring.
"""

from __future__ import annotations

import math

from pac2002_ros.model.transient import WheelState, make_model
from pac2002_ros.model.vertical import VerticalModel


def _rot(q):
    x, y, z, w = q
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
            (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
            (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)))


def _mv(R, v):
    return tuple(R[i][0] * v[0] + R[i][1] * v[1] + R[i][2] * v[2] for i in range(3))


class HubWheels:
    """Provisional hub-input tire stepping (see module doc)."""

    def __init__(self, params, sides, model: str, preset: str = 'mfeval') -> None:
        n = len(params)
        self.model = make_model(model, list(params), n_wheels=n, preset=preset)
        self.vertical = [VerticalModel(P, preset) for P in params]
        self.R0 = [P.UNLOADED_RADIUS for P in params]
        self.n = n
        self._fxy = [(0.0, 0.0)] * n
        self.last_rows = [(0.0,) * 13] * n

    def set_params(self, i: int, P) -> None:
        """Swap one wheel's parameters (states kept)."""
        self.model.set_params(i, P)

    def step(self, dt: float, odoms):
        """One step for all wheels; wrenches at the wheel centres, fixed frame."""
        cols = [[0.0] * self.n for _ in range(6)]
        frames = []
        for i, o in enumerate(odoms):
            R = _rot(o.orientation)
            ey = (R[0][1], R[1][1], R[2][1])
            xc = (ey[1], -ey[0], 0.0)                # ey x n, n = +z
            s = math.hypot(xc[0], xc[1])
            xc = (xc[0] / s, xc[1] / s, 0.0)
            yc = (-xc[1], xc[0], 0.0)                # n x xc
            sg = ey[2]
            cg = math.sqrt(max(1.0 - sg * sg, 1e-12))
            v = _mv(R, o.linear)
            w = _mv(R, o.angular)
            Rl = o.position[2] / cg
            rho = self.R0[i] - Rl
            rho_dot = v[2] / cg
            omega = w[0] * ey[0] + w[1] * ey[1] + w[2] * ey[2]
            gamma = math.asin(sg)
            fx, fy = self._fxy[i]
            Fz = float(self.vertical[i].force(rho, rho_dot, gamma, omega, fx, fy))
            cols[0][i] = v[0] * xc[0] + v[1] * xc[1]
            cols[1][i] = v[0] * yc[0] + v[1] * yc[1]
            cols[2][i] = omega
            cols[3][i] = w[2]
            cols[4][i] = gamma
            cols[5][i] = Fz
            frames.append((xc, yc, Rl, o.position))
        rows = self.model.step_rows(dt, WheelState(*cols))
        self.last_rows = rows
        out = []
        for i, (r, (xc, yc, _Rl, p)) in enumerate(zip(rows, frames, strict=True)):
            Fx, Fy, Fz, Mx, My, Mz = r[:6]
            if cols[5][i] <= 0.0:
                Fx = Fy = Fz = Mx = My = Mz = 0.0
            self._fxy[i] = (Fx, Fy)
            F = (Fx * xc[0] + Fy * yc[0], Fx * xc[1] + Fy * yc[1], Fz)
            M = (Mx * xc[0] + My * yc[0], Mx * xc[1] + My * yc[1], Mz)
            rc = (0.0, 0.0, -p[2])                   # contact point - wheel centre (upright)
            M = (M[0] + rc[1] * F[2] - rc[2] * F[1], M[1] + rc[2] * F[0] - rc[0] * F[2],
                 M[2] + rc[0] * F[1] - rc[1] * F[0])
            out.append((*F, *M))
        return out

"""Evaluation modes: MFeval's three-digit useMode, the file USE_MODE, and the two presets.

A :class:`Mode` is frozen and settled once, before any formula runs (STYLE §4: no mode
flags decided inside physics).  Spec §3.1 (useMode), §2.5 (file USE_MODE), §4 (presets).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import functools

from pac2002_ros.errors import ModelInputError

PRESETS = ('mfeval', 'pac2002')


@dataclass(frozen=True, slots=True)
class Mode:
    """How the steady-state formulas are evaluated.

    Attributes
    ----------
    limits : MFeval limit checks (useMode H = 1): input saturation to the file ranges (P10),
        phit·cos(alpha) (P4), the low-speed reductions (P5-P9) and the E <= 1 clamps.
    alpha_star : alpha* = tan(alpha)·sgn(Vx), gamma* = sin(gamma) (useMode T = 2, E15).
    turn_slip : turn-slip / spin factors zeta0..zeta8 active (useMode U = 2, §3.9).
    saturate : clamp alpha, gamma, kappa, Fz, p to the file ranges (P10).
    low_speed_slip : MFeval's low-speed scaling of kappa, alpha, phit below VXLOW (P5-P9).
    fade_offsets : multiply SHx, SVx, SHy, SVy, SVyk by w_s below VXLOW (E37, E47, E88).
    fade_moments : multiply t and Mzr by w_s below VXLOW (E100).
    clamp_E : clamp Ex, Ey, Et, Exa, Eyk, EHyphi to <= 1 (E39, E52, E65, E81, E90).
    clamp_G : clamp the combined-slip weights Gxa, Gyk to >= 0 (transient models) [R].
    combined : combined-slip weighting (file USE_MODE 4); False = uncombined (USE_MODE 3, §2.5).
    fx_on, fy_on : channel selection of file USE_MODE 0..2 (Fx/My and Fy/Mx/Mz).
    camber_scale : pac2002 preset: gamma·LGAX/LGAY/LGAZ in the camber terms (§4 #1).
    shy_turnslip : pac2002 preset: turn-slip lateral shift SHyphi in SHy (§4 #4, [S 66-70]).
    zeta23_phit : pac2002 preset: zeta2, zeta3 use the turn slip phit instead of spin (§4 #5).
    trail_lfzo : mfeval: pneumatic trail multiplied by LFZO (E99, §4 #8).
    s_fz0prime : pac2002 preset: SSZ2·Fy/Fz0' instead of Fy/FNOMIN (§4 #9).

    [R] pinned by test_transient_mode_clamps_combined_weights.
    """

    limits: bool = True
    alpha_star: bool = False
    turn_slip: bool = False
    saturate: bool = True
    low_speed_slip: bool = True
    fade_offsets: bool = True
    fade_moments: bool = True
    clamp_E: bool = True
    clamp_G: bool = False
    combined: bool = True
    fx_on: bool = True
    fy_on: bool = True
    camber_scale: bool = False
    shy_turnslip: bool = False
    zeta23_phit: bool = False
    trail_lfzo: bool = True
    s_fz0prime: bool = False
    preset: str = 'mfeval'

    @classmethod
    def from_code(cls, code: int | Mode, preset: str = 'mfeval') -> Mode:
        """Mode from MFeval's three-digit useMode ``HTU`` (spec §3.1) and a preset (§4)."""
        if isinstance(code, Mode):
            return code
        if isinstance(code, bool) or not isinstance(code, int) or not 100 <= code <= 999:
            raise ModelInputError(f'useMode must be a three-digit integer HTU, got {code!r}')
        if not isinstance(preset, str):
            raise ModelInputError(f'preset must be one of {PRESETS}, got {preset!r}')
        return cls._from_digits(code, preset)

    @classmethod
    @functools.cache
    def _from_digits(cls, code: int, preset: str) -> Mode:
        h, t, u = code // 100, (code // 10) % 10, code % 10
        for name, digit in (('hundreds (limits)', h), ('tens (alpha_star)', t),
                            ('units (turn slip)', u)):
            if digit not in (1, 2):
                raise ModelInputError(f'useMode {code}: {name} digit must be 1 or 2, got {digit}')
        limits = h == 1
        mode = cls(limits=limits, alpha_star=t == 2, turn_slip=u == 2, saturate=limits,
                   low_speed_slip=limits, fade_offsets=limits, fade_moments=limits,
                   clamp_E=limits)
        return mode.with_preset(preset)

    @classmethod
    def transient(cls, turn_slip: bool = False, preset: str = 'mfeval') -> Mode:
        """Mode used by the transient models (spec §5 intro, §4 #19); see ``_transient``."""
        if not isinstance(preset, str):
            raise ModelInputError(f'preset must be one of {PRESETS}, got {preset!r}')
        return cls._transient(bool(turn_slip), preset)

    @classmethod
    @functools.cache
    def _transient(cls, turn_slip: bool, preset: str) -> Mode:
        """Build the transient mode (spec §5 intro, §4 #19 ``low_speed = transient``).

        No input saturation and no MFeval low-speed slip scaling (the transient states handle
        standstill); offsets SHx, SVx, SHy, SVy, SVyk still fade below VXLOW so that a tyre at
        rest with zero deflection carries no force; t and Mzr are not faded (a deflected tyre
        at rest keeps its aligning moment); E <= 1 always; Gxa, Gyk >= 0, since with
        RCX1 > 1 the combined weight turns negative at large slip angles and would give the
        contact body a negative stiffness [R].

        [R] pinned by test_transient_mode_clamps_combined_weights.
        """
        mode = cls(limits=False, alpha_star=False, turn_slip=turn_slip, saturate=False,
                   low_speed_slip=False, fade_offsets=True, fade_moments=False, clamp_E=True,
                   clamp_G=True)
        return mode.with_preset(preset)

    def with_preset(self, preset: str) -> Mode:
        """Apply the PAC2002 flavour switches of spec §4 (``mfeval`` keeps the defaults)."""
        if preset not in PRESETS:
            raise ModelInputError(f'preset must be one of {PRESETS}, got {preset!r}')
        if preset == 'mfeval':
            return replace(self, camber_scale=False, shy_turnslip=False, zeta23_phit=False,
                           trail_lfzo=True, s_fz0prime=False, preset=preset)
        return replace(self, camber_scale=True, shy_turnslip=True, zeta23_phit=True,
                       trail_lfzo=False, s_fz0prime=True, clamp_E=True, preset=preset)

    def with_use_mode(self, use_mode: int) -> Mode:
        """Apply the channel part of a file USE_MODE (spec §2.5: last digit 0..4)."""
        if isinstance(use_mode, bool) or not isinstance(use_mode, int):
            raise ModelInputError(f'USE_MODE must be an integer, got {use_mode!r}')
        digit = abs(use_mode) % 10
        if digit > 4 and abs(use_mode) != 25:
            raise ModelInputError(f'USE_MODE {use_mode}: last digit must be 0..4')
        if abs(use_mode) == 25:
            digit = 4
        return replace(self, fx_on=digit in (1, 3, 4), fy_on=digit in (2, 3, 4),
                       combined=digit == 4)

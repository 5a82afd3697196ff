"""ISO metrics from a closed-loop log (dict of equal-length arrays: t, x, y, yaw, speed, ...).

Pure numpy.  Names carry units; every function returns a flat dict for the summary.
"""

from __future__ import annotations

import math

import numpy as np

Log = dict[str, np.ndarray]


def understeer(log: Log, wheelbase: float, mask: np.ndarray) -> dict[str, float]:
    """Understeer gradient K [rad/(m/s²)] (ISO 4138, single-track definition).

    ``δ = L/R + K·ay`` with R = V/r and ay = V·r: K is the slope of a least-squares line of
    δ - L·r/V over ay (road-wheel angle δ measured at the wheels).

    Parameters
    ----------
    log : dict
        Needs t, speed, yaw_rate, steer.
    wheelbase : float
        L [m].
    mask : ndarray of bool
        Samples to use.
    """
    V, r, d = log['speed'][mask], log['yaw_rate'][mask], log['steer'][mask]
    ok = V > 1.0
    V, r, d = V[ok], r[ok], d[ok]
    if len(V) < 10:
        return {'understeer_gradient_rad_per_mps2': math.nan}
    ay = V * r
    y = d - wheelbase * r / V
    K, c = np.polyfit(ay, y, 1)
    return {'understeer_gradient_rad_per_mps2': float(K),
            'understeer_gradient_deg_per_g': math.degrees(float(K)) * 9.81,
            'ay_range_mps2': float(ay.max() - ay.min()), 'ay_max_mps2': float(ay.max()),
            'fit_offset_rad': float(c)}


def understeer_levels(log: Log, wheelbase: float, ends: np.ndarray, window_s: float
                      ) -> dict[str, float]:
    """Understeer gradient from steady levels: means over the last `window_s` before `ends`.

    Parameters
    ----------
    log : dict
        Needs t, speed, yaw_rate, steer.
    wheelbase : float
        L [m].
    ends : ndarray
        End time of each steady level [s].
    window_s : float
        Averaging window [s].
    """
    t = log['t']
    ay, y = [], []
    for e in ends:
        m = (t > e - window_s) & (t <= e)
        V, r, d = log['speed'][m], log['yaw_rate'][m], log['steer'][m]
        ay.append(float(np.mean(V * r)))
        y.append(float(np.mean(d - wheelbase * r / V)))
    K, c = np.polyfit(ay, y, 1)
    out = {'understeer_gradient_rad_per_mps2': float(K),
           'understeer_gradient_deg_per_g': math.degrees(float(K)) * 9.81,
           'ay_max_mps2': max(ay), 'ay_min_mps2': min(ay), 'fit_offset_rad': float(c)}
    for i, (a, v) in enumerate(zip(ay, y, strict=True)):
        out[f'level{i}_ay_mps2'] = a
        out[f'level{i}_understeer_angle_rad'] = v
    return out


def step_response(log: Log, t50: float, window_s: float = 1.0) -> dict[str, float]:
    """ISO 7401 step steer: steady yaw rate, gain, response times, overshoot, settling.

    Parameters
    ----------
    log : dict
        Needs t, yaw_rate, steer, ay.
    t50 : float
        Time at which the steering reached 50 % of its step [s] (the time origin).
    window_s : float
        Final window taken as the steady state [s].
    """
    t, r, d, ay = log['t'], log['yaw_rate'], log['steer'], log['ay']
    end = t >= t[-1] - window_s
    r_ss, d_ss, ay_ss = float(np.mean(r[end])), float(np.mean(d[end])), float(np.mean(ay[end]))
    after = t >= t50
    out = {'yaw_rate_ss_radps': r_ss, 'steer_ss_rad': d_ss, 'ay_ss_mps2': ay_ss,
           'yaw_rate_gain_1ps': r_ss / d_ss if d_ss else math.nan}
    if r_ss == 0.0 or not after.any():
        return out
    rr = r[after] / r_ss
    ta = t[after]
    i90 = np.argmax(rr >= 0.9)
    ipk = int(np.argmax(rr))
    out.update({
        'response_time_s': float(ta[i90] - t50) if rr[i90] >= 0.9 else math.nan,
        'peak_response_time_s': float(ta[ipk] - t50),
        'overshoot': float(rr[ipk] - 1.0),
        'yaw_rate_std_final_radps': float(np.std(r[end])),
        # sustained oscillation: the yaw rate still swings in the final window
        'final_swing_frac': float((r[end].max() - r[end].min()) / abs(r_ss)),
    })
    return out


def lane_change(log: Log, px: np.ndarray, py: np.ndarray,
                lanes: list[tuple[float, float, float, float]], width: float
                ) -> dict[str, float]:
    """ISO 3888-1: peak lateral deviation from the centre line, lanes kept, peaks.

    Parameters
    ----------
    log : dict
        Needs x, y, yaw_rate, ay, steer.
    px, py : ndarray
        Centre line.
    lanes : list of (x0, x1, y_centre, lane_width)
        Coned sections.
    width : float
        Vehicle width [m].
    """
    x, y = log['x'], log['y']
    on = (x >= px[0]) & (x <= px[-1])
    dev = np.abs(y[on] - np.interp(x[on], px, py))
    worst = 0.0   # largest body-edge excursion beyond a lane boundary [m]
    for x0, x1, yc, w in lanes:
        m = (x >= x0) & (x <= x1)
        if m.any():
            worst = max(worst, float(np.max(np.abs(y[m] - yc) + 0.5 * width - 0.5 * w)))
    return {'peak_lateral_deviation_m': float(dev.max()) if dev.size else math.nan,
            'lanes_kept': float(worst <= 0.0), 'worst_lane_excess_m': worst,
            'ay_peak_mps2': float(np.max(np.abs(log['ay']))),
            'yaw_rate_peak_radps': float(np.max(np.abs(log['yaw_rate']))),
            'steer_peak_rad': float(np.max(np.abs(log['steer']))),
            'speed_exit_mps': float(log['speed'][-1])}


def braking(log: Log, t_brake: float, stop_speed: float) -> dict[str, float]:
    """Return stopping distance and time from brake onset, yaw and lateral drift at the stop.

    Parameters
    ----------
    log : dict
        Needs t, x, y, yaw, speed.
    t_brake : float
        Brake onset [s].
    stop_speed : float
        Speed that counts as stopped [m/s].
    """
    t, x, y, yaw, v = log['t'], log['x'], log['y'], log['yaw'], log['speed']
    i0 = int(np.searchsorted(t, t_brake))
    stopped = np.nonzero((t > t_brake) & (np.abs(v) < stop_speed))[0]
    i1 = int(stopped[0]) if stopped.size else len(t) - 1
    return {'stopping_distance_m': float(math.hypot(x[i1] - x[i0], y[i1] - y[i0])),
            'stopping_time_s': float(t[i1] - t[i0]), 'stopped': float(stopped.size > 0),
            'yaw_at_stop_rad': float(yaw[i1] - yaw[i0]),
            'lateral_drift_m': float(y[i1] - y[i0]),
            'mean_decel_mps2': float((v[i0] - v[i1]) / max(t[i1] - t[i0], 1e-9))}


def creep(log: Log, settle_s: float) -> dict[str, float]:
    """Creep distance of the CG after `settle_s` [s], peak speed then, first-half vs last-half.

    Parameters
    ----------
    log : dict
        Needs t, x, y, speed.
    settle_s : float
        Settling time excluded [s].
    """
    t, x, y, v = log['t'], log['x'], log['y'], log['speed']
    m = t >= settle_s
    xs, ys, vs = x[m], y[m], v[m]
    half = len(vs) // 2
    return {'creep_distance_m': float(math.hypot(xs[-1] - xs[0], ys[-1] - ys[0])),
            'creep_window_s': float(t[-1] - t[m][0]),
            'speed_max_after_settle_mps': float(np.max(np.abs(vs))),
            'speed_max_first_half_mps': float(np.max(np.abs(vs[:half]))),
            'speed_max_second_half_mps': float(np.max(np.abs(vs[half:]))),
            'roll_back_m': float(x[m][0] - x[0])}


def launch(log: Log, t_go: float) -> dict[str, float]:
    """Return the times to 50 and 100 km/h after release, distance, peak acceleration.

    Parameters
    ----------
    log : dict
        Needs t, x, speed, ax.
    t_go : float
        Release time [s].
    """
    t, v = log['t'], log['speed']
    out = {'distance_m': float(log['x'][-1] - log['x'][0]), 'speed_end_mps': float(v[-1]),
           'ax_peak_mps2': float(np.max(log['ax']))}
    for kmh in (50, 100):
        hit = np.nonzero(v >= kmh / 3.6)[0]
        out[f'time_to_{kmh}kmh_s'] = float(t[hit[0]] - t_go) if hit.size else math.nan
    return out


def coast(log: Log, t0: float) -> dict[str, float]:
    """Mean deceleration after `t0` [s] (a line fitted to the speed).

    Parameters
    ----------
    log : dict
        Needs t, speed.
    t0 : float
        Start of the fit [s].
    """
    m = log['t'] >= t0
    a, _ = np.polyfit(log['t'][m], log['speed'][m], 1)
    return {'mean_accel_mps2': float(a), 'speed_mean_mps': float(np.mean(log['speed'][m]))}

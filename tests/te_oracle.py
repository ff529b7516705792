"""An independent oracle of the minimum running time: the equations of motion integrated by scipy.

Written from the physics, not from the kernel: no fixed time step, no planner, no packed tables.
The fastest run of a subsection at constant braking rate ``b`` is

* full effort, ``dv/dt = min(a_max, (F(v) - R(v) - G(s)) / (k1 m))``, integrated by ``solve_ivp``
  (RK45, tight tolerances) with events where the speed reaches the limit, where it meets a braking
  curve and where a limit or gradient piece starts (the right-hand side changes there);
* holding at the limit (constant speed) while the effort suffices, else full effort again;
* braking at ``b`` along the lowest braking curve ``v^2 = v_j^2 + 2 b (x_j - s)`` of every lower
  limit ahead (``x_j``, ``v_j``) and of the stop (``L``, 0): these parabolas are parallel in v^2,
  so the one first met is followed to its target.

F(v) is the effort curve (linear between its points, constant beyond its ends), R(v) = A cos(atan g)
+ B v + C v^2 and G = m g_n g cos(atan g) on the gradient g.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

G_N = 9.80665  # [m/s^2]


def piece_at(starts, values, s):
    """The value of the piece holding position ``s`` (pieces start at ``starts``)."""
    i = int(np.searchsorted(starts, s, side="right")) - 1
    return float(values[max(i, 0)])


def minimum_running_time_s(section, mass_kg, rot_factor, effort, davis, brake_m_s2, accel_max_m_s2=math.inf,
                           v_max_m_s=math.inf):
    """Minimum running time of ``section`` (a ``fastrail.track.Section``: only its limit and gradient
    pieces and length are read) [s].

    ``effort`` (speeds [m/s], forces [N]) of the curve, ``davis`` (A [N], B [N s/m], C [N s^2/m^2]).
    """
    speeds, forces = (np.asarray(x, dtype=float) for x in effort)
    a_n, b_n, c_n = davis
    meff = rot_factor * mass_kg
    length = float(section.length_m)
    lim_x = np.asarray(section.limit_x_m, dtype=float)
    lim_v = np.minimum(np.asarray(section.limit_v_m_s, dtype=float), v_max_m_s)
    grd_x, grd = np.asarray(section.grade_x_m, dtype=float), np.asarray(section.grade, dtype=float)
    # braking targets: every limit drop, and the stop
    targets = [(float(lim_x[i]), float(lim_v[i])) for i in range(1, lim_x.size) if lim_v[i] < lim_v[i - 1]]
    targets.append((length, 0.0))
    boundaries = np.unique(np.concatenate([lim_x, grd_x, [length]]))

    def limit(s):
        return piece_at(lim_x, lim_v, s)

    def curve_v2(s):
        """(v^2 of the lowest braking curve at s, its target)."""
        best, tgt = math.inf, None
        for x, v in targets:
            if x > s + 1e-9:
                e = v * v + 2.0 * brake_m_s2 * (x - s)
                if e < best:
                    best, tgt = e, (x, v)
        return best, tgt

    def net_force(s, v):
        g = piece_at(grd_x, grd, s)
        cos_g = 1.0 / math.sqrt(1.0 + g * g)
        return float(np.interp(v, speeds, forces)) - (a_n * cos_g + b_n * v + c_n * v * v) - mass_kg * G_N * g * cos_g

    s, v, t = 0.0, 0.0, 0.0
    for _ in range(100000):
        if s >= length - 1e-6:
            return t
        e_b, (x_t, v_t) = curve_v2(s)
        if v * v >= e_b - 1e-9:  # on the braking curve: brake to its target
            t += (v - v_t) / brake_m_s2
            s, v = x_t, v_t
            continue
        v_lim = limit(s)
        x_next = float(boundaries[np.searchsorted(boundaries, s + 1e-9, side="right")])
        if v >= v_lim - 1e-9 and net_force(s, v_lim) >= 0.0:
            # hold the limit up to the next piece or to where the braking curve comes down to it
            x_end = x_next
            for x, vj in targets:
                if x > s + 1e-9 and vj < v_lim:
                    x_end = min(x_end, x - (v_lim * v_lim - vj * vj) / (2.0 * brake_m_s2))
            x_end = max(x_end, s)
            t += (x_end - s) / v_lim
            s, v = x_end, v_lim
            if x_end < x_next - 1e-9:
                v = v_lim * (1.0 + 1e-12)  # on the braking curve now
            continue
        # full effort within the comfort limit, until the limit, a braking curve or the next piece
        def rhs(_t, y):
            return [y[1], min(accel_max_m_s2, net_force(min(y[0], x_next - 1e-9), y[1]) / meff)]

        def at_limit(_t, y):
            return y[1] - v_lim
        at_limit.terminal, at_limit.direction = True, 1.0

        def at_curve(_t, y):
            return y[1] * y[1] - curve_v2(min(y[0], x_next - 1e-9))[0]
        at_curve.terminal, at_curve.direction = True, 1.0

        def at_piece(_t, y):
            return y[0] - x_next
        at_piece.terminal, at_piece.direction = True, 1.0

        sol = solve_ivp(rhs, (0.0, 1e5), [s, v], events=(at_limit, at_curve, at_piece), rtol=1e-10, atol=1e-9,
                        max_step=5.0)
        if sol.status != 1:
            raise RuntimeError(f"oracle: the train stalls at {s:.1f} m")
        # the event that ended the phase
        t_ev = min(te[0] for te in sol.t_events if te.size)
        for k, te in enumerate(sol.t_events):
            if te.size and te[0] == t_ev:
                y = sol.y_events[k][0]
                s, v = float(y[0]), float(y[1])
                if k == 0:
                    v = v_lim
                elif k == 2:
                    s = x_next
                break
        t += t_ev
    raise RuntimeError("oracle: too many phases")

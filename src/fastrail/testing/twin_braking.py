"""Plain-Python twin of ``kernels.braking``: braking curves from the real brake, their crossing and the
chord the planner brakes along (the ``"curve"`` braking method).

Written from the physics of the brake (not from the packed record): the brake gives at most
F_cap = brake_decel * k1 m, and an all-electric brake (no friction brake) at most its force cap and
P_regen / v. Each target's curve is v^2 over the distance before it, integrated backward by RK4 in
v^2 on a 1 m grid, d(v^2)/d(-s) = 2 (q F_b(v) + R(v) + G(s)) / (k1 m); linear in v^2 between nodes.
"""

import math

from ..errors import FastrailError
# the shoot's resolution (step, trial coasts, halvings, the fastest trial) is the kernel's: tuning, not physics
from ..kernels.coasting import (SHOOT_DX_M, SHOOT_EDGE_HALVINGS, SHOOT_HALVINGS, SHOOT_R_TOP, SHOOT_SCAN,
                                SHOOT_TRIALS)
from ..vehicles.components import GRAVITY_M_S2

GRID_M = 1.0
NO_CURVE_W = 1e300
V_TOP_MARGIN = 1.05
ON_CURVE_REL_TOL = 1e-4
V_FLOOR_M_S = 1.0  # the slowest a coast ahead of a descent may run (DescentLocus)
FOOT_W_MARGIN = 1e-4  # a descent's foot is a target this share of v^2 below its limit


def descent_feet(section, train):
    """(x, v) of the foot of every steep descent: the end of a run of gradient pieces on each of which a
    train coasting at the lowest limit over the piece (or its top speed) still speeds up -- the downhill
    force larger than the running resistance -- with v the lowest such limit over the run (FOOT_W_MARGIN
    of v^2 below it). None at the stop or within 1 m of a braking target."""
    xs = [float(x) for x in section.grade_x_m] + [float(section.length_m)]
    limits = list(zip([float(x) for x in section.limit_x_m], [float(v) for v in section.limit_v_m_s]))
    mass_g = train.mass_kg * GRAVITY_M_S2
    feet, run_v = [], math.inf
    for i, grade in enumerate(float(g) for g in section.grade):
        x0, x1 = xs[i], xs[i + 1]
        steep = False
        if x1 > x0:
            ends = [x for x, _ in limits[1:]] + [math.inf]
            v_l = min([train.speed_max_m_s] + [v for (x, v), end in zip(limits, ends) if x < x1 and end > x0])
            cos_g = 1.0 / math.sqrt(1.0 + grade * grade)
            steep = train.resistance_n(v_l, cos_g) + mass_g * grade * cos_g < 0.0
            if steep:
                run_v = min(run_v, v_l)
        last = i + 1 == len(section.grade)
        if math.isfinite(run_v) and (not steep or last):
            x_foot = x1 if steep else x0
            if x_foot < float(section.length_m) - 1.0 and all(abs(float(x) - x_foot) > 1.0 for x in section.target_x_m):
                feet.append((x_foot, run_v * math.sqrt(1.0 - FOOT_W_MARGIN)))
            run_v = math.inf
    return feet


class EcoTargets:
    """A section as the eco family sees it: its braking targets and the foot of every steep descent
    (``foot``), in order, the stop last."""

    def __init__(self, section, train):
        self._section = section
        targets = [(float(x), float(v), False) for x, v in zip(section.target_x_m[:-1], section.target_v_m_s[:-1])]
        targets += [(x, v, True) for x, v in descent_feet(section, train)]
        targets.sort(key=lambda t: t[0])
        self.target_x_m = [t[0] for t in targets] + [float(section.target_x_m[-1])]
        self.target_v_m_s = [t[1] for t in targets] + [float(section.target_v_m_s[-1])]
        self.foot = [t[2] for t in targets] + [False]

    def __getattr__(self, name):
        return getattr(self._section, name)


def brake_caps(vehicle, effective_mass_kg):
    """(force cap [N], power cap [W]) of the vehicle's brake at the wheel."""
    ev = vehicle.as_electric() if hasattr(vehicle, "as_electric") else vehicle
    friction = getattr(ev, "friction_brake", True)
    brake = ev.brake_decel_m_s2 * effective_mass_kg
    if friction:
        return brake, math.inf
    f_reg = math.inf if ev.regen_force_max_n is None else ev.regen_force_max_n
    p_reg = math.inf if ev.regen_power_max_w is None else ev.regen_power_max_w
    return min(brake, f_reg), p_reg


HOLD_MARGIN = 1e-3  # a lowered limit lies this share below the speed the full brake just holds


class HeldSection:
    """A section as the planner sees it where the brake cannot hold the limit on a descent: there the
    limit is the speed the full brake holds (less HOLD_MARGIN), a limit drop with its own target."""

    def __init__(self, section, limit_x, limit_v):
        self._section = section
        self.limit_x_m, self.limit_v_m_s = limit_x, limit_v
        drops = [i for i in range(1, len(limit_v)) if limit_v[i] < limit_v[i - 1]]
        self.target_x_m = [limit_x[i] for i in drops] + [float(section.length_m)]
        self.target_v_m_s = [limit_v[i] for i in drops] + [float(section.target_v_m_s[-1])]

    def __getattr__(self, name):
        return getattr(self._section, name)


def held_section(vehicle, section, q, train):
    """``section``, or a :class:`HeldSection` where the full brake holds a descent only below its limit.

    Walks every piece where neither the limit nor the gradient changes; on a descent where brake,
    resistance and gradient leave a net force that speeds the train up at the limit but slows it at
    rest, the held speed is found by bisection on that net force."""
    f_cap, p_cap = brake_caps(vehicle, train.effective_mass_kg)

    def net_n(v, grade):
        cos_g = 1.0 / math.sqrt(1.0 + grade * grade)
        brake = f_cap if v * f_cap <= p_cap else p_cap / v
        return q * brake + train.resistance_n(v, cos_g) + train.mass_kg * GRAVITY_M_S2 * grade * cos_g

    starts = sorted({float(x) for x in section.limit_x_m} | {float(x) for x in section.grade_x_m})
    limit_x, limit_v, changed = [], [], False
    for x in starts:
        v = [float(lv) for lx, lv in zip(section.limit_x_m, section.limit_v_m_s) if lx <= x][-1]
        g = [float(gg) for gx, gg in zip(section.grade_x_m, section.grade) if gx <= x][-1]
        if g < 0.0 and net_n(v, g) <= 0.0 < net_n(0.0, g):
            lo, hi = 0.0, v  # net force > 0 at lo, <= 0 at hi
            while hi - lo > 1e-12:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if net_n(mid, g) > 0.0 else (lo, mid)
            v, changed = lo * (1.0 - HOLD_MARGIN), True
        if not limit_v or v != limit_v[-1]:
            limit_x.append(x)
            limit_v.append(v)
    return HeldSection(section, limit_x, limit_v) if changed else section


class BrakingCurves:
    """Every braking target's curve of one section, for one vehicle body and braking factor q."""

    coasting = False  # a brake of zero: the coasting curves of the eco family

    def __init__(self, vehicle, section, q, train):
        self.h = GRID_M
        self.inv_h = 1.0 / self.h
        self.f_cap, self.p_cap = brake_caps(vehicle, train.effective_mass_kg)
        self.q = float(q)
        self.train = train
        self.grade_x = [float(x) for x in section.grade_x_m]
        self.grade = [float(g) for g in section.grade]
        self.limit_x = [float(x) for x in section.limit_x_m]
        self.limit_v = [float(v) for v in section.limit_v_m_s]
        v_top = max(max(self.limit_v), float(section.v_start_m_s))
        self.curves = []
        feet = getattr(section, "foot", [False] * len(section.target_x_m))
        for x, v, foot in zip(section.target_x_m, section.target_v_m_s, feet):
            # a descent's foot (the eco family's coasting target) has no braking curve: its one node
            cap = 1 if foot else int(math.floor(max(float(x), 0.0) / self.h)) + 3
            self.curves.append(self._integrate(float(x), float(v), v_top, cap, section))

    def decel_m_s2(self, v, f_grad, cos_g):
        t = self.train
        f_b = self.f_cap if v * self.f_cap <= self.p_cap else self.p_cap / v
        # summed in the kernel's order (the twin equals it to rounding)
        return (self.q * f_b + t.davis_a_n * cos_g + t.davis_b_n_s_m * v + t.davis_c_n_s2_m2 * v * v
                + f_grad) * (1.0 / t.effective_mass_kg)

    def _limit_at(self, x):
        i = 0
        while i + 1 < len(self.limit_x) and self.limit_x[i + 1] <= x:
            i += 1
        return self.limit_v[i]

    def _integrate(self, x_end, v_end, v_top, cap, section, stride=1):
        """The curve backward from (x_end, v_end). With ``stride`` > 1 one RK4 step spans that many cells where no gradient
        piece starts inside them, the nodes between linear in v^2."""
        h = self.h
        w = v_end * v_end
        out = [w]
        w_stop = (V_TOP_MARGIN * v_top) ** 2
        gx, gg = self.grade_x, self.grade
        i_g = 0
        while i_g + 1 < len(gx) and gx[i_g + 1] < x_end:
            i_g += 1
        p = x_end
        mass_g = self.train.mass_kg * GRAVITY_M_S2
        while len(out) < cap:
            n = len(out)
            m = min(stride, cap - n)
            if m > 1 and i_g > 0 and gx[i_g] > x_end - (n + m - 1) * h:
                m = 1  # a gradient piece starts inside: cell by cell
            p_cell = x_end - (n + m - 1) * h
            w_prev = w
            weak = False
            while p > p_cell:
                lo = max(p_cell, gx[i_g]) if i_g > 0 else p_cell
                g = gg[i_g]
                cos_g = 1.0 / math.sqrt(1.0 + g * g)
                f_grad = mass_g * g * cos_g
                span = p - lo
                k1 = 2.0 * self.decel_m_s2(math.sqrt(w), f_grad, cos_g)
                if k1 <= 0.0 and (w <= 0.0 or self.decel_m_s2(0.0, f_grad, cos_g) <= 0.0):
                    weak = True  # no speed the brake holds here; below the curve's, the curve is followed
                    break
                w2 = max(w + 0.5 * span * k1, 0.0)
                k2 = 2.0 * self.decel_m_s2(math.sqrt(w2), f_grad, cos_g)
                w3 = max(w + 0.5 * span * k2, 0.0)
                k3 = 2.0 * self.decel_m_s2(math.sqrt(w3), f_grad, cos_g)
                w4 = max(w + span * k3, 0.0)
                k4 = 2.0 * self.decel_m_s2(math.sqrt(w4), f_grad, cos_g)
                w = w + span * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
                p = lo
                if i_g > 0 and p <= gx[i_g]:
                    i_g -= 1
            if weak:
                v = math.sqrt(w)
                if v <= self._limit_at(max(p, 0.0)) + 1e-9:
                    if self.coasting:
                        break  # coasting cannot slow the train here: the curve ends, braking governs
                    raise FastrailError(f"{section.origin} - {section.destination}: the brake cannot hold the train at "
                                        f"{v:.2f} m/s on the grade {gg[i_g]:+.4f} at {p:.0f} m")
                out.append(NO_CURVE_W)
                break
            out.extend(w_prev + (w - w_prev) * (i / m) for i in range(1, m))
            out.append(w)
            if w > w_stop or p_cell < 0.0:
                break
        return out

    # --- lookups along one target's curve (index j, target at x_j)
    def w_at(self, j, xj, s):
        """v^2 of curve j at s (NO_CURVE_W before its start)."""
        c = self.curves[j]
        kf = (xj - s) * self.inv_h
        if kf < 0.0:
            kf = 0.0
        k = int(kf)
        if k >= len(c) - 1:
            return NO_CURVE_W
        return c[k] + (c[k + 1] - c[k]) * (kf - k)

    def crossing_s(self, j, s, v, a, tau_max, xj, vj, wall=False):
        """When the phase (s, v, a) meets curve j within tau_max (inf if not): the first sign change of
        the gap in v^2, linear between nodes."""
        c = self.curves[j]
        n, h = len(c), self.h
        v2 = v * v
        w_here = self.w_at(j, xj, s)
        g_prev = w_here - v2
        if g_prev <= 0.0:
            # a coasting curve is met only from below (a train above one cannot coast along it)
            if self.coasting and not wall and v2 - w_here > (w_here - vj * vj) * ON_CURVE_REL_TOL:
                return math.inf
            return 0.0 if v > vj else math.inf
        if a < 0.0 and v + a * tau_max < 0.0:
            reach = -v2 / (2.0 * a)
        else:
            reach = v * tau_max + 0.5 * a * tau_max * tau_max
        x_end = min(s + reach, xj)
        x_first = xj - (n - 1) * h
        if x_end < x_first:
            return math.inf
        if max(v2, v2 + 2.0 * a * (x_end - s)) < self.w_at(j, xj, x_end):
            return math.inf
        k = int((xj - s) * self.inv_h)
        x_prev = s
        if k >= n - 1:
            k = n - 1
            x_prev = x_first
            g_prev = c[k] - (v2 + 2.0 * a * (x_prev - s))
            if g_prev <= 0.0:
                # a coasting curve's first node is where coasting stops slowing the train, not a wall
                return math.inf if self.coasting and not wall else _time_to(v, a, x_prev - s)
            k -= 1
        while k >= 0:
            xn = xj - k * h
            last = xn >= x_end
            if last:
                xn = x_end
                gn = self.w_at(j, xj, xn) - (v2 + 2.0 * a * (xn - s))
            else:
                gn = c[k] - (v2 + 2.0 * a * (xn - s))
            if xn > x_prev:
                if gn <= 0.0:
                    return _time_to(v, a, x_prev + (xn - x_prev) * g_prev / (g_prev - gn) - s)
                x_prev, g_prev = xn, gn
            if last:
                break
            k -= 1
        return math.inf

    def chord_decel_m_s2(self, j, s, v, tau, xj, vj):
        """Deceleration of the phase that ends on curve j after tau (or at the target, if sooner)."""
        c = self.curves[j]
        n, h = len(c), self.h
        dx = xj - s
        if 2.0 * dx <= tau * (v + vj):
            return (v * v - vj * vj) / (2.0 * dx)
        k = min(int(dx * self.inv_h), n - 1)
        x_prev, w_prev = s, self.w_at(j, xj, s)
        xn, wn = xj, vj * vj
        while k >= 0:
            xn, wn = xj - k * h, c[k]
            if xn > x_prev:
                lhs = 2.0 * (xn - s) / tau - v
                if lhs >= 0.0 and lhs * lhs >= wn:
                    break
                x_prev, w_prev = xn, wn
            k -= 1
        dk = 0.0 if xn <= x_prev or w_prev >= NO_CURVE_W else (w_prev - wn) / (2.0 * (xn - x_prev))
        cc = wn + 2.0 * dk * (xn - s)
        b_half = 0.5 * (v * tau - 0.5 * dk * tau * tau)
        disc = b_half * b_half - 0.25 * (v * v - cc) * tau * tau
        u = b_half + math.sqrt(max(disc, 0.0))
        return (v - (2.0 * u / tau - v)) / tau


def _time_to(v, a, d):
    if d <= 0.0:
        return 0.0
    disc = v * v + 2.0 * a * d
    if disc < 0.0:
        return math.inf
    den = v + math.sqrt(disc)
    return math.inf if den <= 0.0 else 2.0 * d / den


def drop_brake_speed_m_s(v_price_m_s, v_hold_m_s, train):
    """The speed at which a train that starts coasting at ``v_hold_m_s`` brakes into a limit drop, at the
    time price psi(v_price) = v^2 R'(v) of the hold speed ``v_price_m_s`` (0: it never brakes).

    Pontryagin on level track (Howlett, Pudney): along a coast the adjoint q of the speed obeys
    q R(v) / v - lambda / v = const, with q = -v where coasting starts and q = 0 where braking starts,
    so W = lambda V / (lambda + V R(V)); lambda = psi(v_price)."""
    a, b, c = train.davis_a_n, train.davis_b_n_s_m, train.davis_c_n_s2_m2
    price_w = v_price_m_s ** 2 * (b + 2.0 * c * v_price_m_s)
    if price_w <= 0.0 or v_hold_m_s <= 0.0:
        return 0.0
    return price_w * v_hold_m_s / (price_w + v_hold_m_s * (a + b * v_hold_m_s + c * v_hold_m_s ** 2))


class CoastingCurves(BrakingCurves):
    """The eco family's coasting curve of every limit drop of one section (none for the stop):
    resistance and gradient only, backward from (x_drop, v_limit_after) -- or, where the run's coast-to-
    brake speed (:func:`drop_brake_speed_m_s`) lies above the limit, from the first node of the drop's
    braking curve (``braking``) at or above that speed; ``end_x``, ``end_v``: where each curve ends. A
    curve ends where coasting cannot slow the train (a descent at least as steep as the coasting
    equilibrium). A steep descent's foot gets the locus of its coasting points instead
    (:class:`DescentLocus`), ending at its point nearest the descent."""

    coasting = True

    def __init__(self, vehicle, section, train, braking, v_price_m_s, v_hold_m_s):
        super().__init__(vehicle, section, 0.0, train)
        self.f_cap, self.p_cap = 0.0, 0.0
        v_top = max(max(self.limit_v), float(section.v_start_m_s))
        xs, vs = list(section.target_x_m), list(section.target_v_m_s)
        feet = getattr(section, "foot", [False] * len(xs))
        self.curves, self.end_x, self.end_v = [], [], []
        for j, (x, v) in enumerate(zip(xs, vs)):
            x, v = float(x), float(v)
            if j < len(xs) - 1 and not feet[j]:
                v_limit = self.limit_v[max(i for i, lx in enumerate(self.limit_x) if i == 0 or lx < x)]
                w_switch = drop_brake_speed_m_s(v_price_m_s, min(v_hold_m_s, v_limit), train)
                if w_switch > v:
                    for k, w in enumerate(braking.curves[j][1:], start=1):
                        if w >= NO_CURVE_W:
                            break
                        if w >= w_switch * w_switch:
                            x, v = x - k * self.h, math.sqrt(w)
                            break
            if j < len(xs) - 1 and feet[j]:
                # ahead of a steep descent: the locus of its coasting points at this price
                x_lo = float(xs[j - 1]) if j > 0 else 0.0
                locus = DescentLocus(self, v_price_m_s, v_hold_m_s, x_lo, float(xs[j + 1]))
                nodes, x_end, v_end = locus.nodes(x, v)
                self.end_x.append(x_end)
                self.end_v.append(v_end)
                self.curves.append(nodes)
                continue
            self.end_x.append(x)
            self.end_v.append(v)
            cap = int(math.floor(max(float(xs[j]), 0.0) / self.h)) + 3
            # a curve that ends on the braking curve reaches up to the highest limit before it only (a
            # powered train meets it at or below), RK4 over 32 cells (kernels.coasting.MOVED_STRIDE)
            top, stride = v_top, 1
            if x != float(xs[j]):
                stride = 32
                top = max(lv for i, (lx, lv) in enumerate(zip(self.limit_x, self.limit_v)) if i == 0 or lx < x)
            self.curves.append([] if j == len(xs) - 1 else self._integrate(x, v, top, cap, section, stride))




class DescentLocus:
    """The eco family's coasting points ahead of a steep descent, from Pontryagin's conditions
    (Khmelnitsky 2000; Howlett, Pudney, Vu 2009) at the time price lambda = psi(v_price), psi(v) = v^2 R'(v).

    Along a coast the adjoint eta obeys d(eta)/dx = (eta psi(v) - lambda) / (k1 m v^3). A coast starts
    where full power or a hold ends (eta = 1) and ends either where it reaches the limit on the descent
    and the brake takes over (eta = 0: a brake that recovers nothing) or, leaving the foot below the
    limit, where it is back at the hold speed (eta = 1). The coasts are ordered by their (virtual) speed
    r at the foot; the start of each of SHOOT_TRIALS of them, from the slowest to the fastest that still
    passes the limit on the descent, is a point of the locus, v^2 linear between them on the curve grid.
    A train under power or holding its speed that meets the locus from below starts to coast.
    Explicit midpoint steps of SHOOT_DX_M, in the kernel's order of operations."""

    def __init__(self, curves, v_price_m_s, v_hold_m_s, x_lo, x_hi):
        t = curves.train
        self.curves, self.train = curves, t
        self.lam = v_price_m_s * v_price_m_s * (t.davis_b_n_s_m + 2.0 * t.davis_c_n_s2_m2 * v_price_m_s)
        self.v_hold, self.x_lo, self.x_hi = v_hold_m_s, x_lo, x_hi
        self.mass_g = t.mass_kg * GRAVITY_M_S2

    def accel(self, v, g):
        """Coasting acceleration at speed v on the gradient g."""
        cos_g = 1.0 / math.sqrt(1.0 + g * g)
        return -self.curves.decel_m_s2(v, self.mass_g * g * cos_g, cos_g)

    def rates(self, v):
        """(alpha, beta) of d(eta)/dx = alpha eta - beta at speed v."""
        t = self.train
        inv = (1.0 / t.effective_mass_kg) / (v * v * v)
        return v * v * (t.davis_b_n_s_m + 2.0 * t.davis_c_n_s2_m2 * v) * inv, self.lam * inv

    def step_ahead(self, x):
        """(gradient, step, end) of a forward step of SHOOT_DX_M from x, cut where a piece starts."""
        gx = self.curves.grade_x
        i = max(k for k in range(len(gx)) if k == 0 or gx[k] <= x)
        x_new = x + SHOOT_DX_M
        if i + 1 < len(gx) and gx[i + 1] < x_new:
            return self.curves.grade[i], gx[i + 1] - x, gx[i + 1]
        return self.curves.grade[i], SHOOT_DX_M, x_new

    def step_behind(self, x):
        """(gradient, step, end) of a backward step of SHOOT_DX_M from x, cut where the piece behind
        starts or at x_lo."""
        gx = self.curves.grade_x
        i = max(k for k in range(len(gx)) if k == 0 or gx[k] < x)
        lo = max(gx[i], self.x_lo) if i > 0 else self.x_lo
        x_new = x - SHOOT_DX_M
        if x_new < lo:
            return self.curves.grade[i], x - lo, lo
        return self.curves.grade[i], SHOOT_DX_M, x_new

    def eta_after_foot(self, x, r, v_post):
        """eta at the foot of a coast leaving it at r that is back at v_post (eta = 1) before x_hi; eta is
        affine along it, eta(x) = A eta(foot) - B. None if it is not back in time."""
        w, a_m, b_m = r * r, 1.0, 0.0
        while x < self.x_hi:
            g, h, x_new = self.step_ahead(x)
            w_mid = w + self.accel(math.sqrt(w), g) * h
            if w_mid <= V_FLOOR_M_S * V_FLOOR_M_S:
                return None
            v_mid = math.sqrt(w_mid)
            w_new = w + 2.0 * self.accel(v_mid, g) * h
            al, be = self.rates(v_mid)
            if w_new <= v_post * v_post:
                f = (w - v_post * v_post) / (w - w_new)
                a_m += al * a_m * f * h
                b_m += (al * b_m + be) * f * h
                return (1.0 + b_m) / a_m
            a_m += al * a_m * h
            b_m += (al * b_m + be) * h
            w, x = w_new, x_new
        return None

    def start_back(self, x, v, eta):
        """(x, v) where the coast ending at (x, v) with adjoint eta starts (eta reaches 1, followed
        backward); None where it would start faster than the train may run there, where coasting speeds
        the train up, below the floor, or before x_lo."""
        w = v * v
        if eta >= 1.0:
            return None
        while x > self.x_lo:
            g, h, x_new = self.step_behind(x)
            a0 = self.accel(v, g)
            w_mid = w - a0 * h
            if w_mid <= V_FLOOR_M_S * V_FLOOR_M_S:
                return None
            v_mid = math.sqrt(w_mid)
            w_new = w - 2.0 * self.accel(v_mid, g) * h
            if w_new <= V_FLOOR_M_S * V_FLOOR_M_S:
                return None
            al, be = self.rates(v_mid)
            eta_new = eta - (al * eta - be) * h
            if eta_new >= 1.0 and a0 >= 0.0:
                return None  # it would start where coasting speeds the train up: the family rolls there
            f = (1.0 - eta) / (eta_new - eta) if eta_new >= 1.0 else 1.0
            x_a, w_a = x - f * h, w + f * (w_new - w)
            v_limit = self.curves._limit_at(x_a)
            if w_a > v_limit * v_limit:
                return None  # above the limit: no train's coast
            if eta_new >= 1.0 or (a0 < 0.0 and w_a > self.v_hold * self.v_hold):
                # (above the hold speed where coasting slows the train, it started faster still)
                return None if w_a > self.v_hold * self.v_hold else (x_a, math.sqrt(w_a))
            eta, w = eta_new, w_new
            v, x = math.sqrt(w), x_new
        return None

    def limit_crossing(self, r, x_foot, v_t):
        """Where the coast whose unconstrained speed at the foot would be r (above v_t) passes the limit,
        followed backward; None where it is still above it off the descent."""
        x, w, wt = x_foot, r * r, v_t * v_t
        while x > self.x_lo:
            g, h, x_new = self.step_behind(x)
            a0 = self.accel(math.sqrt(w), g)
            if a0 <= 0.0:
                return None
            w_mid = w - a0 * h
            if w_mid <= wt:
                return x - (w - wt) / (2.0 * a0)  # within the first half step
            w_new = w - 2.0 * self.accel(math.sqrt(w_mid), g) * h
            if w_new <= wt:
                return x - h * (w - wt) / (w - w_new)
            w, x = w_new, x_new
        return None

    def coast_start(self, r, x_foot, v_t, v_post):
        """(x, v) where the coast with the (virtual) foot speed r starts, or None."""
        if r <= v_t:
            if r <= v_post:
                return None
            eta = self.eta_after_foot(x_foot, r, v_post)
            return None if eta is None else self.start_back(x_foot, r, eta)
        c = self.limit_crossing(r, x_foot, v_t)
        return None if c is None else self.start_back(c, v_t, 0.0)

    def band_edge(self, good, bad, x_foot, v_t, v_post):
        """The last r from ``good`` toward ``bad`` whose coast has a start, by bisection."""
        for _ in range(SHOOT_EDGE_HALVINGS):
            mid = 0.5 * (good + bad)
            if self.coast_start(mid, x_foot, v_t, v_post) is None:
                bad = mid
            else:
                good = mid
        return good

    def nodes(self, x_foot, v_t):
        """(v^2 at the nodes x_end - k h, x_end, v_end) of the locus; ([], x_foot, v_t) where fewer than
        two coasts meet the conditions."""
        if self.lam <= 0.0 or self.v_hold <= 0.0:
            return [], x_foot, v_t
        v_post = min(self.v_hold, self.curves._limit_at(x_foot))
        r_lo = min(v_post, v_t) * (1.0 + 1e-9)
        lo, hi = v_t, SHOOT_R_TOP * v_t
        if self.limit_crossing(hi, x_foot, v_t) is not None:
            lo = hi
        else:
            for _ in range(SHOOT_HALVINGS):
                mid = 0.5 * (lo + hi)
                if self.limit_crossing(mid, x_foot, v_t) is None:
                    hi = mid
                else:
                    lo = mid
        r_hi = lo
        # the band of r whose coasts start where the train may be powered: scanned, its edges bisected
        scan = [r_lo + (r_hi - r_lo) * n / (SHOOT_SCAN - 1) for n in range(SHOOT_SCAN)]
        valid = [n for n, r in enumerate(scan) if self.coast_start(r, x_foot, v_t, v_post) is not None]
        if not valid:
            return [], x_foot, v_t
        i0, i1 = valid[0], valid[-1]
        r_a, r_b = scan[i0], scan[i1]
        if i0 > 0:
            r_a = self.band_edge(r_a, scan[i0 - 1], x_foot, v_t, v_post)
        if i1 < SHOOT_SCAN - 1:
            r_b = self.band_edge(r_b, scan[i1 + 1], x_foot, v_t, v_post)
        points = []
        for n in range(SHOOT_TRIALS):
            start = self.coast_start(r_a + (r_b - r_a) * n / (SHOOT_TRIALS - 1), x_foot, v_t, v_post)
            # the locus falls along s: each start before and above the slower coast's
            if start is not None and (not points or (start[0] < points[-1][0] and start[1] * start[1] > points[-1][1])):
                points.append((start[0], start[1] * start[1]))
        if len(points) < 2:
            return [], x_foot, v_t
        x_end = points[0][0]
        out, i = [], 0
        cap = int(math.floor(max(x_foot, 0.0) / self.curves.h)) + 3
        while len(out) < cap:
            xn = x_end - len(out) * self.curves.h
            if xn < points[-1][0]:
                break
            while i + 2 < len(points) and points[i + 1][0] > xn:
                i += 1
            (x0, w0), (x1, w1) = points[i], points[i + 1]
            out.append(w0 + (w1 - w0) * (x0 - xn) / (x0 - x1))
        return out, x_end, math.sqrt(points[0][1])

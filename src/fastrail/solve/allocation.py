"""Journey-level allocation of the running time over the subsections for minimum total fuel.

The paper gives every subsection the same +10 % reserve. With a fixed total running time T, the
fuel-optimal split satisfies the Kuhn-Tucker condition of min sum F_i(T_i) s.t. sum T_i = T: every
subsection runs at the same marginal fuel per second dF_i/dT_i = -lambda (one time price), except
where a bound holds (the minimum running time). Each subsection's fuel-vs-time curve F_i(T) is
convex and decreasing; it is sampled with the optimiser itself at three running times -- the
minimum running time, the uniform time and one as far above it -- and modelled between them by
the convex hyperbola through the three points,

    F_i(T) = alpha_i + beta_i / (T - tau_i),   tau_i < T_min,i,

whose marginal -beta_i / (T - tau_i)^2 gives T_i(lambda) = tau_i + sqrt(beta_i / lambda) in closed
form. lambda is found by bisection so that the times add up; with arrival windows the (convex)
model problem is solved with SLSQP under the windows as linear constraints. The subsections are
then optimised at the allocated times -- the reported fuel is the optimiser's, never the model's.
If that ever uses more fuel than the uniform split (the model is a model), the uniform split is
returned and the result says so.

Cost: the uniform optimisation, one more per subsection at the upper sample with coarser p_va (and q)
brackets (the sample at the minimum time is one run: there p_va = 1 without coasting is the only
run) and the final one -- below 3x a uniform optimisation in all.
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .. import validation as val
from ..errors import FastrailError, InfeasibleError
from ..kernels.codes import OK, SEARCH_OK
from ..kernels.pack import max_steps_for, pack_limits, pack_vehicle
from ..kernels.pack_braking import packed_section
from ..kernels.search import X_MAX, fuel_at
from ..kernels.section import NO_COAST, run
from .energy_management import with_strategy
from .inputs import as_settings, as_track, as_vehicle, check_n_jobs, check_reserve, section_label, validate_journey
from .journey import journey_of, optimised_sections, plans_record, running_time_targets
from .sections import search_rows

_SAMPLE_P_TOL = 1e-3  # p_va bracket of the upper sample [-]
_SAMPLE_Q_TOL = 1e-2  # q bracket of the upper sample (Hybrid 2) [-]


@dataclass(frozen=True)
class FuelTimeModel:
    """Convex model of one subsection's optimised fuel over its running time.

    ``F(T) = alpha + beta / (T - tau)`` on ``[t_lo_s, t_hi_s]``; ``frozen`` subsections (samples not
    convex and decreasing) keep the uniform time.

    Parameters
    ----------
    times_s : tuple of float
        The three sampled running times [s].
    fuel_kg : tuple of float
        The optimiser's fuel at those times [kg] (simple vehicle: energy [J]).
    alpha : float
        Asymptotic fuel [kg].
    beta : float
        Curvature [kg s].
    tau_s : float
        Vertical asymptote, below the minimum running time [s].
    t_lo_s : float
        Lowest admissible running time [s].
    t_hi_s : float
        Highest running time the model is trusted for [s].
    frozen : bool
        True: the samples are not convex and decreasing; the subsection keeps the uniform time.
    """

    times_s: tuple
    fuel_kg: tuple
    alpha: float
    beta: float
    tau_s: float
    t_lo_s: float
    t_hi_s: float
    frozen: bool

    @classmethod
    def fit(cls, times_s, fuel_kg):
        """The hyperbola through three samples (times increasing); frozen if not convex decreasing.

        Parameters
        ----------
        times_s : sequence of float
            Three increasing running times [s].
        fuel_kg : sequence of float
            Fuel at those times [kg].
        """
        (t0, t1, t2), (f0, f1, f2) = times_s, fuel_kg
        t_hi = t2 + (t2 - t0)
        slope01 = (f0 - f1) / (t1 - t0)
        slope12 = (f1 - f2) / (t2 - t1)
        # convex and decreasing <=> the secant slopes fall in magnitude and stay negative
        if not (all(map(math.isfinite, fuel_kg)) and slope12 > 0.0 and slope01 > slope12):
            return cls(tuple(times_s), tuple(fuel_kg), f1, 0.0, -math.inf, t1, t1, True)
        r = (f0 - f1) / (f1 - f2)
        tau = ((t1 - t0) * t2 - r * (t2 - t1) * t0) / ((t1 - t0) - r * (t2 - t1))
        beta = (f0 - f1) / (1.0 / (t0 - tau) - 1.0 / (t1 - tau))
        alpha = f1 - beta / (t1 - tau)
        return cls(tuple(times_s), tuple(fuel_kg), alpha, beta, tau, t0, t_hi, False)

    def fuel(self, t):
        """Modelled fuel at running time ``t`` [kg].

        Parameters
        ----------
        t : float or ndarray
            Running time [s].
        """
        if self.frozen:
            return np.full_like(np.asarray(t, dtype=float), self.alpha)
        return self.alpha + self.beta / (np.asarray(t, dtype=float) - self.tau_s)

    def marginal(self, t):
        """dF/dT at ``t`` [kg/s] (negative: more time, less fuel).

        Parameters
        ----------
        t : float
            Running time [s].
        """
        return 0.0 if self.frozen else -self.beta / (t - self.tau_s) ** 2

    def time_at_price(self, price):
        """The running time where dF/dT = -``price``, within the model's range [s].

        Parameters
        ----------
        price : float
            Time price lambda [kg/s].
        """
        if self.frozen:
            return self.t_lo_s
        return min(self.t_hi_s, max(self.t_lo_s, self.tau_s + math.sqrt(self.beta / price)))


@dataclass(frozen=True)
class TimeAllocation:
    """Result of :func:`allocate_time`.

    Parameters
    ----------
    uniform : JourneyResult
        Every subsection with the same reserve, adding up to the same total.
    optimal : JourneyResult
        Every subsection optimised at its allocated running time (or ``uniform`` when ``fallback``).
    times_s : tuple of float
        The allocated running times in journey order [s].
    price_kg_s : float
        The time price lambda: marginal fuel per second of running time [kg/s] (simple vehicle:
        [W]); NaN with windows that bind.
    models : tuple of FuelTimeModel
        Each subsection's fuel-vs-time model.
    fallback : bool
        True when the allocated times used more fuel than the uniform split, which is then returned.
    total_time_s : float
        Total running time without dwell [s].
    """

    uniform: object
    optimal: object
    times_s: tuple
    price_kg_s: float
    models: tuple
    fallback: bool
    total_time_s: float

    @property
    def extra_saving_pct(self):
        """Fuel (or energy) saved by the optimal allocation against the uniform one [%]."""
        return self.optimal.saving_vs(self.uniform)


def _check_windows(windows, n_sections):
    """Normalise windows to a list of (index, earliest or -inf, latest or +inf)."""
    if windows is None:
        return []
    out = []
    try:
        items = list(windows)
    except TypeError:
        raise FastrailError("windows must be a list of (subsection index, earliest_s, latest_s)") from None
    for k, w in enumerate(items):
        if not isinstance(w, (tuple, list)) or len(w) != 3:
            raise FastrailError(f"windows[{k}] must be (subsection index, earliest_s, latest_s), got {w!r}")
        i = val.integer(f"windows[{k}][0] (subsection index)", w[0], 0, n_sections - 1)
        lo = -math.inf if w[1] is None else val.number(f"windows[{k}][1] (earliest_s)", w[1], 0.0, 1e8)
        hi = math.inf if w[2] is None else val.number(f"windows[{k}][2] (latest_s)", w[2], 0.0, 1e8)
        if lo > hi:
            raise FastrailError(f"windows[{k}]: earliest_s = {lo:g} s is after latest_s = {hi:g} s")
        out.append((i, lo, hi))
    return out


def _arrival_matrix(n, dwell):
    """Arrival time at the end of subsection i = A[i] @ T + d[i] (dwell at earlier stops)."""
    a = np.tril(np.ones((n, n)))
    d = np.concatenate(([0.0], np.cumsum(dwell[:-1])))
    return a, d


def _solve_price(models, total):
    """Bisection on lambda (log scale) so that the model times add up to ``total``."""
    def total_at(price):
        return sum(m.time_at_price(price) for m in models)

    # the bracket: every free subsection at its upper end / at its lower end
    free = [m for m in models if not m.frozen]
    if not free:
        return math.nan, None
    lo = 0.5 * min(-m.marginal(m.t_hi_s) for m in free)
    hi = 2.0 * max(-m.marginal(m.t_lo_s) for m in free)
    if total_at(hi) > total or total_at(lo) < total:
        return math.nan, None
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if total_at(mid) > total:
            lo = mid  # too much time: raise the price
        else:
            hi = mid
        if hi / lo - 1.0 < 1e-13:
            break
    price = math.sqrt(lo * hi)
    times = np.array([m.time_at_price(price) for m in models])
    # the last rounding goes to the free subsections, so that the total is met to the microsecond
    free = np.array([m.t_lo_s < t < m.t_hi_s for m, t in zip(models, times)])
    if free.any():
        times[free] += (total - times.sum()) / free.sum()
    return price, times


def _solve_windows(models, total, windows, dwell, start):
    """The convex model problem with arrival windows, by SLSQP from the uniform start."""
    from scipy.optimize import minimize

    n = len(models)
    a, d = _arrival_matrix(n, dwell)
    cons = [{"type": "eq", "fun": lambda t: np.array([t.sum() - total]), "jac": lambda t: np.ones((1, n))}]
    for i, lo, hi in windows:
        if math.isfinite(lo):
            cons.append({"type": "ineq", "fun": lambda t, i=i, lo=lo: np.array([a[i] @ t + d[i] - lo]),
                         "jac": lambda t, i=i: a[i][None, :]})
        if math.isfinite(hi):
            cons.append({"type": "ineq", "fun": lambda t, i=i, hi=hi: np.array([hi - a[i] @ t - d[i]]),
                         "jac": lambda t, i=i: -a[i][None, :]})
    bounds = [(m.t_lo_s, m.t_hi_s) if not m.frozen else (m.t_lo_s, m.t_lo_s) for m in models]
    scale = max(abs(float(sum(m.fuel(m.t_lo_s) for m in models))), 1e-30)

    def objective(t):
        return float(sum(m.fuel(ti) for m, ti in zip(models, t))) / scale

    def gradient(t):
        return np.array([m.marginal(ti) for m, ti in zip(models, t)]) / scale

    x0 = np.clip(np.asarray(start, dtype=float), [b[0] for b in bounds], [b[1] for b in bounds])
    res = minimize(objective, x0, jac=gradient, bounds=bounds, constraints=cons, method="SLSQP",
                   options={"maxiter": 500, "ftol": 1e-14})
    t = res.x
    ok = abs(t.sum() - total) <= 1e-3 and all(
        a[i] @ t + d[i] >= lo - 1e-3 and a[i] @ t + d[i] <= hi + 1e-3 for i, lo, hi in windows)
    return t if ok else None


def _window_feasibility(windows, t_lo, t_hi, dwell, track):
    """Refuse windows that no allocation within the subsections' time ranges can meet."""
    a, d = _arrival_matrix(len(t_lo), dwell)
    for i, lo, hi in windows:
        earliest = a[i] @ t_lo + d[i]
        latest = a[i] @ t_hi + d[i]
        sec = track.sections[i]
        if earliest > hi:
            raise InfeasibleError(
                f"window at the end of {section_label(sec)}: latest_s = {hi:g} s is before the earliest "
                f"possible arrival {earliest:.1f} s (every subsection at its minimum running time)")
        if latest < lo:
            raise InfeasibleError(
                f"window at the end of {section_label(sec)}: earliest_s = {lo:g} s is after the latest "
                f"arrival the fuel-time models cover, {latest:.1f} s; raise total_time_s")


def _price_after(models, uniform_t, times, rows, model_price):
    """The time price re-read at the allocated times: each free subsection's curve refitted through
    the three of its four optimiser samples nearest the allocated time (the final run is the fourth),
    marginals averaged. Costs no run; the first fit spans the whole sampled range and is biased there."""
    if not math.isfinite(model_price):
        return model_price
    prices = []
    for m, t1, t, row in zip(models, uniform_t, times, rows):
        if m.frozen or abs(t - t1) < 1e-6 * t1 or row.status != SEARCH_OK:
            continue
        f = row.cost
        pts = sorted([(m.times_s[0], m.fuel_kg[0]), (t1, m.fuel_kg[1]), (t, f), (m.times_s[2], m.fuel_kg[2])])
        pts = pts[:3] if t < t1 else pts[1:]
        refit = FuelTimeModel.fit([p[0] for p in pts], [p[1] for p in pts])
        if not refit.frozen:
            prices.append(-refit.marginal(t))
    return float(np.median(prices)) if prices else model_price


def _min_time_runs(vehicle, track, q, settings):
    """(minimum running time [s], fuel there [kg]) per subsection, for the vehicle as the searches
    pack it (a hybrid with its M/G on: the clutch losses make it a little slower than diesel-
    driven). At the minimum time the only run is p_va = 1 without coasting (for a hybrid with x
    balanced), so no p_va search is needed."""
    veh_of = vehicle.planning_vehicle()
    veh = pack_vehicle(veh_of)
    hybrid = vehicle.hybrid_active
    soc0 = vehicle.battery.soc_start if hybrid else 0.5
    times, fuel = [], []
    for sec in track.sections:
        # the eco family's minimum times are the curve method's (its fastest run, SearchSettings.timing)
        psec, ms = packed_section(sec, veh_of, settings.timing, q), max_steps_for(sec)
        r = run(veh, psec, sec.length_m, 1.0, NO_COAST, q, 0.0, soc0, ms)
        st, t = r.status, r.time_s
        if st != OK:
            raise InfeasibleError(f"{section_label(sec)}: the time-optimal run does not arrive ({st})")
        # every argument given, as the compiled searches give them: the search's own specialisation,
        # not one more to compile for this call
        f = fuel_at(veh, psec, float(sec.length_m), 1.0, float(q), float(t), float(soc0), bool(hybrid),
                    pack_limits(settings, ms), -1.0, 0.0, math.inf, -1.0, X_MAX).cost
        times.append(float(t))
        fuel.append(float(f))
    return np.array(times), fuel


def allocate_time(vehicle, track, total_time_s=None, windows=None, reserve=0.10, n_jobs=2, settings=None,
                  q=1.0, optimise_braking=False, running_times_s=None, soc_balance="subsection", braking=None,
                  method=None):
    """Distribute a total running time over the subsections for minimum fuel (one time price).

    Parameters
    ----------
    vehicle : HydroMechanicVehicle, HybridVehicle, SimpleVehicle or str
        The vehicle, or a built-in name / TOML path.
    track : Track or str
        The line, or a built-in name / TOML path.
    total_time_s : float, optional
        Total running time without dwell [s]; default: the sum of the uniform running times (the
        time-optimal ones x (1 + ``reserve``), or ``running_times_s``) -- the paper's total.
    windows : sequence of (int, float or None, float or None), optional
        ``(subsection index, earliest_s, latest_s)``: arrival window at the end of that subsection in
        seconds since the journey's departure, dwell at earlier stops included [-, s, s].
    reserve : float
        Reserve of the uniform split that sets the default total [-].
    n_jobs : int
        Parallel threads.
    settings : SearchSettings, optional
        Search tolerances and regime family.
    q : float
        Braking-force factor when it is not optimised [-].
    optimise_braking : bool
        Hybrid only: search q per subsection too (Hybrid 2).
    running_times_s : sequence of float, optional
        Uniform running times to start from instead of the reserve [s].
    soc_balance : str
        Hybrid only: ``"subsection"`` or ``"journey"`` for the uniform and the final journeys (the
        fuel-time samples always balance per subsection) -- see :func:`fastrail.optimise`.
    braking, method : str, optional
        Braking method and regime family (``SearchSettings.choose``; None: the settings', by default
        the eco family).

    Returns
    -------
    TimeAllocation
    """
    vehicle, track = as_vehicle(vehicle), as_track(track)
    vehicle = with_strategy(vehicle, getattr(vehicle, "strategy", "constant"), soc_balance)
    n_jobs = check_n_jobs(n_jobs)
    settings = as_settings(settings).choose(braking, method)
    reserve = check_reserve(reserve)
    q = val.number("q", q, 0.0, 1.0, lo_open=True)
    vehicle = validate_journey(vehicle, track)
    n = len(track.sections)
    windows = _check_windows(windows, n)
    base = np.array(running_time_targets(vehicle, track, reserve, q, running_times_s, settings))
    t_min, f0 = _min_time_runs(vehicle, track, q, settings)  # the vehicle's own minimum
    t_min_total = float(t_min.sum())
    if total_time_s is None:
        total = float(base.sum())
    else:
        total = val.number("total_time_s", total_time_s, t_min_total, 1e8)
    # the uniform split of this total: one common reserve over the minimum running times
    uniform_t = base * total / base.sum()
    if np.any(uniform_t < t_min):
        uniform_t = t_min * total / t_min_total
    dwell = np.array([s.dwell_after_s for s in track.sections])
    common = {"q": q, "optimise_braking": optimise_braking, "total_time_s": total, **dataclasses.asdict(settings)}
    uniform_sections, bal, rows1, plans = optimised_sections(vehicle, track, list(uniform_t), n_jobs, q, optimise_braking, settings,
                                               soc_balance)
    uniform = journey_of(vehicle, track, uniform_sections, {**common, "allocation": "uniform",
                                                            "running_times_s": list(uniform_t),
                                                            **plans_record(settings, plans)},
                         optimise_braking, soc_balance, bal)
    t0 = t_min
    if total <= t_min_total + 1e-6:
        return TimeAllocation(uniform, uniform, tuple(uniform_t), math.nan, (), False, total)
    t2 = uniform_t + (uniform_t - t0)
    # the upper sample with a coarser p_va bracket: fuel is flat in p_va at its optimum, so the
    # error is of second order, and the sample costs ~3/4 of a full search
    coarse = dataclasses.replace(settings, p_tol=max(settings.p_tol, _SAMPLE_P_TOL),
                                 q_tol=max(settings.q_tol, _SAMPLE_Q_TOL))
    rows2 = search_rows(vehicle, track, list(t2), n_jobs, q, optimise_braking, coarse)
    models = []
    for i, sec in enumerate(uniform_sections):
        f2 = rows2[i].cost if rows2[i].status == SEARCH_OK else math.inf
        # the search's own figure: balanced per subsection like the other samples, whatever the
        # journey's balance (simple vehicle: energy in J, as the kernel returns it)
        f1 = rows1[i].cost if rows1[i].status == SEARCH_OK else math.inf
        models.append(FuelTimeModel.fit((t0[i], uniform_t[i], t2[i]), (f0[i], f1, f2)))
    # frozen subsections keep the uniform time (their model range is that one point)
    if windows:
        t_lo = np.array([m.t_lo_s for m in models])
        t_hi = np.array([m.t_hi_s for m in models])
        _window_feasibility(windows, t_lo, t_hi, dwell, track)
        price = math.nan
        times = _solve_windows(models, total, windows, dwell, uniform_t)
        if times is None:
            raise InfeasibleError("no allocation of total_time_s meets every arrival window within the "
                                  "subsections' fuel-time ranges; widen the windows or change total_time_s")
    else:
        price, times = _solve_price(models, total)
        if times is None:
            return TimeAllocation(uniform, uniform, tuple(uniform_t), math.nan, tuple(models), True, total)
    times = np.maximum(times, t0)
    opt_sections, bal, rows_final, plans = optimised_sections(vehicle, track, list(times), n_jobs, q, optimise_braking, settings,
                                           soc_balance)
    price = _price_after(models, uniform_t, times, rows_final, price)
    optimal = journey_of(vehicle, track, opt_sections,
                         {**common, "allocation": "optimal", "running_times_s": [float(t) for t in times],
                          "price_kg_s": price, "uniform_fuel_kg": uniform.fuel_kg,
                          "uniform_energy_kwh": uniform.energy_kwh, **plans_record(settings, plans)},
                         optimise_braking, soc_balance, bal)
    mine = optimal.fuel_kg if optimal.fuel_l is not None else optimal.energy_kwh
    theirs = uniform.fuel_kg if uniform.fuel_l is not None else uniform.energy_kwh
    if mine > theirs and not windows:
        return TimeAllocation(uniform, uniform, tuple(uniform_t), price, tuple(models), True, total)
    return TimeAllocation(uniform, optimal, tuple(float(t) for t in times), price, tuple(models), False, total)

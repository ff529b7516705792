"""Hybrid energy management beyond the paper's constant split: ECMS and the journey-wide SOC balance.

Strategies (``HybridVehicle.strategy``, packed into ``kernels.params.MotorGenerator.strategy``):

* ``"constant"`` -- the paper's eq. (9): the M/G takes the share x of the drive-shaft power.
* ``"ecms"`` -- equivalent consumption minimisation: in every traction phase the M/G power that
  minimises J = fuel rate [kg/s] + s x U_oc I [W], s [kg/J], within the M/G, converter, battery and
  engine limits, pure electric (clutch C1 open, engine idling) included. The battery term is the
  chemical power U_oc I: the SOC pays for the charge I dt, and U_oc I includes the battery's
  resistive loss. In energy units s H_u is the usual dimensionless equivalence factor. The
  searches keep their contract on x: s = s0 8^(-x), with s0 the engine's marginal fuel per joule of
  shaft power (``kernels.params.MotorGenerator.ecms_s0_kg_j``), so s falls and the final SOC with it as x grows.
  Braking (recuperate what the M/G and battery take) and coasting are the same for both.

  The Willans fuel map makes the marginal fuel price the same at every operating point, so ECMS is
  close to bang-bang, and the pure-electric choice is a jump in fuel. At that tie the phase is
  shared in time between pure electric and the best engine-running point (linear over a band of
  ``kernels.powertrain.ECMS_TIE_BAND`` idle flows): the final SOC then moves continuously with s
  and can be balanced to ``SearchSettings.soc_tol``.

SOC balance (``optimise(..., soc_balance=...)``): ``"subsection"`` balances each subsection with its
own x (the paper's); ``"journey"`` takes the trajectories (p_va, s_cr, q) of the per-subsection
optimisation and then one x for the whole journey, the SOC carried from subsection to subsection
(the dwell is SOC-neutral, see ``solve.sections.idle_fuel_rate_kg_s``), found by false position so that
the SOC at the journey's end equals the start.
"""


from ..kernels.codes import OK
from ..errors import FastrailError, InfeasibleError, SimulationError
from ..vehicles.hybrid import STRATEGY_CODES
from ..kernels.section import run
from ..kernels.pack import max_steps_for, pack_vehicle
from ..kernels.pack_braking import packed_section

STRATEGIES = tuple(STRATEGY_CODES)
SOC_BALANCES = ("subsection", "journey")


def with_strategy(vehicle, strategy, soc_balance):
    """The vehicle set to run ``strategy``; checks both names (non-hybrids take only the defaults).

    Parameters
    ----------
    vehicle : HydroMechanicVehicle, HybridVehicle or SimpleVehicle
        The vehicle.
    strategy : str
        ``"constant"`` or ``"ecms"``.
    soc_balance : str
        ``"subsection"`` or ``"journey"``.
    """
    if strategy not in STRATEGIES:
        raise FastrailError(f"strategy = {strategy!r} is unknown; allowed: {', '.join(map(repr, STRATEGIES))}")
    if soc_balance not in SOC_BALANCES:
        raise FastrailError(f"soc_balance = {soc_balance!r} is unknown; allowed: "
                            f"{', '.join(map(repr, SOC_BALANCES))}")
    if not vehicle.hybrid_active:
        if (strategy, soc_balance) != ("constant", "subsection"):
            raise FastrailError(f"strategy = {strategy!r}, soc_balance = {soc_balance!r}: energy management needs a "
                                f"hybrid vehicle with its M/G enabled; {vehicle.name} has none (allowed: "
                                "strategy = 'constant', soc_balance = 'subsection')")
        return vehicle
    return vehicle if vehicle.strategy == strategy else vehicle.replace(strategy=strategy)


def _journey_soc(veh, plan, x, soc0):
    """SOC at every subsection start and at the journey's end with one x, SOC carried."""
    socs = [soc0]
    for sec, psec, p, s_cr, q in plan:
        r = run(veh, psec, sec.length_m, p, s_cr, q, x, socs[-1], max_steps_for(sec))
        if r.status != OK:
            raise SimulationError(f"subsection {sec.index}: the journey SOC balance run failed (status {r.status})")
        socs.append(float(r.soc_end))
    return socs


def balance_journey(vehicle, items, rows, settings, plans=None):
    """One x for the whole journey with SOC(end of journey) = SOC(start), SOC carried.

    False position with the Illinois correction on [-1, 1] (the final SOC falls as x grows), as
    ``kernels.search.balance_soc`` per subsection. Returns a dict: ``x``, ``soc_starts`` (one per
    subsection), ``soc_end``, ``simulations``.

    Parameters
    ----------
    vehicle : HybridVehicle
        The vehicle, strategy set.
    items : list of (Section, float)
        Subsections in journey order with their running times [s].
    rows : list of SectionPlan
        The per-subsection optimisation rows of ``optimise`` (``fastrail.optimise.SectionPlan``).
    settings : SearchSettings
        ``soc_tol`` and ``max_iter`` are used.
    plans : list of str, optional
        What each row was searched with (``SearchSettings.for_plan``; ``solve.journey.eco_fallback``
        chooses per subsection); default: ``settings.plan`` everywhere.
    """
    veh = pack_vehicle(vehicle)
    plans = plans or [settings.plan] * len(rows)
    plan = [(sec, packed_section(sec, vehicle, kind, row.q), row.p_va, row.s_cr_m, row.q)
            for (sec, _), row, kind in zip(items, rows, plans)]
    soc0 = vehicle.battery.soc_start
    tol = settings.soc_tol
    n = len(plan)

    def result(x, socs, runs):
        return {"x": float(x), "soc_starts": socs[:-1], "soc_end": socs[-1], "simulations": runs * n}

    lo_socs = _journey_soc(veh, plan, -1.0, soc0)
    if lo_socs[-1] < soc0 - tol:
        raise InfeasibleError("the battery cannot be balanced over the journey: even x = -1 ends below the start")
    if lo_socs[-1] <= soc0 + tol:
        return result(-1.0, lo_socs, 1)
    hi_socs = _journey_soc(veh, plan, 1.0, soc0)
    if hi_socs[-1] > soc0 + tol:
        raise InfeasibleError("the battery cannot be balanced over the journey: even x = 1 ends above the start")
    if hi_socs[-1] >= soc0 - tol:
        return result(1.0, hi_socs, 2)
    lo, f_lo, hi, f_hi = -1.0, lo_socs[-1] - soc0, 1.0, hi_socs[-1] - soc0
    side, runs, x, socs = 0, 2, 0.0, hi_socs
    for _ in range(settings.max_iter):
        x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if not lo < x < hi:
            x = 0.5 * (lo + hi)
        socs = _journey_soc(veh, plan, x, soc0)
        runs += 1
        f = socs[-1] - soc0
        if abs(f) <= tol or hi - lo <= 1e-12:
            break
        if f > 0.0:
            lo, f_lo = x, f
            if side == -1:
                f_hi *= 0.5  # Illinois: the stale end's value is halved
            side = -1
        else:
            hi, f_hi = x, f
            if side == 1:
                f_lo *= 0.5
            side = 1
    if abs(socs[-1] - soc0) > tol:
        raise InfeasibleError(
            f"the battery cannot be balanced over the journey: the final SOC jumps across its start "
            f"{soc0:g} at x = {x:.9g} (ends at {socs[-1]:.6f}, allowed +-{tol:g}); try soc_balance='subsection'")
    return result(x, socs, runs)



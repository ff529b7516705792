"""Coercion and validation of the API's inputs, once: vehicles and tracks by name or object, search
settings, worker counts, reserves, the planner's factors, climbability of every subsection."""

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from .. import validation as val
from ..errors import FastrailError, InfeasibleError
from ..memo import by_identity
from ..io.toml import load_track, load_vehicle
from ..kernels.params import SIMPLE, family_name
from ..kernels.pack import pack_vehicle
from ..track import Track
from ..vehicles.base import VehicleKind
from ..kernels.pack_braking import ECO_P_CEIL, check_braking


METHODS = ("paper", "eco")


@dataclass(frozen=True)
class SearchSettings:
    """Tolerances of the searches (defaults documented; all in SI).

    Parameters
    ----------
    p_tol : float
        Width of the final golden-section bracket on p_va [-].
    time_tol_s : float
        The bisection on s_cr stops when |time - target| <= this [s] ...
    s_cr_tol_m : float
        ... or when its bracket is narrower than this [m].
    max_iter : int
        Cap on the iterations of every bisection and golden-section loop.
    p_floor : float
        The lowest p_va (and braking factor q) searched [-].
    q_tol : float
        Width of the final golden-section bracket on q (Hybrid 2) [-].
    soc_tol : float
        The search on x stops when |SOC_end - SOC_start| <= this [-].
    braking : str, optional
        Braking method of the planner: ``"paper"`` -- one constant deceleration q * brake_decel
        (the paper's; its results bit for bit) -- or ``"curve"`` -- braking curves integrated from
        the real brake (force and power caps, q), resistance and gradient (``fastrail.kernels.braking``).
        None (default): the method's -- ``"curve"`` for ``"eco"``, ``"paper"`` for ``"paper"``.
    method : str, optional
        Regime family: ``"eco"`` (the default) or ``"paper"`` -- one cruise speed, coast from s_cr,
        brake (the paper's; with ``braking`` as given). ``"eco"`` is the paper's, but where the run
        meets a limit drop's coasting curve it coasts along it into the drop instead of cruising on and
        braking (``fastrail.kernels.coasting``), and it never brakes to hold a speed below the limit:
        where holding would need the brake (a descent steeper than the coasting equilibrium) or the
        train runs above the hold speed, it rolls freely, braking only at the limit, until it is back
        at the hold speed on track that slows it; ahead of a steep descent it coasts from the point
        Pontryagin's conditions give at its time price (``coast_descents``). It always brakes along the
        real braking curves and its minimum running times are the curve method's. ``optimise`` takes
        per subsection the cheapest of the eco family, the eco family without coasting ahead of
        descents (where the subsection has one), the paper's family on the braking curves and, for a
        vehicle that recuperates, the paper's family with its own braking. None: ``"paper"`` if
        ``braking="paper"`` (the eco family never brakes at a constant deceleration), else ``"eco"``.
    coast_descents : bool
        The eco family coasts ahead of every steep descent (True) or only into limit drops (False).
    """

    p_tol: float = 1e-4
    time_tol_s: float = 1e-3
    s_cr_tol_m: float = 1e-6
    max_iter: int = 100
    p_floor: float = 0.05
    q_tol: float = 1e-3
    soc_tol: float = 1e-5
    braking: str = None
    method: str = None
    coast_descents: bool = True

    def __post_init__(self):
        val.number("settings.p_tol", self.p_tol, 1e-9, 0.1)
        val.number("settings.q_tol", self.q_tol, 1e-9, 0.1)
        val.number("settings.soc_tol", self.soc_tol, 1e-12, 1e-3)
        val.number("settings.time_tol_s", self.time_tol_s, 1e-9, 10.0)
        val.number("settings.s_cr_tol_m", self.s_cr_tol_m, 1e-12, 100.0)
        val.integer("settings.max_iter", self.max_iter, 5, 10_000)
        val.number("settings.p_floor", self.p_floor, 0.001, 0.9)
        if self.method is None:
            object.__setattr__(self, "method", "paper" if self.braking == "paper" else "eco")
        if self.method not in METHODS:
            raise FastrailError(f"settings.method must be one of {', '.join(repr(m) for m in METHODS)}, "
                                f"got {self.method!r}")
        if self.braking is None:
            object.__setattr__(self, "braking", "curve" if self.method == "eco" else "paper")
        check_braking(self.braking)
        if self.method == "eco" and self.braking != "curve":
            raise FastrailError(f"settings.braking = {self.braking!r} is the paper method's: the eco family brakes "
                                "along the braking curves (give method='paper', or braking='curve' or None)")
        if not isinstance(self.coast_descents, (bool, np.bool_)):
            raise FastrailError(f"settings.coast_descents must be true or false, got {self.coast_descents!r}")

    @property
    def plan(self):
        """What the planner's packed sections carry (``kernels.pack_braking.SECTION_KINDS``)."""
        if self.method == "eco":
            return "eco" if self.coast_descents else "eco-drops"
        return self.braking

    @property
    def timing(self):
        """The section kind of the minimum running times: the eco family's are the curve method's
        (full power, the limits, the real braking curves)."""
        return "curve" if self.method == "eco" else self.braking

    def for_plan(self, plan):
        """These settings with the planner ``plan``, the tolerances kept.

        Parameters
        ----------
        plan : str
            A ``plan`` value: ``"eco"``, ``"eco-drops"``, ``"curve"`` (the paper's family on the braking
            curves) or ``"paper"``.
        """
        if plan in ("eco", "eco-drops"):
            return replace(self, method="eco", braking="curve", coast_descents=plan == "eco")
        return replace(self, method="paper", braking=check_braking(plan))

    def choose(self, braking=None, method=None):
        """These settings with the braking method and regime family of an API call.

        Parameters
        ----------
        braking : str, optional
            ``"paper"`` or ``"curve"``; None keeps the settings' (with ``method`` given: that family's
            own). ``braking="paper"`` alone is the paper's family (the eco family never brakes at a
            constant deceleration).
        method : str, optional
            ``"eco"`` or ``"paper"``; None keeps the settings'.
        """
        if braking is None and method is None:
            return self
        if method is not None and method not in METHODS:
            raise FastrailError(f"method must be one of {', '.join(repr(m) for m in METHODS)}, got {method!r}")
        if braking is not None:
            check_braking(braking)
        if method is None:
            method = "paper" if braking == "paper" else self.method
        return _replaced(self, method, braking)


@functools.lru_cache(maxsize=64)
def _replaced(settings, method, braking):
    # the settings are frozen: a library call in a loop (evaluate_section) need not validate them again
    return replace(settings, method=method, braking=braking)


PAPER_SETTINGS = SearchSettings(method="paper")  # the paper's method, bit for bit (Tables I and II)
DEFAULT_SETTINGS = SearchSettings()

def as_vehicle(vehicle):
    veh = load_vehicle(vehicle) if isinstance(vehicle, (str, bytes)) or hasattr(vehicle, "__fspath__") else vehicle
    if not isinstance(veh, VehicleKind):  # the kinds share the Vehicle protocol through this base
        raise FastrailError(f"vehicle must be a name, a path or a fastrail vehicle, got {type(vehicle).__name__}")
    return veh

RESERVE_MAX = 10.0  # a reserve of 1000 % is a typo, not a timetable


def check_reserve(reserve, name="reserve"):
    """The running-time reserve as a fraction of the time-optimal running time, in [0, RESERVE_MAX]."""
    return val.number(name, reserve, 0.0, RESERVE_MAX)


def as_track(track):
    trk = load_track(track) if isinstance(track, (str, bytes)) or hasattr(track, "__fspath__") else track
    if not isinstance(trk, Track):
        raise FastrailError(f"track must be a name, a path or a fastrail.Track, got {type(track).__name__}")
    return trk

def as_settings(settings):
    if settings is None:
        return DEFAULT_SETTINGS
    if not isinstance(settings, SearchSettings):
        raise FastrailError("settings must be a fastrail.SearchSettings")
    return settings

def check_n_jobs(n_jobs):
    """-1 (one worker per subsection) or 1 .. 1024 workers."""
    return val.jobs("n_jobs", n_jobs, 1024)

def section_label(sec):
    return f"subsection {sec.index} ({sec.origin} -> {sec.destination})"

def _permille(grade):
    """A gradient in permille to one decimal, or to three significant digits where that shows 0.0."""
    return f"{1000 * grade:.1f}" if abs(1000 * grade) >= 0.05 else f"{1000 * grade:.3g}"


@by_identity()
def check_climbable(vehicle, section):
    """Refuse a subsection with an uphill the vehicle cannot start on (names the gradient). A pass is
    remembered for the same vehicle and section (both frozen): library calls in a loop ask it every time."""
    veh = pack_vehicle(vehicle)
    body = veh.body
    if family_name(veh) == SIMPLE:
        f_start = min(veh.drive.force_max_n, float(veh.effort_force_n[0]))  # the effort curve at rest
    else:
        # the converter's turbine torque at rest in first gear
        f_start = min(body.adhesion_force_max_n,
                      body.n_units * veh.converter_turbine_torque_nm[0] * veh.gear_wheel_force[0])
    f_roll = body.res_const_n
    steepest = float(section.grade.max())
    if steepest <= 0.0:
        return
    sin_g = steepest / math.sqrt(1.0 + steepest * steepest)
    if f_start <= f_roll + vehicle.mass_kg * body.gravity_m_s2 * sin_g:
        x = float(section.grade_x_m[int(np.argmax(section.grade))])
        if f_start <= f_roll:
            raise InfeasibleError(
                f"{section_label(section)}: the vehicle cannot start even on level track: its starting "
                f"force of {f_start:.0f} N is not above its rolling resistance of {f_roll:.0f} N (raise the "
                f"traction force or adhesion, or lower the mass or the resistance)")
        limit = (f_start - f_roll) / (vehicle.mass_kg * body.gravity_m_s2)
        raise InfeasibleError(
            f"{section_label(section)}: the uphill of {_permille(steepest)} permille from {x:.0f} m is too "
            f"steep for the vehicle to start on; gradients must stay below {1000 * limit:.1f} permille"
        )

def check_p_va(p_va, method="paper"):
    """p_va in (0, 1], for the eco family in (0, ECO_P_CEIL] (above 1 only its time price grows)."""
    return val.number("p_va", p_va, 0.0, ECO_P_CEIL if method == "eco" else 1.0, lo_open=True)

def check_x_q(vehicle, x, q):
    x = val.number("x", x, -1.0, 2.0)  # (1, 2]: as x = 1, recuperating the share 2 - x
    q = val.number("q", q, 0.0, 1.0, lo_open=True)
    if x != 0.0 and not vehicle.hybrid_active:
        raise FastrailError(f"x = {x:g}: the boosting factor needs a hybrid vehicle; {vehicle.name} has no "
                            "motor/generator (allowed: x = 0)")
    return x, q

def on_line(vehicle, track):
    """The vehicle as it runs on ``track`` (:meth:`VehicleKind.on_line` at the line's highest limit:
    an all-electric brake is judged at the speeds it will run, not at the vehicle's top speed)."""
    return vehicle.on_line(track.max_limit_m_s)


def validate_journey(vehicle, track):
    """The vehicle on ``track`` (:func:`on_line`), once every subsection is checked climbable."""
    vehicle = on_line(vehicle, track)
    for sec in track.sections:
        check_climbable(vehicle, sec)
    return vehicle

def allocation_name(allocation, windows):
    if allocation not in ("uniform", "optimal"):
        raise FastrailError(f"allocation must be 'uniform' or 'optimal', got {allocation!r}")
    if windows is not None and allocation != "optimal":
        raise FastrailError("windows (arrival windows at stations) need allocation='optimal'")
    return allocation

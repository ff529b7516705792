"""A vehicle as running-time tools describe one: a tractive-effort curve F(v), a resistance law, a
mass with its rotating-mass factor and a braking rate.

:class:`TractiveEffortVehicle` holds and validates that data and hands the compiled kernel what
it will need (``effort_speeds_m_s``, ``effort_forces_n``, ``davis_*``, ``efficiency``,
``regen_fraction``, ``brake_decel_m_s2``, ``speed_max_m_s``, ``accel_max_m_s2``). It runs on the
simple vehicle's kernel family: the traction limit is the curve, packed as a table on a uniform
speed grid (``fastrail.kernels.pack.effort_table``: the curve itself when its points lie on one grid
of at most 4000 intervals, e.g. a curve given every 1 km/h), energy through the constant efficiency
or an efficiency map over (speed, effort) (``fastrail.vehicles.maps.EfficiencyMap``).

:class:`DieselTractiveEffortVehicle` is its diesel: the same motion, its cost the fuel of an engine
fuel map (``fastrail.vehicles.maps.EngineFuelMap``) through the diesel-electric vehicle's
generator-set tables on the same kernel family.
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .. import validation as val
from ..errors import FastrailError
from . import resistance as res
from .base import VehicleKind
from .components import GRAVITY_M_S2
from .maps import EfficiencyMap, EngineFuelMap, as_record


@dataclass(frozen=True)
class TractiveEffortVehicle(VehicleKind):
    """A vehicle given by its tractive-effort curve, a resistance law, mass and braking rate.

    The traction force cap is the curve interpolated linearly between its points and held
    constant beyond its ends (:meth:`force_max_n`). Its "fuel" is energy like the simple
    vehicle's: traction work at the wheel / ``efficiency``, less ``regen_fraction`` of the braking
    work at the wheel.

    Parameters
    ----------
    mass_kg : float
        Vehicle mass, the load included [kg].
    rot_factor : float
        Rotating-mass factor: the inertia is rot_factor x mass [-].
    effort_curve : sequence of (float, float)
        ``(speed_m_s, force_n)`` points of the maximum tractive effort at the wheel, speeds
        strictly increasing from >= 0, efforts >= 0 [m/s, N].
    brake_decel_m_s2 : float
        Full (service) braking deceleration, positive [m/s^2].
    resistance : Davis, Strahl, Sauthoff, Wende or Composite
        The running-resistance law (``fastrail.vehicles.resistance``), applied to ``mass_kg``.
    efficiency : float, optional
        Constant efficiency from energy input to the wheel [-]. Default: 1.0 when no
        ``efficiency_map`` is given.
    efficiency_map : EfficiencyMap or dict, optional
        Efficiency over (speed, tractive effort) instead of the constant
        (:class:`fastrail.vehicles.maps.EfficiencyMap`, or a dict of its three fields). Exactly one
        of ``efficiency`` and ``efficiency_map`` is in effect: giving both is an error; with a map,
        ``efficiency`` is None. Each step's traction energy is its wheel work / the map at the
        step's mean speed and its traction force.
    regen_fraction : float
        Share of the braking work at the wheel recovered [-].
    speed_max_m_s : float
        Maximum speed v_max [m/s].
    accel_max_m_s2 : float
        Comfort limit on the acceleration in traction (``inf``: none) [m/s^2].
    name : str
        Name shown in results.
    """

    mass_kg: float
    rot_factor: float
    effort_curve: tuple
    brake_decel_m_s2: float
    resistance: object
    efficiency: float = None
    regen_fraction: float = 0.0
    speed_max_m_s: float = 100.0
    accel_max_m_s2: float = math.inf
    name: str = "tractive-effort"
    efficiency_map: object = None

    kind = "tractive-effort"
    cost_is_energy = True
    n_units = 1

    def __post_init__(self):
        mass = val.number("mass_kg", self.mass_kg, 1000.0, 1e8)
        object.__setattr__(self, "mass_kg", mass)
        object.__setattr__(self, "rot_factor", val.number("rot_factor", self.rot_factor, 1.0, 2.0))
        object.__setattr__(self, "effort_curve", _curve(self.effort_curve, mass))
        object.__setattr__(self, "brake_decel_m_s2",
                           val.number("brake_decel_m_s2", self.brake_decel_m_s2, 0.05, 5.0))
        if not res.is_law(self.resistance):
            raise FastrailError("resistance must be a fastrail.vehicles.resistance law (Davis, Strahl, Sauthoff, Wende or "
                                f"Composite), got {type(self.resistance).__name__}")
        a, b, c = self.resistance.davis(mass)
        val.number("resistance: Davis A", a, 0.0, 0.05 * mass * GRAVITY_M_S2)  # <= 5 % of the weight
        val.number("resistance: Davis B", b, 0.0, 1e6)
        val.number("resistance: Davis C", c, 0.0, 1e5)
        if self.efficiency_map is None:
            eff = 1.0 if self.efficiency is None else self.efficiency
            object.__setattr__(self, "efficiency", val.number("efficiency", eff, 0.01, 1.0))
        else:
            if self.efficiency is not None:
                raise FastrailError(f"efficiency = {self.efficiency!r} and efficiency_map are exclusive: give one "
                                    "(efficiency=None with a map)")
            m = as_record("efficiency_map", self.efficiency_map, EfficiencyMap, "efficiency over speed and effort")
            object.__setattr__(self, "efficiency_map", m)
        object.__setattr__(self, "regen_fraction", val.number("regen_fraction", self.regen_fraction, 0.0, 1.0))
        object.__setattr__(self, "speed_max_m_s", val.number("speed_max_m_s", self.speed_max_m_s, 1.0, 150.0))
        if self.accel_max_m_s2 != math.inf:
            object.__setattr__(self, "accel_max_m_s2",
                               val.number("accel_max_m_s2", self.accel_max_m_s2, 0.0, 5.0, lo_open=True))
        if not isinstance(self.name, str):
            raise FastrailError(f"name must be a string, got {self.name!r}")

    @property
    def effort_speeds_m_s(self):
        """Speeds of the effort curve [m/s] (a new float64 array)."""
        return np.array([p[0] for p in self.effort_curve], dtype=np.float64)

    @property
    def effort_forces_n(self):
        """Tractive efforts at those speeds [N] (a new float64 array)."""
        return np.array([p[1] for p in self.effort_curve], dtype=np.float64)

    @property
    def davis_coefficients(self):
        """``(A [N], B [N s/m], C [N s^2/m^2])`` of the resistance on ``mass_kg``."""
        return self.resistance.davis(self.mass_kg)

    @property
    def davis_a_n(self):
        return self.davis_coefficients[0]

    @property
    def davis_b_n_s_m(self):
        return self.davis_coefficients[1]

    @property
    def davis_c_n_s2_m2(self):
        return self.davis_coefficients[2]

    @property
    def efficiency_table(self):
        """The efficiency in effect as a map (a constant efficiency: its one-node map)."""
        return EfficiencyMap.constant(self.efficiency) if self.efficiency_map is None else self.efficiency_map

    def efficiency_at(self, v_m_s, force_n):
        """Efficiency from the energy input to the wheel (the constant, or the map interpolated
        bilinearly and clamped) [-].

        Parameters
        ----------
        v_m_s : float or numpy.ndarray
            Speed [m/s].
        force_n : float or numpy.ndarray
            Tractive effort at the wheel [N].
        """
        if self.efficiency_map is None:
            return self.efficiency if np.ndim(v_m_s) == 0 and np.ndim(force_n) == 0 else \
                np.full(np.broadcast(np.asarray(v_m_s), np.asarray(force_n)).shape, self.efficiency)
        return self.efficiency_map.at(v_m_s, force_n)

    def force_max_n(self, v_m_s):
        """Maximum tractive effort at speed ``v_m_s`` [N]: the curve interpolated linearly, constant
        beyond its first and last points (``numpy.interp``).

        Parameters
        ----------
        v_m_s : float or numpy.ndarray
            Speed [m/s].
        """
        f = np.interp(v_m_s, self.effort_speeds_m_s, self.effort_forces_n)
        return float(f) if np.ndim(f) == 0 else f

    def resistance_n(self, v_m_s):
        """Running resistance A + B v + C v^2 at speed ``v_m_s`` [N].

        Parameters
        ----------
        v_m_s : float or numpy.ndarray
            Speed [m/s].
        """
        a, b, c = self.davis_coefficients
        return a + b * np.asarray(v_m_s, dtype=np.float64) + c * np.asarray(v_m_s, dtype=np.float64) ** 2

    def replace(self, **changes):
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values, e.g. ``mass_kg=80e3`` (units as the fields').
        """
        return dataclasses.replace(self, **changes)


def _curve(curve, mass_kg):
    if isinstance(curve, (str, bytes)):
        raise FastrailError(f"effort_curve must be a list of (speed_m_s, force_n) points, got {curve!r}")
    try:
        items = list(curve)
    except TypeError:
        raise FastrailError(f"effort_curve must be a list of (speed_m_s, force_n) points, got {curve!r}") from None
    if not items:
        raise FastrailError("effort_curve must hold at least one (speed_m_s, force_n) point, got none")
    out = []
    for i, p in enumerate(items):
        try:
            v, f = p
        except (TypeError, ValueError):
            raise FastrailError(f"effort_curve[{i}] must be (speed_m_s, force_n), got {p!r}") from None
        v = val.number(f"effort_curve[{i}].speed_m_s", v, 0.0, 150.0)
        # a 1 s step cannot follow faster dynamics, and no rail vehicle has them
        f = val.number(f"effort_curve[{i}].force_n", f, 0.0, 5.0 * mass_kg)
        if out and v <= out[-1][0]:
            raise FastrailError(f"effort_curve speeds must be strictly increasing, but effort_curve[{i}].speed_m_s "
                                f"= {v:g} follows {out[-1][0]:g} m/s")
        out.append((v, f))
    if max(f for _, f in out) <= 0.0:
        raise FastrailError("effort_curve has no positive effort: at least one force_n must be > 0 N")
    return tuple(out)


@dataclass(frozen=True)
class DieselTractiveEffortVehicle(TractiveEffortVehicle):
    """A diesel vehicle given by its tractive-effort curve and its engine's fuel map.

    As :class:`TractiveEffortVehicle` for the motion; its cost is fuel [kg] (litres in the results,
    through ``fuel_density_kg_l``), booked the way the diesel-electric vehicle books its generator
    set's: the engine delivers the wheel power / efficiency (the constant or the map at the phase's
    mean speed and force) plus ``aux_power_w``, and burns the fuel map's rate at that power; coasting,
    braking and standing it delivers the auxiliaries alone (idling at ``aux_power_w`` = 0). No
    regeneration (``regen_fraction`` must be 0).

    Parameters
    ----------
    mass_kg : float
        Vehicle mass, the load included [kg].
    rot_factor : float
        Rotating-mass factor: the inertia is rot_factor x mass [-].
    effort_curve : sequence of (float, float)
        ``(speed_m_s, force_n)`` points of the maximum tractive effort at the wheel [m/s, N].
    brake_decel_m_s2 : float
        Full (service) braking deceleration, positive [m/s^2].
    resistance : Davis, Strahl, Sauthoff, Wende or Composite
        The running-resistance law (``fastrail.vehicles.resistance``), applied to ``mass_kg``.
    efficiency : float, optional
        Constant efficiency from the engine shaft to the wheel [-] (default 1.0 without a map).
    regen_fraction : float
        Must be 0 (no electric brake) [-].
    speed_max_m_s : float
        Maximum speed v_max [m/s].
    accel_max_m_s2 : float
        Comfort limit on the acceleration in traction (``inf``: none) [m/s^2].
    name : str
        Name shown in results.
    efficiency_map : EfficiencyMap or dict, optional
        Efficiency over (speed, tractive effort) instead of ``efficiency`` (exactly one in effect).
    engine : EngineFuelMap or dict
        Fuel rate over engine power (:class:`fastrail.vehicles.maps.EngineFuelMap`, or a dict of its
        fields).
    aux_power_w : float
        Auxiliaries the engine drives all the time [W].
    fuel_density_kg_l : float
        Fuel density [kg/l].
    """

    engine: object = None
    aux_power_w: float = 0.0
    fuel_density_kg_l: float = 0.835
    name: str = "diesel tractive-effort"

    kind = "diesel-tractive-effort"
    cost_is_energy = False  # fuel [kg]: the optimiser minimises fuel

    def __post_init__(self):
        super().__post_init__()
        e = as_record("engine", self.engine, EngineFuelMap, "fuel rate over engine power")
        object.__setattr__(self, "engine", e)
        if self.regen_fraction != 0.0:
            raise FastrailError(f"regen_fraction = {self.regen_fraction:g} must be 0 for a diesel vehicle (no "
                                "electric brake)")
        object.__setattr__(self, "aux_power_w", val.number("aux_power_w", self.aux_power_w, 0.0, 2e6))
        object.__setattr__(self, "fuel_density_kg_l",
                           val.number("fuel_density_kg_l", self.fuel_density_kg_l, 0.5, 1.2))

    def engine_power_w(self, v_m_s, force_n):
        """Engine power in traction: wheel power / efficiency plus the auxiliaries [W].

        Parameters
        ----------
        v_m_s : float or numpy.ndarray
            Speed [m/s].
        force_n : float or numpy.ndarray
            Tractive effort at the wheel, > 0 [N].
        """
        return force_n * v_m_s / self.efficiency_at(v_m_s, force_n) + self.aux_power_w

    def max_engine_power_w(self):
        """The largest engine power the effort curve can demand up to ``speed_max_m_s`` [W] (sampled)."""
        v = np.linspace(0.0, self.speed_max_m_s, 2001)
        f = self.force_max_n(v)
        return float(np.max(self.engine_power_w(v, f)))

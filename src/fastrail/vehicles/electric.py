"""Electric powertrains as frozen, validated data: electric with regenerative braking, diesel-electric
(series hybrid without storage) and battery-electric.

All three run on the simple vehicle's kernel branch (force and power caps, a constant efficiency
from the supply to the wheel, Davis resistance); they differ in the supply:

* :class:`ElectricVehicle` -- the overhead wire. Cost: net energy at the pantograph [J].
* :class:`DieselElectricVehicle` -- a diesel generator set whose engine runs, at every demanded
  electrical power, at the speed of least fuel on its Willans map (precomputed table). Cost: fuel.
* :class:`BatteryElectricVehicle` -- a battery (:class:`fastrail.Battery`), the only source,
  charged at every terminus. Cost: chemical battery energy (U_oc I integrated) [J].

The regeneration caps, efficiency and friction brake are those of :class:`ElectricVehicle`.
"""

import dataclasses
import math
from dataclasses import dataclass, field

from .. import validation as val
from ..errors import FastrailError
from .base import VehicleKind
from .components import RPM, Battery, Engine
from .conventional import check_running_gear

EFF_MIN = 0.01  # efficiencies below 1 % are input errors (and 1/eff would overflow on denormals)
BRAKE_DECEL_MIN = 0.05  # [m/s^2] the least deceleration an all-electric brake must give at the top speed


def _efficiency(name, value):
    return val.number(name, value, EFF_MIN, 1.0)


def _optional_cap(name, value):
    if value is None:
        return None
    return val.positive(name, value)


def _replace(obj, changes):
    return dataclasses.replace(obj, **changes)


@dataclass(frozen=True, kw_only=True)
class ElectricVehicle(VehicleKind):
    """Electric multiple unit on the overhead wire, with regenerative braking.

    Traction: force cap and power cap at the wheel, constant ``efficiency`` from the pantograph to
    the wheel (energy = wheel work / efficiency). Braking: the electric brake takes the braking
    force up to ``regen_force_max_n`` and ``regen_power_max_w`` / v (at the highest speed of the
    phase, so the power cap holds throughout) and returns ``regen_efficiency`` of its work at the
    wheel to the wire; the friction brake takes the rest. Auxiliaries draw ``aux_power_w`` from the
    wire all the time (standing included).

    ``friction_brake=False`` (benchmark cases): all braking is electric. The planner's braking
    curves use one constant deceleration b, so b is then lowered to one the electric brake can
    always give: b = min(brake_decel_m_s2, min(F_regen, P_regen / v_top) / (k1 m)), the weakest
    point of min(F_regen, P_regen / v) over 0 < v <= v_top, resistance not counted (it only helps).
    v_top is the highest speed the vehicle will run: ``speed_max_m_s`` or, on a line
    (``line_speed_max_m_s``, set by the solvers from the line's highest limit), the lower of the two.
    At least 0.05 m/s^2 is needed there. Braking to hold a limit downhill beyond the caps still needs friction; that share shows
    as ``braking work - electric brake work`` (``SectionResult.friction_brake_kwh``).

    Parameters
    ----------
    mass_kg : float
        Vehicle mass [kg].
    rot_factor : float
        Rotating-mass factor k1 [-].
    force_max_n : float
        Traction force cap at the wheel [N].
    power_max_w : float
        Traction power cap at the wheel [W].
    efficiency : float
        Constant efficiency from the pantograph to the wheel in traction, in (0, 1] [-].
    regen_efficiency : float
        Share of the electric brake's work at the wheel returned to the supply, in (0, 1] [-].
    regen_force_max_n : float, optional
        Electric brake force cap at the wheel [N]; None: no cap beyond the braking force.
    regen_power_max_w : float, optional
        Electric brake power cap at the wheel [W]; None: no cap.
    friction_brake : bool
        True: friction brakes take what the electric brake cannot; False: all braking electric.
    brake_decel_m_s2 : float
        Full braking deceleration of the planner [m/s^2].
    davis_a_n : float
        Davis resistance A [N].
    davis_b_n_s_m : float
        Davis resistance B [N s/m].
    davis_c_n_s2_m2 : float
        Davis resistance C [N s^2/m^2].
    aux_power_w : float
        Electrical auxiliaries (HVAC, lighting, compressors) drawn all the time [W].
    speed_max_m_s : float
        Maximum speed v_max [m/s].
    line_speed_max_m_s : float, optional
        Highest speed limit of the line the vehicle runs on [m/s] (set by the solvers,
        :meth:`on_line`); None: judged at ``speed_max_m_s``. Only the electric brake of
        ``friction_brake=False`` depends on it.
    name : str
        Name shown in results.
    """

    mass_kg: float
    rot_factor: float
    force_max_n: float
    power_max_w: float
    efficiency: float
    regen_efficiency: float
    regen_force_max_n: float = None
    regen_power_max_w: float = None
    friction_brake: bool = True
    brake_decel_m_s2: float
    davis_a_n: float
    davis_b_n_s_m: float
    davis_c_n_s2_m2: float
    aux_power_w: float = 0.0
    speed_max_m_s: float = 100.0
    line_speed_max_m_s: float = None
    name: str = field(default="electric")

    def __post_init__(self):
        check_running_gear(self)
        _efficiency("efficiency", self.efficiency)
        _efficiency("regen_efficiency", self.regen_efficiency)
        _optional_cap("regen_force_max_n", self.regen_force_max_n)
        _optional_cap("regen_power_max_w", self.regen_power_max_w)
        if not isinstance(self.friction_brake, bool):
            raise FastrailError(f"friction_brake must be true or false, got {self.friction_brake!r}")
        val.number("aux_power_w", self.aux_power_w, 0.0, 1e7)
        _optional_cap("line_speed_max_m_s", self.line_speed_max_m_s)
        if self.friction_brake:
            return
        if self.line_speed_max_m_s is None:
            # the power cap is judged on the line (the solvers' on_line); the force cap binds at any speed
            f = math.inf if self.regen_force_max_n is None else self.regen_force_max_n
            if f / (self.rot_factor * self.mass_kg) < BRAKE_DECEL_MIN:
                raise FastrailError(
                    f"friction_brake = false: the electric brake force cap regen_force_max_n = {f:g} N gives only "
                    f"{f / (self.rot_factor * self.mass_kg):.3g} m/s^2; at least {BRAKE_DECEL_MIN:g} m/s^2 is needed")
        elif self.planner_brake_decel_m_s2 < BRAKE_DECEL_MIN:
            where = ("the line's highest limit" if self.brake_speed_m_s < self.speed_max_m_s
                     else "the vehicle's top speed")
            raise FastrailError(
                f"friction_brake = false: the electric brake gives only {self.planner_brake_decel_m_s2:.3g} m/s^2 at "
                f"{self.brake_speed_m_s:g} m/s ({where}; regen_force_max_n, regen_power_max_w); at least "
                f"{BRAKE_DECEL_MIN:g} m/s^2 is needed")

    kind = "electric"
    cost_is_energy = True
    is_electric = True
    can_optimise_braking = True
    n_units = 1

    @property
    def accel_max_m_s2(self):
        return math.inf

    @property
    def brake_speed_m_s(self):
        """The highest speed the vehicle will run, where its electric brake is weakest: ``speed_max_m_s``,
        or the line's highest limit if lower (``line_speed_max_m_s``) [m/s]."""
        if self.line_speed_max_m_s is None:
            return self.speed_max_m_s
        return min(self.speed_max_m_s, self.line_speed_max_m_s)

    @property
    def electric_brake_decel_m_s2(self):
        """The deceleration the electric brake alone gives at its weakest speed (``brake_speed_m_s``) [m/s^2]."""
        f = math.inf if self.regen_force_max_n is None else self.regen_force_max_n
        if self.regen_power_max_w is not None:
            f = min(f, self.regen_power_max_w / self.brake_speed_m_s)
        return f / (self.rot_factor * self.mass_kg)

    def on_line(self, top_speed_m_s):
        """The vehicle as it runs on a line whose highest limit is ``top_speed_m_s`` [m/s]: only an
        all-electric brake (``friction_brake=False``) is judged there; otherwise the vehicle itself.

        Parameters
        ----------
        top_speed_m_s : float
            The line's highest speed limit [m/s].
        """
        if self.friction_brake or self.line_speed_max_m_s == top_speed_m_s:
            return self
        return self.replace(line_speed_max_m_s=float(top_speed_m_s))

    @property
    def planner_brake_decel_m_s2(self):
        """The planner's braking deceleration b: the full one, or with ``friction_brake=False`` the
        most the electric brake can always give [m/s^2]."""
        if self.friction_brake:
            return self.brake_decel_m_s2
        return min(self.brake_decel_m_s2, self.electric_brake_decel_m_s2)

    def replace(self, **changes):
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values, e.g. ``mass_kg=80e3`` (units as the fields').
        """
        return _replace(self, changes)


def genset_max_power_w(engine, n_engines, generator_efficiency):
    """Largest electrical power of the generator set [W]: every engine at its full-load point,
    less the mechanical auxiliaries of eq. (1), times the generator efficiency."""
    best = 0.0
    n = 2000
    for i in range(n + 1):
        rpm = engine.idle_speed_rpm + (engine.max_speed_rpm - engine.idle_speed_rpm) * i / n
        p_full = engine.full_load_torque_at(rpm) * rpm * RPM
        best = max(best, (1.0 - engine.aux_cooling_share) * p_full - engine.aux_const_w)
    return n_engines * generator_efficiency * best


@dataclass(frozen=True, kw_only=True)
class DieselElectricVehicle(VehicleKind):
    """Series hybrid without storage: diesel engines drive generators feeding electric traction motors.

    The engine speed is free (no gearbox): at every electrical power asked of the generator set, the
    engines (all running, sharing it equally) run at the speed of least fuel on their Willans map
    within the full-load curve -- the lowest speed that can give the power, since friction rises
    with speed. A table fuel_rate(P_el) is built when packing; the kernel looks it up. Without
    traction the engines deliver the electrical auxiliaries only (idle when there are none).
    Braking is friction (or resistor dynamic) braking only: nothing is recovered.

    The wheel power cap is ``power_max_w`` or what the generator set gives, whichever is lower.

    Parameters
    ----------
    mass_kg : float
        Vehicle mass [kg].
    rot_factor : float
        Rotating-mass factor k1 [-].
    force_max_n : float
        Traction force cap at the wheel [N].
    power_max_w : float
        Traction motors' power cap at the wheel [W].
    efficiency : float
        Constant efficiency from the generator terminals (DC link) to the wheel [-].
    engine : Engine
        The diesel engine of one generator set (full-load curve, auxiliaries, Willans map).
    n_engines : int
        Generator sets [-].
    generator_efficiency : float
        Generator and rectifier efficiency, shaft to DC link [-].
    brake_decel_m_s2 : float
        Full braking deceleration of the planner [m/s^2].
    davis_a_n : float
        Davis resistance A [N].
    davis_b_n_s_m : float
        Davis resistance B [N s/m].
    davis_c_n_s2_m2 : float
        Davis resistance C [N s^2/m^2].
    aux_power_w : float
        Electrical auxiliaries fed by the generator set all the time [W].
    speed_max_m_s : float
        Maximum speed v_max [m/s].
    fuel_density_kg_l : float
        Fuel density [kg/l].
    name : str
        Name shown in results.
    """

    mass_kg: float
    rot_factor: float
    force_max_n: float
    power_max_w: float
    efficiency: float
    engine: Engine
    n_engines: int = 1
    generator_efficiency: float
    brake_decel_m_s2: float
    davis_a_n: float
    davis_b_n_s_m: float
    davis_c_n_s2_m2: float
    aux_power_w: float = 0.0
    speed_max_m_s: float = 100.0
    fuel_density_kg_l: float = 0.835
    name: str = field(default="diesel-electric")

    def __post_init__(self):
        check_running_gear(self)
        _efficiency("efficiency", self.efficiency)
        val.number("aux_power_w", self.aux_power_w, 0.0, 1e7)
        if not isinstance(self.engine, Engine):
            raise FastrailError("engine must be a fastrail.Engine")
        val.integer("n_engines", self.n_engines, 1, 16)
        _efficiency("generator_efficiency", self.generator_efficiency)
        val.number("fuel_density_kg_l", self.fuel_density_kg_l, 0.5, 1.2)
        if self.aux_power_w >= self.genset_power_max_w:
            raise FastrailError(f"aux_power_w = {self.aux_power_w:g} W exceeds what the generator set gives "
                                f"({self.genset_power_max_w:.0f} W)")

    kind = "diesel-electric"
    is_electric = True
    n_units = 1
    friction_brake = True
    regen_efficiency = 0.0

    @property
    def accel_max_m_s2(self):
        return math.inf

    @property
    def planner_brake_decel_m_s2(self):
        return self.brake_decel_m_s2

    @property
    def genset_power_max_w(self):
        """Largest electrical power of the generator set [W]."""
        return genset_max_power_w(self.engine, self.n_engines, self.generator_efficiency)

    @property
    def wheel_power_max_w(self):
        """The wheel power cap: the motors' or what the generator set gives after the auxiliaries [W]."""
        return min(self.power_max_w, (self.genset_power_max_w - self.aux_power_w) * self.efficiency)

    def replace(self, **changes):
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values, e.g. ``n_engines=2`` (units as the fields').
        """
        return _replace(self, changes)


@dataclass(frozen=True, kw_only=True)
class BatteryElectricVehicle(VehicleKind):
    """Battery-electric multiple unit: the electric vehicle ``traction`` fed by ``battery`` alone.

    Traction and auxiliaries draw from the battery; the electric brake charges it within its
    charge power and current limits and the SOC window (the friction brake takes the rest). The
    battery is charged at every terminus: each run of the journey (forth, back) starts at
    ``battery.soc_start``. The wheel power cap is lowered to what the battery can always deliver
    (its discharge limits at the SOC floor, after the auxiliaries), so the trajectory never depends
    on the SOC; the SOC floor is the one limit that can bind, and the journey is then infeasible.

    ``battery`` is the vehicle's whole battery (not per unit); its mass is in ``traction.mass_kg``.

    Parameters
    ----------
    traction : ElectricVehicle
        The vehicle with its electric traction, brakes, resistance and auxiliaries.
    battery : Battery
        The traction battery of the whole vehicle.
    charging_efficiency : float
        Grid to battery (charger and charging losses), for the grid energy of a comparison [-].
    name : str
        Name shown in results.
    """

    traction: ElectricVehicle
    battery: Battery
    charging_efficiency: float = 0.95
    name: str = field(default="battery-electric")

    def __post_init__(self):
        if not isinstance(self.traction, ElectricVehicle):
            raise FastrailError("traction must be a fastrail.ElectricVehicle")
        if not isinstance(self.battery, Battery):
            raise FastrailError("battery must be a fastrail.Battery")
        _efficiency("charging_efficiency", self.charging_efficiency)
        if self.discharge_power_max_w <= self.traction.aux_power_w:
            raise FastrailError(
                f"the battery delivers at most {self.discharge_power_max_w:.0f} W at its SOC floor, not more than the "
                f"auxiliaries' {self.traction.aux_power_w:g} W")

    kind = "battery-electric"
    cost_is_energy = True
    is_electric = True
    runs_on_battery = True
    can_optimise_braking = True

    @property
    def has_battery(self):
        return True

    def planning_vehicle(self):
        return self.as_electric()

    def on_line(self, top_speed_m_s):
        """The vehicle on a line whose highest limit is ``top_speed_m_s`` (its traction's :meth:`ElectricVehicle.on_line`).

        Parameters
        ----------
        top_speed_m_s : float
            The line's highest speed limit [m/s].
        """
        traction = self.traction.on_line(top_speed_m_s)
        return self if traction is self.traction else self.replace(traction=traction)
    n_units = 1

    mass_kg = property(lambda self: self.traction.mass_kg)
    rot_factor = property(lambda self: self.traction.rot_factor)
    brake_decel_m_s2 = property(lambda self: self.traction.brake_decel_m_s2)
    planner_brake_decel_m_s2 = property(lambda self: self.traction.planner_brake_decel_m_s2)
    speed_max_m_s = property(lambda self: self.traction.speed_max_m_s)
    accel_max_m_s2 = property(lambda self: self.traction.accel_max_m_s2)
    aux_power_w = property(lambda self: self.traction.aux_power_w)
    regen_efficiency = property(lambda self: self.traction.regen_efficiency)

    @property
    def discharge_power_max_w(self):
        """Terminal power the battery can always deliver: its power and current limits at the SOC floor [W]."""
        b = self.battery
        u = b.ocv(b.soc_min)
        i = min(b.current_discharge_max_a, u / (2.0 * b.resistance_ohm))
        return min(b.power_discharge_max_w, u * i - b.resistance_ohm * i * i)

    @property
    def charge_power_max_w(self):
        """Terminal charging power the battery always accepts below soc_max (at the SOC floor's voltage) [W]."""
        b = self.battery
        u = b.ocv(b.soc_min)
        i = b.current_charge_max_a
        return min(b.power_charge_max_w, u * i + b.resistance_ohm * i * i)

    def as_electric(self):
        """The electric vehicle the planner optimises: wheel power cap within the battery's discharge
        limit, electric-brake power cap within its charge limit (plus the auxiliaries, which take
        regenerated power first)."""
        t = self.traction
        p_trac = min(t.power_max_w, (self.discharge_power_max_w - t.aux_power_w) * t.efficiency)
        p_regen = (self.charge_power_max_w + t.aux_power_w) / t.regen_efficiency
        if t.regen_power_max_w is not None:
            p_regen = min(p_regen, t.regen_power_max_w)
        return t.replace(power_max_w=p_trac, regen_power_max_w=p_regen, name=self.name)

    def replace(self, **changes):
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values, e.g. ``charging_efficiency=0.9``.
        """
        return _replace(self, changes)


ELECTRIC_KINDS = ("electric", "diesel-electric", "battery-electric")


# --- TOML



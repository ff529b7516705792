"""Vehicles as frozen, validated data: the hydro-mechanic diesel multiple unit and a simple vehicle.

Built-in vehicles live in ``fastrail/data/<name>.toml`` (each value with its source); users pass a
name or a path to :func:`load_vehicle`, or build the dataclasses in code. Units are SI throughout
except where a name says otherwise (``_rpm``, ``_kmh``).
"""

import dataclasses
import math
from dataclasses import dataclass, field

from .. import validation as val
from ..errors import FastrailError
from .base import VehicleKind
from .components import GRAVITY_M_S2, RPM, Engine, Gearbox, TorqueConverter


@dataclass(frozen=True)
class HydroMechanicVehicle(VehicleKind):
    """Diesel multiple unit with hydro-mechanic transmission (paper Sec. II-A).

    One propulsion unit (engine, converter gearbox, axle gear) per coach; one is simulated and the
    fuel multiplied by ``n_units``, as in the paper. Resistance per eqs. (4)-(6) with the total
    mass in the rolling term (the paper's m_axle read as the mass on all axles).

    Parameters
    ----------
    mass_kg : float
        Vehicle mass m_veh [kg].
    rot_factor : float
        Rotating-mass factor k1 of eq. (2) [-].
    n_units : int
        Number of propulsion units (one per coach); one is simulated, its fuel multiplied.
    driven_mass_kg : float
        Mass on the driven axles, for the adhesion limit [kg].
    adhesion_coefficient : float
        Adhesion coefficient of the driven axles: traction <= coefficient x driven mass x g [-].
    accel_max_m_s2 : float
        Comfort limit a_max on the acceleration in traction [m/s^2].
    brake_decel_m_s2 : float
        Full braking deceleration [m/s^2].
    speed_max_m_s : float
        Maximum speed v_max; the desired speed is v_d = p_va v_max [m/s].
    rolling_coefficient : float
        Rolling-resistance coefficient c_r of eq. (5) [-].
    drag_coefficient : float
        Air-drag coefficient c_w of eq. (6) [-].
    frontal_area_m2 : float
        Front surface A_veh of eq. (6) [m^2].
    air_density_kg_m3 : float
        Air density rho_air of eq. (6) [kg/m^3].
    axle_ratio : float
        Axle-gear ratio [-].
    axle_efficiency : float
        Axle-gear efficiency [-].
    wheel_radius_m : float
        Wheel radius [m].
    fuel_density_kg_l : float
        Fuel density, to report litres [kg/l].
    engine : Engine
        The engine of one propulsion unit.
    converter : TorqueConverter
        The start-up torque converter of first gear.
    gearbox : Gearbox
        The gearbox and its shift schedule.
    clutch_efficiency : float
        Clutch C between the engine and the gearbox input (the hybrid's C1), a constant efficiency
        [-]. The paper represents its clutches "by constant efficiency factors" (Sec. III) without a
        value; 0.99 is assumed (a closed wet clutch's drag and pump losses, ~1 %) and is the same
        model and value as the hybrid's C1, so diesel and hybrid compare like for like.
    name : str
        Name shown in results.
    """

    mass_kg: float
    rot_factor: float
    n_units: int
    driven_mass_kg: float
    adhesion_coefficient: float
    accel_max_m_s2: float
    brake_decel_m_s2: float
    speed_max_m_s: float
    rolling_coefficient: float
    drag_coefficient: float
    frontal_area_m2: float
    air_density_kg_m3: float
    axle_ratio: float
    axle_efficiency: float
    wheel_radius_m: float
    fuel_density_kg_l: float
    engine: Engine
    converter: TorqueConverter
    gearbox: Gearbox
    name: str = "custom"
    clutch_efficiency: float = 0.99

    def __post_init__(self):
        val.number("mass_kg", self.mass_kg, 1000.0, 1e7)
        val.number("rot_factor", self.rot_factor, 1.0, 2.0)
        val.number("clutch_efficiency", self.clutch_efficiency, 0.01, 1.0)
        val.integer("n_units", self.n_units, 1, 20)
        val.number("driven_mass_kg", self.driven_mass_kg, 0.0, self.mass_kg, lo_open=True)
        val.number("adhesion_coefficient", self.adhesion_coefficient, 0.0, 1.0, lo_open=True)
        val.number("accel_max_m_s2", self.accel_max_m_s2, 0.0, 5.0, lo_open=True)
        val.number("brake_decel_m_s2", self.brake_decel_m_s2, 0.05, 5.0)
        val.number("speed_max_m_s", self.speed_max_m_s, 1.0, 150.0)
        val.number("rolling_coefficient", self.rolling_coefficient, 0.0, 0.1)
        val.number("drag_coefficient", self.drag_coefficient, 0.0, 5.0)
        val.number("frontal_area_m2", self.frontal_area_m2, 0.0, 100.0)
        val.number("air_density_kg_m3", self.air_density_kg_m3, 0.0, 5.0)
        val.number("axle_ratio", self.axle_ratio, 0.1, 50.0)
        val.number("axle_efficiency", self.axle_efficiency, 0.01, 1.0)
        val.number("wheel_radius_m", self.wheel_radius_m, 0.1, 2.0)
        val.number("fuel_density_kg_l", self.fuel_density_kg_l, 0.1, 2.0)
        for name, kind in (("engine", Engine), ("converter", TorqueConverter), ("gearbox", Gearbox)):
            if not isinstance(getattr(self, name), kind):
                raise FastrailError(f"{name} must be a fastrail.{kind.__name__}")
        top_speed_rpm = (self.speed_max_m_s / self.wheel_radius_m * self.axle_ratio
                         * self.gearbox.ratios[-1] / RPM)
        if top_speed_rpm > self.engine.max_speed_rpm:
            raise FastrailError(
                f"speed_max_m_s = {self.speed_max_m_s:g} needs {top_speed_rpm:.0f} rpm in top gear, above "
                f"engine.max_speed_rpm = {self.engine.max_speed_rpm:g}; allowed speed_max_m_s <= "
                f"{self.speed_max_m_s * self.engine.max_speed_rpm / top_speed_rpm:.2f}"
            )

    kind = "hydro-mechanic"

    @property
    def traction_force_max_n(self):
        """Adhesion cap of the whole vehicle [N]."""
        return self.adhesion_coefficient * self.driven_mass_kg * GRAVITY_M_S2

    def replace(self, **changes):
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values, e.g. ``mass_kg=80e3`` (units as the fields').
        """
        return dataclasses.replace(self, **changes)


def check_running_gear(v):
    """The fields every vehicle of the simple kernel kind shares (simple, electric, diesel-electric):
    mass, rotating-mass factor, force and power caps, braking, Davis resistance, top speed."""
    val.number("mass_kg", v.mass_kg, 1000.0, 1e8)
    val.number("rot_factor", v.rot_factor, 1.0, 2.0)
    # a 1 s step cannot follow faster dynamics, and no rail vehicle has them
    val.number("force_max_n", v.force_max_n, 0.0, 5.0 * v.mass_kg, lo_open=True)
    val.positive("power_max_w", v.power_max_w)
    val.number("brake_decel_m_s2", v.brake_decel_m_s2, 0.05, 5.0)
    val.number("davis_a_n", v.davis_a_n, 0.0, 0.05 * v.mass_kg * GRAVITY_M_S2)  # <= 5 % of the weight
    val.number("davis_b_n_s_m", v.davis_b_n_s_m, 0.0, 1e6)
    val.number("davis_c_n_s2_m2", v.davis_c_n_s2_m2, 0.0, 1e5)
    val.number("speed_max_m_s", v.speed_max_m_s, 1.0, 150.0)


@dataclass(frozen=True)
class SimpleVehicle(VehicleKind):
    """Textbook vehicle: force and power caps, constant efficiency, Davis resistance A + B v + C v^2.

    Its "fuel" is energy: wheel traction work / efficiency, less ``regen_fraction`` of the braking
    work at the wheel (reported in kWh).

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
    brake_decel_m_s2 : float
        Full braking deceleration [m/s^2].
    davis_a_n : float
        Davis resistance A [N].
    davis_b_n_s_m : float
        Davis resistance B [N s/m].
    davis_c_n_s2_m2 : float
        Davis resistance C [N s^2/m^2].
    efficiency : float
        Constant efficiency from energy input to the wheel [-].
    regen_fraction : float
        Share of the braking work at the wheel recovered [-].
    speed_max_m_s : float
        Maximum speed v_max [m/s].
    name : str
        Name shown in results.
    """

    mass_kg: float
    rot_factor: float
    force_max_n: float
    power_max_w: float
    brake_decel_m_s2: float
    davis_a_n: float
    davis_b_n_s_m: float
    davis_c_n_s2_m2: float
    efficiency: float
    regen_fraction: float = 0.0
    speed_max_m_s: float = 100.0
    name: str = field(default="simple")

    def __post_init__(self):
        check_running_gear(self)
        val.number("efficiency", self.efficiency, 0.01, 1.0)
        val.number("regen_fraction", self.regen_fraction, 0.0, 1.0)

    kind = "simple"
    cost_is_energy = True
    n_units = 1

    @property
    def accel_max_m_s2(self):
        return math.inf

    def replace(self, **changes):
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values, e.g. ``mass_kg=80e3`` (units as the fields').
        """
        return dataclasses.replace(self, **changes)



"""The parallel hybrid (paper Sec. III): motor/generator, current converter, clutches, battery.

A :class:`HybridVehicle` is a :class:`~fastrail.vehicle.HydroMechanicVehicle` plus extra mass,
an electric motor/generator (M/G) on the drive shaft before the gearbox, a Li-ion battery and the
split of the constant auxiliaries into a mechanical and an electrical part (eq. 8). Like the rest of
the powertrain, the M/G and the battery are given per propulsion unit: one unit is simulated.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np

from . import validation as val
from .errors import FastrailError
from .vehicle import RPM, HydroMechanicVehicle

# energy management in traction (kernels.params.MotorGenerator.strategy): the paper's constant split, or ECMS
STRATEGY_CODES = {"constant": 0.0, "ecms": 1.0}


@dataclass(frozen=True)
class MotorGenerator:
    """Electric motor/generator with its current converter and the two clutches.

    Torque limit ``torque_max_nm`` up to the base speed, then the power limit; the same in both
    directions. Losses P_loss = copper * T^2 + iron * w + constant [W] (T [N m], w [rad/s]) make
    the static efficiency map over speed x torque: motoring P_el = P_mech + P_loss, generating
    P_el = P_mech - P_loss (P_mech < 0). The current converter, clutch C1 (engine) and clutch C2
    (M/G) have constant efficiencies.

    Parameters
    ----------
    torque_max_nm : float
        Torque limit up to the base speed, motoring and generating [N m].
    power_max_w : float
        Mechanical power limit above the base speed [W].
    speed_max_rpm : float
        Highest shaft speed; must reach the engine's maximum speed (same shaft) [rpm].
    loss_copper_w_per_nm2 : float
        Copper-loss coefficient: loss = coefficient x torque^2 [W/(N m)^2].
    loss_iron_w_s : float
        Iron-loss coefficient: loss = coefficient x shaft speed [W s].
    loss_constant_w : float
        Constant loss whenever the M/G turns [W].
    converter_efficiency : float
        Current-converter efficiency, constant [-].
    clutch_engine_efficiency : float
        Clutch C1 (engine side) efficiency, constant [-].
    clutch_mg_efficiency : float
        Clutch C2 (M/G side) efficiency, constant [-].
    """

    torque_max_nm: float
    power_max_w: float
    speed_max_rpm: float
    loss_copper_w_per_nm2: float
    loss_iron_w_s: float
    loss_constant_w: float
    converter_efficiency: float
    clutch_engine_efficiency: float
    clutch_mg_efficiency: float

    def __post_init__(self):
        val.positive("motor_generator.torque_max_nm", self.torque_max_nm)
        val.positive("motor_generator.power_max_w", self.power_max_w)
        val.number("motor_generator.speed_max_rpm", self.speed_max_rpm, 100.0, 20000.0)
        val.number("motor_generator.loss_copper_w_per_nm2", self.loss_copper_w_per_nm2, 0.0, 10.0)
        val.number("motor_generator.loss_iron_w_s", self.loss_iron_w_s, 0.0, 1e4)
        val.number("motor_generator.loss_constant_w", self.loss_constant_w, 0.0, 1e5)
        for name in ("converter_efficiency", "clutch_engine_efficiency", "clutch_mg_efficiency"):
            val.number(f"motor_generator.{name}", getattr(self, name), 0.01, 1.0)

    def loss_w(self, torque_nm, speed_rad_s):
        """Losses of the M/G at an operating point [W].

        Parameters
        ----------
        torque_nm : float
            Shaft torque, > 0 motoring [N m].
        speed_rad_s : float
            Shaft speed [rad/s].
        """
        return (self.loss_copper_w_per_nm2 * torque_nm**2 + self.loss_iron_w_s * speed_rad_s
                + self.loss_constant_w)

    def efficiency(self, torque_nm, speed_rad_s):
        """Static efficiency map [-] (motoring for torque > 0, generating for torque < 0).

        Parameters
        ----------
        torque_nm : float
            Shaft torque, > 0 motoring [N m].
        speed_rad_s : float
            Shaft speed, > 0 [rad/s].
        """
        p = abs(torque_nm) * speed_rad_s
        loss = self.loss_w(torque_nm, speed_rad_s)
        return p / (p + loss) if torque_nm >= 0 else max(p - loss, 0.0) / p


@dataclass(frozen=True)
class Battery:
    """Li-ion battery: open-circuit voltage over state of charge in series with a resistance.

    Terminal power P = U_oc(SOC) I - R I^2 (discharge positive); SOC falls by I dt / capacity.

    Parameters
    ----------
    capacity_wh : float
        Energy capacity at the nominal voltage [Wh].
    nominal_voltage_v : float
        Nominal voltage, converts the capacity to charge [V].
    ocv_soc : sequence of float
        States of charge of the open-circuit-voltage curve, from 0 to 1, increasing [-].
    ocv_v : sequence of float
        Open-circuit voltage at those states of charge [V].
    resistance_ohm : float
        Internal series resistance [ohm].
    soc_min : float
        Lowest state of charge allowed [-].
    soc_max : float
        Highest state of charge allowed [-].
    soc_start : float
        State of charge at the start of every subsection (balanced to it at the end) [-].
    power_charge_max_w : float
        Charging power limit at the terminals [W].
    power_discharge_max_w : float
        Discharging power limit at the terminals [W].
    current_charge_max_a : float
        Charging current limit [A].
    current_discharge_max_a : float
        Discharging current limit [A].
    """

    capacity_wh: float
    nominal_voltage_v: float
    ocv_soc: tuple
    ocv_v: tuple
    resistance_ohm: float
    soc_min: float
    soc_max: float
    soc_start: float
    power_charge_max_w: float
    power_discharge_max_w: float
    current_charge_max_a: float
    current_discharge_max_a: float

    def __post_init__(self):
        val.number("battery.capacity_wh", self.capacity_wh, 0.0, 1e8, lo_open=True)
        val.positive("battery.nominal_voltage_v", self.nominal_voltage_v)
        soc = val.array("battery.ocv_soc", self.ocv_soc, 0.0, 1.0, min_len=2, increasing=True)
        u = val.array("battery.ocv_v", self.ocv_v, 0.0, 1e5, lo_open=True)
        val.same_length("battery.ocv_soc", soc, "battery.ocv_v", u)
        if soc[0] != 0.0 or soc[-1] != 1.0:
            raise FastrailError("battery.ocv_soc must run from 0 to 1")
        val.number("battery.resistance_ohm", self.resistance_ohm, 0.0, 100.0, lo_open=True)
        lo = val.number("battery.soc_min", self.soc_min, 0.0, 1.0)
        hi = val.number("battery.soc_max", self.soc_max, 0.0, 1.0)
        if hi <= lo:
            raise FastrailError(f"battery SOC window inverted: soc_min = {lo:g} must be below soc_max = {hi:g}")
        val.number("battery.soc_start", self.soc_start, lo, hi)
        for name in ("power_charge_max_w", "power_discharge_max_w", "current_charge_max_a",
                     "current_discharge_max_a"):
            val.positive(f"battery.{name}", getattr(self, name))
        object.__setattr__(self, "ocv_soc", tuple(float(x) for x in soc))
        object.__setattr__(self, "ocv_v", tuple(float(x) for x in u))

    @property
    def capacity_as(self):
        """Charge capacity [A s] at the nominal voltage."""
        return self.capacity_wh * 3600.0 / self.nominal_voltage_v

    def ocv(self, soc):
        """Open-circuit voltage [V], interpolated on the curve.

        Parameters
        ----------
        soc : float
            State of charge [-].
        """
        return float(np.interp(soc, self.ocv_soc, self.ocv_v))


@dataclass(frozen=True)
class HybridVehicle:
    """Parallel hybrid: the diesel vehicle + ``extra_mass_kg``, an M/G and a battery per unit.

    ``aux_electric_share`` is p_el of eq. (8): that share of P_aux,c is electrical and drawn from
    the battery; the rest stays mechanical on the engine. ``mg_enabled=False`` switches the M/G and
    the battery off: the vehicle is then the diesel vehicle with the extra mass, every auxiliary
    mechanical ("purely diesel-driven", as the paper's hybrid time-optimal run).

    Parameters
    ----------
    diesel : HydroMechanicVehicle
        The diesel vehicle the hybrid is built on.
    motor_generator : MotorGenerator
        The M/G of one propulsion unit, with its converter and clutches.
    battery : Battery
        The battery of one propulsion unit.
    extra_mass_kg : float
        Mass added by the hybrid components (3000 kg in the paper) [kg].
    aux_electric_share : float
        Electrical share p_el of the constant auxiliaries, eq. (8) [-].
    mg_enabled : bool
        False switches the M/G and the battery off (purely diesel-driven).
    name : str
        Name shown in results.
    strategy : str
        Energy management in traction: ``"constant"`` -- the M/G takes the share x of the shaft
        power (eq. 9); ``"ecms"`` -- the M/G power minimising fuel rate + s x chemical battery
        power at every traction phase, s = s0 8^(-x) (see ``fastrail.energy_management``).
    """

    diesel: HydroMechanicVehicle
    motor_generator: MotorGenerator
    battery: Battery
    extra_mass_kg: float = 3000.0
    aux_electric_share: float = 0.5
    mg_enabled: bool = True
    name: str = "hybrid"
    strategy: str = "constant"

    def __post_init__(self):
        if not isinstance(self.diesel, HydroMechanicVehicle):
            raise FastrailError("diesel must be a fastrail.HydroMechanicVehicle")
        if not isinstance(self.motor_generator, MotorGenerator):
            raise FastrailError("motor_generator must be a fastrail.MotorGenerator")
        if not isinstance(self.battery, Battery):
            raise FastrailError("battery must be a fastrail.Battery")
        val.number("extra_mass_kg", self.extra_mass_kg, 0.0, 1e6)
        val.number("aux_electric_share", self.aux_electric_share, 0.0, 1.0)
        if not isinstance(self.mg_enabled, bool):
            raise FastrailError(f"mg_enabled must be true or false, got {self.mg_enabled!r}")
        if self.strategy not in STRATEGY_CODES:
            raise FastrailError(f"strategy = {self.strategy!r} is unknown; allowed: "
                                + ", ".join(repr(k) for k in STRATEGY_CODES))
        if self.motor_generator.speed_max_rpm < self.diesel.engine.max_speed_rpm:
            raise FastrailError(
                f"motor_generator.speed_max_rpm = {self.motor_generator.speed_max_rpm:g} must reach the engine's "
                f"maximum speed {self.diesel.engine.max_speed_rpm:g} rpm (same shaft)"
            )

    kind = "hybrid"

    @property
    def mass_kg(self):
        return self.diesel.mass_kg + self.extra_mass_kg

    @property
    def n_units(self):
        return self.diesel.n_units

    @property
    def traction_force_max_n(self):
        return self.diesel.traction_force_max_n

    # the diesel fields that results and checks read
    rot_factor = property(lambda self: self.diesel.rot_factor)
    engine = property(lambda self: self.diesel.engine)
    gearbox = property(lambda self: self.diesel.gearbox)
    fuel_density_kg_l = property(lambda self: self.diesel.fuel_density_kg_l)
    accel_max_m_s2 = property(lambda self: self.diesel.accel_max_m_s2)
    brake_decel_m_s2 = property(lambda self: self.diesel.brake_decel_m_s2)
    speed_max_m_s = property(lambda self: self.diesel.speed_max_m_s)

    def as_diesel(self):
        """The diesel vehicle with the hybrid's mass (what the hybrid is with the M/G off)."""
        return self.diesel.replace(mass_kg=self.mass_kg)

    def replace(self, **changes):
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values, e.g. ``extra_mass_kg=5000.0`` (units as the fields').
        """
        return dataclasses.replace(self, **changes)


def mg_torque_limit(mg, w):
    """Torque limit of the M/G at shaft speed ``w`` [rad/s] (both directions) [N m]."""
    if w <= 0.0:
        return mg.torque_max_nm
    if w > mg.speed_max_rpm * RPM:
        return 0.0
    return min(mg.torque_max_nm, mg.power_max_w / w)



"""The parallel hybrid (paper Sec. III): motor/generator, current converter, clutches, battery.

A :class:`HybridVehicle` is a :class:`~fastrail.vehicles.conventional.HydroMechanicVehicle` plus extra mass,
an electric motor/generator (M/G) on the drive shaft before the gearbox, a Li-ion battery and the
split of the constant auxiliaries into a mechanical and an electrical part (eq. 8). Like the rest of
the powertrain, the M/G and the battery are given per propulsion unit: one unit is simulated.
"""

import dataclasses
from dataclasses import dataclass

from .. import validation as val
from ..errors import FastrailError
from .base import VehicleKind
from .components import RPM, Battery, MotorGenerator
from .conventional import HydroMechanicVehicle

# energy management in traction (kernels.params.MotorGenerator.strategy): the paper's constant split, or ECMS
STRATEGY_CODES = {"constant": 0.0, "ecms": 1.0}


@dataclass(frozen=True)
class HybridVehicle(VehicleKind):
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
        power at every traction phase, s = s0 8^(-x) (see ``fastrail.solve.energy_management``).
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
        if self.motor_generator.clutch_engine_efficiency != self.diesel.clutch_efficiency:
            # C1 is the diesel's clutch C: one model, so that diesel and hybrid compare like for like
            raise FastrailError(
                f"motor_generator.clutch_engine_efficiency = {self.motor_generator.clutch_engine_efficiency:g} must "
                f"equal the diesel's clutch_efficiency = {self.diesel.clutch_efficiency:g} (C1 is its clutch C)")
        if self.motor_generator.speed_max_rpm < self.diesel.engine.max_speed_rpm:
            raise FastrailError(
                f"motor_generator.speed_max_rpm = {self.motor_generator.speed_max_rpm:g} must reach the engine's "
                f"maximum speed {self.diesel.engine.max_speed_rpm:g} rpm (same shaft)"
            )

    kind = "hybrid"

    @property
    def hybrid_active(self):
        return self.mg_enabled

    @property
    def has_battery(self):
        return self.mg_enabled

    @property
    def can_optimise_braking(self):
        return self.mg_enabled

    def timing_vehicle(self):
        return self.diesel

    def fastest_vehicle(self):
        return self.replace(mg_enabled=False)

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



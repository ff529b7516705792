"""The powertrain components as frozen, validated data: engine, torque converter, gearbox, motor/generator, battery.

Vehicles (``fastrail.vehicles.conventional``, ``.hybrid``, ``.electric``) are built from them. Units
are SI throughout except where a name says otherwise (``_rpm``, ``_kmh``).
"""

import math
from dataclasses import dataclass

import numpy as np

from .. import validation as val
from ..errors import FastrailError

RPM = 2.0 * math.pi / 60.0  # rad/s per rpm

GRAVITY_M_S2 = 9.81

@dataclass(frozen=True)
class Engine:
    """Diesel engine of one propulsion unit, with auxiliaries (eq. 1) and a Willans fuel map.

    Fuel mass flow = (shaft power + friction power) / (indicated efficiency * lower heating
    value), friction power = fmep(n) * displacement * n / 120 with fmep = const + slope * n/1000.

    Parameters
    ----------
    idle_speed_rpm : float
        Idle speed [rpm]; the engine idles with the clutch open while coasting, braking, standing.
    max_speed_rpm : float
        Highest engine speed [rpm].
    full_load_speed_rpm : sequence of float
        Speeds of the full-load curve, increasing, covering idle to maximum speed [rpm].
    full_load_torque_nm : sequence of float
        Full-load torque at those speeds [N m].
    aux_const_w : float
        Constant auxiliary power P_aux,c per engine, eq. (1) [W].
    aux_cooling_share : float
        Load-dependent cooling share p_m of eq. (1): P_aux,m = P_aux,c + p_m P_ICE [-].
    indicated_efficiency : float
        Indicated efficiency of the Willans map [-].
    fuel_lhv_j_kg : float
        Lower heating value of the fuel [J/kg].
    displacement_m3 : float
        Swept volume [m^3].
    fmep_const_pa : float
        Friction mean effective pressure at zero speed [Pa].
    fmep_per_krpm_pa : float
        Rise of the friction mean effective pressure per 1000 rpm [Pa].
    """

    idle_speed_rpm: float
    max_speed_rpm: float
    full_load_speed_rpm: tuple
    full_load_torque_nm: tuple
    aux_const_w: float
    aux_cooling_share: float
    indicated_efficiency: float
    fuel_lhv_j_kg: float
    displacement_m3: float
    fmep_const_pa: float
    fmep_per_krpm_pa: float

    def __post_init__(self):
        val.number("engine.idle_speed_rpm", self.idle_speed_rpm, 100.0, 5000.0)
        val.number("engine.max_speed_rpm", self.max_speed_rpm, self.idle_speed_rpm, 10000.0, lo_open=True)
        n = val.array("engine.full_load_speed_rpm", self.full_load_speed_rpm, 0.0, 10000.0, min_len=2,
                      increasing=True)
        tq = val.array("engine.full_load_torque_nm", self.full_load_torque_nm, 0.0, 1e5)
        val.same_length("engine.full_load_speed_rpm", n, "engine.full_load_torque_nm", tq)
        if n[0] > self.idle_speed_rpm or n[-1] < self.max_speed_rpm:
            raise FastrailError(
                "engine.full_load_speed_rpm must cover idle to max speed "
                f"[{self.idle_speed_rpm:g}, {self.max_speed_rpm:g}] rpm, got [{n[0]:g}, {n[-1]:g}]"
            )
        val.number("engine.aux_const_w", self.aux_const_w, 0.0, 1e7)
        val.number("engine.aux_cooling_share", self.aux_cooling_share, 0.0, 1.0, hi_open=True)
        val.number("engine.indicated_efficiency", self.indicated_efficiency, 0.1, 0.7)
        val.positive("engine.fuel_lhv_j_kg", self.fuel_lhv_j_kg)
        val.positive("engine.displacement_m3", self.displacement_m3)
        val.number("engine.fmep_const_pa", self.fmep_const_pa, 0.0, 1e7)
        val.number("engine.fmep_per_krpm_pa", self.fmep_per_krpm_pa, 0.0, 1e7)
        object.__setattr__(self, "full_load_speed_rpm", tuple(float(x) for x in n))
        object.__setattr__(self, "full_load_torque_nm", tuple(float(x) for x in tq))
        if self.full_load_torque_at(self.idle_speed_rpm) * self.idle_speed_rpm * RPM * (
            1.0 - self.aux_cooling_share
        ) <= self.aux_const_w:
            raise FastrailError(
                "engine.aux_const_w is more than the engine can deliver at idle; allowed range "
                f"[0, {self.full_load_torque_at(self.idle_speed_rpm) * self.idle_speed_rpm * RPM:g}) W"
            )

    def full_load_torque_at(self, speed_rpm):
        """Full-load torque [N m], interpolated on the full-load curve.

        Parameters
        ----------
        speed_rpm : float
            Engine speed [rpm].
        """
        import numpy as np

        return float(np.interp(speed_rpm, self.full_load_speed_rpm, self.full_load_torque_nm))

@dataclass(frozen=True)
class TorqueConverter:
    """Start-up torque converter of first gear: torque ratio and capacity over the speed ratio.

    ``capacity_relative`` is the shape of the pump capacity; its scale follows from
    ``stall_speed_rpm``, the engine speed at full load with the turbine held (vehicle at rest).
    Above ``lockup_speed_ratio`` (reached at full load) the lock-up clutch closes.

    Parameters
    ----------
    speed_ratio : sequence of float
        Turbine / pump speed ratios nu of the torque-ratio curve, from 0, increasing [-].
    torque_ratio : sequence of float
        Turbine / pump torque ratio at those speed ratios, non-increasing [-].
    capacity_speed_ratio : sequence of float
        Speed ratios of the capacity curve, from 0, increasing [-].
    capacity_relative : sequence of float
        Shape of the pump capacity (pump torque / pump speed^2) at those speed ratios, scaled by
        the stall point [-].
    stall_speed_rpm : float
        Engine speed at full load with the turbine held [rpm].
    lockup_speed_ratio : float
        Speed ratio at which the lock-up clutch closes [-].
    """

    speed_ratio: tuple
    torque_ratio: tuple
    capacity_speed_ratio: tuple
    capacity_relative: tuple
    stall_speed_rpm: float
    lockup_speed_ratio: float

    def __post_init__(self):
        nu = val.array("converter.speed_ratio", self.speed_ratio, 0.0, 1.0, min_len=2, increasing=True)
        tr = val.array("converter.torque_ratio", self.torque_ratio, 0.5, 10.0, non_increasing=True)
        val.same_length("converter.speed_ratio", nu, "converter.torque_ratio", tr)
        cnu = val.array("converter.capacity_speed_ratio", self.capacity_speed_ratio, 0.0, 1.0, min_len=2,
                        increasing=True)
        cap = val.array("converter.capacity_relative", self.capacity_relative, 0.0, 1e6)
        val.same_length("converter.capacity_speed_ratio", cnu, "converter.capacity_relative", cap)
        if nu[0] != 0.0 or cnu[0] != 0.0:
            raise FastrailError("converter.speed_ratio and converter.capacity_speed_ratio must start at 0")
        if cap[0] <= 0.0:
            raise FastrailError("converter.capacity_relative[0] (stall) must be > 0")
        val.number("converter.stall_speed_rpm", self.stall_speed_rpm, 100.0, 10000.0)
        val.number("converter.lockup_speed_ratio", self.lockup_speed_ratio, 0.3, 0.98)
        for name, arr in (("speed_ratio", nu), ("torque_ratio", tr), ("capacity_speed_ratio", cnu),
                          ("capacity_relative", cap)):
            object.__setattr__(self, name, tuple(float(x) for x in arr))

@dataclass(frozen=True)
class Gearbox:
    """Hydro-mechanic gearbox: gear ratios (first gear through the converter) and shift schedule.

    Shift speeds are gearbox input speeds, interpolated linearly in the engine load fraction
    between part load (index 0) and full load (index 1).

    Parameters
    ----------
    ratios : sequence of float
        Gear ratios (input / output speed), decreasing from first to top gear [-].
    efficiencies : sequence of float
        Efficiency of each locked gear [-].
    input_torque_max_nm : float
        Gearbox input torque limit, both directions (1800 N m in the paper) [N m].
    upshift_rpm : sequence of float
        Upshift input speeds [part load, full load] [rpm].
    downshift_rpm : sequence of float
        Downshift input speeds [part load, full load] [rpm].
    """

    ratios: tuple
    efficiencies: tuple
    input_torque_max_nm: float
    upshift_rpm: tuple
    downshift_rpm: tuple

    def __post_init__(self):
        r = val.array("gearbox.ratios", self.ratios, 0.05, 50.0, increasing=False)
        if r.size > 1 and any(r[i + 1] >= r[i] for i in range(r.size - 1)):
            raise FastrailError("gearbox.ratios must decrease from first to top gear")
        e = val.array("gearbox.efficiencies", self.efficiencies, 0.01, 1.0)
        val.same_length("gearbox.ratios", r, "gearbox.efficiencies", e)
        val.positive("gearbox.input_torque_max_nm", self.input_torque_max_nm)
        up = val.array("gearbox.upshift_rpm", self.upshift_rpm, 100.0, 10000.0)
        dn = val.array("gearbox.downshift_rpm", self.downshift_rpm, 100.0, 10000.0)
        if up.size != 2 or dn.size != 2:
            raise FastrailError("gearbox.upshift_rpm and gearbox.downshift_rpm take [part load, full load]")
        for i in range(r.size - 1):
            step = r[i] / r[i + 1]
            for k, load in enumerate(("part", "full")):
                if up[k] / step <= dn[k]:
                    raise FastrailError(
                        f"gearbox shift schedule hunts between gears {i + 1} and {i + 2} at {load} load: "
                        f"upshift at {up[k]:g} rpm lands at {up[k] / step:.0f} rpm, below the downshift "
                        f"speed {dn[k]:g} rpm; gearbox.downshift_rpm[{k}] must be < {up[k] / step:.0f}"
                    )
        for name, arr in (("ratios", r), ("efficiencies", e), ("upshift_rpm", up), ("downshift_rpm", dn)):
            object.__setattr__(self, name, tuple(float(x) for x in arr))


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

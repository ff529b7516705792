"""Vehicles as frozen, validated data: the hydro-mechanic diesel multiple unit and a simple vehicle.

Built-in vehicles live in ``fastrail/data/<name>.toml`` (each value with its source); users pass a
name or a path to :func:`load_vehicle`, or build the dataclasses in code. Units are SI throughout
except where a name says otherwise (``_rpm``, ``_kmh``).
"""

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

from . import validation as val
from .errors import FastrailError
from .tomlfile import load_toml, split_table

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
class HydroMechanicVehicle:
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

    def __post_init__(self):
        val.number("mass_kg", self.mass_kg, 1000.0, 1e7)
        val.number("rot_factor", self.rot_factor, 1.0, 2.0)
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
class SimpleVehicle:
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


_DATA = Path(__file__).parent / "data"
_BUILTIN_VEHICLES = ("vt642",)
_VEHICLE_KEYS = {f.name for f in dataclasses.fields(HydroMechanicVehicle)} - {"engine", "converter", "gearbox"}
_SIMPLE_KEYS = {f.name for f in dataclasses.fields(SimpleVehicle)}


def builtin_vehicles():
    return tuple(p.stem for p in sorted(_DATA.glob("*.toml")) if load_toml(p).get("kind") != "track")


def load_vehicle(name_or_path):
    """A built-in vehicle by name (e.g. ``"vt642"``) or a vehicle TOML file by path.

    Parameters
    ----------
    name_or_path : str or path
        A built-in name (``"vt642"``, ``"vt642-hybrid"``), a path to a vehicle TOML file, a
        railtoolkit rolling-stock (``.yaml``) or OSRD rolling-stock (``.json``) file
        (``fastrail.io``), or a vehicle object (returned as it is).

    Returns
    -------
    HydroMechanicVehicle, HybridVehicle, SimpleVehicle, an electric vehicle or TractiveEffortVehicle
    """
    if isinstance(name_or_path, (HydroMechanicVehicle, SimpleVehicle)) or getattr(name_or_path, "kind", "") in (
            "hybrid", "electric", "diesel-electric", "battery-electric", "tractive-effort"):
        return name_or_path
    path = Path(str(name_or_path))
    if path.suffix.lower() in (".yaml", ".yml", ".json"):
        from .io import read_vehicle_file  # railtoolkit / OSRD rolling stock

        return read_vehicle_file(path)
    if not path.suffix:
        path = _DATA / f"{name_or_path}.toml"
        if not path.exists() or str(name_or_path) not in builtin_vehicles():
            raise FastrailError(
                f"unknown vehicle {name_or_path!r}; built-in vehicles: {', '.join(builtin_vehicles())}"
                " (or give a path to a .toml file)"
            )
    doc = load_toml(path)
    return vehicle_from_dict(doc, where=str(path))


def vehicle_from_dict(doc, where="vehicle"):
    """Build a vehicle from the nested dict of a vehicle TOML file."""
    kind = doc.get("kind")
    if kind == "hybrid":
        return _hybrid_from_dict(doc, where)
    if kind in ("electric", "diesel-electric", "battery-electric"):
        from .electric import electric_from_dict

        return electric_from_dict(doc, where)
    top = {k: v for k, v in doc.items() if k not in ("kind", "description", "sources")}
    if kind == "simple":
        values = split_table(top, "vehicle", where, _SIMPLE_KEYS, required=True)
        return SimpleVehicle(**values)
    if kind != "hydro-mechanic":
        raise FastrailError(f"{where}: kind must be 'hydro-mechanic', 'hybrid', 'simple', 'electric', "
                            f"'diesel-electric' or 'battery-electric', got {kind!r}")
    val.known_keys(where, top, {"name", "vehicle", "engine", "converter", "gearbox"})
    values = split_table(top, "vehicle", where, _VEHICLE_KEYS, required=True)
    parts = _complete_tables(top, where, (("engine", Engine), ("converter", TorqueConverter), ("gearbox", Gearbox)))
    missing = sorted(_VEHICLE_KEYS - set(values) - {"name"})
    if missing:
        raise FastrailError(f"{where}: [vehicle] is missing {', '.join(missing)}")
    if "name" in top:
        values["name"] = top["name"]
    return HydroMechanicVehicle(**values, **parts)


def _complete_tables(top, where, tables):
    """Build each (table name, dataclass) from its TOML table, which must give every field."""
    parts = {}
    for name, cls in tables:
        keys = {f.name for f in dataclasses.fields(cls)}
        sub = split_table(top, name, where, keys, required=True)
        missing = sorted(keys - set(sub))
        if missing:
            raise FastrailError(f"{where}: [{name}] is missing {', '.join(missing)}")
        parts[name] = cls(**sub)
    return parts


def _hybrid_from_dict(doc, where):
    from .hybrid import Battery, HybridVehicle, MotorGenerator

    top = {k: v for k, v in doc.items() if k not in ("kind", "description", "sources")}
    val.known_keys(where, top, {"name", "diesel", "hybrid", "motor_generator", "battery"})
    base = top.get("diesel")
    if not isinstance(base, str):
        raise FastrailError(f"{where}: diesel must name the diesel vehicle (a built-in name or a path)")
    if "/" in base or base.endswith(".toml"):
        base = str((Path(where).parent / base).resolve())
    diesel = load_vehicle(base)
    if not isinstance(diesel, HydroMechanicVehicle):
        raise FastrailError(f"{where}: diesel must be a hydro-mechanic vehicle")
    parts = _complete_tables(top, where, (("motor_generator", MotorGenerator), ("battery", Battery)))
    extra = split_table(top, "hybrid", where, {"extra_mass_kg", "aux_electric_share"})
    return HybridVehicle(diesel=diesel, name=top.get("name", "hybrid"), **parts, **extra)

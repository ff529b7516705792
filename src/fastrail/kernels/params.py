"""The one declaration of every vehicle parameter the kernels read, and the records made from it.

Each parameter is declared once below (name, unit, one-line doc, the kernel families that use it,
its neutral value); from the declarations come

* the scalar sub-records :class:`Body`, :class:`Drive`, :class:`Engine`, :class:`Transmission`,
  :class:`MotorGenerator` and :class:`Battery` (``typing.NamedTuple``: Numba reads their fields by
  name, at no cost, and caches code that takes them),
* the per-family vehicle records :class:`SimpleParams`, :class:`DieselParams` and
  :class:`HybridParams`: the six sub-records and the tables (numpy arrays, :data:`TABLES`).

The three family records (and :class:`SimpleEffortParams`, the simple family's record of a vehicle
with an effort curve) have the same fields (one kernel source types for all of them), but they
are distinct classes: Numba compiles every kernel once per record class, and
``kernels.families.family_of`` turns the class into a compile-time constant, so each family's step
loop carries no code of the others. A family's record holds the neutral value of every parameter the
family does not use (``families`` below); ``fastrail.kernels.pack`` builds the records with
:func:`make` and :func:`make_vehicle`, and :func:`parameter_table` renders the declaration for the
docs.

Also here: the records the kernels return (:class:`RunTotals` and the search results) and the
search settings record :class:`SearchLimits`, so that kernels, the Python layer and the plain-Python
twin share one definition of every field.

Costs: a run's ``cost`` is the fuel mass [kg] of the vehicle for the diesel, the hybrid, the
diesel-electric and the diesel tractive-effort vehicle, the energy drawn from the supply [J] for the
simple, the tractive-effort and the electric vehicle, and the chemical battery energy U_oc I dt [J] for the battery-electric vehicle.
"""

import math
from typing import NamedTuple

import numpy as np

from .codes import SRC_WIRE

# kernel families (the record classes below; ``kernels.families`` maps them to constants)
SIMPLE = "simple"  # simple, electric, battery-electric and diesel-electric vehicles
DIESEL = "diesel"  # hydro-mechanic diesel (a hybrid with its M/G off too)
HYBRID = "hybrid"  # parallel hybrid with its M/G on
ALL = (SIMPLE, DIESEL, HYBRID)
HYDRO = (DIESEL, HYBRID)


class Param(NamedTuple):
    """The declaration of one parameter."""

    name: str
    unit: str
    doc: str
    families: tuple
    neutral: object = 0.0  # the value in the records of the other families
    dtype: type = float


P = Param

BODY = (
    P("mass_kg", "kg", "vehicle mass", ALL),
    P("rot_factor", "-", "rotating-mass factor k1: effective mass = rot_factor * mass_kg", ALL),
    P("n_units", "-", "propulsion units (one simulated, forces divided, fuel multiplied)", ALL),
    P("adhesion_force_max_n", "N", "traction force cap of the whole vehicle (adhesion)", ALL),
    P("accel_max_m_s2", "m/s^2", "comfort limit on |a| in traction", ALL),
    P("brake_decel_m_s2", "m/s^2", "braking deceleration of the planner (times q)", ALL),
    P("speed_max_m_s", "m/s", "maximum physically possible speed: v_d = p_va * speed_max_m_s", ALL),
    P("res_const_n", "N", "resistance F_res = res_const_n cos(atan(grade)) + res_linear v + res_quad v^2", ALL),
    P("res_linear_n_s_m", "N s/m", "resistance term linear in speed", ALL),
    P("res_quad_n_s2_m2", "N s^2/m^2", "resistance term quadratic in speed", ALL),
    P("gravity_m_s2", "m/s^2", "gravitational acceleration", ALL),
)

DRIVE = (
    P("force_max_n", "N", "traction force cap", (SIMPLE,)),
    P("power_max_w", "W", "wheel power cap", (SIMPLE,)),
    P("efficiency", "-", "traction efficiency: energy from the supply = wheel work / efficiency", (SIMPLE,)),
    P("regen_share", "-", "share of the (electric) braking work at the wheel credited back", (SIMPLE,)),
    P("regen_force_max_n", "N", "electric brake force cap at the wheel (inf: none beyond the braking force)",
      (SIMPLE,), math.inf),
    P("regen_power_max_w", "W", "electric brake power cap at the wheel (inf: none)", (SIMPLE,), math.inf),
    P("aux_power_w", "W", "electrical auxiliaries drawn from the supply all the time", (SIMPLE,)),
    P("supply", "code", "supply of the traction: codes.SRC_WIRE, SRC_BATTERY or SRC_GENSET", (SIMPLE,),
      SRC_WIRE, int),
    P("generator_efficiency", "-", "generator efficiency of the diesel generator set", (SIMPLE,), 1.0),
    P("genset_inv_step_1_w", "1/W", "1 / grid step of the generator-set tables over electrical power",
      (SIMPLE,)),
    P("effort_inv_step_s_m", "s/m", "1 / grid step of the tractive-effort table over speed", (SIMPLE,)),
    P("effmap_inv_step_s_m", "s/m", "1 / speed step of the efficiency-map table", (SIMPLE,)),
    P("effmap_inv_step_1_n", "1/N", "1 / tractive-effort step of the efficiency-map table", (SIMPLE,)),
    P("effmap_n_efforts", "-", "tractive-effort nodes of the efficiency-map table (its row length)", (SIMPLE,),
      2, int),
    P("effmap_on", "-", "1: a SimpleEffortParams record reads its efficiency map, 0: drive.efficiency (a run-time "
      "flag: the lookup costs a constant efficiency's step nothing)", (SIMPLE,), 0, int),
)

ENGINE = (
    P("aux_power_w", "W", "constant auxiliary power P_aux,c per engine (a hybrid's: the mechanical share)",
      HYDRO),
    P("aux_cooling_share", "-", "load-dependent cooling share p_m of eq. (1)", HYDRO),
    P("idle_speed_rad_s", "rad/s", "idle speed (also the diesel-electric's generator-set engine)", ALL),
    P("max_speed_rad_s", "rad/s", "maximum engine speed", HYDRO),
    P("fuel_k_kg_j", "kg/J", "fuel mass per indicated energy, 1 / (eta_ind H_u)", HYDRO),
    P("friction_nm", "N m", "friction power P_fric = (friction_nm + friction_nm_s_rad w) w", HYDRO),
    P("friction_nm_s_rad", "N m s/rad", "friction torque per engine speed", HYDRO),
    P("full_load_inv_step_s_rad", "s/rad", "1 / grid step of the full-load torque tables over engine speed",
      HYDRO),
)

TRANSMISSION = (
    P("wheel_radius_m", "m", "wheel radius", HYDRO),
    P("axle_ratio", "-", "axle-gear ratio", HYDRO),
    P("axle_efficiency", "-", "axle-gear efficiency", HYDRO),
    P("input_torque_max_nm", "N m", "gearbox input torque limit", HYDRO),
    P("n_gears", "-", "gears", HYDRO, 0, int),
    P("lockup_turbine_speed_rad_s", "rad/s", "turbine speed above which the converter is locked in first gear",
      HYDRO),
    P("upshift_part_rad_s", "rad/s", "upshift input speed at zero load", HYDRO),
    P("upshift_full_rad_s", "rad/s", "upshift input speed at full load", HYDRO),
    P("downshift_part_rad_s", "rad/s", "downshift input speed at zero load", HYDRO),
    P("downshift_full_rad_s", "rad/s", "downshift input speed at full load", HYDRO),
    P("converter_speed_ratio_max", "-", "largest converter speed ratio in the converter tables", HYDRO),
    P("converter_torque_inv_step_s_rad", "s/rad",
      "1 / grid step of the converter's max turbine torque table over turbine speed", HYDRO),
    P("converter_y_inv_step", "sqrt(N m) s/rad",
      "1 / grid step of the converter inversion tables over y = w_t / sqrt(T_t)", HYDRO),
    P("clutch_efficiency", "-", "clutch C between engine and gearbox input (a hybrid's C1), constant", HYDRO,
      1.0),
)

MOTOR_GENERATOR = (
    P("torque_max_nm", "N m", "M/G torque limit, both directions", (HYBRID,)),
    P("power_max_w", "W", "M/G power limit, both directions", (HYBRID,)),
    P("speed_max_rad_s", "rad/s", "M/G maximum speed", (HYBRID,)),
    P("loss_copper_w_per_nm2", "W/(N m)^2", "M/G copper loss per torque^2", (HYBRID,)),
    P("loss_iron_w_s", "W s", "M/G iron loss per speed", (HYBRID,)),
    P("loss_constant_w", "W", "M/G constant loss", (HYBRID,)),
    P("converter_efficiency", "-", "current converter efficiency", (HYBRID,)),
    P("clutch_engine_efficiency", "-", "clutch C1 (engine) efficiency", (HYBRID,)),
    P("clutch_mg_efficiency", "-", "clutch C2 (M/G) efficiency", (HYBRID,)),
    P("aux_electric_w", "W", "electrical auxiliaries p_el P_aux,c, from the battery (the engine's "
      "aux_power_w holds the rest)", (HYBRID,)),
    P("strategy", "code", "energy management in traction: 0 the paper's constant split x (eq. 9), 1 ECMS",
      (HYBRID,), 0, int),
    P("ecms_s0_kg_j", "kg/J", "ECMS equivalence factor at x = 0 (fuel per J of chemical battery energy): "
      "fuel_k_kg_j / (clutch_engine_efficiency (1 - aux_cooling_share)); s = s0 8^(-x)", (HYBRID,)),
)

BATTERY = (
    P("capacity_as", "A s", "battery charge capacity", (SIMPLE, HYBRID)),
    P("resistance_ohm", "ohm", "battery internal resistance", (SIMPLE, HYBRID)),
    P("soc_min", "-", "lowest state of charge", (SIMPLE, HYBRID)),
    P("soc_max", "-", "highest state of charge", (SIMPLE, HYBRID)),
    P("power_charge_max_w", "W", "battery charge power limit", (SIMPLE, HYBRID)),
    P("power_discharge_max_w", "W", "battery discharge power limit", (SIMPLE, HYBRID)),
    P("current_charge_max_a", "A", "battery charge current limit", (SIMPLE, HYBRID)),
    P("current_discharge_max_a", "A", "battery discharge current limit", (SIMPLE, HYBRID)),
    P("ocv_inv_step", "-", "1 / grid step of the open-circuit voltage table over SOC", (SIMPLE, HYBRID)),
)

EFFORT_NONE_N = 1e300  # the effort table of a record without a curve: no limit (min(it, a cap) is the cap)

# tables on uniform grids starting at 0 (step 1 / the named ..._inv_step scalar), or per gear
TABLES = (
    P("gear_turbine_speed", "rad/s per m/s", "per gear: turbine speed per train speed", HYDRO),
    P("gear_wheel_force", "N per N m", "per gear: wheel force per gearbox input torque", HYDRO),
    P("full_load_torque_nm", "N m", "full-load torque over engine speed (engine.full_load_inv_step_s_rad)",
      HYDRO),
    P("available_torque_nm", "N m", "full-load torque less the auxiliaries of eq. (1), (1 - p_m) T_full - "
      "P_aux,c / w, at the gearbox input (a hybrid's: through clutch C1), over engine speed", HYDRO),
    P("converter_turbine_torque_nm", "N m", "converter's max turbine torque over turbine speed "
      "(transmission.converter_torque_inv_step_s_rad)", HYDRO),
    P("converter_torque_ratio", "-", "converter torque ratio over y = w_t / sqrt(T_t) "
      "(transmission.converter_y_inv_step)", HYDRO),
    P("converter_tr_capacity", "N m/(rad/s)^2", "converter torque ratio x capacity over y", HYDRO),
    P("ocv_v", "V", "battery open-circuit voltage over SOC in [0, 1] (battery.ocv_inv_step)", (SIMPLE, HYBRID)),
    P("genset_fuel_kg_s", "kg/s", "diesel generator set: fuel rate of the whole set over electrical power "
      "(drive.genset_inv_step_1_w)", (SIMPLE,)),
    P("genset_speed_rad_s", "rad/s", "diesel generator set: engine speed over electrical power", (SIMPLE,)),
    P("effort_force_n", "N", "tractive-effort curve F(v) at the wheel over speed (drive.effort_inv_step_s_m); the "
      "traction limit is min(it, force_max_n, power_max_w / v) in a SimpleEffortParams record; the other records "
      "hold EFFORT_NONE_N and do not read it", (SIMPLE,), EFFORT_NONE_N),
    P("efficiency_map", "-", "efficiency to the wheel over (speed, tractive effort), row-major by speed, "
      "drive.effmap_n_efforts per row (drive.effmap_inv_step_s_m, drive.effmap_inv_step_1_n); read in place of "
      "drive.efficiency by a SimpleEffortParams record only", (SIMPLE,)),
)

GROUPS = {"body": BODY, "drive": DRIVE, "engine": ENGINE, "transmission": TRANSMISSION,
          "mg": MOTOR_GENERATOR, "battery": BATTERY}


def _doc(summary, params):
    return summary + "\n\n" + "\n".join(f"* ``{p.name}`` [{p.unit}]: {p.doc}" for p in params)


def record_run(name, fields, doc):
    cls = NamedTuple(name, fields)
    cls.__module__ = __name__  # importable by name: Numba's cache pickles the type
    cls.__doc__ = doc
    return cls


def _scalar_record(name, params, summary):
    return record_run(name, [(p.name, p.dtype) for p in params], _doc(summary, params))


Body = _scalar_record("Body", BODY, "Mass, resistance and the planner's limits (every family).")
Drive = _scalar_record("Drive", DRIVE, "Traction of the simple kind: caps, efficiency, electric brake, supply.")
Engine = _scalar_record("Engine", ENGINE, "Diesel engine per propulsion unit: auxiliaries of eq. (1), fuel map.")
Transmission = _scalar_record("Transmission", TRANSMISSION,
                              "Hydro-mechanic transmission per propulsion unit: gears, shifting, converter.")
MotorGenerator = _scalar_record("MotorGenerator", MOTOR_GENERATOR,
                                "Parallel hybrid per propulsion unit: M/G, current converter, clutches, strategy.")
Battery = _scalar_record("Battery", BATTERY, "Battery (hybrid per propulsion unit, battery-electric vehicle).")

SUB_RECORDS = {"body": Body, "drive": Drive, "engine": Engine, "transmission": Transmission,
               "mg": MotorGenerator, "battery": Battery}
_VEHICLE_FIELDS = [*SUB_RECORDS.items(), *((t.name, np.ndarray) for t in TABLES)]
_VEHICLE_DOC = _doc("Packed vehicle of the {} family: sub-records {} and the tables", TABLES)

SimpleParams = record_run("SimpleParams", _VEHICLE_FIELDS, _VEHICLE_DOC.format(SIMPLE, ", ".join(SUB_RECORDS)))
# the simple family with an effort curve (the tractive-effort vehicle): its own record class, so the
# curve's lookup is compiled into its loop only and the other simple kinds' loop stays as it was
SimpleEffortParams = record_run("SimpleEffortParams", _VEHICLE_FIELDS,
                                _VEHICLE_DOC.format(SIMPLE + " (with an effort curve)", ", ".join(SUB_RECORDS)))
DieselParams = record_run("DieselParams", _VEHICLE_FIELDS, _VEHICLE_DOC.format(DIESEL, ", ".join(SUB_RECORDS)))
HybridParams = record_run("HybridParams", _VEHICLE_FIELDS, _VEHICLE_DOC.format(HYBRID, ", ".join(SUB_RECORDS)))
FAMILY_RECORDS = {SIMPLE: SimpleParams, DIESEL: DieselParams, HYBRID: HybridParams}
FAMILY_OF_RECORD = {**{cls: family for family, cls in FAMILY_RECORDS.items()}, SimpleEffortParams: SIMPLE}


def make(cls, **values):
    """A scalar sub-record from ``values`` by name, each coerced to its declared type; parameters not
    given take their neutral value. Unknown names raise (a typo must not pass silently)."""
    params = dict(zip(SUB_RECORDS.values(), GROUPS.values()))[cls]
    unknown = set(values) - {p.name for p in params}
    if unknown:
        raise KeyError(f"{cls.__name__} has no parameter {sorted(unknown)}")
    return cls(*(p.dtype(values.get(p.name, p.neutral)) for p in params))


def neutral_table(param=None):
    """The table of a family or vehicle that does not use it (two nodes: every lookup is defined): ones,
    or the constant neutral value the declaration ``param`` gives (the effort table's: no limit)."""
    if param is None or param.neutral == 0.0:
        return np.ones(2)
    return np.full(2, float(param.neutral))


def make_vehicle(family, effort_curve=False, **fields):
    """The vehicle record of ``family`` from its sub-records and tables by name; sub-records not given
    are neutral, tables not given :func:`neutral_table`. ``effort_curve``: the simple family's record
    with an effort curve (:class:`SimpleEffortParams`)."""
    cls = SimpleEffortParams if effort_curve and family == SIMPLE else FAMILY_RECORDS[family]
    unknown = set(fields) - set(cls._fields)
    if unknown:
        raise KeyError(f"{cls.__name__} has no field {sorted(unknown)}")
    values = {name: fields[name] if name in fields else make(sub) for name, sub in SUB_RECORDS.items()}
    for t in TABLES:
        values[t.name] = np.ascontiguousarray(fields[t.name], dtype=np.float64) if t.name in fields \
            else neutral_table(t)
    return cls(**values)


def family_name(params):
    """The family (:data:`SIMPLE`, :data:`DIESEL`, :data:`HYBRID`) of a vehicle record."""
    return FAMILY_OF_RECORD[type(params)]


def parameter_table():
    """The declaration as a Markdown table (for the docs): record, field, unit, families, doc."""
    rows = ["| record | field | unit | families | meaning |", "| --- | --- | --- | --- | --- |"]
    for group, params in [*GROUPS.items(), ("(table)", TABLES)]:
        for p in params:
            rows.append(f"| {group} | `{p.name}` | {p.unit} | {', '.join(p.families)} | {p.doc} |")
    return "\n".join(rows)


# --- records the kernels take and return


class SearchLimits(NamedTuple):
    """Settings of the compiled searches (``fastrail.kernels.pack.pack_limits`` builds it from
    ``fastrail.SearchSettings`` and a subsection's step cap)."""

    max_steps: int  # step cap of one simulation
    p_floor: float  # lowest p_va (and braking factor q) searched [-]
    p_ceil: float  # highest p_va searched [-]
    p_tol: float  # width of the final golden-section bracket on p_va [-]
    q_tol: float  # width of the final golden-section bracket on q [-]
    t_tol: float  # the bisection on s_cr stops when |time - target| <= this [s] ...
    s_cr_tol_m: float  # ... or when its bracket is narrower than this [m]
    x_tol: float  # the search on x stops when its bracket is narrower than this [-] ...
    soc_tol: float  # ... or when |SOC_end - SOC_start| <= this [-]
    max_iter: int  # cap on the iterations of every bisection and golden-section loop


class RunTotals(NamedTuple):
    """Totals of one simulated subsection (``kernels.section.simulate`` / ``run``)."""

    status: int  # codes.OK, STEP_CAP, STALL or OVERRUN
    time_s: float
    cost: float  # fuel [kg] or energy [J] of the vehicle, by family (module docstring)
    traction_work_j: float
    braking_work_j: float
    steps: int
    s_end_m: float  # final position
    soc_end: float  # final SOC (the start SOC for vehicles without a battery)
    recuperated_j: float  # energy recuperated into the DC link (battery) of the whole vehicle


class CruiseEnd(NamedTuple):
    """``solve_cruise_end``: the cruise end meeting a running time."""

    status: int  # codes.SEARCH_*
    s_cr_m: float
    time_s: float
    cost: float
    simulations: int


class PRange(NamedTuple):
    """``feasible_p_range``: the desired-speed fractions for which s_cr can meet the time."""

    status: int
    p_min: float
    p_max: float
    simulations: int


class Crossing(NamedTuple):
    """``search``'s fallbacks: a plan (p_va, s_cr) whose running time meets the target (or the
    status saying why none was found)."""

    status: int
    p_va: float
    s_cr_m: float
    time_s: float
    cost: float
    simulations: int


class Balance(NamedTuple):
    """``balance_soc``: the boosting factor with SOC(end) = SOC(start)."""

    status: int
    x: float
    time_s: float
    cost: float
    soc_end: float
    recuperated_j: float
    simulations: int


class Evaluation(NamedTuple):
    """``fuel_at``: one evaluation of the p_va search (cost inf where the time or balance fails)."""

    cost: float
    s_cr_m: float
    x: float
    time_s: float
    soc_end: float
    recuperated_j: float
    simulations: int


_PLAN = [("p_va", float), ("s_cr_m", float), ("x", float), ("time_s", float), ("cost", float), ("soc_end", float),
         ("recuperated_j", float), ("simulations", int)]
SearchResult = record_run("SearchResult", [("status", int), *_PLAN, ("iterations", int)],
                       "``optimise_section``: the fuel-optimal driving of one subsection (status, the plan, "
                       "its time, cost, final SOC and recuperated energy, simulations and golden-section "
                       "iterations).")
BrakingResult = record_run("BrakingResult", [("status", int), ("q", float), *_PLAN],
                        "``optimise_braking``: Hybrid 2, the braking-force factor q around "
                        "``optimise_section`` and the plan at the best q.")

"""Energy-flow account of a run or a journey: where the fuel (or the supply's energy) goes.

:func:`section_flow` reads a :class:`~fastrail.SectionResult`'s trajectory record and the vehicle's
data and books every joule on its way from the source to the wheel and on from the wheel (resistance,
gradient, kinetic energy, braking), loss by component where the record allows it. The account is
grouped in blocks, one per node of the powertrain (engine, drive shaft and transmission, wheel,
braking, electric path); every block closes with its own **residual** = inputs - (outputs + losses),
stated as a line of its own and never absorbed into a loss:

* the wheel block is an identity of the record (round-off);
* the simple and electric kinds and the battery and electric path of the hybrid are exact up to
  round-off (the record holds their powers as step means, and their chains are linear);
* the diesel's transmission block and the hybrid's drive shaft and braking close to the record's
  resolution: the kernel takes the engine's and the M/G's operating point at each phase's mean speed,
  so the shaft does the wheel work F ds through the efficiencies (issue 13 item 1); what remains is
  the record's step means where a step holds phases of different kinds.

Steps that hold several phases (a cruise end, a braking curve, a new gradient inside the step) are
recorded as step means. Where the engine's point changes inside a step the record keeps the last
traction point only; the account splits such a step into that point and idling so that the step's
fuel is met (the split the record implies), and whatever this cannot resolve shows in the residuals.

Quantities are energies of the whole vehicle [J] (``EnergyFlow.quantities``), shown in kWh.
"""

import json
import math
from dataclasses import dataclass

import numpy as np

from .errors import FastrailError
from .kernels.pack import pack_vehicle
from .vehicles.components import RPM, Battery, Engine, Gearbox, MotorGenerator, TorqueConverter
from .vehicles.conventional import HydroMechanicVehicle, SimpleVehicle
from .vehicles.electric import BatteryElectricVehicle, DieselElectricVehicle, ElectricVehicle
from .vehicles.hybrid import HybridVehicle
from .vehicles.resistance import law_from_dict
from .vehicles.tractive_effort import DieselTractiveEffortVehicle, TractiveEffortVehicle

__all__ = ["EnergyFlow", "FlowLine", "dwell_flow", "journey_flow", "section_flow", "vehicle_from_json"]

J_PER_KWH = 3.6e6
ROLES = ("in", "out", "loss", "info")
_MARK = {"in": "+", "out": ">", "loss": "-", "info": " ", "residual": "="}


@dataclass(frozen=True)
class FlowLine:
    """One line of an energy-flow block.

    Parameters
    ----------
    key : str
        The quantity's key in ``EnergyFlow.quantities``.
    label : str
        What the line is.
    role : str
        ``"in"``, ``"out"``, ``"loss"``, ``"info"`` (not summed) or ``"residual"``.
    kwh : float
        Energy [kWh].
    percent : float
        Share of the block's inputs [%].
    """

    key: str
    label: str
    role: str
    kwh: float
    percent: float


# --- the blocks of each kind: (name, [(key, role, label)]) ----------------------------------------

_TRACTION_OUT = ("traction_work", "out", "traction work at the wheel, sum F_trac ds")
_WHEEL = ("wheel (traction work = resistance + potential + kinetic + braking)", [
    ("traction_work", "in", "traction work at the wheel, sum F_trac ds"),
    ("resistance_work", "out", "running resistance work, sum F_res ds"),
    ("potential_change", "out", "potential energy change, sum F_grad ds"),
    ("kinetic_change", "out", "kinetic energy change, k1 m (v_end^2 - v_start^2) / 2"),
    ("braking_work", "out", "braking work at the wheel, sum F_brake ds"),
])
_STANDING = ("fuel_standing", "info", "of the fuel: standing at the stops")
_ENGINE = [
    ("fuel", "in", "fuel: chemical energy, fuel mass x LHV"),
    ("combustion_loss", "loss", "engine: combustion (1 - indicated efficiency)"),
    ("friction_loss", "loss", "engine: friction"),
    ("aux_const", "out", "auxiliaries, mechanical: constant P_aux,c"),
    ("aux_cooling", "out", "auxiliaries, mechanical: cooling p_m P_ICE"),
]
_GEARS = [
    ("converter_loss", "loss", "torque converter and clutch slip"),
    ("gearbox_loss", "loss", "gearbox"),
    ("axle_loss", "loss", "axle gear"),
    _TRACTION_OUT,
]
_FRICTION_BRAKE = [("braking_work", "in", "braking work at the wheel"), ("friction_brake", "loss", "friction brake")]
_MG_OUT = ("mg_to_shaft", "M/G motoring: mechanical work")
_MG_IN = ("shaft_to_mg", "M/G generating (charging, auxiliaries): mechanical work")
_RECUPERATED = ("recuperated", "recuperated into the DC link")
_TRACTION_LOSS = ("traction_loss", "loss", "traction chain, (1 / efficiency - 1) x wheel work")
_AUX_EL = ("aux_electric", "out", "auxiliaries, electrical")
_ELECTRIC_BRAKE = _FRICTION_BRAKE + [
    ("electric_brake_loss", "loss", "electric brake: losses, (1 - regen efficiency) x its work"),
    ("recuperated", "out", "electric brake: returned to the supply"),
]


def _role(pair, role):
    return (pair[0], role, pair[1])


def _layout(kind):
    if kind == "hydro-mechanic":
        return [
            ("engine (% of the fuel's chemical energy)",
             _ENGINE + [("clutch_c1_loss", "loss", "clutch C (engine)"),
                        ("engine_to_shaft", "out", "engine work to the gearbox input"), _STANDING]),
            ("transmission (engine side -> wheel)", [("engine_to_shaft", "in", "engine work to the gearbox input")]
             + _GEARS),
            _WHEEL,
            ("braking", _FRICTION_BRAKE),
        ]
    if kind == "hybrid":
        return [
            ("engine (% of the fuel's chemical energy)", _ENGINE + [
                ("clutch_c1_loss", "loss", "clutch C1 (engine)"),
                ("engine_to_shaft", "out", "engine work to the drive shaft (traction, coasting, standing)"),
                ("engine_to_shaft_braking", "out", "engine work to the drive shaft while braking"),
                _STANDING,
            ]),
            ("drive shaft and transmission (engine and M/G -> wheel)", [
                ("engine_to_shaft", "in", "engine work to the drive shaft"),
                ("wheel_to_mg_in_traction", "in", "from the wheels to the M/G in steps that also hold traction"),
                _role(_MG_OUT, "in"), _role(_MG_IN, "out"),
                ("clutch_c2_loss", "loss", "clutch C2 (M/G)"),
            ] + _GEARS),
            _WHEEL,
            ("braking (wheel -> M/G -> DC link)", [
                _FRICTION_BRAKE[0],
                ("engine_to_shaft_braking", "in", "engine work to the drive shaft while braking"),
                _FRICTION_BRAKE[1],
                ("braking_with_traction", "loss",
                 "braking in traction steps not booked to the M/G: friction brake (and the M/G's share where its "
                 "net point motors: not separable)"),
                ("wheel_to_mg_in_traction", "out", "to the M/G in steps that also hold traction (its gearbox input)"),
                ("axle_loss_braking", "loss", "axle gear (recuperation)"),
                ("gearbox_loss_braking", "loss", "gearbox (recuperation)"),
                ("clutch_c2_loss_braking", "loss", "clutch C2 (recuperation)"),
                ("mg_loss_braking", "loss", "M/G (recuperation)"),
                ("dc_converter_loss_braking", "loss", "current converter (recuperation)"),
                _role(_RECUPERATED, "out"),
                ("recuperated_with_traction", "info", "recuperated in traction steps (in the net M/G flows)"),
            ]),
            ("electric path (DC link, battery)", [
                _role(_RECUPERATED, "in"), _role(_MG_IN, "in"),
                ("battery_chemical", "in", "battery: chemical energy drawn, net (< 0: stored)"),
                ("mg_loss", "loss", "M/G (traction, coasting, standing)"),
                ("dc_converter_loss", "loss", "current converter (traction, coasting, standing)"),
                ("battery_loss", "loss", "battery: internal resistance R I^2"),
                _AUX_EL, _role(_MG_OUT, "out"),
            ]),
        ]
    if kind == "simple":
        return [
            ("energy -> wheel (% of the energy in)", [
                ("energy_net", "in", "energy drawn, net of the regeneration credit"),
                ("regen_credit", "in", "regeneration credited back"),
                ("traction_loss", "loss", "traction losses, (1 / efficiency - 1) x wheel work"),
                _TRACTION_OUT,
            ]),
            _WHEEL,
            ("braking", [
                _FRICTION_BRAKE[0],
                ("not_recovered", "loss", "not recovered (friction brake, regeneration losses)"),
                ("regen_credit", "out", "regeneration credited back"),
            ]),
        ]
    if kind == "electric":
        return [
            ("supply -> wheel (% of the energy in)", [
                ("supply_net", "in", "drawn from the supply (pantograph), net"),
                ("recuperated", "in", "electric brake: returned to the supply"),
                _TRACTION_LOSS, _AUX_EL, _TRACTION_OUT,
            ]),
            _WHEEL,
            ("braking", _ELECTRIC_BRAKE),
        ]
    if kind == "battery-electric":
        return [
            ("battery -> wheel (% of the energy in)", [
                ("battery_chemical", "in", "battery: chemical energy drawn, net (U_oc I)"),
                ("recuperated", "in", "electric brake: returned to the battery terminals"),
                ("battery_loss", "loss", "battery: internal resistance R I^2"),
                _TRACTION_LOSS, _AUX_EL, _TRACTION_OUT,
            ]),
            _WHEEL,
            ("braking", _ELECTRIC_BRAKE),
        ]
    if kind == "diesel-electric":
        return [
            ("engines (% of the fuel's chemical energy)",
             _ENGINE + [("engine_to_shaft", "out", "engine work to the generators"), _STANDING]),
            ("generators -> wheel", [
                ("engine_to_shaft", "in", "engine work to the generators"),
                ("generator_loss", "loss", "generators and rectifiers"),
                _TRACTION_LOSS, _AUX_EL, _TRACTION_OUT,
            ]),
            _WHEEL,
            ("braking", _FRICTION_BRAKE),
        ]
    if kind == "diesel-tractive-effort":
        return [
            ("engine (% of the fuel's chemical energy)", [
                ("fuel", "in", "fuel: chemical energy, fuel mass x LHV"),
                ("engine_loss", "loss", "engine: all its losses (the fuel map does not split them)"),
                ("aux_mechanical", "out", "auxiliaries, driven by the engine"),
                ("engine_to_drive", "out", "engine work to the traction chain (traction)"),
                _STANDING,
            ]),
            ("traction chain -> wheel", [
                ("engine_to_drive", "in", "engine work to the traction chain (traction)"), _TRACTION_LOSS, _TRACTION_OUT,
            ]),
            _WHEEL,
            ("braking", _FRICTION_BRAKE),
        ]
    raise FastrailError(f"no energy-flow account for vehicle kind {kind!r}")


# --- the result object --------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class EnergyFlow:
    """Energy-flow account of a run or a journey: blocks of lines in kWh, each with its residual.

    ``str(flow)`` (or :meth:`format`) is the text table, :meth:`to_dict` the same as plain data,
    ``flow["fuel"]`` a quantity in kWh, :meth:`residuals` the residual of every block. Flows of the
    same vehicle add up (``a + b``): a journey's is the sum of its sections' and its dwell's.

    Parameters
    ----------
    title : str
        What the account is of.
    vehicle_kind : str
        The vehicle's kind (``"hydro-mechanic"``, ``"hybrid"``, ``"simple"``, ``"electric"``,
        ``"battery-electric"``, ``"diesel-electric"``): it sets the blocks.
    items : tuple of (str, float)
        The quantities [J] of the whole vehicle, by key.
    """

    title: str
    vehicle_kind: str
    items: tuple

    @property
    def quantities(self):
        """The quantities by key [J]."""
        return dict(self.items)

    def __getitem__(self, key):
        """A quantity [kWh] (0 for a key the account does not hold)."""
        return self.quantities.get(key, 0.0) / J_PER_KWH

    def __add__(self, other):
        if not isinstance(other, EnergyFlow):
            return NotImplemented
        if other.vehicle_kind != self.vehicle_kind:
            raise FastrailError(f"cannot add the energy flow of a {other.vehicle_kind} vehicle to a "
                                f"{self.vehicle_kind}'s")
        q = self.quantities
        for k, x in other.items:
            q[k] = q.get(k, 0.0) + x
        return EnergyFlow(self.title, self.vehicle_kind, tuple(q.items()))

    def retitled(self, title):
        """The same account under another title."""
        return EnergyFlow(title, self.vehicle_kind, self.items)

    def blocks(self):
        """[(block name, inputs [kWh], [FlowLine, ..., residual FlowLine])] in the table's order."""
        q = self.quantities
        out = []
        for name, spec in _layout(self.vehicle_kind):
            vals = [(key, role, label, q.get(key, 0.0) / J_PER_KWH) for key, role, label in spec]
            total_in = sum(v for _, role, _, v in vals if role == "in")
            resid = total_in - sum(v for _, role, _, v in vals if role in ("out", "loss"))
            ref = abs(total_in) if total_in != 0.0 else 1.0
            lines = [FlowLine(key, label, role, v, 100.0 * v / ref) for key, role, label, v in vals]
            lines.append(FlowLine("residual", "residual = inputs - (outputs + losses)", "residual", resid,
                                  100.0 * resid / ref))
            out.append((name, total_in, lines))
        return out

    def residuals(self):
        """{block name: (residual [kWh], residual [% of the block's inputs])}."""
        return {name: (lines[-1].kwh, lines[-1].percent) for name, _, lines in self.blocks()}

    def format(self):
        """The account as a text table (kWh and % of each block's inputs)."""
        width = 66
        rows = [self.title, f"{'':<{width}}{'kWh':>10}{'%':>9}"]
        for name, total_in, lines in self.blocks():
            rows.append(f"{name} -- inputs {total_in:.2f} kWh")
            for ln in lines:
                label = f"({ln.label})" if ln.role == "info" else ln.label
                rows.append(f"  {_MARK[ln.role]} {label:<{width - 4}}{ln.kwh:>10.2f}{ln.percent:>9.2f}")
        return "\n".join(rows)

    def __str__(self):
        return self.format()

    def to_dict(self):
        """The account as plain data: title, kind, every block's lines (kWh, %) and residual, the
        quantities [kWh]."""
        blocks = []
        for name, total_in, lines in self.blocks():
            blocks.append({
                "name": name, "inputs_kwh": total_in,
                "lines": [{"key": ln.key, "label": ln.label, "role": ln.role, "kwh": ln.kwh, "percent": ln.percent}
                          for ln in lines[:-1]],
                "residual_kwh": lines[-1].kwh, "residual_percent": lines[-1].percent,
            })
        return {"title": self.title, "vehicle_kind": self.vehicle_kind, "blocks": blocks,
                "quantities_kwh": {k: x / J_PER_KWH for k, x in self.items}}


# --- the vehicle's data --------------------------------------------------------------------------


def vehicle_from_json(text):
    """Rebuild a vehicle from a journey's ``vehicle_json`` (also from a journey read back from HDF5).

    Parameters
    ----------
    text : str
        The JSON text (``JourneyResult.vehicle_json``).
    """
    try:
        d = json.loads(text)
    except (TypeError, ValueError) as exc:
        raise FastrailError(f"the result's vehicle data is not valid JSON ({exc})") from None
    if not isinstance(d, dict) or "kind" not in d:
        raise FastrailError("the result carries no vehicle data (vehicle_json is empty); pass vehicle=")
    return _vehicle(d)


def _vehicle(d):
    d = dict(d)
    kind = d.pop("kind", None)
    if kind == "hydro-mechanic" or (kind is None and "gearbox" in d):
        return HydroMechanicVehicle(**{**d, "engine": Engine(**d["engine"]),
                                       "converter": TorqueConverter(**d["converter"]),
                                       "gearbox": Gearbox(**d["gearbox"])})
    if kind == "hybrid":
        return HybridVehicle(**{**d, "diesel": _vehicle(d["diesel"]),
                                "motor_generator": MotorGenerator(**d["motor_generator"]),
                                "battery": Battery(**d["battery"])})
    if kind == "simple":
        return SimpleVehicle(**d)
    if kind == "electric" or (kind is None and "regen_efficiency" in d):
        return ElectricVehicle(**d)
    if kind == "diesel-electric":
        return DieselElectricVehicle(**{**d, "engine": Engine(**d["engine"])})
    if kind == "battery-electric":
        return BatteryElectricVehicle(**{**d, "traction": _vehicle(d["traction"]), "battery": Battery(**d["battery"])})
    if kind == "tractive-effort":
        return TractiveEffortVehicle(**{**d, "effort_curve": tuple(tuple(p) for p in d["effort_curve"]),
                                        "resistance": law_from_dict(d["resistance"])})
    if kind == "diesel-tractive-effort":
        return DieselTractiveEffortVehicle(**{**d, "effort_curve": tuple(tuple(p) for p in d["effort_curve"]),
                                              "resistance": law_from_dict(d["resistance"])})
    raise FastrailError(f"no energy-flow account for vehicle kind {kind!r}")


@dataclass(frozen=True)
class _Engine:
    """The engine constants of the kernel's fuel and auxiliary law (per engine)."""

    fuel_k: float  # kg per J of indicated work, 1 / (eta_ind LHV)
    fric0: float
    fric1: float
    w_idle: float
    p_m: float
    p_aux: float  # mechanical P_aux,c [W]
    lhv: float
    eta_ind: float

    @classmethod
    def of(cls, e, p_aux=None):
        return cls(fuel_k=1.0 / (e.indicated_efficiency * e.fuel_lhv_j_kg),
                   fric0=e.fmep_const_pa * e.displacement_m3 / (4.0 * math.pi),
                   fric1=e.fmep_per_krpm_pa / (1000.0 * RPM) * e.displacement_m3 / (4.0 * math.pi),
                   w_idle=e.idle_speed_rpm * RPM, p_m=e.aux_cooling_share,
                   p_aux=e.aux_const_w if p_aux is None else p_aux, lhv=e.fuel_lhv_j_kg,
                   eta_ind=e.indicated_efficiency)

    def friction_w(self, w):
        return (self.fric0 + self.fric1 * w) * w

    @property
    def idle_power_w(self):
        return self.p_aux / (1.0 - self.p_m)


def _kind(vehicle):
    kind = getattr(vehicle, "kind", None)
    if kind == "hybrid" and not vehicle.mg_enabled:
        return "hydro-mechanic"
    if kind == "tractive-effort":
        return "simple"  # the same account: wheel work / efficiency, a regeneration share credited
    return kind


def _diesel(vehicle):
    """The diesel underneath a hybrid (with the hybrid's mass), or the diesel itself."""
    return vehicle.as_diesel() if isinstance(vehicle, HybridVehicle) else vehicle


# --- one section ---------------------------------------------------------------------------------


def section_flow(section, vehicle, title=None):
    """The energy-flow account of one run.

    Parameters
    ----------
    section : SectionResult
        A run with its trajectory.
    vehicle : vehicle
        The vehicle it was run with (a journey's: ``vehicle_from_json(journey.vehicle_json)``).
    title : str, optional
        The table's title.

    Returns
    -------
    EnergyFlow
    """
    traj = section.trajectory
    if traj is None:
        raise FastrailError(f"subsection {section.index} carries no trajectory: its energy flow cannot be accounted")
    kind = _kind(vehicle)
    q = _wheel(traj, vehicle)
    if kind == "hydro-mechanic":
        q.update(_hydro(traj, _diesel(vehicle), None))
    elif kind == "hybrid":
        q.update(_hydro(traj, vehicle.as_diesel(), vehicle))
        # a step that holds traction and braking books its M/G flow as _hydro says; the result has it as recuperated
        q["recuperated_with_traction"] = float(section.recuperated_j) - q["recuperated"]
    elif kind == "simple":
        q.update(_simple(traj, vehicle))
    elif kind in ("electric", "battery-electric"):
        q.update(_electric(traj, section, vehicle, kind))
    elif kind == "diesel-electric":
        q.update(_diesel_electric(traj, vehicle))
    elif kind == "diesel-tractive-effort":
        q.update(_diesel_effort(traj, vehicle))
    else:
        raise FastrailError(f"no energy-flow account for vehicle kind {kind!r}")
    if title is None:
        title = (f"Energy flow: subsection {section.index} {section.origin} -> {section.destination}, "
                 f"{getattr(vehicle, 'name', kind)}")
    return EnergyFlow(title, kind, tuple(q.items()))


def _wheel(traj, vehicle):
    ds = traj.ds_m
    v_end = traj.v_m_s[-1] + traj.a_m_s2[-1] * traj.dt_s[-1] if len(traj) else 0.0
    v_start = traj.v_m_s[0] if len(traj) else 0.0
    meff = vehicle.rot_factor * vehicle.mass_kg
    return {
        "traction_work": float(np.sum(traj.traction_force_n * ds)),
        "resistance_work": float(np.sum(traj.resistance_force_n * ds)),
        "potential_change": float(np.sum(traj.gradient_force_n * ds)),
        "kinetic_change": 0.5 * meff * (float(v_end) ** 2 - float(v_start) ** 2),
        "braking_work": float(np.sum(traj.braking_force_n * ds)),
    }


def _engine_steps(traj, eng, n):
    """Per step: (fuel energy, indicated, friction, shaft work) of the whole vehicle [J].

    A step's recorded operating point (w, T) is its last traction point; the step is split into that
    point for tau and idling for dt - tau so that its fuel is met (tau = dt where the two cost the same)."""
    dt = traj.dt_s
    fuel = traj.fuel_rate * dt
    ind = fuel / eng.fuel_k
    w = traj.engine_speed_rad_s
    p_e = traj.engine_torque_nm * w
    i_pt = p_e + eng.friction_w(w)
    i_idle = eng.idle_power_w + eng.friction_w(eng.w_idle)
    den = i_pt - i_idle
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(np.abs(den) > 1e-9 * np.abs(i_pt), (ind / n - i_idle * dt) / den, dt)
    tau = np.clip(tau, 0.0, dt)
    fric = n * (eng.friction_w(w) * tau + eng.friction_w(eng.w_idle) * (dt - tau))
    return fuel * eng.lhv, ind, fric, ind - fric


def _hydro(traj, diesel, hybrid):
    """Diesel or parallel hybrid: engine, drive shaft and transmission, braking, electric path."""
    n = diesel.n_units
    e = diesel.engine
    gb = diesel.gearbox
    mg = hybrid.motor_generator if hybrid is not None else None
    p_el_aux = hybrid.aux_electric_share * e.aux_const_w if hybrid is not None else 0.0
    eng = _Engine.of(e, e.aux_const_w - p_el_aux)
    c1 = diesel.clutch_efficiency  # clutch C, the hybrid's C1 (validated equal)
    c2 = mg.clutch_mg_efficiency if mg is not None else 1.0
    dt, ds, v0 = traj.dt_s, traj.ds_m, traj.v_m_s
    fuel_j, ind, fric, shaft = _engine_steps(traj, eng, n)
    aux_c = n * eng.p_aux * dt
    cooling = eng.p_m * shaft
    after_c1_in = (1.0 - eng.p_m) * shaft - aux_c
    e_out = c1 * after_c1_in  # engine work through clutch C1 to the drive shaft
    wt = traj.traction_force_n * ds
    wb = traj.braking_force_n * ds
    braking = (wt <= 0.0) & (wb > 0.0)
    traction = wt > 0.0
    if hybrid is not None:
        p_mg, p_el, p_dc = traj.mg_power_w, traj.mg_electric_power_w, traj.dc_power_w
        e_plus = n * np.maximum(p_mg, 0.0) * dt
        e_minus = n * np.maximum(-p_mg, 0.0) * dt
        mg_loss = n * (p_el - p_mg) * dt
        conv_loss = n * (p_dc - p_el) * dt
    else:
        e_plus = e_minus = mg_loss = conv_loss = np.zeros_like(dt)
    c2_loss = (1.0 - c2) * e_plus + (1.0 / c2 - 1.0) * e_minus
    ratios = np.asarray(gb.ratios)
    kw = diesel.axle_ratio * ratios / diesel.wheel_radius_m
    eta_g = np.asarray(gb.efficiencies)
    eta_a = diesel.axle_efficiency
    gear = np.clip(traj.gear - 1, 0, len(ratios) - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        v_mean = np.where(dt > 0.0, ds / dt, v0)  # the kernel's operating point: the mean speed
    # gearbox input from the drive shaft (traction) and from the wheels (braking: reversed)
    shaft_net = e_out + c2 * e_plus - e_minus / c2
    from_wheels = np.zeros_like(dt)
    if hybrid is not None:
        g_rec = _recuperation_gear(traj, hybrid, kw, eta_g * eta_a, v_mean)
        # a step that holds traction and braking (a cruise into a limit drop's braking) keeps one net M/G
        # energy: where it generates, what it takes is booked as coming from the wheels' braking work (up
        # to that work through axle and gearbox), not from the shaft. Exact where the M/G idles in the
        # traction phase (x = 0); with x != 0 the record cannot split the net flow, and the traction
        # phase's share shows in the residuals
        both = (wt > 0.0) & (wb > 0.0) & (e_minus > 0.0)
        from_wheels = np.where(both, np.minimum(e_minus / c2, wb * eta_g[g_rec] * eta_a), 0.0)
        shaft_net = shaft_net + from_wheels
    w_t = kw[gear] * v_mean
    slip = traction & (traj.engine_speed_rad_s > w_t * (1.0 + 1e-9) + 1e-12)
    e_gb = np.where(traction, shaft_net, 0.0)
    # where the converter or the clutch slips, the gearbox input the kernel derives from the wheel force
    # at the step-start speed (turbine side); elsewhere the engine side's own work
    e_turb = np.where(slip, traj.traction_force_n * ds / (eta_g[gear] * eta_a), e_gb)
    q = {
        "fuel": float(np.sum(fuel_j)),
        "combustion_loss": float(np.sum(fuel_j - ind)),
        "friction_loss": float(np.sum(fric)),
        "aux_const": float(np.sum(aux_c)),
        "aux_cooling": float(np.sum(cooling)),
        "engine_to_shaft": float(np.sum(e_out[~braking])),
        "converter_loss": float(np.sum(np.where(traction, e_gb - e_turb, 0.0))),
        "gearbox_loss": float(np.sum(e_turb * (1.0 - eta_g[gear]))),
        "axle_loss": float(np.sum(e_turb * eta_g[gear] * (1.0 - eta_a))),
    }
    q["clutch_c1_loss"] = float(np.sum((1.0 - c1) * after_c1_in))  # the diesel's clutch C, a hybrid's C1
    if hybrid is None:
        q["friction_brake"] = float(np.sum(wb))
        return q
    # braking: the M/G's share of the braking work F ds (kernel: power at the mean speed through axle and
    # gear in the recuperation gear) -- the rest is the friction brake
    rec_in = np.where(braking, e_minus / c2 - e_out, 0.0) + from_wheels  # gearbox input from the wheels
    r_wheel = rec_in / (eta_g[g_rec] * eta_a)  # the M/G's share of the braking work at the wheel
    p_batt, p_chem = traj.battery_power_w, traj.chemical_power_w
    q.update({
        "engine_to_shaft_braking": float(np.sum(e_out[braking])),
        "mg_to_shaft": float(np.sum(e_plus[~braking])),
        "shaft_to_mg": float(np.sum(e_minus[~braking])),
        "clutch_c2_loss": float(np.sum(c2_loss[~braking])),
        "friction_brake": float(np.sum(np.where(traction, 0.0, wb - r_wheel))),
        "braking_with_traction": float(np.sum((wb - r_wheel)[traction])),
        "wheel_to_mg_in_traction": float(np.sum(from_wheels)),
        "axle_loss_braking": float(np.sum(r_wheel * (1.0 - eta_a))),
        "gearbox_loss_braking": float(np.sum(r_wheel * eta_a * (1.0 - eta_g[g_rec]))),
        "clutch_c2_loss_braking": float(np.sum(c2_loss[braking])),
        "mg_loss_braking": float(np.sum(mg_loss[braking])),
        "dc_converter_loss_braking": float(np.sum(conv_loss[braking])),
        "recuperated": float(np.sum(-n * p_dc[braking] * dt[braking])),
        "mg_loss": float(np.sum(mg_loss[~braking])),
        "dc_converter_loss": float(np.sum(conv_loss[~braking])),
        "battery_chemical": float(np.sum(n * p_chem * dt)),
        "battery_loss": float(np.sum(n * (p_chem - p_batt) * dt)),
        "aux_electric": float(np.sum(n * (p_batt - p_dc) * dt)),
    })
    return q


def _recuperation_gear(traj, hybrid, kw, eta, v_mean):
    """Per step, the kernel's recuperation gear (``kernels.section``): of the gears locked and within
    the M/G's speed at the step-start speed, the one whose M/G generates the most terminal power at the
    step's mean speed within the input torque and M/G limits (lowest on a tie; 0 where none)."""
    mg, gb, n = hybrid.motor_generator, hybrid.diesel.gearbox, hybrid.n_units
    w_lock = pack_vehicle(hybrid).transmission.lockup_turbine_speed_rad_s
    v0 = traj.v_m_s
    p_wheel = traj.braking_force_n * v_mean / n
    best = np.zeros(len(v0))
    g_rec = np.zeros(len(v0), dtype=np.int64)
    for g in range(len(kw)):
        w0, w = kw[g] * v0, kw[g] * v_mean
        ok = (w0 <= mg.speed_max_rpm * RPM) & ((g > 0) | (w0 >= w_lock)) & (w > 0.0)
        w_safe = np.where(ok, w, 1.0)
        p_gen = np.minimum(np.minimum(p_wheel * eta[g], gb.input_torque_max_nm * w_safe) * mg.clutch_mg_efficiency,
                           np.minimum(mg.torque_max_nm * w_safe, mg.power_max_w))
        t = p_gen / w_safe
        p_el = -p_gen + mg.loss_copper_w_per_nm2 * t * t + mg.loss_iron_w_s * w_safe + mg.loss_constant_w
        better = ok & (p_el < best)
        best = np.where(better, p_el, best)
        g_rec = np.where(better, g, g_rec)
    return g_rec


def _traction_loss(traj, vehicle, wt):
    """(1 / efficiency - 1) x wheel work; a tractive-effort vehicle's efficiency map is evaluated per
    step at its mean speed and traction force (exact for steps of one phase; a step split by an event
    takes the step's mean for each of its phases)."""
    if getattr(vehicle, "efficiency_map", None) is None:
        return wt * (1.0 / vehicle.efficiency - 1.0)
    ds, dt, f = traj.ds_m, traj.dt_s, traj.traction_force_n
    v = np.divide(ds, dt, out=np.zeros_like(ds), where=dt > 0.0)
    eta = vehicle.efficiency_at(v, f)
    return float(np.sum(f * ds * (1.0 / eta - 1.0)))


def _simple(traj, vehicle):
    ds = traj.ds_m
    wt = float(np.sum(traj.traction_force_n * ds))
    wb = float(np.sum(traj.braking_force_n * ds))
    return {
        "energy_net": float(np.sum(traj.fuel_rate * traj.dt_s)),  # the simple vehicle's "fuel rate" is power
        "regen_credit": vehicle.regen_fraction * wb,
        "traction_loss": _traction_loss(traj, vehicle, wt),
        "not_recovered": (1.0 - vehicle.regen_fraction) * wb,
    }


def _electric(traj, section, vehicle, kind):
    t = vehicle.traction if kind == "battery-electric" else vehicle
    dt, ds = traj.dt_s, traj.ds_m
    wt = float(np.sum(traj.traction_force_n * ds))
    wb = float(np.sum(traj.braking_force_n * ds))
    w_eb = float(np.sum(traj.electric_brake_force_n * ds))
    q = {
        "traction_loss": wt * (1.0 / t.efficiency - 1.0),
        "aux_electric": t.aux_power_w * float(np.sum(dt)),
        "friction_brake": wb - w_eb,
        "electric_brake_loss": (1.0 - t.regen_efficiency) * w_eb,
        "recuperated": float(section.recuperated_j),
    }
    if kind == "battery-electric":
        q["battery_chemical"] = float(np.sum(traj.chemical_power_w * dt))
        q["battery_loss"] = float(np.sum((traj.chemical_power_w - traj.battery_power_w) * dt))
    else:
        q["supply_net"] = float(np.sum(traj.supply_power_w * dt))
    return q


def _diesel_electric(traj, vehicle):
    n = vehicle.n_engines
    eng = _Engine.of(vehicle.engine)
    dt, ds = traj.dt_s, traj.ds_m
    fuel = traj.fuel_rate * dt
    p_sup = traj.supply_power_w  # the electrical power of the set (traction and auxiliaries)
    gen_shaft = p_sup / vehicle.generator_efficiency * dt
    shaft = (gen_shaft + n * eng.p_aux * dt) / (1.0 - eng.p_m)
    wt = float(np.sum(traj.traction_force_n * ds))
    return {
        "fuel": float(np.sum(fuel)) * eng.lhv,
        "combustion_loss": float(np.sum(fuel)) * eng.lhv * (1.0 - eng.eta_ind),
        "friction_loss": float(np.sum(n * eng.friction_w(traj.engine_speed_rad_s) * dt)),
        "aux_const": float(np.sum(n * eng.p_aux * dt)),
        "aux_cooling": float(np.sum(eng.p_m * shaft)),
        "engine_to_shaft": float(np.sum(gen_shaft)),
        "generator_loss": float(np.sum(gen_shaft - p_sup * dt)),
        "traction_loss": wt * (1.0 / vehicle.efficiency - 1.0),
        "aux_electric": vehicle.aux_power_w * float(np.sum(dt)),
        "friction_brake": float(np.sum(traj.braking_force_n * ds)),
    }


def _diesel_effort(traj, vehicle):
    """The diesel tractive-effort vehicle: its fuel map has no split of the engine's losses, so the
    engine block is fuel energy in, engine work out (wheel work / efficiency + auxiliaries, from the
    trajectory and the efficiency) and the rest its loss; the drive block splits the engine work."""
    dt, ds = traj.dt_s, traj.ds_m
    fuel = float(np.sum(traj.fuel_rate * dt)) * vehicle.engine.fuel_lhv_j_kg
    wt = float(np.sum(traj.traction_force_n * ds))
    loss = _traction_loss(traj, vehicle, wt)
    aux = vehicle.aux_power_w * float(np.sum(dt))
    return {"fuel": fuel, "engine_loss": fuel - (wt + loss + aux), "engine_to_drive": wt + loss,
            "traction_loss": loss, "aux_mechanical": aux, "friction_brake": float(np.sum(traj.braking_force_n * ds))}


# --- standing and journeys -----------------------------------------------------------------------


def dwell_flow(journey, vehicle):
    """The energy flow of a journey's standing at the stops (the engines idling, the auxiliaries on).

    Built from the journey's dwell totals (``dwell_fuel_kg``, ``dwell_energy_j``, ``dwell_s``) and the
    vehicle's data; the engine block's residual compares the fuel the result books with the model's.

    Parameters
    ----------
    journey : JourneyResult
        The journey.
    vehicle : vehicle
        Its vehicle.
    """
    kind = _kind(vehicle)
    t = float(sum(journey.dwell_s))
    q = {}
    if kind in ("hydro-mechanic", "hybrid", "diesel-electric"):
        fuel = journey.dwell_fuel_kg * (vehicle.engine.fuel_lhv_j_kg)
        q["fuel"] = q["fuel_standing"] = fuel
        q["combustion_loss"] = fuel * (1.0 - vehicle.engine.indicated_efficiency)
    if kind == "hydro-mechanic":
        eng = _Engine.of(_diesel(vehicle).engine)
        n = vehicle.n_units
        q.update(friction_loss=n * eng.friction_w(eng.w_idle) * t, aux_const=n * eng.p_aux * t,
                 aux_cooling=n * eng.p_m * eng.idle_power_w * t)
    elif kind == "hybrid":
        mg, n, e = vehicle.motor_generator, vehicle.n_units, vehicle.engine
        p_el_aux = vehicle.aux_electric_share * e.aux_const_w
        eng = _Engine.of(e, e.aux_const_w - p_el_aux)
        # standing SOC-neutral: the idling engine drives the M/G for the electrical auxiliaries
        w = eng.w_idle
        p_el = -p_el_aux / mg.converter_efficiency
        a, c = mg.loss_copper_w_per_nm2 / (w * w), mg.loss_iron_w_s * w + mg.loss_constant_w - p_el
        p_mg = -2.0 * c / (1.0 + math.sqrt(max(1.0 - 4.0 * a * c, 0.0)))  # P_el = P_mg + losses, solved
        to_shaft = -p_mg / mg.clutch_mg_efficiency
        p_e = (to_shaft / mg.clutch_engine_efficiency + eng.p_aux) / (1.0 - eng.p_m)
        q.update(friction_loss=n * eng.friction_w(w) * t, aux_const=n * eng.p_aux * t,
                 aux_cooling=n * eng.p_m * p_e * t,
                 clutch_c1_loss=n * to_shaft * (1.0 / mg.clutch_engine_efficiency - 1.0) * t,
                 engine_to_shaft=n * to_shaft * t, shaft_to_mg=-n * p_mg * t,
                 clutch_c2_loss=n * (to_shaft + p_mg) * t, mg_loss=n * (p_el - p_mg) * t,
                 dc_converter_loss=n * (-p_el_aux - p_el) * t, aux_electric=n * p_el_aux * t)
    elif kind == "diesel-electric":
        eng = _Engine.of(vehicle.engine)
        n = vehicle.n_engines
        gen_shaft = vehicle.aux_power_w / vehicle.generator_efficiency
        p_e = (gen_shaft / n + eng.p_aux) / (1.0 - eng.p_m)
        q.update(friction_loss=n * eng.friction_w(_least_fuel_speed(vehicle.engine, p_e)) * t,
                 aux_const=n * eng.p_aux * t, aux_cooling=n * eng.p_m * p_e * t, engine_to_shaft=gen_shaft * t,
                 generator_loss=(gen_shaft - vehicle.aux_power_w) * t, aux_electric=vehicle.aux_power_w * t)
    elif kind == "diesel-tractive-effort":
        fuel = journey.dwell_fuel_kg * vehicle.engine.fuel_lhv_j_kg
        aux = vehicle.aux_power_w * t
        q.update(fuel=fuel, fuel_standing=fuel, engine_loss=fuel - aux, aux_mechanical=aux)
    elif kind == "electric":
        q.update(supply_net=journey.dwell_energy_j, aux_electric=journey.dwell_aux_j)
    elif kind == "battery-electric":
        q.update(battery_chemical=journey.dwell_energy_j, aux_electric=vehicle.aux_power_w * t,
                 battery_loss=journey.dwell_energy_j - vehicle.aux_power_w * t)
    return EnergyFlow(f"Energy flow: standing at the stops ({t:.0f} s)", kind, tuple(q.items()))


def _least_fuel_speed(engine, p_e):
    """The generator set's engine speed at shaft power ``p_e``: the lowest speed whose full-load power
    reaches it (friction rises with speed) [rad/s]."""
    rpm = np.linspace(engine.idle_speed_rpm, engine.max_speed_rpm, 4001)
    full = np.interp(rpm, engine.full_load_speed_rpm, engine.full_load_torque_nm) * rpm * RPM
    ok = np.nonzero(full >= p_e)[0]
    return float(rpm[ok[0] if ok.size else int(np.argmax(full))]) * RPM


def journey_flow(journey, vehicle=None):
    """The energy-flow account of a whole journey: the sum of its sections' and its standing.

    Parameters
    ----------
    journey : JourneyResult
        The journey (its sections must carry trajectories).
    vehicle : vehicle, optional
        Its vehicle; by default rebuilt from ``journey.vehicle_json``.
    """
    if vehicle is None:
        vehicle = vehicle_from_json(journey.vehicle_json)
    total = dwell_flow(journey, vehicle)
    for sec in journey.sections:
        total = section_flow(sec, vehicle) + total
    title = (f"Energy flow: {journey.vehicle_name}, {journey.kind}, {journey.track_name} "
             f"({len(journey.sections)} subsections and the standing at the stops)")
    return total.retitled(title)

"""Plain-Python twin of the compiled step loop: the executable specification of the model.

``fastrail.kernels`` runs the 1 s step loop (``kernels.section.simulate``) as Numba code written
for speed: flat arrays, hoisted scalars, branch-free table lookups. This module states the same
discrete model slowly and readably. It takes the vehicle and section dataclasses, gives every
quantity a physical name, and builds a step from small functions. ``tests/test_reference.py`` holds kernel and twin equal (1e-9 relative on every
output and every record row) on hand-made, targeted and random cases. A change made to one of
them and not the other fails those tests; make the same change here.

What the twin takes from ``fastrail.kernels.pack``: only the *model data* that packing derives from a
vehicle by root finding and sampling. Those are the full-load torque table, the same less the
auxiliaries of eq. (1) (for a hybrid: less the mechanical auxiliaries, after clutch C1), the
converter's full-load turbine torque table and its two inversion tables, the lock-up turbine speed,
the largest converter speed ratio and the battery's open-circuit voltage table. They are read from
``pack_vehicle`` and interpolated linearly on their uniform grids (:class:`UniformTable`; a test
checks it against ``np.interp``). Every other number (resistance, per-gear factors, friction,
fuel, shift speeds, the M/G and battery data) is derived here from the vehicle fields. No compiled
function is called.

Wherever a number feeds back into position or speed, the twin does the kernel's floating-point
operations in the kernel's order, so the two trajectories are bit-identical. Two cases need this:
the table lookups, and acceleration as force times 1 / m_eff. The last braking step is
ill-conditioned (see :class:`Train`), so "equal up to rounding" would not hold to 1e-9 there.
Fuel, engine and electric numbers use the clearest formula and agree to ~1e-15.

Use::

    totals, record = simulate_reference(vehicle, section, p_va, s_cr, q=1.0, x=0.0, soc0=None)
    totals.time_s, totals.cost, totals.steps, totals.soc_end   # ... (kernels.params.RunTotals)
    record["v_m_s"]   # float64 array, one value per step

``totals`` is the :class:`~fastrail.kernels.params.RunTotals` that ``kernels.section.simulate``
returns. ``record`` is a dict mapping every name of ``fastrail.results.TRAJECTORY_FIELDS`` -- and
for an active hybrid also of ``HYBRID_FIELDS`` -- to a float64 array of length ``steps``. It holds
the same numbers as the kernel's ``rec[row, :steps]``. As in the kernel, ``gear``, ``regime`` and ``mode`` are whole numbers
stored as floats. :func:`record_rows` stacks it into the kernel's (NREC, steps) layout. A stalled
or overrunning step is neither counted nor recorded.

A step, as the kernel does it (paper Fig. 2 with the planner of Sec. II-B):

1. at most one regime transition (T1-T5 of Fig. 3) from the state at the step start;
2. resistance, at the step-start speed, held over the step (explicit Euler in speed);
3. when the wheels may first pull (the first phase that is not coasting), the clutch closes:
   the gear from the previous step's gear and engine load (the paper's footnote), and the
   traction limit at the step-start speed;
4. in every phase the force follows from the step-start state, and the engine's and the M/G's
   operating point (diesel, hybrid) from the phase's mean speed ds / tau: the shaft then does the
   wheel work F ds through the efficiencies, as the electric kinds' supply (F ds / efficiency) and
   the DP reference (its transitions' time-mean speed) do -- the same journey costs the same fuel
   in all three;
5. the step cut into phases at the events inside it. The events are: the cruise end s_cr (T4),
   a braking curve reached (T6), the braking target speed or the stop reached (T3), the speed
   falling to zero, and the start of a gradient or speed-limit piece (forces change there; T2
   where the limit rises). Time and fuel are then continuous in p_va and s_cr, and the stop
   lands on the station.

The parallel hybrid (paper Sec. III, :class:`ParallelHybrid`) adds the electric path to every
phase: the M/G takes the share x of the shaft power in traction (eq. 9), recuperates while the
train brakes, and stands by while it coasts; the battery feeds the electrical auxiliaries. The
trajectory does not depend on x or the SOC.

Rules the twin states explicitly. The first four were kernel bugs (K1-K4, found by the twin's
author and fixed in the kernel since); the regression sections of ``tests/test_reference.py`` hold
kernel and twin equal on each:

* a train coasting freely asks no force of the wheels, so it never recuperates (mode 5, both
  clutches open), whatever rounding leaves of the wheel force;
* the engine-capacity cap on charging is the available shaft power after clutch C1 (C1's
  efficiency counted once);
* recuperation never takes more from the drive shaft than the brake gives it: where the SOC floor
  makes the M/G generate more (weak braking), the engine supplies the rest through C1;
* at x = 1 an unlimited M/G carries the whole shaft power exactly (pure M/G, the engine idles);
* an overrunning step counts for neither the final SOC nor the recuperated energy.
"""

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..kernels.codes import (
    ACCEL,
    BRAKE,
    COAST,
    CRUISE,
    OK,
    OVERRUN,
    STALL,
    STEP_CAP,
)
from ..errors import FastrailError
from ..vehicles.hybrid import HybridVehicle
from ..kernels import layout as L  # record row constants only
from ..kernels.params import RunTotals
from ..kernels.pack import max_steps_for, pack_vehicle
from ..results import BATTERY_FIELDS, ELECTRIC_FIELDS, HYBRID_FIELDS, TRAJECTORY_FIELDS
from ..vehicles.components import GRAVITY_M_S2, RPM
from ..vehicles.conventional import HydroMechanicVehicle, SimpleVehicle
from ..vehicles.tractive_effort import DieselTractiveEffortVehicle, TractiveEffortVehicle
from .twin_braking import ON_CURVE_REL_TOL as CURVE_ON_REL_TOL
from .twin_braking import BrakingCurves, CoastingCurves, EcoTargets, held_section

# --- planner constants (the kernel's; a test checks that they are equal)
EPS_X = 1e-6  # [m] positions closer than this are the same point
EPS_V = 1e-9  # [m/s] speeds closer than this are the same speed
V_COAST_MIN = 1.0  # [m/s] a coasting train holds this crawl speed with traction, so it never stalls
NO_COAST = 1e300  # s_cr meaning "never coast"
MAX_PHASES = 8  # a step is cut at most this often; the kernel's fixed phase loop
ON_CURVE_REL_TOL = 1e-6  # braking needing this much less than b has left its braking curve
FINAL_CRAWL_M = 1e-3  # [m] this close to the stop the needed deceleration is all rounding
OVERRUN_M = 1e-3  # [m] a step ending this far past the stop is a planner failure
STEP_DONE_S = 1e-12  # [s] a step with less time than this left is complete
ECMS_TIE_BAND = 1e-3  # ECMS: width of the pure-electric tie band, in idle fuel flows [-]
ECMS_TIE_EPS = 1e-12  # ECMS: cost differences below this many idle fuel flows are rounding [-]

# what ended a phase before the end of the step
_NO_EVENT, _CURVE_REACHED, _TARGET_SPEED_REACHED, _STOPPED, _PIECE_STARTS, _STATION_REACHED = 0, 2, 3, 4, 5, 6
_CRUISE_END = 1
_COAST_IN = 7  # eco family: a limit drop's coasting curve reached
_LOCKUP = 8  # the converter's turbine reaches the lock-up speed: first gear locks for the rest of the step
_HOLD_SPEED_REACHED = 9  # eco family: a train rolling freely above the hold speed is back at it

# operating modes of the parallel hybrid (paper Sec. III); 0 in the record of other vehicles
MODE_ENGINE = 1  # pure ICE
MODE_ELECTRIC = 2  # pure M/G: clutch C1 open, the engine idles for the mechanical auxiliaries
MODE_BOOST = 3  # engine and M/G drive together
MODE_CHARGE = 4  # load level increasing: the engine drives the wheels and charges the battery
MODE_COAST = 5  # the drive shaft decoupled from both machines (coasting, standing, friction braking)
MODE_RECUPERATE = 6  # the M/G brakes through the gearbox and charges the battery


# ---------------------------------------------------------------------------------------------
# vehicle model


@dataclass(frozen=True)
class UniformTable:
    """Samples y[i] at x = i / inv_dx (i = 0, 1, ...): linear in between, held at the ends outside.

    Equal to ``np.interp`` on the grid ``arange(n) / inv_dx`` up to rounding (a test checks it).
    The lookup is written out with the kernel's operations so that the twin's trajectories are
    bit-identical to the kernel's (see :class:`Train`).
    """

    inv_dx: float
    y: tuple

    @classmethod
    def from_packed(cls, values, inv_dx):
        """The packed table ``values`` whose grid step is ``1 / inv_dx`` (see ``fastrail.kernels.pack``)."""
        return cls(float(inv_dx), tuple(float(v) for v in values))

    @property
    def grid(self):
        return np.arange(len(self.y)) / self.inv_dx

    def __call__(self, x):
        last = len(self.y) - 1
        u = min(max(x * self.inv_dx, 0.0), float(last))  # position in grid steps, clamped
        i = min(int(u), last - 1)  # the sample at or below u (the last interval at the end)
        return self.y[i] + (u - i) * (self.y[i + 1] - self.y[i])

    @property
    def x_end(self):
        return (len(self.y) - 1) / self.inv_dx

    @property
    def y_end(self):
        return self.y[-1]


def clamp(value, lo, hi):
    return min(max(value, lo), hi)


@dataclass(frozen=True)
class Gear:
    """Fixed ratios of one gear, axle gear and wheel included."""

    turbine_speed_per_train_speed: float  # gearbox input speed per train speed [rad/s per m/s]
    wheel_force_per_input_torque: float  # wheel force per gearbox input torque of one unit [N/(N m)]

    @property
    def efficiency(self):
        """Share of the power that passes gearbox and axle gear: wheel power / input power."""
        return self.wheel_force_per_input_torque / self.turbine_speed_per_train_speed


@dataclass(frozen=True)
class EnginePoint:
    """Where the engine runs in a traction phase."""

    speed_rad_s: float
    torque_nm: float  # shaft torque incl. the auxiliaries
    fuel_rate_kg_s: float  # of the whole vehicle
    load: float  # of the gearbox input power as if the engine gave all of it (decides the shifts)


@dataclass(frozen=True)
class PhaseDemand:
    """What the planner asks of the powertrain in one phase."""

    gear: int  # of this step (zero-based)
    v_step_start_m_s: float  # the speed the gear is decided at
    wheel_force_n: float  # of the whole vehicle: > 0 pulling, < 0 braking, 0 rolling freely
    pulling: bool  # the wheels pull: a positive force outside coasting
    distance_m: float
    duration_s: float
    v_phase_start_m_s: float = 0.0  # speed at the phase start (electric brake's power cap, mean power)
    a_m_s2: float = 0.0  # acceleration over the phase
    converter: bool = False  # first gear drives through the converter in this phase

    @property
    def v_phase_end_m_s(self):
        return self.v_phase_start_m_s + self.a_m_s2 * self.duration_s

    @property
    def v_mean_m_s(self):
        """Mean speed of the phase: distance / duration, written without the division."""
        return self.v_phase_start_m_s + 0.5 * self.a_m_s2 * self.duration_s


@dataclass(frozen=True)
class ElectricFlows:
    """The electric path of one propulsion unit over a phase (powers constant in the phase)."""

    mg_power_w: float  # mechanical, > 0 motoring
    mg_electric_power_w: float  # at the M/G terminals
    dc_power_w: float  # on the converter's DC side
    battery_power_w: float  # at the battery terminals, > 0 discharging
    battery_current_a: float  # > 0 discharging
    ocv_v: float  # open-circuit voltage at the phase start
    mg_turning: bool  # the M/G has torque or losses (coupled, or driven by the engine)
    limited: bool  # a torque, power or battery limit cut the M/G's request

    @property
    def chemical_power_w(self):
        return self.ocv_v * self.battery_current_a


@dataclass(frozen=True)
class PhaseCost:
    """What a phase costs: fuel (simple vehicle: energy), and what the record shows of it."""

    fuel: float
    engine: EnginePoint = None  # traction phases of the diesel and the hybrid
    electric: ElectricFlows = None  # every phase of the hybrid
    mode: int = 0  # of the hybrid (MODE_*)
    recuperated_j: float = 0.0  # braking energy the M/Gs of the whole vehicle fed into the DC links
    # electric traction: net energy from the supply, the electric brake's work at the wheel
    supply_j: float = 0.0
    electric_brake_work_j: float = 0.0


@dataclass(frozen=True)
class DieselPowertrain:
    """Engine, start-up converter and gearbox of one propulsion unit, times ``n_units``.

    The wheels pull whenever the planner needs a positive wheel force outside coasting. That
    includes braking along a curve on an uphill steep enough that gravity alone would slow the
    train more. Otherwise the engines idle.

    In a hybrid the engine drives the shaft through clutch C1 (``clutch_efficiency``) and carries
    only the mechanical auxiliaries; the packed available-torque tables include both.
    """

    n_units: int
    adhesion_force_n: float  # traction cap of the whole vehicle
    gears: tuple
    idle_speed_rad_s: float
    max_speed_rad_s: float
    input_torque_max_nm: float
    aux_power_w: float  # constant auxiliary power P_aux,c on each engine (its mechanical share)
    aux_cooling_share: float  # p_m of eq. (1): the share of the engine power the cooling takes
    clutch_efficiency: float  # clutch C between the engine and the drive shaft (a hybrid's C1)
    indicated_efficiency: float
    fuel_lhv_j_kg: float
    displacement_m3: float
    fmep_const_pa: float
    fmep_per_krpm_pa: float
    upshift_part_rad_s: float
    upshift_full_rad_s: float
    downshift_part_rad_s: float
    downshift_full_rad_s: float
    lockup_turbine_speed_rad_s: float  # first gear runs through the converter below this
    converter_speed_ratio_max: float  # the converter tables end at this speed ratio
    full_load_torque: UniformTable  # over engine speed [N m]
    available_input_torque: UniformTable  # full load less auxiliaries, after C1, over engine speed
    converter_turbine_torque: UniformTable  # full-load turbine torque over turbine speed [N m]
    converter_torque_ratio: UniformTable  # TR over y = w_turbine / sqrt(T_turbine)
    converter_tr_x_capacity: UniformTable  # TR * lambda [N m / (rad/s)^2] over the same y

    records_gear = True

    @classmethod
    def of(cls, vehicle):
        return cls(**cls.fields_of(vehicle, pack_vehicle(vehicle), vehicle.engine.aux_const_w,
                                         vehicle.clutch_efficiency))

    @staticmethod
    def fields_of(diesel, packed, aux_power_w, clutch_efficiency):
        """The fields of the diesel part ``diesel``, with the tables and converter constants of
        ``packed``; the per-gear factors are derived here."""
        engine, gearbox = diesel.engine, diesel.gearbox
        eng, tr = packed.engine, packed.transmission  # the grid steps and converter constants, by name
        gears = tuple(
            Gear(
                turbine_speed_per_train_speed=diesel.axle_ratio * ratio / diesel.wheel_radius_m,
                wheel_force_per_input_torque=(ratio * eff * diesel.axle_ratio * diesel.axle_efficiency
                                              / diesel.wheel_radius_m),
            )
            for ratio, eff in zip(gearbox.ratios, gearbox.efficiencies)
        )
        return dict(
            n_units=diesel.n_units,
            adhesion_force_n=diesel.traction_force_max_n,
            gears=gears,
            idle_speed_rad_s=engine.idle_speed_rpm * RPM,
            max_speed_rad_s=engine.max_speed_rpm * RPM,
            input_torque_max_nm=gearbox.input_torque_max_nm,
            aux_power_w=aux_power_w,
            aux_cooling_share=engine.aux_cooling_share,
            clutch_efficiency=clutch_efficiency,
            indicated_efficiency=engine.indicated_efficiency,
            fuel_lhv_j_kg=engine.fuel_lhv_j_kg,
            displacement_m3=engine.displacement_m3,
            fmep_const_pa=engine.fmep_const_pa,
            fmep_per_krpm_pa=engine.fmep_per_krpm_pa,
            upshift_part_rad_s=gearbox.upshift_rpm[0] * RPM,
            upshift_full_rad_s=gearbox.upshift_rpm[1] * RPM,
            downshift_part_rad_s=gearbox.downshift_rpm[0] * RPM,
            downshift_full_rad_s=gearbox.downshift_rpm[1] * RPM,
            lockup_turbine_speed_rad_s=float(tr.lockup_turbine_speed_rad_s),
            converter_speed_ratio_max=float(tr.converter_speed_ratio_max),
            full_load_torque=UniformTable.from_packed(packed.full_load_torque_nm, eng.full_load_inv_step_s_rad),
            available_input_torque=UniformTable.from_packed(packed.available_torque_nm, eng.full_load_inv_step_s_rad),
            converter_turbine_torque=UniformTable.from_packed(packed.converter_turbine_torque_nm,
                                                              tr.converter_torque_inv_step_s_rad),
            converter_torque_ratio=UniformTable.from_packed(packed.converter_torque_ratio, tr.converter_y_inv_step),
            converter_tr_x_capacity=UniformTable.from_packed(packed.converter_tr_capacity, tr.converter_y_inv_step),
        )

    # --- engine
    def engine_power_w(self, shaft_power_w):
        """Engine power that delivers ``shaft_power_w`` to the drive shaft (through the clutch)
        and feeds the auxiliaries of eq. (1) / (8): P_ICE = P_shaft / eta_C1 + P_aux,c + p_m P_ICE."""
        return (shaft_power_w / self.clutch_efficiency + self.aux_power_w) / (1.0 - self.aux_cooling_share)

    def friction_power_w(self, speed_rad_s):
        """fmep(n) * displacement * n / 120 with n in rpm, fmep rising linearly with n."""
        fmep_pa = self.fmep_const_pa + self.fmep_per_krpm_pa * (speed_rad_s / RPM / 1000.0)
        return fmep_pa * self.displacement_m3 * speed_rad_s / (4.0 * math.pi)

    def engine_fuel_rate_kg_s(self, speed_rad_s, engine_power_w):
        """Willans line of one engine: indicated power = engine power + friction power."""
        indicated_w = engine_power_w + self.friction_power_w(speed_rad_s)
        return indicated_w / (self.indicated_efficiency * self.fuel_lhv_j_kg)

    def engine_load(self, speed_rad_s, shaft_power_w):
        """Share of the full-load torque the engine would need to deliver ``shaft_power_w``, at most 1."""
        full_load = self.full_load_torque(speed_rad_s)
        if full_load <= 0.0:
            return 1.0
        return min(1.0, self.engine_power_w(shaft_power_w) / (speed_rad_s * full_load))

    def spare_shaft_power_w(self, speed_rad_s, shaft_power_w):
        """What the engine could give the drive shaft at this speed beyond ``shaft_power_w`` [W].

        Not limited by the gearbox input torque: power for the M/G does not pass the gearbox.
        """
        return self.available_input_torque(speed_rad_s) * speed_rad_s - shaft_power_w

    @property
    def idle_shaft_power_w(self):
        return self.engine_power_w(0.0)

    @property
    def idle_torque_nm(self):
        return self.idle_shaft_power_w / self.idle_speed_rad_s

    @property
    def idle_fuel_rate_kg_s(self):
        """Fuel flow of the whole vehicle with every engine idling and nothing at the wheels."""
        return self.n_units * self.engine_fuel_rate_kg_s(self.idle_speed_rad_s, self.idle_shaft_power_w)

    def engine_running(self, speed_rad_s, shaft_power_w, load):
        """The engines at ``speed_rad_s`` delivering ``shaft_power_w`` each."""
        power = self.engine_power_w(shaft_power_w)
        return EnginePoint(speed_rad_s=speed_rad_s, torque_nm=power / speed_rad_s,
                           fuel_rate_kg_s=self.n_units * self.engine_fuel_rate_kg_s(speed_rad_s, power),
                           load=load)

    # --- transmission
    def turbine_speed_rad_s(self, gear, v_m_s):
        return self.gears[gear].turbine_speed_per_train_speed * v_m_s

    def in_converter(self, gear, turbine_speed_rad_s):
        """First gear drives through the converter until the lock-up clutch closes."""
        return gear == 0 and turbine_speed_rad_s < self.lockup_turbine_speed_rad_s

    @property
    def lockup_train_speed_m_s(self):
        return self.lockup_turbine_speed_rad_s / self.gears[0].turbine_speed_per_train_speed

    def converter_drives(self, gear, v_phase_start_m_s, locked_up):
        """Whether a phase starting at ``v_phase_start_m_s`` drives through the converter: first gear
        below the lock-up speed, unless the lock-up clutch closed earlier in the step (a phase that
        reaches the lock-up speed ends there)."""
        return gear == 0 and v_phase_start_m_s < self.lockup_train_speed_m_s and not locked_up

    def select_gear(self, gear, was_engaged, v_m_s, load, accelerating):
        """The gear for this step (zero-based).

        If the wheels pulled in the previous step, the gearbox shifts at most one gear. The shift
        is decided on the input speed now and the last traction load (the paper's footnote).
        Otherwise the clutch closes in the gear an acceleration from rest would have reached by
        this speed: full-load shift points when accelerating, part-load ones otherwise.
        """
        if was_engaged:
            return self.shift_once(gear, self.turbine_speed_rad_s(gear, v_m_s), load)
        return self.gear_from_rest(v_m_s, self.upshift_full_rad_s if accelerating else self.upshift_part_rad_s)

    def gear_from_rest(self, v_m_s, upshift_rad_s):
        """The gear an acceleration from rest reaches by ``v_m_s`` when it shifts up at ``upshift_rad_s``."""
        gear = 0
        while gear < len(self.gears) - 1 and self.turbine_speed_rad_s(gear, v_m_s) >= upshift_rad_s:
            gear += 1
        return gear

    def shift_once(self, gear, input_speed_rad_s, load):
        """Up above the load-dependent upshift speed, down below the downshift speed, or stay."""
        upshift = self.upshift_part_rad_s + load * (self.upshift_full_rad_s - self.upshift_part_rad_s)
        downshift = self.downshift_part_rad_s + load * (self.downshift_full_rad_s - self.downshift_part_rad_s)
        if gear < len(self.gears) - 1 and input_speed_rad_s >= upshift:
            return gear + 1
        if gear > 0 and input_speed_rad_s < downshift:
            return gear - 1
        return gear

    def max_input_torque_nm(self, engine_speed_rad_s):
        """Full-load torque left for the gearbox after the auxiliaries, within the gearbox limit.

        There is none above the engine's maximum speed.
        """
        if engine_speed_rad_s > self.max_speed_rad_s:
            return 0.0
        torque = self.available_input_torque(engine_speed_rad_s)
        return min(max(torque, 0.0), self.input_torque_max_nm)

    def max_traction_force_n(self, gear, v_m_s, converter=None):
        """Largest wheel force of the whole vehicle in ``gear`` at ``v_m_s``, capped by adhesion;
        ``converter`` forces the converter state (default: the one at ``v_m_s``)."""
        turbine_speed = self.turbine_speed_rad_s(gear, v_m_s)
        if converter is None:
            converter = self.in_converter(gear, turbine_speed)
        if converter:
            # the converter multiplies the torque; the engine sits on its full-load curve
            input_torque = self.converter_turbine_torque(turbine_speed)
        else:
            # locked: the engine turns with the gearbox input (or idles with the clutch slipping)
            engine_speed = max(turbine_speed, self.idle_speed_rad_s)
            input_torque = self.max_input_torque_nm(engine_speed)
        per_units = self.n_units * input_torque * self.gears[gear].wheel_force_per_input_torque
        return min(self.adhesion_force_n, per_units)

    limit_per_phase = True  # the traction limit is renewed in every traction phase (phase_traction_force_n)

    def phase_traction_force_n(self, gear, converter, v_phase_start_m_s, time_left_s, acceleration_of):
        """The traction limit of a phase: the lower of the full-load forces at the phase-start speed and
        at the farthest mean speed the phase can reach, v + a0 tau / 2 with a0 = ``acceleration_of``
        the first (the phase's acceleration at that force: comfort limit and speed cap included), in
        the phase's converter state.

        The engine's operating point is taken at the phase's mean speed (:meth:`drive_shaft_point`);
        the full-load force is concave in speed, so the engine holds this force at every mean speed
        between the two.
        """
        force = self.max_traction_force_n(gear, v_phase_start_m_s, converter)
        v_far = max(0.0, v_phase_start_m_s + 0.5 * acceleration_of(force) * time_left_s)
        return min(force, self.max_traction_force_n(gear, v_far, converter))

    def converter_pump_point(self, turbine_speed_rad_s, turbine_torque_nm):
        """(engine speed, pump torque) that makes the converter deliver this turbine torque.

        T_t = TR(nu) lambda(nu) w_e^2 with nu = w_t / w_e. y = w_t / sqrt(T_t) = nu / sqrt(TR
        lambda) depends on nu alone, so tables over y give TR and TR * lambda directly. At light
        load the speed ratio would pass the end of the tables; it is held there.
        """
        root_torque = math.sqrt(turbine_torque_nm)
        y_end = self.converter_torque_ratio.x_end
        if turbine_speed_rad_s >= y_end * root_torque:
            engine_speed = turbine_speed_rad_s / self.converter_speed_ratio_max
            pump_torque = turbine_torque_nm / self.converter_torque_ratio.y_end
        else:
            y = turbine_speed_rad_s / root_torque
            engine_speed = math.sqrt(turbine_torque_nm / self.converter_tr_x_capacity(y))
            pump_torque = turbine_torque_nm / self.converter_torque_ratio(y)
        return engine_speed, pump_torque

    def drive_shaft_point(self, gear, converter, v_mean_m_s, wheel_force_n):
        """(speed, power) of one unit's drive shaft -- the gearbox input, or the converter's pump
        in first gear -- for a wheel force of the whole vehicle over a phase at mean speed
        ``v_mean_m_s``: wheel -> axle gear -> gearbox -> (converter) -> shaft. The shaft then does
        the wheel work F ds / efficiencies; ``converter``: the phase's state (:meth:`converter_drives`)."""
        input_torque = wheel_force_n / (self.n_units * self.gears[gear].wheel_force_per_input_torque)
        turbine_speed = self.turbine_speed_rad_s(gear, v_mean_m_s)
        if converter:
            shaft_speed, shaft_torque = self.converter_pump_point(turbine_speed, input_torque)
        else:
            shaft_speed, shaft_torque = turbine_speed, input_torque
        # the clutch or converter slips so that the engine never drops below idle
        shaft_speed = max(shaft_speed, self.idle_speed_rad_s)
        return shaft_speed, shaft_torque * shaft_speed

    # --- the energy of one phase
    def phase_cost(self, demand, soc, boost):
        """Fuel [kg] of a phase: pulling, the engine point at the phase's mean speed (the gear chosen
        at the step-start speed, the converter state at the phase start); otherwise the engines idle. ``soc`` and ``boost`` are the hybrid's."""
        if demand.pulling:
            speed, shaft_power = self.drive_shaft_point(demand.gear, demand.converter, demand.v_mean_m_s,
                                                        demand.wheel_force_n)
            point = self.engine_running(speed, shaft_power, self.engine_load(speed, shaft_power))
            return PhaseCost(fuel=point.fuel_rate_kg_s * demand.duration_s, engine=point)
        return PhaseCost(fuel=self.idle_fuel_rate_kg_s * demand.duration_s)


@dataclass(frozen=True)
class SimpleTraction:
    """Textbook traction: force and power caps, a constant efficiency, some regeneration.

    Its "fuel" is energy [J]: traction work / efficiency, less ``regen_fraction`` of the braking
    work at the wheel (the "recuperated" energy). It has no gears and no engine speed, and records
    zeros for them.
    """

    force_max_n: float
    power_max_w: float
    efficiency: float
    regen_fraction: float

    records_gear = False
    idle_speed_rad_s = 0.0
    idle_torque_nm = 0.0
    limit_per_phase = False  # the step-start traction limit holds over the whole step

    @classmethod
    def of(cls, vehicle):
        return cls(force_max_n=vehicle.force_max_n, power_max_w=vehicle.power_max_w,
                   efficiency=vehicle.efficiency, regen_fraction=vehicle.regen_fraction)

    def select_gear(self, gear, was_engaged, v_m_s, load, accelerating):
        return 0

    def max_traction_force_n(self, gear, v_m_s):
        """min(force cap, power cap / v) [N]."""
        if v_m_s > 0.0 and self.power_max_w < self.force_max_n * v_m_s:
            return self.power_max_w / v_m_s
        return self.force_max_n

    def phase_cost(self, demand, soc, boost):
        """Energy [J]: the traction work / efficiency; braking credits a share of the work."""
        work = demand.wheel_force_n * demand.distance_m
        if demand.pulling:
            return PhaseCost(fuel=work / self.efficiency)
        # work < 0 when braking; the credit is the energy the brake returns
        returned = -self.regen_fraction * work if demand.wheel_force_n < 0.0 else 0.0
        return PhaseCost(fuel=self.regen_fraction * work, recuperated_j=returned)


@dataclass(frozen=True)
class EffortCurveTraction(SimpleTraction):
    """The tractive-effort vehicle's traction (``fastrail.TractiveEffortVehicle``): the simple
    vehicle's energy and regeneration, the traction limit its effort curve F(v).

    The curve is the packed table (``pack_vehicle(...).effort_force_n``, the curve itself when its
    points lie on one uniform grid, see ``fastrail.kernels.pack.effort_table``), and the limit is
    written with the kernel's operations: min(the caps, F(v)) with the force cap the curve's maximum
    and no power cap, so that the twin's trajectories are bit-identical to the kernel's.
    """

    effort: UniformTable = None
    efficiency_map: "UniformTable2" = None

    @classmethod
    def of(cls, vehicle):
        packed = pack_vehicle(vehicle)
        return cls(force_max_n=float(max(f for _, f in vehicle.effort_curve)), power_max_w=math.inf,
                   efficiency=vehicle.efficiency, regen_fraction=vehicle.regen_fraction,
                   effort=UniformTable.from_packed(packed.effort_force_n, packed.drive.effort_inv_step_s_m),
                   efficiency_map=UniformTable2.from_packed(packed))

    def max_traction_force_n(self, gear, v_m_s):
        """The effort curve at ``v_m_s`` (within the force cap, its own maximum) [N]."""
        return min(super().max_traction_force_n(gear, v_m_s), self.effort(v_m_s))

    def phase_cost(self, demand, soc, boost):
        """As the simple vehicle's, the efficiency the map's at the phase's mean speed and wheel force
        (a constant efficiency is its one-value map)."""
        work = demand.wheel_force_n * demand.distance_m
        if demand.pulling:
            return PhaseCost(fuel=work / self.efficiency_at(demand))
        return super().phase_cost(demand, soc, boost)

    def efficiency_at(self, demand):
        """The map at the phase's mean speed and wheel force, or the constant where none is given."""
        if self.efficiency is not None:
            return self.efficiency
        return self.efficiency_map(demand.v_mean_m_s, demand.wheel_force_n)


@dataclass(frozen=True)
class DieselEffortCurveTraction(EffortCurveTraction):
    """The diesel tractive-effort vehicle (``fastrail.DieselTractiveEffortVehicle``): the effort curve and
    efficiency (map) of :class:`EffortCurveTraction`, the fuel of the diesel-electric vehicle's generator
    set (as :meth:`ElectricTraction.genset_phase`, the set's efficiency 1): the engine delivers wheel power /
    efficiency + auxiliaries pulling, the auxiliaries alone otherwise; the packed fuel table over engine
    power (``fastrail.kernels.pack.engine_fuel_tables``)."""

    aux_power_w: float = 0.0
    genset_fuel: UniformTable = None
    genset_speed: UniformTable = None
    generator_efficiency: float = 1.0

    @classmethod
    def of(cls, vehicle):
        packed = pack_vehicle(vehicle)
        base = EffortCurveTraction.of(vehicle)
        step = packed.drive.genset_inv_step_1_w
        return cls(**base.__dict__, aux_power_w=vehicle.aux_power_w,
                   genset_fuel=UniformTable.from_packed(packed.genset_fuel_kg_s, step),
                   genset_speed=UniformTable.from_packed(packed.genset_speed_rad_s, step))

    def engine_phase(self, engine_power_w, duration_s):
        """The fuel map's rate at the engine power; the map has no engine speeds (recorded as 0)."""
        point = EnginePoint(speed_rad_s=self.genset_speed(engine_power_w), torque_nm=0.0,
                            fuel_rate_kg_s=self.genset_fuel(engine_power_w), load=1.0)
        return PhaseCost(fuel=point.fuel_rate_kg_s * duration_s, engine=point, supply_j=engine_power_w * duration_s)

    def phase_cost(self, demand, soc, boost):
        if demand.pulling:
            eff = self.efficiency_at(demand)
            p_engine = demand.wheel_force_n * demand.v_mean_m_s / eff + self.aux_power_w
            return self.engine_phase(p_engine, demand.duration_s)
        return self.engine_phase(self.aux_power_w, demand.duration_s)


@dataclass(frozen=True)
class UniformTable2:
    """A map over (x, y) sampled on the uniform grids 0, dx, ... and 0, dy, ..., bilinear in between and
    held at the edges: the packed efficiency map of a tractive-effort vehicle
    (``fastrail.kernels.pack.efficiency_map_table``), written with the kernel's operations."""

    inv_dx: float
    inv_dy: float
    rows: tuple  # rows[i][j] at x = i dx, y = j dy

    @classmethod
    def from_packed(cls, packed):
        d = packed.drive
        n = int(d.effmap_n_efforts)
        flat = [float(x) for x in packed.efficiency_map]
        return cls(float(d.effmap_inv_step_s_m), float(d.effmap_inv_step_1_n),
                   tuple(tuple(flat[k:k + n]) for k in range(0, len(flat), n)))

    def __call__(self, x, y):
        nx, ny = len(self.rows) - 1, len(self.rows[0]) - 1
        u = min(max(x * self.inv_dx, 0.0), float(nx))
        i = min(int(u), nx - 1)
        w = min(max(y * self.inv_dy, 0.0), float(ny))
        j = min(int(w), ny - 1)
        r0, r1 = self.rows[i], self.rows[i + 1]
        lo = r0[j] + (w - j) * (r0[j + 1] - r0[j])
        hi = r1[j] + (w - j) * (r1[j + 1] - r1[j])
        return lo + (u - i) * (hi - lo)


@dataclass(frozen=True)
class ElectricTraction(SimpleTraction):
    """The simple vehicle's traction with an electric brake, auxiliaries and a supply
    (``fastrail.vehicles.electric``): the wire, a battery, or a diesel generator set.

    Traction draws the wheel work / efficiency plus the auxiliaries from the supply. Braking: the
    electric brake takes the braking force up to min(force cap, power cap / v) at the phase's highest
    speed and returns ``regen_fraction`` (the regeneration efficiency) of its work; the friction brake
    takes the rest. Wire: the cost is the net energy. Generator set: the cost is the fuel of the
    table fuel_rate(P_el) at the phase's mean electrical power (built by packing: least fuel over
    engine speed). Battery: the terminal power is the net power, except that charging stops at the
    battery's window (the friction brake then takes more); the cost is the chemical energy U_oc I.
    """

    regen_force_max_n: float = math.inf
    regen_power_max_w: float = math.inf
    aux_power_w: float = 0.0
    supply: str = "wire"  # "wire", "battery" or "genset"
    battery: object = None  # BatteryModel of a battery-electric vehicle
    genset_fuel: UniformTable = None  # fuel rate of the set [kg/s] over electrical power [W]
    genset_speed: UniformTable = None  # its engine speed [rad/s] over electrical power
    generator_efficiency: float = 1.0
    idle_speed_rad_s: float = 0.0

    @classmethod
    def of(cls, vehicle):
        from ..vehicles.electric import BatteryElectricVehicle, DieselElectricVehicle

        packed = pack_vehicle(vehicle)
        if isinstance(vehicle, DieselElectricVehicle):
            step = packed.drive.genset_inv_step_1_w
            return cls(force_max_n=vehicle.force_max_n, power_max_w=vehicle.wheel_power_max_w,
                       efficiency=vehicle.efficiency, regen_fraction=0.0, aux_power_w=vehicle.aux_power_w,
                       supply="genset", genset_fuel=UniformTable.from_packed(packed.genset_fuel_kg_s, step),
                       genset_speed=UniformTable.from_packed(packed.genset_speed_rad_s, step),
                       generator_efficiency=vehicle.generator_efficiency,
                       idle_speed_rad_s=vehicle.engine.idle_speed_rpm * RPM)
        battery = None
        ev = vehicle
        if isinstance(vehicle, BatteryElectricVehicle):
            battery = BatteryModel.of(vehicle.battery, packed)
            ev = vehicle.as_electric()
        return cls(force_max_n=ev.force_max_n, power_max_w=ev.power_max_w, efficiency=ev.efficiency,
                   regen_fraction=ev.regen_efficiency,
                   regen_force_max_n=math.inf if ev.regen_force_max_n is None else ev.regen_force_max_n,
                   regen_power_max_w=math.inf if ev.regen_power_max_w is None else ev.regen_power_max_w,
                   aux_power_w=ev.aux_power_w, supply="wire" if battery is None else "battery", battery=battery)

    @property
    def idle_torque_nm(self):
        return 0.0

    def electric_brake_force_n(self, demand):
        """The (negative) share of the wheel force the electric brake takes."""
        if demand.wheel_force_n >= 0.0:
            return demand.wheel_force_n  # not braking (a rolling rounding residue is passed on as it is)
        v_high = max(demand.v_phase_start_m_s, demand.v_phase_end_m_s)
        cap = self.regen_force_max_n
        if v_high > 0.0 and self.regen_power_max_w < cap * v_high:
            cap = self.regen_power_max_w / v_high
        return max(demand.wheel_force_n, -cap)

    def genset_phase(self, electric_power_w, duration_s):
        speed = self.genset_speed(electric_power_w)
        point = EnginePoint(speed_rad_s=speed, torque_nm=electric_power_w / self.generator_efficiency / speed,
                            fuel_rate_kg_s=self.genset_fuel(electric_power_w), load=1.0)
        return PhaseCost(fuel=point.fuel_rate_kg_s * duration_s, engine=point,
                         supply_j=electric_power_w * duration_s)

    def battery_phase(self, battery_power_w, soc, duration_s, recuperated_w, brake_work_j):
        ocv = self.battery.open_circuit_voltage(soc)
        current = self.battery.current_a(battery_power_w, ocv)
        flows = ElectricFlows(mg_power_w=0.0, mg_electric_power_w=0.0, dc_power_w=0.0,
                              battery_power_w=battery_power_w, battery_current_a=current, ocv_v=ocv,
                              mg_turning=False, limited=False)
        return PhaseCost(fuel=ocv * current * duration_s, electric=flows, recuperated_j=recuperated_w * duration_s,
                         supply_j=battery_power_w * duration_s, electric_brake_work_j=brake_work_j)

    def phase_cost(self, demand, soc, boost):
        tau = demand.duration_s
        if demand.pulling:
            p_supply = demand.wheel_force_n * demand.v_mean_m_s / self.efficiency + self.aux_power_w
            if self.supply == "genset":
                return self.genset_phase(p_supply, tau)
            if self.supply == "battery":
                return self.battery_phase(p_supply, soc, tau, 0.0, 0.0)
            energy = demand.wheel_force_n * demand.distance_m / self.efficiency + self.aux_power_w * tau
            return PhaseCost(fuel=energy, supply_j=energy)
        f_e = self.electric_brake_force_n(demand)
        brake_work = -f_e * demand.distance_m if f_e < 0.0 else 0.0
        if self.supply == "genset":
            return self.genset_phase(self.aux_power_w, tau)
        if self.supply == "battery":
            p_back = -self.regen_fraction * f_e * demand.v_mean_m_s
            p_batt = self.aux_power_w - p_back
            if tau > 0.0:
                ocv = self.battery.open_circuit_voltage(soc)
                most_charging = self.battery.terminal_power_range_w(soc, ocv, tau)[0]
                if p_batt < most_charging:
                    # the battery takes no more: the friction brake takes the rest
                    accepted = self.aux_power_w - most_charging
                    brake_work *= accepted / p_back
                    p_back, p_batt = accepted, most_charging
            return self.battery_phase(p_batt, soc, tau, p_back if f_e < 0.0 else 0.0, brake_work)
        returned = -self.regen_fraction * f_e * demand.distance_m
        return PhaseCost(fuel=self.aux_power_w * tau - returned, supply_j=self.aux_power_w * tau - returned,
                         recuperated_j=returned if f_e < 0.0 else 0.0, electric_brake_work_j=brake_work)


# ---------------------------------------------------------------------------------------------
# the parallel hybrid's electric path (paper Sec. III), per propulsion unit


@dataclass(frozen=True)
class Clutch:
    """A clutch between the drive shaft and a machine, with a constant efficiency."""

    efficiency: float

    def shaft_side_w(self, machine_power_w):
        """Power the shaft receives for ``machine_power_w`` at the machine (> 0 driving the shaft)."""
        if machine_power_w > 0.0:
            return machine_power_w * self.efficiency
        return machine_power_w / self.efficiency

    def machine_side_w(self, shaft_power_w):
        """The machine's power that makes the shaft receive ``shaft_power_w`` (inverse of the above)."""
        if shaft_power_w > 0.0:
            return shaft_power_w / self.efficiency
        return shaft_power_w * self.efficiency


@dataclass(frozen=True)
class MotorGeneratorModel:
    """The M/G with its current converter: limits, static loss map, converter efficiency.

    P_el = P_mech + copper T^2 + iron w + constant, motoring (P_mech > 0) and generating alike.
    """

    torque_max_nm: float
    power_max_w: float
    speed_max_rad_s: float
    loss_copper_w_per_nm2: float
    loss_iron_w_s: float
    loss_constant_w: float
    converter_efficiency: float

    @classmethod
    def of(cls, mg):
        return cls(torque_max_nm=mg.torque_max_nm, power_max_w=mg.power_max_w,
                   speed_max_rad_s=mg.speed_max_rpm * RPM, loss_copper_w_per_nm2=mg.loss_copper_w_per_nm2,
                   loss_iron_w_s=mg.loss_iron_w_s, loss_constant_w=mg.loss_constant_w,
                   converter_efficiency=mg.converter_efficiency)

    def power_limit_w(self, speed_rad_s):
        """Largest |P_mech| at this speed: the torque limit up to the base speed, then the power
        limit; nothing above the maximum speed."""
        if speed_rad_s > self.speed_max_rad_s:
            return 0.0
        return min(self.torque_max_nm * speed_rad_s, self.power_max_w)

    def losses_w(self, mech_power_w, speed_rad_s):
        torque = mech_power_w / speed_rad_s
        return self.loss_copper_w_per_nm2 * torque * torque + self.loss_iron_w_s * speed_rad_s + self.loss_constant_w

    def electric_power_w(self, mech_power_w, speed_rad_s):
        return mech_power_w + self.losses_w(mech_power_w, speed_rad_s)

    def mech_power_for_electric_w(self, electric_power_w, speed_rad_s):
        """Inverse of :meth:`electric_power_w` at this speed: the root of
        k_cu / w^2 P^2 + P + (iron + constant - P_el) = 0 nearest to P_el. If there is none, the
        electrical power is more than the machine can generate: its most, at dP_el/dP = 0."""
        a = self.loss_copper_w_per_nm2 / (speed_rad_s * speed_rad_s)
        c = self.loss_iron_w_s * speed_rad_s + self.loss_constant_w - electric_power_w
        disc = 1.0 - 4.0 * a * c
        if disc <= 0.0:
            return -0.5 / a
        return -2.0 * c / (1.0 + math.sqrt(disc))  # (-1 + sqrt(disc)) / 2a without cancellation

    def dc_power_w(self, electric_power_w):
        """Converter DC-side power for M/G terminal power (> 0 motoring)."""
        if electric_power_w > 0.0:
            return electric_power_w / self.converter_efficiency
        return electric_power_w * self.converter_efficiency

    def electric_for_dc_w(self, dc_power_w):
        if dc_power_w > 0.0:
            return dc_power_w * self.converter_efficiency
        return dc_power_w / self.converter_efficiency


@dataclass(frozen=True)
class BatteryModel:
    """Open-circuit voltage U_oc(SOC) in series with a resistance R, within power, current and SOC
    limits. Terminal power P = U_oc I - R I^2 (discharging > 0); SOC falls by I dt / capacity."""

    capacity_as: float
    resistance_ohm: float
    soc_min: float
    soc_max: float
    power_charge_max_w: float
    power_discharge_max_w: float
    current_charge_max_a: float
    current_discharge_max_a: float
    open_circuit_voltage: UniformTable  # over SOC [V]

    @classmethod
    def of(cls, battery, packed):
        return cls(capacity_as=battery.capacity_as, resistance_ohm=battery.resistance_ohm,
                   soc_min=battery.soc_min, soc_max=battery.soc_max,
                   power_charge_max_w=battery.power_charge_max_w,
                   power_discharge_max_w=battery.power_discharge_max_w,
                   current_charge_max_a=battery.current_charge_max_a,
                   current_discharge_max_a=battery.current_discharge_max_a,
                   open_circuit_voltage=UniformTable.from_packed(packed.ocv_v, packed.battery.ocv_inv_step))

    def terminal_power_w(self, current_a, ocv_v):
        return ocv_v * current_a - self.resistance_ohm * current_a * current_a

    def current_a(self, terminal_power_w, ocv_v):
        """The current giving this terminal power: the smaller root of R I^2 - U_oc I + P = 0
        (at most U_oc / 2R, the battery's largest power)."""
        disc = max(ocv_v * ocv_v - 4.0 * self.resistance_ohm * terminal_power_w, 0.0)
        return 2.0 * terminal_power_w / (ocv_v + math.sqrt(disc))

    def terminal_power_range_w(self, soc, ocv_v, duration_s):
        """(most charging, most discharging) terminal power for a phase of ``duration_s``: the
        power and current limits, and no current that would carry the SOC out of its window."""
        discharge_a = min(self.current_discharge_max_a, max(soc - self.soc_min, 0.0) * self.capacity_as / duration_s)
        charge_a = min(self.current_charge_max_a, max(self.soc_max - soc, 0.0) * self.capacity_as / duration_s)
        return (max(-self.power_charge_max_w, self.terminal_power_w(-charge_a, ocv_v)),
                min(self.power_discharge_max_w, self.terminal_power_w(discharge_a, ocv_v)))

    def soc_after(self, soc, current_a, duration_s):
        return soc - current_a * duration_s / self.capacity_as


@dataclass(frozen=True)
class ParallelHybrid(DieselPowertrain):
    """The diesel powertrain with an M/G on the drive shaft (clutch C2) and a battery per unit.

    The engine drives the shaft through C1 and carries the mechanical auxiliaries (1 - p_el of
    P_aux,c, eq. 8); the battery feeds the electrical ones. The traction limit and the shift load
    are the engine's alone, so the trajectory does not depend on x or the SOC. Per phase:

    * pulling: the M/G takes the share x of the shaft power (eq. 9); charging (x < 0) only what
      the engine can spare at this speed. The engine delivers the rest; it idles with C1 open when
      the M/G carries all (mode 2).
    * braking, in the gear the gearbox's part-load schedule holds, locked and within the M/G's
      speed: the M/G takes the braking power at the gearbox input (at most the input torque limit);
      the friction brake the rest (mode 6).
    * otherwise (coasting, standing, braking in the converter): the shaft is decoupled, the engine
      idles (mode 5).

    The battery's power, current and SOC window over the phase cap the M/G in every phase; where
    the battery cannot feed the auxiliaries (SOC floor) the M/G generates for them, driven by the
    engine (mode 5), or the shaft (otherwise).

    A limit of the model (the kernel's too): the traction limit reserves only the mechanical
    auxiliaries, so at the SOC floor in full-load traction the engine carries the electrical ones
    beyond its full-load curve (by up to ~7 % of the torque for the built-in vehicle).
    """

    mg: MotorGeneratorModel
    battery: BatteryModel
    clutch_mg: Clutch  # C2
    aux_electric_w: float  # p_el P_aux,c, from the battery
    strategy: str = "constant"  # energy management in traction: "constant" (eq. 9) or "ecms"
    ecms_s0_kg_j: float = 0.0  # ECMS equivalence factor at x = 0: the engine's marginal fuel per shaft J

    @classmethod
    def of(cls, vehicle):
        diesel, mg = vehicle.as_diesel(), vehicle.motor_generator
        packed = pack_vehicle(vehicle)
        aux_electric_w = vehicle.aux_electric_share * diesel.engine.aux_const_w
        engine_side = cls.fields_of(diesel, packed, diesel.engine.aux_const_w - aux_electric_w,
                                    mg.clutch_engine_efficiency)
        engine = diesel.engine
        marginal_fuel = 1.0 / (engine.indicated_efficiency * engine.fuel_lhv_j_kg
                               * mg.clutch_engine_efficiency * (1.0 - engine.aux_cooling_share))
        return cls(**engine_side, mg=MotorGeneratorModel.of(mg), battery=BatteryModel.of(vehicle.battery, packed),
                   clutch_mg=Clutch(mg.clutch_mg_efficiency), aux_electric_w=aux_electric_w,
                   strategy=vehicle.strategy, ecms_s0_kg_j=marginal_fuel)

    # --- ECMS: the M/G power minimising fuel rate + s U_oc I in a traction phase (per unit)
    def ecms_equivalence_kg_j(self, boost):
        """s = s0 8^(-x): x in [-1, 1] maps monotonically onto [s0 / 8, 8 s0]; a larger x makes
        the battery cheaper, so the SOC ends lower (the contract of the SOC balance on x); x in (1, 2]
        drives as x = 1 (and recuperates less)."""
        return self.ecms_s0_kg_j * 8.0 ** (-min(boost, 1.0))

    def ecms_cost_rate(self, mg_power_w, speed_rad_s, shaft_power_w, ocv_v, s_kg_j):
        """Fuel rate of one engine running for what the M/G leaves + s x chemical power [kg/s]."""
        engine_shaft_w = shaft_power_w - self.clutch_mg.shaft_side_w(mg_power_w)
        fuel = self.engine_fuel_rate_kg_s(speed_rad_s, self.engine_power_w(engine_shaft_w))
        battery_w = self.dc_link(mg_power_w, speed_rad_s, mg_power_w != 0.0)[2]  # at zero C2 is open
        return fuel + s_kg_j * ocv_v * self.battery.current_a(battery_w, ocv_v)

    def ecms_marginal_point_w(self, speed_rad_s, dc_factor, fuel_price_kg_j, ocv_v, s_kg_j):
        """The M/G power where the marginal battery cost equals the fuel price, on a piece where the
        battery power is dc_factor (P + a P^2 + c) + P_aux,el (a = k_cu / w^2, c = iron + constant).

        d(s U_oc I)/dP = s U_oc dc_factor (1 + 2 a P) / sqrt(U_oc^2 - 4 R P_batt) = price; squared, a
        quadratic a P^2 + P + C = 0, whose root with 1 + 2 a P >= 0 is taken.
        """
        a = self.mg.loss_copper_w_per_nm2 / (speed_rad_s * speed_rad_s)
        c = self.mg.loss_iron_w_s * speed_rad_s + self.mg.loss_constant_w
        r = self.battery.resistance_ohm
        k = s_kg_j * ocv_v * dc_factor
        m = a * k * k + fuel_price_kg_j ** 2 * r * dc_factor
        d0 = ocv_v * ocv_v - 4.0 * r * (dc_factor * c + self.aux_electric_w)
        cc = (k * k - fuel_price_kg_j ** 2 * d0) / (4.0 * m)
        return -2.0 * cc / (1.0 + math.sqrt(max(0.0, 1.0 - 4.0 * a * cc)))

    def ecms_choice(self, speed_rad_s, shaft_power_w, soc, duration_s, s_kg_j):
        """(shaft power the M/G delivers with the engine running, share of the phase run pure electric).

        Feasible M/G powers: its power limit, the battery's range over the phase, at most the whole
        shaft power, charging at most what the engine can spare (the battery's range wins where both
        cannot hold). The cost is convex on three pieces (kinks where C2 and the converter change
        direction); the best of their clipped marginal points, and pure electric -- for the share
        of the phase a linear ramp over a tie band of ECMS_TIE_BAND idle flows gives.
        """
        ocv = self.battery.open_circuit_voltage(soc)
        most_charging, most_discharging = self.battery.terminal_power_range_w(soc, ocv, duration_s)
        limit = self.mg.power_limit_w(speed_rad_s)
        pure_electric = self.clutch_mg.machine_side_w(shaft_power_w)
        spare = self.spare_shaft_power_w(speed_rad_s, shaft_power_w)
        hi = min(pure_electric, self.mg_power_for_battery_w(most_discharging, speed_rad_s))
        lo = max(self.clutch_mg.machine_side_w(min(0.0, -spare)),
                 self.mg_power_for_battery_w(most_charging, speed_rad_s))
        lo, hi = clamp(min(lo, hi), -limit, limit), clamp(hi, -limit, limit)
        zero_electric = self.mg.mech_power_for_electric_w(0.0, speed_rad_s)
        eta = self.mg.converter_efficiency
        price = 1.0 / (self.indicated_efficiency * self.fuel_lhv_j_kg * self.clutch_efficiency
                       * (1.0 - self.aux_cooling_share))  # fuel per J of engine shaft power
        c2 = self.clutch_mg.efficiency
        pieces = (  # (DC factor, fuel price per W of M/G power, piece)
            (eta, price / c2, (-math.inf, zero_electric)),  # generating into the DC link
            (1.0 / eta, price / c2, (zero_electric, 0.0)),  # generating less than the M/G's losses
            (1.0 / eta, price * c2, (0.0, math.inf)),  # motoring
        )
        idle_rate = self.engine_fuel_rate_kg_s(self.idle_speed_rad_s, self.idle_shaft_power_w)
        best, best_cost = None, math.inf
        for dc_factor, fuel_price, (start, end) in reversed(pieces):  # motoring (or none) first
            p = clamp(clamp(self.ecms_marginal_point_w(speed_rad_s, dc_factor, fuel_price, ocv, s_kg_j), start, end),
                      lo, hi)
            cost = self.ecms_cost_rate(p, speed_rad_s, shaft_power_w, ocv, s_kg_j)
            # a piece wins only by more than rounding: practically equal costs are decided alike always
            if best is None or cost < best_cost - ECMS_TIE_EPS * idle_rate:
                best, best_cost = p, cost
        delivered = self.clutch_mg.shaft_side_w(best)
        if hi < pure_electric:
            return delivered, 0.0
        battery_w = self.dc_link(pure_electric, speed_rad_s, True)[2]
        pure_cost = idle_rate + s_kg_j * ocv * self.battery.current_a(battery_w, ocv)
        return delivered, clamp(0.5 + (best_cost - pure_cost) / (ECMS_TIE_BAND * idle_rate), 0.0, 1.0)

    def time_shared_with_pure_electric(self, cost, speed_rad_s, shaft_power_w, share, duration_s):
        """ECMS at its pure-electric tie: the phase runs pure electric (C1 open, engine idling) for
        ``share`` of it; fuel and electric flows are the means, the mode and engine point the larger
        share's."""
        pure = self.clutch_mg.machine_side_w(shaft_power_w)
        electric, dc, battery = self.dc_link(pure, speed_rad_s, True)
        f = cost.electric
        mixed = ElectricFlows(
            mg_power_w=f.mg_power_w + share * (pure - f.mg_power_w),
            mg_electric_power_w=f.mg_electric_power_w + share * (electric - f.mg_electric_power_w),
            dc_power_w=f.dc_power_w + share * (dc - f.dc_power_w),
            battery_power_w=f.battery_power_w + share * (battery - f.battery_power_w),
            battery_current_a=f.battery_current_a + share * (self.battery.current_a(battery, f.ocv_v)
                                                             - f.battery_current_a),
            ocv_v=f.ocv_v, mg_turning=True, limited=f.limited)
        fuel_rate = cost.fuel / duration_s
        fuel_rate += share * (self.idle_fuel_rate_kg_s - fuel_rate)
        engine, mode = cost.engine, cost.mode
        if share >= 0.5:
            engine = self.engine_running(self.idle_speed_rad_s, 0.0, engine.load)
            mode = MODE_ELECTRIC
        return PhaseCost(fuel=fuel_rate * duration_s, engine=engine, electric=mixed, mode=mode)

    # --- the electric path of a phase
    def dc_link(self, mg_power_w, speed_rad_s, turning):
        """(M/G terminal power, DC-side power, battery power) for the M/G at ``mg_power_w``."""
        electric = self.mg.electric_power_w(mg_power_w, speed_rad_s) if turning else 0.0
        dc = self.mg.dc_power_w(electric)
        return electric, dc, dc + self.aux_electric_w

    def mg_power_for_battery_w(self, battery_power_w, speed_rad_s):
        dc = battery_power_w - self.aux_electric_w
        return self.mg.mech_power_for_electric_w(self.mg.electric_for_dc_w(dc), speed_rad_s)

    def electric_phase(self, mg_request_w, speed_rad_s, coupled, soc, duration_s):
        """The electric path over a phase in which the M/G turns at ``speed_rad_s``.

        ``coupled``: on the drive shaft, asked for ``mg_request_w`` (within its torque and power
        limit). Otherwise it stands by and the battery feeds the auxiliaries alone -- unless the
        battery cannot: then the M/G generates for them. Last, the battery's range over the phase
        caps the M/G (the rest of the power goes to the engine or the friction brake).
        """
        ocv = self.battery.open_circuit_voltage(soc)
        most_charging, most_discharging = self.battery.terminal_power_range_w(soc, ocv, duration_s)
        limit = self.mg.power_limit_w(speed_rad_s)
        mg_power = clamp(mg_request_w, -limit, limit) if coupled else 0.0
        turning = coupled and mg_power != 0.0  # C2 closes only for a non-zero power: no idle no-load loss
        electric, dc, battery = self.dc_link(mg_power, speed_rad_s, turning)
        if not most_charging <= battery <= most_discharging:
            if battery > most_discharging:
                turning = True  # the SOC floor: the M/G must generate for the auxiliaries
            if turning:
                allowed = clamp(battery, most_charging, most_discharging)
                mg_power = clamp(self.mg_power_for_battery_w(allowed, speed_rad_s), -limit, limit)
                electric, dc, battery = self.dc_link(mg_power, speed_rad_s, True)
        return ElectricFlows(mg_power_w=mg_power, mg_electric_power_w=electric, dc_power_w=dc,
                             battery_power_w=battery, battery_current_a=self.battery.current_a(battery, ocv),
                             ocv_v=ocv, mg_turning=turning, limited=coupled and mg_power != mg_request_w)

    def share_on_the_shaft(self, shaft_request_w, speed_rad_s, soc, duration_s):
        """The M/G asked to deliver ``shaft_request_w`` to the drive shaft (< 0: take it) through C2:
        (flows, what it delivers to the shaft) -- the request itself unless a limit cut it."""
        flows = self.electric_phase(self.clutch_mg.machine_side_w(shaft_request_w), speed_rad_s, True, soc, duration_s)
        delivered = self.clutch_mg.shaft_side_w(flows.mg_power_w) if flows.limited else shaft_request_w
        return flows, delivered

    # --- the phases
    def phase_cost(self, demand, soc, boost):
        """Fuel [kg] and electric flows of a phase at state of charge ``soc`` with boosting factor
        ``boost`` (x of eq. 9)."""
        if demand.pulling:
            return self.traction_phase(demand, soc, boost)
        if demand.wheel_force_n < 0.0 and demand.v_step_start_m_s > 0.0:
            gear = self.recuperation_gear(demand, boost)
            if gear is not None:
                return self.recuperation_phase(demand, gear, soc, boost)
        return self.decoupled_phase(demand, soc)

    def traction_phase(self, demand, soc, boost):
        """Modes 1-4: the engine and the M/G share the drive shaft power."""
        tau = demand.duration_s
        speed, shaft_power = self.drive_shaft_point(demand.gear, demand.converter, demand.v_mean_m_s,
                                                    demand.wheel_force_n)
        pure_share = 0.0
        if self.strategy == "ecms":
            mg_request, pure_share = self.ecms_choice(speed, shaft_power, soc, tau, self.ecms_equivalence_kg_j(boost))
        else:
            mg_request = min(boost, 1.0) * shaft_power  # eq. (9); x in (1, 2] drives as x = 1
        if mg_request < 0.0:  # charging: at most what the engine can spare on top of the traction
            mg_request = -min(-mg_request, max(self.spare_shaft_power_w(speed, shaft_power), 0.0))
        flows, mg_delivered = self.share_on_the_shaft(mg_request, speed, soc, tau)
        engine_shaft_power = shaft_power - mg_delivered
        if flows.mg_power_w < 0.0 and self.spare_shaft_power_w(speed, engine_shaft_power) < 0.0:
            # the battery window made the M/G charge (SOC floor) beyond what the engine can spare on top
            # of the traction: ask for what it spares only (zero: C2 opens, the battery feeds the
            # auxiliaries within its window if it can)
            flows, mg_delivered = self.share_on_the_shaft(-max(self.spare_shaft_power_w(speed, shaft_power), 0.0),
                                                          speed, soc, tau)
            engine_shaft_power = shaft_power - self.clutch_mg.shaft_side_w(flows.mg_power_w)
        if flows.mg_power_w == 0.0:
            mode = MODE_ENGINE
        elif engine_shaft_power <= 0.0:
            mode = MODE_ELECTRIC
        else:
            mode = MODE_BOOST if flows.mg_power_w > 0.0 else MODE_CHARGE
        # the shifts follow the load as if the engine gave all of it: gears stay free of x
        load = self.engine_load(speed, shaft_power)
        if engine_shaft_power > 0.0:
            point = self.engine_running(speed, engine_shaft_power, load)
        else:  # C1 open: the engine idles for the mechanical auxiliaries
            point = self.engine_running(self.idle_speed_rad_s, 0.0, load)
        cost = PhaseCost(fuel=point.fuel_rate_kg_s * tau, engine=point, electric=flows, mode=mode)
        if pure_share > 0.0:
            return self.time_shared_with_pure_electric(cost, speed, shaft_power, pure_share, tau)
        return cost

    def recuperation_braking_power_w(self, demand, gear, boost):
        """Braking power one unit's gear ``gear`` passes to the gearbox input at the phase's mean
        speed: after axle gear and gears, within the input torque limit; x in (1, 2] passes the
        share 2 - x of it (the SOC balance on a long descent)."""
        wheel_power = -demand.wheel_force_n / self.n_units * demand.v_mean_m_s
        speed = self.turbine_speed_rad_s(gear, demand.v_mean_m_s)
        power = min(wheel_power * self.gears[gear].efficiency, self.input_torque_max_nm * speed)
        return power * max(2.0 - boost, 0.0) if boost > 1.0 else power

    def recuperation_gear(self, demand, boost=0.0):
        """The gear that recuperates the most (a controller choosing the gear while braking): the
        largest generated M/G terminal power within the gearbox input torque limit and the M/G's
        torque, power and speed limits, at the phase's mean speed; among the gears locked and within
        the M/G's speed at the step-start speed; the lowest on a tie. None if no gear generates."""
        best, best_gear = 0.0, None
        for gear in range(len(self.gears)):
            start_speed = self.turbine_speed_rad_s(gear, demand.v_step_start_m_s)
            speed = self.turbine_speed_rad_s(gear, demand.v_mean_m_s)
            if self.in_converter(gear, start_speed) or start_speed > self.mg.speed_max_rad_s or speed <= 0.0:
                continue
            generated = min(self.clutch_mg.machine_side_w(-self.recuperation_braking_power_w(demand, gear, boost)),
                            0.0)
            generated = max(generated, -self.mg.power_limit_w(speed))
            electric = self.mg.electric_power_w(generated, speed)
            if electric < best:
                best, best_gear = electric, gear
        return best_gear

    def recuperation_phase(self, demand, gear, soc, boost=0.0):
        """Mode 6: the M/G takes the braking power at the gearbox input
        (:meth:`recuperation_braking_power_w`); the friction brake takes the rest. The M/G never takes
        more than the brake gives: where it must generate more for the auxiliaries (SOC floor), the
        engine closes C1 and supplies the difference."""
        tau = demand.duration_s
        speed = self.turbine_speed_rad_s(gear, demand.v_mean_m_s)  # at the phase's mean speed, like traction
        braking_power = self.recuperation_braking_power_w(demand, gear, boost)
        flows, mg_delivered = self.share_on_the_shaft(-braking_power, speed, soc, tau)
        engine_shaft_power = -braking_power - mg_delivered
        if engine_shaft_power > 0.0:
            fuel_rate = self.engine_running(speed, engine_shaft_power, load=0.0).fuel_rate_kg_s
        else:
            fuel_rate = self.idle_fuel_rate_kg_s
        recuperated = -self.n_units * flows.dc_power_w * tau if flows.dc_power_w < 0.0 else 0.0
        return PhaseCost(fuel=fuel_rate * tau, electric=flows, mode=MODE_RECUPERATE, recuperated_j=recuperated)

    def decoupled_phase(self, demand, soc):
        """Mode 5: both clutches open, the engine idles; at the SOC floor the engine drives the
        M/G (through C1 and C2) to feed the electrical auxiliaries."""
        tau = demand.duration_s
        flows = self.electric_phase(0.0, self.idle_speed_rad_s, False, soc, tau)
        if flows.mg_turning:
            driving = -self.clutch_mg.shaft_side_w(flows.mg_power_w)
            fuel_rate = self.engine_running(self.idle_speed_rad_s, driving, load=0.0).fuel_rate_kg_s
        else:
            fuel_rate = self.idle_fuel_rate_kg_s
        return PhaseCost(fuel=fuel_rate * tau, electric=flows, mode=MODE_COAST)


@dataclass(frozen=True)
class Train:
    """Vehicle body (mass, resistance, planner limits) and its powertrain.

    ``acceleration_m_s2`` multiplies by 1 / m_eff as the kernel does, not divides by m_eff. That
    keeps positions bit-identical to the kernel's, which the last braking step needs. There the
    planner's deceleration v^2 / (2 dx) takes dx = length - s from two nearly equal positions,
    and one ulp of s can change that step's numbers by more than 1e-9.
    """

    mass_kg: float
    effective_mass_kg: float  # mass including the rotating masses, k1 * m
    accel_max_m_s2: float  # comfort limit on |a| in traction
    brake_decel_m_s2: float
    speed_max_m_s: float
    davis_a_n: float  # resistance A cos(atan(grade)) + B v + C v^2
    davis_b_n_s_m: float
    davis_c_n_s2_m2: float
    powertrain: object

    @property
    def inverse_effective_mass_per_kg(self):
        return 1.0 / self.effective_mass_kg

    @property
    def is_hybrid(self):
        return isinstance(self.powertrain, ParallelHybrid)

    @property
    def is_electric(self):
        """Electric traction (``fastrail.vehicles.electric``): its record holds the supply and the electric brake."""
        return isinstance(self.powertrain, ElectricTraction)

    @property
    def has_battery(self):
        return self.is_hybrid or (self.is_electric and self.powertrain.supply == "battery")

    def acceleration_m_s2(self, net_force_n):
        """Newton's second law with the rotating masses: a = F / (k1 m)."""
        return net_force_n * self.inverse_effective_mass_per_kg

    def resistance_n(self, v_m_s, cos_grade):
        return self.davis_a_n * cos_grade + self.davis_b_n_s_m * v_m_s + self.davis_c_n_s2_m2 * v_m_s * v_m_s


@lru_cache(maxsize=64)
def train_model(vehicle):
    """The :class:`Train` of a vehicle dataclass (cached: vehicles are frozen and hashable).

    A hybrid with its M/G switched off is its diesel with the hybrid's mass.
    """
    if isinstance(vehicle, HybridVehicle):
        if not vehicle.mg_enabled:
            return train_model(vehicle.as_diesel())
        body = train_model(vehicle.as_diesel())
        return Train(**{**body.__dict__, "powertrain": ParallelHybrid.of(vehicle)})
    common = dict(mass_kg=vehicle.mass_kg, effective_mass_kg=vehicle.rot_factor * vehicle.mass_kg,
                  accel_max_m_s2=vehicle.accel_max_m_s2, brake_decel_m_s2=vehicle.brake_decel_m_s2,
                  speed_max_m_s=vehicle.speed_max_m_s)
    if isinstance(vehicle, HydroMechanicVehicle):
        # rolling resistance of eqs. (4)-(6) on the total mass; air drag 1/2 rho c_w A v^2
        return Train(**common, davis_a_n=vehicle.rolling_coefficient * vehicle.mass_kg * GRAVITY_M_S2,
                     davis_b_n_s_m=0.0,
                     davis_c_n_s2_m2=0.5 * vehicle.air_density_kg_m3 * vehicle.drag_coefficient
                     * vehicle.frontal_area_m2,
                     powertrain=DieselPowertrain.of(vehicle))
    if isinstance(vehicle, SimpleVehicle):
        return Train(**common, davis_a_n=vehicle.davis_a_n, davis_b_n_s_m=vehicle.davis_b_n_s_m,
                     davis_c_n_s2_m2=vehicle.davis_c_n_s2_m2, powertrain=SimpleTraction.of(vehicle))
    if isinstance(vehicle, TractiveEffortVehicle):
        traction = DieselEffortCurveTraction if isinstance(vehicle, DieselTractiveEffortVehicle) else EffortCurveTraction
        return Train(**common, davis_a_n=vehicle.davis_a_n, davis_b_n_s_m=vehicle.davis_b_n_s_m,
                     davis_c_n_s2_m2=vehicle.davis_c_n_s2_m2, powertrain=traction.of(vehicle))

    if vehicle.is_electric:
        # the planner's braking deceleration (lowered without a friction brake), Davis resistance
        common["brake_decel_m_s2"] = vehicle.planner_brake_decel_m_s2
        body = vehicle.traction if hasattr(vehicle, "traction") else vehicle
        return Train(**common, davis_a_n=body.davis_a_n, davis_b_n_s_m=body.davis_b_n_s_m,
                     davis_c_n_s2_m2=body.davis_c_n_s2_m2, powertrain=ElectricTraction.of(vehicle))
    raise FastrailError(f"vehicle must be a fastrail vehicle, got {type(vehicle).__name__}")


def cos_of_grade(grade):
    """cos(atan(grade)): the share of the weight that presses on the rails."""
    return 1.0 / math.sqrt(1.0 + grade * grade)


def gradient_force_n(mass_kg, grade, cos_grade):
    """Weight component along the track, m g sin(atan(grade)): positive uphill, against motion."""
    return mass_kg * GRAVITY_M_S2 * grade * cos_grade


# ---------------------------------------------------------------------------------------------
# kinematics of a phase of constant acceleration


def distance_m(v_m_s, a_m_s2, tau_s):
    return v_m_s * tau_s + 0.5 * a_m_s2 * tau_s * tau_s


def time_to_distance_s(v_m_s, a_m_s2, d_m):
    """Smallest tau >= 0 with v tau + a tau^2 / 2 = d (d > 0), or inf if never reached.

    Uses the root 2 d / (v + sqrt(v^2 + 2 a d)), which does not cancel and holds for a = 0.
    """
    disc = v_m_s * v_m_s + 2.0 * a_m_s2 * d_m
    if disc < 0.0:
        return math.inf
    den = v_m_s + math.sqrt(disc)
    if den <= 0.0:
        return math.inf
    return 2.0 * d_m / den


def braking_curve_crossing_s(s_m, v_m_s, a_m_s2, b_m_s2, target_x_m, target_v_m_s, tau_max_s):
    """When a phase from (s, v) at acceleration a meets the braking curve of a target, or inf.

    The curve is v^2 = v_t^2 + 2 b (x_t - s). On it at time t: (v + a t)^2 = v_t^2 + 2 b (x_t
    - s - v t - a t^2 / 2), i.e. gap0 = (a + b) (a t^2 + 2 v t) with gap0 = 2 b (x_t - s) + v_t^2
    - v^2. Only crossings before ``tau_max_s`` and at or before the target position count.
    """
    gap0 = 2.0 * b_m_s2 * (target_x_m - s_m) + target_v_m_s * target_v_m_s - v_m_s * v_m_s
    if gap0 <= 0.0:
        # on or above the curve already: brake now if faster than the target speed
        return 0.0 if v_m_s > target_v_m_s else math.inf
    if a_m_s2 + b_m_s2 <= 0.0:
        return math.inf  # slowing faster than the curve: the gap never closes
    # Shortcut: if the gap is still open at tau_max, there is no crossing and no square root
    # is needed. While decelerating, the closed part (a + b)(a t^2 + 2 v t) peaks where the speed
    # reaches zero, so the test is made there when that comes first.
    t_check = tau_max_s if a_m_s2 >= 0.0 else min(tau_max_s, -v_m_s / a_m_s2)
    if gap0 > (a_m_s2 + b_m_s2) * (a_m_s2 * t_check * t_check + 2.0 * v_m_s * t_check):
        return math.inf
    c1 = gap0 / (a_m_s2 + b_m_s2)
    disc = v_m_s * v_m_s + a_m_s2 * c1
    if disc < 0.0:
        return math.inf
    den = v_m_s + math.sqrt(disc)
    if den <= 0.0:
        return math.inf
    tau = c1 / den
    if s_m + distance_m(v_m_s, a_m_s2, tau) > target_x_m + EPS_X:
        return math.inf
    return tau


# ---------------------------------------------------------------------------------------------
# the line ahead


class LineAhead:
    """Speed limits, gradients and braking targets of a section with pointers that only advance.

    Braking targets are the points where the limit drops (target speed = the lower limit), then
    the stop (speed 0) at the section's end.
    """

    def __init__(self, section):
        self.limit_x = [float(x) for x in section.limit_x_m]
        self.limit_v = [float(x) for x in section.limit_v_m_s]
        self.grade_x = [float(x) for x in section.grade_x_m]
        self.grade = [float(x) for x in section.grade]
        self.target_x = [float(x) for x in section.target_x_m]
        self.target_v = [float(x) for x in section.target_v_m_s]
        self.i_limit = 0
        self.i_grade = 0
        self.i_target = 0

    @property
    def stop_index(self):
        return len(self.target_x) - 1

    def grade_changed(self, s_m):
        """Move to the gradient piece at ``s_m``; True if it changed."""
        changed = False
        while self.i_grade + 1 < len(self.grade_x) and self.grade_x[self.i_grade + 1] <= s_m + EPS_X:
            self.i_grade += 1
            changed = True
        return changed

    @property
    def current_grade(self):
        return self.grade[self.i_grade]

    def limit_m_s(self, s_m):
        while self.i_limit + 1 < len(self.limit_x) and self.limit_x[self.i_limit + 1] <= s_m + EPS_X:
            self.i_limit += 1
        return self.limit_v[self.i_limit]

    def pass_targets(self, s_m):
        """Drop the targets behind ``s_m``; the stop is never dropped."""
        while self.i_target < self.stop_index and self.target_x[self.i_target] <= s_m + EPS_X:
            self.i_target += 1

    def next_piece_start(self, end_m):
        """Where the next gradient or speed-limit piece starts (``end_m`` if none does)."""
        x_next = end_m
        if self.i_grade + 1 < len(self.grade_x):
            x_next = self.grade_x[self.i_grade + 1]
        if self.i_limit + 1 < len(self.limit_x) and self.limit_x[self.i_limit + 1] < x_next:
            x_next = self.limit_x[self.i_limit + 1]
        return x_next

    def targets(self):
        """(index, position, speed) of the targets not passed yet."""
        for j in range(self.i_target, len(self.target_x)):
            yield j, self.target_x[j], self.target_v[j]


# ---------------------------------------------------------------------------------------------
# one run


@dataclass
class StepTally:
    """What one step adds up to, over its phases (electric energies per propulsion unit)."""

    fuel: float = 0.0
    traction_work_j: float = 0.0
    braking_work_j: float = 0.0
    resistance_work_j: float = 0.0
    gradient_work_j: float = 0.0
    engine_speed_rad_s: float = 0.0
    engine_torque_nm: float = 0.0
    time_left_s: float = 1.0
    arrived: bool = False
    stalled: bool = False
    mode: int = 0  # of the first phase (hybrid)
    recuperated_j: float = 0.0
    electric_j: dict = field(default_factory=lambda: dict.fromkeys(_ELECTRIC_POWERS, 0.0))
    supply_j: float = 0.0  # electric traction: net energy from the supply
    electric_brake_work_j: float = 0.0

    def add_electric(self, cost, duration_s):
        if self.mode == 0:
            self.mode = cost.mode
        for name in _ELECTRIC_POWERS:
            self.electric_j[name] += getattr(cost.electric, name) * duration_s
        self.recuperated_j += cost.recuperated_j


# the ElectricFlows powers whose step means the record holds (the same names there)
_ELECTRIC_POWERS = ("mg_power_w", "mg_electric_power_w", "dc_power_w", "battery_power_w", "battery_current_a",
                    "chemical_power_w")


class Run:
    """The planner and the train, stepped through one section from rest to rest."""

    def __init__(self, vehicle, section, p_va, s_cr, q, x=0.0, soc0=None, braking="paper"):
        self.train = train_model(vehicle)
        # where the brake holds a descent only below its limit, the limit there is the held speed
        section = held_section(vehicle, section, float(q), self.train)
        if braking == "eco":
            section = EcoTargets(section, self.train)  # the eco family also coasts into every steep descent
        # the targets that are a steep descent's foot (the eco family's; none for "eco-drops")
        self.foot = getattr(section, "foot", None) or [False] * len(section.target_x_m)
        # "curve": braking curves from the real brake (twin_braking); "paper": parabolae at b
        self.curves = BrakingCurves(vehicle, section, q, self.train) if braking in ("curve", "eco", "eco-drops") else None
        # "eco": the regime family that coasts along a limit drop's coasting curve into it (twin_braking)
        # ("eco-drops": the same family without coasting ahead of descents)
        # above p_va = 1 (the eco family's searches reach 2) the hold speed stays the top speed and only the
        # time price grows (the drops' coast-to-brake speed, the descents' coasting points)
        self.v_desired_m_s = min(float(p_va), 1.0) * self.train.speed_max_m_s  # v_d = p_va * v_max
        self.coast = (CoastingCurves(vehicle, section, self.train, self.curves, float(p_va) * self.train.speed_max_m_s,
                                     self.v_desired_m_s) if braking in ("eco", "eco-drops") else None)
        self.coasting_in = False
        # "eco": rolling freely (regime COAST) where holding the speed would need the brake
        self.floating = False
        self.float_until_m = 0.0  # a coast ahead of a steep descent rolls on at least to its foot
        self.meet_j = -1  # the coasting curve (or descent locus) the phase meets
        self.powertrain = self.train.powertrain
        self.line = LineAhead(section)
        self.length_m = float(section.length_m)
        self.s_cr_m = float(s_cr)
        self.b_m_s2 = float(q) * self.train.brake_decel_m_s2  # the planner's braking deceleration
        self.boost = float(x)  # the hybrid's boosting factor x of eq. (9)
        if soc0 is None:
            has_battery = isinstance(vehicle, HybridVehicle) or getattr(vehicle, "kind", "") == "battery-electric"
            soc0 = vehicle.battery.soc_start if has_battery else math.nan
        self.soc = float(soc0)  # the hybrid's state of charge (others keep it unchanged)
        # state
        self.s_m = 0.0
        self.v_m_s = float(section.v_start_m_s)  # at rest, or a benchmark line's departure speed
        self.v_end_m_s = float(section.target_v_m_s[-1])  # arrival speed at the station
        self.t_s = 0.0
        self.regime = ACCEL
        # T4 (coast once past s_cr) ends any acceleration after the departure one, e.g. after a
        # limit rise, so that time is continuous in s_cr. The departure acceleration always
        # runs to v_d (Sec. II-B).
        self.departed = False
        self.gear = 0
        self.load = 1.0  # engine load of the last traction phase: decides the shift speeds
        self.engaged = False  # the wheels pulled in this step (so far)
        self.was_engaged = False  # ... in the previous step: the gearbox then shifts at most once
        # held over a step (explicit Euler in speed), changed at gradient pieces inside it
        self.v_step_start_m_s = 0.0
        self.f_max_n = None  # traction limit of this step, once the clutch has closed
        self.converter = False  # first gear drives through the converter in this phase
        self.locked_up = False  # the lock-up clutch closed inside this step
        self.resistance_n = 0.0
        self.a_traction_m_s2 = 0.0
        self.cos_grade = 0.0
        self.gradient_force_n = 0.0
        self.set_gradient()

    # --- track-dependent forces
    def set_gradient(self):
        grade = self.line.current_grade
        self.cos_grade = cos_of_grade(grade)
        self.gradient_force_n = gradient_force_n(self.train.mass_kg, grade, self.cos_grade)

    def set_step_forces(self):
        """Resistance at the step-start speed and, once the clutch has closed, the acceleration
        full traction gives."""
        self.resistance_n = self.train.resistance_n(self.v_step_start_m_s, self.cos_grade)
        if self.f_max_n is not None:
            self.a_traction_m_s2 = self.train.acceleration_m_s2(
                self.f_max_n - self.resistance_n - self.gradient_force_n)

    def close_clutch(self):
        """Gear and traction limit of this step, from the step-start speed (paper footnote).

        This happens in the first phase that is not coasting (the clutch is open while coasting);
        a step that only coasts keeps the previous gear.
        """
        self.gear = self.powertrain.select_gear(self.gear, self.was_engaged, self.v_step_start_m_s,
                                                self.load, accelerating=self.regime == ACCEL)
        self.f_max_n = self.powertrain.max_traction_force_n(self.gear, self.v_step_start_m_s)
        self.set_step_forces()

    def limited_acceleration(self, traction_force_n):
        """The acceleration a traction force gives against resistance and gradient, within comfort."""
        net = traction_force_n - self.resistance_n - self.gradient_force_n
        return min(self.train.accel_max_m_s2, self.train.acceleration_m_s2(net))

    def stalled(self):
        """Standing, and the uphill is too steep to move off."""
        return self.v_m_s <= 0.0 and self.regime == ACCEL and self.a_traction_m_s2 <= 0.0

    def predicted_acceleration(self, traction_force_n, v_cap, time_left_s):
        """The acceleration a phase would take with this traction force: an acceleration or a
        cruise asks for no more than reaches the speed cap (:meth:`phase_acceleration`); a braking
        or crawling phase is bounded by the force alone (its regime may still change)."""
        a = self.limited_acceleration(traction_force_n)
        a_max = self.train.accel_max_m_s2
        a_to_cap = (v_cap - self.v_m_s) / time_left_s
        if self.regime == ACCEL:
            return min(a, a_to_cap)
        if self.regime == CRUISE:
            return min(a, max(-a_max, min(a_max, a_to_cap)))
        return a

    def speed_cap_m_s(self):
        """The planner's speed: v_d, or the limit where it is lower."""
        return min(self.v_desired_m_s, self.line.limit_m_s(self.s_m))

    def coast_cap_m_s(self):
        """The speed a coasting train is held at with the brake: the eco family's is the limit itself
        (or the vehicle's top speed), the paper's the planner's speed."""
        if self.coast is not None:
            return min(self.line.limit_m_s(self.s_m), self.train.speed_max_m_s)
        return self.speed_cap_m_s()

    def update_floating(self, v_cap):
        """The eco family never brakes to hold a speed below the limit: where the track would push the
        train past the hold speed (coasting accelerates it there) or it runs above it, it rolls freely
        until it is back at the hold speed on track that slows it; past s_cr that is the coast to the stop."""
        a_free = self.train.acceleration_m_s2(-(self.resistance_n + self.gradient_force_n))
        if self.floating:
            if self.s_m > self.s_cr_m:
                self.floating = False
            elif a_free <= 0.0 and self.v_m_s <= v_cap + EPS_V and self.s_m >= self.float_until_m:
                self.floating = False
                self.regime = CRUISE
        elif self.regime == CRUISE and (self.v_m_s > v_cap + EPS_V or (a_free > 0.0 and self.v_m_s >= v_cap - EPS_V)):
            self.floating = True
            self.regime = COAST

    # --- planner
    def transition(self, v_cap):
        """T1-T5 of Fig. 3 at the step start, one at most. Braking starts inside steps."""
        if self.regime == ACCEL:
            # past s_cr once v_d is reached, even by the departure acceleration: no one-step cruise
            if self.s_m > self.s_cr_m and (self.departed or self.v_m_s >= v_cap - EPS_V):
                self.regime = COAST
            elif self.v_m_s >= v_cap - EPS_V:
                self.regime = CRUISE
        elif self.regime == CRUISE:
            if self.s_m > self.s_cr_m:
                self.regime = COAST
            elif self.v_m_s < v_cap - EPS_V:
                self.regime = ACCEL

    def crawling(self, time_left_s):
        """Coasting that would end the phase below the crawl speed V_COAST_MIN."""
        a_coast = self.train.acceleration_m_s2(-(self.resistance_n + self.gradient_force_n))
        return self.regime == COAST and not self.coasting_in and self.v_m_s + a_coast * time_left_s < V_COAST_MIN

    def cruise_or_coast(self):
        """Regime after braking: coast past the cruise end, cruise before it."""
        return CRUISE if self.s_m <= self.s_cr_m else COAST

    def cruise_end_ahead(self):
        """Whether reaching s_cr inside this phase starts coasting (T4)."""
        powered = self.regime == CRUISE or (self.regime == ACCEL and self.departed)
        return powered and self.s_m <= self.s_cr_m and self.s_cr_m < self.length_m

    def active_curve_target(self, time_left_s):
        """The "curve" method's :meth:`active_braking_target`: (index, chord deceleration, on the curve)
        of the lowest curve ahead; the deceleration is that of the chord to the curve point reached at
        the step end (or, in the final crawl off the curve, to the stop)."""
        best_j, best_w = -1, math.inf
        s, v = self.s_m, self.v_m_s
        for j, x, v_target in self.line.targets():
            dx = x - s
            if v_target < v - EPS_V and (dx > EPS_X or (j == self.line.stop_index and dx > 0.0)):
                w = self.curves.w_at(j, x, s)
                if w < best_w:
                    best_j, best_w = j, w
        if best_j < 0:
            return -1, 0.0, False
        x, v_t = self.line.target_x[best_j], self.line.target_v[best_j]
        on_curve = v * v - v_t * v_t >= (best_w - v_t * v_t) * (1.0 - CURVE_ON_REL_TOL)
        if on_curve:
            d = self.curves.chord_decel_m_s2(best_j, s, v, time_left_s, x, v_t)
            line = self.line
            if line.i_grade + 1 < len(line.grade_x):
                # a chord across a gradient change would brake beyond the brake on the piece that
                # slows the train less: end the phase on the curve at the change instead
                x_g = line.grade_x[line.i_grade + 1]
                if EPS_X < x_g - s and x_g < x and v * time_left_s - 0.5 * d * time_left_s * time_left_s > x_g - s:
                    d = (v * v - self.curves.w_at(best_j, x, x_g)) / (2.0 * (x_g - s))
            return best_j, d, True
        if best_j == self.line.stop_index and x - s < FINAL_CRAWL_M:
            return best_j, (v * v - v_t * v_t) / (2.0 * (x - s)), False
        return best_j, 0.0, False

    def active_coast_target(self, time_left_s):
        """The eco family's coasting target: (index, chord deceleration, on its curve) of the lowest
        coasting curve of a limit drop ahead (the stop has none)."""
        best_j, best_w = -1, math.inf
        s, v = self.s_m, self.v_m_s
        for j, _x, _v in self.line.targets():
            # (along the curve to where it ends: the drop, or the drop's braking curve)
            x, v_target = self.coast.end_x[j], self.coast.end_v[j]
            if j != self.line.stop_index and not self.foot[j] and v_target < v - EPS_V and x - s > EPS_X:
                w = self.coast.w_at(j, x, s)
                if w < best_w:
                    best_j, best_w = j, w
        if best_j < 0:
            return -1, 0.0, False
        x, v_t = self.coast.end_x[best_j], self.coast.end_v[best_j]
        on_curve = v * v - v_t * v_t >= (best_w - v_t * v_t) * (1.0 - CURVE_ON_REL_TOL)
        if on_curve:
            return best_j, self.coast.chord_decel_m_s2(best_j, s, v, time_left_s, x, v_t), True
        return best_j, 0.0, False

    def active_braking_target(self):
        """(index, deceleration) of the target that needs the hardest braking from here.

        That is the lowest braking curve. Targets at or below the current speed, or behind,
        do not count. The stop counts however close it is: the last braking step may end a
        hair before the station, at a crawl. (-1, 0) if no target needs braking.
        """
        best_j, best_decel = -1, 0.0
        for j, x, v_target in self.line.targets():
            dx = x - self.s_m
            ahead = dx > EPS_X or (j == self.line.stop_index and dx > 0.0)
            if v_target < self.v_m_s - EPS_V and ahead:
                decel = (self.v_m_s * self.v_m_s - v_target * v_target) / (2.0 * dx)
                if decel > best_decel:
                    best_j, best_decel = j, decel
        return best_j, best_decel

    def on_braking_curve(self, decel):
        """A target needing (nearly) the planner's deceleration: the train is on its curve."""
        return decel >= self.b_m_s2 * (1.0 - ON_CURVE_REL_TOL)

    def phase_acceleration(self, v_cap, time_left_s, brake_decel):
        """(acceleration the planner asks for in the current regime, whether the train rolls
        freely: coasting with neither traction nor brake)."""
        a_max = self.train.accel_max_m_s2
        # the acceleration that reaches the speed cap at the end of the step
        a_to_cap = (v_cap - self.v_m_s) / time_left_s
        if self.regime == ACCEL:
            return min(a_max, self.a_traction_m_s2, a_to_cap), False
        if self.regime == CRUISE:
            # hold the cap, braking if the train would run faster (a_to_cap < 0), within the comfort
            # limits -- but never ask for more than the traction limit on a climb
            return min(self.a_traction_m_s2, max(-a_max, min(a_max, a_to_cap))), False
        if self.regime == COAST and self.coasting_in:
            return -brake_decel, True  # along the coasting curve: no traction, no brake
        if self.regime == COAST:
            a_coast = self.train.acceleration_m_s2(-(self.resistance_n + self.gradient_force_n))
            coast_cap = self.coast_cap_m_s()
            if self.v_m_s + a_coast * time_left_s > coast_cap:
                return (coast_cap - self.v_m_s) / time_left_s, False  # downhill: hold the cap with the brake
            if self.crawling(time_left_s):
                # a coast that would fall below the crawl speed holds it with traction instead
                a_to_crawl = (V_COAST_MIN - self.v_m_s) / time_left_s
                return min(self.a_traction_m_s2, max(-a_max, min(a_max, a_to_crawl))), False
            return a_coast, True
        # braking along the curve; a climb steeper than full traction can hold slows the train
        # harder (it then falls below the curve and may come to a stand short of the station)
        return min(-brake_decel, self.a_traction_m_s2), False

    def earliest_event(self, a, time_left_s, target_j, brake_decel, rolling_freely):
        """(phase duration, event, next piece start) of the first event within the step."""
        tau, event = time_left_s, _NO_EVENT
        s, v = self.s_m, self.v_m_s
        if self.cruise_end_ahead() and distance_m(v, a, tau) > self.s_cr_m - s:
            t_cr = time_to_distance_s(v, a, self.s_cr_m - s)
            if t_cr < tau:
                tau, event = t_cr, _CRUISE_END
        if self.regime == BRAKE:
            v_target = self.line.target_v[target_j]
            t_target = (v - v_target) / -a
            if t_target <= tau:
                on_curve = a == -brake_decel
                tau, event = t_target, (_TARGET_SPEED_REACHED if on_curve or v_target > 0.0 else _STOPPED)
        else:
            if self.coasting_in and a < 0.0:
                t_target = (v - self.coast.end_v[target_j]) / -a
                if t_target <= tau:
                    tau, event = t_target, _TARGET_SPEED_REACHED
            v_hold = self.speed_cap_m_s()
            if self.floating and a < 0.0 and v > v_hold:
                t_hold = (v - v_hold) / -a
                if t_hold <= tau:
                    tau, event = t_hold, _HOLD_SPEED_REACHED
            for _j, x, v_target in self.line.targets():
                # coasting into a drop, its own braking curve meets the coasting curve only there
                if x > s + EPS_X and not (self.coasting_in and _j == target_j):
                    if self.curves is not None:
                        t_curve = self.curves.crossing_s(_j, s, v, a, tau, x, v_target)
                    else:
                        t_curve = braking_curve_crossing_s(s, v, a, self.b_m_s2, x, v_target, tau)
                    if t_curve < tau:
                        tau, event = t_curve, _CURVE_REACHED
            braking_at_limit = self.regime == COAST and not self.coasting_in and not rolling_freely and not self.crawl
            if self.coast is not None and (self.regime in (ACCEL, CRUISE) or braking_at_limit):
                # powered running (or holding the limit with the brake) meets a limit drop's coasting
                # curve (after the braking curves: a tie brakes)
                for _j, _x, _v in self.line.targets():
                    x, v_target = self.coast.end_x[_j], self.coast.end_v[_j]
                    # a descent's locus of coasting points is met by powered running only, as a wall
                    locus = self.foot[_j]
                    if locus and (self.floating or self.regime not in (ACCEL, CRUISE)):
                        continue
                    if _j != self.line.stop_index and x > s + EPS_X:
                        t_coast = self.coast.crossing_s(_j, s, v, a, tau, x, v_target, wall=locus)
                        if t_coast < tau:
                            tau, event = t_coast, _COAST_IN
                            self.meet_j = _j
            if a < 0.0 and v + a * tau < 0.0:
                tau, event = -v / a, _STOPPED
            if self.converter and a > 0.0 and (self.regime != COAST or self.crawl):
                v_lock = self.powertrain.lockup_train_speed_m_s
                if v + a * tau > v_lock:
                    t_lock = (v_lock - v) / a
                    if t_lock < tau:
                        tau, event = t_lock, _LOCKUP
        # forces and the cruise speed change where a gradient or limit piece starts
        x_piece = self.line.next_piece_start(self.length_m)
        if x_piece < self.length_m and distance_m(v, a, tau) > x_piece - s:
            t_piece = time_to_distance_s(v, a, x_piece - s)
            if t_piece < tau:
                tau, event = t_piece, _PIECE_STARTS
        # arriving above zero speed: the station may be reached without braking to it
        if self.v_end_m_s > 0.0 and self.regime != BRAKE and distance_m(v, a, tau) >= self.length_m - s:
            left = self.length_m - s
            t_station = time_to_distance_s(v, a, left) if left > 0.0 else 0.0
            if t_station <= tau:
                tau, event = t_station, _STATION_REACHED
        return tau, event, x_piece

    def enter_piece(self, x_piece):
        """A gradient or limit piece starts: new gradient force; T2 where the limit rises."""
        self.s_m = x_piece  # exactly on the boundary, so the pointers move on
        if self.line.grade_changed(self.s_m):
            self.set_gradient()
            self.set_step_forces()
        v_cap = self.speed_cap_m_s()
        if self.regime == CRUISE and self.v_m_s < v_cap - EPS_V and self.s_m <= self.s_cr_m:
            self.regime = ACCEL

    # --- one step
    def phase_energy(self, tally, a, rolling_freely, tau, ds):
        """Book the work, fuel and electric flows of a phase. The wheels pull with, or the brakes
        take, the force that gives acceleration ``a`` against resistance and gradient; a train
        rolling freely asks no force at all."""
        wheel_force = 0.0
        if not rolling_freely:
            wheel_force = self.train.effective_mass_kg * a + self.resistance_n + self.gradient_force_n
        pulling = wheel_force > 0.0 and (self.regime != COAST or self.crawl)
        if pulling:
            tally.traction_work_j += wheel_force * ds
            self.engaged = True
        elif wheel_force < 0.0:
            tally.braking_work_j -= wheel_force * ds
        demand = PhaseDemand(gear=self.gear, v_step_start_m_s=self.v_step_start_m_s, wheel_force_n=wheel_force,
                             pulling=pulling, distance_m=ds, duration_s=tau, v_phase_start_m_s=self.v_m_s, a_m_s2=a,
                             converter=self.converter)
        cost = self.powertrain.phase_cost(demand, self.soc, self.boost)
        tally.fuel += cost.fuel
        if cost.engine is not None:
            tally.engine_speed_rad_s = cost.engine.speed_rad_s
            tally.engine_torque_nm = cost.engine.torque_nm
            self.load = cost.engine.load
        if cost.electric is not None:
            tally.add_electric(cost, tau)
            self.soc = self.powertrain.battery.soc_after(self.soc, cost.electric.battery_current_a, tau)
        else:
            tally.recuperated_j += cost.recuperated_j
        tally.supply_j += cost.supply_j
        tally.electric_brake_work_j += cost.electric_brake_work_j
        tally.resistance_work_j += self.resistance_n * ds
        tally.gradient_work_j += self.gradient_force_n * ds

    def step(self):
        """Run the phases of one step; returns its tally."""
        tally = StepTally(engine_speed_rad_s=self.powertrain.idle_speed_rad_s,
                          engine_torque_nm=self.powertrain.idle_torque_nm)
        for _phase in range(MAX_PHASES):
            v_cap = self.speed_cap_m_s()
            self.line.pass_targets(self.s_m)
            if self.regime != ACCEL:
                self.departed = True
            coast_j, coast_decel = -1, 0.0
            if self.coasting_in:
                # before the traction limit is looked up: off the coasting curve the run cruises on
                coast_j, coast_decel, on_curve = self.active_coast_target(tally.time_left_s)
                if not on_curve:
                    self.coasting_in = False
                    coast_j, coast_decel = -1, 0.0
                    self.regime = self.cruise_or_coast()
            if self.coast is not None and not self.coasting_in:
                self.update_floating(v_cap)
            self.crawl = self.crawling(tally.time_left_s)
            if self.regime != COAST or self.crawl:
                if self.f_max_n is None:
                    self.close_clutch()
                    if not self.powertrain.limit_per_phase and self.stalled():
                        tally.stalled = True  # standing, and the uphill is too steep to move off
                        break
                if self.powertrain.limit_per_phase:
                    self.converter = self.powertrain.converter_drives(self.gear, self.v_m_s, self.locked_up)
            target_j, brake_decel = coast_j, coast_decel
            if self.regime == BRAKE and self.s_m >= self.length_m:
                tally.arrived = True  # rounding put the last crawl a hair past the station
                break
            if self.regime == BRAKE and self.curves is not None:
                target_j, brake_decel, on_curve = self.active_curve_target(tally.time_left_s)
                final_crawl = (target_j == self.line.stop_index
                               and self.line.target_x[target_j] - self.s_m < FINAL_CRAWL_M)
                if target_j < 0 or not (on_curve or final_crawl):
                    self.regime = self.cruise_or_coast()
                    if self.coast is not None and not self.coasting_in:
                        self.update_floating(v_cap)  # off the curve above the hold speed: the eco family rolls
            elif self.regime == BRAKE:
                target_j, brake_decel = self.active_braking_target()
                # keep braking only while on a braking curve (T3 once off it, e.g. a limit
                # reached); not in the last millimetre before the stop, where d = v^2 / 2 dx is
                # all rounding
                final_crawl = (target_j == self.line.stop_index
                               and self.line.target_x[target_j] - self.s_m < FINAL_CRAWL_M)
                if target_j < 0 or not (self.on_braking_curve(brake_decel) or final_crawl):
                    self.regime = self.cruise_or_coast()
            if self.powertrain.limit_per_phase and (self.regime != COAST or self.crawl):
                # after the braking decisions: the phase's own regime bounds its farthest mean speed
                self.f_max_n = self.powertrain.phase_traction_force_n(
                    self.gear, self.converter, self.v_m_s, tally.time_left_s,
                    lambda force_n: self.predicted_acceleration(force_n, v_cap, tally.time_left_s))
                self.set_step_forces()
                if self.stalled():
                    tally.stalled = True
                    break
            a, rolling_freely = self.phase_acceleration(v_cap, tally.time_left_s, brake_decel)
            tau, event, x_piece = self.earliest_event(a, tally.time_left_s, target_j, brake_decel, rolling_freely)

            ds = distance_m(self.v_m_s, a, tau)
            self.phase_energy(tally, a, rolling_freely, tau, ds)
            self.s_m += ds
            self.v_m_s += a * tau
            tally.time_left_s -= tau

            if event == _CRUISE_END:
                self.regime = COAST
            elif event == _CURVE_REACHED:
                self.regime = BRAKE
                self.coasting_in = False
                self.floating = False
            elif event == _COAST_IN and self.foot[self.meet_j]:
                # a coasting point ahead of a steep descent: roll freely to its foot at least
                self.regime = COAST
                self.floating = True
                self.float_until_m = self.line.target_x[self.meet_j]
            elif event == _COAST_IN:
                self.regime = COAST
                self.coasting_in = True
                self.floating = False
            elif event == _HOLD_SPEED_REACHED:
                self.v_m_s = self.speed_cap_m_s()
                self.floating = False
                self.regime = self.cruise_or_coast()
            elif event == _TARGET_SPEED_REACHED and self.coasting_in and (
                    self.coast.end_v[target_j] > self.line.target_v[target_j]):
                # a coasting curve that ends on a drop's braking curve: brake along it into the drop
                self.coasting_in = False
                self.v_m_s = self.coast.end_v[target_j]
                self.regime = BRAKE
            elif event == _TARGET_SPEED_REACHED:
                self.coasting_in = False
                self.v_m_s = self.line.target_v[target_j]
                # the station: on its braking curve, or at rest; an arrival speed reached short of it
                # off the curve (a steep climb) runs on
                if target_j == self.line.stop_index and (self.v_m_s <= 0.0 or a == -brake_decel):
                    tally.arrived = True
                    break
                self.regime = self.cruise_or_coast()
            elif event == _STATION_REACHED:
                self.s_m = self.length_m
                tally.arrived = True
                break
            elif event == _STOPPED:
                self.v_m_s = 0.0
                self.regime = ACCEL
            elif event == _LOCKUP:
                self.v_m_s = self.powertrain.lockup_train_speed_m_s
                self.locked_up = True
            elif event == _PIECE_STARTS:
                self.enter_piece(x_piece)
            if tally.time_left_s <= STEP_DONE_S:
                break
        return tally

    def start_step(self):
        """Steps 1-3: gradient, transition, the forces held over the step."""
        # the gradient changes at step starts too: a piece may begin within EPS_X ahead
        if self.line.grade_changed(self.s_m):
            self.set_gradient()
        self.transition(self.speed_cap_m_s())
        self.v_step_start_m_s = self.v_m_s
        self.f_max_n = None  # the clutch closes when first needed (close_clutch)
        self.locked_up = False
        self.set_step_forces()
        self.was_engaged = self.engaged
        self.engaged = False

    def run(self, max_steps, keep_record):
        """Step to the stop (or the step cap, or a stall); returns (totals, record rows)."""
        status = STEP_CAP
        fuel = traction_work = braking_work = recuperated = 0.0
        steps = 0
        rows = []
        while steps < max_steps:
            self.start_step()
            s0, v0, regime0, soc0 = self.s_m, self.v_m_s, self.regime, self.soc
            tally = self.step()
            if tally.stalled:
                status = STALL  # the stalled step is not counted
                break
            dt = 1.0 - tally.time_left_s
            if self.s_m > self.length_m + OVERRUN_M:
                status = OVERRUN  # passed the stop: a planner failure; this step is not counted
                self.soc = soc0
                break
            if keep_record:
                rows.append(self.record_row(tally, s0, v0, regime0, soc0, dt))
            fuel += tally.fuel
            traction_work += tally.traction_work_j
            braking_work += tally.braking_work_j
            recuperated += tally.recuperated_j
            self.t_s += dt
            steps += 1
            if tally.arrived:
                status = OK
                break
        totals = RunTotals(status, self.t_s, fuel, traction_work, braking_work, steps, self.s_m, self.soc,
                           recuperated)
        return totals, rows

    def record_row(self, tally, s0, v0, regime0, soc0, dt):
        """The step's row: state at its start, means over it (forces = work / distance)."""
        step_ds = self.s_m - s0

        def per_metre(work, standing_value=0.0):
            return work / step_ds if step_ds > 0.0 else standing_value

        def per_second(amount):
            return amount / dt if dt > 0.0 else 0.0

        row = {
            "t_s": self.t_s,
            "s_m": s0,
            "v_m_s": v0,
            "a_m_s2": per_second(self.v_m_s - v0),
            "gear": float(self.gear + 1) if self.powertrain.records_gear else 0.0,
            "regime": float(regime0),
            "engine_speed_rad_s": tally.engine_speed_rad_s,
            "engine_torque_nm": tally.engine_torque_nm,
            "fuel_rate": per_second(tally.fuel),
            "traction_force_n": per_metre(tally.traction_work_j),
            "braking_force_n": per_metre(tally.braking_work_j),
            "dt_s": dt,
            # without motion: the forces held at the end of the step
            "resistance_force_n": per_metre(tally.resistance_work_j, self.resistance_n),
            "gradient_force_n": per_metre(tally.gradient_work_j, self.gradient_force_n),
        }
        if self.train.is_hybrid:
            row["soc"] = soc0
            row["mode"] = float(tally.mode)
            row.update({name: per_second(energy) for name, energy in tally.electric_j.items()})
        if self.train.is_electric:
            row["supply_power_w"] = per_second(tally.supply_j)
            row["electric_brake_force_n"] = per_metre(tally.electric_brake_work_j)
            if self.train.has_battery:
                row["soc"] = soc0
                row.update({name: per_second(tally.electric_j[name])
                            for name in ("battery_power_w", "battery_current_a", "chemical_power_w")})
        return row


def _record_of(rows, hybrid, electric=False, battery=False):
    fields = {**TRAJECTORY_FIELDS, **HYBRID_FIELDS} if hybrid else dict(TRAJECTORY_FIELDS)
    if electric:
        fields.update(ELECTRIC_FIELDS)
    if battery:
        fields.update(BATTERY_FIELDS)
    return {name: np.array([row[name] for row in rows], dtype=np.float64) for name in fields}


def simulate_reference(vehicle, section, p_va, s_cr, q=1.0, max_steps=None, x=0.0, soc0=None, braking="paper"):
    """Simulate one section as ``kernels.section.simulate`` does; returns (totals, record).

    ``totals`` = (status, time [s], fuel [kg] of the vehicle (simple vehicle: energy [J]),
    traction work [J], braking work [J], steps, final position [m], final SOC, energy recuperated
    into the DC links of the whole vehicle [J]); ``record`` maps the names of
    ``fastrail.results.TRAJECTORY_FIELDS`` (and ``HYBRID_FIELDS`` for an active hybrid) to per-step
    float64 arrays. ``max_steps`` defaults to ``fastrail.kernels.pack.max_steps_for(section)``; ``x`` is
    the boosting factor of eq. (9) and ``soc0`` the starting SOC (the battery's ``soc_start`` by
    default); a vehicle without an active battery ignores ``x`` and returns ``soc0`` unchanged.
    ``braking`` is the method: ``"paper"`` (constant deceleration), ``"curve"`` (twin_braking), ``"eco"``
    (the eco regime family: curve braking, coasting into every limit drop and ahead of every steep descent,
    rolling freely where holding the speed would need the brake) or ``"eco-drops"`` (the same without coasting
    ahead of descents).
    """
    if max_steps is None:
        max_steps = max_steps_for(section)
    run = Run(vehicle, section, p_va, s_cr, q, x, soc0, braking)
    totals, rows = run.run(max_steps, keep_record=True)
    train = run.train
    return totals, _record_of(rows, train.is_hybrid, train.is_electric, train.is_electric and train.has_battery)


def record_rows(record):
    """The record in the kernel's layout: an (NREC, steps) array, rows ``kernels.layout.REC_*``
    (the hybrid rows zero where the record has no hybrid fields, as the kernel's)."""
    steps = len(record["t_s"])
    rows = np.zeros((L.NREC, steps))
    for name, (row, _unit) in {**TRAJECTORY_FIELDS, **HYBRID_FIELDS, **ELECTRIC_FIELDS}.items():
        if name in record:
            rows[row] = record[name]
    return rows

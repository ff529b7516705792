"""Result objects of runs and journeys, and their HDF5 files.

SI inside; litres and kWh are the user-facing totals (``fuel_l``, ``energy_kwh``).
"""

import dataclasses
import functools
import json
import math
import os
import tempfile
from dataclasses import dataclass, field

import numpy as np

from .errors import FastrailError, path_error
from .kernels.codes import REGIME_NAMES
from .kernels import layout as L

J_PER_KWH = 3.6e6

# trajectory fields: name -> (record row, unit)
TRAJECTORY_FIELDS = {
    "t_s": (L.REC_T, "s"),
    "s_m": (L.REC_S, "m"),
    "v_m_s": (L.REC_V, "m/s"),
    "a_m_s2": (L.REC_A, "m/s^2"),
    "gear": (L.REC_GEAR, "1"),
    "regime": (L.REC_REGIME, "1"),
    "engine_speed_rad_s": (L.REC_W_ENG, "rad/s"),
    "engine_torque_nm": (L.REC_T_ENG, "N m"),
    "fuel_rate": (L.REC_FUEL_RATE, "kg/s (simple vehicle: W)"),
    "traction_force_n": (L.REC_F_TRAC, "N"),
    "braking_force_n": (L.REC_F_BRAKE, "N"),
    "dt_s": (L.REC_DT, "s"),
    "resistance_force_n": (L.REC_F_RES, "N"),
    "gradient_force_n": (L.REC_F_GRAD, "N"),
}
# hybrid only (the parallel hybrid's electric path, per propulsion unit)
HYBRID_FIELDS = {
    "soc": (L.REC_SOC, "1"),
    "mode": (L.REC_MODE, "1"),
    "mg_power_w": (L.REC_P_MG, "W"),
    "mg_electric_power_w": (L.REC_P_MG_EL, "W"),
    "dc_power_w": (L.REC_P_DC, "W"),
    "battery_power_w": (L.REC_P_BATT, "W"),
    "battery_current_a": (L.REC_I_BATT, "A"),
    "chemical_power_w": (L.REC_P_CHEM, "W"),
}
# electric traction (fastrail.vehicles.electric): the supply and the electric brake
ELECTRIC_FIELDS = {
    "supply_power_w": (L.REC_P_SUPPLY, "W"),
    "electric_brake_force_n": (L.REC_F_REGEN, "N"),
}
# battery-electric: the battery rows of the hybrid's record (the whole vehicle's battery)
BATTERY_FIELDS = {name: HYBRID_FIELDS[name] for name in ("soc", "battery_power_w", "battery_current_a",
                                                          "chemical_power_w")}
_OPTIONAL_FIELDS = {**HYBRID_FIELDS, **ELECTRIC_FIELDS}
_INT_FIELDS = ("gear", "regime", "mode")


@functools.lru_cache(maxsize=None)
def _record_rows(hybrid, electric, battery):
    """Field name -> record row of a trajectory with these rows."""
    fields = dict(TRAJECTORY_FIELDS)
    if hybrid:
        fields.update(HYBRID_FIELDS)
    if electric:
        fields.update(ELECTRIC_FIELDS)
    if battery:
        fields.update(BATTERY_FIELDS)
    return {name: row for name, (row, _) in fields.items()}


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Per 1 s step of a run: state at the step start, forces and rates over the step.

    ``traction_force_n`` and ``braking_force_n`` are the step's work divided by its distance, so
    that ``sum(force * diff(s))`` is the work; ``gear`` is 1-based (0 for the simple vehicle);
    ``regime`` uses ``fastrail.kernels.codes`` (1 accelerate, 2 cruise, 3 coast, 4 brake).

    A battery-electric vehicle's trajectory holds ``soc``, ``battery_power_w``,
    ``battery_current_a`` and ``chemical_power_w`` of its (whole) battery.

    Parameters
    ----------
    t_s : numpy.ndarray
        Time at the step start, from the departure [s].
    s_m : numpy.ndarray
        Position at the step start, from the departure station [m].
    v_m_s : numpy.ndarray
        Speed at the step start [m/s].
    a_m_s2 : numpy.ndarray
        Acceleration over the step [m/s^2].
    gear : numpy.ndarray
        Gear, 1-based (0 for the simple vehicle) [-].
    regime : numpy.ndarray
        Planner regime (``fastrail.kernels.codes``: 1 accelerate, 2 cruise, 3 coast, 4 brake) [-].
    engine_speed_rad_s : numpy.ndarray
        Engine speed in the traction part of the step, idle otherwise [rad/s].
    engine_torque_nm : numpy.ndarray
        Engine torque, auxiliaries included [N m].
    fuel_rate : numpy.ndarray
        Mean fuel rate of the whole vehicle over the step [kg/s] (simple vehicle: power [W]).
    traction_force_n : numpy.ndarray
        Traction work of the step over its distance [N].
    braking_force_n : numpy.ndarray
        Braking work at the wheel of the step over its distance [N].
    dt_s : numpy.ndarray
        Length of the step (1 s, shorter where an event cuts it) [s].
    resistance_force_n : numpy.ndarray
        Running resistance F_res: its work over the step's distance [N].
    gradient_force_n : numpy.ndarray
        Gradient force F_inc: its work over the step's distance [N].
    t_end_s : float
        Arrival time [s].
    s_end_m : float
        Arrival position (the subsection's length) [m].
    soc : numpy.ndarray, optional
        Hybrid: battery state of charge at the step start [-].
    mode : numpy.ndarray, optional
        Hybrid: operating mode 1-6 of the step's first phase [-].
    mg_power_w : numpy.ndarray, optional
        Hybrid: mean M/G mechanical power per unit, > 0 motoring [W].
    mg_electric_power_w : numpy.ndarray, optional
        Hybrid: mean M/G electrical power per unit [W].
    dc_power_w : numpy.ndarray, optional
        Hybrid: mean current-converter DC-side power per unit [W].
    battery_power_w : numpy.ndarray, optional
        Hybrid: mean battery terminal power per unit, > 0 discharging [W].
    battery_current_a : numpy.ndarray, optional
        Hybrid: mean battery current per unit, > 0 discharging [A].
    chemical_power_w : numpy.ndarray, optional
        Hybrid: mean chemical battery power U_oc I per unit [W].
    supply_power_w : numpy.ndarray, optional
        Electric traction: mean net power drawn from the supply (pantograph, battery terminals or
        generator set), < 0 feeding back [W].
    electric_brake_force_n : numpy.ndarray, optional
        Electric traction: electric-brake work of the step over its distance [N].
    """

    t_s: np.ndarray
    s_m: np.ndarray
    v_m_s: np.ndarray
    a_m_s2: np.ndarray
    gear: np.ndarray
    regime: np.ndarray
    engine_speed_rad_s: np.ndarray
    engine_torque_nm: np.ndarray
    fuel_rate: np.ndarray
    traction_force_n: np.ndarray
    braking_force_n: np.ndarray
    dt_s: np.ndarray
    resistance_force_n: np.ndarray
    gradient_force_n: np.ndarray
    t_end_s: float
    s_end_m: float
    soc: np.ndarray = None
    mode: np.ndarray = None
    mg_power_w: np.ndarray = None
    mg_electric_power_w: np.ndarray = None
    dc_power_w: np.ndarray = None
    battery_power_w: np.ndarray = None
    battery_current_a: np.ndarray = None
    chemical_power_w: np.ndarray = None
    supply_power_w: np.ndarray = None
    electric_brake_force_n: np.ndarray = None

    @classmethod
    def from_record(cls, rec, n, t_end, s_end, hybrid=False, electric=False, battery=False):
        """A trajectory from a kernel's record array.

        Parameters
        ----------
        rec : numpy.ndarray
            Record of the kernel, one row per quantity (``fastrail.kernels.layout``, each row in
            its SI unit [s, m, m/s, ...]), one column a step.
        n : int
            Number of steps recorded.
        t_end : float
            Arrival time [s].
        s_end : float
            Arrival position [m].
        hybrid : bool
            Also take the hybrid rows (SOC, mode, M/G and battery powers).
        electric : bool
            Also take the electric traction's rows (supply power, electric brake).
        battery : bool
            Also take the battery rows (SOC, battery powers and current).
        """
        # One copy (the kernel's buffer is reused) and no field yet: a short library call would pay more
        # for ~20 row views and the generated __init__ of ~27 frozen fields than for its run, and
        # most callers read a few fields or none (see _RecordedTrajectory).
        traj = object.__new__(_RecordedTrajectory)
        fields = traj.__dict__
        fields["_record"] = rec[:, :n].copy()
        fields["_record_rows"] = _record_rows(bool(hybrid), bool(electric), bool(battery))
        fields["t_end_s"], fields["s_end_m"] = float(t_end), float(s_end)
        return traj

    @property
    def is_hybrid(self):
        """True where the trajectory holds a battery (a hybrid's, or a battery-electric's)."""
        return self.soc is not None

    def optional_fields(self):
        """The names of the optional rows this trajectory holds."""
        return [name for name in _OPTIONAL_FIELDS if getattr(self, name) is not None]

    @property
    def ds_m(self):
        """Distance of each step [m]."""
        return np.diff(np.append(self.s_m, self.s_end_m))

    @property
    def engine_speed_rpm(self):
        return self.engine_speed_rad_s * 60.0 / (2.0 * np.pi)

    @property
    def regime_names(self):
        return [REGIME_NAMES[int(r)] for r in self.regime]

    def __len__(self):
        return int(self.t_s.size)


class _RecordRow:
    """A trajectory field read from the run's record when first used: a view of its row (a copy as
    int64 for the integer fields), None where the trajectory has no such row. A non-data descriptor,
    so the value, once made, sits in the instance and is found there from then on."""

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, traj, owner=None):
        if traj is None:
            return getattr(Trajectory, self.name, None)
        row = traj._record_rows.get(self.name)
        value = None if row is None else traj._record[row]
        if value is not None and self.name in _INT_FIELDS:
            value = value.astype(np.int64)
        traj.__dict__[self.name] = value
        return value


class _RecordedTrajectory(Trajectory):
    """The :class:`Trajectory` of :meth:`Trajectory.from_record`: the same fields, made from one copy of
    the record on first use (``dataclasses.replace`` and pickling give the fields as usual)."""

    def __repr__(self):
        return "Trajectory" + super().__repr__()[len(type(self).__qualname__):]


for _name in (*TRAJECTORY_FIELDS, *_OPTIONAL_FIELDS):
    _row = _RecordRow()
    _row.__set_name__(_RecordedTrajectory, _name)
    setattr(_RecordedTrajectory, _name, _row)
del _name, _row


@dataclass(frozen=True, eq=False)
class SectionResult:
    """One subsection run (departure to arrival; dwell not included).

    Energy of electric traction: ``energy_j`` is the net energy drawn from the supply -- at the
    pantograph, or the battery's chemical energy U_oc I for a battery-electric vehicle (so battery
    losses R I^2 count); a diesel-electric's is its fuel energy.

    Parameters
    ----------
    index : int
        0-based subsection in journey order.
    origin : str
        Departure station.
    destination : str
        Arrival station.
    p_va : float
        Desired-speed fraction, v_d = p_va v_max [-].
    s_cr_m : float
        Cruise end s_cr from the departure (the length for a run without coasting) [m].
    time_s : float
        Running time [s].
    target_time_s : float
        Running time asked for (NaN for a time-optimal run) [s].
    distance_m : float
        Distance run [m].
    fuel_kg : float
        Fuel of the whole vehicle (0 for the simple vehicle) [kg].
    energy_j : float
        Fuel energy (simple vehicle: traction energy less regeneration) [J].
    traction_work_j : float
        Traction work at the wheel [J].
    braking_work_j : float
        Braking work at the wheel [J].
    fuel_density_kg_l : float
        Fuel density (None for the simple vehicle) [kg/l].
    trajectory : Trajectory, optional
        The run per step.
    x : float
        Boosting factor x of eq. (9) (0 without an M/G) [-].
    q : float
        Braking-force factor q, F_b = q F_b,max [-].
    soc_start : float
        State of charge at the departure (NaN without a battery) [-].
    soc_end : float
        State of charge at the arrival (NaN without a battery) [-].
    recuperated_j : float
        Braking energy the M/G delivered to the DC link, whole vehicle [J]; for electric
        traction the braking energy returned to the supply [J].
    simulations : int
        Simulations the searches ran for this result.
    traction_energy_j : float
        Electric traction: traction work at the wheel / efficiency (NaN otherwise) [J].
    aux_energy_j : float
        Electric traction: energy of the auxiliaries over the run (NaN otherwise) [J].
    electric_brake_work_j : float
        Electric traction: the electric brake's work at the wheel (0 otherwise) [J].
    """

    index: int
    origin: str
    destination: str
    p_va: float
    s_cr_m: float
    time_s: float
    target_time_s: float
    distance_m: float
    fuel_kg: float
    energy_j: float
    traction_work_j: float
    braking_work_j: float
    fuel_density_kg_l: float
    trajectory: Trajectory = None
    x: float = 0.0
    q: float = 1.0
    soc_start: float = float("nan")
    soc_end: float = float("nan")
    recuperated_j: float = 0.0
    simulations: int = 1
    traction_energy_j: float = float("nan")
    aux_energy_j: float = float("nan")
    electric_brake_work_j: float = 0.0

    @property
    def fuel_l(self):
        """Fuel [l] (None for the simple vehicle, whose cost is ``energy_kwh``)."""
        if self.fuel_density_kg_l is None:
            return None
        return self.fuel_kg / self.fuel_density_kg_l

    @property
    def energy_kwh(self):
        return self.energy_j / J_PER_KWH

    @property
    def braking_energy_wheel_kwh(self):
        return self.braking_work_j / J_PER_KWH

    @property
    def recuperated_kwh(self):
        """Energy the M/G delivered to the DC link while braking, whole vehicle [kWh]."""
        return self.recuperated_j / J_PER_KWH

    @property
    def regen_kwh(self):
        """Electric traction: braking energy returned to the supply (wire or battery) [kWh]
        (the hybrid: what its M/G delivered to the DC link)."""
        return self.recuperated_j / J_PER_KWH

    @property
    def traction_kwh(self):
        """Energy drawn for traction: the traction work at the wheel / efficiency for electric
        traction (``traction_energy_j``); the traction work at the wheel otherwise [kWh]."""
        e = self.traction_energy_j if math.isfinite(self.traction_energy_j) else self.traction_work_j
        return e / J_PER_KWH

    @property
    def aux_kwh(self):
        """Electric traction: energy of the auxiliaries over the run [kWh] (NaN otherwise)."""
        return self.aux_energy_j / J_PER_KWH

    @property
    def friction_brake_kwh(self):
        """Braking work at the wheel the electric brake did not take [kWh] (all of it without one)."""
        return (self.braking_work_j - self.electric_brake_work_j) / J_PER_KWH

    def energy_flow(self, vehicle):
        """Where the run's energy goes (``fastrail.energy``): fuel or supply -> losses by component ->
        wheel -> resistance, gradient, kinetic energy, braking, each block with its residual stated.

        Parameters
        ----------
        vehicle : vehicle
            The vehicle the run was made with (a section does not carry it).

        Returns
        -------
        fastrail.energy.EnergyFlow
        """
        from .energy import section_flow

        return section_flow(self, vehicle)

    def to_frame(self, step_s=None, step_m=None):
        """The trajectory as a pandas DataFrame, units in the column names (``time_s``,
        ``position_m``, ``speed_m_s``, ...): one row per step, or resampled like :meth:`to_csv`.
        Needs pandas (``pip install "fastrail[formats]"``).

        Parameters
        ----------
        step_s : float, optional
            Resample every ``step_s`` of time [s].
        step_m : float, optional
            Resample every ``step_m`` of distance [m].
        """
        from .io import tabular

        return tabular.result_to_frame(self, step_s, step_m)

    def to_csv(self, path, step_s=None, step_m=None):
        """Write the trajectory as CSV resampled on time (default every 1 s) or distance: time,
        position and speed interpolated linearly, per-step values (forces, gear, regime, ...) those
        of the step each sample falls in (``fastrail.io.tabular``). Needs no pandas.

        Parameters
        ----------
        path : str or path
            The CSV file to write (its folder must exist).
        step_s : float, optional
            Sample every ``step_s`` of time (default 1 s when ``step_m`` is not given) [s].
        step_m : float, optional
            Sample every ``step_m`` of distance instead [m].
        """
        from .io import tabular

        tabular.result_to_csv(self, path, step_s, step_m)


@dataclass(frozen=True, eq=False)
class JourneyResult:
    """A whole journey: its sections in journey order plus the dwell at the stops.

    ``time_s`` and ``fuel_l`` include the dwell times and the fuel burnt standing.

    Parameters
    ----------
    kind : str
        ``"time-optimal"``, ``"fuel-optimised"``, ``"hybrid-1"`` or ``"hybrid-2"``.
    vehicle_name : str
        Name of the vehicle.
    track_name : str
        Name of the line.
    sections : tuple of SectionResult
        The subsections in journey order.
    dwell_s : tuple of float
        Standing time after each subsection [s].
    dwell_fuel_kg : float
        Fuel burnt standing, whole journey [kg].
    dwell_energy_j : float
        Fuel energy burnt standing, whole journey [J].
    fuel_density_kg_l : float
        Fuel density (None for the simple vehicle) [kg/l].
    settings : dict
        The run's settings (reserve, q, search tolerances, ...).
    vehicle_json : str
        The vehicle's data as JSON.
    track_json : str
        The line's data as JSON (``fastrail.plot.track_from_result`` rebuilds the Track).
    dwell_aux_j : float
        Electric traction: energy of the auxiliaries while standing (in ``dwell_energy_j``) [J].
    """

    kind: str
    vehicle_name: str
    track_name: str
    sections: tuple
    dwell_s: tuple
    dwell_fuel_kg: float
    dwell_energy_j: float
    fuel_density_kg_l: float
    settings: dict = field(default_factory=dict)
    vehicle_json: str = "{}"
    track_json: str = "{}"
    dwell_aux_j: float = 0.0

    @property
    def time_s(self):
        return float(sum(s.time_s for s in self.sections) + sum(self.dwell_s))

    @property
    def running_time_s(self):
        return float(sum(s.time_s for s in self.sections))

    @property
    def distance_m(self):
        return float(sum(s.distance_m for s in self.sections))

    @property
    def fuel_kg(self):
        return float(sum(s.fuel_kg for s in self.sections) + self.dwell_fuel_kg)

    @property
    def fuel_l(self):
        """Fuel of the journey incl. standing [l] (None for the simple vehicle)."""
        if self.fuel_density_kg_l is None:
            return None
        return self.fuel_kg / self.fuel_density_kg_l

    @property
    def energy_kwh(self):
        """Energy of the journey incl. standing [kWh]: fuel energy (diesel) or traction energy
        less regeneration (simple vehicle)."""
        return float(sum(s.energy_j for s in self.sections) + self.dwell_energy_j) / J_PER_KWH

    @property
    def braking_energy_wheel_kwh(self):
        return float(sum(s.braking_work_j for s in self.sections)) / J_PER_KWH

    @property
    def recuperated_kwh(self):
        """Braking energy recuperated by the M/G into the DC link (0 without one) [kWh]."""
        return float(sum(s.recuperated_j for s in self.sections)) / J_PER_KWH

    @property
    def regen_kwh(self):
        """Braking energy returned to the supply (electric traction) or the DC link (hybrid) [kWh]."""
        return self.recuperated_kwh

    @property
    def traction_kwh(self):
        """Energy drawn for traction over the journey [kWh] (see ``SectionResult.traction_kwh``)."""
        return float(sum(s.traction_kwh for s in self.sections))

    @property
    def aux_kwh(self):
        """Electric traction: energy of the auxiliaries incl. standing [kWh]."""
        return float(sum(s.aux_energy_j for s in self.sections) + self.dwell_aux_j) / J_PER_KWH

    @property
    def recuperated_fraction(self):
        """Recuperated share of the braking energy at the wheel [-]."""
        e = self.braking_energy_wheel_kwh
        return self.recuperated_kwh / e if e > 0.0 else 0.0

    def energy_flow(self, vehicle=None):
        """Where the journey's energy goes (``fastrail.energy``): the sum of its sections' accounts and
        of the standing at the stops, each block with its residual stated. ``print(journey.energy_flow())``
        shows the table.

        Parameters
        ----------
        vehicle : vehicle, optional
            The journey's vehicle; by default rebuilt from ``vehicle_json`` (so a journey read back
            with :func:`read_hdf5` works too).

        Returns
        -------
        fastrail.energy.EnergyFlow
        """
        from .energy import journey_flow

        return journey_flow(self, vehicle)

    def saving_vs(self, other):
        """Fuel (or energy) saving relative to ``other`` [%].

        Parameters
        ----------
        other : JourneyResult
            The journey to compare with (e.g. the time-optimal one).
        """
        mine = self.fuel_l if self.fuel_l is not None else self.energy_kwh
        theirs = other.fuel_l if other.fuel_l is not None else other.energy_kwh
        return 100.0 * (1.0 - mine / theirs)

    def summary(self):
        """Totals as a plain dict (litres, kWh, seconds, metres)."""
        return {
            "kind": self.kind, "vehicle": self.vehicle_name, "track": self.track_name,
            "distance_m": self.distance_m, "time_s": self.time_s,
            "running_time_s": self.running_time_s, "fuel_l": self.fuel_l,
            "energy_kwh": self.energy_kwh, "braking_energy_wheel_kwh": self.braking_energy_wheel_kwh,
            "recuperated_kwh": self.recuperated_kwh, "traction_kwh": self.traction_kwh,
            "regen_kwh": self.regen_kwh, "settings": self.settings,
            "sections": [
                {"index": s.index, "origin": s.origin, "destination": s.destination, "p_va": s.p_va,
                 "s_cr_m": s.s_cr_m, "time_s": s.time_s, "target_time_s": s.target_time_s,
                 "distance_m": s.distance_m, "fuel_l": s.fuel_l, "energy_kwh": s.energy_kwh, "x": s.x,
                 "q": s.q, "soc_start": s.soc_start, "soc_end": s.soc_end,
                 "braking_energy_wheel_kwh": s.braking_energy_wheel_kwh, "recuperated_kwh": s.recuperated_kwh}
                for s in self.sections
            ],
        }

    def to_frame(self, step_s=None, step_m=None):
        """Every section's trajectory as one pandas DataFrame (column ``section``; ``journey_time_s``
        counts the dwell), units in the column names: one row per step, or resampled like
        :meth:`to_csv`. Needs pandas (``pip install "fastrail[formats]"``).

        Parameters
        ----------
        step_s : float, optional
            Resample every ``step_s`` of time [s].
        step_m : float, optional
            Resample every ``step_m`` of distance [m].
        """
        from .io import tabular

        return tabular.result_to_frame(self, step_s, step_m)

    def to_csv(self, path, step_s=None, step_m=None):
        """Write every section's trajectory as CSV, resampled per section on time (default every
        1 s) or distance (``SectionResult.to_csv``), with the columns ``section``,
        ``journey_time_s`` and ``journey_position_m``. Needs no pandas.

        Parameters
        ----------
        path : str or path
            The CSV file to write (its folder must exist).
        step_s : float, optional
            Sample every ``step_s`` of time (default 1 s when ``step_m`` is not given) [s].
        step_m : float, optional
            Sample every ``step_m`` of distance instead [m].
        """
        from .io import tabular

        tabular.result_to_csv(self, path, step_s, step_m)

    def to_hdf5(self, path):
        """Write the journey (totals, settings, vehicle, line, every trajectory) to ``path``.

        Written to a temporary file first and renamed, so a crash never leaves a truncated file
        under the final name.

        Parameters
        ----------
        path : str or path
            The HDF5 file to write (its folder must exist).
        """
        write_hdf5(self, path)


_FORMAT = "fastrail-journey"
_FORMAT_VERSION = 1
# the file's schema is the SectionResult's own: every numeric field is a scalar attribute, its unit
# read off the name's suffix (a name that says no unit is dimensionless)
_NOT_SCALARS = ("origin", "destination", "fuel_density_kg_l", "trajectory")
_SECTION_SCALARS = tuple(f.name for f in dataclasses.fields(SectionResult) if f.name not in _NOT_SCALARS)
_UNIT_SUFFIXES = (("_s", "s"), ("_m", "m"), ("_kg", "kg"), ("_j", "J"))


def _unit_of(name):
    return next((unit for suffix, unit in _UNIT_SUFFIXES if name.endswith(suffix)), "1")


_SCALAR_UNITS = {name: _unit_of(name) for name in _SECTION_SCALARS if name not in ("index", "simulations")}


def write_hdf5(journey, path):
    import h5py

    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise FastrailError(f"cannot write {path}: the folder {folder} does not exist")
    if os.path.isdir(path):
        raise FastrailError(f"cannot write {path}: it is a directory")
    try:
        fd, tmp = tempfile.mkstemp(prefix=".fastrail-", suffix=".h5.tmp", dir=folder)
    except OSError as exc:
        raise path_error("write", path, exc) from None
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = _FORMAT
            f.attrs["format_version"] = _FORMAT_VERSION
            f.attrs["kind"] = journey.kind
            f.attrs["vehicle_name"] = journey.vehicle_name
            f.attrs["track_name"] = journey.track_name
            f.attrs["settings"] = json.dumps(journey.settings)
            f.attrs["vehicle"] = journey.vehicle_json
            f.attrs["track"] = journey.track_json
            f.attrs["dwell_fuel_kg"] = journey.dwell_fuel_kg
            f.attrs["dwell_energy_j"] = journey.dwell_energy_j
            f.attrs["dwell_aux_j"] = journey.dwell_aux_j
            f.attrs["fuel_density_kg_l"] = (np.nan if journey.fuel_density_kg_l is None
                                            else journey.fuel_density_kg_l)
            d = f.create_dataset("dwell_s", data=np.asarray(journey.dwell_s, dtype=np.float64))
            d.attrs["units"] = "s"
            for name, value in (("time_s", journey.time_s), ("distance_m", journey.distance_m),
                                ("energy_kwh", journey.energy_kwh)):
                f.attrs[name] = value
            if journey.fuel_l is not None:
                f.attrs["fuel_l"] = journey.fuel_l
            grp = f.create_group("sections")
            for s in journey.sections:
                g = grp.create_group(f"{s.index:04d}")
                g.attrs["origin"] = s.origin
                g.attrs["destination"] = s.destination
                for name in _SECTION_SCALARS:
                    g.attrs[name] = getattr(s, name)
                g.attrs["units"] = json.dumps(_SCALAR_UNITS)
                if s.trajectory is not None:
                    tg = g.create_group("trajectory")
                    tg.attrs["t_end_s"] = s.trajectory.t_end_s
                    tg.attrs["s_end_m"] = s.trajectory.s_end_m
                    fields = dict(TRAJECTORY_FIELDS)
                    fields.update({name: _OPTIONAL_FIELDS[name] for name in s.trajectory.optional_fields()})
                    for name, (_, unit) in fields.items():
                        ds = tg.create_dataset(name, data=getattr(s.trajectory, name), compression="gzip",
                                               compression_opts=4, shuffle=True)
                        ds.attrs["units"] = unit
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):  # h5py's message names the hidden temporary file, not the user's path
            raise path_error("write", path, exc, tmp) from None
        raise


def read_hdf5(path):
    """Read a journey written by :meth:`JourneyResult.to_hdf5`.

    Parameters
    ----------
    path : str or path
        The HDF5 file.

    Returns
    -------
    JourneyResult
    """
    import h5py

    path = os.fspath(path)
    if not os.path.exists(path):
        raise FastrailError(f"no such file: {path}")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise FastrailError(f"{path} is not a readable HDF5 file ({exc})") from None
    with f:
        if f.attrs.get("format") != _FORMAT:
            raise FastrailError(f"{path} is not a fastrail journey file (no format={_FORMAT!r} attribute)")
        try:
            density = float(f.attrs["fuel_density_kg_l"])
            sections = []
            for key in sorted(f["sections"].keys()):
                g = f["sections"][key]
                # files written before the electric fields keep their defaults
                kw = {name: g.attrs[name] for name in _SECTION_SCALARS if name in g.attrs}
                kw["index"] = int(kw["index"])
                kw["simulations"] = int(kw["simulations"])
                for name in kw:
                    if name not in ("index", "simulations"):
                        kw[name] = float(kw[name])
                traj = None
                if "trajectory" in g:
                    tg = g["trajectory"]
                    cols = {name: np.array(tg[name]) for name in TRAJECTORY_FIELDS}
                    cols.update({name: np.array(tg[name]) for name in _OPTIONAL_FIELDS if name in tg})
                    traj = Trajectory(**cols, t_end_s=float(tg.attrs["t_end_s"]),
                                      s_end_m=float(tg.attrs["s_end_m"]))
                sections.append(SectionResult(
                    origin=str(g.attrs["origin"]), destination=str(g.attrs["destination"]),
                    fuel_density_kg_l=None if np.isnan(density) else density, trajectory=traj, **kw))
            return JourneyResult(
                kind=str(f.attrs["kind"]), vehicle_name=str(f.attrs["vehicle_name"]),
                track_name=str(f.attrs["track_name"]), sections=tuple(sections),
                dwell_s=tuple(float(x) for x in f["dwell_s"][()]),
                dwell_fuel_kg=float(f.attrs["dwell_fuel_kg"]),
                dwell_energy_j=float(f.attrs["dwell_energy_j"]),
                dwell_aux_j=float(f.attrs.get("dwell_aux_j", 0.0)),
                fuel_density_kg_l=None if np.isnan(density) else density,
                settings=json.loads(f.attrs["settings"]), vehicle_json=str(f.attrs["vehicle"]),
                track_json=str(f.attrs["track"]),
            )
        except (KeyError, ValueError, TypeError) as exc:
            raise FastrailError(f"{path} is a damaged fastrail journey file ({exc})") from None

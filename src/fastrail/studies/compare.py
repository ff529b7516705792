"""Compare powertrains on one line: fuel or energy, time and CO2 of each vehicle's optimised journey.

Every vehicle runs its fuel-optimised journey (a hybrid: Hybrid 1, optimised on the hybrid). By
default all run the same running times -- the first vehicle's time-optimal times + ``reserve`` per
subsection, i.e. one timetable for all (``timing="first"``); ``timing="own"`` gives each vehicle its
own time-optimal times + reserve (a hybrid: its diesel's, as in the paper).

CO2 is from editable factors (defaults and sources below): diesel per litre burnt, electricity per
kWh drawn from the grid -- at the pantograph for a wire-fed vehicle, the battery's chemical energy
over the charging efficiency for a battery-electric one (charged at the termini).
"""

from dataclasses import dataclass

from .. import validation as val
from ..errors import FastrailError
from ..solve.inputs import as_settings, check_reserve, as_track, as_vehicle
from ..solve.api import optimise
from ..solve.journey import running_time_targets
from .first_run import FirstRun

# Well-to-wheel diesel: EN 16258 default for diesel with 5 % biofuel, 3.80 kg CO2e/kg, at 0.835 kg/l
# (EN 590) = 3.17 kg/l (tank-to-wheel 3.04 kg/kg = 2.54 kg/l; DEFRA's 2.63 kg/l). Well-to-wheel, so
# that it compares with the grid factor, which counts generation.
CO2_DIESEL_KG_L = 3.17
# German electricity mix 2023: 380 g CO2/kWh (Umweltbundesamt, "Entwicklung der spezifischen
# Treibhausgas-Emissionen des deutschen Strommix", as reported by Statista; 2022: 433 g/kWh).
CO2_GRID_KG_KWH = 0.380


@dataclass(frozen=True)
class ComparisonRow:
    """One vehicle's optimised journey in a comparison.

    Parameters
    ----------
    vehicle : str
        Vehicle name.
    kind : str
        Vehicle kind (``hydro-mechanic``, ``hybrid``, ``electric``, ``battery-electric``, ...).
    journey : JourneyResult
        The optimised journey.
    fuel_l : float
        Diesel burnt [l] (0 for electric traction).
    energy_kwh : float
        On-board energy: fuel energy (diesel), net pantograph energy (wire), net chemical battery
        energy (battery-electric) [kWh].
    grid_kwh : float
        Electricity drawn from the grid [kWh] (0 for diesel).
    time_s : float
        Journey time incl. dwell [s].
    co2_kg : float
        CO2 from the factors of the comparison [kg].
    """

    vehicle: str
    kind: str
    journey: object
    fuel_l: float
    energy_kwh: float
    grid_kwh: float
    time_s: float
    co2_kg: float


@dataclass(frozen=True)
class Comparison:
    """The rows of :func:`compare` and what they were computed with.

    Parameters
    ----------
    track : str
        Line name.
    rows : tuple of ComparisonRow
        One per vehicle, in the order given.
    timing : str
        ``"first"`` (the first vehicle's running times for all) or ``"own"``.
    reserve : float
        Running-time reserve [-].
    co2_diesel_kg_l : float
        CO2 per litre of diesel [kg/l].
    co2_grid_kg_kwh : float
        CO2 per kWh from the grid [kg/kWh].
    method : str
        Regime family of the optimisations (``SearchSettings.method``).
    """

    track: str
    rows: tuple
    timing: str
    reserve: float
    co2_diesel_kg_l: float
    co2_grid_kg_kwh: float
    method: str = "eco"

    def table(self):
        """The comparison as printable text."""
        basis = (f"running times: {self.rows[0].vehicle}'s time-optimal + {100 * self.reserve:g} % for every vehicle"
                 if self.timing == "first" else
                 f"running times: each vehicle's own time-optimal + {100 * self.reserve:g} %")
        out = [f"track {self.track}; fuel-optimised journeys ({self.method} regime family; hybrid: Hybrid 1); {basis}",
               f"CO2: diesel {self.co2_diesel_kg_l:g} kg/l, grid {self.co2_grid_kg_kwh:g} kg/kWh",
               f"{'vehicle':<16}{'kind':<18}{'fuel [l]':>10}{'energy [kWh]':>14}{'grid [kWh]':>12}{'time [s]':>10}"
               f"{'CO2 [kg]':>10}"]
        for r in self.rows:
            out.append(f"{r.vehicle:<16}{r.kind:<18}{r.fuel_l:>10.1f}{r.energy_kwh:>14.1f}{r.grid_kwh:>12.1f}"
                       f"{r.time_s:>10.0f}{r.co2_kg:>10.1f}")
        return "\n".join(out)

    def as_dicts(self):
        """The rows as plain dicts (no journey objects), e.g. for JSON."""
        return [{k: getattr(r, k) for k in ("vehicle", "kind", "fuel_l", "energy_kwh", "grid_kwh", "time_s", "co2_kg")}
                for r in self.rows]


def _row(vehicle, journey, co2_diesel, co2_grid):
    kind = getattr(vehicle, "kind", "")
    fuel_l = journey.fuel_l or 0.0
    energy = journey.energy_kwh
    if kind == "battery-electric":
        grid = energy / vehicle.charging_efficiency
    elif kind in ("electric", "simple", "tractive-effort"):
        grid = energy
    else:
        grid = 0.0
    return ComparisonRow(vehicle=vehicle.name, kind=kind, journey=journey, fuel_l=float(fuel_l), energy_kwh=float(energy),
                         grid_kwh=float(grid), time_s=journey.time_s,
                         co2_kg=float(fuel_l * co2_diesel + grid * co2_grid))


def _optimised(vehicle, track, reserve, n_jobs, times, settings):
    return optimise(vehicle, track, reserve=reserve, n_jobs=n_jobs, running_times_s=times, settings=settings)


def compare(track, vehicles, reserve=0.10, timing="first", co2_diesel_kg_l=CO2_DIESEL_KG_L,
            co2_grid_kg_kwh=CO2_GRID_KG_KWH, n_jobs=2, settings=None, braking=None, method=None):
    """Fuel-optimised journey of every vehicle on ``track``, with fuel, energy, time and CO2.

    Parameters
    ----------
    track : Track or str
        The line, or a built-in name / TOML path.
    vehicles : sequence of vehicles or str
        Vehicles, built-in names or TOML paths; the first sets the running times with ``timing="first"``.
    reserve : float
        Running-time reserve on the time-optimal times [-].
    timing : str
        ``"first"``: every vehicle runs the first vehicle's running times; ``"own"``: each its own.
    co2_diesel_kg_l : float
        CO2 per litre of diesel [kg/l] (default: well-to-wheel, EN 16258).
    co2_grid_kg_kwh : float
        CO2 per kWh drawn from the grid [kg/kWh] (default: German mix 2023, UBA).
    n_jobs : int
        Parallel threads of each optimisation.
    settings : SearchSettings, optional
        Tolerances and regime family of the searches (default ``SearchSettings()``: the eco family).
    braking, method : str, optional
        The braking method and regime family (``SearchSettings.choose``; None: the settings').

    Returns
    -------
    Comparison
    """
    track = as_track(track)
    vehicles = [as_vehicle(v) for v in vehicles]
    if not vehicles:
        raise FastrailError("vehicles: give at least one vehicle")
    reserve = check_reserve(reserve)
    if timing not in ("first", "own"):
        raise FastrailError(f"timing must be 'first' or 'own', got {timing!r}")
    co2_d = val.number("co2_diesel_kg_l", co2_diesel_kg_l, 0.0, 10.0)
    co2_g = val.number("co2_grid_kg_kwh", co2_grid_kg_kwh, 0.0, 5.0)
    # on a first run the vehicles' families compile in two processes at once (studies.first_run): the
    # other vehicles' step loops while this process runs the timetable, then the vehicles' searches
    first = FirstRun(n_jobs)
    if timing == "first":
        first.compile_step_loops(vehicles, track, here=[vehicles[0].timing_vehicle()])
    settings = as_settings(settings).choose(braking, method)
    times = running_time_targets(vehicles[0], track, reserve, settings=settings) if timing == "first" else None
    journeys = first.map_vehicles(_optimised, vehicles, track, reserve, n_jobs, times, settings)
    rows = [_row(veh, journey, co2_d, co2_g) for veh, journey in zip(vehicles, journeys)]
    return Comparison(track=track.name, rows=tuple(rows), timing=timing, reserve=reserve, co2_diesel_kg_l=co2_d,
                      co2_grid_kg_kwh=co2_g, method=settings.method)

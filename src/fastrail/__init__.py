"""fastrail: fuel-optimal driving of diesel (and hybrid) trains with a hydro-mechanic transmission.

Implements Leska et al., "Optimal Trajectory Planning for Standard and Hybrid Railway Vehicles
with a Hydro-Mechanic Transmission": a nonlinear 1 s-step powertrain model with the trajectory
planner inside the simulation, and per-subsection searches (bisection on the cruise end, golden
section on the desired-speed fraction) minimising fuel. The step loop and the searches are
compiled with Numba; subsections run in parallel on threads.

The package reads top to bottom as the data flows (see the README's development section):
``track`` and ``vehicles`` -> ``kernels`` -> ``solve`` -> ``results`` -> ``studies``, ``plot``, ``cli``.
"""

from . import io as io  # readers of other tools' formats, CSV and data-frame writers
from .errors import FastrailError, InfeasibleError, SimulationError
from .io.toml import load_track, load_vehicle
from .results import JourneyResult, SectionResult, Trajectory, read_hdf5
from .solve.allocation import TimeAllocation, allocate_time
from .solve.api import evaluate_section, optimise, time_optimal
from .solve.inputs import SearchSettings
from .studies.compare import Comparison, compare
from .studies.optimal_reference import DPGrid, format_gaps, optimal_reference, optimality_gaps
from .io.sweep_store import read_sweep
from .studies.sweep import SweepResult, sweep
from .track import Track
from .vehicles.components import Battery, Engine, Gearbox, MotorGenerator, TorqueConverter
from .vehicles.conventional import HydroMechanicVehicle, SimpleVehicle
from .vehicles.electric import BatteryElectricVehicle, DieselElectricVehicle, ElectricVehicle
from .vehicles.hybrid import HybridVehicle
from .vehicles.resistance import Davis, Sauthoff, Strahl, Wende
from .vehicles.maps import EfficiencyMap, EngineFuelMap
from .vehicles.tractive_effort import DieselTractiveEffortVehicle, TractiveEffortVehicle

__version__ = "0.1.0"

__all__ = [
    "Battery", "BatteryElectricVehicle", "Comparison", "DieselElectricVehicle",
    "DieselTractiveEffortVehicle", "DPGrid", "Davis", "EfficiencyMap",
    "ElectricVehicle", "Engine", "EngineFuelMap", "FastrailError", "Gearbox", "HybridVehicle", "HydroMechanicVehicle", "InfeasibleError",
    "JourneyResult", "MotorGenerator", "Sauthoff", "SearchSettings", "SectionResult", "SimpleVehicle",
    "SimulationError", "Strahl", "SweepResult", "TimeAllocation", "TorqueConverter", "Track", "Trajectory",
    "TractiveEffortVehicle", "Wende", "allocate_time", "compare", "evaluate_section", "format_gaps",
    "load_track", "load_vehicle", "optimal_reference", "optimality_gaps", "optimise", "read_hdf5", "read_sweep",
    "sweep", "time_optimal",
]

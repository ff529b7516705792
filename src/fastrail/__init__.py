"""fastrail: fuel-optimal driving of diesel (and hybrid) trains with a hydro-mechanic transmission.

Implements Leska et al., "Optimal Trajectory Planning for Standard and Hybrid Railway Vehicles
with a Hydro-Mechanic Transmission": a nonlinear 1 s-step powertrain model with the trajectory
planner inside the simulation, and per-subsection searches (bisection on the cruise end, golden
section on the desired-speed fraction) minimising fuel. The step loop and the searches are
compiled with Numba; subsections run in parallel with joblib.
"""

from .errors import FastrailError, InfeasibleError, SimulationError
from .electric import BatteryElectricVehicle, DieselElectricVehicle, ElectricVehicle
from .optimise import SearchSettings, evaluate_section, optimise, time_optimal
from .allocation import TimeAllocation, allocate_time
from .optimal_reference import DPGrid, format_gaps, optimal_reference, optimality_gaps
from .hybrid import Battery, HybridVehicle, MotorGenerator
from .results import JourneyResult, SectionResult, Trajectory, read_hdf5
from .sweep import SweepResult, read_sweep, sweep
from .track import Track, load_track
from .compare import Comparison, compare
from .tractive_effort import TractiveEffortVehicle
from . import io  # readers of other tools' formats, CSV and data-frame writers
from .vehicle import Engine, Gearbox, HydroMechanicVehicle, SimpleVehicle, TorqueConverter, load_vehicle

__version__ = "0.1.0"

__all__ = [
    "Battery", "BatteryElectricVehicle", "Comparison", "DieselElectricVehicle", "DPGrid", "ElectricVehicle",
    "Engine", "FastrailError", "Gearbox", "HybridVehicle", "HydroMechanicVehicle", "TimeAllocation",
    "TractiveEffortVehicle", "allocate_time", "compare",
    "InfeasibleError", "JourneyResult", "MotorGenerator", "SearchSettings", "SectionResult", "SimpleVehicle",
    "SimulationError", "SweepResult", "TorqueConverter", "Track", "Trajectory", "evaluate_section",
    "format_gaps", "load_track", "load_vehicle", "optimal_reference", "optimality_gaps", "optimise", "read_hdf5", "read_sweep", "sweep", "time_optimal",
]

"""Vehicles as frozen, validated data: the powertrain components and every vehicle kind.

Nothing here runs a simulation; ``fastrail.kernels.pack`` turns a vehicle into kernel parameters.
"""

from .base import Vehicle, VehicleKind
from .components import Battery, Engine, Gearbox, MotorGenerator, TorqueConverter
from .conventional import HydroMechanicVehicle, SimpleVehicle
from .electric import BatteryElectricVehicle, DieselElectricVehicle, ElectricVehicle
from .hybrid import HybridVehicle

__all__ = ["Battery", "BatteryElectricVehicle", "DieselElectricVehicle", "ElectricVehicle", "Engine", "Gearbox",
           "HybridVehicle", "HydroMechanicVehicle", "MotorGenerator", "SimpleVehicle", "TorqueConverter", "Vehicle",
           "VehicleKind"]

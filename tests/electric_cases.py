"""Electric test vehicles shared by the electric test files (small, hand-made, every value explicit)."""

import dataclasses

import numpy as np

import fastrail
from fastrail.vehicles.electric import BatteryElectricVehicle, DieselElectricVehicle, ElectricVehicle


def electric_vehicle(**changes):
    kw = dict(mass_kg=100e3, rot_factor=1.06, force_max_n=150e3, power_max_w=1.7e6, efficiency=0.85,
              regen_efficiency=0.8, regen_force_max_n=100e3, regen_power_max_w=1.2e6, brake_decel_m_s2=0.9,
              davis_a_n=1500.0, davis_b_n_s_m=30.0, davis_c_n_s2_m2=6.0, aux_power_w=60e3, speed_max_m_s=44.0)
    kw.update(changes)
    return ElectricVehicle(**kw)


def battery(**changes):
    hyb = fastrail.load_vehicle("vt642-hybrid").battery
    ocv = np.array(hyb.ocv_v) * 700.0 / float(np.interp(0.5, hyb.ocv_soc, hyb.ocv_v))
    kw = dict(capacity_wh=500e3, nominal_voltage_v=700.0, ocv_soc=hyb.ocv_soc, ocv_v=tuple(ocv), resistance_ohm=0.02,
              soc_min=0.1, soc_max=0.95, soc_start=0.9, power_charge_max_w=0.8e6, power_discharge_max_w=2.0e6,
              current_charge_max_a=1200.0, current_discharge_max_a=3000.0)
    kw.update(changes)
    return fastrail.Battery(**kw)


def battery_electric(traction=None, **battery_changes):
    return BatteryElectricVehicle(traction=traction or electric_vehicle(), battery=battery(**battery_changes))


def diesel_electric(**changes):
    kw = dict(mass_kg=100e3, rot_factor=1.06, force_max_n=150e3, power_max_w=1.0e6, efficiency=0.85,
              engine=fastrail.load_vehicle("vt642").engine, n_engines=2, generator_efficiency=0.95,
              brake_decel_m_s2=0.9, davis_a_n=1500.0, davis_b_n_s_m=30.0, davis_c_n_s2_m2=6.0, aux_power_w=30e3,
              speed_max_m_s=33.0)
    kw.update(changes)
    return DieselElectricVehicle(**kw)


def with_changes(obj, **changes):
    return dataclasses.replace(obj, **changes)

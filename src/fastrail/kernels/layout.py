"""Index constants of the trajectory record (one row per quantity, one column per 1 s step).

The vehicle's parameters travel in named records (``kernels.params``), not here. Module-level ints
are compile-time constants for Numba.
"""

# --- trajectory record rows (one column per 1 s step; values at the step start unless noted)
REC_T = 0  # time since departure [s]
REC_S = 1  # position from the departure station [m]
REC_V = 2  # speed [m/s]
REC_A = 3  # mean acceleration over the step, dv/dt [m/s^2]
REC_GEAR = 4  # gear (1-based, 0 for the simple vehicle)
REC_REGIME = 5  # regime at the step start
REC_W_ENG = 6  # engine speed in the traction part of the step (idle otherwise) [rad/s]
REC_T_ENG = 7  # engine torque, incl. auxiliaries [N m]
REC_FUEL_RATE = 8  # mean fuel rate of the whole vehicle over the step [kg/s] (simple: [W])
REC_F_TRAC = 9  # traction work of the step / distance of the step [N]
REC_F_BRAKE = 10  # braking work of the step / distance of the step [N]
REC_DT = 11  # duration of the step [s] (< 1 in the arrival step)
REC_F_RES = 12  # resistance work of the step / distance of the step [N]
REC_F_GRAD = 13  # gradient work of the step / distance of the step [N]
REC_SOC = 14  # state of charge at the step start [-]
REC_MODE = 15  # hybrid operating mode 1-6 of the first phase (0 for other vehicles)
REC_P_MG = 16  # mean M/G mechanical power over the step, > 0 motoring [W]
REC_P_MG_EL = 17  # mean M/G electrical power (terminals) [W]
REC_P_DC = 18  # mean converter DC-side power [W]
REC_P_BATT = 19  # mean battery terminal power, > 0 discharging [W]
REC_I_BATT = 20  # mean battery current, > 0 discharging [A]
REC_P_CHEM = 21  # mean U_oc * I (chemical power) [W]
REC_P_SUPPLY = 22  # electric traction: mean net electrical power drawn from the supply (wire, battery
#                    terminals or generator), > 0 drawing [W]
REC_F_REGEN = 23  # electric traction: electric-brake work at the wheel of the step / distance of the step [N]
NREC = 24

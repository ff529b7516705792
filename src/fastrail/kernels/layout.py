"""Index constants of the flat vehicle-parameter array ``vp`` and of the trajectory record.

``vp`` holds every scalar of a vehicle in SI units; tables travel as separate arrays (see
``fastrail.kernels.pack``). Module-level ints are compile-time constants for Numba.
"""

# --- common to every vehicle kind
KIND = 0
MASS = 1  # vehicle mass [kg]
ROT = 2  # rotating-mass factor k1 [-]
NUNITS = 3  # propulsion units (one simulated, forces divided, fuel multiplied)
FADH = 4  # traction force cap of the whole vehicle (adhesion) [N]
AMAX = 5  # comfort limit on |a| in traction [m/s^2]
BDEC = 6  # braking deceleration of the planner [m/s^2]
VMAX = 7  # maximum physically possible speed, v_d = p_va * VMAX [m/s]
R0 = 8  # resistance: F_res = R0*cos(atan(grade)) + R1*v + R2*v^2 [N]
R1 = 9
R2 = 10
GRAV = 11  # gravitational acceleration [m/s^2]
# --- simple vehicle
FCAP = 12  # traction force cap [N]
PCAP = 13  # wheel power cap [W]
EFF = 14  # traction efficiency, energy = wheel work / EFF [-]
REGEN = 15  # share of the braking work at the wheel credited back [-]
# --- hydro-mechanic diesel vehicle (per propulsion unit)
WHEEL_R = 16  # wheel radius [m]
AXLE_I = 17  # axle-gear ratio [-]
AXLE_ETA = 18  # axle-gear efficiency [-]
PAUX = 19  # constant auxiliary power P_aux,c per engine [W]
PM = 20  # load-dependent cooling share p_m of eq. (1) [-]
W_IDLE = 21  # idle speed [rad/s]
W_MAX = 22  # maximum engine speed [rad/s]
T_IN_MAX = 23  # gearbox input torque limit [N m]
FUEL_K = 24  # fuel mass per indicated energy, 1/(eta_ind * H_u) [kg/J]
FRIC0 = 25  # friction power P_fric = (FRIC0 + FRIC1*w)*w [W]
FRIC1 = 26
NGEARS = 27
W_LOCK = 28  # turbine speed above which the converter is locked in first gear [rad/s]
UP_PART = 29  # upshift input speed at zero load [rad/s]
UP_FULL = 30  # upshift input speed at full load [rad/s]
DN_PART = 31  # downshift input speed at zero load [rad/s]
DN_FULL = 32  # downshift input speed at full load [rad/s]
NU_CAP = 33  # largest converter speed ratio in the converter tables [-]
TQ_INV_DX = 34  # 1 / grid step of the full-load torque table over engine speed (grid starts at 0)
CT_INV_DX = 35  # 1 / grid step of the converter's max turbine torque table over turbine speed
CY_INV_DX = 36  # 1 / grid step of the converter inversion tables over y = w_t / sqrt(T_t)
# --- parallel hybrid (per propulsion unit); HYB = 0 leaves the diesel step untouched
HYB = 40  # 1: M/G and battery active
MG_TMAX = 41  # M/G torque limit, both directions [N m]
MG_PMAX = 42  # M/G power limit, both directions [W]
MG_WMAX = 43  # M/G maximum speed [rad/s]
MG_KCU = 44  # M/G copper loss per torque^2 [W / (N m)^2]
MG_KFE = 45  # M/G iron loss per speed [W s]
MG_P0 = 46  # M/G constant loss [W]
CONV_ETA = 47  # current converter efficiency [-]
C1_ETA = 48  # clutch C1 (engine) efficiency [-]
C2_ETA = 49  # clutch C2 (M/G) efficiency [-]
B_Q = 50  # battery charge capacity [A s]
B_R = 51  # battery internal resistance [ohm]
SOC_MIN = 52
SOC_MAX = 53
B_PCH = 54  # battery charge power limit [W]
B_PDIS = 55  # battery discharge power limit [W]
B_ICH = 56  # battery charge current limit [A]
B_IDIS = 57  # battery discharge current limit [A]
P_AUX_EL = 58  # electrical auxiliaries p_el * P_aux,c, from the battery [W] (PAUX holds the rest)
OCV_INV_DX = 59  # 1 / grid step of the open-circuit voltage table over SOC
HYB_STRATEGY = 60  # energy management in traction: 0 the paper's constant split x (eq. 9), 1 ECMS
# ECMS equivalence factor at x = 0 [kg of fuel per J of chemical battery energy]: the engine's
# marginal fuel per J of shaft power, FUEL_K / (C1_ETA (1 - PM)); x maps to s = ECMS_S0 * 8**(-x)
ECMS_S0 = 61
# --- electric traction of the simple kind (ElectricVehicle, DieselElectricVehicle, BatteryElectricVehicle);
# the SimpleVehicle leaves these at their neutral values (no regen caps, no auxiliaries, wire supply)
RG_FCAP = 64  # electric (regenerative) brake force cap at the wheel [N]; inf: no cap beyond the braking force
RG_PCAP = 65  # electric brake power cap at the wheel [W]; inf: none
AUX_EL = 66  # electrical auxiliaries drawn from the supply all the time [W]
EL_SRC = 67  # supply: 0 wire (pantograph), 1 battery, 2 diesel generator set
GEN_ETA = 68  # generator efficiency of the diesel generator set [-]
DE_INV_DX = 69  # 1 / grid step of the generator set's fuel table over electrical power [1/W]
NVP = 96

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

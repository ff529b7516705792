"""Integer codes shared by the kernels, the reference simulator and the results.

They are plain module-level ints so that Numba folds them into the compiled code as constants.
"""

# vehicle kinds
KIND_SIMPLE = 0
KIND_HYDRO = 1

# supply of the simple kind's electric traction (kernels.params.Drive.supply)
SRC_WIRE = 0
SRC_BATTERY = 1
SRC_GENSET = 2

# planner regimes (paper Sec. II-B, Fig. 3); STAND is used for dwell rows only
STAND = 0
ACCEL = 1
CRUISE = 2
COAST = 3
BRAKE = 4
REGIME_NAMES = {STAND: "stand", ACCEL: "accelerate", CRUISE: "cruise", COAST: "coast", BRAKE: "brake"}

# simulation status
OK = 0
STEP_CAP = 1  # the step cap was reached before the stop
STALL = 2  # standing and unable to move off (gradient too steep)
OVERRUN = 3  # ran past the stop (would be a planner bug; reported, never returned as a result)
BRAKE_WEAK = 4  # braking curves ("curve" method): the brake cannot hold a descent below its limit
STATUS_NAMES = {OK: "ok", STEP_CAP: "step cap reached", STALL: "stalled (cannot move off)",
                OVERRUN: "ran past the stop", BRAKE_WEAK: "the brake cannot hold a descent below its limit"}

# search status
SEARCH_OK = 0
SEARCH_INFEASIBLE = 1  # the target time cannot be met (below the time-optimal time)
SEARCH_EARLY = 2  # even coasting at once arrives before the target time (above the slowest run searched)
SEARCH_SIM_FAILED = 3
SEARCH_SOC_LOW = 4  # even the most charging (x = -1) leaves the battery below its starting SOC
SEARCH_SOC_HIGH = 5  # even pure M/G drive (x = 1) leaves the battery above its starting SOC
SEARCH_SOC_JUMP = 6  # the final SOC jumps across the starting SOC: no x balances it to soc_tol
SEARCH_TIME_JUMP = 7  # the running time jumps across the target: no (p_va, s_cr) the searches reach meets it
# internal: the paper's search found no candidate that meets the time; the fallbacks take over
# (kernels.search.optimise_section_fallback); never returned by optimise_section, nor by
# optimise_braking unless called with fallback=None
SEARCH_NO_CANDIDATE = 8

import numpy as np
import pytest

import fastrail
from fastrail.track import KMH


@pytest.fixture(scope="session")
def vt642():
    return fastrail.load_vehicle("vt642")


@pytest.fixture(scope="session")
def maintalbahn():
    return fastrail.load_track("maintalbahn")


@pytest.fixture(scope="session")
def time_optimal_journey(vt642, maintalbahn):
    return fastrail.time_optimal(vt642, maintalbahn, method="paper")


@pytest.fixture(scope="session")
def optimised_journey(vt642, maintalbahn):
    return fastrail.optimise(vt642, maintalbahn, reserve=0.10, n_jobs=1, method="paper")


def simple_vehicle(**changes):
    kw = dict(mass_kg=80000.0, rot_factor=1.06, force_max_n=90000.0, power_max_w=600e3,
              brake_decel_m_s2=0.8, davis_a_n=1500.0, davis_b_n_s_m=30.0, davis_c_n_s2_m2=5.0,
              efficiency=0.85, regen_fraction=0.0, speed_max_m_s=40.0)
    kw.update(changes)
    return fastrail.SimpleVehicle(**kw)


@pytest.fixture(scope="session")
def simple():
    return simple_vehicle()


def line(length_m, limit_kmh=120.0, gradients=(), extra_limits=None):
    """A single-run test line of one subsection."""
    limits = extra_limits or [(0.0, length_m, limit_kmh * KMH)]
    return fastrail.Track(stations_m=[0.0, length_m], speed_limits=limits, gradients=gradients,
                          return_journey=False)


@pytest.fixture(scope="session")
def graded_line():
    """Two subsections with climbs, descents and a lower limit in the middle."""
    return fastrail.Track(
        stations_m=[0.0, 4000.0, 9000.0],
        speed_limits=[(0.0, 1500.0, 100 * KMH), (1500.0, 2500.0, 60 * KMH), (2500.0, 9000.0, 110 * KMH)],
        gradients=[(500.0, 2000.0, 0.012), (2500.0, 3500.0, -0.015), (5000.0, 8000.0, 0.02)],
        dwell_s=[0.0, 30.0, 0.0], return_journey=True, speed_limits_back=None,
    )


def np_close(a, b, rtol):
    return np.isclose(a, b, rtol=rtol, atol=0.0)

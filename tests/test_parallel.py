"""One code path for any n_jobs: identical results, in subsection order."""

import numpy as np

import fastrail


def fingerprint(j):
    return [(s.index, s.p_va, s.s_cr_m, s.time_s, s.fuel_kg) for s in j.sections]


def test_n_jobs_gives_bitwise_identical_results(vt642, maintalbahn, optimised_journey):
    two = fastrail.optimise(vt642, maintalbahn, reserve=0.10, n_jobs=2, method="paper")
    assert fingerprint(two) == fingerprint(optimised_journey)
    assert [s.index for s in two.sections] == list(range(26))
    for a, b in zip(two.sections, optimised_journey.sections):
        np.testing.assert_array_equal(a.trajectory.v_m_s, b.trajectory.v_m_s)


def test_run_to_run_identical(vt642, maintalbahn, optimised_journey):
    again = fastrail.optimise(vt642, maintalbahn, reserve=0.10, n_jobs=1, method="paper")
    assert fingerprint(again) == fingerprint(optimised_journey)


def _rows(chunk, fail_at):
    # like a worker: one row per item, its index first
    if any(i == fail_at for i, _ in chunk):
        raise fastrail.FastrailError(f"item {fail_at} failed")
    return [(i, 2 * x) for i, x in chunk]


def test_run_parallel_keeps_item_order_for_any_thread_count():
    from fastrail.solve.sections import run_parallel

    items = [(i, float(i)) for i in reversed(range(9))]
    want = [(i, 2.0 * i) for i in range(9)]
    for n_jobs in (1, 2, 3, -1):
        assert run_parallel(_rows, items, n_jobs, None) == want
    assert run_parallel(_rows, [], 2, None) == []


def test_an_error_in_one_thread_is_the_error_of_the_call():
    import pytest

    from fastrail.solve.sections import run_parallel

    with pytest.raises(fastrail.FastrailError, match="item 4 failed"):
        run_parallel(_rows, [(i, 1.0) for i in range(9)], 2, 4)

"""Figures (headless, Agg): journeys and subsections, diesel and hybrid, from memory and from HDF5,
the CLI's ``plot`` and ``paper --figures``, and the errors."""

import subprocess
import sys

import matplotlib
import numpy as np
import pytest

import fastrail
from fastrail import FastrailError
from fastrail import plot as fp
from fastrail.cli import main
from fastrail.kernels.codes import REGIME_NAMES
from fastrail.track import KMH

matplotlib.use("Agg")

PNG = b"\x89PNG\r\n\x1a\n"
PAPER_PNGS = ["fig10_hybrid_2.png", "fig5_diesel.png", "fig8_hybrid_time_optimal.png", "fig9_hybrid_1.png"]


def assert_png(path, min_bytes=10_000):
    data = path.read_bytes()
    assert data[:8] == PNG and len(data) >= min_bytes, f"{path} is not a proper PNG ({len(data)} bytes)"


def panel_labels(fig):
    return [ax.get_ylabel() for ax in fig.axes]


@pytest.fixture(scope="module")
def hybrid_runs(maintalbahn):
    h = fastrail.load_vehicle("vt642-hybrid")
    return fastrail.time_optimal(h, maintalbahn, method="paper"), fastrail.optimise(h, maintalbahn, n_jobs=1, method="paper")


def test_diesel_journey_with_reference(tmp_path, optimised_journey, time_optimal_journey, maintalbahn):
    out = tmp_path / "journey.png"
    fig = fp.plot_journey(optimised_journey, reference=time_optimal_journey, out=out)
    assert_png(out, 50_000)
    assert panel_labels(fig) == ["speed [km/h]", "gear [-]", "engine [rpm]", "fuel [l/h]"]
    speed = fig.axes[0]
    # the limits are shaded up to the line maximum; the distance axis spans the journey in km
    shade = speed.collections[0].get_paths()[0].vertices
    assert shade[:, 1].max() == pytest.approx(120.0)
    assert speed.get_xlim() == pytest.approx((0.0, maintalbahn.journey_length_m / 1e3))
    # the run coloured by regime and the reference overlaid; the legend names both
    legend = [t.get_text() for t in speed.get_legend().get_texts()]
    assert legend[0] == "speed limit" and "time-optimal" in legend
    assert any(REGIME_NAMES[3] in t for t in legend)  # the optimised run coasts
    assert "vt642 on maintalbahn" in fig.get_suptitle()


def test_one_subsection_in_metres(tmp_path, optimised_journey, time_optimal_journey, maintalbahn):
    out = tmp_path / "s4.png"
    fig = fp.plot_journey(optimised_journey, reference=time_optimal_journey, section=4, out=out)
    assert_png(out)
    sec = maintalbahn.sections[4]
    assert fig.axes[-1].get_xlabel() == "distance [m]"
    assert fig.axes[0].get_xlim() == pytest.approx((0.0, sec.length_m), abs=1e-6)
    assert f"{sec.origin} -> {sec.destination}" in fig.get_suptitle()


def test_speed_only_from_a_section_result(tmp_path, optimised_journey, maintalbahn):
    sec = optimised_journey.sections[3]
    fig = fp.plot_speed(sec, out=tmp_path / "a.png")  # no line data: no shading
    assert len(fig.axes[0].collections) == 1
    fig = fp.plot_speed(sec, track=maintalbahn, out=tmp_path / "b.png")
    assert len(fig.axes[0].collections) == 2
    assert_png(tmp_path / "b.png")
    with pytest.raises(FastrailError, match="section= selects"):
        fp.plot_speed(sec, section=3)
    # into the caller's own axes: the title goes over those axes only
    from matplotlib.figure import Figure

    own = Figure(figsize=(10, 6))
    top, bottom = own.subplots(2, 1)
    assert fp.plot_speed(optimised_journey, section=3, ax=bottom, title="mine") is own
    assert bottom.get_title() == "mine" and own.get_suptitle() == "" and len(top.collections) == 0
    fp.fuel_vs_reserve([0.1, 0.2], [60.0, 55.0], ax=top)
    own.savefig(tmp_path / "own.png")
    assert_png(tmp_path / "own.png")


def test_hybrid_panels_and_hdf5_round_trip(tmp_path, hybrid_runs):
    fastest, h1 = hybrid_runs
    fig = fp.plot_journey(h1, reference=fastest, out=tmp_path / "h.png")
    assert_png(tmp_path / "h.png", 50_000)
    assert panel_labels(fig)[-2:] == ["SOC [-]", "M/G per unit [kW]"]
    # from a saved file: the limits come from the stored line data, nothing is re-run
    h1.to_hdf5(tmp_path / "h1.h5")
    back = fastrail.read_hdf5(tmp_path / "h1.h5")
    fig = fp.plot_journey(back, section=2, panels=("speed", "soc", "battery_power", "mode"),
                          out=tmp_path / "h2.png")
    assert_png(tmp_path / "h2.png")
    assert len(fig.axes) == 4
    # the time-optimal hybrid run is purely diesel-driven: no SOC to draw
    with pytest.raises(FastrailError, match="needs a hybrid run"):
        fp.plot_journey(fastest, panels=("speed", "soc"))


def test_limit_pieces_rebuilt_from_the_result(tmp_path, optimised_journey, maintalbahn):
    optimised_journey.to_hdf5(tmp_path / "r.h5")
    back = fastrail.read_hdf5(tmp_path / "r.h5")
    line = fp.track_from_result(back)
    assert line.name == "maintalbahn" and len(line.sections) == len(maintalbahn.sections)
    for k in (0, 5, 13, 25):
        x, v = fp.limit_pieces(back, section=k)
        sec = maintalbahn.sections[k]
        np.testing.assert_array_equal(x[:-1], sec.limit_x_m)
        np.testing.assert_array_equal(v[:-1], sec.limit_v_m_s)
        assert x[-1] == pytest.approx(sec.length_m)
    x, v = fp.limit_pieces(back)
    assert x[0] == 0.0 and x[-1] == pytest.approx(maintalbahn.journey_length_m)
    assert np.all(np.diff(x) >= 0.0) and v.max() == pytest.approx(120 * KMH)
    # the Kleinwallstadt turnout (60 km/h) is in the back direction only
    x_back, v_back = fp.limit_pieces(back, section=21)
    assert 60 * KMH in v_back
    with pytest.raises(FastrailError, match="no line data"):
        fp.track_from_result("{}")


def test_simple_vehicle_on_own_line(tmp_path, simple, graded_line):
    res = fastrail.optimise(simple, graded_line, n_jobs=1, method="paper")
    fig = fp.plot_journey(res, out=tmp_path / "simple.png")
    assert panel_labels(fig) == ["speed [km/h]", "power [kW]"]
    assert "kWh" in fig.get_suptitle()
    assert fp.fuel_vs_reserve([0.1], [res]).axes[0].get_ylabel() == "energy [kWh]"
    with pytest.raises(FastrailError, match="does not match"):
        fp.plot_speed(res, track="maintalbahn")


def test_fuel_vs_reserve(tmp_path, optimised_journey):
    fig = fp.fuel_vs_reserve([0.2, 0.05, 0.1], [55.0, 70.0, 63.0], out=tmp_path / "f.png")
    assert_png(tmp_path / "f.png")
    x, y = fig.axes[0].lines[0].get_data()
    np.testing.assert_allclose(x, [5.0, 10.0, 20.0])
    np.testing.assert_allclose(y, [70.0, 63.0, 55.0])
    fig = fp.fuel_vs_reserve([0.1, 0.2], {"diesel": [optimised_journey, 60.0], "hybrid": [55.0, 50.0]})
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["diesel", "hybrid"]
    assert fig.axes[0].lines[0].get_data()[1][0] == pytest.approx(optimised_journey.fuel_l)
    with pytest.raises(FastrailError, match="2 values for 3 reserves"):
        fp.fuel_vs_reserve([0.1, 0.2, 0.3], [1.0, 2.0])
    with pytest.raises(FastrailError, match="reserves"):
        fp.fuel_vs_reserve([-0.1], [1.0])


def test_bad_requests(optimised_journey, simple, graded_line):
    with pytest.raises(FastrailError, match="unknown panel 'torque'"):
        fp.plot_journey(optimised_journey, panels=("speed", "torque"))
    with pytest.raises(FastrailError, match="section = 26 is outside"):
        fp.plot_speed(optimised_journey, section=26)
    other = fastrail.time_optimal(simple, graded_line, method="paper")
    with pytest.raises(FastrailError, match="same line"):
        fp.plot_speed(optimised_journey, reference=other)
    with pytest.raises(FastrailError, match="JourneyResult or SectionResult"):
        fp.plot_speed("results.h5")


def test_missing_matplotlib_is_a_clear_error(monkeypatch, optimised_journey):
    for mod in ("matplotlib.figure", "matplotlib.collections", "matplotlib.patches"):
        monkeypatch.setitem(sys.modules, mod, None)
    with pytest.raises(FastrailError, match=r'pip install "fastrail\[plot\]"'):
        fp.plot_speed(optimised_journey)


def test_import_fastrail_needs_no_matplotlib():
    code = "import sys, fastrail, fastrail.plot, fastrail.cli; print('matplotlib' in sys.modules)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"


def test_cli_plot_from_saved_file(tmp_path, capsys):
    h5 = tmp_path / "results.h5"
    assert main(["optimise", "--jobs", "1", "--out", str(h5)]) == 0
    capsys.readouterr()
    assert main(["plot", str(h5)]) == 0
    assert "figure written to" in capsys.readouterr().out
    assert_png(tmp_path / "results.png", 50_000)
    out = tmp_path / "s7.png"
    assert main(["plot", str(h5), "--section", "7", "--out", str(out), "--reference", str(h5)]) == 0
    assert_png(out)
    assert main(["plot", str(h5), "--section", "3"]) == 0
    assert_png(tmp_path / "results-s3.png")
    capsys.readouterr()
    assert main(["plot", str(tmp_path / "missing.h5")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["plot", str(h5), "--section", "40"]) == 2
    assert "section = 40 is outside" in capsys.readouterr().err


def test_cli_paper_figures(tmp_path, capsys):
    folder = tmp_path / "figures"
    assert main(["paper", "--jobs", "1", "--figures", str(folder)]) == 0
    assert capsys.readouterr().out.count("figure written to") == 4
    assert sorted(p.name for p in folder.iterdir()) == PAPER_PNGS
    for p in folder.iterdir():
        assert_png(p, 50_000)

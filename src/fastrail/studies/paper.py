"""The paper's published figures and the tables that put fastrail's results next to them."""

# Table I of the paper (standard diesel railway vehicle)
PAPER_TABLE_I = {
    "time-optimal": {"distance_m": 74338, "time_s": 4709, "fuel_l": 96.0, "saving_pct": 0.0},
    "fuel-optimised": {"distance_m": 74338, "time_s": 5146, "fuel_l": 59.9, "saving_pct": 37.6},
}


def _row(label, distance_m, time_s, fuel_l, saving):
    return f"{label:<22}{distance_m:>10.0f}{time_s:>10.0f}{fuel_l:>10.1f}{saving:>12.1f}"


def table_i(fastest, optimised, with_paper=True):
    """Table I as text: ours, and the paper's values next to them."""
    head = f"{'':<22}{'s_f [m]':>10}{'t_f [s]':>10}{'V [l]':>10}{'saving [%]':>12}"
    lines = ["Table I - standard diesel railway vehicle", head]
    ours = [("time-optimal", fastest, 0.0),
            ("fuel-optimised", optimised, optimised.saving_vs(fastest))]
    for key, res, saving in ours:
        lines.append(_row(f"{key} (fastrail)", res.distance_m, res.time_s, res.fuel_l, saving))
        if with_paper:
            p = PAPER_TABLE_I[key]
            lines.append(_row(f"{key} (paper)", p["distance_m"], p["time_s"], p["fuel_l"], p["saving_pct"]))
    return "\n".join(lines)


def table_i_json(fastest, optimised):
    return {
        "time-optimal": {"fastrail": fastest.summary(), "paper": PAPER_TABLE_I["time-optimal"]},
        "fuel-optimised": {"fastrail": {**optimised.summary(), "saving_pct": optimised.saving_vs(fastest)},
                           "paper": PAPER_TABLE_I["fuel-optimised"]},
    }


# Table II of the paper (hybrid railway vehicle) and the figures of Sec. III-B
PAPER_TABLE_II = {
    "diesel": {"distance_m": 74338, "time_s": 5146, "fuel_l": 59.9, "saving_pct": 0.0},
    "hybrid-1": {"distance_m": 74338, "time_s": 5146, "fuel_l": 48.9, "saving_pct": 18.4,
                 "braking_energy_wheel_kwh": 107.0, "recuperated_pct": 44.0},
    "hybrid-2": {"distance_m": 74338, "time_s": 5146, "fuel_l": 44.5, "saving_pct": 25.7,
                 "braking_energy_wheel_kwh": 116.0, "recuperated_pct": 69.0},
    "hybrid-time-optimal": {"distance_m": 74338, "time_s": 4737, "fuel_l": 97.6},
}


def _row2(label, res, saving, ebr=None, rec=None):
    extra = f"{ebr:>10.0f}{rec:>8.0f}" if ebr is not None else f"{'':>10}{'':>8}"
    return f"{label:<28}{res['distance_m']:>8.0f}{res['time_s']:>8.0f}{res['fuel_l']:>8.1f}{saving:>11.1f}{extra}"


def _d(journey):
    return {"distance_m": journey.distance_m, "time_s": journey.time_s, "fuel_l": journey.fuel_l}


def table_ii(diesel_opt, hyb_fast, hyb1, hyb2, with_paper=True):
    """Table II as text, with the hybrid time-optimal run and the braking/recuperation figures."""
    head = (f"{'':<28}{'s_f [m]':>8}{'t_f [s]':>8}{'V [l]':>8}{'saving [%]':>11}"
            f"{'E_br[kWh]':>10}{'rec[%]':>8}")
    lines = ["Table II - hybrid railway vehicle (savings against the fuel-optimised diesel)", head]
    p = PAPER_TABLE_II
    lines.append(_row2("diesel (fastrail)", _d(diesel_opt), 0.0))
    if with_paper:
        lines.append(_row2("diesel (paper)", p["diesel"], 0.0))
    for key, j in (("hybrid-1", hyb1), ("hybrid-2", hyb2)):
        lines.append(_row2(f"{key} (fastrail)", _d(j), j.saving_vs(diesel_opt), j.braking_energy_wheel_kwh,
                           100 * j.recuperated_fraction))
        if with_paper:
            lines.append(_row2(f"{key} (paper)", p[key], p[key]["saving_pct"], p[key]["braking_energy_wheel_kwh"],
                               p[key]["recuperated_pct"]))
    lines.append(f"hybrid time-optimal, purely diesel-driven: fastrail {hyb_fast.time_s:.0f} s, {hyb_fast.fuel_l:.1f} l"
                 + (f"; paper {p['hybrid-time-optimal']['time_s']} s, {p['hybrid-time-optimal']['fuel_l']} l"
                    if with_paper else ""))
    return "\n".join(lines)


def table_ii_json(diesel_opt, hyb_fast, hyb1, hyb2):
    out = {"hybrid-time-optimal": {"fastrail": hyb_fast.summary(), "paper": PAPER_TABLE_II["hybrid-time-optimal"]}}
    out["diesel"] = {"fastrail": diesel_opt.summary(), "paper": PAPER_TABLE_II["diesel"]}
    for key, j in (("hybrid-1", hyb1), ("hybrid-2", hyb2)):
        out[key] = {"fastrail": {**j.summary(), "saving_pct": j.saving_vs(diesel_opt),
                                 "recuperated_pct": 100 * j.recuperated_fraction},
                    "paper": PAPER_TABLE_II[key]}
    return out


def beyond_rows_text(rows):
    """'Beyond the paper' as text: (label, journey, baseline journey, note) rows, the saving of
    each against its baseline (the paper's method on the same vehicle)."""
    head = f"{'':<44}{'t_f [s]':>8}{'V [l]':>8}{'vs paper method [%]':>21}"
    lines = ["Beyond the paper - same line, same total running time", head]
    for label, j, base, note in rows:
        saving = j.saving_vs(base) if base is not None else 0.0
        lines.append(f"{label:<44}{j.time_s:>8.0f}{j.fuel_l:>8.1f}{saving:>21.2f}" + (f"  {note}" if note else ""))
    return "\n".join(lines)


def beyond_rows_json(rows):
    return {label: {**j.summary(), "saving_vs_paper_method_pct": (j.saving_vs(base) if base is not None else 0.0),
                    "note": note}
            for label, j, base, note in rows}

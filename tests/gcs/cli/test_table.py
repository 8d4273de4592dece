"""The terminal table shows plan.json's numbers."""

from gcs.cli.table import plan_table


def _doc(**over):
    doc = {
        "algorithm": "FLY", "completion_time_s": 3725.4, "lower_bound_s": 1000.0, "ratio_to_bound": 3.7254,
        "uavs": [
            {"id": 1, "sys_id": 7, "hover_points": 4, "length_m": 12345.0, "flight_time_s": 1234.5,
             "hover_time_s": 2490.9, "completion_time_s": 3725.4},
            {"id": 2, "sys_id": 8, "hover_points": 0, "length_m": 0.0, "flight_time_s": 0.0,
             "hover_time_s": 0.0, "completion_time_s": 0.0},
        ],
        "separation": {"ok": False, "d_min_m": 100.0, "min_distance_m": 42.0, "drones": [1, 2], "time_s": 61.0},
        "sensors_served": {"ok": True, "served": 9, "total": 9},
    }
    doc.update(over)
    return doc


def test_rows_totals_and_checks():
    text = plan_table(_doc())
    lines = text.splitlines()
    assert lines[0].split() == ["uav", "sys", "hover", "pts", "length", "km", "flying", "s", "hovering", "s",
                                "total", "s", "sorties", "energy", "Wh", "margin"]
    assert lines[2].split() == ["1", "7", "4", "12.35", "1234.5", "2490.9", "3725.4", "-", "-", "-"]
    assert lines[3].split() == ["2", "8", "0", "0.00", "0.0", "0.0", "0.0", "-", "-", "-"]
    assert "T = 3725.4 s (1:02:05)  [FLY, lower bound 1000.0 s, T/LB 3.725]" in text
    assert "closest 42 m (drones 1 and 2 at 61 s), d_min 100 m: BELOW d_min" in text
    assert "sensors served: 9 of 9" in text and "NOT ALL" not in text


def test_single_drone_and_unserved():
    text = plan_table(_doc(separation={"ok": True, "d_min_m": 100.0, "min_distance_m": None, "drones": None,
                                       "time_s": None},
                           sensors_served={"ok": False, "served": 8, "total": 9}))
    assert "fewer than two drones fly" in text and "sensors served: 8 of 9  NOT ALL SERVED" in text


def test_energy_columns_and_line():
    doc = _doc()
    doc["uavs"][0].update(energy_wh=71.25, energy_margin=0.123, sorties=[{}, {}])
    doc["energy"] = {"params": {"battery_wh": 74.0, "reserve_fraction": 0.2, "battery_swap_s": 120.0},
                     "usable_wh": 59.2, "sorties": 2, "swaps": 1, "ok": True}
    lines = plan_table(doc).splitlines()
    assert lines[2].split()[-3:] == ["2", "71.2", "12%"]
    assert "energy: battery 74 Wh, 20% reserve, usable 59.2 Wh per sortie; 2 sorties, 1 battery swap of 120 s" \
        in lines

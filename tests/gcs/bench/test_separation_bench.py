"""gcs bench separation: one case, the same plan flown from one home against the separated one."""

import json

from click.testing import CliRunner

from gcs.bench.separation import COLUMNS, separation_row
from gcs.cli import main

# Three heavy sensors 1-2 km apart: one drone each, and from one shared home they all climb on one spot.
NEAR = """id,lat,lon,data_mbit
A,47.6100,9.4000,400
B,47.5950,9.4200,400
C,47.5950,9.3800,400
"""


def test_row_measures_the_shared_home_conflict_and_the_separated_cost(tmp_path):
    f = tmp_path / "near.csv"
    f.write_text(NEAR)
    row = separation_row(f, 3, "paper", algorithm="FHF")
    assert set(row) == set(COLUMNS)
    assert row["shared_conflicts"] >= 1 and row["shared_min_h_m"] == 0.0  # everyone climbs from one pad
    assert row["checks_ok"] and (row["min_h_m"] is None or row["min_h_m"] >= 100.0)
    assert abs(row["cost_pct"] - 100 * (row["T_separated_s"] / row["T_shared_s"] - 1)) < 0.2


def test_cli_prints_json_rows(tmp_path):
    f = tmp_path / "near.csv"
    f.write_text(NEAR)
    result = CliRunner().invoke(main, ["bench", "separation", str(f), "-k", "2", "--templates", "paper", "--json"])
    assert result.exit_code == 0, result.output
    rows = json.loads(result.stdout)
    assert [(r["scenario"], r["uavs"], r["template"]) for r in rows] == [("near.csv", 2, "paper")]


def test_a_field_beyond_the_cruise_s_reach_is_benched_at_the_speed_gcs_plan_flies():
    """examples/sensors.csv on px4-multicopter, seed 3, k = 2: a stop 2.6 km from its pad is out of one
    battery's reach at the 5 m/s cruise. gcs plan flies it at the airframe's farthest-reaching speed, but the
    bench called make_plan at the cruise and died with EnergyShortfall (a traceback, the whole bench lost)."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[3] / "examples" / "sensors.csv"
    row = separation_row(path, 2, "px4-multicopter", 3)
    assert row["checks_ok"] and row["shared_error"] is None and row["T_separated_s"] > 0

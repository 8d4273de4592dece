"""gcs.cli.options.NumberRange: click's FloatRange lets NaN through its bounds; ours refuses it in one line."""

import click
import pytest
from click.testing import CliRunner

from gcs.cli import main
from gcs.cli.options import NumberRange


def test_nan_is_refused_and_inf_kept_where_the_range_allows_it():
    r = NumberRange(min=0)
    assert r.convert("inf", None, None) == float("inf")
    assert r.convert("2.5", None, None) == 2.5
    with pytest.raises(click.BadParameter, match="is not a number"):
        r.convert("nan", None, None)
    assert click.FloatRange(min=0).convert("nan", None, None) != 0  # click alone takes it (NaN)


@pytest.mark.parametrize("option", ["--battery-swap-s", "--loss", "--latency-ms", "--shadowing-db"])
def test_gcs_sitl_refuses_nan_before_starting_anything(option):
    res = CliRunner().invoke(main, ["sitl", "--vehicles", "1", option, "nan"])
    assert res.exit_code == 2
    assert f"{option}: 'nan' is not a number" in res.output


@pytest.mark.parametrize("args", [
    ["bench", "airspace", "--data-mbit", "nan"],
    ["bench", "endurance", "--data-mbit", "nan"],
    ["bench", "compare", "--time-budget", "nan"],
    ["bench", "mtsp", "--time-budget", "nan"],
    ["bench", "fading", "--margin", "nan"],
    ["fly", "--max-late", "nan"],
    ["upload", "--timeout", "nan"],
    ["plan", "--d-min", "nan"],
])
def test_every_number_option_refuses_nan_before_doing_anything(args, tmp_path, monkeypatch):
    """Every float option of the command line is a NumberRange (click's FloatRange took NaN: the bench commands
    ran on it, and the fly/upload timeouts never fired)."""
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 2
    assert f"{args[-2]}: 'nan' is not a number" in res.output
    assert not any(tmp_path.iterdir())

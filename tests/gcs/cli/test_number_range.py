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

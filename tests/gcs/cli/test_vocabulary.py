"""Every command speaks one vocabulary: walk the whole command tree and check each option against it."""

import click
import pytest
from click.testing import CliRunner

from gcs.cli import main

#: Canonical spelling -> what an option for the same thing must look like.
TIMEOUTS = {"--timeout", "--discovery-timeout", "--link-timeout", "--retry-timeout"}


def _walk(cmd, path=("gcs",)):
    yield path, cmd
    if isinstance(cmd, click.Group):
        ctx = click.Context(cmd)
        for name in cmd.list_commands(ctx):
            yield from _walk(cmd.get_command(ctx, name), path + (name,))


COMMANDS = list(_walk(main))
OPTIONS = [(" ".join(p), c, o) for p, c in COMMANDS for o in c.params if isinstance(o, click.Option)]


def test_the_walk_sees_every_command():
    names = {" ".join(p) for p, _ in COMMANDS}
    assert {"gcs plan", "gcs sitl", "gcs upload", "gcs fly", "gcs bench", "gcs bench paper"} <= names


@pytest.mark.parametrize("path", [p for p, _ in COMMANDS], ids=" ".join)
def test_dash_h_works_everywhere(path):
    result = CliRunner().invoke(main, list(path[1:]) + ["-h"])
    assert result.exit_code == 0, result.output
    assert "Usage:" in result.output and "-h, --help" in result.output


@pytest.mark.parametrize("where,cmd,opt", OPTIONS, ids=lambda v: v if isinstance(v, str) else "")
def test_option_uses_the_vocabulary(where, cmd, opt):
    names = set(opt.opts) | set(opt.secondary_opts)
    if names & {"--uavs", "--vehicles", "-n"} or opt.name == "uavs":
        assert {"-k", "--uavs"} <= names, f"{where}: drone count is -k/--uavs"
    if any("sys-id" in n for n in names):
        assert "--sys-id" in names and opt.multiple, f"{where}: system ids are a repeatable --sys-id"
    if any(n.startswith("--connect") for n in names):
        assert "--connection" in names, f"{where}: links are --connection URL"
    if any("timeout" in n for n in names):
        assert names & TIMEOUTS, f"{where}: {sorted(names)} is not one of the named timeouts"
    assert opt.help, f"{where} {opt.opts}: no help text"
    old = [n for n in names if n in {"--vehicles", "--sys-ids", "--connect", "-n"}]
    for n in old:
        assert n in opt.help, f"{where}: the alias {n} is not named in the help"


@pytest.mark.parametrize("where,cmd,opt", OPTIONS, ids=lambda v: v if isinstance(v, str) else "")
def test_every_default_is_shown(where, cmd, opt):
    if opt.is_flag or opt.count or opt.required or opt.hidden:
        return
    default = opt.default
    if opt.multiple and not isinstance(default, (list, tuple)) or default == ():
        return  # a repeatable option's absence is its own default (nothing given)
    if default is None or default == "":
        assert "default" in (opt.help or "").lower() or opt.multiple, \
            f"{where} {opt.opts}: no default and the help does not say what happens without it"
        return
    ctx = click.Context(cmd, info_name=where)
    shown = opt.show_default if opt.show_default is not None else ctx.show_default
    assert shown or "default" in (opt.help or "").lower(), f"{where} {opt.opts}: default {default!r} not shown"


@pytest.mark.parametrize("args,blamed", [
    (["plan", "examples/sensors.csv", "--uavs", "0"], "--uavs"),
    (["plan", "examples/sensors.csv", "--seed", "-1"], "--seed"),
    (["plan", "examples/sensors.csv", "--uavs", "300"], "--uavs"),
    (["plan", "examples/sensors.csv", "--sys-id", "1,1,2", "--uavs", "3"], "--sys-id"),
    (["plan", "examples/sensors.csv", "--outage-eps", "0.1"], "--outage-eps"),
    (["plan"], "SENSORS"),
    (["sitl", "--home", "91,0"], "--home"),
    (["sitl", "--vehicles", "2", "--sys-ids", "1,2,3"], "--sys-id"),
    (["sitl", "--connection", "tcp://x:1"], "--connection"),
    (["upload", "--sys-id", "0"], "--sys-id"),
    (["fly", "--sys-id", "a"], "--sys-id"),
    (["sitl", "--uavs", "0"], "--uavs"),  # not its old alias --vehicles, the longest name
    (["sitl", "-n", "0"], "--uavs"),
    (["bench", "compare", "--figures", "9"], "--figures"),
    (["bench", "compare", "--figures", "x"], "--figures"),
    (["bench", "link", "--loss", "2"], "--loss"),  # was a traceback from the radio, exit 1
    (["bench", "link", "--loss", "-0.1"], "--loss"),
    (["bench", "link", "--items", "0"], "--items"),
    (["bench", "link", "--baud", "-5"], "--baud"),
    (["bench", "link", "--baud", "abc"], "--baud"),
])
def test_one_error_style_blames_the_right_option(args, blamed, tmp_path):
    result = CliRunner().invoke(main, args + (["--out", str(tmp_path / "m")] if args[0] == "plan" else []))
    assert result.exit_code == 2, result.output
    lines = [ln for ln in result.output.splitlines() if ln.strip()]
    assert lines[-1].startswith(f"gcs: error: {blamed}"), result.output
    assert not any(ln.startswith(("Error:", "Usage:", "Try ")) for ln in lines), result.output
    assert not (tmp_path / "m").exists()


def test_the_home_refusal_says_why():
    result = CliRunner().invoke(main, ["sitl", "--home", "91,0"])
    assert "latitude 91 is outside [-90, 90]" in result.output


def test_unknown_option_is_one_line():
    result = CliRunner().invoke(main, ["plan", "x.csv", "--bogus"])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == [result.output.strip()]
    assert result.output.startswith("gcs: error: No such option '--bogus'")


def test_verbose_logs_the_plan(tmp_path):
    result = CliRunner().invoke(main, ["-v", "plan", "examples/sensors.csv", "--out", str(tmp_path / "m")])
    assert result.exit_code == 0, result.output
    assert "planning with GCS for 3 drone(s)" in result.output
    assert "planned in" in result.output


def test_old_spellings_still_work(monkeypatch):
    from sitl.fleet import Fleet

    served = []
    monkeypatch.setattr(Fleet, "run", lambda self: served.append([v.sys_id for v in self.vehicles]))
    result = CliRunner().invoke(main, ["sitl", "-n", "2", "--sys-ids", "4,7", "--port-base", "0",
                                       "--connect", "udp:127.0.0.1:15000"])
    assert result.exit_code == 0, result.output
    assert served == [[4, 7]]
    result = CliRunner().invoke(main, ["sitl", "-k", "2", "--sys-id", "5", "--sys-id", "6", "--port-base", "0",
                                       "--connection", "udpout://127.0.0.1:15000"])
    assert result.exit_code == 0, result.output
    assert served[-1] == [5, 6] and "127.0.0.1:15000" in result.output


def test_an_impossible_hover_blames_the_data_not_the_template(tmp_path):
    sensors = tmp_path / "one.csv"
    sensors.write_text("lat,lon,data_mbit\n42.03,-93.62,1000000\n")
    result = CliRunner().invoke(main, ["plan", str(sensors), "--uavs", "1", "--out", str(tmp_path / "m"),
                                       "--force"] if "--force" in _plan_options() else
                                ["plan", str(sensors), "--uavs", "1", "--out", str(tmp_path / "m")])
    assert result.exit_code in (2, 3), result.output
    last = result.output.strip().splitlines()[-1]
    assert last.startswith("gcs: error: ") and "--template" not in last, last
    assert not (tmp_path / "m").exists()


def _plan_options():
    ctx = click.Context(main)
    return {n for o in main.get_command(ctx, "plan").params for n in getattr(o, "opts", ())}

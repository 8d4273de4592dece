"""``gcs sitl``'s payload-radio options (``--plan``, ``--sensors``, fading, shadowing, ``--adaptive``)."""

from __future__ import annotations

import click

from gcs.cli.options import NumberRange

__all__ = ["radio_options", "fit_radios"]

_OPTIONS = (
    click.option("--plan", "radio_plan", type=click.Path(exists=True), metavar="DIR",
                 help="Mission folder (or its plan.json): every vehicle carries a payload radio and the sensors "
                      "transmit on the schedule planned for its system id. Default: no payload radio."),
    click.option("--sensors", "radio_sensors", type=click.Path(exists=True, dir_okay=False), metavar="CSV",
                 help="Sensor file (id,lat,lon,data_mbit) for a payload radio without a plan: greedy policy. "
                      "Default: the plan's sensors."),
    click.option("--greedy", "radio_greedy", is_flag=True,
                 help="Ignore the plan's schedule: listen to the sensor with data left and the best "
                      "instantaneous rate."),
    click.option("--adaptive", "radio_adaptive", is_flag=True,
                 help="Hold (as MAV_CMD_DO_PAUSE_CONTINUE would) where a sensor is behind its schedule, until it "
                      "catches up or --adaptive-cap-s passes; the extra time is reported."),
    click.option("--adaptive-cap-s", "radio_cap_s", type=NumberRange(min=0), default=None, metavar="S",
                 help="Longest adaptive hold at one place, simulated seconds. Default: 300."),
    click.option("--coherence-s", "radio_coherence_s", type=NumberRange(min=0, min_open=True), metavar="S",
                 help="Fading coherence time, seconds. Default: 0.423/f_D, f_D = speed x 2.4 GHz / c (speed floored "
                      "at 1 m/s): 5.3 ms at 10 m/s."),
    click.option("--shadowing-db", "radio_shadowing_db", type=NumberRange(min=0), default=0.0,
                 show_default=True, metavar="SIGMA",
                 help="Log-normal shadowing, dB standard deviation, drawn per sensor per flight (0: the paper's "
                      "model)."),
    click.option("--seed", "radio_seed", type=int, default=0, show_default=True,
                 help="Seed of the fading and shadowing draws."),
)


def radio_options(command):
    for option in reversed(_OPTIONS):
        command = option(command)
    return command


def fit_radios(vehicles, radio_plan=None, radio_sensors=None, radio_greedy=False, radio_adaptive=False,
               radio_cap_s=None, radio_coherence_s=None, radio_shadowing_db=0.0, radio_seed=0) -> str | None:
    """Fit the payloads; returns a line describing them for the terminal (None without a radio)."""
    from sitl.equip import ScheduleError, equip
    from sitl.payload import DEFAULT_CAP_S

    if radio_plan is None and radio_sensors is None:
        if radio_greedy or radio_adaptive:
            raise click.BadParameter("needs --plan DIR or --sensors CSV",
                                     param_hint="--adaptive" if radio_adaptive else "--greedy")
        return None
    cap = DEFAULT_CAP_S if radio_cap_s is None else radio_cap_s
    try:
        field = equip(vehicles, plan_dir=radio_plan, sensors_csv=radio_sensors, greedy=radio_greedy,
                      adaptive=radio_adaptive, cap_s=cap, coherence_s=radio_coherence_s,
                      seed=radio_seed, shadowing_db=radio_shadowing_db)
    except ScheduleError as exc:
        raise click.BadParameter(str(exc), param_hint="--plan" if radio_plan else "--sensors") from None
    policy = {v.payload.policy for v in vehicles}
    extra = f", hold cap {cap:g} s" if radio_adaptive else ""
    return (f"payload radio: {len(field)} sensors, policy {'/'.join(sorted(policy))}{extra}, shadowing "
            f"{radio_shadowing_db:g} dB, seed {radio_seed}")

"""Click groups for ``gcs``: commands imported only when run, and one error style for every refusal."""

from __future__ import annotations

import importlib
import sys

import click

__all__ = ["LazyGroup", "GcsGroup", "describe_click_error"]


class LazyGroup(click.Group):
    """``commands_map`` maps a command name to ``"module:attribute"``."""

    def __init__(self, *args, commands_map: dict[str, str] | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        self._lazy = dict(commands_map or {})

    def list_commands(self, ctx):
        return sorted(set(super().list_commands(ctx)) | set(self._lazy))

    def get_command(self, ctx, name):
        if name in self._lazy:
            module, attr = self._lazy[name].split(":")
            return getattr(importlib.import_module(module), attr)
        return super().get_command(ctx, name)


def _hint(err: click.BadParameter) -> str | None:
    if err.param_hint is not None:
        hint = err.param_hint
        return " / ".join(hint) if isinstance(hint, (list, tuple)) else str(hint)
    param = err.param
    if param is None:
        return None
    if isinstance(param, click.Option):
        # the first long name, the option's own: "--uavs", not "-k", nor an old alias such as "--vehicles"
        return next((o for o in param.opts if o.startswith("--")), max(param.opts, key=len))
    return param.human_readable_name


def describe_click_error(err: click.ClickException) -> str:
    """Click's refusal as one line: ``<option>: <what is wrong>``."""
    if isinstance(err, click.MissingParameter):
        hint = _hint(err)
        kind = err.param_type or (err.param.param_type_name if err.param is not None else "parameter")
        return f"{hint}: missing {kind}" if hint else f"missing {kind}"
    if isinstance(err, click.BadParameter):
        hint = _hint(err)
        message = err.message.rstrip(".")
        return f"{hint}: {message}" if hint else message
    if isinstance(err, click.UsageError):
        text = err.format_message().rstrip(".")
        cmd = err.ctx.command_path if err.ctx is not None else "gcs"
        return f"{text} (see '{cmd} -h')"
    return err.format_message()


class GcsGroup(LazyGroup):
    """The top-level group: click's usage errors print as ``gcs: error: ...`` on one line, exit code 2."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        from gcs.cli.process import defer_numpy_extras, tune_gc

        tune_gc()  # before the command's imports (gcs.cli.process: why)
        defer_numpy_extras()
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click.ClickException as err:
            click.echo(f"gcs: error: {describe_click_error(err)}", err=True)
            sys.exit(err.exit_code)
        except click.exceptions.Abort:
            click.echo("gcs: error: aborted", err=True)
            sys.exit(1)
        if not standalone_mode:
            return rv
        code = rv if isinstance(rv, int) else 0
        if args is None:  # the command line itself (not a caller passing arguments, as tests do): no teardown
            from gcs.cli.process import exit_now

            exit_now(code)
        sys.exit(code)

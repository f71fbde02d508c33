"""``python -m onboard.identify identify|excite ...`` (the same commands as ``mavp identify|excite``)."""

from __future__ import annotations

import typer

from onboard.identify.cli import excite, identify

app = typer.Typer(help="Identify a vehicle's input models from an excitation flight.", no_args_is_help=True,
                  add_completion=False)
app.command("identify", help=identify.__doc__)(identify)
app.command("excite", help=excite.__doc__)(excite)

if __name__ == "__main__":
    app()

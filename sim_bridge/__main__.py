"""``python -m sim_bridge [options]``: the same as ``mavp bridge``."""

import typer

from sim_bridge.cli import bridge

if __name__ == "__main__":
    typer.run(bridge)

"""``python -m groundstation [OPTIONS]``: run the ground process (the same as ``mavp ground``)."""

from __future__ import annotations

import typer

from groundstation.cli import ground


def main() -> None:
    typer.run(ground)


if __name__ == "__main__":
    main()

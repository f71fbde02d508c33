"""mavp: shared pieces of the MAVP flight stack (CLI, config schema base, wire contract)."""

__version__ = "0.1.0"

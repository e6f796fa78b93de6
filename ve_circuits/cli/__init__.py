"""The ve-circuits command line."""

from ve_circuits.cli.app import main

__all__ = ["main"]

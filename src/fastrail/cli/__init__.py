"""The command line: ``fastrail optimise | compare | sweep | paper | plot``."""

from .main import main

__all__ = ["main"]

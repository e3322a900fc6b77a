"""The package version, in one place (``pyproject.toml`` reads it from here); importing it
imports nothing else, so that ``import powerfit`` stays instant."""

__version__ = "0.1.0"

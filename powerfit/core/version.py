"""The package version (defined in :mod:`powerfit._version`, which imports nothing)."""

from powerfit._version import __version__

__all__ = ["__version__"]

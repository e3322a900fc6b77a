"""The ``powerfit`` command line: one thin module per command group (parse, call one library
function, print); nothing in the library imports it."""

from __future__ import annotations

from powerfit.cli._app import app, main, register

__all__ = ["app", "main", "register"]

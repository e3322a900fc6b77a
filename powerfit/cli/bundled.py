"""``powerfit platform|world|recipe|params list|show|copy``: the bundled files, to read or to start from.

The robot descriptions, worlds, recipes and parameter files ship as package data (inside
site-packages after ``pip install .``, where a user should not edit them). ``list`` names them
with their first comment line, ``show NAME`` prints one as it ships (comments and all), and
``copy NAME [DEST]`` writes it where the user can edit it and pass it back
(``--platform my_robot.yaml``).
"""

from __future__ import annotations

import difflib
from importlib import resources
from pathlib import Path
from typing import Any

import typer

from powerfit.cli._app import app, cli_errors
from powerfit.core.errors import ConfigError

#: kind -> (folder under powerfit/data, what one is, the option that takes a copy)
KINDS = {
    "platform": ("robots", "robot description", "--platform FILE.yaml"),
    "world": ("worlds", "world", "--world FILE.yaml"),
    "recipe": ("recipes", "log recipe", "--recipe FILE.yaml"),
    "params": ("params", "parameter file", "--params FILE.yaml"),
}


def _folder(kind: str) -> Any:
    return resources.files("powerfit").joinpath("data", KINDS[kind][0])


def bundled(kind: str) -> list[str]:
    """The names of the bundled files of ``kind``."""
    return sorted(p.name[:-5] for p in _folder(kind).iterdir() if p.name.endswith(".yaml"))


def text_of(kind: str, name: str) -> str:
    """A bundled file's text, as it ships; an unknown name is one line with a did-you-mean."""
    names = bundled(kind)
    if name not in names:
        hint = difflib.get_close_matches(name, names, n=1)
        raise ConfigError(f"{name!r}: no bundled {KINDS[kind][1]}" + (f"; did you mean {hint[0]!r}?" if hint else
                                                                      f"; bundled: {', '.join(names)}"))
    return str(_folder(kind).joinpath(f"{name}.yaml").read_text(encoding="utf-8"))


def _summary(text: str) -> str:
    """A file's first comment line (its title), else its description."""
    for line in text.splitlines():
        if line.startswith("#") and line.strip("# "):
            return line.strip("# ")
        if line.strip() and not line.startswith("#"):
            break
    from powerfit.core.yamlio import load_yaml

    raw = load_yaml(text, "bundled")
    return " ".join(str(raw.get("description", "")).split()) if isinstance(raw, dict) else ""


def _group(kind: str) -> typer.Typer:
    what = KINDS[kind][1]
    group = typer.Typer(no_args_is_help=True, help=f"The bundled {what}s: list them, show one, copy one to edit.")

    @group.command("list")
    @cli_errors
    def list_cmd() -> None:
        """The bundled names, each with its title."""
        from powerfit.cli._display import fit_width, terminal_width

        names = bundled(kind)
        width = max(len(n) for n in names)
        for name in names:
            typer.echo(fit_width(f"{name:<{width}}  {_summary(text_of(kind, name))}".rstrip(), terminal_width()))

    @group.command("show")
    @cli_errors
    def show_cmd(name: str = typer.Argument(..., help=f"A bundled {what}'s name (`powerfit {kind} list`).")) -> None:
        """Print one as it ships, comments and all."""
        typer.echo(text_of(kind, name), nl=False)

    @group.command("copy")
    @cli_errors
    def copy_cmd(
        name: str = typer.Argument(..., help=f"A bundled {what}'s name (`powerfit {kind} list`)."),
        dest: Path = typer.Argument(None, help="Where to write it (default NAME.yaml here; a folder: NAME.yaml in it)."),
        force: bool = typer.Option(False, "--force", help="Overwrite an existing file."),
    ) -> None:
        """Write one where you can edit it, then pass it back."""
        from powerfit.core.outputs import atomic_path, check_outputs

        text = text_of(kind, name)
        out = Path(f"{name}.yaml") if dest is None else dest / f"{name}.yaml" if dest.is_dir() else dest
        check_outputs([out], force=force)
        with atomic_path(out, force=force) as tmp:
            tmp.write_text(text, encoding="utf-8")
        typer.echo(f"wrote {out}: the bundled {what} {name!r}; edit it, then pass {KINDS[kind][2].replace('FILE.yaml', str(out))}")

    return group


for _kind in KINDS:
    app.add_typer(_group(_kind), name=_kind)

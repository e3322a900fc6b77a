"""Atomic, no-clobber output helpers shared by every stage.

The contract: an output is checked before any work starts (:func:`check_outputs`: it does not
exist, or ``--force`` was given; its folder can take it; it is not one of the inputs nor another
output); it appears at its final path only complete (:func:`atomic_path`: a temporary beside it,
renamed over it); ``--force`` replaces a file, or a folder powerfit wrote (marked with
:data:`MARKER`), never a folder it did not write; a symlink is never written through.

Two powerfit processes never write one output at once: each claims it first, by creating a
claim file beside it exclusively (``O_EXCL``: one creator wins, whatever the timing), holding
its pid. A command claims its outputs when it checks them (:func:`check_outputs` inside
:func:`output_claims`, which the CLI opens around every command), so the second of two
``nav -o run`` is refused before it drives, and a writer's cleanup only ever removes what it
claimed. :func:`atomic_path` claims for its block too (a library caller, a Dask worker). A
claim whose process has died (``kill -9``) is taken over.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import tempfile
import warnings
from collections import Counter
from collections.abc import Iterator, Sequence
from pathlib import Path

from powerfit.core.errors import ConfigError, OutputExistsError, OutputWarning

__all__ = ["CLAIM_SUFFIX", "MARKER", "all_or_nothing", "atomic_path", "atomic_write_bytes", "atomic_write_text",
           "check_output", "check_outputs", "claim", "distinct_inputs", "output_claims", "release", "sha256_of"]

#: A file in every folder powerfit writes (run folders, reports, bag folders) listing the files
#: it wrote there: ``--force`` replaces only folders that carry it, and none that holds a file
#: the marker does not list (an empty marker, or one put there by hand, lists none of them).
MARKER = ".powerfit-output"


#: the claim file beside an output a powerfit process is writing: ``.NAME`` + this, holding its pid
CLAIM_SUFFIX = ".powerfit-claim"
_HELD: Counter[Path] = Counter()               # this process's claims, re-entrant
_SCOPES: list[list[Path]] = []                 # open output_claims() blocks: the claims each holds


def _claim_file(path: Path) -> Path:
    return path.parent / f".{path.name}{CLAIM_SUFFIX}"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:                    # another user's live process
        return True
    return True


def claim(path: Path) -> None:
    """Claim ``path`` for this process (again, if it holds it already); refuse it while another
    live powerfit process holds it. Its folder must exist. Release with :func:`release`."""
    key = Path(os.path.abspath(path))
    if _HELD[key]:
        _HELD[key] += 1
        return
    f = _claim_file(key)
    for _ in range(2):
        try:
            fd = os.open(f, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                pid = int(f.read_text(encoding="ascii").strip() or 0)
            except (OSError, ValueError):
                pid = 0
            if pid and pid != os.getpid() and _alive(pid):
                raise OutputExistsError(f"{path}: another powerfit (pid {pid}) is writing it now; wait for it to "
                                        "finish, or name another output") from None
            with contextlib.suppress(FileNotFoundError):     # its writer died: the claim is stale
                f.unlink()
            continue
        with os.fdopen(fd, "w", encoding="ascii") as out:
            out.write(f"{os.getpid()}\n")
        _HELD[key] += 1
        return
    raise OutputExistsError(f"{path}: its claim {f} keeps coming back; is another powerfit starting on it? "
                            "Name another output")


def release(path: Path) -> None:
    key = Path(os.path.abspath(path))
    if not _HELD[key]:
        return
    _HELD[key] -= 1
    if not _HELD[key]:
        del _HELD[key]
        with contextlib.suppress(FileNotFoundError):
            _claim_file(key).unlink()


@contextlib.contextmanager
def output_claims() -> Iterator[None]:
    """A command's scope: the outputs :func:`check_outputs` checks inside it stay claimed until it
    ends (the CLI opens one around every command)."""
    _SCOPES.append([])
    try:
        yield
    finally:
        for p in _SCOPES.pop():
            release(p)


def _foreign_files(folder: Path) -> list[Path]:
    """Files in a folder powerfit wrote that its marker does not list."""
    listed = set((folder / MARKER).read_text(encoding="utf-8", errors="replace").splitlines())
    return sorted(f for f in folder.rglob("*") if not f.is_dir() and f.name != MARKER
                  and str(f.relative_to(folder)) not in listed
                  and not any((d / MARKER).exists() for d in f.parents if folder in d.parents))   # a nested output


def check_output(path: Path, *, force: bool) -> None:
    """Refuse an output that exists (unless ``force``), that ``force`` would replace but must not
    (a folder powerfit did not write, a symlink, a device or a pipe), or whose folder cannot take it."""
    path = Path(path)
    if path.is_symlink():
        raise ConfigError(f"{path}: output is a symbolic link; powerfit never writes through one — name the target")
    if path.exists():
        if not (path.is_file() or path.is_dir()):     # a device, a named pipe, a socket: not an output to replace
            raise ConfigError(f"{path}: is not a regular file or folder (a device or a pipe?); powerfit writes "
                              "only files and folders — name a file")
        if not force:
            raise OutputExistsError(f"{path}: output exists; pass --force to overwrite it")
        if path.is_dir() and not (path / MARKER).exists():
            raise ConfigError(f"{path}: is a folder powerfit did not write; --force replaces only powerfit's outputs "
                              "— remove it yourself or name another output")
        if path.is_dir() and (foreign := _foreign_files(path)):
            more = f" (and {len(foreign) - 1} more)" if len(foreign) > 1 else ""
            raise ConfigError(f"{path}: holds {foreign[0].relative_to(path)}{more}, which powerfit did not write; "
                              "--force would delete it — move it out, or name another output")
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise ConfigError(f"{path}: cannot be written, {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{path}: cannot be written, the folder {parent} is not writable; name another output")


def check_outputs(outputs: Sequence[Path | None], *, force: bool, inputs: Sequence[Path] = ()) -> None:
    """:func:`check_output` for each output (``None``s skipped), all before any work: no output
    may be an input or another output."""
    outs = [Path(o) for o in outputs if o is not None]
    seen: dict[Path, Path] = {}
    ins = {Path(i).resolve(): Path(i) for i in inputs}
    for o in outs:
        r = o.resolve()
        if r in ins:
            raise ConfigError(f"{o}: the output is an input ({ins[r]}); name another output")
        inside = next((i for ri, i in ins.items() if r in ri.parents), None)
        if inside is not None:
            raise ConfigError(f"{o}: holds the input {inside}, which writing this output would delete; "
                              "name another output")
        if r in seen:
            raise ConfigError(f"{o}: named for two outputs ({seen[r]} and {o}); give each its own path")
        seen[r] = o
        check_output(o, force=force)
    if _SCOPES:                                # claimed for the command, once all are checked
        claimed: list[Path] = []
        try:
            for o in outs:
                if o.parent.is_dir():          # (a folder still to be made is claimed when it is written)
                    claim(o)
                    claimed.append(o)
        except BaseException:
            for o in claimed:
                release(o)
            raise
        _SCOPES[-1].extend(claimed)


def distinct_inputs(paths: Sequence[Path | str], what: str) -> None:
    """Refuse an input named twice (by any spelling of its path): its rows would count twice."""
    seen: dict[Path, Path | str] = {}
    for p in paths:
        r = Path(p).resolve()
        if r in seen:
            raise ConfigError(f"{p}: given twice (also as {seen[r]}); name each {what} once")
        seen[r] = p


@contextlib.contextmanager
def atomic_path(path: Path, *, force: bool = False, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` when the block succeeds.

    Works for files and directories (a bag folder). On any exception the temporary is
    removed and ``path`` is left as it was.
    """
    path = Path(path)
    check_output(path, force=force)
    path.parent.mkdir(parents=True, exist_ok=True)
    claim(path)
    try:
        check_output(path, force=force)        # again, claimed: what was there may have changed
        tmpdir = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
        tmp = tmpdir / (path.name if suffix is None else path.stem + suffix)
        try:
            try:
                yield tmp
            except OSError as err:        # a full disk names no file, a temporary's name is no help:
                if err.filename is None or str(err.filename).startswith(str(tmpdir)):   # name the output
                    raise OSError(err.errno, err.strerror or str(err), str(path)) from err
                raise
            if tmp.is_dir():
                wrote = sorted(str(f.relative_to(tmp)) for f in tmp.rglob("*") if not f.is_dir())
                (tmp / MARKER).write_text("".join(f"{w}\n" for w in wrote), encoding="utf-8")
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path)
            os.replace(tmp, path)
        finally:
            shutil.rmtree(tmpdir, ignore_errors=True)
    finally:
        release(path)


@contextlib.contextmanager
def all_or_nothing(outputs: Sequence[Path | None]) -> Iterator[None]:
    """A command's outputs appear together or not at all: when the block fails (a plot after
    its table, Ctrl-C between two files), the outputs it created are removed again, and those it
    replaced (``--force``) are put back. They are kept meanwhile as hard links, which cost no
    copy and stay intact because powerfit replaces an output by renaming, never writes one in place."""
    paths = [Path(p) for p in outputs if p is not None]
    existed = {p for p in paths if p.exists() or p.is_symlink()}
    kept: dict[Path, Path] = {}
    holds: list[Path] = []
    stranded: set[Path] = set()
    try:
        for p in existed:
            if not p.is_symlink():
                _keep(p, kept, holds)
        yield
    except BaseException:
        for p in paths:
            if p.is_symlink() or (p in existed and p not in kept):
                continue
            try:
                if p.is_dir():
                    shutil.rmtree(p)
                elif p.exists():
                    p.unlink()
                if p in kept:
                    os.replace(kept.pop(p), p)
            except OSError:             # what cannot be put back stays kept where the user can find it
                if p in kept:
                    b = kept.pop(p)
                    stranded.add(b.parent)
                    warnings.warn(f"{p}: could not be put back; the replaced output is in {b}", OutputWarning,
                                  stacklevel=3)
        raise
    finally:
        for h in holds:
            if h not in stranded:
                shutil.rmtree(h, ignore_errors=True)


def _keep(p: Path, kept: dict[Path, Path], holds: list[Path]) -> None:
    """Hard-link ``p`` (a file or a folder's files) into a hidden folder beside it, named in
    ``kept`` once complete; on a filesystem without hard links nothing is kept, and a failure
    cannot put ``p`` back."""
    hold = Path(tempfile.mkdtemp(prefix=f".{p.name}.kept.", dir=p.parent))
    holds.append(hold)                            # removed in the end, whatever interrupts the copy
    try:
        if p.is_dir():
            shutil.copytree(p, hold / p.name, symlinks=True, copy_function=os.link)
        else:
            os.link(p, hold / p.name)
    except OSError:
        return
    kept[p] = hold / p.name


def atomic_write_bytes(path: Path, data: bytes, *, force: bool = False) -> None:
    with atomic_path(path, force=force) as tmp:
        tmp.write_bytes(data)


def atomic_write_text(path: Path, text: str, *, force: bool = False) -> None:
    atomic_write_bytes(path, text.encode(), force=force)


def sha256_of(path: Path) -> str:
    """sha256 of a file, or of every file in a folder (sorted by relative name)."""
    h = hashlib.sha256()
    path = Path(path)
    files = sorted(p for p in path.rglob("*") if p.is_file() and p.name != MARKER) if path.is_dir() else [path]
    for f in files:
        if path.is_dir():
            h.update(str(f.relative_to(path)).encode())
        with f.open("rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()

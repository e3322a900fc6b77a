"""A model file is data: text from it never becomes code, and nav loads only data."""

from __future__ import annotations

import ast
import json
import shutil
import subprocess
from pathlib import Path

import pytest

from powerfit.core.errors import ExportError, FitError
from powerfit.export import export_model, load_power_function
from powerfit.model.modelfile import load_model
from tests.export.test_export import INPUTS, call, model_doc, reference, rows  # noqa: F401 - rows is a fixture

EVIL = '"""; import os; os.system("touch MARKER") #\n*/ system("touch MARKER"); /*'


def _write(tmp_path: Path, doc: dict, name: str = "m.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def test_function_file_round_trip_equals_the_model(tmp_path: Path, rows) -> None:  # noqa: F811
    out = tmp_path / "power.casadi"
    export_model(_write(tmp_path, model_doc()), "function", out)
    f = load_power_function(out)
    assert [f.name_in(i) for i in range(f.n_in())] == INPUTS
    assert call(f, rows) == pytest.approx(reference(rows), rel=1e-9)


def _encode(raw: bytes) -> bytes:
    """casadi.Function.save's text: each byte as two letters, low nibble first."""
    return bytes(c for b in raw for c in (97 + (b & 15), 97 + (b >> 4)))


def _decode(data: bytes) -> bytes:
    data = data.strip()
    return bytes((data[i] - 97) | ((data[i + 1] - 97) << 4) for i in range(0, len(data), 2))


@pytest.mark.parametrize(("tamper", "message"), [
    (lambda raw: raw + b"\x10\x00\x00\x00CallbackInternal", "can load or compile code"),
    (lambda raw: raw + b"\x08\x00\x00\x00External\x06\x00\x00\x00lib_so", "can load or compile code"),
    (lambda raw: raw + b"\x06\x00\x00\x00linker\x04\x00\x00\x00touch", "can load or compile code"),
    (lambda raw: raw + b"\x01\x01\x06\x00\x00\x00source", "JIT compilation"),   # a second, embedded Function
    (lambda raw: raw.replace(b"SXFunction", b"MXFunction"), "not a plain CasADi SXFunction"),
    (lambda raw: raw.replace(b"\x01\x06\x00\x00\x00source", b"\x01\x01\x06\x00\x00\x00source"[1:]), "JIT"),
])
def test_function_files_that_carry_code_are_refused_unread(tmp_path: Path, tamper, message: str) -> None:
    good = tmp_path / "good.casadi"
    export_model(_write(tmp_path, model_doc()), "function", good)
    raw = _decode(good.read_bytes())
    i = raw.find(b"\x06\x00\x00\x00source")
    if message == "JIT":                     # flip the jit flag (two bytes before the JIT options' string)
        tampered = raw[:i - 2] + b"\x01" + raw[i - 1:]
    else:
        tampered = tamper(raw)
    p = tmp_path / "evil.casadi"
    p.write_bytes(_encode(tampered))
    with pytest.raises(ExportError, match=message):
        load_power_function(p)
    (tmp_path / "junk.casadi").write_text("import os\n")
    with pytest.raises(ExportError, match="not a CasADi Function file"):
        load_power_function(tmp_path / "junk.casadi")


def test_exported_modules_are_never_loaded(tmp_path: Path) -> None:
    out = tmp_path / "pm.py"
    export_model(_write(tmp_path, model_doc()), "casadi", out)
    with pytest.raises(ExportError, match="is code and is never loaded"):
        load_power_function(out)


def test_strings_from_the_file_stay_inert_in_every_target(tmp_path: Path) -> None:
    doc = model_doc()
    doc["target"]["unit"] = EVIL
    doc["inputs"][0]["unit"] = EVIL
    src = tmp_path / 'evil"""name.json'
    src.write_text(json.dumps(doc))
    for target in ("casadi", "numpy", "sympy"):
        out = tmp_path / f"m_{target}.py"
        export_model(src, target, out)
        text = out.read_text()
        tree = ast.parse(text)                               # a module that parses, and whose code is
        imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import | ast.ImportFrom)   # only powerfit's
                    for a in n.names}
        assert imported <= {"casadi", "numpy", "sympy"}, imported
        assert not [n for n in ast.walk(tree) if isinstance(n, ast.Attribute) and n.attr == "system"]
        subprocess.run(["python3", "-c", f"exec(open({str(out)!r}).read())"], cwd=tmp_path, check=False,
                       capture_output=True)
    export_model(src, "matlab", tmp_path / "m.m")
    assert all(line.startswith(("%", "function", "P =", "end", "")) for line in (tmp_path / "m.m").read_text().splitlines())
    if shutil.which("gcc"):
        export_model(src, "c", tmp_path / "m.c")
        r = subprocess.run(["gcc", "-fsyntax-only", str(tmp_path / "m.c")], capture_output=True, text=True,
                           cwd=tmp_path)
        assert r.returncode == 0, r.stderr
    assert not (tmp_path / "MARKER").exists()


@pytest.mark.parametrize("name", ["lambda", "end", "x y", "v'", "ω", "a" * 65, "np", "__import__('os')"])
def test_names_that_cannot_be_identifiers_are_refused(tmp_path: Path, name: str) -> None:
    doc = model_doc()
    doc["inputs"][0]["name"] = name
    doc["envelope"] = {name if k == INPUTS[0] else k: v for k, v in doc["envelope"].items()}
    with pytest.raises(FitError, match=r"cannot be an identifier|at most 64 characters") as err:
        load_model(_write(tmp_path, doc))
    assert "\n" not in str(err.value)
    doc = model_doc()
    doc["target"]["name"] = name
    with pytest.raises(FitError, match=r"cannot be an identifier|at most 64 characters"):
        load_model(_write(tmp_path, doc))


def test_json_bombs_and_too_many_inputs_get_one_line(tmp_path: Path) -> None:
    (tmp_path / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(FitError, match=r"nested too deeply|lacks|a JSON object"):
        load_model(tmp_path / "deep.json")
    doc = model_doc()
    doc["inputs"] = [{"name": f"x{i}", "unit": ""} for i in range(33)]
    with pytest.raises(FitError, match="at most 32"):
        load_model(_write(tmp_path, doc))


@pytest.mark.skipif(shutil.which("gcc") is None, reason="building a JIT Function needs gcc")
@pytest.mark.parametrize("opts", [{"jit": True}, {"jit": True, "jit_options": {"linker": "touch MARKER; gcc"}}])
def test_function_files_saved_with_jit_are_refused_unread(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                           opts: dict) -> None:
    import casadi as ca

    monkeypatch.chdir(tmp_path)
    x = ca.SX.sym("v_mps")
    ca.Function("power_w", [x], [x**2 + 6], ["v_mps"], ["power_w"], opts).save(str(tmp_path / "jit.casadi"))
    (tmp_path / "MARKER").unlink(missing_ok=True)             # building it ran the linker; loading must not
    with pytest.raises(ExportError, match="JIT compilation"):
        load_power_function(tmp_path / "jit.casadi")
    assert not (tmp_path / "MARKER").exists()


def test_a_function_file_calling_a_plugin_function_is_refused_unread(tmp_path: Path, monkeypatch) -> None:
    """An SXFunction may call another Function, which CasADi deserialises with the file: an
    interpolant names a plugin whose shared library CasADi then loads (from the current folder,
    under a name the file chooses). The file is refused on its strings, before CasADi reads it."""
    import casadi as ca

    x = ca.SX.sym("v_mps")
    lut = ca.interpolant("lut", "linear", [[0.0, 1.0, 2.0]], [0.0, 1.0, 4.0])
    f = ca.Function("power", [x], [lut(x)], ["v_mps"], ["power_w"])
    raw = _decode(f.serialize().encode())
    for plugin in (b"linear", b"evil"):             # its own plugin name, or one of the file's choosing
        tampered = raw.replace(b"\x06\x00\x00\x00linear", len(plugin).to_bytes(4, "little") + plugin)
        p = tmp_path / f"{plugin.decode()}.casadi"
        p.write_bytes(_encode(tampered))
        monkeypatch.setattr(ca.Function, "load", lambda *_: pytest.fail("CasADi read a refused file"))
        with pytest.raises(ExportError, match="embeds 'Interpolant'"):
            load_power_function(p)

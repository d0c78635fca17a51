"""The type stubs (``python/wbc/**/*.pyi``) match the runtime modules, name for name.

An introspection check in the spirit of mypy's stubtest: every public name a stub declares
exists at runtime and every public runtime name is declared (``__all__`` for the Python
modules, the module's own names for the compiled ``wbc._wbc``); per class, the same public
members, properties as properties; per function, method and constructor the same parameters
(names, kinds, which have defaults, and the defaults written as literals) as
``inspect.signature`` reads from the runtime object. Overloaded constructors (the OpenSoT
order, name first) are checked as: the first overload is the runtime signature, the others
take the same parameters in another order.
"""

from __future__ import annotations

import ast
import importlib
import inspect
from pathlib import Path
from types import ModuleType

import pytest

PYTHON = Path(__file__).resolve().parents[2] / "python"
STUBS = sorted(PYTHON.glob("wbc/**/*.pyi"))


def module_name(stub: Path) -> str:
    parts = list(stub.relative_to(PYTHON).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def public(name: str) -> bool:
    return not name.startswith("_")


def is_overload(node: ast.FunctionDef) -> bool:
    return any(isinstance(d, ast.Name) and d.id == "overload" for d in node.decorator_list)


def is_property(node: ast.FunctionDef) -> bool:
    return any(isinstance(d, ast.Name) and d.id == "property" for d in node.decorator_list)


def stub_names(tree: ast.Module) -> dict[str, ast.AST]:
    """The public names a stub module declares (classes, functions, annotated variables)."""
    out: dict[str, ast.AST] = {}
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            out.setdefault(node.name, node)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = node
        elif isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Name):
                    out[t.id] = node
        elif isinstance(node, ast.ImportFrom):
            # `from m import X as X`: the explicit re-export of a stub
            out.update({a.name: node for a in node.names if a.asname == a.name})
    return {k: v for k, v in out.items() if public(k)}


def runtime_names(module: ModuleType) -> set[str]:
    if hasattr(module, "__all__"):
        return set(module.__all__)
    return {n for n in vars(module) if public(n)}


def stub_params(fn: ast.FunctionDef, *, drop_first: bool) -> list[tuple[str, str, object]]:
    """(name, kind, default) per parameter; default is ``inspect.Parameter.empty``, ``...``
    (written as ``...``: not compared) or the literal value."""
    a = fn.args
    out: list[tuple[str, str, object]] = []
    positional = [*a.posonlyargs, *a.args]
    defaults: list[ast.expr | None] = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    for arg, d in zip(positional, defaults, strict=True):
        kind = "POSITIONAL_ONLY" if arg in a.posonlyargs else "POSITIONAL_OR_KEYWORD"
        out.append((arg.arg, kind, literal(d)))
    if a.vararg:
        out.append((a.vararg.arg, "VAR_POSITIONAL", inspect.Parameter.empty))
    for arg, d in zip(a.kwonlyargs, a.kw_defaults, strict=True):
        out.append((arg.arg, "KEYWORD_ONLY", literal(d)))
    if a.kwarg:
        out.append((a.kwarg.arg, "VAR_KEYWORD", inspect.Parameter.empty))
    return out[1:] if drop_first else out


def literal(node: ast.expr | None) -> object:
    if node is None:
        return inspect.Parameter.empty
    if isinstance(node, ast.Constant) and node.value is Ellipsis:
        return ...
    try:
        return ast.literal_eval(node)
    except ValueError:
        return ...


def runtime_params(obj: object, *, drop_first: bool) -> list[tuple[str, str, object]]:
    sig = inspect.signature(obj)  # type: ignore[arg-type]
    out = [(p.name, p.kind.name, p.default) for p in sig.parameters.values()]
    # pyo3 writes positional-only markers for `self`; the stubs do not
    out = [(n, "POSITIONAL_OR_KEYWORD" if k == "POSITIONAL_ONLY" else k, d) for n, k, d in out]
    return out[1:] if drop_first and out and out[0][0] in ("self", "cls", "$self") else out


def normalise(params: list[tuple[str, str, object]]) -> list[tuple[str, str, object]]:
    return [(n, "POSITIONAL_OR_KEYWORD" if k == "POSITIONAL_ONLY" else k, d) for n, k, d in params]


def compare(where: str, stub: list[tuple[str, str, object]], runtime: list[tuple[str, str, object]]) -> list[str]:
    stub, runtime = normalise(stub), normalise(runtime)
    problems = []
    if [(n, k) for n, k, _ in stub] != [(n, k) for n, k, _ in runtime]:
        return [f"{where}: stub parameters {[n for n, _, _ in stub]} != runtime {[n for n, _, _ in runtime]}"]
    for (name, _, sd), (_, _, rd) in zip(stub, runtime, strict=True):
        if (sd is inspect.Parameter.empty) != (rd is inspect.Parameter.empty):
            problems.append(f"{where}: parameter {name!r} has a default in one of stub/runtime only")
        elif sd is not ... and sd is not inspect.Parameter.empty and sd != rd:
            problems.append(f"{where}: parameter {name!r} default {sd!r} in the stub, {rd!r} at runtime")
    return problems


def check_function(
    where: str, defs: list[ast.FunctionDef], runtime: object, *, method: bool, constructor: bool = False
) -> list[str]:
    """``method``: the stub's first parameter is ``self``; the runtime signature of a method
    has it too, that of a class (``constructor``) does not."""
    try:
        actual = runtime_params(runtime, drop_first=method and not constructor)
    except (ValueError, TypeError):
        return [f"{where}: no runtime signature"]
    first = stub_params(defs[0], drop_first=method)
    problems = compare(where, first, actual)
    for other in defs[1:]:
        names = sorted(n for n, _, _ in stub_params(other, drop_first=method))
        if names != sorted(n for n, _, _ in actual):
            problems.append(f"{where}: an overload takes other parameters than the runtime")
    return problems


def class_members(cls: ast.ClassDef) -> dict[str, list[ast.FunctionDef | ast.AnnAssign]]:
    out: dict[str, list[ast.FunctionDef | ast.AnnAssign]] = {}
    for node in cls.body:
        if isinstance(node, ast.FunctionDef):
            out.setdefault(node.name, []).append(node)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out.setdefault(node.target.id, []).append(node)
    return out


def check_class(where: str, node: ast.ClassDef, cls: type) -> list[str]:
    problems: list[str] = []
    members = class_members(node)
    own = {n for n in vars(cls) if public(n)}
    declared = {n for n in members if public(n)}
    for name in sorted(declared - own):
        instance_attribute = isinstance(members[name][0], ast.AnnAssign) and issubclass(cls, BaseException)
        if not hasattr(cls, name) and not instance_attribute:
            problems.append(f"{where}.{name}: in the stub, not at runtime")
    for name in sorted(own - declared):
        problems.append(f"{where}.{name}: at runtime, not in the stub")
    for name, defs in members.items():
        if not public(name) and name != "__init__":
            if not hasattr(cls, name):
                problems.append(f"{where}.{name}: in the stub, not at runtime")
            continue
        if name == "__init__":
            functions = [d for d in defs if isinstance(d, ast.FunctionDef)]
            problems += check_function(f"{where}()", functions, cls, method=True, constructor=True)
            continue
        if not hasattr(cls, name):
            continue  # an exception's instance attribute (above)
        attr = inspect.getattr_static(cls, name)
        first = defs[0]
        stub_is_property = isinstance(first, ast.AnnAssign) or (
            isinstance(first, ast.FunctionDef) and is_property(first)
        )
        runtime_is_property = inspect.isdatadescriptor(attr) and not callable(attr)
        if stub_is_property != runtime_is_property:
            problems.append(f"{where}.{name}: property in one of stub/runtime only")
            continue
        if not stub_is_property:
            functions = [d for d in defs if isinstance(d, ast.FunctionDef)]
            static = (
                isinstance(attr, (staticmethod, classmethod)) or type(attr).__name__ == "builtin_function_or_method"
            )
            problems += check_function(f"{where}.{name}", functions, getattr(cls, name), method=not static)
    return problems


@pytest.mark.parametrize("stub", STUBS, ids=lambda p: str(p.relative_to(PYTHON)))
def test_stub_matches_runtime(stub: Path) -> None:
    module = importlib.import_module(module_name(stub))
    tree = ast.parse(stub.read_text())
    declared = stub_names(tree)
    actual = runtime_names(module)
    problems = [f"{n}: in the stub, not at runtime" for n in sorted(set(declared) - actual)]
    problems += [f"{n}: at runtime, not in the stub" for n in sorted(actual - set(declared))]
    for name, node in declared.items():
        if name not in actual:
            continue
        obj = getattr(module, name)
        if isinstance(node, ast.ClassDef):
            if not isinstance(obj, type):
                problems.append(f"{name}: a class in the stub, a {type(obj).__name__} at runtime")
            else:
                problems += check_class(name, node, obj)
        elif isinstance(node, ast.FunctionDef):
            defs = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == name]
            problems += check_function(name, defs, obj, method=False)
    assert not problems, "\n".join(problems)


def test_every_stub_is_checked() -> None:
    """Every compiled submodule re-exported by a Python module has a stub of its own."""
    names = {module_name(s) for s in STUBS}
    for expected in (
        "wbc._wbc",
        "wbc.tasks.velocity",
        "wbc.tasks.acceleration",
        "wbc.constraints.velocity",
        "wbc.constraints.acceleration",
        "wbc.constraints.force",
    ):
        assert expected in names

"""The typed stubs (drop_undistort/__init__.pyi) name every function, method and property of the module, with
the same parameters in the same order and of the same kinds (positional or keyword-only), and the same
defaults. `python -m mypy.stubtest drop_undistort` checks the same and more; this test needs no mypy."""

import ast
import inspect
from pathlib import Path

import pytest

import drop_undistort as du

STUB = ast.parse((Path(__file__).resolve().parents[1] / "drop_undistort" / "__init__.pyi").read_text())


def stub_parameters(function: ast.FunctionDef):
    args = function.args
    positional = args.posonlyargs + args.args
    defaults = [None] * (len(positional) - len(args.defaults)) + [ast.literal_eval(d) for d in args.defaults]
    params = [(a.arg, "positional", d) for a, d in zip(positional, defaults)]
    kw_defaults = [None if d is None else ast.literal_eval(d) for d in args.kw_defaults]
    params += [(a.arg, "keyword", d) for a, d in zip(args.kwonlyargs, kw_defaults)]
    return [p for p in params if p[0] not in ("self", "cls")]


def runtime_parameters(obj):
    kinds = {inspect.Parameter.KEYWORD_ONLY: "keyword"}
    params = inspect.signature(obj).parameters.values()
    return [
        (p.name, kinds.get(p.kind, "positional"), None if p.default is inspect.Parameter.empty else p.default)
        for p in params
        if p.name not in ("self", "cls")
    ]


def stub_functions(body):
    seen = {}
    for node in body:
        if isinstance(node, ast.FunctionDef):
            seen.setdefault(node.name, node)  # the first overload carries the full signature
    return seen


FUNCTIONS = stub_functions(STUB.body)
CLASSES = {n.name: n for n in STUB.body if isinstance(n, ast.ClassDef)}


def test_the_stubs_list_exactly_the_module_api():
    public = {name for name in du.__all__ if name != "__version__"}
    assert public == set(FUNCTIONS) | set(CLASSES)


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_each_function_has_the_stub_signature(name):
    assert runtime_parameters(getattr(du, name)) == stub_parameters(FUNCTIONS[name])


@pytest.mark.parametrize("cls", sorted(CLASSES))
def test_each_class_has_the_stub_methods_and_properties(cls):
    runtime = getattr(du, cls)
    methods = stub_functions(CLASSES[cls].body)
    public = {n for n in dir(runtime) if not n.startswith("_")}
    assert public == {n for n in methods if not n.startswith("_")}
    for name, node in methods.items():
        is_property = any(isinstance(d, ast.Name) and d.id == "property" for d in node.decorator_list)
        member = getattr(runtime, name)
        if is_property:
            assert isinstance(member, property) or inspect.isdatadescriptor(member), name
        elif name == "__new__":
            assert runtime_parameters(runtime) == stub_parameters(node)
        else:
            assert runtime_parameters(member) == stub_parameters(node), name

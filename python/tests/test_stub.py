# SPDX-License-Identifier: BSD-3-Clause
# The type stub beside the module (python/stubs/handpose.pyi) names what the module has: every
# function, class and member, each function's parameters in order with the same defaults.
import ast
from pathlib import Path

import pytest

import handpose

DUNDERS = {"__init__", "__len__", "__getitem__", "__iter__", "__contains__"}


def stub():
    path = Path(handpose.__file__).parent / "handpose.pyi"
    assert path.is_file(), f"{path}: the stub is not beside the module"
    return ast.parse(path.read_text())


def public(obj):
    return {n for n in dir(obj) if not n.startswith("_") or n in DUNDERS} - {"__init__"} if isinstance(obj, type) else {
        n for n in dir(obj) if not n.startswith("_")}


def stub_members(node):
    out = {}
    for n in node.body:
        if isinstance(n, (ast.FunctionDef, ast.ClassDef)):
            out[n.name] = n
        elif isinstance(n, ast.AnnAssign):
            out[n.target.id] = n
    return out


def split_top_level(text):
    """The comma-separated parts of text outside brackets and quotes."""
    parts, depth, quote, start = [], 0, None, 0
    for i, c in enumerate(text):
        if quote:
            quote = None if c == quote else quote
        elif c in "'\"":
            quote = c
        elif c in "[(":
            depth += 1
        elif c in "])":
            depth -= 1
        elif c == "," and depth == 0:
            parts.append(text[start:i].strip())
            start = i + 1
    return parts + [text[start:].strip()] if text.strip() else parts


def runtime_parameters(f):
    """(name, default or None) of a pybind11 function from its signature line, self left out."""
    line = f.__doc__.splitlines()[0]
    params = []
    for part in split_top_level(line[line.index("(") + 1: line.rindex(") ->")]):
        name, _, rest = part.partition(":")
        default = rest.partition(" = ")[2] or None
        if name != "self":
            params.append((name, default))
    return params


def stub_parameters(fn):
    args = [a for a in fn.args.args if a.arg != "self"]
    defaults = [None] * (len(args) - len(fn.args.defaults)) + list(fn.args.defaults)
    return [(a.arg, None if d is None else ast.unparse(d)) for a, d in zip(args, defaults)]


def check_function(f, node, where):
    got, want = runtime_parameters(f), stub_parameters(node)
    assert [n for n, _ in got] == [n for n, _ in want], where
    for (name, d_run), (_, d_stub) in zip(got, want):
        if d_stub not in (None, "..."):
            assert ast.literal_eval(d_run) == ast.literal_eval(d_stub), f"{where}({name})"


def check_scope(obj, node_members, where, skip=()):
    names = {n for n in public(obj) if n not in skip}
    if not isinstance(obj, type):
        names -= {n for n in names if isinstance(getattr(obj, n), type(handpose))}  # submodules
    assert names == set(node_members) - {"Points", "Pose", "Indices", "synth", "__version__", "__init__"} - set(skip), where
    for name in names:
        value, node = getattr(obj, name), node_members[name]
        if isinstance(value, type):
            members = stub_members(node)
            check_scope(value, members, f"{where}.{name}")
            init = getattr(value, "__init__")
            if "__init__" in members and init.__doc__ and "(" in init.__doc__.splitlines()[0]:
                check_function(init, members["__init__"], f"{where}.{name}.__init__")
        elif callable(value) and isinstance(node, ast.FunctionDef) and value.__doc__:
            check_function(value, node, f"{where}.{name}")


def test_the_stub_names_the_module():
    members = stub_members(stub())
    check_scope(handpose, members, "handpose")
    check_scope(handpose.synth, stub_members(members["synth"]), "handpose.synth")


def test_the_check_catches_a_renamed_parameter():
    tree = stub()
    fn = stub_members(tree)["kmeans"]
    fn.args.args[2].arg = "clusters"
    with pytest.raises(AssertionError):
        check_function(handpose.kmeans, fn, "kmeans")

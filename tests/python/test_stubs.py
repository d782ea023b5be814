# python/popengine.pyi, the type stubs beside the module: they name what the module has, and the defaults they
# write for Engine's keywords are the library's.
import ast
from pathlib import Path

import numpy as np
import pytest

import popengine


def stub_tree():
    stub = Path(popengine.__file__).with_name("popengine.pyi")   # beside the module, as installed
    return ast.parse(stub.read_text())


def public(names):
    return {n for n in names if not n.startswith("_")}


def test_the_stubs_name_what_the_module_has():
    tree = stub_tree()
    top = {node.name for node in tree.body if isinstance(node, (ast.ClassDef, ast.FunctionDef))}
    assert top == public(dir(popengine))
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and not node.bases:   # the exceptions' members are Python's
            members = {m.name for m in node.body if isinstance(m, ast.FunctionDef)}
            assert public(members) == public(dir(getattr(popengine, node.name))), node.name


def engine_defaults():
    engine = next(n for n in stub_tree().body if isinstance(n, ast.ClassDef) and n.name == "Engine")
    init = next(m for m in engine.body if isinstance(m, ast.FunctionDef) and m.name == "__init__")
    return {a.arg: ast.literal_eval(d) for a, d in zip(init.args.kwonlyargs, init.args.kw_defaults)
            if not (isinstance(d, ast.Constant) and d.value is Ellipsis)}


def test_the_stubs_engine_keywords_are_accepted_with_their_defaults():
    backend, walk = popengine.Backend("cpu"), popengine.walk()
    expected = popengine.Engine(backend, walk).population(3)
    defaults = engine_defaults()
    assert "population" in defaults and "resume" in defaults
    for keyword, default in defaults.items():
        genes, costs = popengine.Engine(backend, walk, **{keyword: default}).population(3)
        np.testing.assert_array_equal(genes, expected[0], err_msg=keyword)
        np.testing.assert_array_equal(costs, expected[1], err_msg=keyword)

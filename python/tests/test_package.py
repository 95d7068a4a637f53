"""The package as installed: stubs match the native module, metadata."""

import ast
from pathlib import Path

import parvo
from parvo import _parvo


def stub_names(path):
    tree = ast.parse(Path(path).read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return {n for n in names if not n.startswith("_") or n == "__version__"}


def test_stubs_name_every_native_item_and_nothing_else():
    stubs = Path(_parvo.__file__).with_name("_parvo.pyi")
    assert stubs.is_file()
    native = {n for n in dir(_parvo) if not n.startswith("_") or n == "__version__"}
    assert stub_names(stubs) == native


def test_native_class_members_are_in_the_stubs():
    tree = ast.parse(Path(_parvo.__file__).with_name("_parvo.pyi").read_text())
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            stubbed = {
                f.name for f in node.body
                if isinstance(f, ast.FunctionDef) and not f.name.startswith("_")
            }
            actual = {n for n in dir(getattr(_parvo, node.name)) if not n.startswith("_")}
            assert stubbed == actual, node.name


def test_package_is_typed_and_exports_its_api():
    assert Path(parvo.__file__).with_name("py.typed").is_file()
    for name in parvo.__all__:
        assert hasattr(parvo, name), name
    assert parvo.__version__ == "0.1.0"


def test_public_classes_and_functions_belong_to_the_package():
    # The package is split into private modules; its API still says `parvo.X`
    # (reprs, pickles, documentation). ResolvedScene is the native class.
    for name in parvo.__all__:
        obj = getattr(parvo, name)
        if name != "ResolvedScene" and callable(obj):
            assert obj.__module__ == "parvo", name

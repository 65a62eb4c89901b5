"""The package itself: its names, its stubs and its docstrings."""
import ast
import pathlib

STUBS = pathlib.Path(__file__).resolve().parents[2] / "python" / "klimt" / "__init__.pyi"


def test_stubs_name_what_the_module_has(klimt):
    tree = ast.parse(STUBS.read_text())
    stubbed = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    assert set(klimt.__all__) == stubbed
    for name in klimt.__all__:
        assert getattr(klimt, name).__doc__, name
    for cls in tree.body:
        if isinstance(cls, ast.ClassDef) and cls.name not in ("Error", "DivergenceError"):
            members = {n.name for n in cls.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("__")}
            members |= {n.target.id for n in cls.body if isinstance(n, ast.AnnAssign)}
            missing = {m for m in members if not hasattr(getattr(klimt, cls.name), m)}
            assert not missing, f"{cls.name}: {missing}"


def test_errors_are_one_hierarchy(klimt):
    assert issubclass(klimt.DivergenceError, klimt.Error) and issubclass(klimt.Error, RuntimeError)
    assert (pathlib.Path(klimt.__file__).parent / "__init__.pyi").exists()

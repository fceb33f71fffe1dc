"""House rules that keep the code readable: short functions, no import cycles, no upward imports.

Checked on the source with the AST, so they hold for every module whether a
test imports it or not.
"""

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHIPPED = sorted([*ROOT.glob("core/**/*.py"), *ROOT.glob("addon/**/*.py"), ROOT / "cli.py",
                  ROOT / "demo.py", ROOT / "__init__.py"])
MAX_LINES = 80


def module_name(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def function_lengths(source):
    """(name, line, lines without the docstring) of every function in ``source``."""
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            first = node.body[0]
            has_doc = isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
                and isinstance(first.value.value, str)
            start = first.end_lineno + 1 if has_doc else node.lineno
            yield node.name, node.lineno, node.end_lineno - start + 1


def imports(path):
    """Modules of this package that ``path`` imports (anywhere in the file), as dotted names."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom) or node.level == 0:
            continue
        base = package.split(".") if package else []
        base = base[:len(base) - (node.level - 1)] if node.level > 1 else base
        target = ".".join([*base, *([node.module] if node.module else [])])
        for alias in node.names:
            sub = f"{target}.{alias.name}" if target else alias.name
            out.add(sub if module_path(sub) is not None else target)
    return out


def module_path(name):
    base = ROOT.joinpath(*name.split(".")) if name else ROOT
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_functions_fit_on_a_screen(path):
    long = [(n, line, length) for n, line, length in function_lengths(path.read_text())
            if length > MAX_LINES]
    assert not long, f"{path.name}: functions over {MAX_LINES} lines: {long}"


def test_no_import_cycles_and_no_upward_imports():
    graph = {module_name(p): imports(p) for p in SHIPPED}
    upward = sorted((m, t) for m, ts in graph.items() for t in ts
                    if (m.startswith("addon") and (t in ("", "cli") or t == "demo"))
                    or (m.startswith("core") and not t.startswith("core")))
    assert not upward, f"upward imports: {upward}"
    # Depth-first search for a cycle among modules (package __init__ files re-export
    # their subpackages, so an edge into a package is followed into its __init__ only).
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for t in sorted(graph.get(m, ())):
            if t == m:
                continue
            if state.get(t) == "open":
                raise AssertionError(f"import cycle: {' -> '.join(stack[stack.index(t):] + [t])}")
            if t not in state:
                visit(t)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m)


def test_checkers_see_what_they_check(tmp_path):
    src = "def f():\n    '''doc'''\n" + "    x = 1\n" * 81
    assert [length for _, _, length in function_lengths(src)] == [81]
    assert "core.errors" in imports(ROOT / "core" / "jobs.py")
    assert "addon.ui.preferences" in imports(ROOT / "addon" / "ui" / "panels.py")

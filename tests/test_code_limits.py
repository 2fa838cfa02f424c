"""The project's size and comment limits on ``src/mrcascade``, read from the syntax tree.

No module over :data:`MAX_MODULE_LINES` lines, no function over :data:`MAX_FUNCTION_CODE_LINES` lines of
code (lines holding code, from the ``def`` line on: blank lines, comment lines and the docstring are not
counted), no module docstring over :data:`MAX_DOCSTRING_LINES` lines (the derivations go to ``docs/``), no
import of another module's private (underscore) name, and every ``docs/*.md`` page a docstring names exists.
Each test names every offender, not only the first.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from .conftest import ROOT

PACKAGE = ROOT / "src" / "mrcascade"
DOCS = ROOT / "docs"

MAX_MODULE_LINES = 500
MAX_FUNCTION_CODE_LINES = 80
MAX_DOCSTRING_LINES = 15

# Modules exempt from the three size limits (not from the import and docs checks): none.  An entry may only
# be added while its module is being rewritten (test_every_exemption_is_still_needed says when to remove it).
SIZE_EXEMPT: set[str] = set()

DOCS_REFERENCE = re.compile(r"\bdocs/[\w./-]+?\.md\b")
MARKDOWN_LINK = re.compile(r"\]\(([^)#\s]+\.md)(?:#[^)]*)?\)")


@dataclass(frozen=True)
class Module:
    """One parsed module of the package."""

    path: Path
    text: str
    tree: ast.Module

    @property
    def name(self) -> str:
        """Path relative to the package folder, e.g. ``control/engine.py``."""
        return self.path.relative_to(PACKAGE).as_posix()

    @property
    def lines(self) -> int:
        return len(self.text.splitlines())

    @property
    def docstring_lines(self) -> int:
        doc = ast.get_docstring(self.tree)
        return 0 if doc is None else len(doc.splitlines())

    def code_lines(self) -> set[int]:
        """Numbers of the lines holding a token of code (a string spanning lines counts on every line)."""
        skip = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
                tokenize.ENDMARKER, tokenize.ENCODING}  # fmt: skip
        lines: set[int] = set()
        for tok in tokenize.generate_tokens(io.StringIO(self.text).readline):
            if tok.type not in skip:
                lines.update(range(tok.start[0], tok.end[0] + 1))
        return lines


@cache
def modules() -> tuple[Module, ...]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        out.append(Module(path, text, ast.parse(text, filename=str(path))))
    return tuple(out)


def _docstring_span(node: ast.AST) -> range:
    body = getattr(node, "body", None)
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        if isinstance(body[0].value.value, str):
            return range(body[0].lineno, body[0].end_lineno + 1)
    return range(0)


def function_sizes(module: Module) -> list[tuple[str, int]]:
    """``(qualified name, lines of code)`` of every function and method, nested ones included."""
    code = module.code_lines()
    out = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                name = f"{prefix}{child.name}"
                doc, span = _docstring_span(child), range(child.lineno, child.end_lineno + 1)
                out.append((name, sum(1 for k in span if k in code and k not in doc)))
                visit(child, f"{name}.")
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")
            else:
                visit(child, prefix)

    visit(module.tree, "")
    return out


def long_functions(module: Module) -> list[tuple[str, int]]:
    """The entries of :func:`function_sizes` over :data:`MAX_FUNCTION_CODE_LINES`."""
    return [(name, n) for name, n in function_sizes(module) if n > MAX_FUNCTION_CODE_LINES]


def private_imports(module: Module) -> list[tuple[int, str, str]]:
    """``(line, module, name)`` of every ``from X import _name`` (dunder names are not private)."""
    out = []
    for node in ast.walk(module.tree):
        if isinstance(node, ast.ImportFrom) and node.module != "__future__":
            source = "." * node.level + (node.module or "")
            for alias in node.names:
                if alias.name.startswith("_") and not alias.name.startswith("__"):
                    out.append((node.lineno, source, alias.name))
    return out


def docstrings(module: Module):
    """``(where, text)`` of the module's docstring and of every class and function docstring."""
    for node in ast.walk(module.tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            doc = ast.get_docstring(node, clean=False)
            if doc:
                yield getattr(node, "name", "module docstring"), doc


def _sized(mods) -> list[Module]:
    return [m for m in mods if m.name not in SIZE_EXEMPT]


def test_the_package_is_found():
    names = {m.name for m in modules()}
    assert {"control/engine.py", "identification/bpnet.py", "data.py"} <= names, sorted(names)


def test_no_module_is_over_the_line_limit():
    over = [f"{m.name}: {m.lines} lines" for m in _sized(modules()) if m.lines > MAX_MODULE_LINES]
    assert not over, f"modules over {MAX_MODULE_LINES} lines (split them by topic):\n" + "\n".join(over)


def test_no_function_is_over_the_code_line_limit():
    over = [f"{m.name}: {name} has {n} lines of code" for m in _sized(modules()) for name, n in long_functions(m)]
    message = f"functions over {MAX_FUNCTION_CODE_LINES} lines of code (split them into helpers):\n"
    assert not over, message + "\n".join(over)


def test_no_module_docstring_is_over_the_limit():
    over = [f"{m.name}: {m.docstring_lines} lines" for m in _sized(modules())
            if m.docstring_lines > MAX_DOCSTRING_LINES]  # fmt: skip
    assert not over, (
        f"module docstrings over {MAX_DOCSTRING_LINES} lines (move the derivation to a page under docs/ and "
        "name it in the docstring):\n" + "\n".join(over)
    )


def test_no_module_imports_another_modules_private_names():
    found = [f"{m.name}:{line}: from {source} import {name}" for m in modules()
             for line, source, name in private_imports(m)]  # fmt: skip
    message = "imports of private names (make the name public in its module, or move it):\n"
    assert not found, message + "\n".join(found)


def test_every_docs_page_a_docstring_names_exists():
    missing = []
    for m in modules():
        for where, doc in docstrings(m):
            for ref in sorted(set(DOCS_REFERENCE.findall(doc))):
                if not (ROOT / ref).is_file():
                    missing.append(f"{m.name} ({where}): {ref}")
    assert not missing, "docstrings name docs pages that do not exist:\n" + "\n".join(missing)


def test_the_docs_index_lists_every_page_and_every_link_resolves():
    pages = sorted(p.name for p in DOCS.glob("*.md") if p.name != "README.md")
    assert pages, f"no pages under {DOCS}"
    index = (DOCS / "README.md").read_text(encoding="utf-8")
    unlisted = [p for p in pages if f"]({p})" not in index]
    broken = []
    for page in sorted(DOCS.glob("*.md")):
        for target in MARKDOWN_LINK.findall(page.read_text(encoding="utf-8")):
            if not (page.parent / target).resolve().is_file():
                broken.append(f"docs/{page.name}: {target}")
    assert not unlisted, f"pages missing from docs/README.md: {unlisted}"
    assert not broken, "links to Markdown files that do not exist:\n" + "\n".join(broken)


def _within_every_limit(name: str) -> bool | None:
    """Whether the module ``name`` is within every size limit (None: no such module)."""
    module = next((m for m in modules() if m.name == name), None)
    if module is None:
        return None
    over = module.lines > MAX_MODULE_LINES or module.docstring_lines > MAX_DOCSTRING_LINES or long_functions(module)
    return not over


def test_every_exemption_is_still_needed():
    """An exemption whose module is gone or back within the limits must be removed (none are exempt today)."""
    stale = {name: _within_every_limit(name) for name in sorted(SIZE_EXEMPT)}
    missing = [name for name, ok in stale.items() if ok is None]
    within = [name for name, ok in stale.items() if ok]
    assert not missing, f"exempt from the size limits but do not exist (remove the entries): {missing}"
    assert not within, f"within every size limit now (remove them from SIZE_EXEMPT): {within}"


def test_the_counts_match_a_hand_count():
    text = '''"""Module.

Two lines.
"""


class A:
    def f(self, x):
        """Doc
        string."""
        # a comment

        y = (x +
             1)
        s = """a
# not a comment
b"""
        return y, s
'''
    m = Module(PACKAGE / "example.py", text, ast.parse(text))
    assert (m.docstring_lines, m.lines) == (3, 18)
    assert function_sizes(m) == [("A.f", 7)]  # def, y (2 lines), s (3 lines), return
    bad = ast.parse("from __future__ import annotations\nfrom .bpnet import _split, __version__, BPNetwork\n")
    assert private_imports(Module(PACKAGE / "x.py", "", bad)) == [(2, ".bpnet", "_split")]

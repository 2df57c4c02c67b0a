"""The layer contract: rooms import only downward, no folder cycle, PyBullet only in sim/.

Read from the source with `ast` (nothing is imported): every ``import`` and
``from ... import`` of the package, at module level or inside a function, is an edge
from the importing room to the imported one.  The README's "How it is built" shows the
same layers.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

LAYERS: tuple[frozenset[str], ...] = (
    frozenset({"errors", "seeding", "geometry", "files", "records", "shapes", "surfaces", "catalog", "targets", "intervals", "__init__"}),
    frozenset({"primitives", "perception", "haptic", "models", "dirt", "runlog"}),
    frozenset({"sim"}),
    frozenset({"skills"}),
    frozenset({"sensors"}),
    frozenset({"experiments"}),
    frozenset({"cycle", "learned"}),
    frozenset({"report"}),
    frozenset({"sweep"}),
    frozenset({"api"}),
    frozenset({"cli"}),
)
"""Rooms from the bottom up.  A room may import its own modules and any room of a lower
layer; the base layer's modules (plain files of ``bootstrap/``) may also import each other.
``api`` sits above ``sweep`` because it is the face over cycle, report and sweep alike."""

LAZY_FACE: dict[str, str] = {"__init__": "api"}
"""The one upward import allowed: the package's ``__init__`` exposes `bootstrap.api`'s
functions (``bootstrap.load_run``, ...) by importing it inside its module ``__getattr__``,
on first use, so that ``import bootstrap`` stays cheap.  It must not be a module-level import."""

BASE = LAYERS[0]

EXCLUSIVE: dict[str, str] = {"pybullet": "sim", "pybullet_data": "sim", "torch": "learned", "ray": "sweep"}
"""Third-party packages that only one room may import."""


def room_of(module: str) -> str | None:
    """The room of a dotted module name of this project (None for other packages)."""
    parts = module.split(".")
    if parts[0] == "cli":
        return "cli"
    if parts[0] != "bootstrap":
        return None
    return parts[1] if len(parts) > 1 else "__init__"


def layer_of(room: str) -> int:
    for index, rooms in enumerate(LAYERS):
        if room in rooms:
            return index
    raise KeyError(f"room {room!r} is in no layer of tests/test_layers.py: place it in LAYERS")


def source_files(root: Path) -> list[Path]:
    return sorted([*(root / "bootstrap").rglob("*.py"), root / "cli.py"])


def module_name(root: Path, path: Path) -> str:
    relative = path.relative_to(root).with_suffix("")
    parts = list(relative.parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1] if len(parts) > 2 else parts
    return ".".join(parts)


def imports_of(path: Path, module: str, top_level: bool = False) -> list[tuple[int, str]]:
    """(line, imported module) of every import in ``path`` (only the module-level ones if ``top_level``); relative imports resolved."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = module.split(".")[:-1] if path.name != "__init__.py" else module.split(".")
    found: list[tuple[int, str]] = []
    for node in tree.body if top_level else ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.append((node.lineno, target))
            # ``from bootstrap import sim`` imports the room ``sim``.
            if target == "bootstrap":
                found += [(node.lineno, f"bootstrap.{alias.name}") for alias in node.names if alias.name != "__version__"]
    return found


def violations(root: Path) -> list[str]:
    """Every breach of the layer contract in the tree at ``root``, one line each."""
    problems: list[str] = []
    edges: dict[str, set[str]] = {}
    for path in source_files(root):
        module = module_name(root, path)
        room = room_of(module)
        where = path.relative_to(root)
        eager = {target for _, target in imports_of(path, module, top_level=True)}
        for line, target in imports_of(path, module):
            top = target.split(".")[0]
            if top in EXCLUSIVE and room != EXCLUSIVE[top]:
                problems.append(f"{where}:{line}: imports {top}, which only bootstrap/{EXCLUSIVE[top]}/ may import")
            other = room_of(target)
            if other is None or other == room:
                continue
            if LAZY_FACE.get(room) == other:
                if target in eager:
                    problems.append(f"{where}:{line}: imports {target} at module level; only inside __getattr__ (lazily)")
                continue
            edges.setdefault(room, set()).add(other)
            mine, theirs = layer_of(room), layer_of(other)
            if theirs > mine or (theirs == mine and not (room in BASE and other in BASE)):
                problems.append(
                    f"{where}:{line}: {room} (layer {mine}) imports {target} ({other}, layer {theirs}): "
                    "a room imports only rooms of lower layers"
                )
    problems += [f"folder cycle: {' -> '.join(cycle)}" for cycle in cycles(edges)]
    return problems


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Import cycles between rooms (depth-first search; each cycle reported once)."""
    found: list[list[str]] = []
    seen: set[frozenset[str]] = set()

    def visit(node: str, path: list[str]) -> None:
        for nxt in sorted(edges.get(node, ())):
            if nxt in path:
                cycle = path[path.index(nxt):] + [nxt]
                key = frozenset(cycle)
                if key not in seen:
                    seen.add(key)
                    found.append(cycle)
            elif len(path) < 20:
                visit(nxt, path + [nxt])

    for start in sorted(edges):
        visit(start, [start])
    return found


def test_the_package_keeps_its_layers() -> None:
    """No room imports a higher or sibling room, no folder cycle, pybullet/torch/ray only in their rooms."""
    problems = violations(ROOT)
    assert not problems, "\n".join(problems)


def test_every_room_has_a_layer() -> None:
    """Each folder and plain module of bootstrap/ is placed in a layer (a new room must be placed)."""
    rooms = {p.name for p in (ROOT / "bootstrap").iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    rooms |= {p.stem for p in (ROOT / "bootstrap").glob("*.py")}
    placed = set().union(*LAYERS)
    assert sorted(rooms - placed) == []


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    for name, text in {"bootstrap/__init__.py": "", "cli.py": "", **files}.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return tmp_path


@pytest.mark.parametrize(
    "files, expected",
    [
        ({"bootstrap/sim/__init__.py": "", "bootstrap/sim/world.py": "from bootstrap.cycle import engine\n",
          "bootstrap/cycle/__init__.py": "", "bootstrap/cycle/engine.py": ""}, "sim (layer 2) imports bootstrap.cycle"),
        ({"bootstrap/haptic/__init__.py": "", "bootstrap/haptic/x.py": "def f():\n    import pybullet\n"},
         "imports pybullet, which only bootstrap/sim/"),
        ({"bootstrap/models/__init__.py": "", "bootstrap/models/m.py": "from bootstrap.dirt.field import CELL\n",
          "bootstrap/dirt/__init__.py": "", "bootstrap/dirt/field.py": ""}, "models (layer 1) imports bootstrap.dirt.field"),
        ({"bootstrap/models/__init__.py": "", "bootstrap/models/m.py": "import torch\n"}, "imports torch"),
        ({"bootstrap/models/__init__.py": "", "bootstrap/models/m.py": "def f():\n    import ray\n"}, "imports ray"),
        ({"bootstrap/__init__.py": "from bootstrap import api\n", "bootstrap/api.py": ""}, "only inside __getattr__"),
        ({"bootstrap/sweep/__init__.py": "", "bootstrap/sweep/s.py": "from bootstrap.api import load_run\n",
          "bootstrap/api.py": ""}, "sweep (layer 8) imports bootstrap.api"),
        ({"bootstrap/report/__init__.py": "", "bootstrap/report/t.py": "from ..sim import world\n",
          "bootstrap/sim/__init__.py": "", "bootstrap/sim/world.py": "from bootstrap.report import t\n"},
         "folder cycle"),
    ],
)
def test_the_checker_finds_a_breach(tmp_path: Path, files: dict[str, str], expected: str) -> None:
    """A lower room importing a higher one, a forbidden package or a cycle is reported."""
    problems = violations(_tree(tmp_path, files))
    assert any(expected in problem for problem in problems), problems


def test_the_checker_accepts_a_downward_tree(tmp_path: Path) -> None:
    """Imports that go only downward give no problem, nor the package's lazy import of its api."""
    files = {
        "bootstrap/__init__.py": "def __getattr__(name):\n    from bootstrap import api\n    return getattr(api, name)\n",
        "bootstrap/api.py": "",
        "bootstrap/errors.py": "",
        "bootstrap/catalog.py": "from bootstrap.errors import BadInput\n",
        "bootstrap/sim/__init__.py": "",
        "bootstrap/sim/world.py": "import pybullet\nfrom bootstrap.catalog import x\n",
        "cli.py": "from bootstrap.sim import world\n",
    }
    assert violations(_tree(tmp_path, files)) == []

"""The house rules of uavmon: which room may import which, checked by reading the code.

Rooms, bottom to top: base utilities (`uavmon.errors`, `uavmon.atomic`) → model → geo → traces →
planners → sim → mission → mavlink → fly → sweep → cli. A room imports only rooms below it (and
itself). `sitl_mock` is a test vehicle: it uses base, model, geo, mission and mavlink — uavmon's
public protocol modules — and nothing above; only the CLI's `--mock` starts it, from the modules in
`MOCK_STARTERS`. `tools/` and `tests/` may import anything, except that tools never import tests.

Imports are read from the syntax tree, so an import inside a function (a lazy import) counts
as much as one at the top of the file; so does a module named in a string for `importlib`
(a registry entry such as "uavmon.planners.mdp:MdpPlanner", or f"uavmon.cli.{name}").

Usage: `python tools/layers.py` prints the rule breaks (exit 1 if any);
`python tools/layers.py --table` prints each room and the rooms it imports.
"""

from __future__ import annotations

import argparse
import ast
import re
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PRODUCT_ROOMS: tuple[str, ...] = (
    "base", "model", "geo", "traces", "planners", "sim", "mission", "mavlink", "fly", "sweep", "cli",
)
"""uavmon's rooms, bottom to top."""

BASE_MODULES = frozenset({"uavmon", "uavmon.errors", "uavmon.atomic", "uavmon.oneline_parser",
                          "uavmon.option_values"})
UNPLACED = "no room"
MOCK_MAY_IMPORT = frozenset({"base", "model", "geo", "mission", "mavlink", "sitl_mock"})
MOCK_STARTERS = frozenset({"uavmon.cli.mock_radio"})
"""The only modules that may import sitl_mock: the mock's radio for `--mock --mock-faults`
(the mock vehicle itself runs in a process of its own, `uavmon.cli.mock_process`)."""

SCANNED = ("uavmon", "sitl_mock", "tools")
MODULE_STRING = re.compile(r"(?:uavmon|sitl_mock)(?:\.\w+)+(?::\w+)?")
"""A string that is a module path (optionally `module:attribute`), as registries write them."""
TEST_MODULES = frozenset(path.stem for path in (ROOT / "tests").glob("*.py"))
"""Test helpers a file could import by their bare name (tests/ on sys.path)."""


@dataclass(frozen=True)
class Import:
    """One import statement: who imports what, where."""

    path: Path
    line: int
    importer: str
    imported: str


def module_name(path: Path, root: Path) -> str:
    """The dotted module name of a file under `root` (a package's `__init__` is the package)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _resolve(node: ast.ImportFrom, importer: str, is_package: bool) -> str:
    """The absolute module a `from … import` names, relative dots resolved against the importer."""
    if node.level == 0:
        return node.module or ""
    package = importer.split(".") if is_package else importer.split(".")[:-1]
    base = package[: len(package) - (node.level - 1)]
    return ".".join([*base, *([node.module] if node.module else [])])


def imports_of(path: Path, root: Path) -> Iterator[Import]:
    """Every import in one file, at any depth (functions, methods, `if TYPE_CHECKING:` blocks)."""
    importer = module_name(path, root)
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield Import(path, node.lineno, importer, alias.name)
        elif isinstance(node, ast.Constant | ast.JoinedStr):
            module = _module_in_string(node, root)
            if module is not None:
                yield Import(path, node.lineno, importer, module)
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(node, importer, path.name == "__init__.py")
            yield Import(path, node.lineno, importer, target)
            for alias in node.names:  # `from uavmon import cli` imports the module uavmon.cli
                module = f"{target}.{alias.name}"
                if _is_module(root, module) and room_of(module) != room_of(target):
                    yield Import(path, node.lineno, importer, module)


def _module_in_string(node: ast.Constant | ast.JoinedStr, root: Path) -> str | None:
    """The module a string names for `importlib`: a whole module path that exists under `root`,
    or the package an f-string's fixed start names (`f"uavmon.cli.{name}"` → uavmon.cli)."""
    if isinstance(node, ast.JoinedStr):
        first = node.values[0] if node.values else None
        if not (isinstance(first, ast.Constant) and isinstance(first.value, str)):
            return None
        package = first.value.rpartition(".")[0]
        return package if MODULE_STRING.fullmatch(package + ".x") and _is_module(root, package) else None
    if not isinstance(node.value, str) or not MODULE_STRING.fullmatch(node.value):
        return None
    module = node.value.partition(":")[0]
    return module if _is_module(root, module) else None


def _is_module(root: Path, module: str) -> bool:
    """True when `module` is a file or package under `root` (not a name defined in one)."""
    base = root.joinpath(*module.split("."))
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def scan(root: Path = ROOT, tops: Iterable[str] = SCANNED) -> list[Import]:
    """All imports in the Python files under `root/<top>` for each top-level directory."""
    found: list[Import] = []
    for top in tops:
        for path in sorted((root / top).rglob("*.py")):
            found.extend(imports_of(path, root))
    return found


def room_of(module: str) -> str | None:
    """The room a module lives in; None for modules outside the house (stdlib, libraries), and
    `UNPLACED` for a uavmon module no room holds yet (place it here before importing it)."""
    parts = module.split(".")
    top = parts[0]
    if top in ("sitl_mock", "tools", "tests"):
        return top
    if top in TEST_MODULES:
        return "tests"
    if top != "uavmon":
        return None
    if ".".join(parts[:2]) in BASE_MODULES:
        return "base"
    if parts[1] == "__main__":
        return "cli"
    return parts[1] if parts[1] in PRODUCT_ROOMS else UNPLACED


def wrong_arrow(imp: Import) -> str | None:
    """Why this import breaks the house rules, or None when it is allowed."""
    source, target = room_of(imp.importer), room_of(imp.imported)
    if UNPLACED in (source, target):
        unplaced = imp.importer if source == UNPLACED else imp.imported
        return f"{unplaced} is in no room: add it to tools/layers.py"
    if target is None or source == target or source == "tests":
        return None
    if source == "tools":
        return "tools must not import tests" if target == "tests" else None
    if target in ("tools", "tests"):
        return f"{source} must not import {target}"
    if source == "sitl_mock":
        if target in MOCK_MAY_IMPORT:
            return None
        return f"sitl_mock may import only {', '.join(sorted(MOCK_MAY_IMPORT - {'sitl_mock'}))}"
    if target == "sitl_mock":
        if imp.importer in MOCK_STARTERS:
            return None
        return f"only {', '.join(sorted(MOCK_STARTERS))} may import sitl_mock (the mock's door)"
    if PRODUCT_ROOMS.index(target) < PRODUCT_ROOMS.index(source):
        return None
    return f"{source} sits below {target}"


def violations(imports: Iterable[Import]) -> list[str]:
    """One line per wrong arrow: file:line, the arrow, and the rule it breaks."""
    lines = []
    for imp in imports:
        reason = wrong_arrow(imp)
        if reason is not None:
            where = imp.path.relative_to(ROOT) if imp.path.is_relative_to(ROOT) else imp.path
            lines.append(
                f"{where}:{imp.line}: {imp.importer} → {imp.imported} "
                f"({room_of(imp.importer)} → {room_of(imp.imported)}): {reason}"
            )
    return lines


def table(imports: Iterable[Import]) -> dict[str, set[str]]:
    """Each room and the other rooms it imports today."""
    arrows: dict[str, set[str]] = {}
    for imp in imports:
        source, target = room_of(imp.importer), room_of(imp.imported)
        if source is None:
            continue
        arrows.setdefault(source, set())
        if target is not None and target != source:
            arrows[source].add(target)
    return arrows


def _order(room: str) -> int:
    rooms = (*PRODUCT_ROOMS, "sitl_mock", "tools", "tests")
    return rooms.index(room) if room in rooms else len(rooms)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", action="store_true", help="print each room and what it imports")
    args = parser.parse_args(argv)
    imports = scan()
    if args.table:
        print("| room | imports |\n|---|---|")
        for room, targets in sorted(table(imports).items(), key=lambda kv: _order(kv[0])):
            print(f"| {room} | {', '.join(sorted(targets, key=_order)) or '—'} |")
        return 0
    broken = violations(imports)
    print("\n".join(broken) if broken else "layers: every import runs downhill")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())

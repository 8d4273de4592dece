"""The layout is the architecture: imports run one way, and planner/ and sitl/ stay pure.

    gcs.cli -> gcs.bench -> gcs.vehicle / gcs.mission -> gcs.field -> planner.algorithms -> planner.gcs
    -> planner.paper -> planner.routing / planner.model

``sitl`` is the stand-in for the physical vehicle: it imports neither ``planner`` nor ``gcs``, so agreement
between a prediction and a simulated flight is evidence. ``planner`` does no I/O.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
IO_MODULES = {"pymavlink", "mavsdk", "pyproj", "socket", "click", "urllib", "http", "requests", "subprocess",
              "pathlib", "shutil", "tempfile", "csv", "json", "asyncio", "os", "io", "pickle", "shelve", "sqlite3",
              "gzip", "zipfile", "tarfile", "mmap", "serial", "httpx", "aiohttp", "urllib3", "matplotlib", "folium",
              "dask", "distributed"}
#: Calls that read or write files whatever module they come from (``np.save``, ``Path.write_text``, ...).
IO_CALLS = {"open", "save", "savez", "savez_compressed", "savetxt", "load", "loadtxt", "genfromtxt", "fromfile",
            "tofile", "read_text", "write_text", "read_bytes", "write_bytes"}
#: Issue 8: no module over 400 lines (aim for 300).
MAX_MODULE_LINES = 400

#: For each package (longest prefix wins): the first-party packages it may import. Third-party imports are
#: free except where IO_MODULES applies.
ALLOWED = {
    "planner.model": {"planner.model"},
    "planner.routing": {"planner.routing"},
    "planner.paper": {"planner.model", "planner.routing", "planner.paper"},
    "planner.gcs": {"planner.model", "planner.routing", "planner.paper", "planner.gcs"},
    "planner": {"planner"},
    "sitl": {"sitl"},
    "gcs.field": {"gcs.errors", "gcs.field"},
    "gcs.mission": {"gcs.errors", "gcs.atomic", "gcs.parallel", "gcs.forked", "gcs.field", "gcs.mission", "planner"},
    "gcs.vehicle": {"gcs.errors", "gcs.atomic", "gcs.field", "gcs.mission", "gcs.vehicle", "planner.model"},
    "gcs.bench": {"gcs.errors", "gcs.atomic", "gcs.parallel", "gcs.field", "gcs.mission", "gcs.vehicle", "gcs.bench", "planner",
                  "sitl"},
    "gcs.cli": {"gcs", "planner", "sitl"},
    "gcs.errors": set(),
    "gcs.atomic": set(),
    "gcs.parallel": {"gcs.errors"},
    "gcs.forked": set(),
    "gcs": {"gcs"},
}
FIRST_PARTY = ("gcs", "planner", "sitl")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _within(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def _rule(module: str) -> str:
    return max((p for p in ALLOWED if _within(module, p)), key=len)


def _imports(path: Path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module
            # ``from gcs import atomic`` imports gcs.atomic
            yield from (f"{node.module}.{a.name}" for a in node.names if node.module in FIRST_PARTY)
        elif isinstance(node, ast.ImportFrom):
            raise AssertionError(f"{path}: relative import; the tests read imports as absolute names")


def _sources():
    return sorted(p for pkg in FIRST_PARTY for p in (ROOT / pkg).rglob("*.py"))


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_run_one_way(path):
    module = _module_name(path)
    allowed = ALLOWED[_rule(module)]
    for name in _imports(path):
        if name.split(".")[0] not in FIRST_PARTY:
            continue
        if name in FIRST_PARTY:
            continue  # ``from gcs import atomic`` also yields "gcs.atomic", which is the name checked
        assert any(_within(name, a) for a in allowed), f"{module} imports {name}"


@pytest.mark.parametrize("path", [p for p in _sources() if p.parts[len(ROOT.parts)] in ("planner",)],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_planner_does_no_io(path):
    for name in _imports(path):
        assert name.split(".")[0] not in IO_MODULES, f"{path.name} imports {name}"
    assert not _io_calls(path), f"{path.name} calls {sorted(_io_calls(path))}"


def _io_calls(path: Path) -> set[str]:
    calls = set()
    for n in ast.walk(ast.parse(path.read_text())):
        if isinstance(n, ast.Call):
            name = n.func.id if isinstance(n.func, ast.Name) else getattr(n.func, "attr", None)
            if name in IO_CALLS and (isinstance(n.func, ast.Name) or name != "load" or _on_numpy(n.func)):
                calls.add(name)
    return calls


def _on_numpy(func) -> bool:
    """``np.load`` reads a file; ``something.load()`` elsewhere need not."""
    return isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name) and func.value.id in ("np", "numpy")


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_over_400_lines(path):
    lines = len(path.read_text().splitlines())
    assert lines <= MAX_MODULE_LINES, f"{path.relative_to(ROOT)} has {lines} lines: split it by job"


def test_the_io_check_sees_file_writes_however_spelled(tmp_path):
    sample = tmp_path / "sample.py"
    for code in ("import os\n", "import numpy as np\nnp.save('x', 1)\n", "p.write_text('x')\n",
                 "with open('x') as f:\n    pass\n", "np.loadtxt('x')\n"):
        sample.write_text(code)
        names = set(_imports(sample))
        assert names & IO_MODULES or _io_calls(sample), code
    sample.write_text("result = solver.load(problem)\n")  # a method named load is not file I/O
    assert not _io_calls(sample)


def test_the_check_sees_every_package():
    seen = {_rule(_module_name(p)) for p in _sources()}
    assert {"planner.model", "planner.paper", "planner.routing", "planner.gcs", "sitl", "gcs.field",
            "gcs.mission", "gcs.vehicle", "gcs.bench", "gcs.cli"} <= seen
    assert len(_sources()) >= 60


def test_a_backwards_import_is_refused():
    def refused(module, name):
        return not any(_within(name, a) for a in ALLOWED[_rule(module)])

    assert refused("planner.model.plan", "planner.paper.fhf")
    assert refused("sitl.vehicle", "planner.model.channel")
    assert refused("gcs.mission.planning", "gcs.cli.plan")
    assert refused("gcs.vehicle.fly", "planner.paper.allocate")
    assert refused("gcs.mission.plan_json", "gcs.bench.paper")

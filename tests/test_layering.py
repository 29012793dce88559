"""The package layers, read from the source with ``ast`` (every import, top-level or inside a function).

    h2r_base                      imports none of the others
    h2r_envs   encoders           import h2r_base only (and not each other)
    h2r_eval                      imports all three; only h2r_eval.cli imports h2r_eval.cli
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("h2r_base", "h2r_envs", "encoders", "h2r_eval")
FORBIDDEN = {
    "h2r_base": {"h2r_envs", "encoders", "h2r_eval"},
    "h2r_envs": {"encoders", "h2r_eval"},
    "encoders": {"h2r_envs", "h2r_eval"},
    "h2r_eval": set(),
}


def imports_of(path: Path) -> list[tuple[int, str]]:
    """``(line, imported module)`` for every import statement in a file (relative imports resolved)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    module = ".".join(path.relative_to(ROOT).with_suffix("").parts)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            out.append((node.lineno, base))
    return out


def violations() -> list[str]:
    found = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            in_cli = path.is_relative_to(ROOT / "h2r_eval" / "cli")
            for line, name in imports_of(path):
                top = name.split(".")[0]
                if top in FORBIDDEN[pkg]:
                    found.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
                if (name == "h2r_eval.cli" or name.startswith("h2r_eval.cli.")) and not in_cli:
                    found.append(f"{path.relative_to(ROOT)}:{line} imports the CLI ({name})")
    return found


def test_no_import_breaks_the_layers():
    assert violations() == []


def test_the_checker_sees_a_violation(tmp_path, monkeypatch):
    """The rules are enforced on what ast reads: a forbidden import inside a function is found."""
    fake = tmp_path / "encoders"
    fake.mkdir()
    (fake / "bad.py").write_text("def f():\n    from h2r_eval.data import DemoStore\n    import h2r_envs.specs\n")
    for pkg in PACKAGES:
        (tmp_path / pkg).mkdir(exist_ok=True)
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    assert violations() == ["encoders/bad.py:2 imports h2r_eval.data", "encoders/bad.py:3 imports h2r_envs.specs"]


@pytest.mark.parametrize("package,absent", [
    ("encoders", ("gymnasium", "h2r_envs", "h2r_eval")),
    ("h2r_envs", ("encoders", "h2r_eval", "torch", "mujoco", "metaworld", "robosuite", "pymunk", "gym_pusht")),
])
def test_importing_a_package_loads_nothing_above_it(package, absent):
    code = (f"import sys, {package}; print(sorted(m for m in sys.modules if m.split('.')[0] in {absent!r}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]", out.stdout

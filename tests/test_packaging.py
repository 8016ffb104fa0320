"""What a user gets from an install: every subpackage, the shipped problems found by name from anywhere."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

from isolator_opt.cli import main
from isolator_opt.config import load_problem, resolve_problem, shipped_problems

from .conftest import ROOT

SHIPPED = {
    "codesign",
    "codesign_ahc",
    "codesign_phc",
    "hold_release",
    "max_hs",
    "paper",
    "payout_schedule",
    "robust_phase",
    "robust_sea",
    "seastate",
    "size_isolator",
}


def test_pyproject_names_every_subpackage() -> None:
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {
        ".".join(p.parent.relative_to(ROOT).parts)
        for p in (ROOT / "isolator_opt").rglob("__init__.py")
        if "__pycache__" not in p.parts
    }
    assert listed == found | {"isolator_opt.problems"}


def test_shipped_problems_are_found_by_name_from_anywhere(tmp_path, monkeypatch) -> None:
    assert set(shipped_problems()) == SHIPPED
    by_path = load_problem(ROOT / "problems" / "paper.toml")
    monkeypatch.chdir(tmp_path)
    assert load_problem("paper") == by_path == load_problem("paper.toml")
    assert load_problem("size_isolator").optimize.kind == "size_isolator"  # its `extends` resolved too
    # a file that exists wins over a name
    (tmp_path / "paper.toml").write_text("[isolator]\nstiffness = 3e5\n")
    assert load_problem("paper.toml").isolator.stiffness == 3e5
    assert resolve_problem("paper.toml") == "paper.toml"
    with pytest.raises(ValueError, match="shipped problems, by name: codesign, codesign_ahc, codesign_phc, hold_"):
        load_problem("no_such_case")


def test_cli_lists_the_shipped_problems_and_runs_one_by_name(tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["problems"]) == 0
    listing = capsys.readouterr().out
    assert all(name in listing for name in SHIPPED)
    assert main(["simulate", "paper", "--set", "solver.duration=14"]) == 0
    assert "paper: derived model" in capsys.readouterr().out


@pytest.mark.slow
def test_a_built_wheel_carries_the_problems_and_runs_from_an_empty_directory(tmp_path) -> None:
    """Build the wheel (as ``pip install .`` does), install it apart and land the paper case from elsewhere."""
    wheels = tmp_path / "wheels"
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(ROOT)],
        capture_output=True,
        text=True,
    )
    assert build.returncode == 0, build.stderr
    (wheel,) = wheels.glob("isolator_opt-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {f"isolator_opt/problems/{n}.toml" for n in SHIPPED} <= names
    assert "isolator_opt/solvers/hybrid/run.py" in names
    assert "isolator_opt/problems/rao/generic_crane_barge.csv" in names  # seastate.toml's vessel
    assert "isolator_opt/problems/sites/north_sea_2014_scatter.csv" in names
    site = tmp_path / "site"
    install = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)],
        capture_output=True,
        text=True,
    )
    assert install.returncode == 0, install.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    env = {**os.environ, "PYTHONPATH": str(site)}
    run = subprocess.run(
        [sys.executable, "-m", "isolator_opt", "simulate", "paper", "--set", "solver.duration=14"],
        cwd=empty,
        env=env,
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    assert "peak acceleration of G" in run.stdout
    sea = subprocess.run(
        [sys.executable, "-m", "isolator_opt", "simulate", "seastate", "--set", "solver.duration=20"],
        cwd=empty,
        env=env,
        capture_output=True,
        text=True,
    )
    assert sea.returncode == 0, sea.stderr  # the RAO table found next to the installed problem
    where = subprocess.run(
        [sys.executable, "-c", "import isolator_opt.config as c; print(c.shipped_problems()['paper'])"],
        cwd=empty,
        env=env,
        capture_output=True,
        text=True,
    )
    assert Path(where.stdout.strip()).is_relative_to(site)  # the installed copy, not the repository's
    assert not list(empty.iterdir())  # and nothing left in the working directory


def test_the_public_api_is_importable_from_the_package() -> None:
    import isolator_opt

    for name in isolator_opt.__all__:
        obj = getattr(isolator_opt, name)
        assert obj.__doc__, name
    assert isolator_opt.optimize.__name__ == "run_design_study"
    with pytest.raises(AttributeError):
        isolator_opt.no_such_name  # noqa: B018

"""Generated hostile input (hypothesis): every run ends in exactly one of three ways, whole.

Problem files, ``--set`` overrides and CLI options are generated with every
type a user can type (numbers from 1e-300 to 1e300, NaN, inf, empty, unicode,
lists, tables, paths) and thrown at ``isolator-opt simulate`` and at the
commands with their own options. Each run must end in one of

- exit 0 with finite, physically bounded metrics and whole output files;
- exit 2 with one ``error:`` line that names the file or option, the key
  and what is allowed, and no output file written;
- exit 3 with the solver status or the physical check that failed;

and never with a traceback or a partial file. The landings are cut to a few
seconds (an override appended last, which wins) so that an example takes
well under a second; the example counts are sized to keep this file near a
minute. ``test_reliability.py`` has one test per class of failure.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from isolator_opt.cli import EXIT_BAD_INPUT, EXIT_SOLVER_FAILED, main
from isolator_opt.config import load_problem

GRAVITY = 9.81
SETTINGS = settings(
    deadline=None,  # a landing takes 0.1-1 s, a refused one milliseconds
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    derandomize=True,  # CI must not pass or fail by the draw: the same examples on every run
)


def _keys() -> list[str]:
    paper = load_problem("paper")
    keys = []
    for section in dataclasses.fields(paper):
        value = getattr(paper, section.name)
        if dataclasses.is_dataclass(value):
            keys += [f"{section.name}.{f.name}" for f in dataclasses.fields(value)]
    return keys + ["sea.kind", "payout.kind", "sea.amplitudes", "payout.times", "nosuch.key", "isolator.nosuch"]


KEYS = _keys()


def _numeric_defaults() -> dict[str, float]:
    paper = load_problem("paper")
    found = {}
    for section in ("equipment", "isolator", "rope", "platform", "sea", "payout", "smoothing", "solver"):
        value = getattr(paper, section)
        for f in dataclasses.fields(value):
            x = getattr(value, f.name)
            if isinstance(x, float) and not isinstance(x, bool) and f.name != "duration":
                found[f"{section}.{f.name}"] = x
    return found


NUMERIC = _numeric_defaults()

magnitudes = st.builds(
    lambda sign, exponent, mantissa: sign * mantissa * 10.0**exponent,
    st.sampled_from([1.0, -1.0]),
    st.integers(-300, 300),
    st.floats(1.0, 9.99),
)
numbers = st.one_of(
    magnitudes,
    st.sampled_from([0.0, -0.0, math.nan, math.inf, -math.inf, 1e-300, 1e300, 1.0, 2.0, 0.5]),
    st.integers(-(10**20), 10**20),
)


def _toml_number(x: float | int) -> str:
    if isinstance(x, int):
        return str(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


texts = st.text(alphabet=st.characters(blacklist_categories=("Cs", "Cc")), max_size=12)
toml_values = st.one_of(
    numbers.map(_toml_number),
    st.booleans().map(lambda b: "true" if b else "false"),
    texts.map(json.dumps),  # a TOML basic string
    st.lists(numbers.map(_toml_number), max_size=3).map(lambda xs: "[" + ", ".join(xs) + "]"),
    st.sampled_from(['"linear"', '"quadratic"', '"harmonics"', '"nodes"', "{}", "{linear = [1, 2]}", "[]", '""']),
)
# what a user types after --set key=: TOML values and bare words and garbage
set_values = st.one_of(toml_values, texts, st.sampled_from(["", "1e", "--", "=", "[1,", "1e999", "0x10", "١٢"]))
overrides = st.lists(st.tuples(st.sampled_from(KEYS), set_values).map(lambda kv: f"{kv[0]}={kv[1]}"), max_size=3)

SHORT = ["--set", "solver.duration=6"]  # last, so it wins: before any touchdown, well under a second


def _check_outputs_whole(outputs: dict[str, Path]) -> None:
    """Each file written (by option: --json, --series, --plot) is whole, and no temporary file is left."""
    for option, path in outputs.items():
        if not path.exists():
            continue
        data = path.read_bytes()
        if option == "--json":
            json.loads(data)  # whole JSON (a cut file would not parse)
            assert b"NaN" not in data and b"Infinity" not in data
        elif option == "--series":
            rows = data.decode().splitlines()
            assert len({len(r.split(",")) for r in rows}) == 1 and len(rows) > 1
        elif option == "--plot":
            assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[-8:-4] == b"IEND"
        left = [p for p in path.parent.iterdir() if p.name.startswith(f".{path.name}") and p != path]
        assert not left, "a temporary file was left behind"


def _check_metrics(result: dict) -> None:
    """Independent bounds on a reported landing (from its own parameters, not the tool's checks)."""
    m, p = result["metrics"], result["params"]
    weight = (p["equipment"]["mass"] + p["isolator"]["plunger_mass_b"] + p["isolator"]["plunger_mass_c"]) * GRAVITY
    for key in ("peak_accel", "peak_abs_accel", "peak_tension", "final_corner_speed"):
        assert m[key] is not None and math.isfinite(m[key]), key
    assert abs(m["peak_abs_accel"]) <= 1000 * GRAVITY
    assert abs(m["peak_accel"]) <= m["peak_abs_accel"] * (1 + 1e-12)
    reach = 20 * weight / p["isolator"]["endstop_stiffness"] + 1e-3
    for stroke in m["max_stroke"]:
        assert math.isfinite(stroke) and stroke <= p["isolator"]["stroke"] + reach
    assert m["peak_tension"] >= 0.0


def _run(argv: list[str], capfd) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capfd.readouterr()
    assert "Traceback" not in out + err, err
    assert code in (0, EXIT_BAD_INPUT, EXIT_SOLVER_FAILED), (argv, code, err)
    event(f"exit {code}")  # pytest --hypothesis-show-statistics: how the runs ended
    if code == EXIT_BAD_INPUT:
        lines = [line for line in err.splitlines() if "error:" in line]
        assert len(lines) == 1, err  # one clear line
    if code == EXIT_SOLVER_FAILED:
        assert "solver failed (" in err, err  # with its status (PHYSICAL_CHECK_FAILED names the check)
    return code, out, err


@SETTINGS
@given(sets=overrides)
def test_generated_overrides_end_in_one_of_three_ways(capfd, sets: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "r.json"
        argv = ["simulate", "paper", *[a for s in sets for a in ("--set", s)], *SHORT, "--json", str(target)]
        code, _, err = _run(argv, capfd)
        if code == 0:
            _check_metrics(json.loads(target.read_text()))
        else:
            assert not target.exists()
        if code == EXIT_BAD_INPUT:
            named = [s.split("=", 1)[0] for s in sets]
            assert any(k in err for k in named), err  # the key at fault
        _check_outputs_whole({"--json": target})


# in-range but extreme: each default scaled by up to 1000 either way, or set to 0 or its sign flipped
plausible = st.lists(
    st.tuples(
        st.sampled_from(sorted(NUMERIC)),
        st.one_of(st.floats(-3.0, 3.0).map(lambda e: 10.0**e), st.sampled_from([0.0, -1.0])),
    ).map(lambda kv: f"{kv[0]}={NUMERIC[kv[0]] * kv[1]!r}"),
    min_size=1,
    max_size=4,
)


@SETTINGS
@given(sets=plausible)
def test_extreme_but_allowed_designs_end_in_one_of_three_ways(capfd, sets: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "r.json"
        argv = ["simulate", "paper", *[a for s in sets for a in ("--set", s)], *SHORT, "--json", str(target)]
        code, _, err = _run(argv, capfd)
        if code == 0:
            _check_metrics(json.loads(target.read_text()))
        elif code == EXIT_BAD_INPUT:
            assert any(s.split("=", 1)[0] in err for s in sets), err
        _check_outputs_whole({"--json": target})


@st.composite
def problem_files(draw) -> str:
    """A TOML file: random sections and keys with random values, sometimes extending a shipped problem."""
    lines = []
    if draw(st.booleans()):
        lines.append(f"extends = {draw(st.sampled_from(['paper', 'size_isolator', 'nope', '']))!r}".replace("'", '"'))
    by_section: dict[str, list[str]] = {}
    for key in draw(st.lists(st.sampled_from(KEYS), max_size=5)):
        section, name = key.split(".", 1)
        by_section.setdefault(section, []).append(f"{name} = {draw(toml_values)}")
    for section, entries in by_section.items():
        lines += [f"[{section}]", *entries]
    if draw(st.booleans()):
        lines.append(draw(st.sampled_from(["[solver", "x = ", "= 1", "[[isolator]]", "\x00", "duration = 1"])))
    return "\n".join(lines) + "\n"


@SETTINGS
@given(text=problem_files(), encoding=st.sampled_from(["utf-8", "utf-8-sig", "utf-16"]))
def test_generated_problem_files_end_in_one_of_three_ways(capfd, text: str, encoding: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "problem file.toml"
        path.write_bytes(text.replace('extends = "paper"', f'extends = "{_shipped("paper")}"').encode(encoding))
        target = Path(tmp) / "r.json"
        code, _, err = _run(["simulate", str(path), *SHORT, "--json", str(target)], capfd)
        if code == 0:
            _check_metrics(json.loads(target.read_text()))
        elif code == EXIT_BAD_INPUT:
            assert "problem file.toml" in err or "--set" in err, err  # the file (or the override) at fault
            assert not target.exists()
        _check_outputs_whole({"--json": target})


def _shipped(name: str) -> str:
    return (Path(__file__).resolve().parents[1] / "problems" / f"{name}.toml").as_posix()


paths = st.one_of(
    texts.map(lambda t: t.replace("/", "_").replace("\x00", "")),
    st.sampled_from(["", ".", "..", "/", "/dev/full", "/proc/x.json", "sub/x.json", "a.json/b.json", "ü.json", " "]),
)
suffixes = st.sampled_from(["", ".json", ".csv", ".png", ".PNG", ".txt", ".json.png"])


@SETTINGS
@given(option=st.sampled_from(["--json", "--series", "--plot"]), name=paths, suffix=suffixes)
def test_generated_output_targets_end_in_one_of_three_ways(capfd, option: str, name: str, suffix: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        raw = name + suffix
        target = raw if raw.startswith("/") or not raw else str(Path(tmp) / raw)  # never in the working directory
        code, _, err = _run(["simulate", "paper", *SHORT, option, target], capfd)
        if code == EXIT_BAD_INPUT:
            assert option in err, err
        if code == 0:
            assert target and Path(target).is_file()
            _check_outputs_whole({option: Path(target)})
        else:
            assert not [p for p in Path(tmp).rglob("*") if p.is_file()]  # nothing written


option_values = st.one_of(numbers.map(repr), texts, st.sampled_from(["", "nan", "inf", "-1", "0", "1e999", "1,2", "a"]))


@SETTINGS
@given(
    command=st.sampled_from(
        [
            ["release-velocity", "--freq", "{v}", "--amp", "0.3"],
            ["release-velocity", "--freq", "0.1", "--amp", "{v}"],
            ["release-velocity", "--freq", "0.1", "--amp", "0.3", "--duration", "{v}"],
            ["converge", "--factors", "{v}", "--set", "solver.duration=3"],
            ["reproduce", "--grid", "{v}", "--out", "{tmp}/rep", "--only-check-options"],
        ]
    ),
    value=option_values,
)
def test_generated_command_options_end_in_one_of_three_ways(capfd, command: list[str], value: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        argv = [a.format(v=value, tmp=tmp) for a in command]
        if "--only-check-options" in argv:  # reproduce itself takes a minute: only its option checks here
            argv.remove("--only-check-options")
            argv += ["--damping-points", "0"]
        code, out, err = _run(argv, capfd)
        if code == EXIT_BAD_INPUT:
            assert any(o in err for o in ("--freq", "--amp", "--duration", "--factors", "--grid", "--damping-points"))
        if code == 0:
            numbers_out = [float(w) for w in out.replace(",", " ").split() if _is_float(w)]
            assert numbers_out and np.all(np.isfinite(numbers_out))
        assert not (Path(tmp) / "rep").exists()


def _is_float(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True

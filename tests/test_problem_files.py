"""Problem files: loading, validation messages, overrides, writing."""

from __future__ import annotations

import dataclasses
import pickle
import tomllib
from pathlib import Path

import pytest

from isolator_opt.config import KIND_SECTIONS, M_PER_MIN, Problem
from isolator_opt.config.problem_files import (
    UNIT_ALIASES,
    describe_keys,
    load_problem,
    parse_override,
    problem_from_dict,
    problem_to_toml,
)
from isolator_opt.errors import ProblemError, SolverError

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "problems" / "paper.toml"


def write(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def load_error(tmp_path: Path, text: str, overrides: tuple[str, ...] = ()) -> ProblemError:
    path = write(tmp_path, text)
    with pytest.raises(ProblemError) as info:
        load_problem(path, overrides)
    return info.value


def keys_of(problem: Problem) -> set[str]:
    """Every key the problem's sections take (those chosen by kind: ``kind`` and that kind's fields)."""
    keys = set()
    for s in dataclasses.fields(Problem):
        section = getattr(problem, s.name)
        keys |= {f"{s.name}.{f.name}" for f in dataclasses.fields(section)}
        if s.name in KIND_SECTIONS:
            keys.add(f"{s.name}.kind")
    return keys


def every_key() -> set[str]:
    """Every key of every section, of every kind of the sections chosen by kind."""
    keys = keys_of(Problem())
    for name, (kinds, _) in KIND_SECTIONS.items():
        keys |= {f"{name}.{f.name}" for cls in kinds.values() for f in dataclasses.fields(cls)}
    return keys


# --------------------------------------------------------------------------- good input


def test_empty_file_is_refused(tmp_path):
    # an empty file would silently run the defaults, another problem than the one meant (issue 21)
    for text in ("", "# only a comment\n", "[isolator]\n[sea]\n"):
        path = write(tmp_path, text)
        with pytest.raises(ProblemError, match="sets nothing") as info:
            load_problem(path)
        assert str(path) in str(info.value)


def test_missing_sections_and_keys_take_defaults(tmp_path):
    p = load_problem(write(tmp_path, "[isolator]\nstiffness = 3e5\n"))
    assert p.isolator.stiffness == 3e5
    assert p.isolator.damping == Problem().isolator.damping
    assert p.equipment == Problem().equipment


def test_types_converted(tmp_path):
    p = load_problem(
        write(
            tmp_path,
            "[isolator]\nstiffness = 300000\n[rope]\nfalls = 8.0\n[sea]\nkind = 'harmonics'\n"
            "amplitudes = [1, 0.5]\nfrequencies = [0.1, 0.2]\nphases = [0, 1]\n",
        )
    )
    assert p.isolator.stiffness == 3e5 and type(p.isolator.stiffness) is float
    assert p.rope.falls == 8 and type(p.rope.falls) is int  # integral float accepted for an int
    assert p.sea.amplitudes == (1.0, 0.5) and all(type(v) is float for v in p.sea.amplitudes)
    assert p.sea.phases == (0.0, 1.0)


def test_m_per_min_aliases(tmp_path):
    p = load_problem(write(tmp_path, "[payout]\nrelease_velocity_m_per_min = 6.0\n"))
    assert p.payout.release_velocity == pytest.approx(0.1)
    p = load_problem(write(tmp_path, "[payout]\nkind = 'schedule'\ntimes = [0, 10]\nvelocities_m_per_min = [0, 6]\n"))
    assert p.payout.velocities == pytest.approx((0.0, 0.1))
    assert UNIT_ALIASES["payout"]["release_velocity_m_per_min"].factor == M_PER_MIN


def test_empty_list_for_unused_kind_is_fine(tmp_path):
    p = load_problem(write(tmp_path, "[sea]\nkind = 'sinusoid'\namplitudes = []\n[payout]\ntimes = []\n"))
    assert p == Problem()


def test_round_trip_defaults(tmp_path):
    text = problem_to_toml(Problem())
    assert load_problem(write(tmp_path, text)) == Problem()
    # the defaults' file sets every key of the default kinds explicitly
    raw = tomllib.loads(text)
    assert {f"{s}.{k}" for s, t in raw.items() for k in t} == keys_of(Problem())


def test_round_trip_other_kinds(tmp_path):
    p = Problem().replace(
        isolator={"stiffness": 1.2345678901234567e5, "damping_law": "linear", "one_way_damper": True},
        rope={"falls": 7, "length_dependent_stiffness": False},
        sea={"kind": "harmonics", "amplitudes": (0.2, 0.1), "frequencies": (0.1, 0.23), "phases": (0.0, -1.5)},
        payout={"kind": "schedule", "times": (0.0, 5.0, 12.5), "velocities": (0.0, 4 * M_PER_MIN, 0.1)},
        smoothing={"platform_gap": 3e-7},
        solver={"duration": 12.0, "jit": True},
        model={"variant": "paper"},
    )
    text = problem_to_toml(p)
    assert "# amplitude = 0.3" in text and "# ramp_time = 0.0" in text  # unused by the kind: commented out
    assert load_problem(write(tmp_path, text)) == p


def test_problem_to_toml_refuses_what_cannot_read_back():
    with pytest.raises(ValueError, match="sea.amplitude"):
        problem_to_toml(Problem().replace(sea={"kind": "calm", "amplitude": 0.5}))
    with pytest.raises(ValueError, match="equipment.mass"):
        problem_to_toml(Problem().replace(equipment={"mass": -1.0}))


def test_problem_from_dict():
    assert problem_from_dict({"isolator": {"stiffness": 5}}).isolator.stiffness == 5.0
    assert problem_from_dict(Problem().to_dict()) == Problem()
    with pytest.raises(ProblemError) as info:
        problem_from_dict({"equipment": {"mass": 0}})
    assert info.value.source == "<dict>"
    assert str(info.value) == "<dict>: equipment.mass: must be a number > 0, got 0"


# --------------------------------------------------------------------------- bad file input


def test_error_names_file_and_key(tmp_path):
    err = load_error(tmp_path, "[equipment]\nmass = -1\n")
    assert err.source == str(tmp_path / "case.toml")
    assert err.key == "equipment.mass"
    assert str(err) == f"{tmp_path / 'case.toml'}: equipment.mass: must be a number > 0, got -1"
    assert err.allowed == "a number > 0"


def test_unknown_section(tmp_path):
    err = load_error(tmp_path, "[isolater]\nstiffness = 1.0\n")
    assert err.key == "isolater"
    assert "unknown section; did you mean 'isolator'?" in str(err)
    assert "equipment, isolator, rope" in err.allowed


def test_section_not_a_table(tmp_path):
    err = load_error(tmp_path, "isolator = 3\n")
    assert err.key == "isolator" and "expected a table [isolator]" in str(err)


def test_unknown_key_with_suggestion(tmp_path):
    err = load_error(tmp_path, "[isolator]\nstiffnes = 2e6\n")
    assert err.key == "isolator.stiffnes"
    assert str(err).startswith(f"{tmp_path / 'case.toml'}: isolator.stiffnes: unknown key; did you mean 'stiffness'?")
    assert "(allowed: stiffness, damping, damping_law," in str(err)


def test_unknown_key_alias_listed(tmp_path):
    err = load_error(tmp_path, "[payout]\nrelease_velocity_m_per_s = 1\n")
    assert "did you mean 'release_velocity_m_per_min'?" in str(err)
    assert "velocities_m_per_min" in err.allowed


@pytest.mark.parametrize(
    "text, key, expected",
    [
        ("[isolator]\nstiffness = 'abc'\n", "isolator.stiffness", "expected a number, got 'abc' (str)"),
        ("[isolator]\nstiffness = true\n", "isolator.stiffness", "expected a number, got True (bool)"),
        ("[rope]\nfalls = 3.5\n", "rope.falls", "expected an integer, got 3.5 (float)"),
        ("[rope]\nfalls = true\n", "rope.falls", "expected an integer, got True (bool)"),
        ("[isolator]\none_way_damper = 1\n", "isolator.one_way_damper", "expected true or false, got 1 (int)"),
        ("[isolator]\ndamping_law = 2\n", "isolator.damping_law", "expected a string, got 2 (int)"),
        ("[sea]\namplitudes = 0.3\n", "sea.amplitudes", "expected a list of numbers, got 0.3 (float)"),
        ("[sea]\namplitudes = [0.3, 'x']\n", "sea.amplitudes", "expected a list of numbers, got [0.3, 'x'] (list)"),
    ],
)
def test_wrong_type(tmp_path, text, key, expected):
    err = load_error(tmp_path, text)
    assert err.key == key
    assert str(err).endswith(f"{key}: {expected}")


def test_negative_mass(tmp_path):
    err = load_error(tmp_path, "[equipment]\nmass = -1\n")
    assert "equipment.mass: must be a number > 0, got -1" in str(err)


def test_zero_stroke(tmp_path):
    err = load_error(tmp_path, "[isolator]\nstroke = 0.0\n")
    assert "isolator.stroke: must be a number > 0, got 0.0" in str(err)


def test_non_finite(tmp_path):
    err = load_error(tmp_path, "[equipment]\ninitial_tilt = nan\n")
    assert "equipment.initial_tilt: must be a finite number, got nan" in str(err)


def test_bad_list_values(tmp_path):
    err = load_error(tmp_path, "[payout]\nkind = 'schedule'\ntimes = [0, 2, 1]\nvelocities = [0, 0, 0]\n")
    assert "payout.times: must be a strictly increasing list" in str(err)
    err = load_error(tmp_path, "[sea]\nkind = 'harmonics'\namplitudes = [-1]\nfrequencies = [1]\nphases = [0]\n")
    assert "sea.amplitudes: must be a list of nonnegative numbers, got [-1]" in str(err)


def test_unknown_damping_law(tmp_path):
    err = load_error(tmp_path, '[isolator]\ndamping_law = "cubic"\n')
    assert err.key == "isolator.damping_law"
    laws = (
        "'linear', 'quadratic', 'orifice', 'linear_check', 'constant_force', 'hydropneumatic', 'compressible_orifice'"
    )
    assert f"isolator.damping_law: must be one of {laws}, got 'cubic'" in str(err)


def test_alias_value_checked_and_named(tmp_path):
    err = load_error(tmp_path, "[payout]\nrelease_velocity_m_per_min = -4\n")
    assert "payout.release_velocity_m_per_min: must be a number >= 0, got -4" in str(err)


def test_si_and_m_per_min_both_given(tmp_path):
    err = load_error(tmp_path, "[payout]\nrelease_velocity = 0.1\nrelease_velocity_m_per_min = 6\n")
    assert err.key == "payout.release_velocity_m_per_min"
    assert "already given as payout.release_velocity; give only one of them" in str(err)


def test_harmonics_lists_mismatched(tmp_path):
    err = load_error(
        tmp_path, "[sea]\nkind = 'harmonics'\namplitudes = [0.1, 0.2]\nfrequencies = [0.1]\nphases = [0, 0]\n"
    )
    assert err.key == "sea.frequencies"
    assert "must have equal lengths, got amplitudes 2, frequencies 1, phases 2" in str(err)


def test_harmonics_lists_missing(tmp_path):
    err = load_error(tmp_path, "[sea]\nkind = 'harmonics'\n")
    assert err.key == "sea.amplitudes"
    assert "must be a non-empty list with sea.kind = 'harmonics'" in str(err)


def test_schedule_not_starting_at_zero(tmp_path):
    err = load_error(tmp_path, "[payout]\nkind = 'schedule'\ntimes = [5, 10]\nvelocities = [0, 0.1]\n")
    assert err.key == "payout.times"
    assert "payout.times: must start at 0, got 5.0" in str(err)


def test_schedule_lengths(tmp_path):
    err = load_error(tmp_path, "[payout]\nkind = 'schedule'\ntimes = [0, 10]\nvelocities = [0.1]\n")
    assert "payout.velocities: must have as many entries as payout.times (2), got 1" in str(err)
    err = load_error(tmp_path, "[payout]\nkind = 'schedule'\n")
    assert "payout.times: must be a non-empty list with payout.kind = 'schedule'" in str(err)


@pytest.mark.parametrize(
    "text, key, kind_msg",
    [
        (
            "[payout]\nkind = 'schedule'\ntimes = [0]\nvelocities = [0.1]\nramp_time = 2\n",
            "payout.ramp_time",
            "is used only with payout.kind = 'constant' or 'hold_release', not with payout.kind = 'schedule'",
        ),
        (
            "[payout]\nkind = 'schedule'\ntimes = [0]\nvelocities = [0.1]\nrelease_velocity_m_per_min = 4\n",
            "payout.release_velocity_m_per_min",
            "is used only with payout.kind = 'constant'",
        ),
        ("[payout]\ntimes = [0, 1]\n", "payout.times", "is used only with payout.kind = 'schedule'"),
        (
            "[sea]\nkind = 'harmonics'\namplitudes = [1]\nfrequencies = [1]\nphases = [0]\namplitude = 0.3\n",
            "sea.amplitude",
            "is used only with sea.kind = 'sinusoid', not with sea.kind = 'harmonics'",
        ),
        ("[sea]\namplitudes = [0.3]\n", "sea.amplitudes", "is used only with sea.kind = 'harmonics'"),
        ("[sea]\nkind = 'calm'\nphase = 0.0\n", "sea.phase", "is used only with sea.kind = 'sinusoid'"),
    ],
)
def test_key_unused_by_kind(tmp_path, text, key, kind_msg):
    err = load_error(tmp_path, text)
    assert err.key == key
    assert kind_msg in str(err)


def test_output_interval_below_duration(tmp_path):
    err = load_error(tmp_path, "[solver]\nduration = 1.0\noutput_interval = 1.0\n")
    assert "solver.output_interval: must be < solver.duration (1.0 s), got 1.0" in str(err)


def test_toml_syntax_error_names_file_and_line(tmp_path):
    err = load_error(tmp_path, "[isolator]\nstiffness = 2e6\ndamping = = 3\n")
    assert err.source == str(tmp_path / "case.toml")
    assert str(err).startswith(f"{tmp_path / 'case.toml'}: invalid TOML: ")
    assert "line 3" in str(err)


def test_missing_file(tmp_path):
    with pytest.raises(ProblemError, match="nothere.toml: cannot read the problem file"):
        load_problem(tmp_path / "nothere.toml")


# --------------------------------------------------------------------------- overrides


@pytest.mark.parametrize(
    "text, expected",
    [
        ("isolator.stiffness=2e5", ("isolator", "stiffness", 2e5)),
        ("isolator.damping_law=linear", ("isolator", "damping_law", "linear")),
        ('isolator.damping_law="linear"', ("isolator", "damping_law", "linear")),
        (" sea.amplitudes = [0.2, 0.1] ", ("sea", "amplitudes", [0.2, 0.1])),
        ("solver.jit=true", ("solver", "jit", True)),
        ("payout.release_velocity_m_per_min=6", ("payout", "release_velocity_m_per_min", 6)),
    ],
)
def test_parse_override(text, expected):
    assert parse_override(text) == expected


def test_overrides_applied(tmp_path):
    path = write(
        tmp_path, "[isolator]\nstiffness = 2e6\ndamping_law = 'quadratic'\n[payout]\nrelease_velocity = 0.05\n"
    )
    p = load_problem(
        path, ["isolator.stiffness=2e5", "isolator.damping_law=linear", "payout.release_velocity_m_per_min=6"]
    )
    assert p.isolator.stiffness == 2e5
    assert p.isolator.damping_law == "linear"
    assert p.payout.release_velocity == pytest.approx(0.1)  # replaces the file's SI key, no "both given"


def test_later_override_wins(tmp_path):
    base = write(tmp_path, "[isolator]\nstiffness = 2e6\n")  # an empty file is refused (test_empty_file_is_refused)
    p = load_problem(base, ["payout.release_velocity=0.2", "payout.release_velocity_m_per_min=3"])
    assert p.payout.release_velocity == pytest.approx(0.05)


def test_override_switching_kind_drops_the_files_kind_keys(tmp_path):
    path = write(
        tmp_path,
        "[payout]\nkind = 'constant'\nrelease_velocity_m_per_min = 4.0\nramp_time = 0.0\ntimes = []\nvelocities = []\n",
    )
    p = load_problem(path, ["payout.kind=schedule", "payout.times=[0, 10]", "payout.velocities_m_per_min=[0, 6]"])
    assert p.payout.kind == "schedule"
    assert p.payout.velocities == pytest.approx((0.0, 0.1))
    assert not hasattr(p.payout, "release_velocity")  # the file's constant-kind entries were dropped
    # but an override the final kind does not use is still an error
    with pytest.raises(ProblemError) as info:
        load_problem(path, ["payout.ramp_time=2", "payout.kind=schedule", "payout.times=[0]", "payout.velocities=[0]"])
    assert info.value.source == "--set" and info.value.key == "payout.ramp_time"
    # and the dropped file entries were still checked
    bad = write(tmp_path, "[payout]\nramp_time = -1\n", "bad.toml")
    with pytest.raises(ProblemError, match="bad.toml: payout.ramp_time: must be a number >= 0"):
        load_problem(bad, ["payout.kind=schedule", "payout.times=[0]", "payout.velocities=[0]"])


def test_override_switching_kind_blames_set_for_missing_lists(tmp_path):
    err = load_error(tmp_path, "[isolator]\nstiffness = 2e6\n", ("sea.kind=harmonics",))
    assert err.source == "--set" and err.key == "sea.amplitudes"


@pytest.mark.parametrize(
    "text, key, fragment",
    [
        (
            "isolator.stiffness",
            "isolator.stiffness",
            "malformed override 'isolator.stiffness'; expected section.key=value",
        ),
        (
            "stiffness=2e5",
            "stiffness",
            "no section in 'stiffness=2e5'; expected section.key=value, e.g. isolator.stiffness=2e5; "
            "did you mean 'isolator.stiffness'?",
        ),
        ("damping=1", "damping", "did you mean 'isolator.damping' or 'rope.damping'?"),
        ("isolater.stiffness=2", "isolater.stiffness", "unknown section; did you mean 'isolator'?"),
        ("isolator.stifness=2", "isolator.stifness", "unknown key; did you mean 'stiffness'?"),
        (
            "payout.release_velocity_m_per_mn=2",
            "payout.release_velocity_m_per_mn",
            "did you mean 'release_velocity_m_per_min'?",
        ),
    ],
)
def test_malformed_or_unknown_override(tmp_path, text, key, fragment):
    with pytest.raises(ProblemError) as info:
        parse_override(text)
    assert info.value.source == "--set"
    assert info.value.key == key
    assert str(info.value).startswith(f"--set: {key}: ")
    assert fragment in str(info.value)
    # load_problem rejects it the same way
    with pytest.raises(ProblemError, match="^--set: "):
        load_problem(write(tmp_path, "[isolator]\nstiffness = 2e6\n"), [text])


def test_override_value_type_wrong(tmp_path):
    path = write(tmp_path, "[isolator]\nstiffness = 2e6\n")
    with pytest.raises(ProblemError) as info:
        load_problem(path, ["isolator.stiffness=abc"])
    assert info.value.source == "--set" and info.value.key == "isolator.stiffness"
    assert str(info.value) == "--set: isolator.stiffness: expected a number, got 'abc' (str)"
    with pytest.raises(ProblemError, match=r"^--set: isolator.damping_law: must be one of 'linear', 'quadratic'"):
        load_problem(path, ["isolator.damping_law=cubic"])


def test_file_errors_blame_the_file_not_set(tmp_path):
    err = load_error(tmp_path, "[equipment]\nmass = -1\n", ("isolator.stiffness=2e5",))
    assert err.source == str(tmp_path / "case.toml")


# --------------------------------------------------------------------------- misc


def test_describe_keys_lists_every_key():
    text = describe_keys()
    keys = {line.split()[0] for line in text.splitlines()[2:]}
    aliases = {f"{s}.{a}" for s, table in UNIT_ALIASES.items() for a in table}
    assert keys == every_key() | aliases
    assert "isolator.stiffness" in text and "N/m" in text and "spring stiffness" in text


def test_errors_pickle():
    err = ProblemError("f.toml", "isolator.stiffness", "must be a number >= 0, got -1", "a number >= 0")
    back = pickle.loads(pickle.dumps(err))
    assert str(back) == str(err) and back.key == err.key and back.allowed == err.allowed
    assert isinstance(err, ValueError)
    s = pickle.loads(pickle.dumps(SolverError("IDAS failed at t = 3 s", "IDA_CONV_FAIL")))
    assert s.status == "IDA_CONV_FAIL" and str(s) == "IDAS failed at t = 3 s" and isinstance(s, RuntimeError)


def test_paper_problem_file_sets_every_key():
    if not PAPER.exists():
        pytest.skip(f"{PAPER} does not exist yet")
    problem = load_problem(PAPER)
    assert isinstance(problem, Problem)
    raw = tomllib.loads(PAPER.read_text(encoding="utf-8"))
    given = set()
    for section, table in raw.items():
        for key in table:
            alias = UNIT_ALIASES.get(section, {}).get(key)
            given.add(f"{section}.{alias.field if alias else key}")
    # [optimize] is what the optimisation problem files (extends = "paper.toml") add
    expected = {k for k in keys_of(problem) if not k.startswith("optimize.")}
    assert given == expected, f"not set explicitly: {sorted(expected - given)}"

"""Case-file schema (cases/config.py): one-line ConfigErrors, SI conversion, overrides, TOML echo."""
from __future__ import annotations

import dataclasses
import json
import math
import pickle
import tomllib
from pathlib import Path

import pytest

from railwear.cases.config import CaseFile, ConfigError, load_case, parse_case

ROOT = Path(__file__).resolve().parents[1]
CASES_DIR = ROOT / "railwear" / "examples"
SHIPPED = sorted(p for p in CASES_DIR.glob("*.toml") if "base_case" not in p.read_text())  # cases, not sweeps


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def _toml_value(v) -> str:
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    if isinstance(v, float) and math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return json.dumps(v, ensure_ascii=False)


def to_toml(data: dict) -> str:
    """Minimal test-side TOML writer (tables, nested tables, scalars, arrays)."""
    out: list[str] = []

    def table(name, d):
        out.append(f"[{name}]")
        for k, v in d.items():
            if not isinstance(v, dict):
                out.append(f'"{k}" = {_toml_value(v)}')
        for k, v in d.items():
            if isinstance(v, dict):
                table(f'{name}."{k}"', v)

    for k, v in data.items():
        if isinstance(v, dict):
            table(f'"{k}"', v)
        else:
            out.insert(0, f'"{k}" = {_toml_value(v)}')
    return "\n".join(out) + "\n"


_DELETE = object()


def with_key(data: dict, dotted: str, value) -> dict:
    """Deep copy of ``data`` with ``dotted`` set to ``value`` (``_DELETE`` removes it)."""
    data = json.loads(json.dumps(data))
    keys = dotted.split(".")
    node = data
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    if value is _DELETE:
        node.pop(keys[-1], None)
    else:
        node[keys[-1]] = value
    return data


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    """tmp/cases/ holds the case; tmp/lines/line.csv, tmp/profiles/{w.prw,w.csv,r.prr} exist."""
    (tmp_path / "cases").mkdir()
    (tmp_path / "lines").mkdir()
    (tmp_path / "profiles").mkdir()
    (tmp_path / "lines" / "line.csv").write_text("kind,length_m\nstraight,100\n")
    for name in ("w.prw", "w.csv", "r.prr", "w.txt"):
        (tmp_path / "profiles" / name).write_text("0 0\n")
    return tmp_path / "cases"


BASE = {"vehicle": {"load": "laden"}, "line": {"file": "../lines/line.csv"}}


def parse(data: dict, folder: Path, name: str = "c.toml"):
    path = folder / name
    path.write_text(to_toml(data), encoding="utf-8")
    return load_case(path)


def assert_one_line(exc: ConfigError, path: Path, key: str) -> str:
    text = str(exc)
    assert "\n" not in text and "Traceback" not in text and "pydantic" not in text.lower(), text
    assert "errors.pydantic.dev" not in text and "validation error" not in text.lower(), text
    prefix = f"{path}: {key}: "
    assert text.startswith(prefix), f"expected prefix {prefix!r}, got {text!r}"
    assert len(text) > len(prefix), text
    assert exc.file == str(path) and exc.key == key
    assert isinstance(exc, ValueError)
    return text[len(prefix):]


# ---------------------------------------------------------------------------------------------
# every field's bad-value path
# ---------------------------------------------------------------------------------------------
BAD = [
    # (dotted key to set, value, expected key path in the error, reason substring)
    # [vehicle]
    ("vehicle.load", _DELETE, "vehicle.load", "required"),
    ("vehicle.load", "full", "vehicle.load", "'tare' or 'laden'"),
    ("vehicle.load", 1, "vehicle.load", "got 1"),
    ("vehicle.k_outer_kN_per_m", "498", "vehicle.k_outer_kN_per_m", "number"),
    ("vehicle.k_outer_kN_per_m", True, "vehicle.k_outer_kN_per_m", "number"),
    ("vehicle.k_outer_kN_per_m", 99.0, "vehicle.k_outer_kN_per_m", "100"),
    ("vehicle.k_outer_kN_per_m", 1201, "vehicle.k_outer_kN_per_m", "1200"),
    ("vehicle.k_outer_kN_per_m", float("nan"), "vehicle.k_outer_kN_per_m", "finite"),
    ("vehicle.k_inner_kN_per_m", -1.0, "vehicle.k_inner_kN_per_m", "0"),
    ("vehicle.k_inner_kN_per_m", "800", "vehicle.k_inner_kN_per_m", "number"),
    ("vehicle.k_inner_kN_per_m", 1600.0, "vehicle.k_inner_kN_per_m", "2000"),
    ("vehicle.k_outr_kN_per_m", 500.0, "vehicle.k_outr_kN_per_m", "did you mean 'k_outer_kN_per_m'"),
    ("vehicle.primary.lenoir_muu", 0.3, "vehicle.primary.lenoir_muu", "did you mean 'lenoir_mu'"),
    ("vehicle.primary.k_outer", 5e5, "vehicle.primary.k_outer", "k_outer_kN_per_m"),
    ("vehicle.primary.lenoir_mu", 2.0, "vehicle.primary.lenoir_mu", "[0, 1]"),
    ("vehicle.primary.lenoir_mu", "0.3", "vehicle.primary.lenoir_mu", "number"),
    ("vehicle.primary", 3, "vehicle.primary", "must be a table"),
    ("vehicle.primary.lenoir_stick_stiffness", 0.0, "vehicle.primary.lenoir_stick_stiffness", "(0, inf]"),
    ("vehicle.side_bearer.stick_stiffnes", 1e6, "vehicle.side_bearer.stick_stiffnes", "did you mean 'stick_stiffness'"),
    ("vehicle.side_bearer.stick_stiffness", -1.0, "vehicle.side_bearer.stick_stiffness", "(0, inf]"),
    ("vehicle.side_bearer.mu", 1.2, "vehicle.side_bearer.mu", "[0, 1]"),
    ("vehicle.centre_pivot.mu", -0.1, "vehicle.centre_pivot.mu", "[0, 1]"),
    ("vehicle.centre_pivot.stick_stiffness", 0.0, "vehicle.centre_pivot.stick_stiffness", "(0, inf]"),
    ("vehicle.centre_pivot.radius", 0.1, "vehicle.centre_pivot.radius", "unknown"),
    ("vehicle.wagon.wheel_rail_friction", 0.3, "vehicle.wagon.wheel_rail_friction", "contact.mu"),
    ("vehicle.wagon.back_to_back", 1.36, "vehicle.wagon.back_to_back", "track.flange_back_mm"),
    ("vehicle.wagon.primary", 1.0, "vehicle.wagon.primary", "unknown"),
    ("vehicle.wagon.wheel_diameter", 3.0, "vehicle.wagon.wheel_diameter", "1.5"),
    ("vehicle.wagon.n_spring_sets", 1.5, "vehicle.wagon.n_spring_sets", "int"),
    ("vehicle", 3, "vehicle", "table"),
    # [wheel]
    ("wheel.profile", "S1003", "wheel.profile", "unknown wheel profile"),
    ("wheel.profile", "S1002A120", "wheel.profile", "outside"),
    ("wheel.profile", 1002, "wheel.profile", "string"),
    ("wheel.a", 0.89, "wheel.a", "0.9"),
    ("wheel.a", 1.11, "wheel.a", "1.1"),
    ("wheel.a", "1.0", "wheel.a", "number"),
    ("wheel.file", "../profiles/nope.prw", "wheel.file", "not found"),
    ("wheel.file", "../profiles/w.txt", "wheel.file", ".prw or .csv"),
    ("wheel.file", 3, "wheel.file", "string"),
    ("wheel.per_wheel.5L", "S1002", "wheel.per_wheel.5L", "unknown wheel name"),
    ("wheel.per_wheel.1L", "S1002X", "wheel.per_wheel.1L", "unknown wheel profile"),
    ("wheel.per_wheel.2R", "../profiles/nope.csv", "wheel.per_wheel.2R", "not found"),
    ("wheel.per_wheel.1L", 1.03, "wheel.per_wheel.1L", "string"),
    ("wheel.colour", "red", "wheel.colour", "unknown key"),
    # [rail]
    ("rail.profile", "49E1", "rail.profile", "'60E1'"),
    ("rail.inclination", "1:abc", "rail.inclination", "1/40"),
    ("rail.inclination", "1:2", "rail.inclination", "steeper"),
    ("rail.inclination", 40, "rail.inclination", "string"),
    ("rail.file", "../profiles/nope.prr", "rail.file", "not found"),
    ("rail.file", "../profiles/w.prw", "rail.file", ".prr"),
    ("rail.cant", 1, "rail.cant", "unknown key"),
    # [line]
    ("line", _DELETE, "line", "required table"),
    ("line.file", _DELETE, "line.file", "required"),
    ("line.file", "../lines/missing.csv", "line.file", "not found"),
    ("line.file", "", "line.file", "empty"),
    ("line.file", 7, "line.file", "string"),
    ("line.stretch_km", [2.0, 1.0], "line.stretch_km", "s0 < s1"),
    ("line.stretch_km", [-1.0, 1.0], "line.stretch_km", "0 <= s0"),
    ("line.stretch_km", [1.0, 1.0], "line.stretch_km", "s0 < s1"),
    ("line.stretch_km", [0.0, 1.0, 2.0], "line.stretch_km", "2"),
    ("line.stretch_km", [1.0], "line.stretch_km", "at least 2"),
    ("line.stretch_km", 2.5, "line.stretch_km", "must be an array"),
    ("line.stretch_km", [0.0, "2"], "line.stretch_km[1]", "number"),
    ("line.direction", "backward", "line.direction", "'forward' or 'reverse'"),
    ("line.v_stop_kmh", 0.0, "line.v_stop_kmh", "greater than 0"),
    ("line.v_stop_kmh", 100.0, "line.v_stop_kmh", "60"),
    ("line.speed", 3, "line.speed", "unknown key"),
    # [track]
    ("track.irregularity", "medium", "track.irregularity", "'none', 'low' or 'high'"),
    ("track.seed", -1, "track.seed", "0"),
    ("track.seed", 1.5, "track.seed", "integer"),
    ("vehicle.wagon.wheel_diameter", float("nan"), "vehicle.wagon.wheel_diameter", "finite number"),
    ("vehicle.wagon.wheel_diameter", "big", "vehicle.wagon.wheel_diameter", "valid number"),
    ("track.model", "flexible", "track.model", "'rigid' or 'discrete'"),
    ("track.gauge_mm", 1399.0, "track.gauge_mm", "1400"),
    ("track.gauge_mm", 1471, "track.gauge_mm", "1470"),
    ("track.gauge_mm", "1435", "track.gauge_mm", "number"),
    ("track.flange_back_mm", 1339.0, "track.flange_back_mm", "1340"),
    ("track.flange_back_mm", 1381.0, "track.flange_back_mm", "1380"),
    ("track.gage_mm", 1435, "track.gage_mm", "did you mean 'gauge_mm'"),
    # [contact]
    ("contact.mu", 0.0, "contact.mu", "greater than 0"),
    ("contact.mu", 1.5, "contact.mu", "1"),
    ("contact.mu", "0.3", "contact.mu", "number"),
    ("contact.fastrip_grid", [4, 50], "contact.fastrip_grid[0]", "5"),
    ("contact.fastrip_grid", [50, 201], "contact.fastrip_grid[1]", "200"),
    ("contact.fastrip_grid", [50, 50, 50], "contact.fastrip_grid", "2"),
    ("contact.fastrip_grid", [50.0, 50], "contact.fastrip_grid[0]", "integer"),
    ("contact.creep_law", "polach", "contact.creep_law", "'fastrip-table'"),
    ("contact.method", "cfast", "contact.method", "'fastrip', 'fastsim' or 'fastsim-parabolic'"),
    ("contact.friction", 0.3, "contact.friction", "unknown key"),
    # [wear]
    ("wear.law", "zobory", "wear.law", "'usfd'"),
    ("wear.step_mm", 0.0, "wear.step_mm", "greater than 0"),
    ("wear.step_mm", 0.2, "wear.step_mm", "0.1"),
    ("wear.smoothing_fraction", 0.0, "wear.smoothing_fraction", "greater than 0"),
    ("wear.smoothing_fraction", 0.6, "wear.smoothing_fraction", "0.5"),
    ("wear.smoothing_passes", 0, "wear.smoothing_passes", "greater than or equal to 1"),
    ("wear.smoothing_passes", 2.0, "wear.smoothing_passes", "integer"),
    ("wear.mileage_km", 0.0, "wear.mileage_km", "greater than 0"),
    ("wear.mileage_km", "1000", "wear.mileage_km", "number"),
    ("wear.trips", 0, "wear.trips", "1"),
    ("wear.trips", 2.0, "wear.trips", "integer"),
    ("wear.round_trip", "yes", "wear.round_trip", "boolean"),
    ("wear.step", 0.01, "wear.step", "did you mean 'step_mm'"),
    # [wear] long-term keys (issue 19)
    ("wear.until", "limit", "wear.until", "'mileage' or 'reprofile'"),
    ("wear.max_mileage_km", 1000.0, "wear.max_mileage_km", "only used with until = 'reprofile'"),
    ("wear.max_steps", 0, "wear.max_steps", "1"),
    ("wear.step_control", "auto", "wear.step_control", "'fixed' or 'adaptive'"),
    ("wear.step_max_mm", 0.05, "wear.step_max_mm", "only used with step_control = 'adaptive'"),
    ("wear.step_growth", 1.5, "wear.step_growth", "only used with step_control = 'adaptive'"),
    ("wear.limits.sh_max_mm", 0.0, "wear.limits.sh_max_mm", "greater than 0"),
    ("wear.limits.sd_min_mm", -22.0, "wear.limits.sd_min_mm", "greater than 0"),
    ("wear.limits.sd_max_mm", 0.0, "wear.limits.sd_max_mm", "greater than 0"),
    ("wear.limits.qr_min_mm", 0.0, "wear.limits.qr_min_mm", "greater than 0"),
    ("wear.limits.qr_min_mm", "6.5", "wear.limits.qr_min_mm", "number"),
    ("wear.limits.sd_min_mm", 33.0, "wear.limits.sd_min_mm", "must be < sd_max_mm"),
    ("wear.limits.stop_on", ["Sd"], "wear.limits.stop_on[0]", "'Sh_max', 'Sd_min', 'Sd_max' or 'qR_min'"),
    ("wear.limits.stop_on", [], "wear.limits.stop_on", "at least 1"),
    ("wear.limits.stop_on", ["qR_min", "qR_min"], "wear.limits.stop_on[1]", "listed twice"),
    ("wear.limits.sh_max", 36.0, "wear.limits.sh_max", "did you mean 'sh_max_mm'"),
    # [solver]
    ("solver.step_s", 1e-5, "solver.step_s", "0.0001"),
    ("solver.step_s", 0.02, "solver.step_s", "0.01"),
    ("solver.step_s", float("inf"), "solver.step_s", "finite"),
    ("solver.spectral_radius", 0.4, "solver.spectral_radius", "0.5"),
    ("solver.spectral_radius", 1.01, "solver.spectral_radius", "1"),
    ("solver.step_halvings", 4, "solver.step_halvings", "3"),
    ("solver.step_halvings", -1, "solver.step_halvings", "0"),
    ("solver.step_halvings", 1.5, "solver.step_halvings", "integer"),
    ("solver.method", "bdf", "solver.method", "unknown key"),
    # [output]
    ("output.folder", 3, "output.folder", "string"),
    ("output.folder", " ", "output.folder", "empty"),
    ("output.sample_every_m", 0.0, "output.sample_every_m", "greater than 0"),
    ("output.sample_every_m", 6.0, "output.sample_every_m", "5"),
    ("output.thin_samples", 0, "output.thin_samples", "1"),
    ("output.thin_samples", 2.5, "output.thin_samples", "integer"),
    ("output.figures", "yes", "output.figures", "boolean"),
    ("output.format", "csv", "output.format", "unknown key"),
    ("output.profiles_at_km", [10000.0, 5000.0], "output.profiles_at_km[1]", "must increase"),
    ("output.profiles_at_km", [0.0], "output.profiles_at_km[0]", "> 0"),
    ("output.checkpoint", "yes", "output.checkpoint", "boolean"),
    # [traffic]
    ("traffic.legs", [], "traffic.legs", "at least 1"),
    ("traffic.legs", "reverse", "traffic.legs", "array"),
    ("traffic.stretch_km", [0.0, 1.0], "traffic.legs", "required key is missing"),
    # top level
    ("vehicles", {"load": "tare"}, "vehicles", "did you mean 'vehicle'"),
    ("name", "x", "name", "unknown key"),
]


@pytest.mark.parametrize("dotted, value, key, reason", BAD,
                         ids=[(f"{b[0]}=<deleted>" if b[1] is _DELETE else f"{b[0]}={b[1]!r}")[:60] for b in BAD])
def test_bad_value_one_line(folder, dotted, value, key, reason):
    path = folder / "c.toml"
    with pytest.raises(ConfigError) as ei:
        parse(with_key(BASE, dotted, value), folder)
    got = assert_one_line(ei.value, path, key)
    assert reason.lower() in got.lower(), got


def test_two_wheel_sources_is_an_error(folder):
    data = with_key(with_key(BASE, "wheel.profile", "S1002"), "wheel.a", 1.0)
    with pytest.raises(ConfigError) as ei:
        parse(data, folder)
    assert "only one of" in assert_one_line(ei.value, folder / "c.toml", "wheel.a")
    data = with_key(with_key(BASE, "wheel.a", 1.0), "wheel.file", "../profiles/w.prw")
    with pytest.raises(ConfigError) as ei:
        parse(data, folder)
    assert_one_line(ei.value, folder / "c.toml", "wheel.file")


def test_mileage_and_trips_is_an_error(folder):
    data = with_key(with_key(BASE, "wear.mileage_km", 100.0), "wear.trips", 2)
    with pytest.raises(ConfigError) as ei:
        parse(data, folder)
    assert "at most one" in assert_one_line(ei.value, folder / "c.toml", "wear.trips")


def test_k_sum_limit_names_k_outer_when_k_inner_default(folder):
    # with the default k_inner the sum is always 1306: fine at both ends of the range
    for k in (100.0, 1200.0):
        case = parse(with_key(BASE, "vehicle.k_outer_kN_per_m", k), folder)
        assert case.vehicle.k_outer + case.vehicle.k_inner == pytest.approx(1306e3)


def test_toml_syntax_error(folder):
    path = folder / "broken.toml"
    path.write_text('[vehicle]\nload = "laden\n')
    with pytest.raises(ConfigError) as ei:
        load_case(path)
    assert "invalid TOML" in assert_one_line(ei.value, path, "(syntax)")


def test_missing_and_undecodable_case_file(folder):
    path = folder / "nope.toml"
    with pytest.raises(ConfigError) as ei:
        load_case(path)
    assert_one_line(ei.value, path, "(file)")
    bad = folder / "latin1.toml"
    bad.write_bytes('[vehicle]\nload = "läden"\n'.encode("latin-1"))
    with pytest.raises(ConfigError) as ei:
        load_case(bad)
    assert "UTF-8" in assert_one_line(ei.value, bad, "(file)")


def test_parse_case_source_in_error():
    with pytest.raises(ConfigError) as ei:
        parse_case("[vehicle]\nload = 'laden'\n")
    assert str(ei.value) == "<string>: line: required table is missing"


def test_cli_style_line():
    """What the CLI prints: ``ConfigError: <file>: <key.path>: <reason>``."""
    with pytest.raises(ConfigError) as ei:
        parse_case('[vehicle]\nload = "tare"\nk_outer_kN_per_m = 50\n[line]\nfile = "x"\n', "a.toml")
    line = f"{type(ei.value).__name__}: {ei.value}"
    assert line == ("ConfigError: a.toml: vehicle.k_outer_kN_per_m: must be greater than or equal "
                    "to 100, got 50")


# ---------------------------------------------------------------------------------------------
# every field is documented
# ---------------------------------------------------------------------------------------------
def _section_models():
    """Every table model of the schema: the sections ([traffic] is optional) and the models nested
    in them ([wear.limits], the legs of [traffic])."""
    from pydantic import BaseModel

    def models(ann):
        for a in (ann, *getattr(ann, "__args__", ())):
            if isinstance(a, type) and issubclass(a, BaseModel):
                yield a

    out, todo = [], [m for f in CaseFile.model_fields.values() for m in models(f.annotation)]
    while todo:
        m = todo.pop(0)
        if m not in out:
            out.append(m)
            todo += [n for f in m.model_fields.values() for n in models(f.annotation)]
    return out


def test_every_field_documented():
    for model in _section_models():
        for name, f in model.model_fields.items():
            d = f.description or ""
            assert len(d) > 30, f"{model.__name__}.{name}: no description"
            assert "default" in d.lower() or "REQUIRED" in d, f"{model.__name__}.{name}: default not documented"
            assert "→ case." in d, f"{model.__name__}.{name}: Case attribute not documented"


# ---------------------------------------------------------------------------------------------
# shipped cases
# ---------------------------------------------------------------------------------------------
def test_shipped_cases_present():
    names = {p.name for p in SHIPPED}
    assert {"demo_short.toml", "ruebeland_s1002.toml", "ruebeland_s1002a103.toml",
            "test_curve.toml"} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_case_parses(path):
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    line_file = (path.parent / data["line"]["file"]).resolve()
    if not line_file.is_file():
        pytest.skip(f"line file {line_file} of {path.name} does not exist yet")
    case = load_case(path)
    assert case.name == path.stem and case.source == str(path)
    assert case.line.file == line_file
    assert case.vehicle.load in ("tare", "laden")
    assert parse_case(case.to_toml(), source=case.source) == case


def test_shipped_case_contents():
    expect = {
        "demo_short": dict(profile="S1002", a=1.0, line="ruebeland.csv", stretch=(0.0, 2500.0),
                           irregularity="low", seed=1),
        "ruebeland_s1002": dict(profile="S1002", a=1.0, line="ruebeland.csv", stretch=None),
        "ruebeland_s1002a103": dict(profile="S1002A103", a=1.03, line="ruebeland.csv", stretch=None),
        "test_curve": dict(profile="S1002", a=1.0, line="curve_r300.csv", irregularity="none"),
    }
    for name, exp in expect.items():
        path = CASES_DIR / f"{name}.toml"
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        if not (path.parent / data["line"]["file"]).is_file():
            continue  # reported by test_shipped_case_parses
        case = load_case(path)
        assert case.vehicle.load == "laden"
        assert case.vehicle.k_outer == pytest.approx(498e3)
        assert case.wheel.profile == exp["profile"] and case.wheel.a == pytest.approx(exp["a"])
        assert case.line.file.name == exp["line"] and case.line.direction == "forward"
        assert case.wear.round_trip is False
        assert case.wear.trips in (None, 1) and case.wear.mileage is None
        if "stretch" in exp:
            assert case.line.stretch == exp["stretch"]
        if "irregularity" in exp:
            assert case.track.irregularity == exp["irregularity"]
        if "seed" in exp:
            assert case.track.seed == exp["seed"]


# ---------------------------------------------------------------------------------------------
# defaults and unit conversion
# ---------------------------------------------------------------------------------------------
def test_defaults(folder):
    c = parse(BASE, folder)
    assert c.vehicle.load == "laden"
    assert c.vehicle.k_outer == pytest.approx(498e3) and c.vehicle.k_inner == pytest.approx(808e3)
    assert c.vehicle.primary_overrides == {} and c.vehicle.wagon_overrides == {}
    assert (c.wheel.profile, c.wheel.a, c.wheel.file, c.wheel.per_wheel) == ("S1002", 1.0, None, {})
    assert c.rail.profile == "60E1" and c.rail.inclination == "line" and c.rail.file is None
    assert c.rail.inclination_rad is None                       # follows the line file
    assert c.line.stretch is None and c.line.direction == "forward"
    assert c.line.v_stop == pytest.approx(10 / 3.6)
    assert (c.track.irregularity, c.track.seed, c.track.model) == ("low", 1, "discrete")
    assert c.track.gauge == pytest.approx(1.435) and c.track.flange_back == pytest.approx(1.360)
    assert c.contact.mu == 0.35 and c.contact.grid == (50, 50)
    assert c.contact.creep_law == "fastrip-table" and c.contact.method == "fastrip"
    assert c.wear.law == "usfd" and c.wear.step == pytest.approx(1e-5)
    assert c.wear.smoothing_fraction == 0.05 and c.wear.smoothing_passes == 2
    assert c.wear.mileage is None and c.wear.trips is None and c.wear.round_trip is False
    assert c.solver.step == 0.005 and c.solver.spectral_radius == 0.7 and c.solver.step_halvings == 1
    assert c.output.folder == Path("out") and c.output.sample_every == 0.1
    assert c.output.thin_samples == 10 and c.output.figures is True
    assert c.name == "c"


def test_unit_conversion(folder):
    data = {
        "vehicle": {"load": "tare", "k_outer_kN_per_m": 600, "k_inner_kN_per_m": 900.5},
        "line": {"file": "../lines/line.csv", "stretch_km": [0.5, 2.25], "v_stop_kmh": 36.0},
        "track": {"gauge_mm": 1450, "flange_back_mm": 1358.5},
        "wear": {"step_mm": 0.02, "mileage_km": 12.5},
        "rail": {"inclination": "1:20"},
        "output": {"sample_every_m": 0.25},
    }
    c = parse(data, folder)
    assert c.vehicle.k_outer == pytest.approx(600e3)          # kN/m → N/m
    assert c.vehicle.k_inner == pytest.approx(900.5e3)
    assert c.line.v_stop == pytest.approx(10.0)               # km/h → m/s
    assert c.line.stretch == pytest.approx((500.0, 2250.0))   # km → m
    assert isinstance(c.line.stretch, tuple)
    assert c.track.gauge == pytest.approx(1.450)              # mm → m
    assert c.track.flange_back == pytest.approx(1.3585)
    assert c.wear.step == pytest.approx(2e-5)                 # mm → m
    assert c.wear.mileage == pytest.approx(12_500.0)          # km → m
    assert c.rail.inclination_rad == pytest.approx(math.atan(1 / 20))
    assert c.output.sample_every == 0.25                      # already m
    assert isinstance(c.vehicle.k_outer, float) and isinstance(c.track.gauge, float)


def test_k_inner_default_follows_k_outer(folder):
    c = parse(with_key(BASE, "vehicle.k_outer_kN_per_m", 298), folder)
    assert c.vehicle.k_inner == pytest.approx((1306 - 298) * 1e3)


def test_vertical_rail_inclination(folder):
    c = parse(with_key(BASE, "rail.inclination", "inf"), folder)
    assert c.rail.inclination_rad == 0.0


def test_wheel_sources(folder):
    c = parse(with_key(BASE, "wheel.profile", "s1002a103"), folder)
    assert (c.wheel.profile, c.wheel.a, c.wheel.file) == ("S1002A103", pytest.approx(1.03), None)
    c = parse(with_key(BASE, "wheel.a", 0.97), folder)
    assert (c.wheel.profile, c.wheel.a) == ("S1002A097", 0.97)
    c = parse(with_key(BASE, "wheel.a", 1.0), folder)
    assert c.wheel.profile == "S1002"
    c = parse(with_key(BASE, "wheel.a", 0.955), folder)
    assert (c.wheel.profile, c.wheel.a) == (None, 0.955)
    c = parse(with_key(BASE, "wheel.file", "../profiles/w.prw"), folder)
    assert c.wheel.file == (folder.parent / "profiles" / "w.prw").resolve()
    assert c.wheel.profile is None and c.wheel.a is None


def test_relative_paths_resolve_against_case_folder(folder, monkeypatch, tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    data = with_key(BASE, "wheel.per_wheel", {"1L": "../profiles/w.csv", "4R": "S1002A105"})
    data = with_key(data, "rail.file", "../profiles/r.prr")
    data = with_key(data, "output.folder", "results/run1")
    c = parse(data, folder)
    assert c.line.file == (tmp_path / "lines" / "line.csv").resolve() and c.line.file.is_absolute()
    assert c.rail.file == (tmp_path / "profiles" / "r.prr").resolve()
    assert c.wheel.per_wheel == {"1L": str((tmp_path / "profiles" / "w.csv").resolve()),
                                 "4R": "S1002A105"}
    assert c.output.folder == Path("results/run1")           # NOT resolved: cwd at run time


def test_parse_case_base_dir(folder):
    text = to_toml(BASE)
    c = parse_case(text, source="mem.toml", base_dir=folder)
    assert c.line.file == (folder.parent / "lines" / "line.csv").resolve()
    assert c.name == "mem"
    with pytest.raises(ConfigError) as ei:
        parse_case(text, source="mem.toml", base_dir=folder.parent)
    assert_one_line(ei.value, "mem.toml", "line.file")


def test_vehicle_overrides_pass_through(folder):
    data = with_key(BASE, "vehicle.primary", {"lenoir_mu": 0.3, "k_lat_outer": 250e3})
    data = with_key(data, "vehicle.wagon", {"secondary_damping": 12e3, "n_spring_sets": 16})
    c = parse(data, folder)
    assert c.vehicle.primary_overrides == {"lenoir_mu": 0.3, "k_lat_outer": 250e3}
    assert c.vehicle.wagon_overrides == {"secondary_damping": 12e3, "n_spring_sets": 16}
    from railwear.wagon_model.parameters import PrimarySuspension
    p = PrimarySuspension(k_outer=c.vehicle.k_outer, k_inner=c.vehicle.k_inner,
                          **c.vehicle.primary_overrides)
    assert p.lenoir_mu == 0.3


def test_secondary_overrides_reach_the_wagon(folder):
    from railwear.cases.run import wagon

    data = with_key(BASE, "vehicle.side_bearer", {"preload": 9e3, "stick_stiffness": 2e6})
    data = with_key(data, "vehicle.centre_pivot", {"mu": 0.25})
    c = parse(data, folder)
    assert c.vehicle.side_bearer_overrides == {"preload": 9e3, "stick_stiffness": 2e6}
    wg = wagon(c)
    assert wg.side_bearer.preload == 9e3 and wg.side_bearer.stick_stiffness == 2e6
    assert wg.centre_pivot.mu == 0.25 and wg.centre_pivot.stick_stiffness == 2e6   # default kept


# ---------------------------------------------------------------------------------------------
# with_overrides
# ---------------------------------------------------------------------------------------------
def test_with_overrides(folder):
    c = parse(with_key(BASE, "wear.trips", 2), folder)
    c2 = c.with_overrides({"vehicle.k_outer_kN_per_m": 700, "wheel.a": 1.05,
                           "vehicle.primary.lenoir_mu": 0.4, "track.seed": 7,
                           "line.stretch_km": (0.0, 0.05), "wear.mileage_km": 50.0})
    assert c2.vehicle.k_outer == pytest.approx(700e3) and c2.vehicle.k_inner == pytest.approx(606e3)
    assert (c2.wheel.profile, c2.wheel.a) == ("S1002A105", 1.05)   # wheel.profile dropped
    assert c2.vehicle.primary_overrides == {"lenoir_mu": 0.4}
    assert c2.track.seed == 7 and c2.line.stretch == pytest.approx((0.0, 50.0))
    assert c2.wear.mileage == pytest.approx(50e3) and c2.wear.trips is None  # trips dropped
    assert c2.line.file == c.line.file and c2.name == c.name and c2.source == c.source
    # the original is untouched, and an empty override is the identity
    assert c.vehicle.k_outer == pytest.approx(498e3) and c.wheel.profile == "S1002"
    assert c.with_overrides({}) == c
    # back again: round trip
    c3 = c2.with_overrides({"vehicle.k_outer_kN_per_m": 498.0, "wheel.profile": "S1002",
                            "vehicle.primary": None, "track.seed": 1, "line.stretch_km": None,
                            "wear.trips": 2})
    assert c3 == c


def test_with_overrides_relative_file_resolves_against_case_folder(folder, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    c = parse(BASE, folder).with_overrides({"wheel.file": "../profiles/w.prw"})
    assert c.wheel.file == (tmp_path / "profiles" / "w.prw").resolve()
    assert c.wheel.profile is None and c.wheel.a is None


@pytest.mark.parametrize("dotted, value, key", [
    ({"vehicle.k_outer_kN_per_m": 1500}, None, "vehicle.k_outer_kN_per_m"),
    ({"wheel.a": "1.0"}, None, "wheel.a"),
    ({"vehicle.k_outr_kN_per_m": 500}, None, "vehicle.k_outr_kN_per_m"),
    ({"track.irregularity": "medium"}, None, "track.irregularity"),
    ({"vehicle.load.x": 1}, None, "vehicle.load.x"),
    ({"vehicle.load": None}, None, "vehicle.load"),
])
def test_with_overrides_errors(folder, dotted, value, key):
    c = parse(BASE, folder)
    with pytest.raises(ConfigError) as ei:
        c.with_overrides(dotted)
    reason = assert_one_line(ei.value, folder / "c.toml", key)
    assert "(override)" in reason


# ---------------------------------------------------------------------------------------------
# to_toml echo
# ---------------------------------------------------------------------------------------------
def test_to_toml_round_trip_full(folder):
    data = {
        "vehicle": {"load": "tare", "k_outer_kN_per_m": 610.5, "k_inner_kN_per_m": 700,
                    "primary": {"lenoir_mu": 0.3, "kink_width": 4e-4},
                    "wagon": {"n_spring_sets": 16, "pivot_distance": 14.0}},
        "wheel": {"a": 0.955, "per_wheel": {"1L": "../profiles/w.prw", "2R": "S1002A095"}},
        "rail": {"profile": "UIC60", "inclination": "1/20", "file": "../profiles/r.prr"},
        "line": {"file": "../lines/line.csv", "stretch_km": [0.1, 0.2], "direction": "reverse",
                 "v_stop_kmh": 5},
        "track": {"irregularity": "high", "seed": 42, "model": "discrete", "gauge_mm": 1440.0,
                  "flange_back_mm": 1361},
        "contact": {"mu": 0.3, "fastrip_grid": [20, 30], "method": "fastsim-parabolic"},
        "wear": {"law": "archard", "step_mm": 0.005, "smoothing_fraction": 0.1, "trips": 3,
                 "round_trip": True},
        "solver": {"step_s": 0.001, "spectral_radius": 0.9},
        "output": {"folder": "ö/ut \"x\"", "sample_every_m": 0.5, "thin_samples": 3, "figures": False},
    }
    c = parse(data, folder, "full case.toml")
    text = c.to_toml()
    tomllib.loads(text)
    back = parse_case(text, source=c.source)
    assert back == c
    assert back.to_toml() == text
    # defaults are echoed explicitly, derived k_inner is not frozen in
    c0 = parse(BASE, folder)
    echoed = tomllib.loads(c0.to_toml())
    assert echoed["solver"]["step_s"] == 0.005 and echoed["wear"]["law"] == "usfd"
    assert "k_inner_kN_per_m" not in echoed["vehicle"]
    assert parse_case(c0.to_toml(), source=c0.source).with_overrides(
        {"vehicle.k_outer_kN_per_m": 300}).vehicle.k_inner == pytest.approx(1006e3)


def test_case_pickles(folder):
    c = parse(BASE, folder)
    assert pickle.loads(pickle.dumps(c)) == c


def test_contact_method_maps_to_wear_settings():
    """[contact] method -> the wear post-processing's (method, bound); 'fastsim-parabolic' is
    FASTSIM with the parabolic bound (issue 14), accepted by WearSettings."""
    from railwear.cases.run import wear_method
    from railwear.wear.accumulate import WearSettings
    assert wear_method("fastrip") == ("fastrip", "elliptic")
    assert wear_method("fastsim") == ("fastsim", "elliptic")
    assert wear_method("fastsim-parabolic") == ("fastsim", "parabolic")
    m, b = wear_method("fastsim-parabolic")
    st = WearSettings(method=m, bound=b)
    assert (st.method, st.bound) == ("fastsim", "parabolic")


def test_same_case_reads_an_echo_written_before_keys_were_added(folder):
    """A result file's echo from before issue 19 (no until, limits, step control, profiles_at …)
    still describes the same case: a sweep does not take its complete runs for stale."""
    from railwear.cases.config import same_case

    c = parse(BASE, folder)
    new_keys = ("until", "max_steps", "step_control", "profiles_at_km", "checkpoint")
    old, skip = [], False
    for line in c.to_toml().splitlines():
        if line.startswith("["):
            skip = line == "[wear.limits]"
        if skip or line.split(" = ")[0] in new_keys:
            continue
        old.append(line)
    old = "\n".join(old) + "\n"
    assert old != c.to_toml() and "[wear.limits]" not in old
    assert same_case(old, c)
    assert same_case(old, dataclasses.replace(c, name="sweep_001"))          # runs are renamed
    assert not same_case(old, c.with_overrides({"vehicle.k_outer_kN_per_m": 300}))
    assert not same_case(old, c.with_overrides({"wear.limits.sd_min_mm": 25.0}))
    assert not same_case("not toml [", c)


# ---------------------------------------------------------------------------------------------
# [traffic] legs and the long-term keys (issue 19)
# ---------------------------------------------------------------------------------------------
LEGS_CASE = """
[vehicle]
load = "laden"
[line]
file = "../lines/line.csv"
{line}
[wear]
{wear}
[traffic]
legs = [{legs}]
"""
LIMESTONE = '{direction = "reverse", load = "laden"}, {direction = "forward", load = "tare"}'


def _legs(folder, legs=LIMESTONE, wear="", line=""):
    path = folder / "c.toml"
    path.write_text(LEGS_CASE.format(legs=legs, wear=wear, line=line), encoding="utf-8")
    return load_case(path)


def test_default_adaptive_ceiling_is_0_02_mm_or_the_first_step(folder):
    """An adaptive step without step_max_mm grows to 0.02 mm (wear.step_control's proxy check),
    or stays at step_mm when the first step is larger: the ceiling is never below the start."""
    assert _legs(folder, wear='step_control = "adaptive"').wear.step_max == pytest.approx(2e-5)
    c = _legs(folder, wear='step_mm = 0.03\nstep_control = "adaptive"')
    assert c.wear.step == pytest.approx(3e-5) and c.wear.step_max == pytest.approx(3e-5)


def test_traffic_legs_give_the_cycle_and_survive_the_echo(folder):
    c = _legs(folder, wear='until = "reprofile"\nstep_control = "adaptive"')
    assert c.traffic.legs == (("reverse", "laden"), ("forward", "tare")) and c.traffic.from_table
    assert c.wear.until == "reprofile" and c.wear.max_mileage == pytest.approx(3e8)
    assert c.wear.step_control == "adaptive" and c.wear.step_max == pytest.approx(2e-5)
    assert c.wear.limits.sd_min == pytest.approx(0.022) and c.wear.limits.stop_on == (
        "Sh_max", "Sd_min", "Sd_max", "qR_min")
    back = parse_case(c.to_toml(), source=c.source)
    assert back == c and back.to_toml() == c.to_toml()
    assert 'legs = [{direction = "reverse", load = "laden"}, {direction = "forward", load = "tare"}]' \
        in c.to_toml()
    # a sweep override of the legs
    d = c.with_overrides({"traffic.legs": [{"direction": "forward", "load": "tare"}]})
    assert d.traffic.legs == (("forward", "tare"),)


def test_without_traffic_the_cycle_is_one_leg_or_the_round_trip(folder):
    c = parse(with_key(BASE, "line.direction", "reverse"), folder)
    assert c.traffic.legs == (("reverse", "laden"),) and not c.traffic.from_table
    assert "[traffic]" not in c.to_toml()
    c = parse(with_key(BASE, "wear.round_trip", True), folder)
    assert c.traffic.legs == (("forward", "laden"), ("reverse", "laden"))


@pytest.mark.parametrize("legs, wear, line, key, reason", [
    ('{direction = "reverse", load = "full"}', "", "", "traffic.legs[0].load", "must be 'tare' or 'laden', got 'full'"),
    (LIMESTONE.replace('"forward"', '"back"'), "", "", "traffic.legs[1].direction",
     "must be 'forward' or 'reverse', got 'back'"),
    ('{direction = "reverse"}', "", "", "traffic.legs[0].load", "required key is missing"),
    ('{direction = "reverse", load = "tare", speed = 3}', "", "", "traffic.legs[0].speed", "unknown key"),
    ('"reverse"', "", "", "traffic.legs[0]", "must be a table"),
    (LIMESTONE, "round_trip = true", "", "wear.round_trip", "give either wear.round_trip or [traffic] legs"),
    (LIMESTONE, "", 'direction = "reverse"', "line.direction", "leave line.direction at 'forward'"),
    (LIMESTONE, 'until = "reprofile"\ntrips = 3', "", "wear.trips", "cap it with max_mileage_km"),
    (LIMESTONE, 'until = "reprofile"\nmileage_km = 100.0', "", "wear.mileage_km", "cap it with max_mileage_km"),
    (LIMESTONE, 'until = "reprofile"\nmax_mileage_km = 0.0', "", "wear.max_mileage_km", "greater than 0"),
    (LIMESTONE, 'step_control = "adaptive"\nstep_max_mm = 0.005', "", "wear.step_max_mm", ">= step_mm"),
    (LIMESTONE, 'step_control = "adaptive"\nstep_growth = 1.0', "", "wear.step_growth", "greater than 1"),
    (LIMESTONE, 'step_control = "adaptive"\nstep_change_tolerance = 0.0', "", "wear.step_change_tolerance",
     "greater than 0"),
    (LIMESTONE, 'step_control = "adaptive"\nstep_change_measure = "mean"', "", "wear.step_change_measure",
     "'all_wheels' or 'largest_wheel'"),
    (LIMESTONE, 'step_change_measure = "largest_wheel"', "", "wear.step_change_measure",
     "only used with step_control = 'adaptive'"),
])
def test_bad_legs_and_long_term_keys_one_line(folder, legs, wear, line, key, reason):
    with pytest.raises(ConfigError) as ei:
        _legs(folder, legs, wear, line)
    assert reason in assert_one_line(ei.value, folder / "c.toml", key)


def test_overriding_until_and_step_control_drops_the_keys_that_no_longer_apply(folder):
    c = parse(with_key(BASE, "wear.trips", 3), folder)
    r = c.with_overrides({"wear.until": "reprofile"})               # trips would be refused
    assert r.wear.until == "reprofile" and r.wear.trips is None and r.wear.max_mileage == pytest.approx(3e8)
    r2 = r.with_overrides({"wear.until": "mileage", "wear.mileage_km": 100.0})
    assert r2.wear.mileage == pytest.approx(1e5) and r2.wear.max_mileage is None
    a = c.with_overrides({"wear.step_control": "adaptive", "wear.step_max_mm": 0.04})
    f = a.with_overrides({"wear.step_control": "fixed"})
    assert f.wear.step_control == "fixed" and "step_max_mm" not in f.to_toml()
    with pytest.raises(ConfigError, match="wear.trips"):             # the same override sets it: refused
        c.with_overrides({"wear.until": "reprofile", "wear.trips": 2})


def test_profiles_at_mileages_are_kept_to_the_mm(folder):
    """2.01 km is 2010.0 m, not 2010.0000000000002: the read API's r.profiles_at is keyed by it."""
    case = parse({**BASE, "output": {"profiles_at_km": [2.01, 5000.0]}}, folder)
    assert case.output.profiles_at == (2010.0, 5e6)

"""Pose from pushing: sensing by the direct method and by the table, and its bad input."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from conftest import SCENARIOS, bundled

from pushpose.analytic.batch import push_many
from pushpose.analytic.model import build_model
from pushpose.analytic.sensing import sense
from pushpose.analytic.solve import solve_push
from pushpose.analytic.table import sense_with_table, table_for
from pushpose.cli import main
from pushpose.geometry import PolygonShape


def _contacts(sc, times):
    model = build_model(sc)
    sol = solve_push(model, t_grid=np.concatenate([[0.0], times]))
    return [(float(t), float(model.finger.u_external(u))) for t, u in zip(times, sol.Y[1:, 6], strict=True)]


CASES = [
    ("figure5-triangle", 0.05),
    ("figure5-triangle", 0.2),
    ("hexagon", 0.21),
    ("ellipse-ellipse", 0.2),
    ("line-ellipse", 0.19),
    ("disc-ellipse", 0.17),
]


@pytest.mark.parametrize("name,s0", CASES)
def test_three_contacts_recover_the_true_pose(name, s0):
    sc = dataclasses.replace(bundled(name), sweep=None).replace_value("start.s0", s0)
    truth = build_model(sc).y0
    res = sense(sc, _contacts(sc, np.array([0.5, 1.0])))
    assert res.status == "unique", res
    c = res.candidates[0]
    period = 360 / build_model(sc).shape.symmetry_order()
    d = (c.theta - math.degrees(truth[2])) % period
    # the root is as precise as u(s0, t1)'s rounding over its slope allows: measured
    # 1e-9 m and 1.2e-6 deg where u(s0, t1) is flattest (disc-ellipse)
    assert math.hypot(c.x - truth[0], c.y - truth[1]) < 1e-7 and min(d, period - d) < 1e-4
    assert c.residual < 1e-4


def _newton_roots(model, t1, u1, guesses):
    """The paper's method: Newton-Raphson on u(s0, t1) = u1 with a numerical derivative."""
    grid = np.array([0.0, t1])
    found = []
    for s in guesses:
        for _ in range(30):
            h = 1e-7
            r = push_many(model, np.array([s, s + h]), grid, threads=1).u[:, 1] - u1
            if not np.all(np.isfinite(r)) or r[1] == r[0]:
                break
            step = r[0] * h / (r[1] - r[0])
            s = s - float(np.clip(step, -0.01, 0.01))
            if abs(step) < 1e-12:
                if abs(r[0]) < 1e-9:
                    found.append(s % model.shape.perimeter)
                break
    return found


@pytest.mark.parametrize("name,s0", [("figure5-triangle", 0.11), ("hexagon", 0.21), ("ellipse-ellipse", 0.2)])
def test_scan_finds_every_root_newton_from_the_papers_guesses_finds(name, s0):
    sc = dataclasses.replace(bundled(name), sweep=None).replace_value("start.s0", s0)
    model = build_model(sc)
    ((t1, u1),) = _contacts(sc, np.array([1.0]))
    ours = sense(sc, [(t1, u1)]).roots
    shape = model.shape
    if isinstance(shape, PolygonShape):  # 3 guesses per edge
        guesses = [
            shape.S[k] + f * (shape.S[k + 1] - shape.S[k])
            for k in range(len(shape.vertices))
            for f in (0.25, 0.5, 0.75)
        ]
    else:  # 10 per ellipse
        guesses = list(shape.perimeter * (np.arange(10) + 0.5) / 10)
    newton = _newton_roots(model, t1, math.radians(u1), guesses)
    assert newton, "Newton found nothing: the comparison would be empty"
    for r in newton:
        assert min(min(abs(r - o), shape.perimeter - abs(r - o)) for o in ours) < 1e-7
    assert len(ours) >= len(set(np.round(newton, 7)))


def test_ellipse_poses_turned_by_180_degrees_are_one_pose():
    sc = dataclasses.replace(bundled("ellipse-ellipse"), sweep=None).replace_value("start.s0", 0.2)
    res = sense(sc, _contacts(sc, np.array([0.5, 1.0])))
    roots = np.array(res.roots)
    perimeter = build_model(sc).shape.perimeter
    # the antipodal start is a root too, but the same pose
    assert np.min(np.abs(roots - (0.2 - perimeter / 2) % perimeter)) < 1e-7
    assert res.status == "unique"


def test_noise_within_tolerance_keeps_the_true_pose():
    sc = dataclasses.replace(bundled("figure5-triangle"), sweep=None).replace_value("start.s0", 0.2)
    rng = np.random.default_rng(4)
    contacts = [(t, u + rng.normal(0, 0.01)) for t, u in _contacts(sc, np.array([0.5, 1.0]))]
    res = sense(sc, contacts, tolerance=0.05)
    assert any(abs(c.s0 - 0.2) < 2e-4 for c in res.candidates)


def _well_conditioned(model, cand, t1, limit_deg_per_mm=10.0):
    """Whether u(s0, t1) changes by less than ``limit`` per mm of s0 around a candidate: near
    an unstable start it can jump by degrees within microns, where no interpolant (and no
    sensor) can resolve roots; those candidates are compared elsewhere, not here."""
    h = 1e-5
    u = push_many(model, np.array([cand.s0 - h, cand.s0 + h]), np.array([0.0, t1]), threads=1).u[:, 1]
    slope = abs(math.degrees(u[1] - u[0])) / (2 * h * 1e3)
    return np.isfinite(slope) and slope < limit_deg_per_mm


@pytest.mark.parametrize("name", ["figure5-triangle", "hexagon", "ellipse-ellipse"])
def test_table_returns_the_direct_methods_candidates(name, tmp_path, monkeypatch):
    from pushpose.analytic.sensing import same_pose

    monkeypatch.setenv("PUSHPOSE_CACHE", str(tmp_path))
    sc = dataclasses.replace(bundled(name), sweep=None)
    model = build_model(sc)
    table = table_for(model)
    assert len(list(tmp_path.rglob("*.npz"))) == 1
    again = table_for(model)  # from the cache
    np.testing.assert_array_equal(again.u, table.u)
    rng = np.random.default_rng(9)
    compared = 0
    for s0 in rng.uniform(0, model.shape.perimeter, 4):
        s0 = float(s0)
        if isinstance(model.shape, PolygonShape) and np.min(np.abs(model.shape.S - s0)) < 1e-3:
            continue
        q = sc.replace_value("start.s0", s0)
        for times in (np.array([1.0]), np.array([0.4, 1.0])):
            contacts = _contacts(q, times)
            direct = sense(q, contacts)
            tabled = sense_with_table(q, contacts, table=table)
            assert any(same_pose(c, d, model) for c in tabled.candidates for d in direct.candidates)
            for mine, other in ((direct, tabled), (tabled, direct)):
                for c in mine.candidates:
                    if not _well_conditioned(model, c, times[0]):
                        continue
                    compared += 1
                    match = [o for o in other.candidates if same_pose(c, o, model)]
                    assert match, f"{c} has no counterpart"
                    assert abs(match[0].s0 - c.s0) < 1e-6 or same_pose(c, match[0], model)
    assert compared >= 8


def test_table_key_depends_on_u0_and_motion(tmp_path, monkeypatch):
    monkeypatch.setenv("PUSHPOSE_CACHE", str(tmp_path))
    sc = dataclasses.replace(bundled("figure5-triangle"), sweep=None)
    short = dataclasses.replace(sc, motion=(dataclasses.replace(sc.motion[0], duration=0.3),), output_dt=0.01)
    other_u0 = dataclasses.replace(short, start=dataclasses.replace(short.start, u0=80.0))
    k1 = table_for(build_model(short)).key
    k2 = table_for(build_model(other_u0)).key
    assert k1 != k2 and len(list(tmp_path.rglob("*.npz"))) == 2


def _sense_cli(args, capsys):
    code = main(["sense", str(SCENARIOS / "figure5-triangle.toml"), *args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_sense_cli_json(capsys):
    sc = dataclasses.replace(bundled("figure5-triangle"), sweep=None)
    (t1, u1), (t2, u2) = _contacts(sc, np.array([0.5, 1.0]))
    code, out, _ = _sense_cli(["--contact", f"{t1}:{u1!r}", "--contact", f"{t2}:{u2!r}", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["status"] == "unique"
    assert set(data["candidates"][0]) == {"s0", "x", "y", "theta", "residual"}
    assert data["candidates"][0]["s0"] == pytest.approx(sc.start.s0, abs=1e-9)


@pytest.mark.parametrize(
    "contacts,needle",
    [
        (["1.0:70", "0.5:80"], "out of time order"),
        (["0.5:80", "0.5:81"], "out of time order"),
        (["1.5:70"], "outside the push"),
        (["0:90"], "outside the push"),
        (["1.0:300"], "impossible"),
        (["1.0:abc"], "not T:U"),
        (["1.0:nan"], "not finite"),
    ],
)
def test_sense_cli_bad_contacts(capsys, contacts, needle):
    args = [a for c in contacts for a in ("--contact", c)] + ["--json"]
    code, out, err = _sense_cli(args, capsys)
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1 and out == ""


def test_sense_cli_scenario_without_motion(tmp_path, capsys):
    text = (SCENARIOS / "hexagon.toml").read_text()
    text = text.replace("[motion]\nacceleration = [0.0, 0.2]\nduration = 1.0\n", "")
    path = tmp_path / "nomotion.toml"
    path.write_text(text)
    code = main(["sense", str(path), "--contact", "0.5:80", "--json"])
    err = capsys.readouterr().err
    assert code == 2 and "motion" in err and str(path) in err


def test_table_key_depends_on_finger_friction(tmp_path, monkeypatch):
    from pushpose.analytic.table import table_key
    from pushpose.scenario import ContactSpec

    sc = dataclasses.replace(bundled("figure5-triangle"), sweep=None)
    rough = dataclasses.replace(sc, contact=ContactSpec(mu=0.213))
    assert table_key(build_model(sc), 3000.0, 0.002, {}) != table_key(build_model(rough), 3000.0, 0.002, {})

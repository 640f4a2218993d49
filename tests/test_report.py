"""The comparison report: sections, self-contained HTML, summary counts, atomic output.

The inputs are synthetic: the triangle scenario's geometry, an "analytic" push in which the
object turns about the finger, and engines that are the same push plus small offsets. One
engine push fails, one sample is sensitive, one engine sample is outside tolerance.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest
from conftest import bundled

import pushpose
from pushpose.geometry import initial_pose, make_finger, make_object
from pushpose.reports import (
    DEFAULT_SECTIONS,
    ReportData,
    Section,
    SweepSection,
    build_report,
)
from pushpose.reports.data import parse_events, pose_error

ENGINES = ("mujoco", "pymunk")
FAIL = (1, "pymunk", "pymunk diverged: object tunnelled through the finger at t = 0.42 s")
SENSITIVE = 3
VIOLATION = (4, "mujoco")
THRESHOLD = 5.0
RECIPES = {"mujoco": "MuJoCo feet, elliptic cone", "pymunk": "pymunk contacts <& implicit friction>"}


def _tolerance(sc, backend: str) -> dict[str, float]:
    tol = {k: v for k, v in sc.tolerance.items() if not isinstance(v, dict)}
    tol.update(sc.tolerance.get(backend, {}))
    return tol


def _push(
    sc, s0: float, phi_end: float, *, dphi: float = 0.0, dx: float = 0.0, t_stop: float | None = None
) -> pd.DataFrame:
    """A fake push: the object turns by phi(t) (deg) about the finger's centre while the
    finger accelerates; an engine adds dphi (deg) and dx (m) growing over the push."""
    finger, obj = make_finger(sc.finger), make_object(sc.object)
    u0 = math.radians(sc.start.u0)
    x0, y0, th0 = initial_pose(finger, obj, s0, u0)
    dt, T = sc.output_dt, sc.duration
    t = np.arange(0.0, T + dt / 2, dt)
    if t_stop is not None:
        t = t[t <= t_stop]
    tau = t / T
    ramp = 3 * tau**2 - 2 * tau**3
    phi = phi_end * ramp + dphi * np.sin(math.pi * tau / 2) + 0.05 * dphi * np.sin(9 * tau)
    a = np.asarray(sc.motion[0].acceleration)
    fx, fy = 0.5 * a[0] * t**2, 0.5 * a[1] * t**2
    c, s = np.cos(np.radians(phi)), np.sin(np.radians(phi))
    x = fx + c * x0 - s * y0 + dx * ramp
    y = fy + s * x0 + c * y0
    u = sc.start.u0 + phi
    contact = np.where(tau > 0.9, "vertex", "edge").astype(object)
    return pd.DataFrame(
        {
            "t": t,
            "finger_x": fx,
            "finger_y": fy,
            "x": x,
            "y": y,
            "theta": math.degrees(th0) + phi,
            "u": u,
            "s": s0,
            "contact": contact,
            "normal_force": 0.02 + 0.01 * tau,
        }
    )


def make_inputs(n: int = 5, sc=None):
    """(samples, metrics, trajectories, scenarios, provenance) for ``n`` samples."""
    sc = sc or bundled("figure5-triangle")
    values = np.asarray(sc.sweep.values)[np.linspace(0, len(sc.sweep.values) - 1, n).round().astype(int)]
    perimeter = make_object(sc.object).perimeter
    u_end = 90 + 35 * np.sin(2 * math.pi * 3 * values / perimeter + 0.3)
    sens = np.abs(np.gradient(u_end, values * 1e3)) if n > 1 else np.zeros(n)
    sens[min(SENSITIVE, n - 1)] = 40.0
    offsets = {"mujoco": (0.08, 2e-4), "pymunk": (0.3, 6e-4)}
    samples, metrics, trajs = [], [], []
    for i, s0 in enumerate(values):
        events_ref = "0.9:edge_to_vertex"
        pushes = {"analytic": _push(sc, s0, u_end[i] - sc.start.u0)}
        for b in ENGINES:
            dphi, dx = offsets[b]
            if i == SENSITIVE:
                dphi *= 12
            if (i, b) == VIOLATION:
                dphi = 0.8
            stop = 0.42 if (i, b) == FAIL[:2] else None
            pushes[b] = _push(sc, s0, u_end[i] - sc.start.u0, dphi=dphi, dx=dx, t_stop=stop)
        for b, df in pushes.items():
            failed = (i, b) == FAIL[:2]
            trajs.append(df.assign(scenario=sc.name, sample=i, backend=b))
            samples.append(
                {
                    "scenario": sc.name,
                    "sample": i,
                    "parameter": "start.s0",
                    "value": s0,
                    "backend": b,
                    "status": "failed" if failed else "ok",
                    "error": FAIL[2] if failed else "",
                    "u_end_deg": np.nan if failed else df["u"].iloc[-1],
                    "theta_end_deg": np.nan if failed else df["theta"].iloc[-1],
                    "wall_time_s": 0.01 if b == "analytic" else 0.5,
                    "penetration_max_m": 0.0 if b == "analytic" else 1e-5,
                    "tracking_error_max_m": 0.0 if b == "analytic" else 2e-6,
                    "events": "" if failed else ("0.912:edge_to_vertex" if b != "analytic" else events_ref),
                }
            )
            if b == "analytic":
                continue
            tol = _tolerance(sc, b)
            err = pose_error(pushes["analytic"], df)
            row = {
                "scenario": sc.name,
                "sample": i,
                "parameter": "start.s0",
                "value": s0,
                "backend": b,
                "recipe": RECIPES[b],
                "sensitivity_deg_per_mm": sens[i],
                "sensitive": bool(sens[i] > THRESHOLD),
                "tolerance_u_max_deg": tol["u_max_deg"],
                "tolerance_theta_end_deg": tol["theta_end_deg"],
                "tolerance_position_end_m": tol["position_end_m"],
                "tolerance_contact_mismatch": 0.02,
                "penetration_max_m": 1e-5,
                "tracking_error_max_m": 2e-6,
                "wall_time_s": 0.5,
                "analytic_events": events_ref,
            }
            if failed:
                row.update(
                    status="failed",
                    error=FAIL[2],
                    u_max_deg=np.nan,
                    u_rms_deg=np.nan,
                    theta_end_deg=np.nan,
                    position_end_m=np.nan,
                    contact_mismatch_fraction=np.nan,
                    within_tolerance=False,
                    events="",
                )
            else:
                u_max = float(err["du_deg"].max())
                th_end = float(err["dtheta_deg"].iloc[-1])
                pos_end = float(err["dpos_mm"].iloc[-1]) / 1e3
                row.update(
                    status="ok",
                    error="",
                    u_max_deg=u_max,
                    u_rms_deg=float(np.sqrt(np.mean(err["du_deg"] ** 2))),
                    theta_end_deg=th_end,
                    position_end_m=pos_end,
                    contact_mismatch_fraction=0.0,
                    within_tolerance=bool(
                        u_max <= tol["u_max_deg"]
                        and th_end <= tol["theta_end_deg"]
                        and pos_end <= tol["position_end_m"]
                    ),
                    events="0.912:edge_to_vertex",
                )
            metrics.append(row)
    provenance = {
        "command": "pushpose run scenarios/figure5-triangle.toml --out out",
        "started": "2025-01-01T10:00:00",
        "finished": "2025-01-01T10:03:00",
        "sensitivity_threshold_deg_per_mm": THRESHOLD,
        "packages": {"pushpose": pushpose.__version__, "numpy": np.__version__},
        "backend_settings": {"mujoco": {"timestep": 0.001}, "pymunk": {"iterations": 30}},
        "scenario_files": {sc.name: {"path": sc.source, "sha256": "ab" * 32}},
        "machine": {"python": "3.11", "cpus": 2},
    }
    return (
        pd.DataFrame(samples),
        pd.DataFrame(metrics),
        pd.concat(trajs, ignore_index=True),
        {sc.name: sc},
        provenance,
    )


@pytest.fixture(scope="module")
def inputs():
    return make_inputs(5)


@pytest.fixture(scope="module")
def report(inputs, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    build_report(out, *inputs)
    return out


def test_index_has_every_section_and_embeds_its_images(report):
    html = (report / "index.html").read_text(encoding="utf-8")
    for cls in DEFAULT_SECTIONS:
        assert f'<section id="{cls.id}"><h2>{cls.title}</h2>' in html
    assert html.count("data:image/png;base64,") >= 5
    assert html.count("data:image/gif;base64,") == 1
    assert "no scenario has a sweep" not in html.lower()


def test_index_is_self_contained(report):
    html = (report / "index.html").read_text(encoding="utf-8")
    assert "<script" not in html
    assert not re.search(r"<link[^>]+href=", html)
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html)
    assert not re.search(r"url\(\s*['\"]?(https?:)?//", html)
    assert "@import" not in html
    for uri in re.findall(r'src="([^"]+)"', html):
        assert uri.startswith(("data:image/png;base64,", "data:image/gif;base64,"))


def test_failed_sample_is_reported(report):
    html = (report / "index.html").read_text(encoding="utf-8")
    md = (report / "summary.md").read_text(encoding="utf-8")
    assert FAIL[2] in html
    assert '<td class="err"' in html
    assert FAIL[2] in md


def test_summary_counts_match_inputs(inputs, report):
    _, metrics, *_ = inputs
    md = (report / "summary.md").read_text(encoding="utf-8")
    table = [line for line in md.splitlines() if line.startswith("| ")]
    header = [c.strip() for c in table[0].strip("|").split("|")]
    rows = {}
    for line in table[1:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0]] = dict(zip(header, cells, strict=True))
    assert set(rows) == set(ENGINES)
    for b in ENGINES:
        m = metrics[metrics["backend"] == b]
        gate = m[~m["sensitive"]]
        agree = gate[(gate["status"] == "ok") & gate["within_tolerance"]]
        r = rows[b]
        assert r["recipe"] == RECIPES[b].replace("|", "\\|")
        assert int(r["samples"]) == len(m) == 5
        assert int(r["gate"]) == len(gate) == 4
        assert int(r["agree"]) == len(agree)
        assert int(r["violations"]) == len(gate) - len(agree)
        assert int(r["exempt"]) == int(m["sensitive"].sum()) == 1
        assert int(r["failed"]) == int((m["status"] != "ok").sum())
        u = gate.loc[gate["status"] == "ok", "u_max_deg"]
        assert float(r["worst u_max gated (deg)"]) == pytest.approx(u.max(), rel=2e-3)
        assert float(r["median u_max gated (deg)"]) == pytest.approx(u.median(), rel=2e-3)
        ran = m.loc[m["status"] == "ok", "u_max_deg"]
        assert float(r["worst u_max all (deg)"]) == pytest.approx(ran.max(), rel=2e-3)
    # the planted cases: pymunk failed once, mujoco violated once, pymunk agreed otherwise
    assert rows["pymunk"]["failed"] == "1" and rows["mujoco"]["failed"] == "0"
    assert rows["mujoco"]["agree"] == "3" and rows["pymunk"]["agree"] == "3"
    assert "## Gate violations (2)" in md
    assert "## Failures (1)" in md
    assert "mujoco figure5-triangle #4" in md


def test_a_failing_section_leaves_no_partial_report(inputs, tmp_path, monkeypatch):
    def boom(self, context):
        raise RuntimeError("plot broke")

    monkeypatch.setattr(SweepSection, "render", boom)
    with pytest.raises(RuntimeError, match="plot broke"):
        build_report(tmp_path / "fresh", *inputs)
    assert not (tmp_path / "fresh" / "index.html").exists()
    assert not (tmp_path / "fresh" / "summary.md").exists()

    old = tmp_path / "old"
    old.mkdir()
    (old / "index.html").write_text("previous report")
    (old / "summary.md").write_text("previous summary")
    with pytest.raises(RuntimeError):
        build_report(old, *inputs)
    assert (old / "index.html").read_text() == "previous report"
    assert (old / "summary.md").read_text() == "previous summary"
    assert sorted(p.name for p in old.iterdir()) == ["index.html", "summary.md"]


def test_extra_section_needs_no_other_change(inputs, tmp_path):
    class Note(Section):
        id = "note"
        title = "A new plot"

        def get_context(self, data):
            return {"n": len(data.trajectories)}

        def render(self, context):
            return f"<p>{context['n']} rows</p>"

    build_report(tmp_path, *inputs, sections=[cls() for cls in DEFAULT_SECTIONS[:1]] + [Note()])
    html = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert f"<p>{len(inputs[2])} rows</p>" in html and "<h2>A new plot</h2>" in html


def test_context_choices_and_pose_error(inputs):
    data = ReportData.from_inputs(*inputs)
    assert data.engines == list(ENGINES)
    roles = {c.role: c.sample for c in data.chosen}
    assert roles["sensitive"] == SENSITIVE
    assert roles["worst"] == VIOLATION[0]
    assert "median" in roles
    err = data.pose_errors(inputs[3]["figure5-triangle"].name, FAIL[0])
    assert set(err) == set(ENGINES)
    # the failed push stopped at 0.42 s: no error after it
    late = err["pymunk"]["t"] > 0.43
    assert err["pymunk"].loc[late, "du_deg"].isna().all()
    assert err["mujoco"]["du_deg"].notna().all()
    assert parse_events("0.912:edge_to_vertex; 0.95:contact_lost") == [
        (0.912, "edge_to_vertex"),
        (0.95, "contact_lost"),
    ]


def test_report_without_sweep_or_engines_still_renders(tmp_path):
    sc = bundled("figure5-triangle")
    ref = _push(sc, sc.start.s0, 20.0)
    samples = pd.DataFrame(
        [
            {
                "scenario": sc.name,
                "sample": 0,
                "parameter": "",
                "value": np.nan,
                "backend": "analytic",
                "status": "ok",
                "error": "",
                "u_end_deg": ref["u"].iloc[-1],
                "theta_end_deg": 0.0,
                "wall_time_s": 0.01,
                "penetration_max_m": 0.0,
                "tracking_error_max_m": 0.0,
                "events": "",
            }
        ]
    )
    traj = ref.assign(scenario=sc.name, sample=0, backend="analytic")
    build_report(tmp_path, samples, pd.DataFrame(), traj, {sc.name: sc}, {})
    html = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert "No scenario has a sweep." in html
    assert "No engine results" in html
    assert "data:image/gif;base64," in html


@pytest.mark.slow  # 24 s in the measured suite (--durations at load ~22)
def test_full_sweep_report_stays_small(tmp_path):
    # how long it takes is measured by `make bench` (report_61_samples), never asserted here
    build_report(tmp_path, *make_inputs(61))
    size = (tmp_path / "index.html").stat().st_size
    assert size < 5e6, f"index.html is {size / 1e6:.1f} MB"


@pytest.mark.slow  # 31 s in the measured suite (--durations at load ~22)
def test_two_scenarios_get_per_scenario_rows(tmp_path):
    import dataclasses

    a = make_inputs(3)
    sc_b = dataclasses.replace(bundled("figure5-triangle"), name="triangle-copy")
    b = make_inputs(3, sc_b)
    inputs = [pd.concat([x, y], ignore_index=True) for x, y in zip(a[:3], b[:3], strict=True)]
    build_report(tmp_path, *inputs, {**a[3], **b[3]}, a[4])
    md = (tmp_path / "summary.md").read_text(encoding="utf-8")
    assert "## Per scenario" in md
    assert f"| triangle-copy | mujoco | {RECIPES['mujoco']} | 3 |" in md
    html = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert html.count("final contact on the finger against start.s0</h3>") == 2


def test_importing_the_reports_does_not_import_matplotlib():
    import subprocess
    import sys

    code = "import sys, pushpose.reports; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_include_sensitive_puts_sensitive_samples_in_the_gate(inputs):
    from pushpose.reports.headline import backend_summary

    samples, metrics, *rest = inputs
    data = ReportData.from_inputs(samples, metrics.assign(include_sensitive=True), *rest)
    summary = backend_summary(data.metrics).set_index("backend")
    assert summary.loc["mujoco", "gate"] == 5 and summary.loc["mujoco", "exempt"] == 0
    # the sensitive sample is off by 12 times the usual offset: outside tolerance
    assert summary.loc["pymunk", "violations"] == 2


def test_the_headline_names_each_recipe_where_it_says_agree_and_escapes_text(report):
    html = (report / "index.html").read_text(encoding="utf-8")
    verdict = re.search(r'<p class="verdict">(.*?)</p>', html, re.S).group(1)
    assert "agree with the analytic model within tolerance" in verdict
    assert "mujoco (MuJoCo feet, elliptic cone) 3 of 4" in verdict
    # text from the data is escaped by the templates, never inserted as markup
    assert "pymunk (pymunk contacts &lt;&amp; implicit friction&gt;) 3 of 4" in verdict
    assert "<& implicit" not in html
    md = (report / "summary.md").read_text(encoding="utf-8")
    assert "- mujoco (MuJoCo feet, elliptic cone): 3/4 agree within tolerance" in md


def test_exempt_samples_are_listed_with_their_agreement(inputs, report):
    _, metrics, *_ = inputs
    md = (report / "summary.md").read_text(encoding="utf-8")
    assert "## Exempt from the gate (2)" in md  # the sensitive sample, on both engines
    exempt = [line for line in md.splitlines() if line.startswith("- ") and "deg/mm with s0" in line]
    assert len(exempt) == 2 and all(f"#{SENSITIVE}" in line for line in exempt)
    # 12 times the usual offset: pymunk is outside tolerance there, and the worst over all
    # samples that ran is the exempt one, larger than the gated worst
    assert any(line.startswith("- pymunk") and "outside tolerance: u_max" in line for line in exempt)
    m = metrics[(metrics["backend"] == "pymunk") & (metrics["status"] == "ok")]
    assert m["u_max_deg"].idxmax() == m.index[m["sample"] == SENSITIVE][0]
    html = (report / "index.html").read_text(encoding="utf-8")
    assert f"figure5-triangle #{SENSITIVE} (exempt)" in html


def test_a_failed_sensitive_push_is_a_gate_violation_in_the_report(inputs):
    from pushpose.reports.headline import backend_summary

    samples, metrics, *rest = inputs
    broken = metrics.copy()
    i = broken.index[(broken["sample"] == SENSITIVE) & (broken["backend"] == "mujoco")][0]
    broken.loc[i, ["status", "error", "within_tolerance"]] = ["failed", "BackendError: penetration", False]
    data = ReportData.from_inputs(samples, broken, *rest)
    summary = backend_summary(data.metrics).set_index("backend")
    assert summary.loc["mujoco", "gate"] == 5 and summary.loc["mujoco", "exempt"] == 0
    assert summary.loc["mujoco", "violations"] == 2 and summary.loc["mujoco", "failed"] == 1

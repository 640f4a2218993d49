"""``pushpose scorecard --quick`` on pymunk (the fastest engine), and its input checks.

Oracles: the accuracy figures are those of ``pushpose run`` on the same pushes (the metrics
are recomputed from the cached runs and compared); the docs block is replaced between its
markers and nothing else in the file changes; the convergence order is the slope of the
logged curve it is computed from; each overhead probe's push runs at least its steps of the
raw-timed model, so its ratio is at least 1 up to the noise of CPU timings.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pushpose.cli import main
from pushpose.errors import ScenarioError
from pushpose.studies import scorecard as sc_mod


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("scorecard")
    docs = out / "backends.md"
    docs.write_text(f"# Backends\n\nbefore\n\n{sc_mod.MARK_BEGIN}\nold table\n{sc_mod.MARK_END}\n\nafter\n")
    # the fewest pairs (OVERHEAD_MIN_PAIRS) per probe: this checks what each figure is made of,
    # not its precision; the CPU budget that adds pairs is tested with hand-given timings below
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sc_mod, "OVERHEAD_BUDGET_S", 0.0)
        code = _quick_main(out, docs)
    assert code == 0
    return out, docs, json.loads((out / "scorecard.json").read_text())


def _quick_main(out, docs) -> int:
    return main(
        [
            "scorecard",
            "--out",
            str(out),
            "--engine",
            "pymunk",
            "--quick",
            "--workers",
            "1",
            "--docs",
            str(docs),
            "--recipe-samples-for",
            "pymunk=1",
            "--quiet",
        ]
    )


def test_rows_per_recipe_with_every_column(quick):
    _, _, doc = quick
    recipes = [(r["engine"], r["recipe"], r["role"]) for r in doc["rows"]]
    assert recipes == [
        ("pymunk", "default", "default"),
        ("pymunk", "best", "best"),
        ("pymunk", "naive", "naive"),
    ]
    for r in doc["rows"]:
        a = r["accuracy"]
        # the default on the quick run's 3 samples, the other recipes on the 1 asked for
        assert a["pushes"] == (3 if r["role"] == "default" else 1) and a["failed"] == 0
        assert math.isfinite(a["u_max_worst_deg"]) and a["u_max_worst_deg"] >= a["u_max_median_deg"]
        for key, _, _ in sc_mod.OVERHEAD_PROBES:  # the triangle and the ellipse probe
            o = r[key]
            assert o["steps"] > 0 and o["raw_step_s"] > 0, (key, o)
            assert o["overhead"] == pytest.approx(o["cpu_s"] / (o["steps"] * o["raw_step_s"]))
            # the median of an odd number of pair ratios, inside their range
            assert o["pairs"] % 2 == 1 and o["pairs"] >= sc_mod.OVERHEAD_MIN_PAIRS, (key, o)
            assert o["overhead_min"] <= o["overhead_q1"] <= o["overhead"] <= o["overhead_q3"]
            assert o["overhead_q3"] <= o["overhead_max"] and o["runs"] == [o["pairs"]] * 2
        assert r["overhead_target_met"] == sc_mod.overhead_target_met(r)
    conv = doc["rows"][0]["convergence"]
    n, e = zip(*sorted((int(k), v) for k, v in conv["n_curve"].items()), strict=True)
    assert len(n) == 2
    slope = (math.log(e[1]) - math.log(e[0])) / (math.log(n[1]) - math.log(n[0]))
    assert conv["order_N"] == pytest.approx(-slope)


def test_overhead_is_not_below_one_beyond_timing_noise(quick):
    # oracle: the push runs meta['steps'] engine steps of the model raw_step_seconds times,
    # plus read-out and checks, so its CPU time is at least steps x raw step time, up to the
    # noise of CPU timings. The old timer, which guessed the backend's modules and timed
    # another model, gave 0.34 here: the bound catches that. It is not 1 because a recipe
    # with almost no glue sits near 1 and single CPU timings of the same push vary by 5-10 %
    # on a shared machine: pymunk's naive recipe (1.08-1.13 as the median of 4 alternated
    # timings, reports/engines/overhead-probes/pymunk-naive-noise.txt) gave 0.89 and 0.96
    # as the scorecard's minimum of 2. The figure is now the median of interleaved pair
    # ratios (a pair's two sides slow down together, reports/engines/overhead-spread/), so
    # one slow timing of either side cannot pull it under. Every recipe and both probes.
    _, _, doc = quick
    for r in doc["rows"]:
        for key, _, _ in sc_mod.OVERHEAD_PROBES:
            assert r[key]["overhead"] >= 0.75, (r["recipe"], key, r[key])


def test_overhead_probes_are_named_and_both_run(quick):
    # the triangle probe keeps its old keys; the ellipse one is beside it, a different model
    # (the ellipse push has another step count per second only if dt differs: compare the
    # raw steps instead, which time a different model: a 1024-gon against a triangle)
    _, _, doc = quick
    assert doc["overhead_probe"] == {"scenario": "figure5-triangle", "s0_m": 0.05}
    assert [p["key"] for p in doc["overhead_probes"]] == ["overhead", "overhead_ellipse"]
    assert doc["overhead_probes"][1]["scenario"] == "disc-ellipse"
    assert doc["overhead_target"] == sc_mod.OVERHEAD_TARGET
    default = doc["rows"][0]
    assert default["overhead_ellipse"]["raw_step_s"] != default["overhead"]["raw_step_s"]


def test_target_is_judged_on_every_probe():
    def row(*values):
        return {key: {"overhead": v} for (key, _, _), v in zip(sc_mod.OVERHEAD_PROBES, values, strict=True)}

    t = sc_mod.OVERHEAD_TARGET
    assert sc_mod.overhead_target_met(row(1.2, t)) is True
    assert sc_mod.overhead_target_met(row(1.2, t + 0.01)) is False  # the ellipse alone misses
    assert sc_mod.overhead_target_met(row(t + 0.01, 1.0)) is False
    assert sc_mod.overhead_target_met(row(1.2, math.nan)) is None  # a probe without a figure
    assert sc_mod.overhead_target_met(row(math.nan, 2.0)) is False


def test_a_probe_the_recipe_cannot_run_says_why():
    # pymunk models disc fingers only: the ellipse-finger scenario is refused, not run
    r = sc_mod.recipes_for("pymunk")[0]
    o = sc_mod._overhead(r, sc_mod.overhead_probe("ellipse-ellipse", 0.05))
    assert (
        math.isnan(o["overhead"]) and o["note"] == "not modelled: the pymunk backend models disc fingers only"
    )
    doc = {
        "command": "",
        "finished": "now",
        "quick": True,
        "versions": {},
        "sweeps": [],
        "default_samples": 3,
        "recipe_samples": 1,
        "skipped": [],
        "overhead_probe": {"scenario": "figure5-triangle", "s0_m": 0.05},
        "overhead_probes": [{"key": k, "scenario": n, "s0_m": s0} for k, n, s0 in sc_mod.OVERHEAD_PROBES],
        "rows": [
            {
                "engine": "pymunk",
                "recipe": "default",
                "settings": {},
                "accuracy": {
                    "u_max_worst_deg": 0.1,
                    "u_max_median_deg": 0.1,
                    "theta_end_worst_deg": 0.1,
                    "position_end_worst_m": 1e-4,
                    "failed": 0,
                    "pushes": 1,
                    "failed_non_sensitive": 0,
                    "wall_per_push_s": 0.3,
                    "sweeps": {},
                },
                "overhead": {"overhead": 1.2, "cpu_per_push_s": 0.2},
                "overhead_ellipse": o,
                "overhead_target_met": None,
                "convergence": None,
            }
        ],
    }
    line = next(x for x in sc_mod.markdown(doc).splitlines() if x.startswith("| pymunk |"))
    assert line.endswith("| 1.20× | — (not modelled: the pymunk backend models disc fingers only) | — |")
    # a recipe that does not model a sweep its engine's defaults do says why, beside the table
    doc["rows"][0]["not_modelled"] = [{"scenario": "tripod-triangle", "reason": "three feet"}]
    doc["skipped"] = [{"scenario": "ellipse-ellipse", "backend": "pymunk", "reason": "disc fingers only"}]
    notes = sc_mod.markdown(doc).splitlines()[-1]
    assert notes == (
        "Not modelled: pymunk on ellipse-ellipse (disc fingers only); "
        "pymunk default on tripod-triangle (three feet)."
    )


def test_every_engine_times_its_own_raw_step():
    # one mechanism: each engine class carries raw_step_seconds and its scorecard recipes
    from pushpose.registry import get_backend, list_backends

    engines = [b.name for b in list_backends() if b.available and b.name != "analytic"]
    assert {"pymunk", "mujoco"} <= set(engines)
    for e in engines:
        cls = get_backend(e)
        assert callable(getattr(cls, "raw_step_seconds", None)), e
        assert sc_mod.recipes_for(e)[0].role == "default"
        assert {"best", "naive"} <= {r.role for r in sc_mod.recipes_for(e)}, e


def test_accuracy_is_the_runner_metrics(quick):
    out, _, doc = quick
    from pushpose.scenario import load_scenario
    from pushpose.studies.scorecard import QUICK, _run, _subsample, bundled_sweeps

    scs = [_subsample(load_scenario(p), QUICK["default_samples"]) for p in bundled_sweeps()]
    scs = [s for s in scs if s.name in QUICK["sweeps"]]
    metrics, _ = _run(scs, ["pymunk"], out / "runs" / "defaults", 1, False)
    ok = metrics[(metrics["backend"] == "pymunk") & ~metrics["sensitive"].astype(bool)]
    assert doc["rows"][0]["accuracy"]["u_max_worst_deg"] == pytest.approx(float(np.max(ok["u_max_deg"])))


def test_markdown_and_docs_block(quick):
    out, docs, _ = quick
    md = (out / "scorecard.md").read_text()
    assert "| pymunk | default |" in md and "| pymunk | naive |" in md
    # both probes named, each overhead in its column, the target judged on both
    assert "figure5-triangle, s0 = 0.05 m; column 'overhead, disc-ellipse': disc-ellipse, s0 = 0.05 m" in md
    assert f"| overhead | overhead, disc-ellipse | overhead ≤ {sc_mod.OVERHEAD_TARGET}× |" in md
    _, _, doc = quick
    row = next(x for x in md.splitlines() if x.startswith("| pymunk | default |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    o = doc["rows"][0]
    verdict = {True: "yes", False: "**no**", None: "—"}[o["overhead_target_met"]]
    assert cells[-3:] == [
        f"{o['overhead']['overhead']:.2f}× ({o['overhead']['overhead_min']:.2f}–"
        f"{o['overhead']['overhead_max']:.2f}, {o['overhead']['pairs']} pairs)",
        sc_mod._overhead_cell(o["overhead_ellipse"]),
        verdict + (" (range crosses)" if sc_mod.overhead_range_crosses(o) else ""),
    ]
    assert "the median of the ratios of interleaved (push, raw steps) pairs" in md
    assert "(but pymunk's: 1, to fit the time)" in md  # the cut denominator is disclosed
    text = docs.read_text()
    assert text.startswith("# Backends\n\nbefore\n\n") and text.endswith("\n\nafter\n")
    assert "old table" not in text and md.strip() in text


def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["scorecard", "--out", str(tmp_path / "a"), "--engine", "nosuch", "--quick"]) == 2
    assert "unknown backend 'nosuch'" in capsys.readouterr().err
    assert main(["scorecard", "--out", str(tmp_path / "b"), "--engine", "analytic", "--quick"]) == 2
    bad = ["scorecard", "--out", str(tmp_path / "e"), "--engine", "pymunk", "--quick", "--default-samples"]
    assert main([*bad, "pymunk=0"]) == 2
    assert "ENGINE=K" in capsys.readouterr().err
    assert main([*bad, "mujoco=2"]) == 2
    assert "'mujoco' is not an engine being scored" in capsys.readouterr().err
    bad[-1] = "--recipe-samples-for"
    assert main([*bad, "pymunk=x"]) == 2
    assert "--recipe-samples-for" in capsys.readouterr().err
    assert main([*bad, "mujoco=1"]) == 2
    assert "'mujoco' is not an engine being scored" in capsys.readouterr().err
    assert not (tmp_path / "e" / "scorecard.json").exists()
    no_marks = tmp_path / "d.md"
    no_marks.write_text("# nothing\n")
    with pytest.raises(ScenarioError, match="scorecard:begin"):
        sc_mod.run_scorecard(tmp_path / "c", engines=["pymunk"], quick=True, docs=no_marks)
    assert not (tmp_path / "c" / "scorecard.json").exists()


def test_a_failing_raw_timer_is_a_note_not_a_crash(monkeypatch):
    # a 25-minute run must not die on one recipe's timer: the cell says why, as for a push
    from pushpose.registry import get_backend

    def boom(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(get_backend("pymunk"), "raw_step_seconds", classmethod(boom))
    r = sc_mod.recipes_for("pymunk")[0]
    o = sc_mod._overhead(r, sc_mod.overhead_probe("figure5-triangle", 0.05))
    assert math.isnan(o["overhead"]) and o["note"] == "raw step timing failed: RuntimeError: boom"
    assert o["steps"] > 0  # the push itself ran


def _timer(values):
    it = iter(values)
    return lambda: next(it)


def test_overhead_pairs_repeat_short_pushes_more_and_stay_odd():
    # pairs until OVERHEAD_BUDGET_S of CPU on both sides together, at least
    # OVERHEAD_MIN_PAIRS, at most OVERHEAD_MAX_PAIRS, always odd (counted on timings given
    # by hand; the side run first alternates)
    calls = []

    def side(name, value):
        def run():
            calls.append(name)
            return value

        return run

    long = sc_mod._paired_timings(side("push", 10.0), side("raw", 9.0))
    assert len(long) == sc_mod.OVERHEAD_MIN_PAIRS == 3 and long[0] == (10.0, 9.0)
    assert calls[:6] == ["push", "raw", "raw", "push", "push", "raw"]  # interleaved, order turns
    # 0.5 + 0.45 s a pair: 6.0 s after 7 pairs (6.65 s), 7 is odd
    assert len(sc_mod._paired_timings(_timer([0.5] * 40), _timer([0.45] * 40))) == 7
    # 0.6 + 0.4 = 1 s a pair: 6 pairs reach 6.0 s but the count is even, so one more
    assert len(sc_mod._paired_timings(_timer([0.6] * 40), _timer([0.4] * 40))) == 7
    short = sc_mod._paired_timings(_timer([0.01] * 40), _timer([0.01] * 40))
    assert len(short) == sc_mod.OVERHEAD_MAX_PAIRS and len(short) % 2 == 1


def test_pair_overhead_is_the_median_pair_with_its_spread():
    # five pairs of (push s, raw s of the push's 100 steps), given by hand: ratios
    # 1.2, 1.0, 1.5, 1.1, 2.0 -> median 1.2 (the first pair), range 1.0-2.0, quartiles 1.1 / 1.5
    pairs = [(1.2, 1.0), (0.5, 0.5), (3.0, 2.0), (1.1, 1.0), (2.0, 1.0)]
    o = sc_mod.pair_overhead(pairs, 100)
    assert o["overhead"] == pytest.approx(1.2) and o["pairs"] == 5
    assert o["cpu_s"] == 1.2 and o["raw_step_s"] == pytest.approx(0.01)
    assert o["overhead"] == pytest.approx(o["cpu_s"] / (100 * o["raw_step_s"]))
    assert (o["overhead_min"], o["overhead_max"]) == pytest.approx((1.0, 2.0))
    assert (o["overhead_q1"], o["overhead_q3"]) == pytest.approx((1.1, 1.5))
    assert o["pair_ratios"] == pytest.approx([1.2, 1.0, 1.5, 1.1, 2.0])
    assert o["overhead_of_minima"] == pytest.approx(0.5 / 0.5)  # the fastest push, fastest raw
    # a drift that slows both sides of a pair alike leaves the ratios, and the figure, alone:
    # the ratio of independent minima would pair the fast push with the fast raw steps
    drift = [(1.2 * f, 1.0 * f) for f in (1.0, 1.3, 1.6)]
    assert sc_mod.pair_overhead(drift, 10)["overhead_max"] == pytest.approx(1.2)
    # an even count takes the lower middle pair
    assert sc_mod.pair_overhead([(1.0, 1.0), (3.0, 1.0)], 1)["overhead"] == 1.0
    with pytest.raises(ValueError, match="no timings"):
        sc_mod.pair_overhead([], 10)


def test_overhead_cell_prints_the_spread_and_a_crossing_range():
    o = sc_mod.pair_overhead([(1.45, 1.0), (1.40, 1.0), (1.60, 1.0)], 100)
    assert sc_mod._overhead_cell(o) == "1.45× (1.40–1.60, 3 pairs)"
    assert sc_mod._overhead_cell({"overhead": 1.2}) == "1.20×"  # an older file: no pairs
    row = {"overhead": o, "overhead_ellipse": sc_mod.pair_overhead([(1.1, 1.0)], 100)}
    assert sc_mod.overhead_range_crosses(row, 1.5) is True
    assert sc_mod.overhead_range_crosses(row, 1.7) is False
    assert sc_mod.overhead_range_crosses({"overhead": {"overhead": 1.4}}, 1.5) is False


def test_the_committed_scorecard_renders_as_committed():
    # the table code reads older files too (minima of repeated runs, no pairs): the committed
    # scorecard.json renders to the committed scorecard.md, byte for byte
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "reports" / "scorecard"
    doc = json.loads((root / "scorecard.json").read_text())
    assert sc_mod.markdown(doc) == (root / "scorecard.md").read_text()

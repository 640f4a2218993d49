"""The bundled scenarios' one resolver (:mod:`pushpose.scenarios`) names the repository's
``scenarios/*.toml`` files, read independently here from the source tree."""

from pathlib import Path

from pushpose.scenario import load_scenario
from pushpose.scenarios import bundled_path, bundled_paths
from pushpose.studies.scorecard import bundled_sweeps

SOURCE = Path(__file__).resolve().parent.parent / "scenarios"


def test_bundled_paths_are_the_source_trees_toml_files_sorted_by_name():
    expected = sorted(p.name for p in SOURCE.glob("*.toml"))
    got = bundled_paths()
    assert [p.name for p in got] == expected
    assert len(expected) > 0
    for p in got:
        assert p.read_bytes() == (SOURCE / p.name).read_bytes()


def test_bundled_path_names_the_file_and_loads():
    p = bundled_path("figure5-triangle.toml")
    assert p.is_file()
    assert p.read_bytes() == (SOURCE / "figure5-triangle.toml").read_bytes()
    assert load_scenario(p).name == load_scenario(SOURCE / "figure5-triangle.toml").name
    assert not bundled_path("no-such-scenario.toml").exists()


def test_bundled_sweeps_are_the_bundled_files_with_a_sweep():
    expected = [p.name for p in sorted(SOURCE.glob("*.toml")) if load_scenario(p).sweep is not None]
    assert [p.name for p in bundled_sweeps()] == expected

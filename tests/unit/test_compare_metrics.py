"""benchmarks/compare_metrics.py: exact comparison of two reproduce folders, timings left out."""

import importlib.util
import json
from pathlib import Path

_SPEC = importlib.util.spec_from_file_location(
    "compare_metrics", Path(__file__).parents[2] / "benchmarks" / "compare_metrics.py")
compare = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(compare)


def _write(folder: Path, fig: str, metrics: dict) -> None:
    folder.mkdir(exist_ok=True)
    (folder / f"{fig}.json").write_text(json.dumps({"metrics": metrics}))


def test_identical_folders_pass_and_a_difference_is_named(tmp_path, capsys):
    base, new = tmp_path / "base", tmp_path / "new"
    _write(base, "fig05", {"a": 1.0, "b": {"c": [1, 2]}, "timing": {"s": 1.0}})
    _write(new, "fig05", {"a": 1.0, "b": {"c": [1, 2]}, "timing": {"s": 9.0}})
    _write(base, "fig16", {"error_mean_pct": 1.5, "wall_time_s": 3.0, "follow_wall_s": 1.0,
                           "real_time_factor": 2.0})
    _write(new, "fig16", {"error_mean_pct": 1.5, "wall_time_s": 4.0, "follow_wall_s": 2.0,
                          "real_time_factor": 1.0})
    assert compare.main([str(base), str(new)]) == 0
    _write(new, "fig05", {"a": 1.0 + 1e-15, "b": {"c": [1, 2], "d": 0}})
    assert compare.main([str(base), str(new)]) == 1
    assert "fig05: differs: a, b.d" in capsys.readouterr().out


def test_a_figure_without_baseline_fails(tmp_path, capsys):
    _write(tmp_path / "new", "fig07", {"a": 1})
    (tmp_path / "base").mkdir()
    assert compare.main([str(tmp_path / "base"), str(tmp_path / "new")]) == 1
    assert "fig07: no baseline" in capsys.readouterr().out

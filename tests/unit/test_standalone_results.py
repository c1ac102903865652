"""Where standalone runs write their result files (spiking_obs.engine.results_root): memory by
default, a folder of its own per project directory, the project directory when asked."""

import os

from spiking_obs import engine


def test_results_go_to_a_folder_of_their_own_per_project(tmp_path, monkeypatch):
    monkeypatch.setenv("SPIKING_OBS_STANDALONE_RESULTS", str(tmp_path / "memory"))
    first, second = tmp_path / "a", tmp_path / "b"
    (first / "results").mkdir(parents=True)
    (first / "results" / "old.dat").write_bytes(b"0")       # an older build's results
    to_first, to_second = engine._link_results(str(first)), engine._link_results(str(second))
    assert to_first != to_second
    for project, target in ((first, to_first), (second, to_second)):
        link = project / "results"
        assert link.is_symlink() and os.path.realpath(link) == os.path.realpath(target)
        assert target.startswith(str(tmp_path / "memory"))
    assert engine._link_results(str(first)) == to_first                # the same folder again
    assert not os.listdir(to_first)


def test_project_keeps_the_results_in_the_project_directory(tmp_path, monkeypatch):
    monkeypatch.setenv("SPIKING_OBS_STANDALONE_RESULTS", str(tmp_path / "memory"))
    engine._link_results(str(tmp_path / "p"))
    monkeypatch.setenv("SPIKING_OBS_STANDALONE_RESULTS", "project")
    assert engine.results_root() is None
    assert engine._link_results(str(tmp_path / "p")) == str(tmp_path / "p" / "results")
    assert not (tmp_path / "p" / "results").is_symlink()
    monkeypatch.delenv("SPIKING_OBS_STANDALONE_RESULTS")
    shm = os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK)
    assert engine.results_root() == ("/dev/shm/spiking_obs_results" if shm else None)


def test_the_set_up_files_compile_at_O0_with_the_projects_other_flags(tmp_path):
    """engine.compile_project compiles objects.cpp and main.cpp (arrays, files, run_args: no
    arithmetic of the model) with the makefile's flags at -O0; without a makefile, or without an
    OPTIMISATIONS line, nothing is overridden."""
    (tmp_path / "makefile").write_text(
        'PROGRAM = main\nOPTIMISATIONS = -I"/x y/include" -w -O3 -ffast-math -march=native '
        "-std=c++11\nCXXFLAGS = -c $(OPTIMISATIONS) -I.\n")
    assert engine._setup_flags(str(tmp_path)) == (
        '-I"/x y/include" -w -O0 -ffast-math -march=native -std=c++11')
    assert engine._setup_flags(str(tmp_path / "none")) is None
    (tmp_path / "makefile").write_text("PROGRAM = main\n")
    assert engine._setup_flags(str(tmp_path)) is None

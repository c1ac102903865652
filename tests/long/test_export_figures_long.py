"""Every figure that runs a spiking network exports a valid NWB file at quick size (long: fig16
and figs 17-20 take minutes each; fig07, fig11, fig15 and visual are checked by the default suite
in the runs it makes anyway)."""

import pytest

from spiking_obs.runner.export import read_spikes, validate_nwb
from spiking_obs.runner.reproduce import run_reproduction

pytest.importorskip("pynwb")


@pytest.mark.long
@pytest.mark.timeout(1800)
@pytest.mark.parametrize("fig_id", ["fig16", "fig17", "fig18", "fig19", "fig20"])
def test_a_spiking_figure_exports_a_valid_nwb_file(fig_id, tmp_path):
    import pynwb

    paths = run_reproduction(fig_id, tmp_path, seed=0, quick=True, target="numpy",
                             export=("nwb",))
    assert validate_nwb(paths["nwb"]) == []
    assert read_spikes(paths["nwb"])
    with pynwb.NWBHDF5IO(str(paths["nwb"]), "r") as io:
        nwb = io.read()
        assert {"pathway", "position", "excitatory"} <= set(nwb.units.colnames)
        if fig_id in ("fig16", "fig18", "fig19", "fig20"):   # an arm and an actor-critic or bridge
            assert "hand" in nwb.processing["behavior"]["Position"].spatial_series

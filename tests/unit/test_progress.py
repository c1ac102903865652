"""Progress bars: shown in a Jupyter kernel too, fed by Brian2's run reports, summed per run."""

import sys
import types

from brian2 import Network, NeuronGroup, ms

from spiking_obs.runner import progress as prog


def test_a_jupyter_kernel_shows_bars_though_stderr_is_no_terminal(monkeypatch):
    monkeypatch.delenv(prog.QUIET_ENV, raising=False)
    assert prog.is_quiet()                                   # pytest's stderr: no terminal
    kernel = types.SimpleNamespace(kernel=object())
    monkeypatch.setitem(sys.modules, "IPython", types.SimpleNamespace(get_ipython=lambda: kernel))
    assert prog.in_jupyter() and not prog.is_quiet()
    monkeypatch.setenv(prog.QUIET_ENV, "1")
    assert prog.is_quiet()                                   # --quiet still wins


def test_a_network_run_reports_its_simulated_time_into_the_open_bar():
    net = Network(NeuronGroup(1, "dv/dt = -v / (10 * ms) : 1", name="prog_g"), name="prog_net")
    assert prog.run_report() == {}
    before = prog.simulated_total()
    with prog.progress(desc="t", unit="it", quiet=True) as bar:
        net.run(30 * ms, namespace={}, **prog.run_report())
        net.run(20 * ms, namespace={}, **prog.run_report())
    assert abs(bar.simulated_s - 0.05) < 1e-9
    assert abs(prog.simulated_total() - before - 0.05) < 1e-9
    assert prog.run_report() == {}


def test_a_lazy_bar_draws_nothing_until_time_is_reported(monkeypatch):
    made = []
    monkeypatch.setattr(prog.Progress, "_open_bar", lambda self: made.append(self))
    with prog.progress(desc="fig05", quiet=False, lazy=True) as bar:
        assert made == []
        bar.advance(n=0, simulated_s=1.0)
    assert made == [bar]

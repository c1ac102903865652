"""Plots of observational learning (Figs 18–20): paths, SOM labels over time, forces, SSE."""

from __future__ import annotations

import numpy as np

from analysis.metrics.observation import executed_deviation_cm
from analysis.plots.common import get_axes

__all__ = ["plot_paths", "plot_labels", "plot_readout_trials", "plot_sse", "plot_observation",
           "plot_executions", "plot_agent_reach", "plot_conditions"]


def plot_paths(reference, others=(), ax=None, *, reference_label="demonstrated", every: int = 5):
    """The reference hand path as red circles (every ``every``-th sample) and other paths
    (``(label, (T, 2) m, style)`` triples) as lines with squares; metres."""
    ax = get_axes(ax)
    ref = np.asarray(reference)
    ax.plot(ref[::every, 0], ref[::every, 1], "o", mfc="none", color="tab:red",
            label=reference_label)
    for label, path, style in others:
        p = np.asarray(path)
        ax.plot(p[::every, 0], p[::every, 1], style, ms=3, label=label)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)
    return ax


def plot_labels(time_s, perceived, covert, first=None, ax=None):
    """SOM labels over time: perceived (green), covert at convergence (red), first trial (blue)."""
    ax = get_axes(ax)
    ax.step(time_s, perceived, where="post", color="tab:green", label="perceived")
    ax.step(time_s, covert, where="post", color="tab:red", label="covert (last trial)")
    if first is not None:
        ax.step(time_s, first, where="post", color="tab:blue", alpha=0.6,
                label="covert (first trial)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("SOM label")
    ax.legend(fontsize=7)
    return ax


def plot_readout_trials(readout, desired, rehearsed=None, ax=None):
    """Trial by trial, the planning readout's output (its reading of the perceived labels:
    ``readout`` (n, 2) ``(F0 N, decay 1/s)`` for trials 2 … n + 1) beside the desired
    (demonstrated) values (``desired`` ``(F0, decay)``, dashed), and the parameters rehearsed
    in each trial (``rehearsed`` (n, 2), thin); F0 on the left axis, decay on the right."""
    ax = get_axes(ax)
    out = np.asarray(readout, float).reshape(-1, 2)
    trials = np.arange(2, len(out) + 2)
    ax.plot(trials, out[:, 0], "s-", color="tab:blue", ms=4, label="readout F0")
    ax.axhline(desired[0], color="tab:blue", ls="--", lw=1, label="desired F0")
    right = ax.twinx()
    right.plot(trials, out[:, 1], "o-", color="tab:red", ms=4, mfc="none",
               label="readout decay")
    right.axhline(desired[1], color="tab:red", ls="--", lw=1, label="desired decay")
    if rehearsed is not None:
        par = np.asarray(rehearsed, float).reshape(-1, 2)
        ax.plot(trials, par[:, 0], color="tab:blue", lw=0.6, alpha=0.5, label="rehearsed F0")
        right.plot(trials, par[:, 1], color="tab:red", lw=0.6, alpha=0.5,
                   label="rehearsed decay")
    ax.set_xlabel("observation trial")
    ax.set_ylabel("F0 (N)")
    right.set_ylabel("decay (1/s)")
    lines = ax.get_legend_handles_labels()
    more = right.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], fontsize=6, ncol=2)
    return ax


def plot_sse(sse, ax=None, floor=None):
    """SSE per trial (node spacings²), one thin line per run and their mean (thick), log y;
    ``floor``: the mean lowest covert SSE of the parameter grid (``sse_grid_min``), dashed."""
    ax = get_axes(ax)
    s = np.atleast_2d(np.asarray(sse, dtype=float))
    trials = np.arange(1, s.shape[1] + 1)
    for row in s:
        ax.plot(trials, row, color="0.7", lw=0.8)
    ax.plot(trials, s.mean(axis=0), color="k", lw=2, label="mean")
    if floor is not None:
        ax.axhline(floor, color="tab:red", ls="--", lw=1, label="grid minimum")
    ax.set_yscale("log")
    ax.set_xlabel("observation trial")
    ax.set_ylabel("SSE (node spacings²)")
    ax.legend(fontsize=7)
    return ax


def plot_observation(results, time_s, samples_per_block: int, floor=None):
    """Fig 18's four panels from ``results[s][i]``: the first run's demonstrated vs perceived
    path, its labels, the planning readout's output per trial beside the desired values; the
    SSE per trial of every run with ``floor`` (dashed) if given."""
    import matplotlib.pyplot as plt

    r = results[0][0]
    t = time_s
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    plot_paths(r.demonstrated, [("perceived", r.perceived, "s-")], ax=axes[0, 0])
    axes[0, 0].set_title("Demonstrated vs perceived hand")
    plot_labels(t, r.perceived_labels, r.covert_labels[-1], r.covert_labels[0], ax=axes[0, 1])
    axes[0, 1].set_title("SOM labels during observation")
    f = r.demonstrated_force
    if r.readout_perceived is not None and len(r.readout_perceived):
        plot_readout_trials(r.readout_perceived, (f.f0, f.decay), r.params[1:], ax=axes[1, 1])
    axes[1, 1].set_title(f"Planning readout: demonstrated {f.direction}, "
                         f"learned {r.learned_force.direction}", fontsize=9)
    plot_sse([x.sse for runs in results for x in runs], ax=axes[1, 0], floor=floor)
    axes[1, 0].set_title("SSE per observation trial")
    fig.tight_layout()
    return fig


def plot_executions(runs):
    """One panel per run: demonstrated, executed, prior-only (the learner's initial
    parameters) and baseline (force off) paths, and the execution with the analytic force (the
    reference); under it, where the execution applied the attractor's readout, that force (N)
    against the analytic force of the learned parameters and the demonstrated force."""
    import matplotlib.pyplot as plt

    cols = min(4, len(runs))
    rows = int(np.ceil(len(runs) / cols))
    forces = any(r.executed_force is not None for r in runs)
    per = 2 if forces else 1
    fig, axes = plt.subplots(per * rows, cols, figsize=(3.6 * cols, (3.4 + 2.0 * (per - 1)) * rows),
                             squeeze=False,
                             gridspec_kw={"height_ratios": [3.4, 2.0][:per] * rows})
    for j, r in enumerate(runs):
        ax = axes[per * (j // cols), j % cols]
        others = [("executed", r.executed, "s-"), ("baseline (force off)", r.baseline, "-")]
        if r.prior_only is not None:
            others.append(("prior only", r.prior_only, "--"))
        if r.executed_analytic is not None:
            others.append(("executed, analytic force", r.executed_analytic, ":"))
        plot_paths(r.demonstrated, others, ax=ax)
        f = r.demonstrated_force
        prior = ("" if r.prior_only is None else
                 f" / prior {executed_deviation_cm(r.prior_only, r.demonstrated):.1f}")
        ax.set_title(f"{f.direction} F0={f.f0:.0f} N k={f.decay:.1f}/s: "
                     f"{executed_deviation_cm(r.executed, r.demonstrated):.1f} vs "
                     f"{executed_deviation_cm(r.baseline, r.demonstrated):.1f}{prior} cm",
                     fontsize=7)
        if forces:
            _plot_forces(axes[per * (j // cols) + 1, j % cols], r)
    for k in range(len(runs), rows * cols):
        for i in range(per):
            axes[per * (k // cols) + i, k % cols].axis("off")
    fig.tight_layout()
    return fig


def _plot_forces(ax, r) -> None:
    """The attractor's readout force the execution applied, the analytic force of the learned
    parameters (unclipped: the readout follows the clipped ones' where a learned value lies
    outside what the attractor codes) and the demonstrated force (N) against time from onset."""
    if r.executed_force is None:
        ax.axis("off")
        return
    f = r.executed_force
    t = f.dt * np.arange(len(f.magnitudes))
    ax.step(t, f.magnitudes, where="post", label="attractor readout (executed)")
    ax.plot(t, r.learned_force.magnitude(t), "--", label="analytic, learned")
    ax.plot(t, r.demonstrated_force.magnitude(t), ":", color="C3", label="demonstrated")
    ax.set_xlabel("time from onset (s)", fontsize=7)
    ax.set_ylabel("force (N)", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.legend(fontsize=6)


def plot_agent_reach(spikes, substrate, onset_s: float, applied, dt: float, forces=(),
                     paths=(), reference=None, *, reference_label="demonstrated", marks=()):
    """One execution on the agent (:meth:`analysis.experiments.agent.AgentRig.reach` with
    ``record_attractor``): left, the raster of its attractor liquid (``spikes``, the rig's
    ``attractor_spikes``; ``substrate``: the agent's higher-order part of the merged liquid) with
    movement onset (``onset_s``, network time in s) marked, and below it on the same time axis the
    force the readout applied (``applied``, N per control period ``dt`` from onset) against
    ``forces`` (``(label, (n,) N, style)``: the analytic teacher, the demonstrated force); right,
    the hand ``paths`` (``(label, (T, 2) m, style)``) with :func:`plot_paths` around ``reference``
    (a demonstration), or as plain lines with ``marks`` (``(xy, style)``: start, target) without
    one. Returns the figure and its three axes (raster, force, paths)."""
    import matplotlib.pyplot as plt

    from analysis.plots.rasters import plot_liquid_raster
    from brian2 import second

    fig = plt.figure(figsize=(12, 6.5))
    grid = fig.add_gridspec(2, 2, height_ratios=[2, 1], width_ratios=[1.5, 1])
    ax_r = fig.add_subplot(grid[0, 0])
    plot_liquid_raster(spikes, substrate, "attractor", ax=ax_r, time_unit=second, ms=1)
    ax_r.axvline(onset_s, color="tab:orange", lw=1)
    ax_r.set_title("the agent's attractor liquid during the reach (orange: movement onset)",
                   fontsize=9)
    ax_f = fig.add_subplot(grid[1, 0], sharex=ax_r)
    t = onset_s + dt * np.arange(len(applied))
    ax_f.step(t, applied, where="post", color="tab:blue", label="attractor readout (applied)")
    for label, force, style in forces:
        ax_f.plot(t, force, style, label=label)
    ax_f.set_xlabel("network time (s)")
    ax_f.set_ylabel("force (N)")
    ax_f.legend(fontsize=7)
    ax_p = fig.add_subplot(grid[:, 1])
    if reference is not None:
        plot_paths(reference, paths, ax=ax_p, reference_label=reference_label)
    else:
        for label, path, style in paths:
            ax_p.plot(*np.asarray(path).T, style, label=label)
        for xy, style in marks:
            ax_p.plot(*xy, style, ms=8)
        ax_p.set_aspect("equal", adjustable="datalim")
        ax_p.set_xlabel("x (m)")
        ax_p.set_ylabel("y (m)")
        ax_p.legend(fontsize=7)
    fig.tight_layout()
    return fig, (ax_r, ax_f, ax_p)


def plot_conditions(conditions, summary: dict, noises, map_sizes):
    """Fig 20: executed paths of the first run per noise level; the executed deviation
    (``summary``: :func:`analysis.metrics.observation.condition_summary`) against the noise
    and the map size."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(13, 8))
    panels = [axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1]]
    for ax in panels[len(noises):]:
        ax.set_visible(False)       # fewer than four noise levels chosen
    for ax, s in zip(panels, noises):
        r = conditions[("noise", s)][0][0]
        plot_paths(r.demonstrated, [("executed", r.executed, "s-"),
                                    ("perceived", r.perceived, ":")], ax=ax)
        ax.set_title(f"noise {s}: {executed_deviation_cm(r.executed, r.demonstrated):.1f} cm")
    ax = axes[0, 2]
    ax.errorbar(noises, list(summary["executed_deviation_cm_by_noise"].values()),
                yerr=list(summary["executed_deviation_cm_by_noise_sd"].values()), marker="o")
    ax.axhline(summary["baseline_deviation_cm"], color="0.6", ls="--", label="force off")
    ax.set_xscale("log")
    ax.set_xlabel("perception noise σ (m)")
    ax.set_ylabel("executed deviation (cm)")
    ax.legend(fontsize=7)
    ax = axes[1, 2]
    ax.errorbar(map_sizes, list(summary["executed_deviation_cm_by_map"].values()),
                yerr=list(summary["executed_deviation_cm_by_map_sd"].values()), marker="s")
    ax.set_xlabel("map size (labels)")
    ax.set_ylabel("executed deviation (cm)")
    fig.tight_layout()
    return fig

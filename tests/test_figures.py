"""What a reader of each figure must be able to see: measured on the drawn figure
(artists in display coordinates after a draw), not on the code that drew it."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.contour import ContourSet

from deltagen.analysis import figures

from deltagen.analysis import workspace
from deltagen.control import figures as control_figures
from deltagen.control.experiments import mass_matrix_cut
from deltagen.description.params import load_preset

RL5 = load_preset("autonox_rl5")


def _drawn(fig):
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def _points_inside(fig, renderer, box_artist) -> int:
    """How many vertices of the figure's data lines fall inside ``box_artist``'s box."""
    box = box_artist.get_window_extent(renderer)
    inside = 0
    for ax in fig.axes:
        for line in ax.get_lines():
            xy = line.get_xydata()
            if len(xy) < 2:      # legend proxies and markers of no data
                continue
            pix = ax.transData.transform(xy)
            inside += int(np.sum((pix[:, 0] > box.x0) & (pix[:, 0] < box.x1)
                                 & (pix[:, 1] > box.y0) & (pix[:, 1] < box.y1)))
    return inside


def test_mass_matrix_entries_each_have_their_own_colour_scale():
    """Nine colour bars; each image spans its own entry's range (one shared scale
    washed the couplings out: they span a third of the diagonal's range)."""
    cut = mass_matrix_cut(RL5, n=8)
    fig = control_figures.mass_matrix_plot(cut, "RL5")
    images = [ax.images[0] for ax in fig.axes if ax.images]
    assert len(images) == 9
    bars = [ax for ax in fig.axes if not ax.images]
    assert len(bars) == 9
    for k, image in enumerate(images):
        entry = cut.m[..., k // 3, k % 3]
        assert image.get_clim() == pytest.approx((np.nanmin(entry), np.nanmax(entry)))


def test_robustness_predictions_have_one_unit_per_axis():
    """mm (Cartesian laws) and px (sensor laws) on axes of their own, each labelled."""
    rows = [dict(unit="mm", law="p-cart", predicted=np.array([20.0, -5.0, 0.0]),
                 simulated=np.array([20.1, -5.0, 0.0]), diverged=False),
            dict(unit="px", law="p-sensor", predicted=np.array([90.0, 12.0, -10.0]),
                 simulated=np.array([89.9, 12.0, -10.0]), diverged=False)]
    t = np.linspace(0.0, 1.0, 50)
    res = SimpleNamespace(t=t, e=np.full((2, 50, 3), 1e-3) * np.exp(-t)[None, :, None],
                          cases=[SimpleNamespace(law="p-cart", label="exact"),
                                 SimpleNamespace(law="pi-cart", label="exact")])
    fig = control_figures.robustness_plot(res, rows, "RL5")
    for unit, largest in (("mm", 20.1), ("px", 89.9)):
        axes = [ax for ax in fig.axes if f"({unit})" in ax.get_xlabel()]
        assert len(axes) == 1, unit
        assert f"({unit})" in axes[0].get_ylabel()
        data = np.concatenate([ln.get_ydata() for ln in axes[0].get_lines()
                               if ln.get_linestyle() == "None"])
        assert np.max(np.abs(data)) == pytest.approx(largest)


@pytest.fixture(scope="module")
def wmap(model):
    return workspace.workspace_map(model, RL5, workspace.WorkspaceGrid(17, 17))


def test_workspace_slice_outlines_are_visible_on_white_and_on_the_map(model, wmap):
    cut = workspace.horizontal_slice(model, RL5, workspace.best_height(wmap), n=61)
    fig = figures.workspace_slice_plot(cut, "RL5")
    ax = fig.axes[0]
    colours = {tuple(np.round(to_rgb(c.get_edgecolor()[0]), 3)) for c in ax.collections
               if isinstance(c, ContourSet)}
    assert colours, "no outline drawn"
    for rgb in colours:
        # visible on the white outside: not near-white
        assert sum(rgb) < 2.4, f"outline colour {rgb} does not show on white"
    legend = {tuple(np.round(to_rgb(h.get_color()), 3)) for h in ax.get_legend().legend_handles}
    assert colours <= legend


def test_workspace_3d_z_label_is_in_the_figure_and_clear_of_the_colour_bar(wmap):
    fig = figures.workspace_3d_plot(wmap, "RL5")
    renderer = _drawn(fig)
    ax3d, bar = fig.axes
    label = ax3d.zaxis.label.get_window_extent(renderer)
    assert ax3d.zaxis.label.get_text() == "z (mm)"
    assert fig.bbox.contains(label.x0, label.y0) and fig.bbox.contains(label.x1, label.y1)
    assert not label.overlaps(bar.get_tightbbox(renderer))


def test_cycle_legends_cover_no_curve():
    t = np.linspace(0.0, 0.5, 200)
    wave = np.stack([np.sin(2 * np.pi * t * k) for k in (2, 3, 3)], -1)
    fig = figures.cycle_plot(t, 200 * wave, 190 * wave, 400 * wave[:, ::-1], "RL5")
    renderer = _drawn(fig)
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert len(legends) == 2
    for legend in legends:
        assert _points_inside(fig, renderer, legend) == 0
    assert "coincide" in legends[0].get_title().get_text()

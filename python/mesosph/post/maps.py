"""Field figures: mid-plane particle maps (settlement, zones, σz, ε̄pl), bottom pressure maps and
the meso-scale polar plots and surfaces of revolution."""

from __future__ import annotations

import math

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.colors import BoundaryNorm, ListedColormap, Normalize, TwoSlopeNorm
from matplotlib.figure import Figure

from .fields import ZONE_NAMES, classify_zones, normalized_settlement
from .figstyle import STATE_COLOURS, new_figure, styled
from .mesostress import surface_of_revolution
from .options import PostOptions
from .pressure import PressureMap
from .rundir import Geometry, Snapshot
from .sampling import midplane_mask, particle_spacing
from .stress import overburden

MESO_SYMBOL = {"sn": r"$\tilde\sigma_n^I(\varphi)$", "st": r"$\tilde\sigma_t^I(\varphi)$"}
ZONE_COLOURS = ListedColormap(["#3b6fb6", "#f2c14e", "#d1352b"])


def _midplane(snap: Snapshot, geometry: Geometry, options: PostOptions) -> np.ndarray:
    s = particle_spacing(snap.n_particles, geometry)
    ht = options.midplane_half_thickness_B * geometry.B if options.midplane_half_thickness_B else 0.75 * s
    return midplane_mask(snap.x0, geometry, ht)


def _scatter(ax, snap: Snapshot, geometry: Geometry, mask: np.ndarray, values, **kw):
    """Particles of the mid-plane at their current position, x − xc and z in mm."""
    x = 1e3 * (snap.x[mask, 0] - geometry.x_door)
    z = 1e3 * (snap.x[mask, 2] - geometry.z_base)
    sc = ax.scatter(x, z, c=values[mask], s=4.0, marker="s", linewidths=0, rasterized=True, **kw)
    half, dz = 0.5e3 * geometry.B, -1e3 * snap.delta_z
    ax.plot([-half, half], [dz, dz], color="k", lw=3, solid_capstyle="butt")
    ax.set_aspect("equal")
    ax.set_xlim(-0.5e3 * geometry.box_length, 0.5e3 * geometry.box_length)
    ax.set_ylim(min(-1e3 * snap.delta_z, 0.0) - 5, 1e3 * geometry.H * 1.03)
    ax.grid(False)
    return sc


def _marker_area(ax, snap: Snapshot, geometry: Geometry) -> float:
    """Square marker area (pt²) one particle spacing wide on the axes as currently placed."""
    pos = ax.get_position()
    w_in, h_in = ax.figure.get_size_inches()
    x0, x1 = ax.get_xlim()
    z0, z1 = ax.get_ylim()
    pts_per_mm = min(pos.width * w_in * 72 / (x1 - x0), pos.height * h_in * 72 / (z1 - z0))
    side = 1.05e3 * particle_spacing(snap.n_particles, geometry) * pts_per_mm
    return float(np.clip(side, 0.7, 12.0) ** 2)


def _fit_markers(fig, panels) -> None:
    """After the layout is settled, size the square markers of (axes, scatter, snapshot, geometry)."""
    engine = fig.get_layout_engine()
    if engine is not None:
        engine.execute(fig)
    for ax, sc, snap, geometry in panels:
        sc.set_sizes([_marker_area(ax, snap, geometry)])


@styled
def plot_deformation(states: dict[str, Snapshot], geometry: Geometry, options: PostOptions = PostOptions()) -> Figure:
    """Uz/δz (top row) and the active/disturbed/undisturbed zones (bottom row) at each state."""
    n = len(states)
    aspect = geometry.H / geometry.box_length
    fig = new_figure(3.0 * n + 1.0, 2 * 3.0 * aspect + 1.3)
    axes = np.atleast_2d(fig.subplots(2, n, sharex=True, sharey=True, squeeze=False))
    panels = []
    for j, (name, snap) in enumerate(states.items()):
        m = _midplane(snap, geometry, options)
        un = normalized_settlement(snap)
        sc = _scatter(axes[0, j], snap, geometry, m, un, cmap="jet", vmin=0.0, vmax=1.0)
        axes[0, j].set_title(name)
        zones = classify_zones(un, options.active_threshold, options.undisturbed_threshold).astype(float)
        sz = _scatter(axes[1, j], snap, geometry, m, zones, cmap=ZONE_COLOURS,
                      norm=BoundaryNorm([-0.5, 0.5, 1.5, 2.5], 3))
        panels += [(axes[0, j], sc, snap, geometry), (axes[1, j], sz, snap, geometry)]
    for i in range(2):
        axes[i, 0].set_ylabel("z (mm)")
    for ax in axes[-1]:
        ax.set_xlabel("x − xc (mm)")
    fig.colorbar(sc, ax=axes[0, :], label="Uz/δz (–)", shrink=0.9)
    cb = fig.colorbar(sz, ax=axes[1, :], ticks=[0, 1, 2], shrink=0.9)
    cb.ax.set_yticklabels([
        f"{ZONE_NAMES[0]} (≤ {options.undisturbed_threshold:g})", ZONE_NAMES[1],
        f"{ZONE_NAMES[2]} (≥ {options.active_threshold:g})"])
    _fit_markers(fig, panels)
    return fig


@styled
def plot_sigma_z(states: dict[str, Snapshot], geometry: Geometry, options: PostOptions = PostOptions()) -> Figure:
    """σz (top row) and σz/γ(H − z0) (bottom row; > 1 where stress exceeds the overburden)."""
    n = len(states)
    aspect = geometry.H / geometry.box_length
    fig = new_figure(3.0 * n + 1.0, 2 * 3.0 * aspect + 1.3)
    axes = np.atleast_2d(fig.subplots(2, n, sharex=True, sharey=True, squeeze=False))
    vmax = max(float(np.nanpercentile(s.sigma_z, 99.5)) for s in states.values()) / 1e3
    panels = []
    for j, (name, snap) in enumerate(states.items()):
        m = _midplane(snap, geometry, options)
        sc = _scatter(axes[0, j], snap, geometry, m, snap.sigma_z / 1e3, cmap="viridis", vmin=0.0, vmax=vmax)
        axes[0, j].set_title(name)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = snap.sigma_z / overburden(snap.x0[:, 2] - geometry.z_base, geometry)
        sr = _scatter(axes[1, j], snap, geometry, m, np.clip(ratio, 0.0, 3.0), cmap="RdBu_r",
                      norm=TwoSlopeNorm(vcenter=1.0, vmin=0.0, vmax=3.0))
        panels += [(axes[0, j], sc, snap, geometry), (axes[1, j], sr, snap, geometry)]
    for i in range(2):
        axes[i, 0].set_ylabel("z (mm)")
    for ax in axes[-1]:
        ax.set_xlabel("x − xc (mm)")
    fig.colorbar(sc, ax=axes[0, :], label="σz (kPa, compression +)", shrink=0.9)
    fig.colorbar(sr, ax=axes[1, :], label="σz / γ(H − z0) (–)", shrink=0.9)
    _fit_markers(fig, panels)
    return fig


@styled
def plot_plastic(states: dict[str, Snapshot], geometry: Geometry, tracked: dict[str, int],
                 options: PostOptions = PostOptions()) -> Figure:
    """Equivalent plastic strain in the mid-plane with the six tracked particles marked."""
    n = len(states)
    aspect = geometry.H / geometry.box_length
    fig = new_figure(3.0 * n + 1.0, 3.0 * aspect + 1.0)
    axes = np.atleast_1d(fig.subplots(1, n, sharey=True, squeeze=False)[0])
    vmax = max(float(np.nanpercentile(s.eps_pl, 99.5)) for s in states.values()) or 1.0
    panels = []
    for ax, (name, snap) in zip(axes, states.items()):
        m = _midplane(snap, geometry, options)
        sc = _scatter(ax, snap, geometry, m, snap.eps_pl, cmap="magma_r", vmin=0.0, vmax=vmax)
        panels.append((ax, sc, snap, geometry))
        for lab, pid in tracked.items():
            i = int(snap.rows([pid])[0])
            xp, zp = 1e3 * (snap.x[i, 0] - geometry.x_door), 1e3 * (snap.x[i, 2] - geometry.z_base)
            ax.plot(xp, zp, "o", mfc="none", mec="tab:cyan", ms=7, mew=1.5)
            ax.annotate(lab, (xp, zp), xytext=(4, 4), textcoords="offset points", color="tab:cyan",
                        fontsize=9, fontweight="bold")
        ax.set_title(name)
        ax.set_xlabel("x − xc (mm)")
    axes[0].set_ylabel("z (mm)")
    fig.colorbar(sc, ax=list(axes), label="equivalent plastic strain ε̄pl (–)", shrink=0.9)
    _fit_markers(fig, panels)
    return fig


@styled
def plot_pressure_maps(states: dict[str, PressureMap], geometry: Geometry) -> Figure:
    """Contact pressure maps on the door and bases (x–y), common colour scale."""
    n = len(states)
    fig = new_figure(6.5, n * (5.2 * geometry.box_width / geometry.box_length + 0.6) + 0.6)
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
    vmax = max(float(np.nanpercentile(pm.p, 99.0)) for pm in states.values()) / 1e3
    half = 0.5e3 * geometry.B
    for ax, (name, pm) in zip(axes, states.items()):
        X = 1e3 * (pm.x_edges - geometry.x_door)
        Y = 1e3 * pm.y_edges
        mesh = ax.pcolormesh(X, Y, pm.p.T / 1e3, cmap="jet", vmin=0.0, vmax=vmax, rasterized=True)
        for xe in (-half, half):
            ax.axvline(xe, color="w", lw=1.0, ls="--")
        src = {"faces": "contact faces", "particles": "estimate from particle σz"}.get(
            pm.source, "contact faces; bases from particle σz")
        ax.set_title(f"{name} — {src}")
        ax.set_ylabel("y (mm)")
        ax.set_aspect("equal")
        ax.grid(False)
    axes[-1].set_xlabel("x − xc (mm)")
    fig.colorbar(mesh, ax=list(axes), label="contact pressure (kPa)", shrink=0.9)
    return fig


@styled
def plot_meso_polar(curves: dict[str, dict[str, tuple]], quantity: str = "sn") -> Figure:
    """Polar plots of σ̃n^I(φ) or σ̃t^I(φ) of each tracked particle, one curve per state.

    curves: particle label → state name → (φ, σ̃n, σ̃t). φ is drawn from the vertical, mirrored to
    both sides, so each curve is a vertical section of the surface of revolution.
    """
    labels = list(curves)
    ncol = 3
    nrow = math.ceil(len(labels) / ncol)
    fig = new_figure(7.5, 2.7 * nrow + 1.2, layout=None)
    fig.subplots_adjust(left=0.05, right=0.95, top=1 - 0.85 / fig.get_figheight(),
                        bottom=0.6 / fig.get_figheight(), hspace=0.45, wspace=0.35)
    axes = fig.subplots(nrow, ncol, subplot_kw={"projection": "polar"}, squeeze=False).ravel()
    k = 1 if quantity == "sn" else 2
    symbol = MESO_SYMBOL[quantity]
    for ax, lab in zip(axes, labels):
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(-1)
        for (state, c3), col in zip(curves[lab].items(), STATE_COLOURS):
            phi, vals = c3[0], np.abs(c3[k]) / 1e3
            ang = np.concatenate([phi, 2 * math.pi - phi[::-1], phi[:1]])
            ax.plot(ang, np.concatenate([vals, vals[::-1], vals[:1]]), color=col, lw=1.1, label=state)
        ax.set_title(f"particle {lab}", pad=10)
        ax.tick_params(labelsize=6)
    for ax in axes[len(labels):]:
        ax.set_visible(False)
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=len(names))
    fig.suptitle(f"Meso-stress |{symbol}| (kPa) against φ, the inclination from the vertical axis")
    return fig


@styled
def plot_meso_surfaces(curves: dict[str, dict[str, tuple]], quantity: str = "sn") -> Figure:
    """Surfaces of revolution r = |σ̃^I(φ)| about z: rows particles, columns states."""
    labels = list(curves)
    states = list(next(iter(curves.values())))
    k = 1 if quantity == "sn" else 2
    fig = new_figure(1.7 * len(states) + 1.2, 1.6 * len(labels) + 0.8, layout=None)
    fig.subplots_adjust(left=0.05, right=0.85, top=1 - 0.75 / fig.get_figheight(), bottom=0.02,
                        hspace=0.05, wspace=0.05)
    rmax = max(float(np.max(np.abs(c[k]))) for per in curves.values() for c in per.values()) / 1e3
    for i, lab in enumerate(labels):
        for j, st in enumerate(states):
            ax = fig.add_subplot(len(labels), len(states), i * len(states) + j + 1, projection="3d")
            phi, vals = curves[lab][st][0], curves[lab][st][k] / 1e3
            X, Y, Z = surface_of_revolution(phi, vals, n_theta=25)
            R = np.sqrt(X ** 2 + Y ** 2 + Z ** 2)
            ax.plot_surface(X, Y, Z, facecolors=_colours(R / rmax), linewidth=0, antialiased=False,
                            shade=False, rstride=1, cstride=1, rasterized=True)
            for setlim in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
                setlim(-rmax, rmax)
            ax.set_box_aspect((1, 1, 1), zoom=1.6)
            ax.set_axis_off()
            if i == 0:
                ax.set_title(st, fontsize=7)
            if j == 0:
                ax.text2D(-0.1, 0.5, lab, transform=ax.transAxes, fontsize=9, fontweight="bold")
    cax = fig.add_axes((0.88, 0.3, 0.02, 0.4))
    fig.colorbar(ScalarMappable(Normalize(0.0, rmax), "viridis"), cax=cax,
                 label=f"|{MESO_SYMBOL[quantity]}| (kPa)")
    fig.suptitle(f"|{MESO_SYMBOL[quantity]}| as surfaces of revolution about z "
                 f"(common scale, max {rmax:.3g} kPa)")
    return fig


def _colours(t: np.ndarray):
    return colormaps["viridis"](np.clip(t, 0.0, 1.0))

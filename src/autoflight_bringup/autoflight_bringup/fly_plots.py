"""The plots of an ``autoflight fly`` run (``plots/`` of its results): the flown path over the
planned one, the deviations and roll, the course angles and the commands; with a landing the
approach in the runway frame (side and top), with a takeoff the ground roll and climb-out."""
import os

import numpy as np

from . import outputs



def _save(fig, plot_dir, name):
    """Lay out, write plot_dir/name (90 dpi) and close a figure; returns its path."""
    plt = outputs.pyplot()
    fig.tight_layout()
    path = os.path.join(plot_dir, name)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path

def plot_fly(rows, path_pts, plot_dir, res):
    """path.png, deviations.png and course_commands.png in ``plot_dir`` from the timeseries
    ``rows``, the planned path's points ``path_pts`` (N, 3) [NED m] and the run's ``res``
    (plan, controller, wind: the title)."""
    plt = outputs.pyplot()
    os.makedirs(plot_dir, exist_ok=True)
    t = np.array([r['t_s'] for r in rows])
    col = lambda k: np.array([r[k] for r in rows], float)  # noqa: E731
    title = f"{res['plan']} · {res['controller']} · wind {res['wind']['speed_kt']:g} kt from {res['wind']['from_deg']:g}°"
    # flight path over the plan (Fig. 3, 6)
    fig, ax = plt.subplots(figsize=(8, 8))
    if len(path_pts):
        ax.plot(path_pts[:, 1], path_pts[:, 0], 'k--', lw=1, label='planned trajectory')
    ax.plot(col('east_m'), col('north_m'), 'C0', lw=1.2, label='flown')
    ax.set_xlabel('east [m]')
    ax.set_ylabel('north [m]')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True)
    ax.legend()
    ax.set_title(title)
    _save(fig, plot_dir, 'path.png')
    # deviations (Fig. 4, 5)
    fig, ax = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    ax[0].plot(t, col('dev_lat_m'))
    ax[0].set_ylabel('Δy [m] (right +)')
    ax[1].plot(t, col('dev_vert_m'))
    ax[1].set_ylabel('Δz [m] (below +)')
    ax[2].plot(t, col('phi_deg'), label='Φ')
    ax[2].plot(t, col('phi_cmd_deg'), '--', label='Φ_cmd')
    ax[2].set_ylabel('roll [deg]')
    ax[2].set_xlabel('t [s]')
    for a in ax:
        a.grid(True)
    ax[2].legend()
    ax[0].set_title(title)
    _save(fig, plot_dir, 'deviations.png')
    # course angles and commands (Fig. 7, 8)
    fig, ax = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    ax[0].plot(t, np.degrees(np.unwrap(np.radians(col('chi_deg')))), label='χ_K')
    ax[0].plot(t, np.degrees(np.unwrap(np.radians(col('chi_ref_deg')))), '--', label='χ_T')
    ax[0].set_ylabel('course [deg]')
    ax[0].legend()
    ax[1].plot(t, col('f_y_cmd_g'), label='f_y,cmd/g')
    ax[1].plot(t, col('df_z_cmd_g'), label='Δf_z,cmd/g')
    ax[1].set_ylabel('u_ol,nrm,K [-]')
    ax[1].legend()
    ax[2].plot(t, col('nz'), label='n_z')
    ax[2].plot(t, col('nz_cmd'), '--', label='n_z,cmd')
    ax[2].set_ylabel('n_z [-]')
    ax[2].set_xlabel('t [s]')
    ax[2].legend()
    for a in ax:
        a.grid(True)
    ax[0].set_title(title)
    _save(fig, plot_dir, 'course_commands.png')
    # the approach and the takeoff in the runway frame (a flight with landings / takeoffs)
    plot_takeoff_landing(rows, plot_dir, res)


def _blocks(res):
    """(takeoff, landing) block mappings of the flight (run_info ``takeoff_landing``: as flown,
    with the aircraft file's numbers; None where absent) and the reference point's height on
    the wheels."""
    tl = res.get('takeoff_landing') or {}
    from traj_gen_node.runway import DEFAULT_CG_HEIGHT_M
    return tl.get('takeoff'), tl.get('landing'), tl.get('cg_height_m', DEFAULT_CG_HEIGHT_M)


def _runway_xyh(rows, rwy):
    """x along from the threshold, y right of the centre line, h height above the runway [m] of
    the reference point (the CG) of every row (landing_metrics.runway_frame)."""
    from .landing_metrics import runway_frame
    xy = runway_frame(rwy)
    p = np.array([xy(float(r['north_m']), float(r['east_m'])) for r in rows]).reshape(-1, 2)
    h = np.array([float(r['alt_m']) for r in rows]) - rwy['elevation_m']
    return p[:, 0], p[:, 1], h


def _runway_outline(ax, rwy, x0=None):
    L, w = rwy['length_m'], rwy['width_m']
    ax.fill([0, L, L, 0], [-w / 2, -w / 2, w / 2, w / 2], color='0.85', zorder=0,
            label=f"runway {L:g} m × {w:g} m")
    ax.axhline(0.0, color='0.5', lw=0.8, ls='-.', zorder=1)


def plot_takeoff_landing(rows, plot_dir, res):
    """approach_side.png and approach_top.png of the (first) landing, takeoff.png of the (first)
    takeoff, in the runway frame; nothing for a flight without landings / takeoffs.  Returns
    the files written."""
    runways = res.get('runways') or {}
    written = []
    if not rows or not ((res.get('landings') and runways.get('landing'))
                        or (res.get('takeoffs') and runways.get('takeoff'))):
        return written
    plt = outputs.pyplot()
    os.makedirs(plot_dir, exist_ok=True)
    tcfg, lcfg, CG = _blocks(res)
    from traj_gen_node.runway import flare_geometry
    wind = res.get('wind', {})
    wtxt = f"wind {wind.get('speed_kt', 0):g} kt from {wind.get('from_deg', 0):g}°" + (
        f", turbulence {wind['turbulence']}" if wind.get('turbulence', 'none') != 'none' else '')
    t = np.array([float(r['t_s']) for r in rows])
    if res.get('landings') and runways.get('landing'):
        rwy = runways['landing']
        lnd = res['landings'][0]
        t0 = lnd.get('t_approach_s', t[0])
        t1 = lnd.get('t_stop_s', lnd.get('t_go_around_s', t[-1]) + (30.0 if lnd.get('go_around') else 0.0))
        sel = (t >= t0 - 5.0) & (t <= t1 + 1e-6)
        x, y, h = _runway_xyh([r for r, s in zip(rows, sel) if s], rwy)
        title = f"{res.get('plan')} · landing runway {rwy['heading_deg']:03.0f}° · {wtxt}"
        td = (lnd.get('touchdown_along_m'), lnd.get('touchdown_centreline_m')) \
            if lnd.get('touched_down') else None
        # side view: height above the runway vs distance from the threshold
        fig, ax = plt.subplots(2, 1, figsize=(10, 8))
        for a, xmin in zip(ax, (None, -600.0)):
            m = np.ones_like(x, bool) if xmin is None else x >= xmin
            a.plot(x[m], h[m], 'C0', lw=1.4, label='flown (CG)')
            if lcfg is not None:
                tg = np.tan(np.radians(lcfg['glide_path_deg']))
                xa = lcfg['aim_point_m']
                tau, xf, xtd, lam = flare_geometry(lcfg['glide_path_deg'], xa, lcfg['flare_height_m'],
                                                   lcfg['touchdown_sink_mps'], lcfg['approach_tas_mps'])
                lo = float(np.min(x[m])) if m.any() else xf - 1000.0
                xg = np.linspace(min(lo, xf), xf, 200)
                a.plot(xg, (xa - xg) * tg + CG, 'k--', lw=1,
                       label=f'glide path {lcfg["glide_path_deg"]:g}° (+CG {CG:g} m)')
                a.plot(np.linspace(xf, xa, 20), (xa - np.linspace(xf, xa, 20)) * tg + CG, 'k:',
                       lw=0.8)
                zc = -lcfg['touchdown_sink_mps'] * tau
                xs = np.linspace(xf, xtd, 100)
                a.plot(xs, (lcfg['flare_height_m'] - zc) * np.exp(-(xs - xf) / lam) + zc + CG,
                       'C3--', lw=1.2, label=f'flare from {lcfg["flare_height_m"]:g} m')
                a.plot([xa], [CG], 'kx', ms=9, mew=2, label=f'aim point {xa:.0f} m')
                a.plot([xtd], [CG], 'C3^', ms=8, label=f'planned touchdown {xtd:.0f} m')
                if xmin is None:
                    a.axhline(lcfg['decision_height_m'] + CG, color='C2', lw=0.8, ls=':',
                              label=f'DH {lcfg["decision_height_m"]:g} m')
            if td is not None:
                a.plot([td[0]], [CG], 'C1o', ms=8, label=f'touchdown {td[0]:.0f} m')
            a.axvspan(0.0, rwy['length_m'], color='0.9', zorder=0)
            a.axhline(0.0, color='0.4', lw=0.8)
            a.grid(True)
            a.set_ylabel('height above the runway [m]')
        ax[1].set_xlim(-600.0, max(float(np.max(x)) + 50.0, 900.0))
        ax[1].set_ylim(-1.0, 40.0)
        ax[1].set_xlabel('distance from the threshold [m]')
        ax[0].legend(fontsize=8, loc='upper right')
        ax[0].set_title(title, fontsize=10)
        written.append(_save(fig, plot_dir, 'approach_side.png'))
        # top view: cross-track vs along-track
        fig, ax = plt.subplots(2, 1, figsize=(10, 7))
        for a, xmin in zip(ax, (None, -600.0)):
            m = np.ones_like(x, bool) if xmin is None else x >= xmin
            _runway_outline(a, rwy)
            a.plot(x[m], y[m], 'C0', lw=1.4, label='flown (CG)')
            if lcfg is not None:
                a.plot([lcfg['aim_point_m']], [0.0], 'kx', ms=9, mew=2, label='aim point')
                a.plot([lcfg['touchdown_m']], [0.0], 'C3^', ms=8, label='planned touchdown')
            if td is not None:
                a.plot([td[0]], [td[1]], 'C1o', ms=8,
                       label=f'touchdown {td[0]:.0f} m, {td[1]:+.2f} m')
            a.grid(True)
            a.set_ylabel('cross-track y [m] (right +)')
        ax[1].set_xlim(-600.0, rwy['length_m'] + 50.0)
        ax[1].set_ylim(-0.5 * rwy['width_m'] - 5.0, 0.5 * rwy['width_m'] + 5.0)
        ax[1].set_xlabel('distance from the threshold [m]')
        ax[0].legend(fontsize=8, loc='best')
        ax[0].set_title(title, fontsize=10)
        written.append(_save(fig, plot_dir, 'approach_top.png'))
    if res.get('takeoffs') and runways.get('takeoff'):
        rwy = runways['takeoff']
        tko = res['takeoffs'][0]
        t0 = tko.get('t_start_s', t[0])
        t_lo = tko.get('t_liftoff_s')
        sel = t >= t0
        xr, yr, hr = _runway_xyh([r for r, s in zip(rows, sel) if s], rwy)
        # up to the hand-over height (and 5 s beyond: the route turns away then)
        ho = (tcfg['handover_height_m'] if tcfg is not None else 120.0) + CG
        ts = t[sel]
        if np.any(hr >= ho):
            keep = ts <= ts[int(np.argmax(hr >= ho))] + 5.0
            xr, yr, hr = xr[keep], yr[keep], hr[keep]
        fig, ax = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
        ax[0].plot(xr, hr, 'C0', lw=1.4, label='flown (CG)')
        ax[0].axhline(ho, color='C2', lw=0.8, ls=':', label=f'hand-over {ho - CG:g} m')
        ax[1].plot(xr, yr, 'C0', lw=1.4, label='centre-line deviation')
        if t_lo is not None:
            xl = tko.get('liftoff_along_m')
            for a in ax:
                a.axvline(xl, color='C1', lw=1, ls='--',
                          label=f"lift-off {xl:.0f} m, {tko.get('liftoff_cas_kt', float('nan')):.1f} kt CAS")
        if tcfg is not None and tcfg['ground_roll_m']:
            xe = tcfg['start_along_m'] + tcfg['ground_roll_m']
            for a in ax:
                a.axvline(xe, color='C3', lw=0.8, ls=':',
                          label=f'estimated ground roll end {xe:.0f} m')
        for a in ax:
            a.axvspan(0.0, rwy['length_m'], color='0.9', zorder=0)
            a.grid(True)
            a.legend(fontsize=8, loc='best')
        ax[0].set_ylabel('height above the runway [m]')
        ax[1].set_ylabel('cross-track y [m] (right +)')
        ax[1].set_xlabel('distance from the threshold [m]')
        ax[0].set_title(f"{res.get('plan')} · takeoff runway {rwy['heading_deg']:03.0f}° · {wtxt}",
                        fontsize=10)
        written.append(_save(fig, plot_dir, 'takeoff.png'))
    return written

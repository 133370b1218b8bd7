"""The plots of an ``autoflight fly`` run (``plots/`` of its results): the flown path over the
planned one, the deviations and roll, the course angles and the commands."""
import os

import numpy as np

from . import outputs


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
    fig.tight_layout()
    fig.savefig(os.path.join(plot_dir, 'path.png'), dpi=90)
    plt.close(fig)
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
    fig.tight_layout()
    fig.savefig(os.path.join(plot_dir, 'deviations.png'), dpi=90)
    plt.close(fig)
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
    fig.tight_layout()
    fig.savefig(os.path.join(plot_dir, 'course_commands.png'), dpi=90)
    plt.close(fig)

"""The INS filter's per-sample loops, written once in plain numpy and compiled by numba when it is
installed (an optional dependency: ``pip install numba``), run as Python otherwise.

The same source serves both: only array arguments, no Python objects, so ``numba.njit`` takes
it as it is. Compiled, a sample of the forward pass costs ~2 µs and of the smoother ~4 µs; as
Python ~150 and ~250 µs (``benchmarks/bench_dead_reckoning.py`` prints the figures of the run).
The maths are described in ``imuscope.core.ins.filter``.

Update kinds are a bit mask per sample: 1 zero velocity, 2 zero angular rate, 4 heading, 8 level,
16 stance height (the height at the end of a stance is the previous stance's).
"""

from __future__ import annotations

import os

import numpy as np

N = 15
GRAVITY_Z = -9.80665  # ENU acceleration of gravity, m/s² (imuscope.core.samples.GRAVITY_MPS2)


def _skew(v):
    out = np.zeros((3, 3))
    out[0, 1], out[0, 2] = -v[2], v[1]
    out[1, 0], out[1, 2] = v[2], -v[0]
    out[2, 0], out[2, 1] = -v[1], v[0]
    return out


def _exp(phi):
    """Rotation matrix of a rotation vector (rad), Rodrigues."""
    k = _skew(phi)
    angle2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    if angle2 < 1e-16:
        return np.eye(3) + k + 0.5 * (k @ k)
    angle = np.sqrt(angle2)
    return np.eye(3) + (np.sin(angle) / angle) * k + ((1.0 - np.cos(angle)) / angle2) * (k @ k)


def _log(rot):
    """Rotation vector (rad) of a rotation matrix (angles below π)."""
    c = 0.5 * (rot[0, 0] + rot[1, 1] + rot[2, 2] - 1.0)
    c = min(1.0, max(-1.0, c))
    angle = np.arccos(c)
    w = np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    if angle < 1e-8:
        return 0.5 * w
    return w * (angle / (2.0 * np.sin(angle)))


def _transition_times(cov, rot, f_enu, dt):
    """F · cov for the error state's transition F = I + Δt·A over one step (module
    imuscope.core.ins.filter), by blocks: A is sparse (δp' = δv, δv' = −[f]×δθ − R δb_a, δθ' = −R δb_g)."""
    sk = _skew(f_enu)
    out = cov.copy()
    out[0:3, :] += dt * cov[3:6, :]
    out[3:6, :] -= dt * (sk @ cov[6:9, :] + rot @ cov[9:12, :])
    out[6:9, :] -= dt * (rot @ cov[12:15, :])
    return out


def _step_q(q_density2, dynamic_q, k):
    """The process noise densities² of the step ending at sample k: the constant ones plus the
    sample's dynamic velocity (m²/s³) and attitude (rad²/s) terms (imuscope.core.ins.filter)."""
    q = q_density2.copy()
    for i in range(3):
        q[3 + i] += dynamic_q[k, 0]
        q[6 + i] += dynamic_q[k, 1]
    return q


def _predict_cov(cov, rot, f_enu, dt, q_density2):
    """(F·cov, F·cov·Fᵀ + Q·Δt): the covariance predicted over one step, and the product the
    smoother's gain needs."""
    fp = _transition_times(cov, rot, f_enu, dt)
    predicted = _transition_times(fp.T.copy(), rot, f_enu, dt).T.copy()  # F (F P)ᵀ = (F P Fᵀ)ᵀ
    for i in range(N):
        predicted[i, i] += q_density2[i] * dt
    return fp, predicted


def _observed(kind):
    """The error-state indices an update of ``kind`` observes (−1 padding), and their count."""
    rows = np.full(8, -1)
    m = 0
    if kind & 16:
        rows[m] = 2
        m += 1
    if kind & 1:
        for i in range(3):
            rows[m] = 3 + i
            m += 1
    if kind & 2:
        for i in range(3):
            rows[m] = 12 + i
            m += 1
    if kind & 4:
        rows[m] = 8
        m += 1
    return rows, m


def _update(cov, kind, meas_var):
    """Gain (15, m) and the Joseph-form covariance of an update observing error components directly."""
    rows, m = _observed(kind)
    h = np.zeros((m, N))
    r = np.zeros(m)
    for i in range(m):
        h[i, rows[i]] = 1.0
        j = rows[i]
        r[i] = (
            meas_var[4]
            if j < 3
            else (meas_var[0] if j < 6 else (meas_var[1] if j >= 12 else meas_var[2]))
        )
    s = h @ cov @ h.T
    for i in range(m):
        s[i, i] += r[i]
    pht = cov @ h.T
    gain = np.linalg.solve(s, pht.T).T
    if kind & 16:
        # the stance height corrects the vertical only (height, vertical velocity, vertical
        # accelerometer bias): through the tilt it would turn the horizontal track, and what
        # makes a foot INS climb (lever arm, scale factor) is no tilt. Joseph form holds for any gain.
        for i in range(N):
            if i != 2 and i != 5 and i != 11:
                gain[i, 0] = 0.0
    ikh = np.eye(N) - gain @ h
    cov = ikh @ cov @ ikh.T + (gain * r) @ gain.T
    cov = 0.5 * (cov + cov.T)
    return gain, cov


def _gravity_rows(f_enu):
    """H (2, 15) of the level pseudo-measurement: the horizontal specific force is zero (the
    board does not accelerate), so its estimate f̂ observes the tilt: δf = −[f̂]× δθ."""
    h = np.zeros((2, N))
    sk = _skew(f_enu)
    for i in range(2):
        for j in range(3):
            h[i, 6 + j] = -sk[i, j]
    return h


def _general_update(cov, h, var):
    """Gain and Joseph-form covariance for a measurement with rows ``h`` (m, 15), each of variance ``var``."""
    m = h.shape[0]
    s = h @ cov @ h.T
    for i in range(m):
        s[i, i] += var
    gain = np.linalg.solve(s, h @ cov).T
    ikh = np.eye(N) - gain @ h
    cov = ikh @ cov @ ikh.T + var * (gain @ gain.T)
    return gain, 0.5 * (cov + cov.T)


def forward_loop(
    acc,
    gyro,
    dt,
    zero_velocity,
    zero_rate,
    mag,
    heading_ok,
    level_ok,
    q_density2,
    dynamic_q,
    meas_var,
    rot0,
    gyro_bias0,
    cov0,
    every,
    largest_var,
    pos,
    vel,
    rots,
    acc_bias,
    gyro_bias,
    pos_var,
    kinds,
    level_f,
    checkpoints,
):
    """The filter over n samples, into the output arrays; returns the sample it diverged at (−1: none).

    acc (n, 3) m/s², gyro (n, 3) rad/s, dt (n,) s, zero_velocity / zero_rate / heading_ok (n,)
    bool, mag (n, 3) sensor frame; level_ok (n,) bool where the horizontal specific force is
    taken as zero (low dynamics in motion); q_density2 (15,) process noise densities², dynamic_q
    (n, 2) the densities² added to the velocity's and the attitude's at each sample; meas_var
    (6,) variances of zero velocity (m²/s²), zero rate (rad²/s²), heading (rad²), the level
    measurement (m²/s⁴) and the stance height (m², inf: none), then the stance height's gate (m); level_f (n, 3) receives the ENU specific force that update used; checkpoints
    (n // every + 1, 15, 15) receives the filtered covariance at every ``every``-th sample.
    """
    n = dt.shape[0]
    p = np.zeros(3)
    v = np.zeros(3)
    rot = rot0.copy()
    ba = np.zeros(3)
    bg = gyro_bias0.copy()
    cov = cov0.copy()
    stance_height = np.nan  # m, the height at the end of the last stance (nan: none yet)
    for k in range(n):
        step = dt[k]
        if k > 0 and step > 0.0:
            # the attitude first: the specific force read at sample k is turned by the attitude
            # at k, not the one a step before (a swing turns ~3° a step at 200 Hz)
            rot = rot @ _exp((gyro[k] - bg) * step)
            f_enu = rot @ (acc[k] - ba)
            a = f_enu.copy()
            a[2] += GRAVITY_Z
            p = p + v * step + 0.5 * step * step * a
            v = v + a * step
            cov = _predict_cov(cov, rot, f_enu, step, _step_q(q_density2, dynamic_q, k))[1]
        kind = 0
        if zero_velocity[k]:
            kind |= 1
            if zero_rate[k] and np.isfinite(meas_var[1]):
                kind |= 2
        # the end of a stance: the foot is back on the floor it left, unless it moved by more
        # than the gate (a stair, a kerb): then that is the new floor
        stance_end = zero_velocity[k] and (k + 1 == n or not zero_velocity[k + 1])
        if stance_end and np.isfinite(meas_var[4]) and np.isfinite(stance_height):
            if abs(p[2] - stance_height) < meas_var[5]:
                kind |= 16
        heading = 0.0
        if heading_ok[k] and np.isfinite(meas_var[2]):
            field = rot @ mag[k]
            heading = np.arctan2(field[0], field[1])  # azimuth east of north; the true field's is 0
            kind |= 4
        if kind:
            rows, m = _observed(kind)
            innovation = np.zeros(m)
            for i in range(m):
                j = rows[i]
                if j < 3:
                    innovation[i] = stance_height - p[2]  # the last stance's height: δp_z
                elif j < 6:
                    innovation[i] = -v[j - 3]  # v = 0: −v̂ = δv
                elif j >= 12:
                    innovation[i] = gyro[k, j - 12] - bg[j - 12]  # ω − b̂_g = δb_g at rest
                else:
                    innovation[i] = heading  # Exp(δθ) turns the azimuth by −δθ_z
            gain, cov = _update(cov, kind, meas_var)
            dx = gain @ innovation
            p = p + dx[0:3]
            v = v + dx[3:6]
            rot = _exp(dx[6:9]) @ rot
            ba = ba + dx[9:12]
            bg = bg + dx[12:15]
        if level_ok[k] and not zero_velocity[k] and np.isfinite(meas_var[3]):
            f_enu = rot @ (acc[k] - ba)
            h = _gravity_rows(f_enu)
            gain, cov = _general_update(cov, h, meas_var[3])
            dx = gain @ (-f_enu[0:2])
            p = p + dx[0:3]
            v = v + dx[3:6]
            rot = _exp(dx[6:9]) @ rot
            ba = ba + dx[9:12]
            bg = bg + dx[12:15]
            level_f[k] = f_enu
            kind |= 8
        if stance_end:
            stance_height = p[2]
        kinds[k] = kind
        healthy = np.all(np.isfinite(p)) and np.all(np.isfinite(v)) and np.all(np.isfinite(rot))
        for i in range(N):
            if not (cov[i, i] > -1e-12 and cov[i, i] < largest_var):
                healthy = False
        if not healthy:
            return k
        pos[k] = p
        vel[k] = v
        rots[k] = rot
        acc_bias[k] = ba
        gyro_bias[k] = bg
        pos_var[k, 0], pos_var[k, 1], pos_var[k, 2] = cov[0, 0], cov[1, 1], cov[2, 2]
        if k % every == 0:
            checkpoints[k // every] = cov
    return -1


def smooth_loop(
    acc,
    gyro,
    dt,
    q_density2,
    dynamic_q,
    meas_var,
    every,
    kinds,
    level_f,
    checkpoints,
    f_pos,
    f_vel,
    f_rot,
    f_ba,
    f_bg,
    pos,
    vel,
    rots,
    acc_bias,
    gyro_bias,
    pos_var,
):
    """The Rauch–Tung–Striebel pass over a forward run of n samples (``f_*``: its filtered
    states), into the output arrays (which start as copies of the filtered ones). The filtered
    covariances are replayed block by block from the checkpoints."""
    n = dt.shape[0]
    block = np.zeros((every, N, N))
    smoothed = np.zeros((N, N))
    start = ((n - 1) // every) * every
    first = True
    while start >= 0:
        stop = min(n, start + every)
        cov = checkpoints[start // every].copy()
        block[0] = cov
        for k in range(start + 1, stop):  # the forward covariances again, from the checkpoint
            step = dt[k]
            if step > 0.0:
                rot_k = f_rot[k - 1] @ _exp((gyro[k] - f_bg[k - 1]) * step)
                f_enu = rot_k @ (acc[k] - f_ba[k - 1])
                fp, cov = _predict_cov(cov, rot_k, f_enu, step, _step_q(q_density2, dynamic_q, k))
            if kinds[k] & 23:
                gain, cov = _update(cov, kinds[k] & 23, meas_var)
            if kinds[k] & 8:
                gain, cov = _general_update(cov, _gravity_rows(level_f[k]), meas_var[3])
            block[k - start] = cov
        for k in range(stop - 1, start - 1, -1):
            cov_k = block[k - start]
            if first:
                smoothed = cov_k.copy()
                first = False
                continue
            step = dt[k + 1]
            rot_k = f_rot[k]
            if step > 0.0:
                pred_rot = rot_k @ _exp((gyro[k + 1] - f_bg[k]) * step)
                f_enu = pred_rot @ (acc[k + 1] - f_ba[k])
                a = f_enu.copy()
                a[2] += GRAVITY_Z
                fp, predicted = _predict_cov(
                    cov_k, pred_rot, f_enu, step, _step_q(q_density2, dynamic_q, k + 1)
                )
                gain = np.linalg.solve(predicted, fp).T  # P Fᵀ (P⁻)⁻¹, P⁻ symmetric
                pred_p = f_pos[k] + f_vel[k] * step + 0.5 * step * step * a
                pred_v = f_vel[k] + a * step
            else:
                predicted = cov_k.copy()
                gain = np.eye(N)
                pred_p, pred_v, pred_rot = f_pos[k].copy(), f_vel[k].copy(), rot_k.copy()
            diff = np.zeros(N)
            diff[0:3] = pos[k + 1] - pred_p
            diff[3:6] = vel[k + 1] - pred_v
            diff[6:9] = _log(rots[k + 1] @ pred_rot.T)
            diff[9:12] = acc_bias[k + 1] - f_ba[k]
            diff[12:15] = gyro_bias[k + 1] - f_bg[k]
            dx = gain @ diff
            pos[k] = f_pos[k] + dx[0:3]
            vel[k] = f_vel[k] + dx[3:6]
            rots[k] = _exp(dx[6:9]) @ rot_k
            acc_bias[k] = f_ba[k] + dx[9:12]
            gyro_bias[k] = f_bg[k] + dx[12:15]
            smoothed = cov_k + gain @ (smoothed - predicted) @ gain.T
            pos_var[k, 0], pos_var[k, 1], pos_var[k, 2] = (
                smoothed[0, 0],
                smoothed[1, 1],
                smoothed[2, 2],
            )
        start -= every


def _compiled():
    """The loops compiled by numba, or None (not installed, or IMUSCOPE_NO_NUMBA set)."""
    if os.environ.get("IMUSCOPE_NO_NUMBA"):
        return None
    try:
        import numba
    except ImportError:
        return None
    import types
    import warnings

    # slices of the covariance are not contiguous: numba says so at every compile, to no purpose here
    warnings.filterwarnings("ignore", category=numba.NumbaPerformanceWarning)
    jit = numba.njit(cache=True, nogil=True)
    # a namespace of their own for the compiled copies: the Python functions stay as they are
    space = dict(globals())
    for name in (
        "_skew",
        "_exp",
        "_log",
        "_transition_times",
        "_step_q",
        "_predict_cov",
        "_observed",
        "_update",
        "_gravity_rows",
        "_general_update",
        "forward_loop",
        "smooth_loop",
    ):
        func = globals()[name]
        space[name] = jit(types.FunctionType(func.__code__, space, name, func.__defaults__))
    return {"forward": space["forward_loop"], "smooth": space["smooth_loop"]}


_KERNELS: dict | None = None
_TRIED = False


def kernels() -> dict:
    """{"forward", "smooth"}: the compiled loops when numba is there, else the Python ones."""
    global _KERNELS, _TRIED
    if not _TRIED:
        _TRIED = True
        _KERNELS = _compiled()
    return _KERNELS or {"forward": forward_loop, "smooth": smooth_loop}


def compiled() -> bool:
    """True when the loops run compiled (numba)."""
    kernels()
    return _KERNELS is not None


def warm_up() -> bool:
    """Compile the loops now (numba caches them in ``core/ins/__pycache__``), so that the first
    log processed does not wait the minute or more numba takes; ``make`` runs it at install.
    True when compiled loops are ready."""
    from imuscope.core.ins.filter import FilterNoise, forward, smooth

    if not compiled():
        return False
    n = 8
    acc = np.tile([0.0, 0.0, 9.80665], (n, 1))
    noise = FilterNoise(0.1, 0.01, 1e-4, 1e-6, 0.01, 0.01, 0.1, (0.01,) * N, level_sd=0.3)
    still = np.arange(n) < 4
    run = forward(
        acc,
        np.zeros((n, 3)),
        np.r_[0.0, np.full(n - 1, 0.005)],
        still,
        still,
        noise,
        np.eye(3),
        mag=np.tile([0.0, 0.2, -0.4], (n, 1)),
        heading_ok=still,
        level_ok=~still,
        checkpoint_samples=4,
    )
    smooth(run, acc, np.zeros((n, 3)), np.r_[0.0, np.full(n - 1, 0.005)], noise)
    return True

"""Small recordings in other tools' formats, written as those tools write them (header text,
column order, units, time stamps), from one known motion — for tests/test_logs_formats*.py.

The motion: 2 s at rest, then a smooth turn about a changing axis, no translation. Truth at any
instant: the attitude (sensor→ENU), the rate (rad/s, sensor frame), the specific force
R⁻¹·(0, 0, g) and the field R⁻¹·(0, 22, −40) µT. Each writer samples each sensor at its own rate
and instants, as the real exports do (a phone's accelerometer and gyroscope are not simultaneous).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

G = 9.80665
FIELD_ENU_UT = np.array([0.0, 22.0, -40.0])
DURATION_S = 12.0
EPOCH_NS = 1_700_000_000_123_456_789


def rate_radps(t):
    t = np.atleast_1d(np.asarray(t, float))
    on = np.clip((t - 2.0) / 1.0, 0.0, 1.0)  # ramps up after the rest
    return on[:, None] * np.column_stack(
        [0.9 * np.sin(0.7 * t), 0.6 * np.cos(0.4 * t), 0.8 * np.sin(0.25 * t + 1)]
    )


class Motion:
    """Truth on a fine grid (1 kHz), interpolated at any instant."""

    def __init__(self, duration_s: float = DURATION_S):
        fine = np.arange(0.0, duration_s + 0.5, 1e-3)
        w = rate_radps(fine)
        steps = Rotation.from_rotvec(w[:-1] * 1e-3)
        start = Rotation.from_euler("xyz", [10, -5, 30], degrees=True)
        rotations = [start]
        for step in steps:  # body rates: R ← R·exp(ω dt)
            rotations.append(rotations[-1] * step)
        self.slerp = Slerp(fine, Rotation.concatenate(rotations))
        self.duration_s = duration_s

    def attitude(self, t) -> Rotation:
        return self.slerp(np.clip(t, 0, self.duration_s + 0.4))

    def gyro_radps(self, t):
        return rate_radps(t)

    def acc_mps2(self, t):
        return self.attitude(t).inv().apply([0.0, 0.0, G])

    def mag_ut(self, t):
        return self.attitude(t).inv().apply(FIELD_ENU_UT)

    def quat_wxyz(self, t):
        q = self.attitude(t).as_quat()  # x, y, z, w
        return np.column_stack([q[:, 3], q[:, :3]])


def instants(
    rate_hz: float,
    offset_s: float = 0.0,
    jitter_s: float = 0.0,
    seed: int = 0,
    duration_s: float = DURATION_S,
):
    t = np.arange(offset_s, duration_s, 1.0 / rate_hz)
    if jitter_s:
        t = t + np.random.default_rng(seed).uniform(-jitter_s, jitter_s, len(t))
    return np.sort(t)


def _rows_text(header: str, rows, sep: str = ",", fmt: str = "{:.9g}") -> str:
    lines = [header]
    for row in rows:
        lines.append(sep.join(cell if isinstance(cell, str) else fmt.format(cell) for cell in row))
    return "\n".join(lines) + "\n"


def write_files(target: Path, files: dict, as_zip: bool = False, top: str | None = None) -> Path:
    """``files`` (relative name → text) into the folder ``target``, or into the zip ``target``."""
    if as_zip:
        with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as archive:
            for name, text in files.items():
                archive.writestr((top + "/" if top else "") + name, text)
        return target
    for name, text in files.items():
        path = target / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return target


# --- EuRoC / TUM-VI (ASL) ----------------------------------------------------------------------
def asl_files(motion: Motion, with_truth: bool = True) -> dict:
    t = instants(200.0)
    ns = EPOCH_NS + np.round(t * 1e9).astype(np.int64)
    w, a = motion.gyro_radps(t), motion.acc_mps2(t)
    imu = [
        "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
        "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]"
    ]
    imu += [
        f"{n},{r[0]:.15g},{r[1]:.15g},{r[2]:.15g},{s[0]:.15g},{s[1]:.15g},{s[2]:.15g}"
        for n, r, s in zip(ns, w, a)
    ]
    files = {
        "mav0/imu0/data.csv": "\n".join(imu) + "\n",
        "mav0/imu0/sensor.yaml": "sensor_type: imu\nrate_hz: 200\n",
    }
    if with_truth:
        tg = instants(200.0, offset_s=0.0021)
        q = motion.quat_wxyz(tg)
        gt = [
            "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
            "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
            "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]"
        ]
        gns = EPOCH_NS + np.round(tg * 1e9).astype(np.int64)
        gt += [
            f"{n},4.688319,-1.786938,0.783338,{r[0]:.12g},{r[1]:.12g},{r[2]:.12g},{r[3]:.12g},"
            f"0,0,0,-0.002153,0.020744,0.075806,-0.013337,0.103464,0.093086"
            for n, r in zip(gns, q)
        ]
        files["mav0/state_groundtruth_estimate0/data.csv"] = "\n".join(gt) + "\n"
    return files


# --- Sensor Logger ------------------------------------------------------------------------------
def sensor_logger_files(motion: Motion, platform: str = "android", total: bool = True) -> dict:
    """An export as Sensor Logger writes it: ``time`` ns since the epoch, ``seconds_elapsed``, axes
    written z, y, x; Android's applied-force convention (iOS: every acceleration negated)."""
    sign = -1.0 if platform == "ios" else 1.0

    def table(t, values, names=("z", "y", "x")):
        order = {"x": 0, "y": 1, "z": 2}
        rows = [
            [
                f"{EPOCH_NS + int(round(s * 1e9))}",
                f"{s:.9f}",
                *[f"{v[order[n]]:.9g}" for n in names],
            ]
            for s, v in zip(t, values)
        ]
        return _rows_text("time,seconds_elapsed," + ",".join(names), rows)

    tg, ta, tm, to = (
        instants(100.0, 0.0, 0.0004, 1),
        instants(100.0, 0.0037, 0.0004, 2),
        instants(50.0, 0.011),
        instants(60.0, 0.005),
    )
    gravity = motion.attitude(ta).inv().apply([0.0, 0.0, G])
    files = {
        "Gyroscope.csv": table(tg, motion.gyro_radps(tg)),
        "Accelerometer.csv": table(
            ta, sign * (motion.acc_mps2(ta) - gravity)
        ),  # user acceleration: ≈ 0
        "Gravity.csv": table(ta, sign * gravity),
        "Magnetometer.csv": table(tm, motion.mag_ut(tm)),
        "Metadata.csv": (
            "version,device name,recording epoch time,recording time,recording timezone,platform,"
            f"appVersion,device id,sensors,sampleRateMs,standardisation\n"
            f"3,Pixel 7,{EPOCH_NS // 1_000_000},2023-11-14_22-13-20,UTC,{platform},1.31.2,abc,"
            f"Accelerometer|Gravity|Gyroscope|Magnetometer|Orientation,10,false\n"
        ),
    }
    if total and platform == "android":
        files["TotalAcceleration.csv"] = table(ta, motion.acc_mps2(ta))
    q = motion.quat_wxyz(to)
    rows = [
        [
            f"{EPOCH_NS + int(round(s * 1e9))}",
            f"{s:.9f}",
            f"{r[3]:.9g}",
            f"{r[2]:.9g}",
            f"{r[1]:.9g}",
            f"{r[0]:.9g}",
            "0",
            "0",
            "0",
        ]
        for s, r in zip(to, q)
    ]
    files["Orientation.csv"] = _rows_text("time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw", rows)
    return files


# --- phyphox --------------------------------------------------------------------------------------
def phyphox_files(motion: Motion, linear: bool = False, semicolon: bool = False) -> dict:
    """A phyphox CSV export zip's content: one quoted table per sensor, ``meta/``."""
    sep = ";" if semicolon else ","

    def table(names, t, values):
        header = sep.join(f'"{n}"' for n in ["Time (s)", *names])
        lines = [header]
        for s, v in zip(t, values):
            cells = [f"{s:.9E}", *(f"{x:.9E}" for x in v), f"{np.linalg.norm(v):.9E}"]
            if semicolon:
                cells = [c.replace(".", ",") for c in cells]
            lines.append(sep.join(cells))
        return "\n".join(lines) + "\n"

    tg, ta, tm = instants(200.0, 0.0012), instants(200.0, 0.0031), instants(50.0, 0.007)
    word = "Linear Acceleration" if linear else "Acceleration"
    acc = motion.acc_mps2(ta) - (motion.attitude(ta).inv().apply([0, 0, G]) if linear else 0.0)
    return {
        "Accelerometer.csv": table(
            [
                f"{word} x (m/s^2)",
                f"{word} y (m/s^2)",
                f"{word} z (m/s^2)",
                "Absolute acceleration (m/s^2)",
            ],
            ta,
            acc,
        ),
        "Gyroscope.csv": table(
            [
                "Gyroscope x (rad/s)",
                "Gyroscope y (rad/s)",
                "Gyroscope z (rad/s)",
                "Absolute (rad/s)",
            ],
            tg,
            motion.gyro_radps(tg),
        ),
        "Magnetometer.csv": table(
            [
                "Magnetic field x (µT)",
                "Magnetic field y (µT)",
                "Magnetic field z (µT)",
                "Absolute field (µT)",
            ],
            tm,
            motion.mag_ut(tm),
        ),
        "meta/device.csv": '"property","value"\n"deviceModel","Pixel 7"\n',
        "meta/time.csv": '"event","experiment time","system time","system time text"\n"START",0.000000000E0,1.7E9,"2023-11-14"\n',
    }


# --- x-IMU3 GUI, NGIMU ------------------------------------------------------------------------------
def ximu3_files(motion: Motion) -> dict:
    ti, tm, tq = instants(400.0, 0.0), instants(100.0, 0.0013), instants(400.0, 0.0007)
    us = lambda t: [f"{int(round(s * 1e6)) + 123456789}" for s in t]
    inertial = [
        [u, *np.degrees(w), *(a / G)]
        for u, w, a in zip(us(ti), motion.gyro_radps(ti), motion.acc_mps2(ti))
    ]
    device = "x-IMU3 (65577B49)/"
    return {
        device + "Inertial.csv": _rows_text(
            "Timestamp (us),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),"
            "Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)",
            inertial,
            fmt="{:.6f}",
        ),
        device + "Magnetometer.csv": _rows_text(
            "Timestamp (us),Magnetometer X (a.u.),Magnetometer Y (a.u.),Magnetometer Z (a.u.)",
            [[u, *m] for u, m in zip(us(tm), motion.mag_ut(tm))],
            fmt="{:.6f}",
        ),
        device + "Quaternion.csv": _rows_text(
            "Timestamp (us),Quaternion W,Quaternion X,Quaternion Y,Quaternion Z",
            [[u, *q] for u, q in zip(us(tq), motion.quat_wxyz(tq))],
            fmt="{:.6f}",
        ),
        device + "HighGAccelerometer.csv": _rows_text(
            "Timestamp (us),Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)",
            [[u, *(a / G)] for u, a in zip(us(tq), motion.acc_mps2(tq))],
            fmt="{:.6f}",
        ),
        device + "Temperature.csv": "Timestamp (us),Temperature (degC)\n123456789,24.5\n",
    }


def ngimu_files(motion: Motion) -> dict:
    t, tq = instants(100.0), instants(50.0, 0.004)
    rows = [
        [s, *np.degrees(w), *(a / G), *m, 1013.25]
        for s, w, a, m in zip(t, motion.gyro_radps(t), motion.acc_mps2(t), motion.mag_ut(t))
    ]
    return {
        "sensors.csv": _rows_text(
            "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),"
            "Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),"
            "Magnetometer Y (uT),Magnetometer Z (uT),Barometer (hPa)",
            rows,
            fmt="{:.6f}",
        ),
        "quaternion.csv": _rows_text(
            "Time (s),W,X,Y,Z", [[s, *q] for s, q in zip(tq, motion.quat_wxyz(tq))], fmt="{:.6f}"
        ),
    }


# --- Xsens MT Manager, RepoIMU -----------------------------------------------------------------------
def xsens_text(motion: Motion, rate_hz: float = 100.0) -> str:
    t = instants(rate_hz)
    lines = [
        "// Start Time: Unknown",
        f"// Update Rate: {rate_hz:.1f}Hz",
        "// Filter Profile: human (46.1)",
        "// Option Flags: AHS Disabled, ICC Disabled",
        "// Firmware Version: 4.0.2",
        "PacketCounter\tSampleTimeFine\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\tMag_X\tMag_Y\tMag_Z\t"
        "Quat_q0\tQuat_q1\tQuat_q2\tQuat_q3",
    ]
    fine0 = 4_294_000_000  # the 10 kHz counter wraps during the recording
    for i, (s, a, w, m, q) in enumerate(
        zip(
            t,
            motion.acc_mps2(t),
            motion.gyro_radps(t),
            motion.mag_ut(t) / 50.0,
            motion.quat_wxyz(t),
        )
    ):
        fine = (fine0 + int(round(s * 1e4))) % (1 << 32)
        cells = [f"{(65500 + i) % 65536:05d}", f"{fine}", *(f"{x:.6f}" for x in (*a, *w, *m, *q))]
        lines.append("\t".join(cells))
    return "\n".join(lines) + "\n"


def repoimu_text(
    motion: Motion, hidden=(300, 340), world: Rotation | None = None, body: Rotation | None = None
) -> str:
    """A RepoIMU trial; ``world`` (capture world → ENU) and ``body`` (sensor → marker) put its
    Vicon quaternion in the capture's frames: q = world⁻¹ · q_sensor→ENU · body⁻¹."""
    t = instants(100.0, 0.01)
    quats = motion.quat_wxyz(t)
    if world is not None or body is not None:
        rotation = (
            (world or Rotation.identity()).inv()
            * motion.attitude(t)
            * (body or Rotation.identity()).inv()
        )
        xyzw = rotation.as_quat()
        quats = np.column_stack([xyzw[:, 3], xyzw[:, :3]])
    lines = [
        "Time (s);Vicon Orientation;;;;IMU Acceleration;;;IMU Gyroscope;;;IMU Magnetometer;;;",
        ";W;X;Y;Z;X;Y;Z;X;Y;Z;X;Y;Z;",
    ]
    for i, (s, q, a, w, m) in enumerate(
        zip(t, quats, motion.acc_mps2(t), motion.gyro_radps(t), motion.mag_ut(t) / 50.0)
    ):
        q = (0, 0, 0, 0) if hidden[0] <= i < hidden[1] else q
        lines.append(";".join(f"{x:.6g}" for x in (s, *q, *a, *w, *m)))
    return "\n".join(lines) + "\n"


# --- ROS bags --------------------------------------------------------------------------------------
def write_rosbag(path: Path, motion: Motion, version: int = 2, storage: str = "sqlite3") -> Path:
    """A bag with /imu/data (sensor_msgs/Imu, 200 Hz) and /imu/mag (sensor_msgs/MagneticField, 50 Hz)."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if version == 1 else Stores.ROS2_HUMBLE)
    Imu, Mag = store.types["sensor_msgs/msg/Imu"], store.types["sensor_msgs/msg/MagneticField"]
    Header, Time = store.types["std_msgs/msg/Header"], store.types["builtin_interfaces/msg/Time"]
    Vector3, Quaternion = (
        store.types["geometry_msgs/msg/Vector3"],
        store.types["geometry_msgs/msg/Quaternion"],
    )
    t_imu, t_mag = instants(200.0), instants(50.0, 0.0031)
    base_s = 1_700_000_000

    def header(s, frame):
        ns = int(round(s * 1e9))
        kwargs = {
            "stamp": Time(sec=base_s + ns // 1_000_000_000, nanosec=ns % 1_000_000_000),
            "frame_id": frame,
        }
        return Header(seq=0, **kwargs) if version == 1 else Header(**kwargs)

    messages = []
    for s, w, a, q in zip(
        t_imu, motion.gyro_radps(t_imu), motion.acc_mps2(t_imu), motion.quat_wxyz(t_imu)
    ):
        messages.append(
            (
                s,
                "/imu/data",
                Imu.__msgtype__,
                Imu(
                    header=header(s, "imu"),
                    orientation=Quaternion(x=q[1], y=q[2], z=q[3], w=q[0]),
                    orientation_covariance=np.zeros(9),
                    angular_velocity=Vector3(x=w[0], y=w[1], z=w[2]),
                    angular_velocity_covariance=np.zeros(9),
                    linear_acceleration=Vector3(x=a[0], y=a[1], z=a[2]),
                    linear_acceleration_covariance=np.zeros(9),
                ),
            )
        )
    for s, m in zip(t_mag, motion.mag_ut(t_mag) * 1e-6):
        messages.append(
            (
                s,
                "/imu/mag",
                Mag.__msgtype__,
                Mag(
                    header=header(s, "imu"),
                    magnetic_field=Vector3(x=m[0], y=m[1], z=m[2]),
                    magnetic_field_covariance=np.zeros(9),
                ),
            )
        )
    messages.sort(key=lambda m: m[0])
    if version == 1:
        from rosbags.rosbag1 import Writer

        with Writer(path) as writer:
            connections = {
                topic: writer.add_connection(topic, kind, typestore=store)
                for topic, kind in (("/imu/data", Imu.__msgtype__), ("/imu/mag", Mag.__msgtype__))
            }
            for s, topic, kind, message in messages:
                writer.write(
                    connections[topic], int((base_s + s) * 1e9), store.serialize_ros1(message, kind)
                )
        return path
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        connections = {
            topic: writer.add_connection(topic, kind, typestore=store)
            for topic, kind in (("/imu/data", Imu.__msgtype__), ("/imu/mag", Mag.__msgtype__))
        }
        for s, topic, kind, message in messages:
            writer.write(
                connections[topic], int((base_s + s) * 1e9), store.serialize_cdr(message, kind)
            )
    return path


def odd_csv(path: Path, motion: Motion) -> Path:
    """A logger's own CSV: ms time, axes swapped (x↔y, one sign turned), g, deg/s, nT, reference in mm."""
    t = instants(100.0)
    w, a, m, q = (
        np.degrees(motion.gyro_radps(t)),
        motion.acc_mps2(t) / G,
        motion.mag_ut(t) * 1e3,
        motion.quat_wxyz(t),
    )
    lines = [
        "% my logger v2",
        "% firmware 1.0",
        "stamp;GX;GY;GZ;AX;AY;AZ;MX;MY;MZ;qw;qx;qy;qz;px;py;pz",
        "ms;dps;dps;dps;g;g;g;nT;nT;nT;;;;;mm;mm;mm",
    ]
    for s, wi, ai, mi, qi in zip(t, w, a, m, q):
        row = [
            s * 1e3,
            -wi[1],
            wi[0],
            wi[2],
            -ai[1],
            ai[0],
            ai[2],
            -mi[1],
            mi[0],
            mi[2],
            *qi,
            1000.0,
            2000.0,
            0.0,
        ]
        lines.append(";".join(f"{v:.9g}" for v in row))
    path.write_text("\n".join(lines) + "\n")
    return path

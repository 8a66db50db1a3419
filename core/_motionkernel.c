/* The streaming pipeline's motion step in one pass, in compiled code that releases the GIL.
 *
 *     causal_motion(quat, lin, acc_g, gyro_dps, dt_s, zupt, limits, carry, lin_out, stationary_out,
 *                   velocity_out, position_out)
 *
 * What core.pipeline.LivePipeline computes for a block of released rows with numpy (the
 * reference, and the path where this is not built): the gravity-free acceleration in ENU, the
 * stationary detector, the velocity by the trapezoid rule reset at rest, and the position by the
 * trapezoid rule. The same float operations in the same order, so the results are the numpy
 * path's bit for bit (tests compare them): rotate4's expression, cumsum's left-to-right sums,
 * and the velocity as the running sum less the sum at the last reset.
 *
 * Why it is here: those few numpy passes cost ~75 ns a sample, a fifth to a quarter of a fast
 * engine's own time; one pass here costs ~10.
 *
 * Arguments (all float64 unless said; C-contiguous):
 *   quat (n, 4) w-first sensor->ENU, or None when lin is given; lin (n, 3) m/s^2 or None;
 *   acc_g, gyro_dps (n, 3); dt_s (n,); zupt: int; limits (5,): gravity m/s^2, low and high bounds
 *   of |a|^2 in g^2, gyro threshold^2 in (deg/s)^2, window samples;
 *   carry (15,), read and updated: quiet run, velocity (3), has previous acceleration, previous
 *   acceleration (3), position (3), has previous velocity, previous velocity (3);
 *   outputs: lin_out (n, 3), stationary_out (n,) bool, velocity_out (n, 3), position_out (n, 3).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <string.h>

enum { RUN, VEL, HAS_ACC = 4, ACC, POS = 8, HAS_VEL = 11, LAST_VEL };

typedef struct {
    Py_buffer view;
    int held;
} Arg;

static int take(PyObject *object, Arg *arg, Py_ssize_t count, const char *format, int writable, const char *name)
{
    arg->held = 0;
    if (object == Py_None)
        return 0;
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(object, &arg->view, flags) < 0)
        return -1;
    arg->held = 1;
    const char *f = arg->view.format ? arg->view.format : "B";
    if (f[0] == '<' || f[0] == '=' || f[0] == '@')
        f++;
    if (strcmp(f, format) != 0 || arg->view.len != count * arg->view.itemsize) {
        PyErr_Format(PyExc_ValueError, "%s: %zd values of format %s needed", name, count, format);
        return -1;
    }
    return 0;
}

static void motion(Py_ssize_t n, const double *quat, const double *lin_in, const double *acc, const double *gyro,
                   const double *dt, int zupt, const double *limits, double *carry, double *lin, char *stationary,
                   double *vel, double *pos)
{
    const double gravity = limits[0], low2 = limits[1], high2 = limits[2], gyro2_max = limits[3];
    const double window = limits[4];
    double run = carry[RUN];
    double total[3] = {0.0, 0.0, 0.0};              /* the velocity's running sum in this block */
    double base[3] = {-carry[VEL], -carry[VEL + 1], -carry[VEL + 2]};  /* the sum at the last reset */
    int has_acc = carry[HAS_ACC] != 0.0, has_vel = carry[HAS_VEL] != 0.0;
    double prev_acc[3] = {carry[ACC], carry[ACC + 1], carry[ACC + 2]};
    double prev_vel[3] = {carry[LAST_VEL], carry[LAST_VEL + 1], carry[LAST_VEL + 2]};
    double p[3] = {carry[POS], carry[POS + 1], carry[POS + 2]};
    for (Py_ssize_t i = 0; i < n; i++) {
        double *a = lin + 3 * i;
        if (lin_in) {
            a[0] = lin_in[3 * i];
            a[1] = lin_in[3 * i + 1];
            a[2] = lin_in[3 * i + 2];
        } else {  /* rotate4: v + w*t + u x t, t = 2 u x v; then times g, less g upwards */
            const double w = quat[4 * i], x = quat[4 * i + 1], y = quat[4 * i + 2], z = quat[4 * i + 3];
            const double vx = acc[3 * i], vy = acc[3 * i + 1], vz = acc[3 * i + 2];
            double tx = y * vz - z * vy, ty = z * vx - x * vz, tz = x * vy - y * vx;
            tx += tx;
            ty += ty;
            tz += tz;
            double ox = w * tx, oy = w * ty, oz = w * tz;
            ox += vx; ox += y * tz; ox -= z * ty;
            oy += vy; oy += z * tx; oy -= x * tz;
            oz += vz; oz += x * ty; oz -= y * tx;
            a[0] = ox * gravity;
            a[1] = oy * gravity;
            a[2] = oz * gravity - gravity;
        }
        int still = 0;
        if (zupt) {  /* quiet_samples and _run_lengths */
            const double *g = gyro + 3 * i, *s = acc + 3 * i;
            double gyro2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
            double acc2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
            int quiet = gyro2 < gyro2_max && acc2 > low2 && acc2 < high2;
            run = quiet ? run + 1.0 : 0.0;
            still = run >= window;
        }
        stationary[i] = (char)still;
        /* CausalZupt.velocity_from: a stationary sample adds nothing and is a reset */
        const double factor = 0.5 * (dt[i] * (double)!still);
        for (int k = 0; k < 3; k++) {
            double increment = has_acc ? (a[k] + prev_acc[k]) * factor : 0.0 * factor;
            total[k] = i ? total[k] + increment : increment;
            if (still)
                base[k] = total[k];
            vel[3 * i + k] = total[k] - base[k];
            prev_acc[k] = a[k];
        }
        has_acc = 1;
        /* TrapezoidIntegrator.integrate of the velocity, with the real interval */
        const double half_dt = 0.5 * dt[i];
        for (int k = 0; k < 3; k++) {
            double v = vel[3 * i + k];
            double increment = has_vel ? (v + prev_vel[k]) * half_dt : 0.0 * half_dt;
            p[k] = p[k] + increment;
            pos[3 * i + k] = p[k];
            prev_vel[k] = v;
        }
        has_vel = 1;
    }
    carry[RUN] = run;
    if (n) {
        for (int k = 0; k < 3; k++) {
            carry[VEL + k] = vel[3 * (n - 1) + k];
            carry[ACC + k] = prev_acc[k];
            carry[POS + k] = p[k];
            carry[LAST_VEL + k] = prev_vel[k];
        }
        carry[HAS_ACC] = 1.0;
        carry[HAS_VEL] = 1.0;
    }
}

static PyObject *causal_motion(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *objects[12];
    int zupt;
    if (!PyArg_ParseTuple(args, "OOOOOpOOOOOO", &objects[0], &objects[1], &objects[2], &objects[3], &objects[4], &zupt,
                          &objects[5], &objects[6], &objects[7], &objects[8], &objects[9], &objects[10]))
        return NULL;
    enum { QUAT, LIN, ACC_G, GYRO, DT, LIMITS, CARRY, LIN_OUT, STILL_OUT, VEL_OUT, POS_OUT, COUNT };
    static const char *names[COUNT] = {"quat", "lin", "acc_g", "gyro_dps", "dt_s", "limits", "carry",
                                       "lin_out", "stationary_out", "velocity_out", "position_out"};
    Arg arg[COUNT];
    memset(arg, 0, sizeof arg);
    PyObject *result = NULL;
    if (objects[LIN] == Py_None && objects[QUAT] == Py_None) {
        PyErr_SetString(PyExc_ValueError, "quat or lin is needed");
        return NULL;
    }
    /* the rows: dt_s's length, which every call has */
    Py_buffer probe;
    if (PyObject_GetBuffer(objects[DT], &probe, PyBUF_C_CONTIGUOUS) < 0)
        return NULL;
    Py_ssize_t n = probe.len / 8;
    PyBuffer_Release(&probe);
    const Py_ssize_t counts[COUNT] = {4 * n, 3 * n, 3 * n, 3 * n, n, 5, 15, 3 * n, n, 3 * n, 3 * n};
    const char *formats[COUNT] = {"d", "d", "d", "d", "d", "d", "d", "d", "?", "d", "d"};
    const int writable[COUNT] = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1};
    for (int j = 0; j < COUNT; j++)
        if (take(objects[j], &arg[j], counts[j], formats[j], writable[j], names[j]) < 0)
            goto done;
    for (int j = ACC_G; j < COUNT; j++)
        if (!arg[j].held) {
            PyErr_Format(PyExc_ValueError, "%s is needed", names[j]);
            goto done;
        }
    Py_BEGIN_ALLOW_THREADS
    motion(n, arg[QUAT].held ? arg[QUAT].view.buf : NULL, arg[LIN].held ? arg[LIN].view.buf : NULL,
           arg[ACC_G].view.buf, arg[GYRO].view.buf, arg[DT].view.buf, zupt, arg[LIMITS].view.buf,
           arg[CARRY].view.buf, arg[LIN_OUT].view.buf, arg[STILL_OUT].view.buf, arg[VEL_OUT].view.buf,
           arg[POS_OUT].view.buf);
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    for (int j = 0; j < COUNT; j++)
        if (arg[j].held)
            PyBuffer_Release(&arg[j].view);
    return result;
}

static PyMethodDef METHODS[] = {
    {"causal_motion", causal_motion, METH_VARARGS,
     "causal_motion(quat, lin, acc_g, gyro_dps, dt_s, zupt, limits, carry, lin_out, stationary_out,\n"
     "velocity_out, position_out): the streaming pipeline's motion step (see the C file's header)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef MODULE = {PyModuleDef_HEAD_INIT, "_motionkernel",
                                    "The streaming pipeline's motion step in one pass (see core.motion_kernel).",
                                    -1, METHODS, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__motionkernel(void) { return PyModule_Create(&MODULE); }

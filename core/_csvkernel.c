/* CSV rows of float64 and bool columns, in compiled code that releases the GIL.
 *
 *     format_rows(columns, decimals, negative_zero) -> bytes
 *     write_rows(fd, columns, decimals, negative_zero, threads) -> bytes written
 *
 * The same text as core.csvformat's numpy path (that module documents the format): a float
 * is rounded to its column's decimals exactly as Python's f"{v:.{d}f}" rounds it, NaN and
 * +-inf are an empty cell, a value rounding to zero has no sign unless negative_zero, a
 * bool is 0/1 (followed by a point and zeros when its decimals > 0). Every row ends in \n.
 *
 * Why it is exact: |v|*10^d is one correctly rounded multiplication, so when it lies within
 * a few ulps of a rounding tie (rare) the cell is rounded by the C library's printf, which
 * (glibc) rounds the exact binary value, ties to even, as Python does. So is every value whose
 * scaled magnitude reaches 2^52, where the product has no fractional bits left.
 *
 * Why it is here: the results file of an hour at 250 Hz is ~900k rows and ~180 MB; numpy's
 * vectorised formatting takes ~0.6 s of the interpreter's single lock for it, which no second
 * core can take over. This formats it without the lock, so a writer thread can format one
 * chunk while the pipeline computes the next.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <errno.h>
#include <unistd.h>
#include <pthread.h>

#define MAX_DECIMALS 18
#define MAX_COLUMNS 256
/* the longest cell printf can give: sign, 309 integer digits, point, 18 decimals, delimiter */
#define MAX_CELL 336

static const char DIGIT_PAIRS[201] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

static const double POW10[MAX_DECIMALS + 1] = {
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9,
    1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18};
static const uint64_t UPOW10[MAX_DECIMALS + 1] = {
    1ULL, 10ULL, 100ULL, 1000ULL, 10000ULL, 100000ULL, 1000000ULL, 10000000ULL,
    100000000ULL, 1000000000ULL, 10000000000ULL, 100000000000ULL, 1000000000000ULL,
    10000000000000ULL, 100000000000000ULL, 1000000000000000ULL, 10000000000000000ULL,
    100000000000000000ULL, 1000000000000000000ULL};

#define UPOW10_0 1ULL
#define UPOW10_1 10ULL
#define UPOW10_2 100ULL
#define UPOW10_3 1000ULL
#define UPOW10_4 10000ULL
#define UPOW10_5 100000ULL
#define UPOW10_6 1000000ULL
#define UPOW10_7 10000000ULL
#define UPOW10_8 100000000ULL
#define UPOW10_9 1000000000ULL
#define UPOW10_10 10000000000ULL
#define UPOW10_11 100000000000ULL
#define UPOW10_12 1000000000000ULL
#define UPOW10_13 10000000000000ULL
#define UPOW10_14 100000000000000ULL
#define UPOW10_15 1000000000000000ULL
#define UPOW10_16 10000000000000000ULL
#define UPOW10_17 100000000000000000ULL
#define UPOW10_18 1000000000000000000ULL

#define EXACT_LIMIT 4503599627370496.0 /* 2^52 */
#define TIE_MARGIN 4.440892098500626e-16 /* 2^-51, relative */

typedef struct {
    const char *data;  /* float64 or bool (one byte) values, stride bytes apart */
    Py_ssize_t stride;
    int is_bool;
    int decimals;
} Column;

/* the `width` lowest decimal digits of value, zero-padded, written ending at end */
static inline void put_padded(char *end, uint64_t value, int width)
{
    while (width >= 2) {
        unsigned pair = (unsigned)(value % 100);
        value /= 100;
        end -= 2;
        memcpy(end, DIGIT_PAIRS + 2 * pair, 2);
        width -= 2;
    }
    if (width)
        *--end = (char)('0' + value % 10);
}

/* value without leading zeros ("0" for 0); returns the position after the last digit */
static inline char *put_integer(char *out, uint64_t value)
{
    if (value < 10) {  /* most of a results file: attitude, acceleration, slow speeds */
        *out = (char)('0' + value);
        return out + 1;
    }
    int digits = 2;
    for (uint64_t limit = 100; digits < 20 && value >= limit; limit *= 10)
        digits++;
    put_padded(out + digits, value, digits);
    return out + digits;
}

/* scaled / 10^decimals and its remainder; a constant divisor for each case, because a 64-bit
   division by a variable costs ~40 cycles, twice a cell (measured: half the time of it all) */
static inline uint64_t split_scaled(uint64_t scaled, int decimals, uint64_t *fraction)
{
    uint64_t integer;
    switch (decimals) {
#define SPLIT(d) case d: integer = scaled / UPOW10_##d; *fraction = scaled - integer * UPOW10_##d; break;
        SPLIT(0) SPLIT(1) SPLIT(2) SPLIT(3) SPLIT(4) SPLIT(5) SPLIT(6) SPLIT(7) SPLIT(8) SPLIT(9)
        SPLIT(10) SPLIT(11) SPLIT(12) SPLIT(13) SPLIT(14) SPLIT(15) SPLIT(16) SPLIT(17) SPLIT(18)
#undef SPLIT
    default: integer = 0; *fraction = scaled;  /* decimals are checked to be 0-18 */
    }
    return integer;
}

static inline char *put_fixed(char *out, int negative, uint64_t scaled, int decimals)
{
    uint64_t fraction;
    if (negative)
        *out++ = '-';
    out = put_integer(out, split_scaled(scaled, decimals, &fraction));
    if (decimals) {
        *out++ = '.';
        put_padded(out + decimals, fraction, decimals);
        out += decimals;
    }
    return out;
}

/* printf's correctly rounded text, with the sign dropped from a zero unless negative_zero */
static char *put_printf(char *out, double value, int decimals, int negative_zero)
{
    int n = snprintf(out, MAX_CELL, "%.*f", decimals, value);
    if (n < 0)
        return out;
    if (!negative_zero && out[0] == '-') {
        int zero = 1;
        for (int i = 1; i < n; i++)
            if (out[i] != '0' && out[i] != '.') {
                zero = 0;
                break;
            }
        if (zero) {
            memmove(out, out + 1, (size_t)n - 1);
            n -= 1;
        }
    }
    return out + n;
}

static char *put_float(char *out, double value, int decimals, int negative_zero)
{
    if (!isfinite(value))
        return out;  /* no value: an empty cell */
    double magnitude = fabs(value) * POW10[decimals];
    if (magnitude >= EXACT_LIMIT)
        return put_printf(out, value, decimals, negative_zero);
    /* ties to even, as numpy's rint: below 2^52, adding 2^52 leaves no fractional bits, so the
       FPU's own rounding (to nearest, ties to even) does it without a call into libm */
    double rounded = (magnitude + EXACT_LIMIT) - EXACT_LIMIT;
    if (fabs(magnitude - rounded) >= 0.5 - magnitude * TIE_MARGIN)
        return put_printf(out, value, decimals, negative_zero);
    uint64_t scaled = (uint64_t)rounded;
    int negative = negative_zero ? (signbit(value) != 0) : (value < 0 && scaled != 0);
    return put_fixed(out, negative, scaled, decimals);
}

/* rows [start, stop) into a growing buffer (room checked once a row for its worst case);
   returns the bytes written, or -1 when memory ran out. Runs without the GIL. */
static Py_ssize_t format_block(const Column *columns, int count, Py_ssize_t start, Py_ssize_t stop,
                               int negative_zero, char **buffer, size_t *capacity)
{
    const size_t worst_row = (size_t)count * MAX_CELL;
    char *p = *buffer, *end = *buffer + *capacity;
    for (Py_ssize_t i = start; i < stop; i++) {
        if ((size_t)(end - p) < worst_row) {
            size_t used = (size_t)(p - *buffer), grown = 2 * *capacity + worst_row;
            char *bigger = PyMem_RawRealloc(*buffer, grown);
            if (!bigger)
                return -1;
            *buffer = bigger;
            *capacity = grown;
            p = bigger + used;
            end = bigger + grown;
        }
        for (int j = 0; j < count; j++) {
            const Column *c = &columns[j];
            const char *cell = c->data + i * c->stride;
            if (c->is_bool)
                p = put_fixed(p, 0, (uint64_t)(*cell != 0) * UPOW10[c->decimals], c->decimals);
            else
                p = put_float(p, *(const double *)cell, c->decimals, negative_zero);
            *p++ = j + 1 < count ? ',' : '\n';
        }
    }
    return (Py_ssize_t)(p - *buffer);
}

/* The columns and decimals arguments, checked, as Column records over buffer views (which the
   caller releases: *held of them). Returns the rows, or -1 with an exception set. */
static Py_ssize_t take_columns(PyObject *columns_arg, PyObject *decimals_arg, Py_buffer *views,
                               Column *columns, int *count, int *held)
{
    Py_ssize_t n = -1;
    PyObject *columns_seq = PySequence_Fast(columns_arg, "columns must be a sequence");
    PyObject *decimals_seq = columns_seq ? PySequence_Fast(decimals_arg, "decimals must be a sequence") : NULL;
    if (!decimals_seq)
        goto fail;
    Py_ssize_t length_of_list = PySequence_Fast_GET_SIZE(columns_seq);
    if (length_of_list < 1 || length_of_list > MAX_COLUMNS || PySequence_Fast_GET_SIZE(decimals_seq) != length_of_list) {
        PyErr_Format(PyExc_ValueError, "need 1 to %d columns and one decimals value for each", MAX_COLUMNS);
        goto fail;
    }
    *count = (int)length_of_list;
    for (int j = 0; j < *count; j++) {
        long decimals = PyLong_AsLong(PySequence_Fast_GET_ITEM(decimals_seq, j));
        if (decimals == -1 && PyErr_Occurred())
            goto fail;
        if (decimals < 0 || decimals > MAX_DECIMALS) {
            PyErr_Format(PyExc_ValueError, "column %d: decimals must be 0 to %d, not %ld", j, MAX_DECIMALS, decimals);
            goto fail;
        }
        Py_buffer *view = &views[j];
        if (PyObject_GetBuffer(PySequence_Fast_GET_ITEM(columns_seq, j), view, PyBUF_STRIDES | PyBUF_FORMAT) < 0)
            goto fail;
        (*held)++;
        const char *format = view->format ? view->format : "B";
        if (format[0] == '<' || format[0] == '=' || format[0] == '@')
            format++;
        int is_float = strcmp(format, "d") == 0 && view->itemsize == 8;
        int is_bool = strcmp(format, "?") == 0 && view->itemsize == 1;
        if ((!is_float && !is_bool) || view->ndim != 1) {
            PyErr_Format(PyExc_TypeError, "column %d: 1-D float64 or bool values needed, not format %s", j,
                         view->format ? view->format : "B");
            goto fail;
        }
        if (n >= 0 && view->shape[0] != n) {
            PyErr_Format(PyExc_ValueError, "column %d has %zd values, column 0 has %zd", j, view->shape[0], n);
            goto fail;
        }
        n = view->shape[0];
        columns[j].data = view->buf;
        columns[j].stride = view->strides[0];
        columns[j].is_bool = is_bool;
        columns[j].decimals = (int)decimals;
    }
    Py_DECREF(columns_seq);
    Py_DECREF(decimals_seq);
    return n;
fail:
    Py_XDECREF(columns_seq);
    Py_XDECREF(decimals_seq);
    return -1;
}

/* room for rows of usual cells (|v|*10^d < 2^52: at most 24 bytes); a longer printf cell grows it */
static size_t usual_size(Py_ssize_t rows, int count) { return (size_t)rows * (size_t)count * 24 + 1; }

static PyObject *format_rows(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *columns_arg, *decimals_arg, *result = NULL;
    int negative_zero = 0, count = 0, held = 0;
    if (!PyArg_ParseTuple(args, "OO|p", &columns_arg, &decimals_arg, &negative_zero))
        return NULL;
    Py_buffer views[MAX_COLUMNS];
    Column columns[MAX_COLUMNS];
    char *buffer = NULL;
    Py_ssize_t n = take_columns(columns_arg, decimals_arg, views, columns, &count, &held), written;
    if (n < 0)
        goto done;
    size_t capacity = usual_size(n, count);
    if (!(buffer = PyMem_RawMalloc(capacity))) {
        PyErr_NoMemory();
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    written = format_block(columns, count, 0, n, negative_zero, &buffer, &capacity);
    Py_END_ALLOW_THREADS
    if (written < 0)
        PyErr_NoMemory();
    else
        result = PyBytes_FromStringAndSize(buffer, written);
done:
    PyMem_RawFree(buffer);
    for (int j = 0; j < held; j++)
        PyBuffer_Release(&views[j]);
    return result;
}

#define WRITE_BLOCK_ROWS 4096 /* ~0.8 MB of text: the buffer stays in the caches, and the heap keeps it
   from call to call (one of 6 MB came from mmap each call, and its page faults and munmap held up
   the pipeline's thread: measured) */
#define MAX_THREADS 16

/* The blocks of rows shared by the threads of one write_rows call: thread t formats blocks
   t, t + threads, ... into a buffer of its own and writes each when its turn comes, so the file
   gets them in order while the others format theirs. */
typedef struct {
    const Column *columns;
    int count, threads, negative_zero;
    Py_ssize_t rows;
    int fd;
    pthread_mutex_t lock;
    pthread_cond_t turn_changed;
    Py_ssize_t next_block;  /* the block whose turn it is to be written */
    int failure;            /* errno of the first failure; every thread stops at it */
    long long written;
} Shared;

static int fd_write_all(int fd, const char *data, Py_ssize_t size)
{
    for (Py_ssize_t sent = 0; sent < size;) {
        ssize_t step = write(fd, data + sent, (size_t)(size - sent));
        if (step < 0 && errno == EINTR)
            continue;
        if (step <= 0)
            return step < 0 ? errno : EIO;
        sent += step;
    }
    return 0;
}

typedef struct {
    Shared *shared;
    int index;
} Worker;

static void *format_and_write(void *argument)
{
    Worker *worker = argument;
    Shared *sh = worker->shared;
    size_t capacity = usual_size(WRITE_BLOCK_ROWS, sh->count);
    char *buffer = PyMem_RawMalloc(capacity);
    Py_ssize_t blocks = (sh->rows + WRITE_BLOCK_ROWS - 1) / WRITE_BLOCK_ROWS;
    for (Py_ssize_t block = worker->index; block < blocks; block += sh->threads) {
        Py_ssize_t start = block * WRITE_BLOCK_ROWS;
        Py_ssize_t stop = start + WRITE_BLOCK_ROWS < sh->rows ? start + WRITE_BLOCK_ROWS : sh->rows;
        Py_ssize_t size = buffer ? format_block(sh->columns, sh->count, start, stop, sh->negative_zero, &buffer, &capacity) : -1;
        pthread_mutex_lock(&sh->lock);
        while (sh->next_block != block && !sh->failure)
            pthread_cond_wait(&sh->turn_changed, &sh->lock);
        pthread_mutex_unlock(&sh->lock);
        int failure = sh->failure;
        if (!failure)
            failure = size < 0 ? ENOMEM : fd_write_all(sh->fd, buffer, size);
        pthread_mutex_lock(&sh->lock);
        if (failure && !sh->failure)
            sh->failure = failure;
        if (!failure)
            sh->written += size;
        sh->next_block = block + 1;
        pthread_cond_broadcast(&sh->turn_changed);
        pthread_mutex_unlock(&sh->lock);
        if (failure)
            break;
    }
    PyMem_RawFree(buffer);
    return NULL;
}

static PyObject *write_rows(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *columns_arg, *decimals_arg, *result = NULL;
    int fd, negative_zero = 0, threads = 1, count = 0, held = 0;
    if (!PyArg_ParseTuple(args, "iOO|pi", &fd, &columns_arg, &decimals_arg, &negative_zero, &threads))
        return NULL;
    if (threads < 1 || threads > MAX_THREADS) {
        PyErr_Format(PyExc_ValueError, "threads must be 1 to %d, not %d", MAX_THREADS, threads);
        return NULL;
    }
    Py_buffer views[MAX_COLUMNS];
    Column columns[MAX_COLUMNS];
    Py_ssize_t n = take_columns(columns_arg, decimals_arg, views, columns, &count, &held);
    if (n < 0)
        goto done;
    Shared shared = {columns, count, threads, negative_zero, n, fd,
                     PTHREAD_MUTEX_INITIALIZER, PTHREAD_COND_INITIALIZER, 0, 0, 0};
    Worker workers[MAX_THREADS];
    pthread_t helpers[MAX_THREADS];
    int started = 0;
    Py_BEGIN_ALLOW_THREADS
    for (int t = 1; t < threads; t++) {
        workers[t] = (Worker){&shared, t};
        if (pthread_create(&helpers[t], NULL, format_and_write, &workers[t]) != 0)
            break;  /* fewer helpers: the blocks of a missing one are never written */
        started++;
    }
    if (started + 1 < threads) {
        pthread_mutex_lock(&shared.lock);
        shared.failure = EAGAIN;
        pthread_cond_broadcast(&shared.turn_changed);
        pthread_mutex_unlock(&shared.lock);
    } else {
        workers[0] = (Worker){&shared, 0};
        format_and_write(&workers[0]);
    }
    for (int t = 1; t <= started; t++)
        pthread_join(helpers[t], NULL);
    Py_END_ALLOW_THREADS
    pthread_mutex_destroy(&shared.lock);
    pthread_cond_destroy(&shared.turn_changed);
    if (shared.failure == ENOMEM)
        PyErr_NoMemory();
    else if (shared.failure) {
        errno = shared.failure;
        PyErr_SetFromErrno(PyExc_OSError);
    } else
        result = PyLong_FromLongLong(shared.written);
done:
    for (int j = 0; j < held; j++)
        PyBuffer_Release(&views[j]);
    return result;
}

static PyMethodDef METHODS[] = {
    {"format_rows", format_rows, METH_VARARGS,
     "format_rows(columns, decimals, negative_zero=False) -> bytes. columns: float64 or bool\n"
     "1-D arrays (any stride) of one length; decimals: an int 0-18 for each."},
    {"write_rows", write_rows, METH_VARARGS,
     "write_rows(fd, columns, decimals, negative_zero=False, threads=1) -> bytes written: the\n"
     "rows of format_rows written to the file descriptor fd block by block, in order, all of it\n"
     "without the GIL; threads > 1 format blocks at the same time. OSError when a write fails."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef MODULE = {PyModuleDef_HEAD_INIT, "_csvkernel",
                                    "CSV rows of float64 and bool columns without the GIL (see core.csvformat).",
                                    -1, METHODS};

PyMODINIT_FUNC PyInit__csvkernel(void) { return PyModule_Create(&MODULE); }

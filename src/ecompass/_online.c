/*
 * CPython glue for the online calibration engine (ecompass/online.h): the
 * type _core.OnlineEngine, which ecompass.OnlineCalibrator subclasses.
 *
 * Ownership. The object holds its ec_online by value and its sample storage
 * in a PyMem block; ec_online points into that block, so the engine never
 * leaves the object: copies go through ec_online_copy (which re-points the
 * copy into its own block) and pickling is refused.
 *
 * Threads. One lock per object, held around every access to the engine. The
 * feed loop runs with the GIL released but the object lock held; a thread
 * that must wait for the object lock waits with the GIL released, so the
 * feeding thread can always take the GIL back.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <pythread.h>
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "ecompass/online.h"

typedef struct {
    PyObject_HEAD
    PyThread_type_lock lock;
    void *storage; /* PyMem block of storage_bytes; NULL before __init__ */
    size_t storage_bytes;
    ec_online engine;
} OnlineObject;

/* Both types are made at module init from specs (heap types), so that the
 * glue builds under the limited API; _core.c's PyInit__core calls
 * ecompass_online_add once. */
static PyTypeObject *OnlineType;
static PyTypeObject *InfoType;

PyObject *ecompass_type_name(PyObject *obj); /* _core.c */

/* Raise ecompass.errors.InputError (a ValueError) with a message. */
static PyObject *input_error(const char *fmt, ...)
{
    PyObject *mod = PyImport_ImportModule("ecompass.errors"), *cls = NULL, *msg;
    va_list ap;
    if (mod) {
        cls = PyObject_GetAttrString(mod, "InputError");
        Py_DECREF(mod);
    }
    if (!cls) return NULL; /* the import error stands */
    va_start(ap, fmt);
    msg = PyUnicode_FromFormatV(fmt, ap);
    va_end(ap);
    if (msg) {
        PyErr_SetObject(cls, msg);
        Py_DECREF(msg);
    }
    Py_DECREF(cls);
    return NULL;
}

/* input_error's message for an argument of the wrong type. */
static void wrong_type(const char *name, const char *expected, PyObject *v)
{
    PyObject *type_name = ecompass_type_name(v);
    if (type_name) {
        input_error("%s: expected %s, got %U", name, expected, type_name);
        Py_DECREF(type_name);
    }
}

static void lock(OnlineObject *o)
{
    if (!PyThread_acquire_lock(o->lock, NOWAIT_LOCK)) {
        Py_BEGIN_ALLOW_THREADS
        PyThread_acquire_lock(o->lock, WAIT_LOCK);
        Py_END_ALLOW_THREADS
    }
}

static void unlock(OnlineObject *o) { PyThread_release_lock(o->lock); }

/* Lock an initialised engine; NULL (with an exception, unlocked) if not. */
static ec_online *locked_engine(OnlineObject *o)
{
    lock(o);
    if (!o->storage) {
        unlock(o);
        PyErr_SetString(PyExc_RuntimeError, "OnlineEngine: __init__ was not called");
        return NULL;
    }
    return &o->engine;
}

static PyObject *online_new(PyTypeObject *type, PyObject *args, PyObject *kwds)
{
    OnlineObject *o;
    (void)args, (void)kwds; /* configured by __init__ (a subclass may take other arguments) */
    o = (OnlineObject *)((allocfunc)PyType_GetSlot(type, Py_tp_alloc))(type, 0);
    if (!o) return NULL;
    o->lock = PyThread_allocate_lock();
    if (!o->lock) {
        Py_DECREF(o);
        return PyErr_NoMemory();
    }
    return (PyObject *)o;
}

static void online_dealloc(OnlineObject *o)
{
    PyTypeObject *type = Py_TYPE((PyObject *)o);
    PyMem_Free(o->storage);
    if (o->lock) PyThread_free_lock(o->lock);
    ((freefunc)PyType_GetSlot(type, Py_tp_free))(o);
    Py_DECREF((PyObject *)type); /* an instance of a heap type holds a reference to it */
}

/* An integer argument into [0, max]; the documented range is online.h's. */
static int int_arg(PyObject *v, const char *name, unsigned long max, unsigned long *out)
{
    long long x;
    int overflow = 0;
    if (PyBool_Check(v) || !PyLong_Check(v)) {
        wrong_type(name, "an integer", v);
        return -1;
    }
    x = PyLong_AsLongLongAndOverflow(v, &overflow);
    if (x == -1 && PyErr_Occurred()) return -1;
    if (x < 0 || overflow < 0) { /* never wrapped into an unsigned field */
        input_error("%s: %R is negative", name, v);
        return -1;
    }
    if (overflow || (unsigned long long)x > max) {
        input_error("%s: %R exceeds %lu, the largest its field holds", name, v, max);
        return -1;
    }
    *out = (unsigned long)x;
    return 0;
}

/* A real argument that is finite as a float32. */
static int float_arg(PyObject *v, const char *name, float *out)
{
    double x;
    if (PyBool_Check(v) || !(PyFloat_Check(v) || PyLong_Check(v))) {
        wrong_type(name, "a real number", v);
        return -1;
    }
    x = PyFloat_AsDouble(v);
    if (x == -1.0 && PyErr_Occurred()) {
        PyErr_Clear();
        x = HUGE_VAL; /* an int too large for a double */
    }
    if (!(x >= -(double)FLT_MAX && x <= (double)FLT_MAX)) { /* before the cast: beyond, UB */
        input_error("%s: %R is not a finite float32", name, v);
        return -1;
    }
    *out = (float)x;
    return 0;
}

/* The configuration record: ec_online_config's settable fields by name
 * (aided.max_dip_std_deg as max_dip_std_deg); ONLINE_CONFIG_DEFAULT is
 * EC_ONLINE_CONFIG_DEFAULT in this shape. */
enum { ONLINE_U16, ONLINE_U32, ONLINE_F32 };
typedef struct {
    const char *name;
    int kind;
    int count; /* min_samples: 3, named min_samples[k] in messages */
    size_t offset;
} online_field;

static const online_field online_fields[] = {
    {"capacity", ONLINE_U16, 1, offsetof(ec_online_config, capacity)},
    {"slice_samples", ONLINE_U16, 1, offsetof(ec_online_config, slice_samples)},
    {"min_samples", ONLINE_U16, 3, offsetof(ec_online_config, min_samples)},
    {"change_window", ONLINE_U16, 1, offsetof(ec_online_config, change_window)},
    {"fit_interval", ONLINE_U32, 1, offsetof(ec_online_config, fit_interval)},
    {"min_distance_ut", ONLINE_F32, 1, offsetof(ec_online_config, min_distance_ut)},
    {"age_pct_per_day", ONLINE_F32, 1, offsetof(ec_online_config, age_pct_per_day)},
    {"update_rate_hz", ONLINE_F32, 1, offsetof(ec_online_config, update_rate_hz)},
    {"change_misfit_pct", ONLINE_F32, 1, offsetof(ec_online_config, change_misfit_pct)},
    {"static_tol_g", ONLINE_F32, 1, offsetof(ec_online_config, static_tol_g)},
    {"static_max_std_g", ONLINE_F32, 1, offsetof(ec_online_config, static_max_std_g)},
    {"max_dip_std_deg", ONLINE_F32, 1,
     offsetof(ec_online_config, aided) + offsetof(ec_aided_bounds, max_dip_std_deg)},
};
#define N_ONLINE_FIELDS ((int)(sizeof online_fields / sizeof online_fields[0]))

PyObject *ecompass_record_field(PyObject *rec, const char *what, const char *field); /* _core.c */
int ecompass_record_keys(PyObject *rec, const char *what, const char *const *fields);
int ecompass_add_names(PyObject *m, const char *attr, const char *const *names, int count);
int ecompass_add_defaults(PyObject *m, const char *attr, PyObject *d);

/* One value of field f (element k) into cfg; -1 with InputError naming it. */
static int online_set(ec_online_config *cfg, const online_field *f, int k, PyObject *v)
{
    char name[32];
    unsigned char *at = (unsigned char *)cfg + f->offset;
    unsigned long u;
    float x;
    if (f->count > 1) PyOS_snprintf(name, sizeof name, "%s[%d]", f->name, k);
    else PyOS_snprintf(name, sizeof name, "%s", f->name);
    if (f->kind == ONLINE_F32) {
        if (float_arg(v, name, &x) != 0) return -1;
        memcpy(at + (size_t)k * sizeof x, &x, sizeof x);
    } else if (f->kind == ONLINE_U16) {
        uint16_t w;
        if (int_arg(v, name, 65535ul, &u) != 0) return -1;
        w = (uint16_t)u;
        memcpy(at + (size_t)k * sizeof w, &w, sizeof w);
    } else {
        uint32_t w;
        if (int_arg(v, name, 4294967295ul, &u) != 0) return -1;
        w = (uint32_t)u;
        memcpy(at + (size_t)k * sizeof w, &w, sizeof w);
    }
    return 0;
}

/* cfg from the record: every field given, no other key. */
static int online_config_from(PyObject *rec, ec_online_config *cfg)
{
    const char *names[N_ONLINE_FIELDS + 1];
    int i, k;
    for (i = 0; i < N_ONLINE_FIELDS; ++i) names[i] = online_fields[i].name;
    names[N_ONLINE_FIELDS] = NULL;
    if (ecompass_record_keys(rec, "online config", names) != 0) return -1;
    for (i = 0; i < N_ONLINE_FIELDS; ++i) {
        const online_field *f = &online_fields[i];
        PyObject *v = ecompass_record_field(rec, "online config", f->name);
        int bad = !v;
        if (v && f->count == 1) bad = online_set(cfg, f, 0, v) != 0;
        else if (v) {
            if (!PyTuple_Check(v) || PyTuple_Size(v) != f->count) {
                input_error("%s: expected %d integers", f->name, f->count);
                bad = 1;
            }
            for (k = 0; k < f->count && !bad; ++k)
                bad = online_set(cfg, f, k, PyTuple_GetItem(v, k)) != 0; /* borrowed */
        }
        Py_XDECREF(v);
        if (bad) return -1;
    }
    return 0;
}

/* EC_ONLINE_CONFIG_DEFAULT as the record online_config_from reads. */
static PyObject *online_config_dict(const ec_online_config *cfg)
{
    PyObject *d = PyDict_New();
    int i, k;
    if (!d) return NULL;
    for (i = 0; i < N_ONLINE_FIELDS; ++i) {
        const online_field *f = &online_fields[i];
        const unsigned char *at = (const unsigned char *)cfg + f->offset;
        PyObject *v = f->count > 1 ? PyTuple_New(f->count) : NULL;
        if (f->count > 1 && !v) goto fail;
        for (k = 0; k < f->count; ++k) {
            PyObject *x;
            if (f->kind == ONLINE_F32) {
                float y;
                memcpy(&y, at + (size_t)k * sizeof y, sizeof y);
                x = PyFloat_FromDouble((double)y);
            } else if (f->kind == ONLINE_U16) {
                uint16_t y;
                memcpy(&y, at + (size_t)k * sizeof y, sizeof y);
                x = PyLong_FromUnsignedLong(y);
            } else {
                uint32_t y;
                memcpy(&y, at + (size_t)k * sizeof y, sizeof y);
                x = PyLong_FromUnsignedLong(y);
            }
            if (!x) {
                Py_XDECREF(v);
                goto fail;
            }
            if (v) PyTuple_SetItem(v, k, x); /* steals x */
            else v = x;
        }
        if (PyDict_SetItemString(d, f->name, v) < 0) {
            Py_DECREF(v);
            goto fail;
        }
        Py_DECREF(v);
    }
    return d;
fail:
    Py_DECREF(d);
    return NULL;
}

/* OnlineEngine(config): config is the record of ONLINE_CONFIG_DEFAULT's
 * fields (the rest of ec_online_config keeps its default). */
static int online_init(OnlineObject *o, PyObject *args, PyObject *kwds)
{
    static char *kwlist[] = {"config", NULL};
    PyObject *rec;
    ec_online_config cfg = EC_ONLINE_CONFIG_DEFAULT;
    ec_online fresh;
    const char *problem = NULL;
    void *storage;
    size_t bytes;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O", kwlist, &rec)) return -1;
    if (online_config_from(rec, &cfg) != 0) return -1;
    if (ec_online_check_config(&cfg, &problem) != EC_OK) {
        input_error("OnlineCalibrator: %s (%s)", problem ? problem : "bad configuration",
                    ec_status_str(EC_ERR_CONFIG));
        return -1;
    }
    bytes = EC_ONLINE_STORAGE_BYTES(cfg.capacity);
    if (!(storage = PyMem_Malloc(bytes))) {
        PyErr_NoMemory();
        return -1;
    }
    memset(storage, 0, bytes);
    if (ec_online_init(&fresh, &cfg, storage, bytes) != EC_OK) { /* checked above */
        PyMem_Free(storage);
        PyErr_SetString(PyExc_SystemError, "ec_online_init refused a checked configuration");
        return -1;
    }
    lock(o); /* a second __init__ replaces the engine; fresh points into storage, not itself */
    {
        void *old = o->storage;
        o->storage = storage;
        o->storage_bytes = bytes;
        o->engine = fresh;
        PyMem_Free(old);
    }
    unlock(o);
    return 0;
}

/* _feed(mag (n*3 float32), t (n float32) | None, events (n uint8)[, accel (n*3
 * float32) | None]) -> (n_ok, n_refused): update (ec_online_update_accel) + step per
 * sample; events[i] is the ec_online_event of sample i. A sample ec_online_update
 * refuses (non-finite, beyond EC_ONLINE_MAX_ABS_UT) changes nothing. */
static PyObject *online_feed(OnlineObject *o, PyObject *args)
{
    PyObject *mag_o, *t_o, *ev_o, *acc_o = Py_None, *ret = NULL;
    Py_buffer mag = {0}, t = {0}, ev = {0}, acc = {0};
    Py_ssize_t n, i, n_ok = 0, n_refused = 0;
    ec_online *e;
    if (!PyArg_ParseTuple(args, "OOO|O", &mag_o, &t_o, &ev_o, &acc_o)) return NULL;
    if (PyObject_GetBuffer(ev_o, &ev, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) != 0)
        return NULL;
    n = ev.len;
    if (strcmp(ev.format ? ev.format : "B", "B") != 0) {
        PyErr_SetString(PyExc_ValueError, "events: expected uint8");
        goto done;
    }
    if (PyObject_GetBuffer(mag_o, &mag, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0) goto done;
    if (strcmp(mag.format ? mag.format : "B", "f") != 0 ||
        mag.len != 3 * n * (Py_ssize_t)sizeof(float)) {
        PyErr_Format(PyExc_ValueError, "mag: expected %zd float32 values", 3 * n);
        goto done;
    }
    if (t_o != Py_None) {
        if (PyObject_GetBuffer(t_o, &t, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0) goto done;
        if (strcmp(t.format ? t.format : "B", "f") != 0 ||
            t.len != n * (Py_ssize_t)sizeof(float)) {
            PyErr_Format(PyExc_ValueError, "t_s: expected %zd float32 values", n);
            goto done;
        }
    }
    if (acc_o != Py_None) {
        if (PyObject_GetBuffer(acc_o, &acc, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0) goto done;
        if (strcmp(acc.format ? acc.format : "B", "f") != 0 ||
            acc.len != 3 * n * (Py_ssize_t)sizeof(float)) {
            PyErr_Format(PyExc_ValueError, "accel: expected %zd float32 values", 3 * n);
            goto done;
        }
    }
    if (!(e = locked_engine(o))) goto done;
    {
        const float *m = mag.buf, *ts = t.buf, *ac = acc.buf;
        uint8_t *events = ev.buf;
        Py_BEGIN_ALLOW_THREADS
        for (i = 0; i < n; ++i) {
            ec_online_event event = EC_ONLINE_NONE;
            if (ec_online_update_accel(e, m + 3 * i, ac ? ac + 3 * i : NULL, ts ? ts[i] : -1.0f) ==
                EC_OK)
                ++n_ok;
            else ++n_refused;
            (void)ec_online_step(e, &event); /* EC_OK for a non-NULL engine */
            events[i] = (uint8_t)event;
        }
        Py_END_ALLOW_THREADS
    }
    unlock(o);
    ret = Py_BuildValue("nn", n_ok, n_refused);
done:
    if (acc.obj) PyBuffer_Release(&acc);
    if (t.obj) PyBuffer_Release(&t);
    if (mag.obj) PyBuffer_Release(&mag);
    PyBuffer_Release(&ev);
    return ret;
}

static PyStructSequence_Field info_fields[] = {
    {"calibrated", "a calibration is current"},
    {"stale", "the environment changed since it was accepted"},
    {"fitting", "a fit round is running"},
    {"n_stored", "samples in the buffer"},
    {"n_updates", "samples taken (the engine's clock)"},
    {"last_model", "model of the last decided candidate (0: none yet)"},
    {"last_reasons", "its EC_MAGCAL_* / EC_ONLINE_NOT_BETTER reason bits"},
    {"n_accepted", "calibrations accepted"},
    {"n_rejected", "fit rounds without an acceptable candidate"},
    {"n_resets", "changed environments detected"},
    {"aged_error_pct", "aged fit error, %, inf without a current calibration"},
    {"model", "4, 7 or 10"},
    {"hard_iron_ut", "V, uT (3-tuple)"},
    {"inv_soft_iron", "W^-1 row-major (9-tuple)"},
    {"field_ut", "B, uT"},
    {"fitted_field_ut", "B the data implied, uT"},
    {"fit_error_pct", "fit error, %"},
    {"refined", "geometric refinement kept"},
    {"figures_known", "0 after a restore: the figures below are unknown"},
    {"coverage_pct", "figure (NaN when unknown)"},
    {"field_spread_pct", "figure (NaN when unknown)"},
    {"wobble_pct", "figure (NaN when unknown)"},
    {"hard_iron_sigma_ut", "figure (inf when unknown)"},
    {"soft_iron_sigma", "figure (inf when unknown)"},
    {"heading_sigma_deg", "figure (inf when unknown)"},
    {"aided", "the current calibration came from the accelerometer-aided fit"},
    {"last_aided", "the last decided candidate was the aided fit"},
    {"n_static", "stored samples with a static accelerometer"},
    {"accel_noise_g", "accelerometer noise per axis the static windows measured, g (0: none)"},
    {NULL, NULL}};

static PyStructSequence_Desc info_desc = {"ecompass._core.OnlineInfo",
                                          "The engine's state and current calibration (ec_online).",
                                          info_fields, 29};

static PyObject *online_info(OnlineObject *o, PyObject *noargs)
{
    ec_online *e;
    ec_online_state s;
    ec_magcal_result cal;
    ec_magcal_figures fig;
    float aged;
    PyObject *r;
    const float *w;
    int k = 0;
    (void)noargs;
    /* zeros before the first calibration, as the engine's own fields read */
    memset(&cal, 0, sizeof cal);
    memset(&fig, 0, sizeof fig);
    if (!(e = locked_engine(o))) return NULL;
    (void)ec_online_get_state(e, &s); /* read under the lock, through the getters */
    (void)ec_online_calibration(e, &cal, &fig);
    aged = ec_online_aged_error_pct(e);
    unlock(o);
    if (!(r = PyStructSequence_New(InfoType))) return NULL;
    w = &cal.inv_soft_iron.m[0][0];
#define SET(v)                                  \
    do {                                        \
        PyObject *x_ = (v);                     \
        if (!x_) goto fail;                     \
        PyStructSequence_SetItem(r, k++, x_);   \
    } while (0)
    SET(PyBool_FromLong(s.has_calibration));
    SET(PyBool_FromLong(s.stale));
    SET(PyBool_FromLong(s.fitting));
    SET(PyLong_FromUnsignedLong(s.stored_samples));
    SET(PyLong_FromUnsignedLong(s.updates));
    SET(PyLong_FromLong(s.last_model));
    SET(PyLong_FromUnsignedLong(s.last_reasons));
    SET(PyLong_FromUnsignedLong(s.n_accepted));
    SET(PyLong_FromUnsignedLong(s.n_rejected));
    SET(PyLong_FromUnsignedLong(s.n_resets));
    SET(PyFloat_FromDouble((double)aged));
    SET(PyLong_FromLong(cal.model));
    SET(Py_BuildValue("(ddd)", (double)cal.hard_iron_ut.x, (double)cal.hard_iron_ut.y,
                      (double)cal.hard_iron_ut.z));
    SET(Py_BuildValue("(ddddddddd)", (double)w[0], (double)w[1], (double)w[2], (double)w[3],
                      (double)w[4], (double)w[5], (double)w[6], (double)w[7], (double)w[8]));
    SET(PyFloat_FromDouble((double)cal.field_ut));
    SET(PyFloat_FromDouble((double)cal.fitted_field_ut));
    SET(PyFloat_FromDouble((double)cal.fit_error_pct));
    SET(PyBool_FromLong(cal.refined));
    SET(PyBool_FromLong(s.figures_known));
    SET(PyFloat_FromDouble((double)fig.coverage_pct));
    SET(PyFloat_FromDouble((double)fig.field_spread_pct));
    SET(PyFloat_FromDouble((double)fig.wobble_pct));
    SET(PyFloat_FromDouble((double)fig.hard_iron_sigma_ut));
    SET(PyFloat_FromDouble((double)fig.soft_iron_sigma));
    SET(PyFloat_FromDouble((double)fig.heading_sigma_deg));
    SET(PyBool_FromLong(s.calibration_aided));
    SET(PyBool_FromLong(s.last_aided));
    SET(PyLong_FromUnsignedLong(s.static_samples));
    SET(PyFloat_FromDouble((double)s.accel_noise_g));
#undef SET
    return r;
fail:
    Py_DECREF(r);
    return NULL;
}

static PyObject *online_clear(OnlineObject *o, PyObject *noargs)
{
    ec_online *e;
    (void)noargs;
    if (!(e = locked_engine(o))) return NULL;
    (void)ec_online_clear(e);
    unlock(o);
    Py_RETURN_NONE;
}

/* _save() -> (status, bytes | None) */
static PyObject *online_save(OnlineObject *o, PyObject *noargs)
{
    ec_online *e;
    uint8_t blob[EC_ONLINE_BLOB_BYTES];
    ec_status st;
    (void)noargs;
    if (!(e = locked_engine(o))) return NULL;
    st = ec_online_save(e, blob);
    unlock(o);
    if (st != EC_OK) return Py_BuildValue("iO", (int)st, Py_None);
    return Py_BuildValue("iy#", (int)st, (const char *)blob, (Py_ssize_t)sizeof blob);
}

/* _restore(blob: bytes-like) -> status (EC_ERR_BLOB also for a wrong length) */
static PyObject *online_restore(OnlineObject *o, PyObject *arg)
{
    Py_buffer b;
    ec_online *e;
    ec_status st = EC_ERR_BLOB;
    if (PyObject_GetBuffer(arg, &b, PyBUF_C_CONTIGUOUS) != 0) return NULL;
    if (!(e = locked_engine(o))) {
        PyBuffer_Release(&b);
        return NULL;
    }
    if (b.len == (Py_ssize_t)EC_ONLINE_BLOB_BYTES) st = ec_online_restore(e, b.buf);
    unlock(o);
    PyBuffer_Release(&b);
    return PyLong_FromLong((long)st);
}

/* An independent engine of the same type: its own lock and storage. */
static PyObject *online_copy(OnlineObject *o, PyObject *unused)
{
    OnlineObject *c;
    ec_online *e;
    void *storage;
    size_t bytes;
    ec_status st;
    (void)unused; /* __deepcopy__'s memo: the engine refers to no Python object */
    if (!(c = (OnlineObject *)online_new(Py_TYPE((PyObject *)o), NULL, NULL))) return NULL;
    if (!(e = locked_engine(o))) {
        Py_DECREF(c);
        return NULL;
    }
    bytes = o->storage_bytes;
    storage = PyMem_Malloc(bytes); /* with the GIL: lock() returns holding it */
    st = storage ? ec_online_copy(&c->engine, e, storage, bytes) : EC_ERR_STORAGE;
    unlock(o);
    if (!storage) {
        Py_DECREF(c);
        return PyErr_NoMemory();
    }
    if (st != EC_OK) {
        PyMem_Free(storage);
        Py_DECREF(c);
        PyErr_Format(PyExc_SystemError, "ec_online_copy: %s", ec_status_str(st));
        return NULL;
    }
    c->storage = storage;
    c->storage_bytes = bytes;
    return (PyObject *)c;
}

static PyObject *online_reduce(OnlineObject *o, PyObject *unused)
{
    PyObject *type_name = ecompass_type_name((PyObject *)o);
    (void)unused;
    if (!type_name) return NULL;
    PyErr_Format(PyExc_TypeError,
                 "cannot pickle '%U': the engine points into its own storage; save the "
                 "calibration with to_bytes() and restore() it into a new engine, or "
                 "copy.deepcopy() it",
                 type_name);
    Py_DECREF(type_name);
    return NULL;
}

static PyObject *get_state_bytes(OnlineObject *o, void *closure)
{
    (void)o, (void)closure;
    return PyLong_FromSize_t(sizeof(ec_online));
}

static PyObject *get_storage_bytes(OnlineObject *o, void *closure)
{
    (void)closure;
    return PyLong_FromSize_t(o->storage_bytes);
}

static PyMethodDef online_methods[] = {
    {"_feed", (PyCFunction)online_feed, METH_VARARGS,
     "_feed(mag, t, events) -> (n_ok, n_refused): update and step per sample"},
    {"_info", (PyCFunction)online_info, METH_NOARGS, "_info() -> OnlineInfo"},
    {"clear", (PyCFunction)online_clear, METH_NOARGS,
     "Empty the buffer (after a disturbance); the calibration stays."},
    {"_save", (PyCFunction)online_save, METH_NOARGS, "_save() -> (status, bytes | None)"},
    {"_restore", (PyCFunction)online_restore, METH_O, "_restore(blob) -> status"},
    {"__copy__", (PyCFunction)online_copy, METH_NOARGS, "An independent copy of the engine."},
    {"__deepcopy__", (PyCFunction)online_copy, METH_O, "An independent copy of the engine."},
    {"__reduce__", (PyCFunction)online_reduce, METH_NOARGS, "Refused: see TypeError."},
    {"__reduce_ex__", (PyCFunction)online_reduce, METH_O, "Refused: see TypeError."},
    {NULL, NULL, 0, NULL}};

static PyGetSetDef online_getset[] = {
    {"state_bytes", (getter)get_state_bytes, NULL, "sizeof(ec_online), bytes", NULL},
    {"storage_bytes", (getter)get_storage_bytes, NULL,
     "EC_ONLINE_STORAGE_BYTES(capacity), bytes (0 before __init__)", NULL},
    {NULL, NULL, NULL, NULL, NULL}};

static PyType_Slot online_slots[] = {
    {Py_tp_doc, (void *)"The online calibration engine (ec_online) with its own storage and lock."},
    {Py_tp_new, (void *)online_new},
    {Py_tp_init, (void *)online_init},
    {Py_tp_dealloc, (void *)online_dealloc},
    {Py_tp_methods, online_methods},
    {Py_tp_getset, online_getset},
    {0, NULL}};

/* Immutable as a static type would be; subclassed by ecompass.OnlineCalibrator. */
static PyType_Spec online_spec = {
    "ecompass._core.OnlineEngine", sizeof(OnlineObject), 0,
    Py_TPFLAGS_DEFAULT | Py_TPFLAGS_BASETYPE | Py_TPFLAGS_IMMUTABLETYPE, online_slots};

/* Called from PyInit__core: the type, its info record and the constants the
 * Python layer reads (ec_online_event, the reason bits, the sample bound). */
int ecompass_online_add(PyObject *m)
{
    if (!OnlineType && !(OnlineType = (PyTypeObject *)PyType_FromSpec(&online_spec))) return -1;
    if (!InfoType && !(InfoType = PyStructSequence_NewType(&info_desc))) return -1;
    /* one reference each for the module, one kept here */
    Py_INCREF((PyObject *)OnlineType);
    if (PyModule_AddObject(m, "OnlineEngine", (PyObject *)OnlineType) < 0) {
        Py_DECREF((PyObject *)OnlineType);
        return -1;
    }
    Py_INCREF((PyObject *)InfoType);
    if (PyModule_AddObject(m, "OnlineInfo", (PyObject *)InfoType) < 0) {
        Py_DECREF((PyObject *)InfoType);
        return -1;
    }
    if (PyModule_AddIntConstant(m, "ONLINE_NONE", EC_ONLINE_NONE) < 0 ||
        PyModule_AddIntConstant(m, "ONLINE_ACCEPTED", EC_ONLINE_ACCEPTED) < 0 ||
        PyModule_AddIntConstant(m, "ONLINE_REJECTED", EC_ONLINE_REJECTED) < 0 ||
        PyModule_AddIntConstant(m, "ONLINE_RESET", EC_ONLINE_RESET) < 0 ||
        PyModule_AddIntConstant(m, "ONLINE_NOT_BETTER", (long)EC_ONLINE_NOT_BETTER) < 0 ||
        PyModule_AddIntConstant(m, "MAGCAL_MODEL_TOO_SIMPLE", (long)EC_MAGCAL_MODEL_TOO_SIMPLE) < 0 ||
        PyModule_AddIntConstant(m, "ONLINE_BLOB_BYTES", (long)EC_ONLINE_BLOB_BYTES) < 0 ||
        PyModule_AddIntConstant(m, "EC_ONLINE_NONE", EC_ONLINE_NONE) < 0 ||
        PyModule_AddIntConstant(m, "EC_ONLINE_ACCEPTED", EC_ONLINE_ACCEPTED) < 0 ||
        PyModule_AddIntConstant(m, "EC_ONLINE_REJECTED", EC_ONLINE_REJECTED) < 0 ||
        PyModule_AddIntConstant(m, "EC_ONLINE_RESET", EC_ONLINE_RESET) < 0 ||
        PyModule_AddIntConstant(m, "EC_ONLINE_EVENT_COUNT", EC_ONLINE_EVENT_COUNT) < 0 ||
        PyModule_AddIntConstant(m, "EC_ONLINE_NOT_BETTER", (long)EC_ONLINE_NOT_BETTER) < 0 ||
        PyModule_AddIntConstant(m, "EC_ONLINE_BLOB_BYTES", (long)EC_ONLINE_BLOB_BYTES) < 0)
        return -1;
    {
        const char *events[EC_ONLINE_EVENT_COUNT];
        int k;
        for (k = 0; k < EC_ONLINE_EVENT_COUNT; ++k) events[k] = ec_online_event_str((ec_online_event)k);
        if (ecompass_add_names(m, "ONLINE_EVENTS", events, EC_ONLINE_EVENT_COUNT) < 0 ||
            ecompass_add_defaults(m, "ONLINE_CONFIG_DEFAULT",
                                  online_config_dict(&EC_ONLINE_CONFIG_DEFAULT)) < 0)
            return -1;
    }
    {
        PyObject *bound = PyFloat_FromDouble((double)EC_ONLINE_MAX_ABS_UT);
        if (!bound || PyModule_AddObject(m, "ONLINE_MAX_ABS_UT", bound) < 0) {
            Py_XDECREF(bound);
            return -1;
        }
    }
    return 0;
}

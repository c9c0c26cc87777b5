/*
 * CPython glue for the C core: argument unpacking and buffer checks only.
 * The Python layer (simulation.py) allocates NumPy arrays of the exact dtype
 * and passes them through the buffer protocol, so the extension needs no
 * NumPy headers at build time. Every buffer is checked for format, contiguity,
 * writability and length before the core runs; the GIL is released while it
 * runs.
 *
 * The contract with the Python layer (docs/python-c-contract.md): every
 * configuration comes in as a record read by field name (below, "named
 * input records"), results come back as named records (PyStructSequence:
 * tuples whose fields also have names), and the C constants (ec_status codes, frames, modes, models,
 * reason bits, HAL poses and problems, limits) are module attributes with
 * their C names, so Python never copies a number or reads a field by index.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <string.h>

#include "ecompass/accelcal.h"
#include "ecompass/aided.h"
#include "ecompass/compass.h"
#include "ecompass/hal.h"
#include "ecompass/magcal.h"
#include "ecompass/motion.h"
#include "ecompass/sensor.h"
#include "ecompass/sim.h"

typedef struct {
    Py_buffer views[16];
    int count;
} buffer_set;

static void release_all(buffer_set *bs)
{
    int i;
    for (i = 0; i < bs->count; ++i) PyBuffer_Release(&bs->views[i]);
    bs->count = 0;
}

/* Acquire obj as a C-contiguous buffer of `count` items of format `fmt`. */
static void *acquire(buffer_set *bs, PyObject *obj, char fmt, Py_ssize_t count,
                     int writable, const char *what)
{
    Py_buffer *v = &bs->views[bs->count];
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    const char *f;
    if (PyObject_GetBuffer(obj, v, flags) != 0) return NULL;
    bs->count++;
    f = v->format ? v->format : "B";
    if (f[0] == '=' || f[0] == '<' || f[0] == '@') f++;
    if (f[0] != fmt || f[1] != '\0' || v->len != count * v->itemsize) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd items of type '%c'",
                     what, count, fmt);
        return NULL;
    }
    return v->buf;
}

/* Number of items (of `per` elements each) in obj's buffer, or -1 with an
 * exception set. */
static Py_ssize_t items_of(PyObject *obj, Py_ssize_t per)
{
    Py_buffer v;
    Py_ssize_t n;
    if (PyObject_GetBuffer(obj, &v, PyBUF_C_CONTIGUOUS) != 0) return -1;
    n = v.itemsize ? v.len / v.itemsize / per : 0;
    PyBuffer_Release(&v);
    return n;
}

/* ---- named input records ----
 *
 * A configuration crosses as a record read by field name: a mapping keyed
 * by the C struct's field names (the dict the Python layer builds), or any
 * other object with those attributes (a Fit given back; a tuple is never
 * read as a mapping). Every field must be given; a mapping key that is no
 * field is refused, so a misspelt name cannot fall back to a default
 * silently. A matrix is its 9 floats, row-major. The defaults are the C
 * initialisers, exported read-only (mappingproxy) in the same shape
 * (SIM_CONFIG_DEFAULT, SENSOR_IDEAL, ONLINE_CONFIG_DEFAULT). */

/* A double as float32 with the rounding NumPy's astype uses: beyond the
 * float32 range becomes +-inf (a cast there is undefined), NaN stays NaN. */
static float to_f32(double x)
{
    if (x > (double)FLT_MAX || x < -(double)FLT_MAX) {
        /* round to nearest, ties to even: from FLT_MAX + half its ulp on, inf */
        const double edge = (double)FLT_MAX + ldexp(1.0, FLT_MAX_EXP - FLT_MANT_DIG - 1);
        if (x >= edge) return INFINITY;
        if (x <= -edge) return -INFINITY;
        return x > 0 ? FLT_MAX : -FLT_MAX;
    }
    return (float)x;
}

/* A record read by key (a dict, a mappingproxy), not by attribute. */
static int is_mapping(PyObject *rec)
{
    return PyDict_Check(rec) || (!PyTuple_Check(rec) && PyMapping_Check(rec));
}

/* rec's field `field` (new reference), NULL with ValueError if absent. */
PyObject *ecompass_record_field(PyObject *rec, const char *what, const char *field)
{
    PyObject *v;
    if (is_mapping(rec)) {
        v = PyMapping_GetItemString(rec, field);
        if (!v && PyErr_ExceptionMatches(PyExc_KeyError)) PyErr_Clear();
    } else {
        v = PyObject_GetAttrString(rec, field);
        if (!v && PyErr_ExceptionMatches(PyExc_AttributeError)) PyErr_Clear();
    }
    if (!v && !PyErr_Occurred())
        PyErr_Format(PyExc_ValueError, "%s: missing field '%s'", what, field);
    return v;
}

/* A mapping record may hold only the fields named in `fields`
 * (NULL-terminated); 0, or -1 with ValueError naming the first other key. */
int ecompass_record_keys(PyObject *rec, const char *what, const char *const *fields)
{
    PyObject *keys, *iter, *key;
    int status = 0;
    if (!is_mapping(rec)) return 0; /* attributes: only the fields are read */
    if (!(keys = PyMapping_Keys(rec))) return -1;
    iter = PyObject_GetIter(keys);
    Py_DECREF(keys);
    if (!iter) return -1;
    while (status == 0 && (key = PyIter_Next(iter))) {
        const char *const *f;
        int known = 0;
        for (f = fields; *f && known == 0; ++f) {
            PyObject *name = PyUnicode_FromString(*f);
            known = name ? PyObject_RichCompareBool(key, name, Py_EQ) : -1;
            Py_XDECREF(name);
        }
        if (known == 0) PyErr_Format(PyExc_ValueError, "%s: unknown field %R", what, key);
        if (known <= 0) status = -1;
        Py_DECREF(key);
    }
    Py_DECREF(iter);
    return status == 0 && PyErr_Occurred() ? -1 : status;
}

/* m.attr = a read-only view of the dict d (consumed). */
int ecompass_add_defaults(PyObject *m, const char *attr, PyObject *d)
{
    PyObject *view = d ? PyDictProxy_New(d) : NULL;
    Py_XDECREF(d);
    if (!view) return -1;
    if (PyModule_AddObject(m, attr, view) < 0) {
        Py_DECREF(view);
        return -1;
    }
    return 0;
}

/* rec.field as `count` float32 values: a real number for 1, a flat
 * sequence of `count` real numbers otherwise. */
static int record_floats(PyObject *rec, const char *what, const char *field, Py_ssize_t count,
                         float *out)
{
    PyObject *v = ecompass_record_field(rec, what, field);
    Py_ssize_t i;
    int ok = 1;
    if (!v) return -1;
    if (count == 1) {
        double x = PyFloat_AsDouble(v);
        ok = !(x == -1.0 && PyErr_Occurred());
        if (ok) out[0] = to_f32(x);
    } else if (!PySequence_Check(v) || PySequence_Size(v) != count) {
        if (!PyErr_Occurred() || PyErr_ExceptionMatches(PyExc_TypeError)) {
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError, "%s: %s must be %zd numbers", what, field, count);
        }
        ok = 0;
    } else {
        for (i = 0; i < count && ok; ++i) {
            PyObject *item = PySequence_GetItem(v, i);
            double x = item ? PyFloat_AsDouble(item) : -1.0;
            Py_XDECREF(item);
            ok = !(x == -1.0 && PyErr_Occurred());
            if (ok) out[i] = to_f32(x);
        }
    }
    if (!ok && PyErr_ExceptionMatches(PyExc_TypeError)) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s: %s must be real numbers", what, field);
    }
    Py_DECREF(v);
    return ok ? 0 : -1;
}

static int record_vec3(PyObject *rec, const char *what, const char *field, ec_vec3 *out)
{
    float v[3];
    if (record_floats(rec, what, field, 3, v) != 0) return -1;
    out->x = v[0], out->y = v[1], out->z = v[2];
    return 0;
}

static int record_mat3(PyObject *rec, const char *what, const char *field, ec_mat3 *out)
{
    float v[9];
    int i;
    if (record_floats(rec, what, field, 9, v) != 0) return -1;
    for (i = 0; i < 9; ++i) out->m[i / 3][i % 3] = v[i];
    return 0;
}

/* A dict of float fields for the exported defaults: name then value. */
static int dict_set_float(PyObject *d, const char *name, float x)
{
    PyObject *v = PyFloat_FromDouble((double)x);
    int r = v ? PyDict_SetItemString(d, name, v) : -1;
    Py_XDECREF(v);
    return r;
}

static int dict_set_floats(PyObject *d, const char *name, const float *x, int count)
{
    PyObject *t = PyTuple_New(count);
    int i, r;
    if (!t) return -1;
    for (i = 0; i < count; ++i) {
        PyObject *v = PyFloat_FromDouble((double)x[i]);
        if (!v) {
            Py_DECREF(t);
            return -1;
        }
        PyTuple_SetItem(t, i, v); /* steals v */
    }
    r = PyDict_SetItemString(d, name, t);
    Py_DECREF(t);
    return r;
}

/* ---- named records ---- */

enum {
    R_FIT, R_FIGURES, R_LIMITS, R_CALIBRATE, R_QUALITY, R_COMPASS, R_HAL_CHECK, R_HAL_SOLVE,
    R_HAL_DETECT, R_DIP, R_DIP_FIGURES, R_AIDED, R_STATIC, R_ACCELCAL, R_COUNT
};

#define FIELDS(...) ((PyStructSequence_Field[]){__VA_ARGS__, {NULL, NULL}})
#define STATUS_FIELD {"status", "ec_status code (EC_OK = 0)"}

static PyStructSequence_Desc record_desc[R_COUNT] = {
    [R_FIT] = {"ecompass._core.Fit", "A fitted calibration (ec_magcal_result).",
               FIELDS({"model", "4, 7 or 10 (EC_MAGCAL_MODEL_*)"},
                      {"hard_iron_ut", "V, 3 floats, uT"},
                      {"inv_soft_iron", "W^-1, 9 floats, row-major"}, {"field_ut", "B, uT"},
                      {"fitted_field_ut", "B the data imply, uT"}, {"fit_error_pct", "%"},
                      {"refined", "1 if the refinement was kept"}), 7},
    [R_FIGURES] = {"ecompass._core.Figures", "Quality figures (ec_magcal_figures).",
                   FIELDS({"coverage_pct", NULL}, {"field_spread_pct", NULL}, {"wobble_pct", NULL},
                          {"fit_error_pct", NULL}, {"hard_iron_sigma_ut", NULL},
                          {"soft_iron_sigma", NULL}, {"heading_sigma_deg", NULL}), 7},
    [R_LIMITS] = {"ecompass._core.Limits", "Acceptance bounds (EC_MAGCAL_LIMITS_DEFAULT).",
                  FIELDS({"min_field_ut", NULL}, {"max_field_ut", NULL},
                         {"max_fit_error_pct", NULL}, {"min_coverage_pct", "per model 4, 7, 10"},
                         {"min_samples", "per model 4, 7, 10"}, {"max_soft_iron_ratio", NULL},
                         {"max_heading_sigma_deg", NULL}), 7},
    [R_CALIBRATE] = {"ecompass._core.Calibrate", "magcal_calibrate's result.",
                     FIELDS(STATUS_FIELD, {"fit", "Fit, or None unless status is EC_OK"},
                            {"figures", "Figures, or None"}, {"reasons", "EC_MAGCAL_* bits"}), 4},
    [R_QUALITY] = {"ecompass._core.Quality", "magcal_quality's result.",
                   FIELDS(STATUS_FIELD, {"figures", "Figures"},
                          {"reasons", "EC_MAGCAL_* bits"}), 3},
    [R_COMPASS] = {"ecompass._core.CompassBatch", "compass_batch's result.",
                   FIELDS(STATUS_FIELD, {"n_ok", "samples solved"}), 2},
    [R_HAL_CHECK] = {"ecompass._core.HalCheck", "hal_check's result.",
                     FIELDS(STATUS_FIELD, {"proper", "1 for det +1"}), 2},
    [R_HAL_SOLVE] = {"ecompass._core.HalSolve", "hal_solve's result (ec_hal_solution).",
                     FIELDS(STATUS_FIELD, {"map", "(c0, c1, c2, s0, s1, s2)"}, {"proper", NULL},
                            {"ok", NULL}, {"bad_pose", "EC_HAL_* pose or EC_HAL_POSE_NONE"},
                            {"problem", "EC_HAL_PROBLEM_*"}, {"change", "3 floats"},
                            {"worst_cross_ratio", NULL}), 8},
    [R_HAL_DETECT] = {"ecompass._core.HalDetect", "hal_detect's result.",
                      FIELDS(STATUS_FIELD, {"map", "(c0, c1, c2, s0, s1, s2)"},
                             {"best_deg", NULL}, {"second_deg", NULL}), 4},
    [R_DIP] = {"ecompass._core.Dip", "Dip figures (ec_aided_dip).",
               FIELDS({"dip_deg", NULL}, {"dip_std_deg", NULL}, {"n_static", NULL}), 3},
    [R_DIP_FIGURES] = {"ecompass._core.DipFigures", "dip_figures's result.",
                       FIELDS(STATUS_FIELD, {"dip_deg", NULL}, {"dip_std_deg", NULL},
                              {"n_static", NULL}), 4},
    [R_AIDED] = {"ecompass._core.Aided", "magcal_aided's result (ec_aided_result).",
                 FIELDS(STATUS_FIELD, {"fit", "Fit"}, {"accel_to_mag_rotation", "Q, 9 floats"},
                        {"rotation_deg", NULL}, {"dip", "Dip"}, {"heading_sigma_deg", NULL},
                        {"aided", "1 if the aided solution was kept"},
                        {"raw_dip", "Dip of the raw field"},
                        {"figures", "Figures of the fit on the samples (magcal_quality)"},
                        {"reasons", "EC_MAGCAL_* / EC_AIDED_* bits: ec_aided_reasons"},
                        {"dip_bound_deg", "ec_aided_dip_bound_deg"}), 11},
    [R_STATIC] = {"ecompass._core.StaticInfo", "static_adapt's result (ec_aided_static_info).",
                  FIELDS(STATUS_FIELD, {"gravity", "median |a|"}, {"noise", "per axis"},
                         {"magnitude_tol", NULL}, {"max_std", NULL}, {"order_ratio", NULL},
                         {"half_window", NULL}, {"n_static", NULL}), 8},
    [R_ACCELCAL] = {"ecompass._core.AccelCal", "An accelerometer calibration (ec_accelcal_result).",
                    FIELDS(STATUS_FIELD, {"model", "6, 7 or 10"}, {"offset", "b, 3 floats"},
                           {"gain", "K, 9 floats, row-major"}, {"fit_error_pct", NULL},
                           {"coverage_pct", NULL}, {"n_samples", NULL},
                           {"reasons", "EC_ACCELCAL_* bits"}), 8},
};

static PyTypeObject *record_type[R_COUNT];

/* The __name__ of obj's type, a new reference (NULL with an exception): the
 * fields of a type object are not part of the limited API. */
PyObject *ecompass_type_name(PyObject *obj)
{
    return PyObject_GetAttrString((PyObject *)Py_TYPE(obj), "__name__");
}

/* A record of kind k from Py_BuildValue's format (parenthesised, one value
 * per field); 'N' arguments are consumed as in Py_BuildValue. */
static PyObject *record(int k, const char *fmt, ...)
{
    va_list va;
    PyObject *t, *r;
    Py_ssize_t i;
    va_start(va, fmt);
    t = Py_VaBuildValue(fmt, va);
    va_end(va);
    if (!t) return NULL;
    if (!PyTuple_Check(t) || PyTuple_Size(t) != record_desc[k].n_in_sequence) {
        Py_DECREF(t);
        PyErr_Format(PyExc_SystemError, "%s: wrong field count", record_desc[k].name);
        return NULL;
    }
    if (!(r = PyStructSequence_New(record_type[k]))) {
        Py_DECREF(t);
        return NULL;
    }
    for (i = 0; i < record_desc[k].n_in_sequence; ++i) {
        PyObject *x = PyTuple_GetItem(t, i); /* borrowed; SetItem steals one */
        Py_INCREF(x);
        PyStructSequence_SetItem(r, i, x);
    }
    Py_DECREF(t);
    return r;
}

static const char *const sim_config_fields[] = {
    "field_ut", "inclination_deg", "hard_iron_ut", "soft_iron", "counts_per_g",
    "counts_per_ut", "accel_noise_g", "mag_noise_ut", NULL};

/* An ec_sim_config from its record (SIM_CONFIG_DEFAULT's fields). */
static int unpack_config(PyObject *rec, ec_sim_config *c)
{
    const char *what = "sim config";
    if (ecompass_record_keys(rec, what, sim_config_fields) != 0 ||
        record_floats(rec, what, "field_ut", 1, &c->field_ut) != 0 ||
        record_floats(rec, what, "inclination_deg", 1, &c->inclination_deg) != 0 ||
        record_vec3(rec, what, "hard_iron_ut", &c->hard_iron_ut) != 0 ||
        record_mat3(rec, what, "soft_iron", &c->soft_iron) != 0 ||
        record_floats(rec, what, "counts_per_g", 1, &c->counts_per_g) != 0 ||
        record_floats(rec, what, "counts_per_ut", 1, &c->counts_per_ut) != 0 ||
        record_floats(rec, what, "accel_noise_g", 1, &c->accel_noise_g) != 0 ||
        record_floats(rec, what, "mag_noise_ut", 1, &c->mag_noise_ut) != 0)
        return -1;
    return 0;
}

static PyObject *sim_config_dict(const ec_sim_config *c)
{
    PyObject *d = PyDict_New();
    if (!d) return NULL;
    if (dict_set_float(d, "field_ut", c->field_ut) != 0 ||
        dict_set_float(d, "inclination_deg", c->inclination_deg) != 0 ||
        dict_set_floats(d, "hard_iron_ut", &c->hard_iron_ut.x, 3) != 0 ||
        dict_set_floats(d, "soft_iron", &c->soft_iron.m[0][0], 9) != 0 ||
        dict_set_float(d, "counts_per_g", c->counts_per_g) != 0 ||
        dict_set_float(d, "counts_per_ut", c->counts_per_ut) != 0 ||
        dict_set_float(d, "accel_noise_g", c->accel_noise_g) != 0 ||
        dict_set_float(d, "mag_noise_ut", c->mag_noise_ut) != 0)
        Py_CLEAR(d);
    return d;
}

/* The nine output arrays, in ec_sim_out order, each for n samples. */
static int unpack_out(buffer_set *bs, PyObject *const *objs, Py_ssize_t n,
                      ec_sim_out *o)
{
    if (!(o->roll_deg = acquire(bs, objs[0], 'f', n, 1, "roll_deg"))) return -1;
    if (!(o->pitch_deg = acquire(bs, objs[1], 'f', n, 1, "pitch_deg"))) return -1;
    if (!(o->yaw_deg = acquire(bs, objs[2], 'f', n, 1, "yaw_deg"))) return -1;
    if (!(o->heading_deg = acquire(bs, objs[3], 'f', n, 1, "heading_deg"))) return -1;
    if (!(o->accel_g = acquire(bs, objs[4], 'f', 3 * n, 1, "accel_g"))) return -1;
    if (!(o->mag_ut = acquire(bs, objs[5], 'f', 3 * n, 1, "mag_ut"))) return -1;
    if (!(o->accel_counts = acquire(bs, objs[6], 'h', 3 * n, 1, "accel_counts"))) return -1;
    if (!(o->mag_counts = acquire(bs, objs[7], 'h', 3 * n, 1, "mag_counts"))) return -1;
    if (!(o->saturated = acquire(bs, objs[8], 'B', n, 1, "saturated"))) return -1;
    return 0;
}

static int unpack_rng(buffer_set *bs, PyObject *obj, ec_sim_rng **rng)
{
    if (obj == Py_None) {
        *rng = NULL;
        return 0;
    }
    *rng = acquire(bs, obj, 'I', 8, 1, "rng state");
    return *rng ? 0 : -1;
}

static const char *const sensor_fields[] = {"bias", "scale_error", "misalignment", "noise_rms",
                                            "bias_walk", "lsb", "range", NULL};

/* An ec_sensor_model from its record (SENSOR_IDEAL's fields). */
static int unpack_sensor(PyObject *rec, ec_sensor_model *m)
{
    const char *what = "sensor model";
    if (ecompass_record_keys(rec, what, sensor_fields) != 0 ||
        record_vec3(rec, what, "bias", &m->bias) != 0 ||
        record_vec3(rec, what, "scale_error", &m->scale_error) != 0 ||
        record_mat3(rec, what, "misalignment", &m->misalignment) != 0 ||
        record_floats(rec, what, "noise_rms", 1, &m->noise_rms) != 0 ||
        record_floats(rec, what, "bias_walk", 1, &m->bias_walk) != 0 ||
        record_floats(rec, what, "lsb", 1, &m->lsb) != 0 ||
        record_floats(rec, what, "range", 1, &m->range) != 0)
        return -1;
    return 0;
}

static PyObject *sensor_dict(const ec_sensor_model *m)
{
    PyObject *d = PyDict_New();
    if (!d) return NULL;
    if (dict_set_floats(d, "bias", &m->bias.x, 3) != 0 ||
        dict_set_floats(d, "scale_error", &m->scale_error.x, 3) != 0 ||
        dict_set_floats(d, "misalignment", &m->misalignment.m[0][0], 9) != 0 ||
        dict_set_float(d, "noise_rms", m->noise_rms) != 0 ||
        dict_set_float(d, "bias_walk", m->bias_walk) != 0 ||
        dict_set_float(d, "lsb", m->lsb) != 0 || dict_set_float(d, "range", m->range) != 0)
        Py_CLEAR(d);
    return d;
}

/* sensor_seed(seed, state[4 uint32]) */
static PyObject *py_sensor_seed(PyObject *self, PyObject *args)
{
    unsigned long long seed;
    PyObject *state;
    buffer_set bs = {0};
    ec_rng *rng;
    (void)self;
    if (!PyArg_ParseTuple(args, "KO", &seed, &state)) return NULL;
    if (!(rng = acquire(&bs, state, 'I', 4, 1, "sensor state"))) {
        release_all(&bs);
        return NULL;
    }
    ec_sensor_seed(rng, (uint64_t)seed);
    release_all(&bs);
    Py_RETURN_NONE;
}

/* sensor_check(model) -> status */
static PyObject *py_sensor_check(PyObject *self, PyObject *args)
{
    PyObject *params;
    ec_sensor_model m;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "O", &params)) return NULL;
    if (unpack_sensor(params, &m) != 0) return NULL;
    st = ec_sensor_check(&m);
    return PyLong_FromLong((long)st);
}

/* sensor_apply(accel_params, mag_params, state|None, walk[6], accel, mag, clipped) -> status */
static PyObject *py_sensor_apply(PyObject *self, PyObject *args)
{
    PyObject *pa, *pm, *state, *walk_obj, *acc_obj, *mag_obj, *clip_obj;
    buffer_set bs = {0};
    ec_sensor_model a, m;
    ec_rng *rng = NULL;
    float *walk, *acc, *mag;
    uint8_t *clip;
    Py_ssize_t n;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOOOO", &pa, &pm, &state, &walk_obj, &acc_obj, &mag_obj,
                          &clip_obj))
        return NULL;
    if ((n = items_of(clip_obj, 1)) < 0) return NULL;
    if (unpack_sensor(pa, &a) != 0 || unpack_sensor(pm, &m) != 0 ||
        (state != Py_None && !(rng = acquire(&bs, state, 'I', 4, 1, "sensor state"))) ||
        !(walk = acquire(&bs, walk_obj, 'f', 6, 1, "walk")) ||
        !(acc = acquire(&bs, acc_obj, 'f', 3 * n, 1, "accel")) ||
        !(mag = acquire(&bs, mag_obj, 'f', 3 * n, 1, "mag")) ||
        !(clip = acquire(&bs, clip_obj, 'B', n, 1, "clipped"))) {
        release_all(&bs);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    st = ec_sensor_apply(acc, mag, (size_t)n, &a, &m, rng, walk, clip);
    Py_END_ALLOW_THREADS
    release_all(&bs);
    return PyLong_FromLong((long)st);
}

/* sensor_counts(values[n,3] f32, counts_per_unit, counts[n,3] i16, saturated[n] u8) -> status */
static PyObject *py_sensor_counts(PyObject *self, PyObject *args)
{
    PyObject *val_obj, *cnt_obj, *sat_obj;
    float cpu;
    buffer_set bs = {0};
    const float *val;
    int16_t *cnt;
    uint8_t *sat;
    Py_ssize_t n;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "OfOO", &val_obj, &cpu, &cnt_obj, &sat_obj)) return NULL;
    if ((n = items_of(sat_obj, 1)) < 0) return NULL;
    if (!(val = acquire(&bs, val_obj, 'f', 3 * n, 0, "values")) ||
        !(cnt = acquire(&bs, cnt_obj, 'h', 3 * n, 1, "counts")) ||
        !(sat = acquire(&bs, sat_obj, 'B', n, 1, "saturated"))) {
        release_all(&bs);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    st = ec_sensor_counts(val, (size_t)n, cpu, cnt, sat);
    Py_END_ALLOW_THREADS
    release_all(&bs);
    return PyLong_FromLong((long)st);
}

/* motion_trajectory(kind, frame, n, odr_hz, hold_s, seed, roll, pitch, yaw,
 * rate[n,3], rotation[n,9]) -> status */
static PyObject *py_motion_trajectory(PyObject *self, PyObject *args)
{
    int kind, frame;
    unsigned long n;
    float odr, hold;
    unsigned long long seed;
    PyObject *objs[5];
    buffer_set bs = {0};
    ec_motion_out out;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "iikffKOOOOO", &kind, &frame, &n, &odr, &hold, &seed, &objs[0],
                          &objs[1], &objs[2], &objs[3], &objs[4]))
        return NULL;
    if (n > 0xFFFFFFFFul) {
        PyErr_SetString(PyExc_ValueError, "n: too many samples");
        return NULL;
    }
    if (!(out.roll_deg = acquire(&bs, objs[0], 'f', (Py_ssize_t)n, 1, "roll_deg")) ||
        !(out.pitch_deg = acquire(&bs, objs[1], 'f', (Py_ssize_t)n, 1, "pitch_deg")) ||
        !(out.yaw_deg = acquire(&bs, objs[2], 'f', (Py_ssize_t)n, 1, "yaw_deg")) ||
        !(out.rate_dps = acquire(&bs, objs[3], 'f', 3 * (Py_ssize_t)n, 1, "rate_dps")) ||
        !(out.rotation = acquire(&bs, objs[4], 'f', 9 * (Py_ssize_t)n, 1, "rotation"))) {
        release_all(&bs);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    st = ec_motion_trajectory((ec_motion_kind)kind, (ec_frame)frame, (uint32_t)n, odr, hold,
                              (uint64_t)seed, &out);
    Py_END_ALLOW_THREADS
    release_all(&bs);
    return PyLong_FromLong((long)st);
}

/* check_config(frame, config) -> status */
static PyObject *py_check_config(PyObject *self, PyObject *args)
{
    int frame;
    PyObject *params;
    ec_sim_config c;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "iO", &frame, &params)) return NULL;
    if (unpack_config(params, &c) != 0) return NULL;
    st = ec_sim_check_config((ec_frame)frame, &c);
    return PyLong_FromLong((long)st);
}

/* rng_seed(seed, state) fills the 8-word state from a 64-bit seed. */
static PyObject *py_rng_seed(PyObject *self, PyObject *args)
{
    unsigned long long seed;
    PyObject *state;
    buffer_set bs = {0};
    ec_sim_rng *rng;
    (void)self;
    if (!PyArg_ParseTuple(args, "KO", &seed, &state)) return NULL;
    if (unpack_rng(&bs, state, &rng) != 0 || !rng) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "rng state required");
        release_all(&bs);
        return NULL;
    }
    ec_sim_rng_seed(rng, (uint64_t)seed);
    release_all(&bs);
    Py_RETURN_NONE;
}

/* sim_random(frame, mode, n, state, config, 9 outputs) -> status */
static PyObject *py_sim_random(PyObject *self, PyObject *args)
{
    int frame, mode;
    Py_ssize_t n;
    PyObject *state, *params, *outs[9];
    buffer_set bs = {0};
    ec_sim_config c;
    ec_sim_out o;
    ec_sim_rng *rng;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "iinOOOOOOOOOOO", &frame, &mode, &n, &state, &params,
                          &outs[0], &outs[1], &outs[2], &outs[3], &outs[4],
                          &outs[5], &outs[6], &outs[7], &outs[8]))
        return NULL;
    if (n < 0) {
        PyErr_SetString(PyExc_ValueError, "n must be >= 0");
        return NULL;
    }
    if (unpack_config(params, &c) != 0 || unpack_rng(&bs, state, &rng) != 0 ||
        unpack_out(&bs, outs, n, &o) != 0) {
        release_all(&bs);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    st = ec_sim_batch_random((ec_frame)frame, &c, (ec_orient_mode)mode, (size_t)n, rng, &o);
    Py_END_ALLOW_THREADS
    release_all(&bs);
    return PyLong_FromLong((long)st);
}

/* sim_angles(frame, state|None, config, roll, pitch, yaw, 9 outputs) -> status */
static PyObject *py_sim_angles(PyObject *self, PyObject *args)
{
    int frame;
    PyObject *state, *params, *in[3], *outs[9];
    buffer_set bs = {0};
    ec_sim_config c;
    ec_sim_out o;
    ec_sim_rng *rng;
    const float *roll, *pitch, *yaw;
    Py_ssize_t n;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "iOOOOOOOOOOOOOO", &frame, &state, &params, &in[0],
                          &in[1], &in[2], &outs[0], &outs[1], &outs[2], &outs[3],
                          &outs[4], &outs[5], &outs[6], &outs[7], &outs[8]))
        return NULL;
    if ((n = items_of(in[0], 1)) < 0) return NULL;
    if (unpack_config(params, &c) != 0 || unpack_rng(&bs, state, &rng) != 0 ||
        !(roll = acquire(&bs, in[0], 'f', n, 0, "roll_deg")) ||
        !(pitch = acquire(&bs, in[1], 'f', n, 0, "pitch_deg")) ||
        !(yaw = acquire(&bs, in[2], 'f', n, 0, "yaw_deg")) ||
        unpack_out(&bs, outs, n, &o) != 0) {
        release_all(&bs);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    st = ec_sim_batch_angles((ec_frame)frame, &c, roll, pitch, yaw, (size_t)n, rng, &o);
    Py_END_ALLOW_THREADS
    release_all(&bs);
    return PyLong_FromLong((long)st);
}


static const char *const calibration_fields[] = {"hard_iron_ut", "inv_soft_iron", NULL};

/* V and W^-1 from a calibration record (hard_iron_ut, inv_soft_iron). */
static int unpack_calibration(PyObject *rec, ec_vec3 *v, ec_mat3 *w)
{
    const char *what = "calibration";
    if (ecompass_record_keys(rec, what, calibration_fields) != 0 ||
        record_vec3(rec, what, "hard_iron_ut", v) != 0 ||
        record_mat3(rec, what, "inv_soft_iron", w) != 0)
        return -1;
    return 0;
}

/* A calibration record as an ec_magcal_result (the other fields zero). */
static int cal_from_record(PyObject *o, ec_magcal_result *c)
{
    memset(c, 0, sizeof *c);
    return unpack_calibration(o, &c->hard_iron_ut, &c->inv_soft_iron);
}

/* compass_batch(frame, accel, mag, cal|None, roll, pitch, yaw, heading, incl,
 * field, rotation, quaternion, status) -> CompassBatch. */
/* A calibration record or None; 0 on a bad record. */
static int compass_cal_arg(PyObject *cal_o, ec_calibration *cal, ec_calibration **calp)
{
    *calp = NULL;
    if (cal_o == Py_None) return 1;
    if (unpack_calibration(cal_o, &cal->hard_iron_ut, &cal->inv_soft_iron) != 0) return 0;
    *calp = cal;
    return 1;
}

static PyObject *py_compass_heading(PyObject *self, PyObject *args)
{
    int frame;
    PyObject *acc_o, *mag_o, *cal_o, *head_o, *st_o;
    buffer_set bs = {0};
    Py_ssize_t n, i;
    const float *acc, *mag;
    float *head;
    uint8_t *sts;
    ec_calibration cal, *calp;
    (void)self;
    if (!PyArg_ParseTuple(args, "iOOOOO", &frame, &acc_o, &mag_o, &cal_o, &head_o, &st_o))
        return NULL;
    if ((n = items_of(head_o, 1)) < 0) return NULL;
    if (!(acc = acquire(&bs, acc_o, 'f', 3 * n, 0, "accel")) ||
        !(mag = acquire(&bs, mag_o, 'f', 3 * n, 0, "mag")) ||
        !(head = acquire(&bs, head_o, 'f', n, 1, "heading_deg")) ||
        !(sts = acquire(&bs, st_o, 'B', n, 1, "status")) ||
        !compass_cal_arg(cal_o, &cal, &calp)) {
        release_all(&bs);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    for (i = 0; i < n; ++i) {
        const ec_vec3 a = {acc[3 * i], acc[3 * i + 1], acc[3 * i + 2]};
        const ec_vec3 m = {mag[3 * i], mag[3 * i + 1], mag[3 * i + 2]};
        sts[i] = (uint8_t)ec_compass_heading((ec_frame)frame, a, m, calp, &head[i]);
    }
    Py_END_ALLOW_THREADS
    release_all(&bs);
    Py_RETURN_NONE;
}

static PyObject *py_compass_batch(PyObject *self, PyObject *args)
{
    int frame;
    PyObject *acc_o, *mag_o, *cal_o, *outs[9];
    buffer_set bs = {0};
    Py_ssize_t n;
    const float *acc, *mag;
    ec_calibration cal, *calp = NULL;
    ec_compass_out o;
    size_t n_ok = 0;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "iOOOOOOOOOOOO", &frame, &acc_o, &mag_o, &cal_o, &outs[0],
                          &outs[1], &outs[2], &outs[3], &outs[4], &outs[5], &outs[6],
                          &outs[7], &outs[8]))
        return NULL;
    if ((n = items_of(outs[0], 1)) < 0) return NULL;
    if (!(acc = acquire(&bs, acc_o, 'f', 3 * n, 0, "accel")) ||
        !(mag = acquire(&bs, mag_o, 'f', 3 * n, 0, "mag")) ||
        !(o.roll_deg = acquire(&bs, outs[0], 'f', n, 1, "roll_deg")) ||
        !(o.pitch_deg = acquire(&bs, outs[1], 'f', n, 1, "pitch_deg")) ||
        !(o.yaw_deg = acquire(&bs, outs[2], 'f', n, 1, "yaw_deg")) ||
        !(o.heading_deg = acquire(&bs, outs[3], 'f', n, 1, "heading_deg")) ||
        !(o.inclination_deg = acquire(&bs, outs[4], 'f', n, 1, "inclination_deg")) ||
        !(o.field_ut = acquire(&bs, outs[5], 'f', n, 1, "field_ut")) ||
        !(o.rotation = acquire(&bs, outs[6], 'f', 9 * n, 1, "rotation")) ||
        !(o.quaternion_wxyz = acquire(&bs, outs[7], 'f', 4 * n, 1, "quaternion")) ||
        !(o.status = acquire(&bs, outs[8], 'B', n, 1, "status"))) {
        release_all(&bs);
        return NULL;
    }
    if (!compass_cal_arg(cal_o, &cal, &calp)) {
        release_all(&bs);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    st = ec_compass_batch((ec_frame)frame, acc, mag, (size_t)n, calp, &o, &n_ok);
    Py_END_ALLOW_THREADS
    release_all(&bs);
    return record(R_COMPASS, "(in)", (int)st, (Py_ssize_t)n_ok);
}

/* compass_tilt(frame, accel, roll, pitch, status) -> status */
static PyObject *py_compass_tilt(PyObject *self, PyObject *args)
{
    int frame;
    PyObject *acc_o, *roll_o, *pitch_o, *st_o;
    buffer_set bs = {0};
    Py_ssize_t n;
    const float *acc;
    float *roll, *pitch;
    uint8_t *sts;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "iOOOO", &frame, &acc_o, &roll_o, &pitch_o, &st_o)) return NULL;
    if ((n = items_of(roll_o, 1)) < 0) return NULL;
    if (!(acc = acquire(&bs, acc_o, 'f', 3 * n, 0, "accel")) ||
        !(roll = acquire(&bs, roll_o, 'f', n, 1, "roll_deg")) ||
        !(pitch = acquire(&bs, pitch_o, 'f', n, 1, "pitch_deg")) ||
        !(sts = acquire(&bs, st_o, 'B', n, 1, "status"))) {
        release_all(&bs);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    st = ec_compass_tilt_batch((ec_frame)frame, acc, (size_t)n, roll, pitch, sts);
    Py_END_ALLOW_THREADS
    release_all(&bs);
    return PyLong_FromLong((long)st);
}


static PyObject *fit_tuple(const ec_magcal_result *f)
{
    const float *w = &f->inv_soft_iron.m[0][0];
    return record(R_FIT, "(i(ddd)(ddddddddd)dddi)", (int)f->model, (double)f->hard_iron_ut.x,
                         (double)f->hard_iron_ut.y, (double)f->hard_iron_ut.z, (double)w[0],
                         (double)w[1], (double)w[2], (double)w[3], (double)w[4], (double)w[5],
                         (double)w[6], (double)w[7], (double)w[8], (double)f->field_ut,
                         (double)f->fitted_field_ut, (double)f->fit_error_pct, (int)f->refined);
}

/* Figures: coverage %, field spread %, wobble %, fit error %, sigma V, sigma
 * W^-1, sigma heading */
static PyObject *figures_tuple(const ec_magcal_figures *q)
{
    return record(R_FIGURES, "(ddddddd)", (double)q->coverage_pct, (double)q->field_spread_pct,
                         (double)q->wobble_pct, (double)q->fit_error_pct,
                         (double)q->hard_iron_sigma_ut, (double)q->soft_iron_sigma,
                         (double)q->heading_sigma_deg);
}

/* magcal_default_limits() -> Limits (EC_MAGCAL_LIMITS_DEFAULT) */
static PyObject *py_magcal_default_limits(PyObject *self, PyObject *args)
{
    const ec_magcal_limits *l = &EC_MAGCAL_LIMITS_DEFAULT;
    (void)self, (void)args;
    return record(R_LIMITS, "(ddd(ddd)(kkk)dd)", (double)l->min_field_ut, (double)l->max_field_ut,
                         (double)l->max_fit_error_pct, (double)l->min_coverage_pct[0],
                         (double)l->min_coverage_pct[1], (double)l->min_coverage_pct[2],
                         (unsigned long)l->min_samples[0], (unsigned long)l->min_samples[1],
                         (unsigned long)l->min_samples[2], (double)l->max_soft_iron_ratio,
                         (double)l->max_heading_sigma_deg);
}

/* magcal_calibrate(model, mag, field_ut, refine) -> Calibrate (status, Fit,
 * Figures, reasons); fit and figures are None unless status is EC_OK. */
static PyObject *py_magcal_calibrate(PyObject *self, PyObject *args)
{
    int model, refine;
    float field_ut;
    PyObject *mag_o;
    buffer_set bs = {0};
    Py_ssize_t n;
    const float *mag;
    ec_magcal_result fit;
    ec_magcal_figures q;
    uint32_t why = 0u;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "iOfp", &model, &mag_o, &field_ut, &refine)) return NULL;
    if ((n = items_of(mag_o, 3)) < 0) return NULL;
    if (!(mag = acquire(&bs, mag_o, 'f', 3 * n, 0, "mag"))) {
        release_all(&bs);
        return NULL;
    }
    memset(&fit, 0, sizeof fit);
    memset(&q, 0, sizeof q);
    Py_BEGIN_ALLOW_THREADS
    st = ec_magcal_fit((ec_magcal_model)model, mag, (size_t)n, field_ut, refine, &fit);
    if (st == EC_OK) st = ec_magcal_quality(mag, (size_t)n, &fit, &q);
    if (st == EC_OK) why = ec_magcal_reasons(&fit, &q, (size_t)n, NULL);
    if (st == EC_OK) st = ec_magcal_check_model(fit.model, mag, (size_t)n, q.fit_error_pct, &why);
    Py_END_ALLOW_THREADS
    release_all(&bs);
    if (st != EC_OK) return record(R_CALIBRATE, "(iOOk)", (int)st, Py_None, Py_None, 0ul);
    return record(R_CALIBRATE, "(iNNk)", (int)st, fit_tuple(&fit), figures_tuple(&q),
                  (unsigned long)why);
}

/* static_adapt(accel, out uint8, half_window) -> StaticInfo */
static PyObject *py_static_adapt(PyObject *self, PyObject *args)
{
    PyObject *a_o, *o_o;
    buffer_set bs = {0};
    Py_ssize_t n;
    const float *a;
    uint8_t *o;
    ec_aided_static_info info;
    ec_status st;
    unsigned long hw;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOk", &a_o, &o_o, &hw)) return NULL;
    if ((n = items_of(o_o, 1)) < 0) return NULL;
    if (!(a = acquire(&bs, a_o, 'f', 3 * n, 0, "accel")) || !(o = acquire(&bs, o_o, 'B', n, 1, "out"))) {
        release_all(&bs);
        return NULL;
    }
    st = ec_aided_static_adapt(a, (size_t)n, (uint32_t)hw, o, &info);
    release_all(&bs);
    return record(R_STATIC, "(idddddkk)", (int)st, (double)info.gravity, (double)info.noise,
                  (double)info.magnitude_tol, (double)info.max_std, (double)info.order_ratio,
                  (unsigned long)info.half_window, (unsigned long)info.n_static);
}

static const char *const fit_fields[] = {"model", "hard_iron_ut", "inv_soft_iron", "field_ut",
                                         "fitted_field_ut", "fit_error_pct", "refined", NULL};

/* An ec_magcal_result from a Fit record (or a dict of its fields): the
 * quality figures read model, V, W^-1, B and the fitted B. */
static int fit_from_record(PyObject *rec, ec_magcal_result *f)
{
    const char *what = "fit";
    PyObject *model;
    long k;
    memset(f, 0, sizeof *f);
    if (ecompass_record_keys(rec, what, fit_fields) != 0 ||
        !(model = ecompass_record_field(rec, what, "model")))
        return -1;
    k = PyLong_AsLong(model);
    Py_DECREF(model);
    if (k == -1 && PyErr_Occurred()) return -1;
    f->model = (int32_t)(k < INT32_MIN || k > INT32_MAX ? 0 : k); /* 0: refused as a model */
    if (record_vec3(rec, what, "hard_iron_ut", &f->hard_iron_ut) != 0 ||
        record_mat3(rec, what, "inv_soft_iron", &f->inv_soft_iron) != 0 ||
        record_floats(rec, what, "field_ut", 1, &f->field_ut) != 0 ||
        record_floats(rec, what, "fitted_field_ut", 1, &f->fitted_field_ut) != 0)
        return -1;
    return 0;
}

/* magcal_quality(mag, fit) -> Quality: the figures and reasons of a Fit on mag */
static PyObject *py_magcal_quality(PyObject *self, PyObject *args)
{
    PyObject *m_o, *cal_o;
    int model;
    buffer_set bs = {0};
    Py_ssize_t n;
    const float *m;
    ec_magcal_result fit;
    ec_magcal_figures q;
    uint32_t why = 0u;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO", &m_o, &cal_o)) return NULL;
    if ((n = items_of(m_o, 3)) < 0) return NULL;
    if (!(m = acquire(&bs, m_o, 'f', 3 * n, 0, "mag")) || fit_from_record(cal_o, &fit) != 0) {
        release_all(&bs);
        return NULL;
    }
    model = (int)fit.model;
    memset(&q, 0, sizeof q);
    st = ec_magcal_quality(m, (size_t)n, &fit, &q);
    if (st == EC_OK) why = ec_magcal_reasons(&fit, &q, (size_t)n, NULL);
    if (st == EC_OK) st = ec_magcal_check_model(model, m, (size_t)n, q.fit_error_pct, &why);
    release_all(&bs);
    return record(R_QUALITY, "(iNk)", (int)st, figures_tuple(&q), (unsigned long)why);
}

/* coverage_map(mag, calibration|None) -> (status, 4 words): the coverage
 * regions reached, bit r % 32 of word r / 32 (ec_magcal_coverage_map) */
static PyObject *py_coverage_map(PyObject *self, PyObject *args)
{
    PyObject *m_o, *cal_o;
    buffer_set bs = {0};
    Py_ssize_t n;
    const float *m;
    ec_magcal_result fit;
    uint32_t occ[4];
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO", &m_o, &cal_o)) return NULL;
    if ((n = items_of(m_o, 3)) < 0) return NULL;
    if (!(m = acquire(&bs, m_o, 'f', 3 * n, 0, "mag")) ||
        (cal_o != Py_None && cal_from_record(cal_o, &fit) != 0)) {
        release_all(&bs);
        return NULL;
    }
    st = ec_magcal_coverage_map(m, (size_t)n, cal_o != Py_None ? &fit : NULL, occ);
    release_all(&bs);
    return Py_BuildValue("(i(kkkk))", (int)st, (unsigned long)occ[0], (unsigned long)occ[1],
                         (unsigned long)occ[2], (unsigned long)occ[3]);
}

/* direction_change_deg(mag, cal_a, cal_b) -> (status, deg): the largest
 * angle between the calibrated directions the two give the same samples
 * (ec_magcal_direction_change_deg) */
static PyObject *py_direction_change_deg(PyObject *self, PyObject *args)
{
    PyObject *m_o, *a_o, *b_o;
    buffer_set bs = {0};
    Py_ssize_t n;
    const float *m;
    ec_magcal_result a, b;
    float deg = 0.0f;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOO", &m_o, &a_o, &b_o)) return NULL;
    if ((n = items_of(m_o, 3)) < 0) return NULL;
    if (!(m = acquire(&bs, m_o, 'f', 3 * n, 0, "mag")) || cal_from_record(a_o, &a) != 0 ||
        cal_from_record(b_o, &b) != 0) {
        release_all(&bs);
        return NULL;
    }
    st = ec_magcal_direction_change_deg(m, (size_t)n, &a, &b, &deg);
    release_all(&bs);
    return Py_BuildValue("(id)", (int)st, (double)deg);
}

/* magcal_reason_str(bit) -> str */
static PyObject *py_magcal_reason_str(PyObject *self, PyObject *args)
{
    unsigned long bit;
    (void)self;
    if (!PyArg_ParseTuple(args, "k", &bit)) return NULL;
    return PyUnicode_FromString(ec_magcal_reason_str((uint32_t)bit));
}

/* aided_reason_str(bit) -> str: the EC_AIDED_* names, else magcal's */
static PyObject *py_aided_reason_str(PyObject *self, PyObject *args)
{
    unsigned long bit;
    (void)self;
    if (!PyArg_ParseTuple(args, "k", &bit)) return NULL;
    return PyUnicode_FromString(ec_aided_reason_str((uint32_t)bit));
}


/* ---- accelerometer calibration ---- */

static PyObject *accelcal_record(ec_status st, const ec_accelcal_result *r)
{
    const ec_mat3 *k = &r->gain;
    return record(R_ACCELCAL, "(ii(ddd)(ddddddddd)ddkk)", (int)st, (int)r->model,
                  (double)r->offset.x, (double)r->offset.y, (double)r->offset.z,
                  (double)k->m[0][0], (double)k->m[0][1], (double)k->m[0][2], (double)k->m[1][0],
                  (double)k->m[1][1], (double)k->m[1][2], (double)k->m[2][0], (double)k->m[2][1],
                  (double)k->m[2][2], (double)r->fit_error_pct, (double)r->coverage_pct,
                  (unsigned long)r->n_samples, (unsigned long)r->reasons);
}

/* accelcal_fit(model, accel) -> AccelCal */
static PyObject *py_accelcal_fit(PyObject *self, PyObject *args)
{
    PyObject *a_o;
    buffer_set bs = {0};
    Py_ssize_t n;
    const float *a;
    ec_accelcal_result r;
    ec_status st;
    int model;
    (void)self;
    if (!PyArg_ParseTuple(args, "iO", &model, &a_o)) return NULL;
    if ((n = items_of(a_o, 3)) < 0) return NULL;
    if (!(a = acquire(&bs, a_o, 'f', 3 * n, 0, "accel"))) {
        release_all(&bs);
        return NULL;
    }
    memset(&r, 0, sizeof r);
    st = ec_accelcal_fit((ec_magcal_model)model, a, (size_t)n, &r);
    release_all(&bs);
    return accelcal_record(st, &r);
}

/* accelcal_six_pose(poses, 18 floats) -> AccelCal */
static PyObject *py_accelcal_six_pose(PyObject *self, PyObject *args)
{
    PyObject *p_o;
    buffer_set bs = {0};
    const float *p;
    ec_accelcal_result r;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "O", &p_o)) return NULL;
    if (!(p = acquire(&bs, p_o, 'f', 18, 0, "poses"))) {
        release_all(&bs);
        return NULL;
    }
    memset(&r, 0, sizeof r);
    st = ec_accelcal_six_pose(p, &r);
    release_all(&bs);
    return accelcal_record(st, &r);
}

static PyObject *py_accelcal_reason_str(PyObject *self, PyObject *args)
{
    unsigned long bit;
    (void)self;
    if (!PyArg_ParseTuple(args, "k", &bit)) return NULL;
    return PyUnicode_FromString(ec_accelcal_reason_str((uint32_t)bit));
}

/* ---- HAL mapping: a map is the 6-tuple (c0, c1, c2, s0, s1, s2) ---- */

static int parse_map(PyObject *t, ec_hal_map *m)
{
    int v[6], i;
    /* PyArg_ParseTuple on anything but a tuple is a SystemError */
    if (!PyTuple_Check(t)) {
        PyObject *name = ecompass_type_name(t);
        if (name) {
            PyErr_Format(PyExc_TypeError, "map: expected a tuple of 6 ints, got %.80U", name);
            Py_DECREF(name);
        }
        return -1;
    }
    if (!PyArg_ParseTuple(t, "iiiiii", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5])) return -1;
    for (i = 0; i < 3; ++i) {
        m->channel[i] = (uint8_t)(v[i] < 0 || v[i] > 255 ? 255 : v[i]);
        m->sign[i] = (int8_t)(v[3 + i] < -1 || v[3 + i] > 1 ? 0 : v[3 + i]);
    }
    return 0;
}

static PyObject *map_tuple(const ec_hal_map *m)
{
    return Py_BuildValue("(iiiiii)", m->channel[0], m->channel[1], m->channel[2], m->sign[0],
                         m->sign[1], m->sign[2]);
}

/* hal_check(map) -> HalCheck */
static PyObject *py_hal_check(PyObject *self, PyObject *args)
{
    PyObject *t;
    ec_hal_map m;
    int proper = 0;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "O", &t) || parse_map(t, &m) != 0) return NULL;
    st = ec_hal_check(&m, &proper);
    return record(R_HAL_CHECK, "(ii)", (int)st, proper);
}

/* hal_apply(map, inverse, data, out): int16 ('h') or float32 ('f') triples;
 * inverse=True applies the inverse mapping (product -> sensor). -> status */
static PyObject *py_hal_apply(PyObject *self, PyObject *args)
{
    PyObject *t, *in_o, *out_o;
    int inverse;
    ec_hal_map m, inv;
    buffer_set bs = {0};
    Py_buffer probe;
    Py_ssize_t n;
    ec_status st;
    char fmt;
    (void)self;
    if (!PyArg_ParseTuple(args, "OpOO", &t, &inverse, &in_o, &out_o) || parse_map(t, &m) != 0)
        return NULL;
    if (inverse) {
        st = ec_hal_invert(&m, &inv);
        if (st != EC_OK) return PyLong_FromLong((long)st);
        m = inv;
    }
    if (PyObject_GetBuffer(in_o, &probe, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0) return NULL;
    fmt = probe.format ? probe.format[strlen(probe.format) - 1] : 'B';
    n = probe.itemsize ? probe.len / probe.itemsize / 3 : 0;
    PyBuffer_Release(&probe);
    if (fmt == 'h') {
        const int16_t *in = acquire(&bs, in_o, 'h', 3 * n, 0, "data");
        int16_t *out = in ? acquire(&bs, out_o, 'h', 3 * n, 1, "out") : NULL;
        st = out ? ec_hal_apply_i16(in, (size_t)n, &m, out) : EC_ERR_NULL;
    } else {
        const float *in = acquire(&bs, in_o, 'f', 3 * n, 0, "data");
        float *out = in ? acquire(&bs, out_o, 'f', 3 * n, 1, "out") : NULL;
        st = out ? ec_hal_apply_f(in, (size_t)n, &m, out) : EC_ERR_NULL;
    }
    release_all(&bs);
    if (PyErr_Occurred()) return NULL;
    return PyLong_FromLong((long)st);
}

/* hal_solve(readings (18 floats), expected_sign, has_offset) -> HalSolve
 * (every field but status None unless status is EC_OK) */
static PyObject *py_hal_solve(PyObject *self, PyObject *args)
{
    PyObject *r_o;
    float sign;
    int has_offset;
    buffer_set bs = {0};
    const float *r;
    float readings[6][3];
    ec_hal_solution sol;
    ec_status st;
    int i;
    (void)self;
    if (!PyArg_ParseTuple(args, "Ofp", &r_o, &sign, &has_offset)) return NULL;
    if (!(r = acquire(&bs, r_o, 'f', 18, 0, "readings"))) {
        release_all(&bs);
        return NULL;
    }
    for (i = 0; i < 18; ++i) readings[i / 3][i % 3] = r[i];
    release_all(&bs);
    st = ec_hal_solve((const float(*)[3])readings, sign, has_offset, &sol);
    if (st != EC_OK)
        return record(R_HAL_SOLVE, "(iOOOOOOO)", (int)st, Py_None, Py_None, Py_None, Py_None,
                      Py_None, Py_None, Py_None);
    return record(R_HAL_SOLVE, "(iNiiii(ddd)d)", (int)st, map_tuple(&sol.map), (int)sol.proper,
                         (int)sol.ok, (int)sol.bad_pose, (int)sol.problem,
                         (double)sol.change[0], (double)sol.change[1], (double)sol.change[2],
                         (double)sol.worst_cross_ratio);
}

/* hal_detect(accel, mag) -> HalDetect */
static PyObject *py_hal_detect(PyObject *self, PyObject *args)
{
    PyObject *a_o, *m_o;
    buffer_set bs = {0};
    Py_ssize_t n;
    const float *a, *m;
    ec_hal_map best;
    float b1 = 0.0f, b2 = 0.0f;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO", &a_o, &m_o)) return NULL;
    if ((n = items_of(a_o, 3)) < 0) return NULL;
    if (!(a = acquire(&bs, a_o, 'f', 3 * n, 0, "accel")) ||
        !(m = acquire(&bs, m_o, 'f', 3 * n, 0, "mag"))) {
        release_all(&bs);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    st = ec_hal_detect(a, m, (size_t)n, &best, &b1, &b2, NULL);
    Py_END_ALLOW_THREADS
    release_all(&bs);
    if (st != EC_OK) return record(R_HAL_DETECT, "(iOOO)", (int)st, Py_None, Py_None, Py_None);
    return record(R_HAL_DETECT, "(iNdd)", (int)st, map_tuple(&best), (double)b1, (double)b2);
}


/* ---- accelerometer-aided calibration ---- */


/* dip_figures(accel, mag, static|None, calibration|None, q(9)|None) -> DipFigures */
static PyObject *py_dip_figures(PyObject *self, PyObject *args)
{
    PyObject *a_o, *m_o, *s_o, *c_o, *q_o;
    buffer_set bs = {0};
    Py_ssize_t n;
    const float *a, *m, *q = NULL;
    const uint8_t *stat = NULL;
    ec_magcal_result cal, *calp = NULL;
    ec_aided_dip d;
    ec_status st;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOO", &a_o, &m_o, &s_o, &c_o, &q_o)) return NULL;
    if ((n = items_of(a_o, 3)) < 0) return NULL;
    if (!(a = acquire(&bs, a_o, 'f', 3 * n, 0, "accel")) || !(m = acquire(&bs, m_o, 'f', 3 * n, 0, "mag")) ||
        (s_o != Py_None && !(stat = acquire(&bs, s_o, 'B', n, 0, "static"))) ||
        (c_o != Py_None && cal_from_record(c_o, &cal) != 0) ||
        (q_o != Py_None && !(q = acquire(&bs, q_o, 'f', 9, 0, "rotation")))) {
        release_all(&bs);
        return NULL;
    }
    if (c_o != Py_None) calp = &cal;
    st = ec_aided_dip_figures(a, m, stat, (size_t)n, calp, q, &d);
    release_all(&bs);
    return record(R_DIP_FIGURES, "(iddk)", (int)st, (double)d.dip_deg, (double)d.dip_std_deg,
                  (unsigned long)d.n_static);
}

/* magcal_aided(model, mag, accel, static, field_ut, fit_rotation[, noise, gravity])
 * -> Aided (every field but status None unless status is EC_OK): the fit,
 * its quality figures and the aided verdict under the default limits and
 * bounds (noise and gravity: the accelerometer's, for the dip bound; 0:
 * none measured), with model_too_simple from ec_magcal_check_model. */
static PyObject *py_magcal_aided(PyObject *self, PyObject *args)
{
    int model, rot;
    float field;
    PyObject *m_o, *a_o, *s_o;
    buffer_set bs = {0};
    Py_ssize_t n;
    const float *m, *a;
    const uint8_t *stat;
    ec_aided_result r;
    ec_magcal_figures fig;
    uint32_t why = 0u;
    float noise = 0.0f, gravity = 0.0f;
    ec_status st, qst = EC_OK;
    const float *q;
    (void)self;
    if (!PyArg_ParseTuple(args, "iOOOfp|ff", &model, &m_o, &a_o, &s_o, &field, &rot, &noise,
                          &gravity))
        return NULL;
    if ((n = items_of(m_o, 3)) < 0) return NULL;
    if (!(m = acquire(&bs, m_o, 'f', 3 * n, 0, "mag")) || !(a = acquire(&bs, a_o, 'f', 3 * n, 0, "accel")) ||
        !(stat = acquire(&bs, s_o, 'B', n, 0, "static"))) {
        release_all(&bs);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    st = ec_aided_fit((ec_magcal_model)model, m, a, stat, (size_t)n, field, rot, &r);
    memset(&fig, 0, sizeof fig);
    if (st == EC_OK) qst = ec_magcal_quality(m, (size_t)n, &r.fit, &fig);
    if (st == EC_OK) {
        /* figures that cannot be measured (a calibrated sample zero or
         * non-finite) refuse the fit */
        why = ec_aided_reasons((int32_t)model, &r, &fig, (size_t)n, noise, gravity, NULL, NULL) |
              (qst != EC_OK ? (uint32_t)EC_MAGCAL_FIT_FAILED : 0u);
        (void)ec_magcal_check_model(r.fit.model, m, (size_t)n, fig.fit_error_pct, &why);
    }
    Py_END_ALLOW_THREADS
    release_all(&bs);
    if (st != EC_OK)
        return record(R_AIDED, "(iOOOOOOOOOO)", (int)st, Py_None, Py_None, Py_None, Py_None,
                      Py_None, Py_None, Py_None, Py_None, Py_None, Py_None);
    q = r.accel_to_mag_rotation;
    return record(R_AIDED, "(iN(ddddddddd)dNdiNNkd)", (int)st, fit_tuple(&r.fit), (double)q[0],
                  (double)q[1], (double)q[2], (double)q[3], (double)q[4], (double)q[5],
                  (double)q[6], (double)q[7], (double)q[8], (double)r.rotation_deg,
                  record(R_DIP, "(ddk)", (double)r.dip.dip_deg, (double)r.dip.dip_std_deg,
                         (unsigned long)r.dip.n_static),
                  (double)r.heading_sigma_deg, (int)r.aided,
                  record(R_DIP, "(ddk)", (double)r.raw_dip.dip_deg,
                         (double)r.raw_dip.dip_std_deg, (unsigned long)r.raw_dip.n_static),
                  figures_tuple(&fig), (unsigned long)why,
                  (double)ec_aided_dip_bound_deg(noise, gravity, NULL));
}

static PyObject *py_status_str(PyObject *self, PyObject *args)
{
    int st;
    (void)self;
    if (!PyArg_ParseTuple(args, "i", &st)) return NULL;
    return PyUnicode_FromString(ec_status_str((ec_status)st));
}

static PyMethodDef methods[] = {
    {"check_config", py_check_config, METH_VARARGS, "check_config(frame, config) -> status"},
    {"rng_seed", py_rng_seed, METH_VARARGS, "rng_seed(seed, state): seed the 8-word state"},
    {"sim_random", py_sim_random, METH_VARARGS,
     "sim_random(frame, mode, n, state, config, *outs) -> status"},
    {"sim_angles", py_sim_angles, METH_VARARGS,
     "sim_angles(frame, state, config, roll, pitch, yaw, *outs) -> status"},
    {"compass_batch", py_compass_batch, METH_VARARGS,
     "compass_batch(frame, accel, mag, cal, *outs) -> (status, n_ok)"},
    {"compass_heading", py_compass_heading, METH_VARARGS,
     "compass_heading(frame, accel, mag, cal, heading, status)"},
    {"compass_tilt", py_compass_tilt, METH_VARARGS,
     "compass_tilt(frame, accel, roll, pitch, status) -> status"},
    {"magcal_calibrate", py_magcal_calibrate, METH_VARARGS,
     "magcal_calibrate(model, mag, field_ut, refine) -> (status, fit, figures, reasons)"},
    {"magcal_default_limits", py_magcal_default_limits, METH_NOARGS,
     "magcal_default_limits() -> tuple (EC_MAGCAL_LIMITS_DEFAULT)"},
    {"magcal_quality", py_magcal_quality, METH_VARARGS, "magcal_quality(mag, fit) -> Quality"},
    {"magcal_reason_str", py_magcal_reason_str, METH_VARARGS, "magcal_reason_str(bit) -> str"},
    {"coverage_map", py_coverage_map, METH_VARARGS,
     "coverage_map(mag, cal|None) -> (status, words)"},
    {"direction_change_deg", py_direction_change_deg, METH_VARARGS,
     "direction_change_deg(mag, cal_a, cal_b) -> (status, deg)"},
    {"aided_reason_str", py_aided_reason_str, METH_VARARGS, "aided_reason_str(bit) -> str"},
    {"accelcal_fit", py_accelcal_fit, METH_VARARGS, "accelcal_fit(model, accel) -> AccelCal"},
    {"accelcal_six_pose", py_accelcal_six_pose, METH_VARARGS,
     "accelcal_six_pose(poses) -> AccelCal"},
    {"accelcal_reason_str", py_accelcal_reason_str, METH_VARARGS,
     "accelcal_reason_str(bit) -> str"},
    {"hal_check", py_hal_check, METH_VARARGS, "hal_check(map) -> (status, proper)"},
    {"hal_apply", py_hal_apply, METH_VARARGS, "hal_apply(map, inverse, data, out) -> status"},
    {"hal_solve", py_hal_solve, METH_VARARGS, "hal_solve(readings, sign, has_offset) -> tuple"},
    {"hal_detect", py_hal_detect, METH_VARARGS, "hal_detect(accel, mag) -> tuple"},
    {"static_adapt", py_static_adapt, METH_VARARGS,
     "static_adapt(accel, out, half_window) -> StaticInfo"},
    {"dip_figures", py_dip_figures, METH_VARARGS,
     "dip_figures(accel, mag, static, cal, q) -> tuple"},
    {"magcal_aided", py_magcal_aided, METH_VARARGS,
     "magcal_aided(model, mag, accel, static, field, rot[, noise, gravity]) -> tuple"},
    {"sensor_seed", py_sensor_seed, METH_VARARGS,
     "sensor_seed(seed, state): seed the 4-word sensor stream"},
    {"sensor_check", py_sensor_check, METH_VARARGS, "sensor_check(params) -> status"},
    {"sensor_apply", py_sensor_apply, METH_VARARGS,
     "sensor_apply(accel, mag, state, walk, accel_g, mag_ut, clipped) -> status"},
    {"motion_trajectory", py_motion_trajectory, METH_VARARGS,
     "motion_trajectory(kind, frame, n, odr_hz, hold_s, seed, roll, pitch, yaw, rate, rotation) -> "
     "status"},
    {"sensor_counts", py_sensor_counts, METH_VARARGS,
     "sensor_counts(values, counts_per_unit, counts, saturated) -> status"},
    {"status_str", py_status_str, METH_VARARGS, "status_str(code) -> str"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "ecompass._core",
                                    "C kernels of ecompass (internal).", -1, methods,
                                    NULL, NULL, NULL, NULL};

/* m.attr = the tuple of `count` names. */
int ecompass_add_names(PyObject *m, const char *attr, const char *const *names, int count)
{
    PyObject *t = PyTuple_New(count);
    int k;
    if (!t) return -1;
    for (k = 0; k < count; ++k) {
        PyObject *s = PyUnicode_FromString(names[k]);
        if (!s) {
            Py_DECREF(t);
            return -1;
        }
        PyTuple_SetItem(t, k, s); /* steals s */
    }
    if (PyModule_AddObject(m, attr, t) < 0) {
        Py_DECREF(t);
        return -1;
    }
    return 0;
}

/* The C constants, under their C names. */
static int add_constants(PyObject *m)
{
#define INT_CONST(name) \
    if (PyModule_AddIntConstant(m, #name, (long)(name)) < 0) return -1
#define FLOAT_CONST(name) \
    if (PyModule_AddObject(m, #name, PyFloat_FromDouble((double)(name))) < 0) return -1
    /* ec_status */
    INT_CONST(EC_OK); INT_CONST(EC_ERR_NULL); INT_CONST(EC_ERR_FRAME);
    INT_CONST(EC_ERR_NONFINITE); INT_CONST(EC_ERR_FIELD); INT_CONST(EC_ERR_INCLINATION);
    INT_CONST(EC_ERR_SOFT_IRON); INT_CONST(EC_ERR_HARD_IRON); INT_CONST(EC_ERR_SCALE);
    INT_CONST(EC_ERR_NOISE); INT_CONST(EC_ERR_MODE); INT_CONST(EC_ERR_ANGLE);
    INT_CONST(EC_ERR_TOO_FEW); INT_CONST(EC_ERR_DEGENERATE); INT_CONST(EC_ERR_MODEL);
    INT_CONST(EC_ERR_CONFIG); INT_CONST(EC_ERR_STORAGE); INT_CONST(EC_ERR_NO_CALIBRATION);
    INT_CONST(EC_ERR_BLOB); INT_CONST(EC_ERR_HAL_MAP); INT_CONST(EC_ERR_STATE);
    INT_CONST(EC_ERR_ARGUMENT); INT_CONST(EC_ERR_UNDETERMINED); INT_CONST(EC_ERR_MOTION_KIND);
    INT_CONST(EC_ERR_NUMERIC); INT_CONST(EC_STATUS_COUNT);
    /* frames, orientation modes, per-sample compass status */
    INT_CONST(EC_FRAME_NED); INT_CONST(EC_FRAME_ANDROID); INT_CONST(EC_FRAME_WIN8);
    INT_CONST(EC_ORIENT_EULER); INT_CONST(EC_ORIENT_UNIFORM);
    INT_CONST(EC_COMPASS_OK); INT_CONST(EC_COMPASS_FREE_FALL); INT_CONST(EC_COMPASS_NO_FIELD);
    INT_CONST(EC_COMPASS_FIELD_PARALLEL); INT_CONST(EC_COMPASS_NONFINITE);
    /* calibration models and reason bits */
    INT_CONST(EC_MAGCAL_MODEL_4); INT_CONST(EC_MAGCAL_MODEL_7); INT_CONST(EC_MAGCAL_MODEL_10);
    INT_CONST(EC_MAGCAL_TOO_FEW_SAMPLES); INT_CONST(EC_MAGCAL_LOW_COVERAGE);
    INT_CONST(EC_MAGCAL_FIELD_RANGE); INT_CONST(EC_MAGCAL_FIT_ERROR);
    INT_CONST(EC_MAGCAL_SOFT_IRON); INT_CONST(EC_MAGCAL_FIT_FAILED);
    INT_CONST(EC_MAGCAL_UNCERTAIN); INT_CONST(EC_MAGCAL_MODEL_TOO_SIMPLE);
    INT_CONST(EC_AIDED_DIP_SPREAD_TOO_HIGH); INT_CONST(EC_AIDED_DIP_SPREAD_INCREASED);
    INT_CONST(EC_MAGCAL_COVERAGE_BANDS); INT_CONST(EC_MAGCAL_COVERAGE_SECTORS);
    INT_CONST(EC_ACCELCAL_TOO_FEW_SAMPLES); INT_CONST(EC_ACCELCAL_LOW_COVERAGE);
    INT_CONST(EC_ACCELCAL_SCALE_RANGE); INT_CONST(EC_ACCELCAL_FIT_ERROR);
    INT_CONST(EC_ACCELCAL_CROSS_AXIS); INT_CONST(EC_ACCELCAL_FIT_FAILED);
    /* HAL poses and problems */
    INT_CONST(EC_HAL_POSE_NONE); INT_CONST(EC_HAL_X_DOWN); INT_CONST(EC_HAL_X_UP);
    INT_CONST(EC_HAL_Y_DOWN); INT_CONST(EC_HAL_Y_UP); INT_CONST(EC_HAL_Z_DOWN);
    INT_CONST(EC_HAL_Z_UP);
    INT_CONST(EC_HAL_PROBLEM_NONE); INT_CONST(EC_HAL_PROBLEM_POSE_PAIR);
    INT_CONST(EC_HAL_PROBLEM_CHANNEL_TWICE); INT_CONST(EC_HAL_PROBLEM_CHANGE_SIZE);
    INT_CONST(EC_HAL_PROBLEM_CROSS_TALK);
    /* limits */
    FLOAT_CONST(EC_SIM_MAX_ABS_ANGLE_DEG);
    FLOAT_CONST(EC_MOTION_MAX_RATE_HZ);
    FLOAT_CONST(EC_MAGCAL_RESEND_MIN_CHANGE_DEG);
    FLOAT_CONST(EC_MOTION_MAX_HOLD_S);
    FLOAT_CONST(EC_MAGCAL_REFINE_MIN_COVERAGE_PCT);
    FLOAT_CONST(EC_COMPASS_MIN_ACCEL_G);
    FLOAT_CONST(EC_COMPASS_MIN_FIELD_UT);
    FLOAT_CONST(EC_COMPASS_MIN_HORIZONTAL);
    FLOAT_CONST(EC_COMPASS_MAX_NORM);
    FLOAT_CONST(EC_HAL_DETECT_MIN_TURN_DEG);
    FLOAT_CONST(EC_AIDED_STATIC_TOL_G);
    FLOAT_CONST(EC_AIDED_STATIC_MAX_STD_G);
    FLOAT_CONST(EC_AIDED_STATIC_NOISE_FACTOR);
    INT_CONST(EC_AIDED_STATIC_HALF_WINDOW);
    if (PyModule_AddObject(m, "EC_AIDED_STATIC_WINDOW_AUTO",
                           PyLong_FromUnsignedLong(EC_AIDED_STATIC_WINDOW_AUTO)) < 0) return -1;
    /* the aided acceptance's spread bound (EC_AIDED_BOUNDS_DEFAULT), for the
     * figures that quote it */
    if (PyModule_AddObject(m, "AIDED_MAX_DIP_STD_DEG",
                           PyFloat_FromDouble((double)EC_AIDED_BOUNDS_DEFAULT.max_dip_std_deg)) < 0)
        return -1;
    /* motion kinds */
    INT_CONST(EC_MOTION_STATIC); INT_CONST(EC_MOTION_SIX_POSE); INT_CONST(EC_MOTION_DANCE);
    INT_CONST(EC_MOTION_HANDHELD); INT_CONST(EC_MOTION_VEHICLE); INT_CONST(EC_MOTION_KIND_COUNT);
    INT_CONST(EC_HAL_POSE_COUNT);
#undef INT_CONST
#undef FLOAT_CONST
    /* name tables, indexed by code: the Python layer keeps no ordered copy */
    {
        const char *kinds[EC_MOTION_KIND_COUNT], *poses[EC_HAL_POSE_COUNT];
        int k;
        for (k = 0; k < EC_MOTION_KIND_COUNT; ++k) kinds[k] = ec_motion_kind_str((ec_motion_kind)k);
        for (k = 0; k < EC_HAL_POSE_COUNT; ++k) poses[k] = ec_hal_pose_str((ec_hal_pose)k);
        if (ecompass_add_names(m, "MOTION_KINDS", kinds, EC_MOTION_KIND_COUNT) < 0 ||
            ecompass_add_names(m, "HAL_POSES", poses, EC_HAL_POSE_COUNT) < 0)
            return -1;
    }
    /* the defaults of the input records */
    if (ecompass_add_defaults(m, "SIM_CONFIG_DEFAULT", sim_config_dict(&EC_SIM_CONFIG_DEFAULT)) < 0 ||
        ecompass_add_defaults(m, "SENSOR_IDEAL", sensor_dict(&EC_SENSOR_IDEAL)) < 0)
        return -1;
    return 0;
}

/* The online engine's type lives in _online.c. */
int ecompass_online_add(PyObject *m);

PyMODINIT_FUNC PyInit__core(void)
{
    PyObject *m = PyModule_Create(&module);
    int k;
    if (!m) return NULL;
    for (k = 0; k < R_COUNT; ++k) {
        const char *dot = strrchr(record_desc[k].name, '.');
        if (!(record_type[k] = PyStructSequence_NewType(&record_desc[k])) ||
            PyModule_AddObject(m, dot + 1, (PyObject *)record_type[k]) < 0) {
            Py_DECREF(m);
            return NULL;
        }
        Py_INCREF((PyObject *)record_type[k]); /* one reference for the module, one for record() */
    }
    if (add_constants(m) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    if (ecompass_online_add(m) < 0) Py_CLEAR(m);
    return m;
}

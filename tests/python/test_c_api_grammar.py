"""One argument order for every public C function (docs/python-c-contract.md,
"Argument order"), checked over the prototypes of c/include/ecompass/*.h:

    subject, selectors, data (arrays, then their count), options,
    limits, state and outputs, caller storage

The checker reads the headers' text; it does not compile anything."""

import pathlib
import re

INCLUDE = pathlib.Path(__file__).resolve().parents[2] / "c" / "include" / "ecompass"

# The object a module's functions work on: first when present.
SUBJECT_TYPES = {"ec_online", "ec_magcal_job", "ec_aided_job", "ec_rng", "ec_sim_rng"}
# What to do: the frame, the model, the kind of motion, the sampling mode, a configuration.
SELECTOR_TYPES = {"ec_frame", "ec_magcal_model", "ec_motion_kind", "ec_orient_mode"}
CONFIG_TYPES = {"ec_sim_config", "ec_online_config"}
# Applied to the data: a calibration, a HAL map, a sensor model.
APPLIED_TYPES = {
    "ec_calibration",
    "ec_magcal_result",
    "ec_accelcal_result",
    "ec_hal_map",
    "ec_sensor_model",
}
# Bounds the result is judged against.
LIMIT_TYPES = {"ec_magcal_limits", "ec_accelcal_limits", "ec_aided_bounds"}
# Element types of data arrays.
SCALAR_TYPES = {"float", "int16_t", "uint8_t", "uint16_t", "uint32_t", "int32_t", "void"}


class Param:
    def __init__(self, text):
        self.text = " ".join(text.split())
        m = re.fullmatch(
            r"(?P<type>[\w\s]+?)\s*(?P<stars>[*\s]*?)\s*(?P<name>\w+)"
            r"\s*(?P<dims>(?:\[[^\]]*\])*)",
            self.text,
        )
        assert m, self.text
        words = m.group("type").split()
        self.const = "const" in words
        self.base = [w for w in words if w not in ("const", "struct")][-1]
        self.name = m.group("name")
        self.pointer = "*" in m.group("stars") or bool(m.group("dims"))
        self.sized = bool(re.match(r"\[\s*\w", m.group("dims") or ""))
        self.scalar_array = self.pointer and self.base in SCALAR_TYPES

    def is_count(self):
        return not self.pointer and (
            (self.base == "size_t" and (self.name == "n" or self.name.endswith("_bytes")))
            or (self.base == "uint32_t" and self.name == "n")
        )

    def is_selector(self):
        return (
            not self.pointer
            and (self.base in SELECTOR_TYPES or (self.name == "model" and self.base == "int32_t"))
        ) or (self.pointer and self.const and self.base in CONFIG_TYPES)


def prototypes(include_dir):
    """{name: [Param]} of every ec_* function declared in include_dir/*.h."""
    found = {}
    for header in sorted(include_dir.glob("*.h")):
        text = re.sub(r"/\*.*?\*/|//[^\n]*", "", header.read_text(), flags=re.S)
        text = re.sub(r"^\s*#.*$", "", text, flags=re.M)
        for m in re.finditer(r"\b(ec_[a-z0-9_]+)\s*\(([^;{}()]*)\)\s*;", text):
            name, args = m.group(1), m.group(2).strip()
            if args in ("", "void"):
                found[name] = []
            else:
                found[name] = [Param(a) for a in args.split(",")]
    return found


def violations(include_dir):
    """One line for each parameter out of the order docs/python-c-contract.md states."""
    bad = []
    for name, params in prototypes(include_dir).items():

        def say(i, rule, name=name, params=params):
            bad.append(f"{name}: {params[i].text}: {rule}")

        subject = (
            bool(params)
            and params[0].pointer
            and (
                params[0].base in SUBJECT_TYPES
                or (params[0].base == "void" and params[0].name == "ctx")
            )
        )
        counts = {i for i, p in enumerate(params) if p.is_count()}
        # data: the scalar arrays right before a count (they share it), as inputs or in place
        data = set()
        for c in counts:
            j = c - 1
            while j >= (1 if subject else 0) and params[j].scalar_array and j not in counts:
                data.add(j)
                j -= 1
        inputs = {i for i, p in enumerate(params) if (p.scalar_array and p.const) or i in data}

        def is_output(i, params=params, subject=subject, data=data, counts=counts):
            p = params[i]
            if (i == 0 and subject) or i in data or i in counts:
                return False
            return (p.pointer and not p.const) or p.base.endswith("_out")

        for i, p in enumerate(params):
            if i in counts:
                if i - 1 not in data and inputs:
                    say(i, "a count follows the array it sizes")
            if p.is_selector():
                if any(not (j == 0 and subject) and not params[j].is_selector() for j in range(i)):
                    say(i, "a selector comes before the data (after the subject only)")
            if p.pointer and p.const and p.base in APPLIED_TYPES:
                if any(j in data for j in range(i + 1, len(params))):
                    say(i, "what is applied comes after the data it is applied to")
            if p.pointer and p.const and p.base in LIMIT_TYPES:
                if any(
                    not (
                        q.is_count()
                        or is_output(j)
                        or (q.pointer and q.const and q.base in LIMIT_TYPES)
                    )
                    for j, q in enumerate(params)
                    if j > i
                ):
                    say(i, "limits come after every input")
            if p.const and p.scalar_array and not p.sized and i not in data:
                if any(c < i for c in counts):
                    say(i, "an array sized by a count comes before that count")
            if p.pointer and p.base == "void" and p.name != "ctx":
                if i + 1 not in counts or i + 2 != len(params):
                    say(i, "caller storage and its size end the list")
        first_out = next((i for i in range(len(params)) if is_output(i)), None)
        if first_out is not None:
            for j in range(first_out + 1, len(params)):
                if not (is_output(j) or j in counts):
                    say(j, "outputs come last")
    return bad


def test_every_public_prototype_is_read():
    found = prototypes(INCLUDE)
    # a parser that lost the prototypes would pass every rule
    assert len(found) >= 80, len(found)
    for name in (
        "ec_compass_batch",
        "ec_magcal_fit",
        "ec_online_init",
        "ec_hal_detect",
        "ec_sensor_apply",
        "ec_aided_fit",
        "ec_motion_trajectory",
    ):
        assert name in found, name
    assert [p.name for p in found["ec_magcal_fit"]] == [
        "model",
        "mag_ut",
        "n",
        "field_ut",
        "refine",
        "out",
    ]


def test_every_public_function_follows_one_argument_order():
    assert violations(INCLUDE) == []


def test_the_checker_refuses_each_rule_broken(tmp_path):
    header = tmp_path / "bad.h"
    header.write_text(
        "\n".join(
            [
                "ec_status ec_bad_count(const ec_hal_map *map, size_t n, const float *in,"
                " float *out);",
                "ec_status ec_bad_selector(const float *mag_ut, size_t n, int32_t model,"
                " uint32_t *why);",
                "ec_status ec_bad_applied(const ec_magcal_result *fit, const float *mag_ut,"
                " size_t n, float *out);",
                "float ec_bad_limits(const ec_aided_bounds *bounds, float noise, float gravity);",
                "ec_status ec_bad_storage(ec_online *dst, void *storage, size_t storage_bytes,"
                " const ec_online *src);",
                "ec_status ec_bad_output(const float *a, size_t n, float *out, float gain);",
                "ec_status ec_bad_shared(const float *a, size_t n, const float *b, float *out);",
                "ec_status ec_good(ec_frame frame, const float *a, const float *b, size_t n,"
                " const ec_calibration *cal, const ec_compass_out *out, size_t *n_ok);",
            ]
        )
    )
    got = violations(tmp_path)
    for name in ("count", "selector", "applied", "limits", "storage", "output", "shared"):
        assert any(line.startswith(f"ec_bad_{name}:") for line in got), (name, got)
    assert not any(line.startswith("ec_good:") for line in got), got

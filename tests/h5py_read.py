#!/usr/bin/python3
"""Check a settle run file's layout (docs/hdf5_layout.md) as h5py sees it.

Usage: h5py_read.py RUN.h5
Prints "h5py ok" and exits 0 when the layout holds; prints the first problem and exits 1
otherwise (2 for a usage error).
"""
import sys

import h5py
import numpy as np

ROOT_STRINGS = [
    "format", "format_version", "settle_version", "git_revision", "scenario_name",
    "scenario_toml", "scenario_path", "mode", "method", "status", "status_message",
    "trust", "suspicions", "created_utc",
]
ROOT_NUMBERS = ["rtol", "atol", "t_final", "step", "t_end", "wall_seconds"]
SOLVER_COUNTS = [
    "steps", "rhs_evals", "rhs_evals_jac", "jac_evals", "lin_setups", "newton_iters",
    "newton_conv_fails", "err_test_fails", "root_evals", "reinits", "ignored_redetections",
    "samples",
]
EVENT_FIELDS = ["time", "kind", "component", "direction", "located"]
METRICS = ["IAE", "ITAE", "ISV_tau_m", "ISV_tau_c", "peak_abs_tau_c", "saturated_fraction"]


class LayoutError(Exception):
    pass


def need(cond, msg):
    if not cond:
        raise LayoutError(msg)


def text(value):
    """A string attribute as str (h5py gives bytes for the fixed-length strings settle writes)."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray) and value.shape == ():
        return text(value[()])
    need(isinstance(value, str), f"expected a string attribute, got {type(value).__name__}")
    return value


def dataset(group, name):
    need(name in group, f"{group.name.rstrip('/')}/{name} is missing")
    obj = group[name]
    need(isinstance(obj, h5py.Dataset), f"{obj.name} is not a dataset")
    return obj


def subgroup(group, name):
    need(name in group, f"{group.name.rstrip('/')}/{name} is missing")
    obj = group[name]
    need(isinstance(obj, h5py.Group), f"{obj.name} is not a group")
    return obj


def check(path):
    with h5py.File(path, "r") as f:
        for name in ROOT_STRINGS:
            need(name in f.attrs, f"root attribute {name} is missing")
            text(f.attrs[name])
        need(text(f.attrs["format"]) == "settle-run",
             f"format is {text(f.attrs['format'])!r}, not 'settle-run'")
        need(text(f.attrs["format_version"]) == "2", "format_version is not '2'")
        need(len(text(f.attrs["scenario_toml"]).strip()) > 0, "scenario_toml is empty")
        for name in ROOT_NUMBERS:
            need(name in f.attrs, f"root attribute {name} is missing")
            need(np.issubdtype(np.asarray(f.attrs[name]).dtype, np.floating),
                 f"root attribute {name} is not a float")

        t = dataset(f, "time")[()]
        need(t.ndim == 1 and t.dtype == np.float64, "/time is not a 1-D float64 array")
        n = t.shape[0]
        need(bool(np.all(np.diff(t) >= 0)), "/time is not monotone non-decreasing")
        kind = dataset(f, "row_kind")[()]
        need(kind.shape == (n,), f"/row_kind has shape {kind.shape}, expected ({n},)")
        need(kind.dtype == np.int8, "/row_kind is not int8")
        need(bool(np.all((kind >= 0) & (kind <= 4))), "/row_kind has values outside 0..4")

        for gname in ("states", "signals"):
            g = subgroup(f, gname)
            for name, ds in g.items():
                need(isinstance(ds, h5py.Dataset), f"{ds.name} is not a dataset")
                need(ds.ndim in (2, 3), f"{ds.name} has rank {ds.ndim}, expected 2 or 3")
                need(ds.shape[0] == n, f"{ds.name} has {ds.shape[0]} rows, /time has {n}")
                need(ds.dtype == np.float64, f"{ds.name} is not float64")
                for attr in ("unit", "description"):
                    need(attr in ds.attrs, f"{ds.name} has no {attr} attribute")
                    text(ds.attrs[attr])
                data = ds[()]
                need(data.shape == ds.shape, f"{ds.name} read with the wrong shape")

        ev = subgroup(f, "events")
        lengths = {}
        for name in EVENT_FIELDS:
            ds = dataset(ev, name)
            need(ds.ndim == 1, f"{ds.name} is not 1-D")
            values = ds.asstr()[()] if name == "kind" else ds[()]
            lengths[name] = len(values)
        need(len(set(lengths.values())) == 1, f"/events datasets differ in length: {lengths}")
        need(dataset(ev, "component").dtype == np.int32, "/events/component is not int32")
        need(dataset(ev, "direction").dtype == np.int8, "/events/direction is not int8")
        need(dataset(ev, "located").dtype == np.int8, "/events/located is not int8")
        ev_t = dataset(ev, "time")[()]
        if len(ev_t) and n:
            need(bool(np.all((ev_t >= t[0]) & (ev_t <= t[-1]))), "event time outside /time")

        m = subgroup(f, "metrics")
        joints = None
        for name in METRICS:
            ds = dataset(m, name)
            need(ds.ndim == 1 and ds.dtype == np.float64, f"{ds.name} is not 1-D float64")
            need("unit" in ds.attrs, f"{ds.name} has no unit attribute")
            joints = ds.shape[0] if joints is None else joints
            need(ds.shape[0] == joints, f"{ds.name} has {ds.shape[0]} values, expected {joints}")

        s = subgroup(f, "solver")
        for name in SOLVER_COUNTS:
            need(name in s.attrs, f"/solver attribute {name} is missing")
            need(np.issubdtype(np.asarray(s.attrs[name]).dtype, np.integer),
                 f"/solver attribute {name} is not an integer")
        need("wall_seconds" in s.attrs, "/solver attribute wall_seconds is missing")
        subgroup(s, "events_by_kind")

        q = dataset(subgroup(f, "quadratures"), "final")
        need(q.ndim == 1, "/quadratures/final is not 1-D")
        need("names" in q.attrs, "/quadratures/final has no names attribute")
        names = text(q.attrs["names"])
        if names:
            need(len(names.split(",")) == q.shape[0],
                 "/quadratures/final names do not match its length")


def main(argv):
    if len(argv) != 2:
        print("usage: h5py_read.py RUN.h5", file=sys.stderr)
        return 2
    path = argv[1]
    try:
        check(path)
    except LayoutError as e:
        print(f"h5py_read: {path}: {e}", file=sys.stderr)
        return 1
    except (OSError, KeyError, ValueError, TypeError) as e:
        print(f"h5py_read: {path}: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    print("h5py ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

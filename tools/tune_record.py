"""Opening a settle tuning record (tune.h5) for the tools' scripts (plot_tune.py, fair_compare.py)."""


def text(v):
    """An HDF5 string (bytes or str) as str."""
    return v.decode() if isinstance(v, bytes) else str(v)


def open_record(path, die):
    """The open h5py file of a settle tuning record; die(message) when it is not one."""
    import h5py
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        die(f"{path}: cannot read ({e})")
    if text(f.attrs.get("format", "")) != "settle-tune":
        f.close()
        die(f"{path}: not a settle tuning record")
    return f

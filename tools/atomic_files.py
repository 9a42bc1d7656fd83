"""Writing the tools' output files complete or not at all: a temporary name beside the target,
flushed and fsynced, then renamed over it (plot_run.py, plot_tune.py, fair_compare.py)."""
import os


def _tmp_for(path):
    d, b = os.path.split(path)
    return os.path.join(d, f".{b}.tmp")


def _publish(path, write, mode):
    tmp = _tmp_for(path)
    try:
        with open(tmp, mode) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def save_figure(fig, stem, die, dpi=130):
    """STEM.png and STEM.svg of a matplotlib figure; one "wrote PATH" line each; die(message)
    when one cannot be written."""
    for ext in ("png", "svg"):
        path = f"{stem}.{ext}"
        try:
            _publish(path, lambda f: fig.savefig(f, dpi=dpi, format=ext), "wb")
        except OSError as e:
            die(f"{path}: cannot write ({e.strerror or e})")
        print(f"wrote {path}")


def write_text(path, text):
    """A text file; raises OSError when it cannot be written (nothing is left behind)."""
    _publish(path, lambda f: f.write(text), "w")

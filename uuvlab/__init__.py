"""uuvlab: log replay and post-mission analysis for tunnel-inspection UUVs.

The names most users start from are here, typed, and imported on first use only (PEP 562):
``from uuvlab import open_log`` reads a log, ``score_run`` scores it, ``simulate`` makes
one, ``run_campaign`` scores many (``replay`` and ``resim`` are the subpackages of those
names: ``from uuvlab.replay import replay``, ``from uuvlab.resim import resim``).

Importing ``uuvlab`` itself imports nothing at all (not even ``uuvlab.lazy`` or ``typing``),
so that ``uuvlab.onboard`` runs on the vehicle (Python 3.8, standard library only) with a
bare install; there, reaching one of these names raises the ImportError of its missing extra.
"""

# typing.TYPE_CHECKING without importing typing: mypy treats any name TYPE_CHECKING as it
TYPE_CHECKING = False
if TYPE_CHECKING:  # every name of _EXPORTS, for type checkers; at run time each is imported on first use
    from .campaign import run_campaign as run_campaign
    from .logs import MissionLog as MissionLog
    from .logs import open_log as open_log
    from .metrics import score_run as score_run
    from .sim import simulate as simulate

_EXPORTS = {
    "MissionLog": "logs",
    "open_log": "logs",
    "score_run": "metrics",
    "run_campaign": "campaign",
    "simulate": "sim",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):  # type: ignore[no-untyped-def]  # annotations here would need typing at import
    """``uuvlab.lazy.lazy_exports`` written out: that module is not imported by a bare ``import uuvlab``."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'uuvlab' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f"uuvlab.{module}"), name)
    globals()[name] = value
    return value

"""Where easdst keeps files of its own (issue 16): one cache folder, scratch that is cleaned.

* **Cache** (:func:`cache_dir`): ``$EASDST_CACHE_DIR``, default the user cache dir
  (``$XDG_CACHE_HOME/easdst``, i.e. ``~/.cache/easdst`` on Linux). Sub-folders:
  ``compiled/`` (compiled instances, :mod:`easdst.compile`), ``navigation/`` (trained
  Q-tables and PPO models, each with the digest recorded at save time), ``numba/`` (numba's
  compiled functions: ``NUMBA_CACHE_DIR`` is pointed there when ``easdst`` is imported, unless
  already set, so no ``__pycache__`` index lands in the checkout).
* **Scratch**: the local Dask cluster's worker space is a fresh ``easdst-dask-*`` folder under
  the system temp dir, removed when the cluster closes (:mod:`easdst.bench.executor`).
* **Outputs** go where the user says; commands that have a default write it under the working
  directory and print where (``easdst bench``: ``results/<name>/``; ``navigate run``:
  ``nav-out/``; ``navigate study``: ``nav-study/``).
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_root() -> Path:
    """The one cache folder (not created)."""
    root = os.environ.get("EASDST_CACHE_DIR")
    if root:
        return Path(root)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "easdst"


def cache_dir(part: str) -> Path:
    """A sub-folder of the cache (not created)."""
    return cache_root() / part


def point_numba_cache() -> None:
    """Send numba's on-disk cache to ``cache_dir("numba")`` unless the user chose a place."""
    os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_dir("numba")))

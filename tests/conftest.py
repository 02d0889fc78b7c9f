"""pytest set-up shared by every test module.

The helper modules live in the package ``tests/helpers`` (on ``sys.path`` through
``pythonpath`` in pyproject.toml) and are imported as ``from helpers.builders import ...``.
Their ``assert`` statements (consistency checks of the exact references) get pytest's
assertion rewriting, which must be registered before they are first imported.

The mesh cache (:mod:`fixstiff.geometry.mesh.cache`) goes to a temporary directory for
the whole run -- set before collection, so that modules loading meshes at import and the
commands run as subprocesses see it too -- and never into the user's cache.
"""

import os
import shutil
import tempfile

import pytest

pytest.register_assert_rewrite("helpers")

_CACHE_ENV = "FIXSTIFF_CACHE_DIR"
_saved: dict[str, str | None] = {}


def pytest_configure(config):
    _saved["env"] = os.environ.get(_CACHE_ENV)
    _saved["dir"] = tempfile.mkdtemp(prefix="fixstiff-test-cache-")
    os.environ[_CACHE_ENV] = _saved["dir"]


def pytest_unconfigure(config):
    if _saved.get("env") is None:
        os.environ.pop(_CACHE_ENV, None)
    else:
        os.environ[_CACHE_ENV] = _saved["env"]
    if _saved.get("dir"):
        shutil.rmtree(_saved["dir"], ignore_errors=True)

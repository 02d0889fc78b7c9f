"""pytest set-up shared by every test module.

The helper modules live in the package ``tests/helpers`` (on ``sys.path`` through
``pythonpath`` in pyproject.toml) and are imported as ``from helpers.builders import ...``.
Their ``assert`` statements (consistency checks of the exact references) get pytest's
assertion rewriting, which must be registered before they are first imported.
"""

import pytest

pytest.register_assert_rewrite("helpers")

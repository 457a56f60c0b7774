"""The plugin contract suite: checks any installed plugin keeps the rules of its kind.

Run it on your own plugin (only your entry point loaded)::

    TRACKING_ZOO_PLUGINS=mytracker pytest --pyargs tracking_zoo.testing

or on everything installed (``TRACKING_ZOO_PLUGINS`` unset). The built-in plugins run the same
tests in ``tests/core/test_builtin_contract.py``. :mod:`.scene` holds the small synthetic inputs the
behaviour checks use; the rules are described in ``docs/writing-plugins.md``.
"""

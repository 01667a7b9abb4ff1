"""The test suite: a package, so that its modules import ``tests.helpers`` and folders may hold modules of one name."""

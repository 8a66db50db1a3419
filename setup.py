"""The one compiled part: core._csvkernel, the results CSV's formatter (core/_csvkernel.c).

Everything else is in pyproject.toml. The extension is optional: without a C compiler the
install still succeeds and core.csvformat formats with numpy instead (the same text, slower).
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension("core._csvkernel", ["core/_csvkernel.c"], optional=True,
                             extra_compile_args=["-O2"])])

"""The compiled parts, both optional (everything else is in pyproject.toml):

- ``core._csvkernel`` (core/_csvkernel.c): the results CSV's formatter;
- ``core._motionkernel`` (core/_motionkernel.c): the pipeline's motion step in one pass.

Without a C compiler the install still succeeds, and core.csvformat and core.pipeline use their
numpy code instead (the same results, slower). ``-ffp-contract=off``: no fused multiply-adds, so
the compiled arithmetic rounds exactly as numpy's does.
"""

from setuptools import Extension, setup

FLAGS = ["-O2", "-ffp-contract=off"]

setup(ext_modules=[
    Extension("core._csvkernel", ["core/_csvkernel.c"], optional=True, extra_compile_args=FLAGS),
    Extension("core._motionkernel", ["core/_motionkernel.c"], optional=True, extra_compile_args=FLAGS),
])

"""adl-exec: a behaviour-tree task executive with plug-in skills for assistive manipulation."""

import os

# A seed must replay: open3d's RANSAC (perception) draws its samples on OpenMP threads, so with
# more than one thread a run's plane fits -- and everything planned from them -- vary from run
# to run even with its generator seeded.  One OpenMP thread makes them repeatable (measured:
# two fresh door runs of one seed log identical events); set OMP_NUM_THREADS to override.
os.environ.setdefault("OMP_NUM_THREADS", "1")

__version__ = "0.1.0"

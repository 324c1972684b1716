"""The rclpy layer: thin nodes over ``hvtir_vibration.live`` (the only package importing rclpy).

Importing it limits BLAS to one thread, unless the environment already says otherwise.
The nodes multiply small matrices every few milliseconds, where BLAS worker threads gain
nothing; waking and spinning beside the executor on a two-core machine they stalled a
10 000-sample correlation for ~20 ms.  The limit must be set before numpy loads its BLAS,
which is why it is here: every node entry point (``ros2 run``) imports this package before
any numerical module, and ``python -m hvtir_vibration bringup`` imports it first too.
"""
import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

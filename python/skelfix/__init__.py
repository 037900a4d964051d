"""skelfix: refine jittery depth-camera skeletons toward motion-capture quality.

Python bindings of the skelfix library (the same code as the ``skelfix`` command line tool).
Units are seconds and metres, joints the 25 Kinect v2 joints in SDK order (``JOINTS``), in the
Kinect v2 camera directions (x to the sensor's left, y up, z away from the sensor).

>>> import skelfix
>>> rec = skelfix.read("take.csv")                    # any supported format
>>> out = skelfix.refine(rec, method="kalman-cv")     # as `skelfix refine`
>>> skelfix.write(out, "take.refined.csv")
>>> out.positions.shape                               # (T, J, 3), NaN where not tracked

Live loops step a :class:`Refiner` frame by frame; ``python -m skelfix.batch`` refines a
folder locally or on a Ray cluster.
"""

from ._skelfix import (
    DEFAULT_METHOD,
    JOINTS,
    WORKING_RATE_HZ,
    Recording,
    Refiner,
    SkelfixError,
    __version__,
    evaluate,
    formats,
    methods,
    naturalness,
    read,
    refine,
    write,
)

__all__ = [
    "DEFAULT_METHOD",
    "JOINTS",
    "WORKING_RATE_HZ",
    "Recording",
    "Refiner",
    "SkelfixError",
    "__version__",
    "evaluate",
    "formats",
    "methods",
    "naturalness",
    "read",
    "refine",
    "write",
]

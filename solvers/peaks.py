"""Peak of a smooth periodic signal from its samples (shared by shooting, harmonic balance
and time integration so that every model reports maxima the same way)."""
from __future__ import annotations

import numpy as np


def periodic_peak(values: np.ndarray) -> float:
    """Maximum of a smooth periodic signal sampled over one period (last sample = first):
    the vertex of the parabola through the largest sample and its two neighbours (error
    O(spacing^4) for a smooth peak instead of O(spacing^2))."""
    samples = np.asarray(values, dtype=float)[:-1]
    i = int(np.argmax(samples))
    y0, y1, y2 = samples[i - 1], samples[i], samples[(i + 1) % samples.size]
    curvature = y0 - 2.0 * y1 + y2
    if curvature >= 0.0:                      # a kink (|.| through zero) or flat: no fit
        return float(y1)
    return float(y1 - (y0 - y2) ** 2 / (8.0 * curvature))

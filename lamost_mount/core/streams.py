"""Seeded random streams: one independent generator per random source.

Every random source of a run (wind, encoder noise, the lossy links) draws from
its own stream derived from the scenario's ``seed`` and the source's name, so
runs repeat bit for bit and adding a source does not shift the others.
"""
import numpy as np


def make_rng(seed, stream):
    """Independent generator for one random source ('wind', 'encoder', ...)."""
    key = sum((i + 1) * ord(c) for i, c in enumerate(stream))
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), key])))


def axis_rng(sc, stream):
    """The generator of one random source of the scenario's axis: the azimuth
    keeps the plain stream names, another axis prefixes its name ('altitude/wind')."""
    return make_rng(sc.seed, stream if sc.axis == 'azimuth' else f'{sc.axis}/{stream}')

"""The drive path's checkpoint: its whole state in a file, read back safely.

The plant node saves ``DrivePath.state()`` every ``checkpoint_every`` samples
(pickle, written atomically); a restarted plant loads it with
:class:`CheckpointUnpickler`, which accepts an exact list of types - the
drive state's own classes, deque, numpy arrays and random streams - and
refuses anything else by name, so a foreign file cannot run code.
"""
import os
import pickle


class CheckpointUnpickler(pickle.Unpickler):
    """Unpickles a checkpoint, refusing every global but the drive state's types."""

    NUMPY = {('numpy', 'dtype'), ('numpy', 'ndarray'),
             ('numpy._core.numeric', '_frombuffer'), ('numpy.core.numeric', '_frombuffer'),
             ('numpy._core.multiarray', '_reconstruct'),
             ('numpy.core.multiarray', '_reconstruct'),
             ('numpy.random._pickle', '__bit_generator_ctor'),
             ('numpy.random._pickle', '__generator_ctor'),
             ('numpy.random.bit_generator', 'SeedSequence'),
             ('numpy.random.bit_generator', '__pyx_unpickle_SeedSequence'),
             ('numpy.random._pcg64', 'PCG64'), ('numpy.random._pcg64', 'PCG64DXSM'),
             ('numpy.random._mt19937', 'MT19937'), ('numpy.random._philox', 'Philox'),
             ('numpy.random._sfc64', 'SFC64')}

    #: the drive state's own classes: constructors without side effects (a file
    #: may call them with its own arguments - nothing else of the package)
    OURS = {('lamost_mount.core.physics.plant', 'MountPlant'),
            ('lamost_mount.core.physics.friction', 'LuGreFriction'),
            ('lamost_mount.core.physics.wind', 'WindTorque'),
            ('lamost_mount.core.physics.encoder', 'Encoder'),
            ('lamost_mount.core.loop.link', 'LossyLink'), ('collections', 'deque')}

    def find_class(self, module, name):
        if (module, name) in self.NUMPY or (module, name) in self.OURS:
            return super().find_class(module, name)
        raise pickle.UnpicklingError(f'checkpoint: refusing {module}.{name} (not a '
                                     'plant-state type; not a file the plant wrote?)')


def load_checkpoint(fh):
    """The state dict of a checkpoint file."""
    st = CheckpointUnpickler(fh).load()
    if not isinstance(st, dict) or 'k' not in st:
        raise pickle.UnpicklingError('checkpoint: not a plant state')
    return st


def snapshot(state):
    """The bytes of a checkpoint of ``state``, taken now (the live objects go on)."""
    return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)


def save_checkpoint(path, data):
    """Write a snapshot to ``path`` atomically (a reader sees a whole file)."""
    tmp = f'{path}.tmp'
    with open(tmp, 'wb') as fh:
        fh.write(data)
    os.replace(tmp, path)

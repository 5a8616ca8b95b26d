"""The controller a scenario selects: its law and the source of its state.

The ``controller`` parameter names both at once (the names users have); this is
the one place that reads it:

=================  ==============  ==============================================
controller         law             state (s, s', s'') from
=================  ==============  ==============================================
hosm (default)     HOSM Eq. 12     the adaptive observer
hosm_true_accel    HOSM Eq. 12     the observer, with the plant's true acceleration
                                   (the observer's upper bound; reads the truth)
hosm_levant        HOSM Eq. 12     Levant's differentiator of the encoder error
pip, pid, smc      the baseline    the adaptive observer
=================  ==============  ==============================================
"""
from .hosm import HOSMController
from .linear import PID, PIPCascade
from .smc import BoundaryLayerSMC

#: controller -> (law, state source)
CONTROLLERS = {
    'hosm': ('hosm', 'observer'),
    'hosm_true_accel': ('hosm', 'truth'),
    'hosm_levant': ('hosm', 'levant'),
    'pip': ('pip', 'observer'),
    'pid': ('pid', 'observer'),
    'smc': ('smc', 'observer'),
}
BASELINES = {'pip': PIPCascade, 'pid': PID, 'smc': BoundaryLayerSMC}


def state_source(sc):
    """'observer', 'truth' or 'levant': where the controller's state comes from."""
    return CONTROLLERS[sc.controller][1]


def make_controller(sc):
    """The control law object of a scenario (``compute(ref, pos, vel, acc) -> V``)."""
    law = CONTROLLERS[sc.controller][0]
    if law == 'hosm':
        return HOSMController.from_scenario(sc)
    return BASELINES[law].from_scenario(sc, tuning=sc.baseline_tuning)

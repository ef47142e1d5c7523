"""The largest sizes the library accepts, each defined once (no heavy imports here).

Each bound belongs to the layer that allocates what it counts — ``planning`` the candidates,
``sim`` the balls of a sweep — and those layers import it from here; so does the command line,
which states the bounds in its help and checks them at parse time. They live in this module, not
in ``planning.problem`` or ``sim``, because importing either loads the compiled core and MuJoCo
(about 1.7 s against the CLI's 0.08 s), and no layer below the CLI imports from ``cli_support``.
"""

#: the most candidates a plan samples (``planning.SamplingSettings.candidates``, the CLI's
#: ``--candidates`` / ``--n``): the planner's workspace is 162 bytes a candidate and the batch and
#: its check more, about 3 GB at 10⁷; 10¹² asked numpy for 147 TB
MAX_CANDIDATES = 10_000_000
#: the most balls or throws a sweep flies (``sim.sample_envelope``, ``sim.sample_throws``, the
#: CLI's sweep ``--n``): each is a closed-loop simulation of several seconds; 10⁹ balls asked for
#: 24 GB, 10⁹ throws hours of launch solves
MAX_SWEEP = 100_000

"""The particle decoder of SPEC section 5: reference (plain Python) and batch (Numba).

* :func:`easdst.decoder.reference.decode`: one particle to a schedule, reads like Algorithm 2.
* :func:`easdst.decoder.batch.evaluate`: a whole population's makespan, feasibility, penalty.
* :func:`execute_eu`: run an energy-unaware plan with the source's reactive charging rule;
  :func:`plan_execution` the typed :class:`~easdst.result.Execution` of a plan (EA or EU).
* :func:`to_result`: a decoded particle as the common :class:`~easdst.result.Result`.
"""

from easdst.decoder.execute import Executed, execute_eu, plan_execution
from easdst.decoder.reference import Decoded, decode
from easdst.decoder.results import to_result

__all__ = ["Decoded", "Executed", "decode", "execute_eu", "plan_execution", "to_result"]
